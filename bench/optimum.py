"""Path lengths against the exact continuous optimum (`make bench-optimum`): the baseline of issue #20.

For every scenario in scenarios/ with its moving obstacles removed, and for seeded random static layouts,
each robot is planned by swarmplan (``plan_scenario``), once with the whole fleet and once alone on the floor,
and its exact shortest path (``check.exact_shortest_path``: a translating robot at its start heading, alone,
among the static obstacles grown by the dilation) is computed. The table gives plan.json's ``path_length``
of the robot alone and in the fleet, the exact length, and the ratio alone / exact (the fleet's ratio too):
#20's target is a ratio of at most 1.01 on static cases.

Robots with legs are skipped (the reference knows one start and one goal). A robot with ``rotation: true``
is planned with rotation off when its goal heading is its start heading (flagged ``rot-off``), and skipped
otherwise. A robot with no exact path (start and goal not connected) is listed with ``inf``.

Usage: python bench/optimum.py [--random 20] [--seed 1] [--cache-dir outputs/roadmaps] [--only NAME,...]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from swarmplan_cli.check import exact_shortest_path  # noqa: E402
from swarmplan_cli.fleet import plan_scenario  # noqa: E402
from swarmplan_cli.roadmap import RoadmapCache  # noqa: E402
from swarmplan_cli.scenario import ScenarioError, parse_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _same_heading(a, b) -> bool:
    ta = a[2] if len(a) > 2 else 0.0
    tb = b[2] if len(b) > 2 else 0.0
    return abs(((tb - ta) + 180.0) % 360.0 - 180.0) < 1e-9


def static_variant(data: dict) -> tuple[dict, list[tuple[str, str]]]:
    """The scenario's data without moving obstacles, expect block or unfit robots; and the robots left out or changed."""
    data = dict(data)
    data.pop("dynamic_obstacles", None)
    data.pop("expect", None)
    robots, flags = [], []
    for r in data.get("robots", []):
        r = dict(r)
        if r.get("legs"):
            flags.append((r["name"], "skipped: legs"))
            continue
        if r.get("rotation"):
            if not _same_heading(r["start"], r["goal"]):
                flags.append((r["name"], "skipped: rotation and a turn between start and goal"))
                continue
            r["rotation"] = False
            flags.append((r["name"], "rot-off"))
        robots.append(r)
    data["robots"] = robots
    data.pop("capacity", None)  # a capacity study's fleet names robots that planning one alone leaves out
    return data, flags


def _lengths(sc, cache) -> dict:
    """plan.json's path_length per robot (None when not solved)."""
    fleet = plan_scenario(sc, cache)
    return {r.name: (round(r.path_length, 9) if r.solved else None) for r in fleet.robots}


def measure(source: str, data: dict, cache, flags=()) -> list[dict]:
    """One row per robot of a static scenario: fleet, alone and exact lengths."""
    flagged = dict(flags)
    sc = parse_scenario(yaml.safe_dump(data), source, base_dir=ROOT / "scenarios")
    in_fleet = _lengths(sc, cache) if len(sc.robots) > 1 else None
    rows = []
    for k, robot in enumerate(sc.robots):
        alone_data = dict(data, robots=[data["robots"][k]])
        alone = _lengths(parse_scenario(yaml.safe_dump(alone_data), source, base_dir=ROOT / "scenarios"), cache)
        exact = exact_shortest_path(sc, robot).length
        a = alone[robot.name]
        f = in_fleet[robot.name] if in_fleet is not None else a
        rows.append({
            "source": source, "robot": robot.name, "fleet": f, "alone": a, "exact": exact,
            "ratio": (a / exact) if a is not None and math.isfinite(exact) and exact > 0 else None,
            "fleet_ratio": (f / exact) if f is not None and math.isfinite(exact) and exact > 0 else None,
            "flag": flagged.get(robot.name, ""),
        })
    return rows


def random_layout(rng: np.random.Generator, k: int) -> dict:
    """A seeded static layout on a 10 m x 10 m floor: 4 to 8 obstacles and one robot crossing it."""
    obstacles = []
    for i in range(int(rng.integers(4, 9))):
        x, y = rng.uniform(1.5, 8.5, 2)
        th = float(rng.uniform(0.0, 180.0))
        if rng.random() < 0.7:
            shape = {"rectangle": {"width": float(rng.uniform(0.4, 2.5)), "height": float(rng.uniform(0.3, 1.5))}}
        else:
            shape = {"regular": {"sides": int(rng.integers(3, 8)), "radius": float(rng.uniform(0.3, 1.0))}}
        obstacles.append({"name": f"o{i}", "shape": shape, "pose": [float(x), float(y), th]})
    if rng.random() < 0.6:
        foot = {"regular": {"sides": 8, "radius": float(rng.uniform(0.15, 0.4))}}
    else:
        foot = {"rectangle": {"width": float(rng.uniform(0.4, 1.0)), "height": float(rng.uniform(0.3, 0.6))}}
    corner = int(rng.integers(4))
    ends = [[0.8, 0.8], [9.2, 9.2]] if corner % 2 == 0 else [[0.8, 9.2], [9.2, 0.8]]
    if corner >= 2:
        ends = ends[::-1]
    return {
        "version": 1, "name": f"random-{k:02d}",
        "floor": {"width": 10.0, "height": 10.0},
        "time": {"horizon": 60.0, "step": 0.05},
        "planner": {"samples": 1000, "min_edges": 6, "dilation": 0.05, "seed": 1},
        "static_obstacles": obstacles,
        "robots": [{"name": "r", "shape": foot, "start": [*ends[0], 0.0], "goal": [*ends[1], 0.0]}],
    }


def random_layouts(count: int, seed: int):
    """``count`` random layouts whose start and goal are valid and connected, drawn from one seeded generator."""
    rng = np.random.default_rng(seed)
    k = 0
    while k < count:
        data = random_layout(rng, k)
        try:
            sc = parse_scenario(yaml.safe_dump(data), data["name"])
        except ScenarioError:
            continue  # a start or goal on an obstacle: draw again
        if not math.isfinite(exact_shortest_path(sc, sc.robots[0]).length):
            continue  # start and goal not connected: draw again
        yield data
        k += 1


def _fmt(v, width=8) -> str:
    if v is None:
        return "-".rjust(width)
    return (f"{v:.3f}" if math.isfinite(v) else "inf").rjust(width)


def print_table(rows: list[dict]) -> None:
    print(f"{'source':<26} {'robot':<10} {'fleet m':>8} {'alone m':>8} {'exact m':>8} {'ratio':>8} {'fleet r':>8}  note")
    for r in rows:
        print(f"{r['source']:<26} {r['robot']:<10} {_fmt(r['fleet'])} {_fmt(r['alone'])} {_fmt(r['exact'])}"
              f" {_fmt(r['ratio'])} {_fmt(r['fleet_ratio'])}  {r['flag']}")


def summary(rows: list[dict]) -> None:
    """Mean and max ratio (alone / exact) per source, random layouts as one source."""
    groups: dict[str, list[float]] = {}
    for r in rows:
        key = "random layouts" if r["source"].startswith("random-") else r["source"]
        groups.setdefault(key, [])
        if r["ratio"] is not None:
            groups[key].append(r["ratio"])
    print(f"\n{'source':<26} {'robots':>6} {'mean':>8} {'max':>8}")
    every = []
    for key, ratios in groups.items():
        every += ratios
        if ratios:
            print(f"{key:<26} {len(ratios):>6} {np.mean(ratios):8.4f} {np.max(ratios):8.4f}")
        else:
            print(f"{key:<26} {0:>6} {'-':>8} {'-':>8}")
    if every:
        print(f"{'all':<26} {len(every):>6} {np.mean(every):8.4f} {np.max(every):8.4f}")
    print("ratio: swarmplan's path_length, robot alone, over the exact optimum (#20's target: <= 1.01)")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--random", type=int, default=20, help="random static layouts (default 20)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the random layouts")
    ap.add_argument("--cache-dir", default=str(ROOT / "outputs" / "roadmaps"))
    ap.add_argument("--only", default="", help="comma-separated scenario names (default: all in scenarios/)")
    args = ap.parse_args(argv)
    cache = RoadmapCache(args.cache_dir)
    only = {s for s in args.only.split(",") if s}
    rows = []
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        if only and path.stem not in only:
            continue
        data, flags = static_variant(yaml.safe_load(path.read_text()))
        for name, why in flags:
            if why.startswith("skipped"):
                print(f"{path.stem}: {name} {why}")
        if data["robots"]:
            rows += measure(path.stem, data, cache, flags)
        else:
            print(f"{path.stem}: no robot left")
    for data in random_layouts(args.random, args.seed):
        rows += measure(data["name"], data, cache)
    print()
    print_table(rows)
    summary(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
