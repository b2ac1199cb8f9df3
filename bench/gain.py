"""Straight moves against roadmap moves on the shipped scenarios (`make bench-gain`): arrivals and planning time.

Every scenario of scenarios/ is planned twice in one process, with ``planner.moves: roadmap`` (the roadmap's
edges only) and with ``any-angle`` (the default), interleaved so that the machine's load touches both alike;
each robot's arrival (or done time with legs) is listed with both, and the planning time (intervals plus
search, summed over robots) of both. Issue #20's targets: no arrival later with straight moves, and at most
2 x the planning time of roadmap moves for one robot on a paper-size case.

Usage: python bench/gain.py [--only NAME,...] [--repeat 3]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from swarmplan_cli.fleet import plan_scenario  # noqa: E402
from swarmplan_cli.roadmap import RoadmapCache  # noqa: E402
from swarmplan_cli.scenario import load_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _plan(sc, moves: str, cache):
    sc = sc.model_copy(update={"planner": sc.planner.model_copy(update={"moves": moves})})
    t0 = time.perf_counter()
    fleet = plan_scenario(sc, cache)
    wall = time.perf_counter() - t0
    work = sum(r.stats.get("intervals_s", 0.0) + r.stats.get("search_s", 0.0) for r in fleet.robots)
    return fleet, work, wall


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="", help="comma-separated scenario names (file stems)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each; the fastest time is kept")
    args = ap.parse_args(argv)
    only = {s for s in args.only.split(",") if s}
    cache = RoadmapCache(ROOT / "outputs" / "roadmaps")
    rows, gains, later = [], [], 0
    print(f"{'scenario':26} {'robot':12} {'roadmap s':>10} {'any-angle s':>11} {'gain':>7}")
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        if only and path.stem not in only:
            continue
        sc = load_scenario(path)
        best = {}
        for _ in range(max(1, args.repeat)):
            for moves in ("roadmap", "any-angle"):  # interleaved
                fleet, work, _ = _plan(sc, moves, cache)
                if moves not in best or work < best[moves][1]:
                    best[moves] = (fleet, work)
        plain, straight = best["roadmap"][0], best["any-angle"][0]
        by_name = {r.name: r for r in straight.robots}
        for a in plain.robots:
            b = by_name[a.name]
            ta, tb = a.arrival, b.arrival
            if ta is None or tb is None:
                print(f"{path.stem:26} {a.name:12} {_s(ta):>10} {_s(tb):>11} {'-':>7}")
                continue
            gain = 1.0 - tb / ta if ta > 0 else 0.0
            later += tb > ta + 1e-9
            gains.append(gain)
            print(f"{path.stem:26} {a.name:12} {ta:10.3f} {tb:11.3f} {100 * gain:6.2f}%")
        rows.append((path.stem, best["roadmap"][1], best["any-angle"][1]))
    print(f"\n{'scenario':26} {'roadmap s':>10} {'any-angle s':>11} {'ratio':>7}   (intervals + search, fastest of "
          f"{args.repeat})")
    for name, ta, tb in rows:
        print(f"{name:26} {ta:10.3f} {tb:11.3f} {tb / ta if ta else float('nan'):7.2f}")
    if gains:
        print(f"\nmean gain {100 * float(np.mean(gains)):.2f}% over {len(gains)} robots; later arrivals: {later}")
    return 0


def _s(t) -> str:
    return "-" if t is None else f"{t:.3f}"


if __name__ == "__main__":
    raise SystemExit(main())
