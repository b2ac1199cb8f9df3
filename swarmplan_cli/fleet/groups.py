"""``planner.fleet``: robots planned in groups by conflict-based search, after priority planning or instead of it.

``auto``: once the order is kept, each robot left unplanned that would get
through with the other robots left out, and that some robot blocks, is planned again with the robots
that block it, by :func:`cbs.plan_group`, every other robot kept as a moving
body: the robots whose bodies stand at its start or goals, or that its path
alone meets. While that group has no joint plan, the robots that block its
members join it, up to ``planner.group_limit``. ``conflict-based``: one group
of every robot. Both stop at ``planner.time_limit`` seconds after the fleet
plan began, keeping what was found so far.
"""

from __future__ import annotations

import time

from ..safety import ObstacleSet
from .bodies import robot_bodies
from .cbs import GroupResult, plan_group
from .ordering import _blockers
from .reasons import _met_on
from .robot import plan_robot

__all__ = ["all_in_one_group", "group_record", "groups_for_unplanned", "note_groups", "say_why"]


def group_record(fleet, result: GroupResult) -> dict:
    """The plan.json entry of a group: ``{robots, expansions, seconds, solved}``."""
    return {"robots": [fleet.robots[i].name for i in result.robots], "expansions": result.expansions,
            "seconds": round(result.seconds, 4), "solved": result.solved}


def _outside(fleet, by_robot: dict, group: list[int]) -> ObstacleSet:
    """The moving obstacles and every robot outside ``group`` (planned, or at its start) as bodies."""
    obstacles = fleet.base.copy()
    for i, robot in enumerate(fleet.robots):
        if i not in group:
            for body in robot_bodies(robot, by_robot.get(i)):
                obstacles.add(body)
    return obstacles


def _alone(fleet, i: int):
    """Robot ``i`` planned against the moving obstacles only (no robot)."""
    robot = fleet.robots[i]
    return plan_robot(robot, fleet.mission_of(robot), fleet.world, fleet.base, fleet.scenario,
                      graph=fleet.graph_of(robot))


def _blocking(fleet, by_robot: dict, group: list[int]) -> list[int]:
    """Robots outside ``group`` that block one of its members: at its start or goals, or met by its path alone."""
    names = {r.name: i for i, r in enumerate(fleet.robots)}
    margin = fleet.scenario.planner.margin
    found: list[int] = []
    others = _outside(fleet, by_robot, group)
    for m in group:
        robot = fleet.robots[m]
        near = _blockers(robot, others, margin)
        alone = _alone(fleet, m)
        if alone.solved:
            near |= _met_on(robot, alone, others, margin)
        found += sorted((names[n] for n in near if n in names and names[n] not in group), key=lambda k: k)
    return list(dict.fromkeys(found))


def _mark(fleet, by_robot: dict, result: GroupResult) -> None:
    """A solved group's plans replace its robots'; each is marked as planned in a group."""
    for i, plan in result.plans.items():
        plan.planned = "group"
        by_robot[i] = plan


def say_why(fleet, by_robot: dict, result: GroupResult, limit_s: float) -> None:
    """Add to each unplanned robot's reason what the group's search found."""
    names = ", ".join(fleet.robots[i].name for i in result.robots)
    if result.timed_out:
        words = f"conflict-based search over {names} ran out of planner.time_limit ({limit_s:g} s)"
    else:
        words = f"conflict-based search over {names} found no joint plan with the other robots kept"
    for i in result.robots:
        plan = by_robot.get(i)
        if plan is not None and not plan.solved:
            plan.stats["group_note"] = words  # added to its reason once the reason is made (note_groups)


def note_groups(plans: list) -> None:
    """End each unplanned robot's reason with what the conflict-based search over its group found."""
    for plan in plans:
        note = plan.stats.get("group_note")
        if not plan.solved and note and note not in (plan.reason or ""):
            plan.reason = f"{plan.reason}; {note}" if plan.reason else note


def groups_for_unplanned(fleet, plans: list, order: list, t_start: float) -> tuple[list, list]:
    """``auto``: each unplanned robot planned again with the robots that block it (see the module docstring).

    Parameters
    ----------
    fleet : attempts.Attempts
    plans : list of RobotPlan
        The plans of the order kept, in that order.
    order : list of int
        Robot indices, in the order kept.
    t_start : float
        ``time.perf_counter()`` when the fleet plan began (``planner.time_limit`` counts from it).

    Returns
    -------
    plans, groups : list
        The plans in ``order`` again (a solved group's robots replaced), and every group searched
        (:class:`cbs.GroupResult`).
    """
    planner = fleet.scenario.planner
    until = t_start + planner.time_limit
    by_robot = dict(zip(order, plans))
    groups: list[GroupResult] = []
    for f in order:
        plan = by_robot[f]
        if plan.solved or plan.stats.get("static") or time.perf_counter() > until:
            continue
        group, last = [f], None
        if not _alone(fleet, f).solved:
            continue  # no path even without robots: no group can help (its reason says why)
        while last is None or not (last.solved or last.timed_out or len(group) >= planner.group_limit):
            grow = [i for i in _blocking(fleet, by_robot, group) if i not in group]
            if not grow:
                break  # no robot blocks it (or the group) any more: a group would plan as before
            group += grow[:planner.group_limit - len(group)]
            last = plan_group(fleet, group, _outside(fleet, by_robot, group), until)
            groups.append(last)
        if last is not None and last.solved:
            _mark(fleet, by_robot, last)
        elif last is not None:
            say_why(fleet, by_robot, last, planner.time_limit)
    return [by_robot[i] for i in order], groups


def all_in_one_group(fleet, order: list, t_start: float) -> tuple[list | None, GroupResult]:
    """``conflict-based``: every robot planned jointly; the plans in ``order`` (None when not solved), and the group."""
    planner = fleet.scenario.planner
    result = plan_group(fleet, list(order), fleet.base.copy(), t_start + planner.time_limit)
    if not result.solved:
        return None, result
    by_robot: dict = {}
    _mark(fleet, by_robot, result)
    return [by_robot[i] for i in order], result
