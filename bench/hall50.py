"""Write a 50-robot scenario for measuring the pictures at fleet size (issue #25): ``bench/hall-50.yaml``.

A 30 m x 30 m hall with a 4 x 4 grid of racks and two circling carts; 50 octagon robots
(radius 0.25 m) on an 8-connected lattice of 1 m cells, 25 starting along the west wall and
crossing to the east wall, 25 the other way; goals are shuffled with a fixed seed so robots
cross each other and some wait.

A PRM variant (``--prm SAMPLES``) plans more slowly, like the fleet of issue #25 (5 s).

Usage: python bench/hall50.py [--robots N] [--prm SAMPLES] [--out FILE]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def hall_yaml(n: int = 50, seed: int = 7, prm: int | None = None) -> str:
    """The scenario text: ``n`` robots in the 30 m x 30 m hall (on a PRM of ``prm`` samples when given)."""
    rng = np.random.default_rng(seed)
    racks = []
    for i, x in enumerate((7.5, 12.5, 17.5, 22.5)):
        for j, y in enumerate((7.5, 12.5, 17.5, 22.5)):
            racks.append(f"  - {{name: rack-{i}{j}, shape: {{rectangle: {{width: 3.0, height: 1.0}}}}, "
                         f"pose: [{x}, {y}, 0]}}")
    west, east = n - n // 2, n // 2
    # starts spread evenly along each wall (1 m cells), goals on the far side shuffled
    ys_w = [0.5 + round((k + 0.5) * 29 / west - 0.5) for k in range(west)]
    ys_e = [0.5 + round((k + 0.5) * 29 / east - 0.5) for k in range(east)] if east else []
    goals_w = rng.permutation(np.resize(ys_e or ys_w, west))
    goals_e = rng.permutation(ys_w)[:east]
    robots = [(f"w{k:02d}", (0.5, ys_w[k]), (28.5, float(goals_w[k]))) for k in range(west)]
    robots += [(f"e{k:02d}", (29.5, ys_e[k]), (1.5, float(goals_e[k]))) for k in range(east)]
    lines = [
        f"  - {{name: {name}, shape: {{regular: {{sides: 8, radius: 0.25}}}}, start: [{s[0]}, {s[1]}, 0], "
        f"goal: [{g[0]}, {g[1]}, 0], speed: 1.0}}"
        for name, s, g in robots
    ]
    roadmap = f"samples: {prm}\n  min_edges: 6" if prm else "roadmap: {lattice: {connect: 8}}"
    kind = f"a PRM of {prm} samples" if prm else "an 8-connected lattice of 1 m cells"
    return f"""version: 1
name: hall-{n}{'-prm' if prm else ''}
description: >
  {n} octagon robots crossing a 30 m x 30 m hall with a grid of racks and two circling carts,
  on {kind} (written by bench/hall50.py).
floor: {{width: 30.0, height: 30.0}}
time: {{horizon: 150.0, step: 0.1}}
planner:
  dilation: 0.05
  seed: 1
  {roadmap}
static_obstacles:
{chr(10).join(racks)}
dynamic_obstacles:
  - name: cart-west
    shape: {{rectangle: {{width: 1.2, height: 0.6}}}}
    motion: {{circle: {{center: [10.0, 15.0], radius: 2.5, period: 24.0}}}}
  - name: cart-east
    shape: {{rectangle: {{width: 1.2, height: 0.6}}}}
    motion: {{circle: {{center: [20.0, 15.0], radius: 2.5, period: 24.0, clockwise: true}}}}
robots:
{chr(10).join(lines)}
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=50)
    ap.add_argument("--prm", type=int, default=None, metavar="SAMPLES",
                    help="A PRM of this many samples, not the lattice.")
    ap.add_argument("--out", type=Path, default=None, help="Default: hall-50.yaml (hall-50-prm.yaml with --prm) here.")
    args = ap.parse_args()
    out = args.out or Path(__file__).with_name(f"hall-{args.robots}{'-prm' if args.prm else ''}.yaml")
    args.out = out
    args.out.write_text(hall_yaml(args.robots, prm=args.prm))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
