"""The order robots are planned in: the first one, the next after a failure, and ones that may arrive sooner.

Robots are planned in ascending ``priority``, ties in file order (or by
static travel time, with ``planner.order: shortest-first``). When one fails,
it moves just before the last robot planned before it that passes over its
start or a goal (to the front of its priority group when it fails again, as
AA-SIPP-m's rescheduling does). Once all are planned, a long-waiting robot may
move just before the one it waits for.
"""

from __future__ import annotations

import numpy as np

from ..geometry import circumradius, shape_vertices
from ..safety import ObstacleSet
from .trajectory import RobotPlan

__all__ = ["TIME_TIE", "initial_order"]

TIME_TIE = 1e-9  # relative: static travel times this close are equal for planner.order shortest-first


def initial_order(scenario, static_times=None) -> list[int]:
    """Robot indices by ascending priority, ties in file order.

    With ``planner.order: shortest-first``, equal priorities go by
    ``static_times[i]`` (robot ``i``'s shortest travel time with no moving
    body about) before file order.

    Parameters
    ----------
    scenario : scenario.Scenario
    static_times : sequence of float, optional
        Each robot's static shortest travel time; needed for shortest-first.

    Returns
    -------
    list of int
        Indices into ``scenario.robots``, first planned first.

    Raises
    ------
    ValueError
        For shortest-first without one static time per robot.
    """
    n = len(scenario.robots)
    if scenario.planner.order != "shortest-first":
        return sorted(range(n), key=lambda i: (scenario.robots[i].priority, i))
    if static_times is None or len(static_times) != n:
        raise ValueError("planner.order shortest-first needs each robot's static travel time")
    # times within TIME_TIE of the first of a run tie (a path and its reverse can differ in the last bit)
    by_time = sorted(range(n), key=lambda i: static_times[i])
    rank, first = [0] * n, None
    for k, i in enumerate(by_time):
        t = static_times[i]
        if first is None or not t - first <= TIME_TIE * max(1.0, abs(first)):
            first, run = t, k
        rank[i] = run
    return sorted(range(n), key=lambda i: (scenario.robots[i].priority, rank[i], i))


def _next_order(order, failed_pos, robots, blockers=frozenset(), moved=frozenset()):
    """Move the failed robot earlier; None when it is already first of its priority group.

    A robot failing for the first time goes just before the last of
    ``blockers`` (names of robots planned before it that pass over its start
    or a goal), so every robot before that one keeps its plan. A robot in
    ``moved`` (failed before), or one without blockers, goes to the front of
    its priority group, as AA-SIPP-m reschedules.
    """
    r = order[failed_pos]
    prio = robots[r].priority
    first = next(k for k, i in enumerate(order) if robots[i].priority == prio)
    at = [k for k in range(first, failed_pos) if robots[order[k]].name in blockers]
    to = at[-1] if at and r not in moved else first
    return None if to == failed_pos else _moved(order, failed_pos, to)


def _another_order(budget_left: bool, order, robots, moved, tried, pos: int, blockers) -> bool:
    """Whether a failure at ``pos`` of ``order`` leads to another order to try (so this one may stop there).

    It does when attempts are left and the order :func:`_next_order` makes is
    new (``tried``: the orders tried so far; ``moved``: robots that failed before).
    """
    if not budget_left:
        return False
    nxt = _next_order(order, pos, robots, blockers, moved)
    return nxt is not None and tuple(nxt) not in tried


def _moved(order, pos, to):
    """``order`` with the robot at ``pos`` moved to position ``to`` (earlier), the others keeping their order."""
    return order[:to] + [order[pos]] + order[to:pos] + order[pos + 1:]


def _longest_wait(plan: RobotPlan, release: float):
    """``(length, row where it ends, next row)`` of a plan's longest wait, or None without one.

    A wait is a run of rows at one pose followed by a move; the time before
    ``release`` and the dwells at stops do not count, as no order shortens them.
    """
    rows = plan.trajectory
    fixed = [(0.0, release)] + [(st["arrival_time"], end) for st, (end, _) in zip(plan.stops, plan.switches)]
    best = None
    k = 0
    while k < len(rows) - 1:
        j = k
        while j + 1 < len(rows) and rows[j + 1][1:] == rows[k][1:]:
            j += 1
        if j > k and j + 1 < len(rows):
            t0, t1 = rows[k][0], rows[j][0]
            length = t1 - t0 - sum(max(0.0, min(t1, b) - max(t0, a)) for a, b in fixed)
            if length > 0.0 and (best is None or length > best[0]):
                best = (length, rows[j], rows[j + 1])
        k = max(j, k + 1)
    return best


def _waiting_order(order, plans, robots, obstacles: ObstacleSet, margin: float, step: float, skip, tried):
    """An order that may lower the sum of arrival times, and the robot it moves; None when none is left.

    A robot that waits (not in ``skip``) goes just before the last robot of
    its priority, planned before it, that comes near the move ending its
    longest wait as it starts: the one it waited for. Of these moves, the one
    with most wait per robot to plan again is taken.
    """
    waits = []
    for pos, (i, plan) in enumerate(zip(order, plans)):
        found = _longest_wait(plan, robots[i].release) if plan.solved and i not in skip else None
        if found is not None:
            waits.append((found[0], pos, found[1], found[2]))
    found = []
    for length, pos, end, nxt in waits:
        i = order[pos]
        shape = next(sh for t, sh in reversed(plans[pos].footprints) if t <= end[0])
        verts = shape_vertices(shape)
        turn = np.radians(abs(nxt[3] - end[3]))
        grow = margin + circumradius(verts) * min(turn, np.pi)  # a turn sweeps at most this far off the segment
        names = obstacles.owners(verts, [end[1:]], grow, to=[nxt[1:]], t_lo=end[0] - step, t_hi=nxt[0])
        prio = robots[i].priority
        waited_for = [k for k in range(pos) if robots[order[k]].name in names and robots[order[k]].priority == prio]
        if not waited_for:
            continue
        to = waited_for[-1]
        new = _moved(order, pos, to)
        if tuple(new) not in tried:
            # most wait saved per robot planned again first
            found.append((length / (len(order) - to), -pos, new, i))
    if not found:
        return None
    _, _, new, i = max(found)
    return new, i


def _blockers(robot, obstacles: ObstacleSet, margin: float) -> set:
    """Names of the bodies that come within ``margin`` of the robot at its start or at one of its goals."""
    poses = [robot.start] + [leg.goal for leg in robot.legs or []] + ([robot.goal] if robot.goal is not None else [])
    return obstacles.owners(shape_vertices(robot.shape), np.asarray(poses, float), margin)
