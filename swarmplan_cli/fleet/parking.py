"""What comes after the horizon: robots parked where a moving obstacle passes again once the plan has ended.

A plan is checked up to ``time.horizon``; a robot whose goal lies on a repeating cart's loop may arrive between
two of its passes, with the next one after the horizon. The plan is then valid as stated and yet the robot is
in the cart's way a little later. :func:`parking_warnings` finds such robots, so that ``run`` can say so.
"""

from __future__ import annotations

import numpy as np

from ..geometry import shape_vertices
from ..safety import ObstacleSet, merge_intervals
from .bodies import footprint_schedule, obstacle_bodies

__all__ = ["parking_warnings"]


def _moves_until(motion, horizon: float) -> float:
    """Until when after ``horizon`` the body is looked at: one lap more for one that repeats, until it settles
    for one that does not; never past twice the horizon (a body that moves on for ever, as on a circle)."""
    rep = motion.period()
    until = horizon + rep[0] + rep[1] if rep is not None else max(motion.path.settles(), motion.scale.settles())
    return float(min(max(until, horizon), 2.0 * horizon))


def parking_warnings(scenario, robots, plans) -> list[str]:
    """One message per planned robot that a moving obstacle meets where it parks, after the horizon.

    Parameters
    ----------
    scenario : scenario.Scenario
    robots : list of scenario.Robot
        The robots of ``plans``, in their order.
    plans : list of RobotPlan

    Returns
    -------
    list of str
        ``"<robot> parks at (x, y) where <obstacle> comes at <t> s, after the horizon (<H> s) ..."``; empty when
        no moving obstacle moves after the horizon.
    """
    horizon, margin = scenario.time.horizon, scenario.planner.margin
    bodies = obstacle_bodies(scenario)
    until = max((_moves_until(b.motion, horizon) for b in bodies), default=horizon)
    if until <= horizon:
        return []
    later = ObstacleSet(until, scenario.time.step)
    for body in bodies:
        later.add(body)
    parked = [(robot, plan) for robot, plan in zip(robots, plans) if plan.solved and plan.trajectory]
    by_shape: dict[bytes, list] = {}
    for robot, plan in parked:
        verts = shape_vertices(footprint_schedule(robot, plan)[-1][1])
        by_shape.setdefault(verts.tobytes(), [verts, []])[1].append((robot, plan))
    names = np.asarray(later.names, dtype=object).astype(str)
    out = []
    for verts, group in by_shape.values():
        poses = np.array([plan.trajectory[-1][1:4] for _, plan in group], dtype=float)
        q, p, _, _ = later.sweeps(verts, poses[:, :2], poses[:, :2], poses[:, 2], margin)
        if not len(q):
            continue
        t0, t1 = later.spans(p)
        who = later.body_of(p)
        key = q * len(names) + who  # one run list per (parked robot, obstacle)
        ptr, lo, hi = merge_intervals(key, t0, t1, len(group) * len(names))
        for k in range(len(group) * len(names)):
            robot, plan = group[k // len(names)]
            arrival = plan.trajectory[-1][0]
            # the plan keeps the goal free up to the horizon, so a run after the arrival begins past it (its
            # pieces, cut on another grid than the planner's, may start up to a step early)
            runs = [a for a in lo[ptr[k]:ptr[k + 1]] if a > arrival]
            if runs:
                x, y = poses[k // len(names), :2]
                out.append(f"{robot.name} parks at ({x:.2f}, {y:.2f}) where {names[k % len(names)]} comes at "
                           f"{max(min(runs), horizon):.2f} s, after the horizon ({horizon:g} s): the plan holds "
                           "only up to the horizon (a longer time.horizon plans past it)")
    return sorted(out)
