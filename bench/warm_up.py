"""Compile the numba kernels once, so that a user's first ``swarmplan run`` is not the slow one (``make install``).

The kernels are compiled with ``cache=True``: the machine code lands in the ``__pycache__/`` folders of
``swarmplan_cli/`` and every later process loads it. Planning a few tiny scenarios reaches every kernel with
the argument types the planner gives them: a robot among a circling cart, two robots and nothing else
moving, a turning rectangle (turning footprints), and a lattice fleet of eight (imprints). What it costs
and saves: docs/design.md, "Compiled at install".

Usage: python bench/warm_up.py  (prints the seconds it took)
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from swarmplan_cli.fleet import plan_scenario  # noqa: E402
from swarmplan_cli.scenario import parse_scenario  # noqa: E402

HEAD = """
version: 1
name: warm-up
floor: {width: 4.0, height: 4.0}
time: {horizon: 20.0, step: 0.1}
"""

SCENARIOS = [
    # a robot and a circling cart
    HEAD + """planner: {samples: 60, min_edges: 6, seed: 1}
dynamic_obstacles:
  - {name: cart, shape: {rectangle: {width: 0.4, height: 0.2}}, motion: {circle: {center: [2, 2], radius: 1.0, period: 8.0}}}
robots:
  - {name: r, shape: {regular: {sides: 8, radius: 0.15}}, start: [0.5, 0.5, 0], goal: [3.5, 3.5, 0]}
""",
    # two robots and nothing else moving: the second one's checks take the path without repeating bodies
    HEAD + """planner: {samples: 60, min_edges: 6, seed: 1}
robots:
  - {name: a, shape: {regular: {sides: 8, radius: 0.15}}, start: [0.5, 0.5, 0], goal: [3.5, 3.5, 0]}
  - {name: b, shape: {regular: {sides: 8, radius: 0.15}}, start: [3.5, 0.5, 0], goal: [0.5, 3.5, 0]}
""",
    # a turning rectangle among a cart that comes and goes
    HEAD + """planner: {samples: 60, min_edges: 6, seed: 1}
dynamic_obstacles:
  - name: cart
    shape: {polygon: [[0, 0], [0.4, 0], [0.4, 0.2], [0.2, 0.1], [0, 0.2]]}
    motion: {waypoints: [{t: 0, pose: [2, 3.5, 0]}, {t: 5, pose: [2, 0.5, 90]}, {t: 10, pose: [2, 3.5, 0]}], repeat: true}
robots:
  - {name: r, shape: {rectangle: {width: 0.5, height: 0.2}}, start: [0.5, 0.5, 0], goal: [3.5, 3.5, 90],
     rotation: true, turn_rate: 90}
  - {name: s, shape: {polygon: [[-0.2, -0.1], [0.2, -0.1], [0.2, 0.1], [0, 0], [-0.2, 0.1]]}, start: [3.5, 0.5, 0],
     goal: [0.5, 3.5, 180], rotation: true, turn_rate: 90}
""",
    # eight robots on a lattice, with a cart: imprints on the shared roadmap
    HEAD.replace("4.0, height: 4.0", "8.0, height: 8.0") + """planner: {roadmap: {lattice: {connect: 8}}, seed: 1}
dynamic_obstacles:
  - {name: cart, shape: {rectangle: {width: 0.6, height: 0.3}}, motion: {circle: {center: [4, 4], radius: 2.0, period: 10.0}}}
robots:
""" + "".join(f"  - {{name: r{k}, shape: {{circle: {{radius: 0.3}}}}, start: [{k + 0.5}, 0.5], goal: [{7.5 - k}, 7.5]}}\n"
              for k in range(8)),
]


def warm_up() -> float:
    """Plan the warm-up scenarios (every compiled kernel runs); the seconds it took."""
    t = time.perf_counter()
    for k, text in enumerate(SCENARIOS):
        plan_scenario(parse_scenario(text, f"warm-up-{k}.yaml"), None)
    return time.perf_counter() - t


if __name__ == "__main__":
    print(f"compiled kernels ready in {warm_up():.1f} s")
