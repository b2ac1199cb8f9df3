"""Each robot's rules that its trajectory rows alone decide, and the plan's summary.

Start, goal, release, horizon, speed and turn rate from the rows; the stops of a robot with legs and the
footprints it declares; the top-level ``solved``, ``makespan`` and ``sum_of_arrival_times``.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import shapely

from ..geometry import shape_vertices
from .findings import MAX_RUNS, _Findings
from .kinematics import _check_kinematics
from .plan_format import _RobotPlan
from .poses import _fmt_pose, _interp_rows, _same_pose, _same_shape
from .report import Violation
from .tolerances import ANGLE_TOL, POSE_TOL, RATE_ABS_TOL, RATE_REL_TOL, TIME_TOL

def _final_goal(spec):
    return spec.legs[-1].goal if spec.legs else spec.goal


def _check_rows(rp: _RobotPlan, scenario, out: _Findings) -> None:
    """Start, goal, release, horizon, speed and kinematic rules, from the trajectory rows alone."""
    add = out.violations.append
    _check_start(rp, add)
    if not rp.solved:
        _check_stays_at_start(rp, add)
        return
    _check_goal(rp, scenario, add)
    _check_release(rp, add)
    if len(rp.rows) < 2:
        return
    _check_rates(rp, add)
    _check_kinematics(rp, out)


def _check_start(rp: _RobotPlan, add) -> None:
    """The first row: at t = 0, at the start pose."""
    spec, rows, name = rp.spec, rp.rows, rp.spec.name
    if abs(rows[0, 0]) > TIME_TOL:
        add(Violation(float(rows[0, 0]), name, None, "start", f"first trajectory row is at t={rows[0, 0]:.6g}, not 0"))
    if not _same_pose(rows[0, 1:], spec.start):
        add(
            Violation(
                float(rows[0, 0]), name, None, "start",
                f"first row is at {_fmt_pose(rows[0, 1:])}, the start is {_fmt_pose(spec.start)}",
            )
        )


def _check_stays_at_start(rp: _RobotPlan, add) -> None:
    """An unsolved robot's rows must all be at its start (it is checked there)."""
    spec, rows, name = rp.spec, rp.rows, rp.spec.name
    far = [k for k in range(len(rows)) if not _same_pose(rows[k, 1:], spec.start)]
    if far:
        k = far[0]
        add(
            Violation(
                float(rows[k, 0]), name, None, "start",
                f"unsolved robot's trajectory leaves its start (row {k} at {_fmt_pose(rows[k, 1:])});"
                " it is checked at its start",
            )
        )


def _check_goal(rp: _RobotPlan, scenario, add) -> None:
    """The last row: at the final goal, at ``arrival_time``, not after the horizon."""
    spec, rows, name = rp.spec, rp.rows, rp.spec.name
    goal = _final_goal(spec)
    if not _same_pose(rows[-1, 1:], goal):
        add(
            Violation(
                float(rows[-1, 0]), name, None, "goal",
                f"last row is at {_fmt_pose(rows[-1, 1:])}, the goal is {_fmt_pose(goal)}",
            )
        )
    if abs(rows[-1, 0] - rp.arrival) > TIME_TOL:
        add(
            Violation(
                float(rows[-1, 0]), name, None, "goal",
                f"last row is at t={rows[-1, 0]:.6g} but arrival_time is {rp.arrival:.6g}",
            )
        )
    end = max(rp.arrival, float(rows[-1, 0]))
    if end > scenario.time.horizon + TIME_TOL:
        detail = f"arrives at t={end:.3f}, after the horizon {scenario.time.horizon:g}"
        add(Violation(end, name, None, "horizon", detail))


def _check_release(rp: _RobotPlan, add) -> None:
    """The pose must stay at the first row's until the release time."""
    spec, rows, name = rp.spec, rp.rows, rp.spec.name
    moved = np.flatnonzero(
        (np.hypot(rows[:, 1] - rows[0, 1], rows[:, 2] - rows[0, 2]) > POSE_TOL)
        | (np.abs(rows[:, 3] - rows[0, 3]) > ANGLE_TOL)
    )
    if len(moved):
        depart = float(rows[moved[0] - 1, 0])
        if depart < spec.release - TIME_TOL:
            add(
                Violation(
                    depart, name, None, "release",
                    f"starts moving at t={depart:.3f}, before its release at t={spec.release:g}",
                )
            )


def _check_rates(rp: _RobotPlan, add) -> None:
    """Row to row: no motion in zero time, speed and turn rate within the limits (no turning without rotation)."""
    spec, rows = rp.spec, rp.rows
    seg_dt = np.diff(rows[:, 0])
    dist = np.hypot(np.diff(rows[:, 1]), np.diff(rows[:, 2]))
    turn = np.abs(np.diff(rows[:, 3]))
    report = functools.partial(_report_segments, add, spec.name, rows)

    jump = (seg_dt <= 0) & ((dist > POSE_TOL) | (turn > ANGLE_TOL))
    report(jump, "moves in zero time (rows with equal t), by up to", np.maximum(dist, turn), " m or °")
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.where(seg_dt > 0, dist / np.where(seg_dt > 0, seg_dt, 1.0), 0.0)
        w = np.where(seg_dt > 0, turn / np.where(seg_dt > 0, seg_dt, 1.0), 0.0)
    vlim = spec.speed * (1 + RATE_REL_TOL) + RATE_ABS_TOL
    report(v > vlim, f"speed above the limit {spec.speed:g} m/s: up to", v, " m/s")
    if spec.rotation:
        wlim = spec.turn_rate * (1 + RATE_REL_TOL) + RATE_ABS_TOL
        report(w > wlim, f"turn rate above the limit {spec.turn_rate:g} deg/s: up to", w, " deg/s")
    else:
        report(turn > ANGLE_TOL, "heading changes with rotation false, by up to", turn, "°")


def _report_segments(add, name: str, rows: np.ndarray, mask, label: str, values, unit: str) -> None:
    """``speed`` violations for the row segments in ``mask``: the first MAX_RUNS stretches, then a count."""
    seg_t = rows[:-1, 0]
    idx = np.flatnonzero(mask)
    if not len(idx):
        return
    for lo, hi in _Findings._runs(idx)[:MAX_RUNS]:
        a, b = idx[lo], idx[hi] + 1
        vmax = float(np.max(values[idx[lo : hi + 1]]))
        rng = f"row {a}->{b}" if hi == lo else f"rows {a}->{b}"
        add(
            Violation(
                float(seg_t[a]), name, None, "speed",
                f"{label} {vmax:.6g}{unit} ({rng}, t={seg_t[a]:.3f} to {rows[b, 0]:.3f})",
            )
        )
    n_runs = len(_Findings._runs(idx))
    if n_runs > MAX_RUNS:
        detail = f"{label}: {n_runs - MAX_RUNS} more stretch(es) not listed"
        add(Violation(float(seg_t[idx[-1]]), name, None, "speed", detail))


def _visit_stops(rp: _RobotPlan):
    """For each leg: (arrival, honoured, problem). Stops after a missed one are not searched."""
    spec, rows = rp.spec, rp.rows
    out = []
    if not spec.legs or not rp.solved:
        return out
    earliest = float(rows[0, 0])
    use_plan = rp.stops is not None and len(rp.stops) == len(spec.legs)
    for k, leg in enumerate(spec.legs):
        arrival = None
        if use_plan and rp.stops[k] is not None:
            arrival = rp.stops[k]
            here = _interp_rows(rows, np.array([arrival]))[0]
            if arrival < earliest - TIME_TOL or not _same_pose(here, leg.goal):
                out.append((arrival, False, f"is at {_fmt_pose(here)} at the stop's arrival_time t={arrival:.3f},"
                            f" not at stop {k} {_fmt_pose(leg.goal)}"))
                return out
        else:
            at = [
                j for j in range(len(rows))
                if rows[j, 0] >= earliest - TIME_TOL and _same_pose(rows[j, 1:], leg.goal)
            ]
            if not at:
                out.append((earliest, False, f"never reaches stop {k} {_fmt_pose(leg.goal)}"))
                return out
            arrival = float(rows[at[0], 0])
        end = arrival + leg.dwell
        window = rows[(rows[:, 0] > arrival) & (rows[:, 0] < end)]
        poses = np.vstack([window[:, 1:], _interp_rows(rows, np.array([end]))])
        left = [p for p in poses if not _same_pose(p, leg.goal)]
        if left:
            out.append((arrival, False, f"leaves stop {k} {_fmt_pose(leg.goal)} before its {leg.dwell:g} s dwell ends"
                        f" (arrived t={arrival:.3f})"))
            return out
        out.append((arrival, True, None))
        earliest = end
    return out


def _check_stops(rp: _RobotPlan, out: _Findings) -> list[float]:
    """Report missed stops and return the footprint switch times (end of each honoured dwell)."""
    switches = []
    for k, (arrival, ok, problem) in enumerate(_visit_stops(rp)):
        if not ok:
            out.violations.append(Violation(float(arrival), rp.spec.name, None, "stop", problem))
            break
        switches.append(arrival + rp.spec.legs[k].dwell)
    return switches


def _expected_footprints(spec, switches: list) -> list:
    """``[(from, shape)]`` the scenario prescribes, given the end times of the honoured dwells."""
    out, shape = [], spec.shape
    for leg, t in zip(spec.legs or [], switches):
        shape = leg.shape if leg.shape is not None else shape
        out.append((t, shape))
    return out


def _check_footprints(rp: _RobotPlan, shapes: list, which: np.ndarray, switches: list, times, out: _Findings):
    """The declared footprint must be the scenario's: the robot shape, then each stop's from the end of its dwell."""
    spec = rp.spec
    expected = [spec.shape]
    for leg in spec.legs or []:
        expected.append(leg.shape if leg.shape is not None else expected[-1])
    body = lambda sh: shapely.polygons(shape_vertices(sh))  # noqa: E731
    have = [body(s) for s in shapes]
    want = [body(s) for s in expected]
    match = np.array([[_same_shape(h, w) for w in want] for h in have], dtype=bool)
    if match.all():
        return
    sw = np.asarray(switches, dtype=float)
    e_lo = np.searchsorted(sw, times - TIME_TOL, side="right")
    e_hi = np.searchsorted(sw, times + TIME_TOL, side="right")
    bad = np.flatnonzero(~(match[which, e_lo] | match[which, e_hi]))
    what = "declared footprint is not the one the scenario gives (robot shape, then each stop's after its dwell)"
    out.valued_hit("footprint", spec.name, None, bad, np.zeros(len(bad)), what)


def _check_summary(plan: dict, plans: list[_RobotPlan], out: _Findings) -> None:
    """Top-level ``solved``, ``makespan`` and ``sum_of_arrival_times`` against the robots' entries."""
    all_solved = all(rp.solved for rp in plans)
    add = out.violations.append
    if "solved" in plan and plan["solved"] != all_solved:
        add(Violation(0.0, "plan", None, "summary",
                      f"solved is {str(plan['solved']).lower()} but"
                      f" {'every' if all_solved else 'not every'} robot is solved"))
    arrivals = [rp.arrival for rp in plans]
    for key, value in (("makespan", max(arrivals) if all_solved else None),
                       ("sum_of_arrival_times", math.fsum(arrivals) if all_solved else None)):
        if key not in plan:
            continue
        got = plan[key]
        if value is None:
            if got is not None:
                detail = f"{key} is {got:g} but should be null (a robot is unsolved)"
                add(Violation(0.0, "plan", None, "summary", detail))
        elif got is None or abs(got - value) > 1e-6 * (1.0 + abs(value)):
            add(Violation(0.0, "plan", None, "summary",
                          f"{key} is {'null' if got is None else f'{got:g}'},"
                          f" the robots' arrival times give {value:g}"))
