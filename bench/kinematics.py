"""Planning time and arrivals with differential drive and acceleration against holonomic robots (issue #24).

For each shipped scenario (``scenarios/*.yaml``) and the ``make bench`` hall (``bench/run.py``'s, N robots), plans:

* ``holonomic``: the scenario as it is;
* ``kinematic``: every robot with ``rotation: true`` made ``kinematics: differential``, and every robot given
  ``acceleration`` and (with rotation) ``angular_acceleration``; for the hall, whose robots do not rotate,
  ``holonomic+rot`` (rotation on, today's model) is planned too, and every robot of ``kinematic`` gets rotation
  (a differential robot turns to change direction). The horizon is tripled in ``kinematic`` (robots that stop
  after every move arrive later); the search's time cap keeps it from costing time by itself.

Prints, per case, the planning time (``plan_scenario`` less its roadmaps' time), solved robots and sum of
arrivals, and the time ratio to holonomic. One run each (the machine is shared): read ratios near 1 as equal;
``--cpu`` times the process's CPU instead of the wall clock (less swayed by other work on the machine; the
roadmaps' time taken off is still the planner's wall-clock count).

Usage, from the repository root::

    .venv/bin/python bench/kinematics.py [--hall 25] [--accel 1.0] [--angular 180] [--only NAME] [--cpu]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from swarmplan_cli.fleet import plan_scenario  # noqa: E402
from swarmplan_cli.scenario import parse_scenario  # noqa: E402


def kinematic(data: dict, accel: float, angular: float, all_rotate: bool = False) -> dict:
    """The scenario mapping with differential drive and accelerations (see the module's docstring)."""
    out = yaml.safe_load(yaml.safe_dump(data))
    out["time"]["horizon"] = 3 * float(out["time"]["horizon"])
    for robot in out["robots"]:
        if all_rotate:
            robot["rotation"] = True
        if robot.get("rotation"):
            robot["kinematics"] = "differential"
            if angular > 0:
                robot["angular_acceleration"] = angular
        if accel > 0:
            robot["acceleration"] = accel
    out.pop("expect", None)
    return out


def rotating(data: dict) -> dict:
    out = yaml.safe_load(yaml.safe_dump(data))
    for robot in out["robots"]:
        robot["rotation"] = True
    return out


CLOCK = [time.perf_counter]  # time.process_time with --cpu


def timed(data: dict, name: str) -> tuple:
    """``(seconds, solved, robots, sum of arrivals)`` of planning ``data``, its roadmaps' time left out."""
    sc = parse_scenario(yaml.safe_dump(data, sort_keys=False), f"{name}.yaml")
    clock = CLOCK[0]
    t = clock()
    fleet = plan_scenario(sc, None)
    dt = clock() - t - fleet.timing.get("roadmap_s", 0.0)
    arr = [r.arrival for r in fleet.robots if r.solved]
    return dt, len(arr), len(fleet.robots), sum(arr)


def row(name: str, variant: str, res: tuple, base: float | None) -> None:
    dt, solved, n, flow = res
    ratio = "" if base is None else f"{dt / base:7.2f}x"
    print(f"{name:28s} {variant:14s} {dt:8.2f} {solved:4d}/{n:<3d} {flow:9.2f} {ratio}", flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hall", type=int, default=25, help="robots in the hall (0: no hall)")
    ap.add_argument("--accel", type=float, default=1.0, help="m/s^2 (0: none, differential drive alone)")
    ap.add_argument("--angular", type=float, default=180.0, help="deg/s^2 (0: none)")
    ap.add_argument("--only", default=None, help="only the scenario of this name")
    ap.add_argument("--cpu", action="store_true", help="the process's CPU time, not the wall clock")
    args = ap.parse_args(argv)
    if args.cpu:
        CLOCK[0] = time.process_time
    timed(yaml.safe_load((REPO / "scenarios" / "paper-case-1.yaml").read_text()), "warm-up")  # compiled kernels
    print(f"{'case':28s} {'variant':14s} {'plan s':>8} {'solved':>7} {'sum arr':>9} ratio")
    cases = []
    for path in sorted((REPO / "scenarios").glob("*.yaml")):
        data = yaml.safe_load(path.read_text())
        if any(r.get("kinematics") or r.get("acceleration") for r in data["robots"]):
            continue  # already kinematic (diff-drive-cell)
        cases.append((path.stem, data, False))
    if args.hall:
        import run  # noqa: E402  (bench/run.py: its hall is made from YAML text, kept here)

        texts = []
        parse = run.parse_scenario
        run.parse_scenario = lambda text, name: texts.append(text) or parse(text, name)
        run.hall(args.hall)
        run.parse_scenario = parse
        cases.append((f"hall-{args.hall}", yaml.safe_load(texts[0]), True))
    for name, data, all_rotate in cases:
        if args.only and name != args.only:
            continue
        base = timed(data, name)
        row(name, "holonomic", base, None)
        if all_rotate:
            row(name, "holonomic+rot", timed(rotating(data), name), base[0])
        row(name, "kinematic", timed(kinematic(data, args.accel, args.angular, all_rotate), name), base[0])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
