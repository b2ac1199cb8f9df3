"""Needless turning of rotating robots (issue #24, `make bench-turning`): a machining cell of 20 carts.

The cell: a 20 x 15 m floor with machines, a forklift looping round the middle and a part on a press that
grows; 20 rotating 1.0 x 0.6 m carts (speed 1 m/s, ``turn_rate`` 60 deg/s) from stations on the west and
south walls to stations at the machines, PRM over (x, y, theta) with any-angle moves (the defaults).

Reported per cart, from its planned trajectory: total turning (the sum of |dtheta| over its rows, whose
headings are unwrapped so each row turns the short way) and turning beyond what its start and goal headings
need (total minus ``|angle_delta(start, goal)|``, headings compared modulo 360); median and max over the
carts. Then each cart whose start and goal headings agree is planned alone in the cell (forklift and part
still there) at ``turn_rate`` 60 and 10: its arrival at both and the ratio.

Targets: median turning beyond need <= 45 deg, no cart over 360 deg in all; a slow turner within 10 % of a
fast one where turning is not needed to fit.

``--cell bars`` plans a second cell instead: six long bars (1.6 x 0.4 m) through the one door of a wall, past
a shuttle (a new user's case, where bars turned 378-801 degrees where none is needed).

Usage: python bench/turning.py [--cell machining|bars] [--write cell.yaml] [--carts 20] [--samples 1500] [--seed 3] [--no-alone]
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from swarmplan_cli.fleet import plan_scenario  # noqa: E402
from swarmplan_cli.geometry import angle_delta  # noqa: E402
from swarmplan_cli.scenario import Scenario  # noqa: E402

CART = {"rectangle": {"width": 1.0, "height": 0.6}}
MACHINES = [  # name, centre, width, height, rotation
    ("lathe-1", (6.0, 11.5), 2.4, 1.4, 0), ("lathe-2", (10.0, 11.5), 2.4, 1.4, 0),
    ("mill-1", (14.0, 11.5), 2.0, 1.6, 0), ("mill-2", (6.0, 4.0), 2.0, 1.6, 0),
    ("grinder", (10.0, 4.0), 1.8, 1.2, 0), ("wash", (14.0, 4.0), 2.2, 1.2, 0),
    ("rack-east", (19.6, 7.5), 0.8, 5.0, 0), ("pillar", (10.0, 7.5), 0.5, 0.5, 0),
]


def cell(carts: int = 20, samples: int = 1500, seed: int = 3) -> dict:
    """The machining cell as a scenario mapping (carts drawn with ``numpy.random.default_rng(seed)``)."""
    rng = np.random.default_rng(seed)
    statics = [{"name": n, "shape": {"rectangle": {"width": w, "height": h}}, "pose": [c[0], c[1], r]}
               for n, c, w, h, r in MACHINES]
    # the forklift drives a loop round the aisle, turning on the spot at its corners
    loop = [(0.0, [2.5, 6.8, 0]), (14.3, [16.8, 6.8, 0]), (15.3, [16.8, 6.8, 90]), (17.1, [16.8, 8.6, 90]),
            (18.1, [16.8, 8.6, 180]), (32.4, [2.5, 8.6, 180]), (33.4, [2.5, 8.6, 270]), (35.2, [2.5, 6.8, 270]),
            (36.2, [2.5, 6.8, 360])]
    dynamics = [
        {"name": "forklift", "shape": {"rectangle": {"width": 1.8, "height": 0.9}},
         "motion": {"waypoints": [{"t": t, "pose": p} for t, p in loop], "repeat": True}},
        {"name": "part", "shape": {"rectangle": {"width": 1.2, "height": 0.8}},
         "motion": {"waypoints": [{"t": 0.0, "pose": [10.0, 13.6, 0]}]},
         "scale": [{"t": 0.0, "value": 0.5}, {"t": 20.0, "value": [2.0, 1.0]}]},
    ]
    # stations: west wall and south wall (starts), fronts of the machines (goals)
    starts = [[0.8, 1.5 + 1.3 * k] for k in range(10)] + [[2.2 + 1.6 * k, 0.7] for k in range(10)]
    goals = []
    for _, (cx, cy), w, h, _ in MACHINES[:6]:
        side = -1 if cy > 7.5 else 1  # the side facing the aisle
        for dx in (-0.7, 0.7):
            goals.append([cx + dx, cy + side * (h / 2 + 0.75)])
    goals += [[18.4, 5.6], [18.4, 6.9], [18.4, 8.2], [18.4, 9.5], [12.0, 14.2], [8.0, 14.2], [4.0, 14.2],
              [2.0, 14.2]]
    order_s, order_g = rng.permutation(len(starts))[:carts], rng.permutation(len(goals))[:carts]
    robots = []
    for k in range(carts):
        s, g = starts[order_s[k]], goals[order_g[k]]
        th_s = float(rng.choice([0, 90, 180, -90]))
        th_g = th_s if k % 2 == 0 else float(rng.choice([0, 90, 180, -90]))  # half keep their heading
        robots.append({"name": f"cart{k:02d}", "shape": CART, "start": [s[0], s[1], th_s],
                       "goal": [g[0], g[1], th_g], "speed": 1.0, "rotation": True, "turn_rate": 60.0})
    return {"version": 1, "name": "turning-cell",
            "description": "Issue #24's machining cell: rotating carts, a looping forklift, a growing part.",
            "floor": {"width": 20.0, "height": 15.0}, "time": {"horizon": 120.0, "step": 0.05},
            "planner": {"samples": samples, "min_edges": 8, "dilation": 0.05, "seed": 1},
            "static_obstacles": statics, "dynamic_obstacles": dynamics, "robots": robots}


def bars(count: int = 6, samples: int = 900) -> dict:
    """A new user's cell of issue #24 as a scenario mapping: ``count`` long bars (1.6 x 0.4 m, rotating,
    ``turn_rate`` 60) cross a 12 x 10 m cell through the one 1.5 m door of a wall, the west side's bars to the
    east side's stations in reverse order, past a shuttle that drives up and down the east half; start and goal
    headings are 0 (along the wall's normal, the heading the door lets through)."""
    walls = [("wall-a", 1.75, 3.5), ("wall-b", 5.0, 2.6), ("wall-c", 8.9, 2.2)]
    ys = np.linspace(1.0, 9.0, count)
    return {"version": 1, "name": "bars-cell",
            "description": "Long bars cross a cell through one door past a shuttle (issue #24, turning).",
            "floor": {"width": 12.0, "height": 10.0}, "time": {"horizon": 90.0, "step": 0.05},
            "planner": {"samples": samples, "min_edges": 6, "dilation": 0.05, "seed": 5},
            "static_obstacles": [{"name": n, "shape": {"rectangle": {"width": 0.3, "height": h}}, "pose": [6.0, y, 0]}
                                 for n, y, h in walls],
            "dynamic_obstacles": [{"name": "shuttle", "shape": {"rectangle": {"width": 0.8, "height": 0.6}},
                                   "motion": {"waypoints": [{"t": 0.0, "pose": [8.5, 0.6, 90]},
                                                            {"t": 10.0, "pose": [8.5, 9.4, 90]},
                                                            {"t": 20.0, "pose": [8.5, 0.6, 90]}], "repeat": True}}],
            "robots": [{"name": f"bar-{k + 1}", "shape": {"rectangle": {"width": 1.6, "height": 0.4}},
                        "start": [1.5, float(ys[k]), 0.0], "goal": [10.5, float(ys[count - 1 - k]), 0.0],
                        "rotation": True, "turn_rate": 60.0, "speed": 0.8} for k in range(count)]}


def turning(rows, start, goal) -> tuple[float, float]:
    """``(total turning, turning beyond |angle_delta(start, goal)|)`` of trajectory rows, in degrees."""
    th = np.asarray(rows, dtype=float)[:, 3]
    total = float(np.sum(np.abs(np.diff(th))))
    return total, total - float(abs(angle_delta(start[2], goal[2])))


def winds(rows, start, goal) -> int:
    """Whole turns the heading winds past the short way from the start's heading to the goal's."""
    th = np.asarray(rows, dtype=float)[:, 3]
    return int(round(abs((th[-1] - th[0]) - float(angle_delta(start[2], goal[2]))) / 360.0))


def fleet_figures(data: dict) -> dict:
    """Plan the fleet; per-cart turning and the summary figures."""
    sc = Scenario.model_validate(data)
    t0 = time.perf_counter()
    fleet = plan_scenario(sc, None)
    wall = time.perf_counter() - t0
    spec = {r["name"]: r for r in data["robots"]}
    per = []
    for r in fleet.robots:
        if r.solved:
            tot, beyond = turning(r.trajectory, spec[r.name]["start"], spec[r.name]["goal"])
            per.append((r.name, tot, beyond, r.arrival, float(r.trajectory[-1][3]),
                        winds(r.trajectory, spec[r.name]["start"], spec[r.name]["goal"])))
    tot = np.array([p[1] for p in per]) if per else np.zeros(1)
    beyond = np.array([p[2] for p in per]) if per else np.zeros(1)
    work = sum(r.stats.get(k, 0.0) for r in fleet.robots for k in ("attach_s", "intervals_s", "search_s"))
    return {"per": per, "solved": sum(r.solved for r in fleet.robots), "n": len(fleet.robots), "wall": wall,
            "work": work,
            "median_total": float(np.median(tot)), "max_total": float(np.max(tot)),
            "median_beyond": float(np.median(beyond)), "max_beyond": float(np.max(beyond)),
            "sum_arrival": sum(p[3] for p in per)}


def alone(data: dict, name: str, rate: float):
    """Arrival and turning of one cart planned alone in the cell at ``turn_rate`` ``rate``."""
    one = copy.deepcopy(data)
    robot = next(r for r in one["robots"] if r["name"] == name)
    robot["turn_rate"] = float(rate)
    one["robots"] = [robot]
    r = plan_scenario(Scenario.model_validate(one), None).robots[0]
    if not r.solved:
        return None, None
    return r.arrival, turning(r.trajectory, robot["start"], robot["goal"])[0]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cell", choices=("machining", "bars"), default="machining",
                    help="machining: the 20-cart cell; bars: six long bars through one door")
    ap.add_argument("--carts", type=int, default=20)
    ap.add_argument("--samples", type=int, default=1500)
    ap.add_argument("--seed", type=int, default=3, help="seed of the carts' stations and headings")
    ap.add_argument("--write", default="", help="write the cell scenario as YAML to this file")
    ap.add_argument("--no-alone", action="store_true", help="skip the slow-against-fast turner runs")
    ap.add_argument("--alone", type=int, default=4, help="carts with equal start and goal headings planned alone")
    args = ap.parse_args(argv)
    data = cell(args.carts, args.samples, args.seed) if args.cell == "machining" else bars()
    if args.write:
        import yaml

        Path(args.write).write_text(yaml.safe_dump(data, sort_keys=False))
    f = fleet_figures(data)
    print(f"fleet: {f['solved']}/{f['n']} solved, {f['wall']:.1f} s wall ({f['work']:.1f} s attaching, intervals and "
          f"search, summed over robots), sum of arrivals {f['sum_arrival']:.2f} s")
    print(f"{'cart':8} {'turn deg':>9} {'beyond':>8} {'arrival':>8} {'last th':>8} {'winds':>6}")
    for name, tot, beyond, arr, last, wound in f["per"]:
        print(f"{name:8} {tot:9.1f} {beyond:8.1f} {arr:8.2f} {last:8.1f} {wound:6d}")
    print(f"carts over 360 deg in all: {sum(p[1] > 360.0 for p in f['per'])}; "
          f"winding a whole turn past the short way: {sum(p[5] > 0 for p in f['per'])}")
    print(f"turning in all: median {f['median_total']:.1f} deg, max {f['max_total']:.1f} deg (target: max <= 360)")
    print(f"beyond need:    median {f['median_beyond']:.1f} deg, max {f['max_beyond']:.1f} deg (target: median <= 45)")
    if not args.no_alone:
        same = [r["name"] for r in data["robots"] if r["start"][2] == r["goal"][2]][:args.alone]
        print(f"{'alone':8} {'60 deg/s':>9} {'turn':>7} {'10 deg/s':>9} {'turn':>7} {'ratio':>6}")
        for name in same:
            (fast, tf), (slow, ts) = alone(data, name, 60.0), alone(data, name, 10.0)
            if fast is None or slow is None:
                print(f"{name:8} {'-' if fast is None else f'{fast:9.2f}'} {'-' if slow is None else f'{slow:9.2f}'}")
                continue
            print(f"{name:8} {fast:9.2f} {tf:7.1f} {slow:9.2f} {ts:7.1f} {slow / fast:6.3f}  (target <= 1.10)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
