"""What comes after the horizon: robots parked where a moving obstacle passes again once the plan has ended.

A plan is checked up to ``time.horizon``; a robot whose goal lies on a repeating cart's loop may arrive between
two of its passes, with the next one after the horizon. The plan is then valid as stated and yet the robot is
in the cart's way a little later. And a goal the cart sweeps again and again before the horizon can only be
reached after its last pass before the horizon (the goal must stay free from the arrival on), so the arrival
follows the horizon. :func:`parking_warnings` finds such robots, so that ``run`` can say so.
"""

from __future__ import annotations

import numpy as np

from ..geometry import shape_vertices
from ..safety import INF, ObstacleSet, merge_intervals
from .bodies import footprint_schedule, obstacle_bodies

__all__ = ["parking_warnings"]

NEAR = 1e-9  # s: runs of a body that begin this close together begin together


def _moves_until(motion, horizon: float) -> float:
    """Until when after ``horizon`` the body is looked at: one lap more for one that repeats, until it settles
    for one that does not; never past twice the horizon (a body that moves on for ever, as on a circle)."""
    rep = motion.period()
    until = horizon + rep[0] + rep[1] if rep is not None else max(motion.path.settles(), motion.scale.settles())
    return float(min(max(until, horizon), 2.0 * horizon))


def _goal_of(robot, plan):
    """``(x, y, theta)`` and footprint vertices where the robot parks: its last row when planned, else its goal."""
    if plan.solved and plan.trajectory:
        return np.asarray(plan.trajectory[-1][1:4], dtype=float), shape_vertices(footprint_schedule(robot, plan)[-1][1])
    shape = robot.shape
    for leg in robot.legs or ():
        shape = leg.shape if leg.shape is not None else shape
    goal = robot.goal if robot.goal is not None else robot.legs[-1].goal
    return np.asarray(goal, dtype=float), shape_vertices(shape)


def _passes_per_period(lo: np.ndarray, rep, until: float) -> int:
    """How many runs of a repeating body begin in one whole period (the last one looked at, fully inside)."""
    start, period = rep
    laps = int(np.floor((until - start) / period - 1e-9))
    if laps < 1:
        return max(int(np.sum(lo >= start)), 1)
    a = start + (laps - 1) * period
    return max(int(np.sum((lo >= a - NEAR) & (lo < a + period - NEAR))), 1)


def _every(period: float, passes: int) -> str:
    times = "" if passes == 1 else f"{passes} times "
    return f"{times}every {period:.1f} s"


def parking_warnings(scenario, robots, plans) -> list[str]:
    """One message per robot whose goal a moving obstacle comes back to: again and again, or after the horizon.

    Parameters
    ----------
    scenario : scenario.Scenario
    robots : list of scenario.Robot
        The robots of ``plans``, in their order.
    plans : list of RobotPlan

    Returns
    -------
    list of str
        For a goal that a repeating obstacle passes at least twice before the horizon (planned or not):
        ``"<robot>'s goal (x, y) is swept by <obstacle> again and again (every <P> s, a repeating motion): ..."``,
        saying that the arrival then follows the horizon. Else, for a planned robot that a moving obstacle meets
        where it parks after the horizon: ``"<robot> parks at (x, y) where <obstacle> comes at <t> s, after the
        horizon (<H> s) ..."``. Empty when no moving obstacle moves after the horizon.
    """
    horizon, margin = scenario.time.horizon, scenario.planner.margin
    bodies = obstacle_bodies(scenario)
    until = max((_moves_until(b.motion, horizon) for b in bodies), default=horizon)
    if until <= horizon:
        return []
    later = ObstacleSet(until, scenario.time.step)
    for body in bodies:
        later.add(body)
    periods = [b.motion.period() for b in bodies]
    by_shape: dict[bytes, list] = {}
    for robot, plan in zip(robots, plans):
        if plan.solved and not plan.trajectory:
            continue
        pose, verts = _goal_of(robot, plan)
        by_shape.setdefault(verts.tobytes(), [verts, []])[1].append((robot, plan, pose))
    names = np.asarray(later.names, dtype=object).astype(str)
    out = []
    for verts, group in by_shape.values():
        poses = np.array([pose for _, _, pose in group], dtype=float)
        q, p, _, _ = later.sweeps(verts, poses[:, :2], poses[:, :2], poses[:, 2], margin)
        if not len(q):
            continue
        t0, t1 = later.spans(p)
        who = later.body_of(p)
        key = q * len(names) + who  # one run list per (robot, obstacle)
        ptr, lo, hi = merge_intervals(key, t0, t1, len(group) * len(names))
        for k in range(len(group) * len(names)):
            if ptr[k] == ptr[k + 1]:
                continue
            robot, plan, pose = group[k // len(names)]
            ob, rep = names[k % len(names)], periods[k % len(names)]
            run_lo, run_hi = lo[ptr[k]:ptr[k + 1]], hi[ptr[k]:ptr[k + 1]]
            x, y = pose[:2]
            arrival = plan.trajectory[-1][0] if plan.solved else None
            # a pass begins after the arrival: its pieces, cut on another grid than the planner's, may start up to
            # a step early; the plan keeps the goal free up to the horizon, so it begins past it
            later_runs = run_lo[run_lo > arrival] if arrival is not None else run_lo[:0]
            before = (run_lo < horizon) & (run_hi > (rep[0] if rep else INF))
            if rep is not None and np.sum(run_lo < horizon) >= 2 and np.any(before) and np.any(run_hi < horizon):
                said = (f"{robot.name}'s goal ({x:.2f}, {y:.2f}) is swept by {ob} again and again"
                        f" ({_every(rep[1], _passes_per_period(run_lo, rep, until))}, a repeating motion); the goal"
                        f" must stay free from the arrival to the horizon ({horizon:g} s), so {robot.name} can"
                        f" arrive only after {ob}'s last pass before it")
                if arrival is None:
                    out.append(said + f"; {robot.name} is not planned (its reason says why)")
                    continue
                said += f": at {arrival:.2f} s, after waiting {max(plan.wait_time, 0.0):.2f} s"
                if len(later_runs):
                    said += (f"; {ob} comes again at {max(float(later_runs.min()), horizon):.2f} s, after the"
                             " horizon, where the plan no longer holds")
                out.append(said + f" (a goal off {ob}'s track avoids this)")
            elif len(later_runs):
                out.append(f"{robot.name} parks at ({x:.2f}, {y:.2f}) where {ob} comes at "
                           f"{max(float(later_runs.min()), horizon):.2f} s, after the horizon ({horizon:g} s): the plan"
                           " holds only up to the horizon (a longer time.horizon plans past it)")
    return sorted(out)
