"""Prioritized planning of a fleet: each planned robot becomes a moving body for the next.

Robots are planned in ascending ``priority``, ties in file order. A robot that
cannot be planned stays at its start for the whole horizon. When one fails,
robots of equal priority may be re-ordered: the failed robot moves just before
the last robot planned before it that passes over its start or a goal (to the
front of its priority group when it fails again, as AA-SIPP-m's rescheduling
does), within ``planner.reorder_attempts`` further attempts; the attempt that
plans most robots is kept. With ``planner.improve_attempts``, orders that move
a long-waiting robot before the one it waits for are tried once all are
planned, and kept when they lower the sum of arrival times.

The steps: the roadmaps, a first pass over orders (re-ordered after failures,
:mod:`.ordering`), a pass for a lower sum of arrival times, the fleet plan.
Each order is planned by :class:`.attempts.Attempts`, which reuses what the
orders share.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from functools import partial
from typing import Callable

import numpy as np

from ..geometry import shape_vertices
from ..safety import Body, ObstacleSet
from ..scenario import Motion, PathMotion
from ..roadmap import RoadmapCache, get_roadmap, roadmap_specs, static_world
from .attempts import Attempts
from .bodies import obstacle_bodies, robot_bodies
from .groups import all_in_one_group, group_record, groups_for_unplanned, note_groups, say_why
from .ordering import _another_order, _next_order, _waiting_order, initial_order
from .parking import parking_warnings
from .reasons import explain_unplanned
from .trajectory import RobotPlan

__all__ = ["FleetPlan", "path_intervals_of_plan", "plan_scenario"]


@dataclass
class FleetPlan:
    """Everything `swarmplan run` reports: robots in planned order, roadmaps, timing, attempts."""

    robots: list[RobotPlan]
    roadmaps: list[dict]
    timing: dict
    attempts: int = 1
    order: list[str] = field(default_factory=list)
    roadmap_data: list[dict] = field(default_factory=list)  # arrays, for pictures
    searches: int = 0  # robots planned over all attempts (a prefix shared by two orders counts once)
    improve: dict = field(default_factory=lambda: {"tried": 0, "kept": 0})  # orders tried for a lower flowtime
    groups: list = field(default_factory=list)  # robots planned jointly: [{robots, expansions, seconds, solved}]

    def path_intervals(self) -> dict:
        """Safe intervals of the nodes along each solved robot's path (for the interval chart)."""
        return {
            r.name: [{"pose": pose, "arrival": a, "departure": d, "intervals": iv} for pose, a, d, iv in r.path_nodes]
            for r in self.robots if r.solved
        }

    @property
    def solved(self) -> bool:
        return all(r.solved for r in self.robots)


def plan_scenario(scenario, cache: RoadmapCache | None, progress: Callable[[str], None] | None = None,
                  improve_until: float | None = None) -> FleetPlan:
    """Plan every robot of a scenario.

    Parameters
    ----------
    scenario : scenario.Scenario
    cache : RoadmapCache or None
        Where roadmaps are looked up and saved; None builds them in memory.
    progress : callable, optional
        Called with a short message before each slow step.
    improve_until : float, optional
        A ``time.perf_counter()`` reading after which no more orders are tried
        for a lower sum of arrival times, and an order tried then is dropped
        at its next robot to plan (it still counts as tried); the result then
        depends on the machine's speed.

    Returns
    -------
    FleetPlan
        The robots in the order kept, each plan made after the robots before it.
    """
    say = progress or _quiet
    t0 = time.perf_counter()
    world = static_world(scenario)
    _warn_about_dilation(scenario)
    maps = _roadmaps(scenario, world, cache, say)
    fleet = Attempts(scenario, world, maps.of, say, progress)
    shortest = ([fleet.static_time(r) for r in scenario.robots]
                if scenario.planner.order == "shortest-first" else None)
    order, groups = initial_order(scenario, shortest), []
    best = None
    if scenario.planner.fleet == "conflict-based":
        joint, group = all_in_one_group(fleet, order, t0)
        groups.append(group)
        if joint is not None:
            best = (len(order), joint, list(order), None)
    if best is None:
        best, tried = _first_pass(fleet, order)
        best = _improved(fleet, best, tried, improve_until)
        if groups:  # conflict-based found no joint plan: the robots planned by priority, their reasons say so
            say_why(fleet, dict(zip(best[2], best[1])), groups[0], scenario.planner.time_limit)
    if scenario.planner.fleet == "auto" and not all(p.solved or p.stats.get("static") for p in best[1]):
        plans, more = groups_for_unplanned(fleet, best[1], best[2], t0)
        best, groups = (best[0], plans, best[2], best[3]), groups + more
    fleet.states.clear()
    # the kept order's bodies go too: the reasons add the robots' bodies again one by one, and both sets at
    # once made the peak of a 1000-robot fleet (docs/design/fleet.md, 'What a fleet plan keeps')
    best = (*best[:3], None)
    return _fleet_plan(fleet, maps, best, t0, groups)


def _quiet(_message: str) -> None:
    """Progress that nobody hears."""


def _warn_about_dilation(scenario) -> None:
    """Warn when the dilation leaves gaps between the poses checked along a move, or makes them many.

    Warned about as if by :func:`plan_scenario` (``stacklevel`` counts this step).
    """
    p = scenario.planner
    if scenario.static_obstacles and p.dilation <= 0.0:
        # with a dilation, moves are checked at poses close enough for it to cover the gap between them
        # (StaticWorld.motions_valid); without one nothing does
        warnings.warn("planner.dilation is 0: nothing covers the gap between the poses checked along a move, so a"
                      " move may graze a static obstacle between them, which swarmplan validate reports as contact;"
                      " with any dilation > 0 moves are checked at poses close enough for it to cover the gap",
                      UserWarning, stacklevel=3)
    elif scenario.static_obstacles and p.dilation < 0.25 * p.resolution.translation:
        warnings.warn(f"planner.dilation {p.dilation:g} m is under a quarter of planner.resolution.translation"
                      f" ({p.resolution.translation:g} m): for it to cover the gap between checked poses, moves are"
                      f" checked every {2 * p.dilation:g} m, {p.resolution.translation / (2 * p.dilation):.0f} times as"
                      f" many poses (a dilation of {0.5 * p.resolution.translation:g} m keeps the usual step)",
                      UserWarning, stacklevel=3)


@dataclass
class _Roadmaps:
    """The scenario's roadmaps: by spec key, one plan.json row per robot, the seconds they took, arrays for pictures."""

    specs: list
    by_key: dict
    rows: list
    seconds: float
    data: list

    def of(self, robot, shape):
        """The roadmap ``robot`` drives on with footprint ``shape``."""
        verts = shape_vertices(shape)
        spec = next(sp for sp in self.specs if robot.name in sp.robots and np.array_equal(sp.verts, verts))
        return self.by_key[spec.key]


def _roadmaps(scenario, world, cache: RoadmapCache | None, say: Callable[[str], None]) -> _Roadmaps:
    """Every roadmap the scenario's robots need, from ``cache`` or built."""
    roadmaps, by_key, roadmap_s, roadmap_data = [], {}, 0.0, []
    specs = roadmap_specs(scenario)
    for spec in specs:
        say(f"roadmap for {', '.join(spec.robots)}")
        rm, cached, secs = get_roadmap(spec, world, scenario.planner, cache)
        roadmap_s += secs
        by_key[spec.key] = rm
        roadmap_data.append({"robots": list(spec.robots), "nodes": rm.nodes, "edges": rm.edges, "rotation": rm.rotation,
                             "verts": spec.verts})
        for name in spec.robots:
            roadmaps.append({
                "robot": name, "nodes": int(len(rm.nodes)), "edges": int(len(rm.edges)), "key": spec.key,
                "file": str(cache.path(spec.key).resolve()) if cache is not None else None, "cached": cached,
            })
    return _Roadmaps(specs, by_key, roadmaps, roadmap_s, roadmap_data)


def _first_pass(fleet: Attempts, order):
    """Plan ``order``, and after a failure the orders that move the failed robot earlier, within the attempts allowed.

    Returns ``((robots planned, plans, order, obstacles), tried)``: the attempt
    that planned most robots (the first of equals) and every order tried.
    """
    robots = fleet.robots
    tried, best, moved = set(), None, set()
    while order is not None and tuple(order) not in tried:
        tried.add(tuple(order))
        fleet.attempts += 1
        budget_left = fleet.attempts <= fleet.scenario.planner.reorder_attempts
        give_up = partial(_another_order, budget_left, order, robots, moved, tried)
        plans, failed_pos, blockers, obstacles, stopped = fleet.attempt(order, give_up)
        if len(plans) == len(order):  # planned to the end: a candidate result
            score = sum(p.solved for p in plans)
            if best is None or score > best[0]:
                best = (score, plans, list(order), obstacles)
            if failed_pos is None or not budget_left:
                break
        # the failed robot moves before its last blocker; when that order was tried, or the robot
        # failed before, to the front of its priority group
        failed = order[failed_pos]
        order = _next_order(order, failed_pos, robots, blockers, moved if stopped else moved | {failed})
        moved.add(failed)
        if order is not None:
            fleet.keep_states_of(order)
    return best, tried


def _improved(fleet: Attempts, best, tried: set, improve_until: float | None):
    """``best`` after orders tried for a lower sum of arrival times (``planner.improve_attempts`` of them).

    A robot that waits long for one planned before it is moved just before
    that one, and the new order is kept when the fleet arrives sooner. Only
    when every robot that any order could plan is planned (the others fail in
    every order).
    """
    if not all(p.solved or p.stats.get("static") for p in best[1]):
        return best
    scenario, robots, improve = fleet.scenario, fleet.robots, fleet.improve
    _, plans, order, obstacles = best
    fleet.keep_states_of(order)
    flow = _flowtime(plans)
    skip: set[int] = set()
    while improve["tried"] < scenario.planner.improve_attempts and (
            improve_until is None or time.perf_counter() < improve_until):
        nxt = _waiting_order(order, plans, robots, obstacles, scenario.planner.margin, scenario.time.step, skip, tried)
        if nxt is None:
            break
        new_order, who = nxt
        skip.add(who)
        tried.add(tuple(new_order))
        improve["tried"] += 1
        new_plans, failed_pos, _, new_obstacles, _ = fleet.attempt(new_order, _always, improve_until)
        if failed_pos is None and _flowtime(new_plans) < flow - 1e-9:
            order, plans, obstacles = new_order, new_plans, new_obstacles
            flow = _flowtime(plans)
            improve["kept"] += 1
            skip = {who}
        fleet.keep_states_of(order)
    return best[0], plans, order, obstacles


def _always(_pos: int, _blockers) -> bool:
    """An attempt at an order tried for a lower sum stops at its first failure: that order is not kept."""
    return True


def _flowtime(plans) -> float:
    """The sum of the solved robots' arrival times."""
    return sum(p.arrival for p in plans if p.solved)


def _fleet_plan(fleet: Attempts, maps: _Roadmaps, best, t0: float, groups: list = ()) -> FleetPlan:
    """The :class:`FleetPlan` of the order kept, its robots' reasons completed and the time every search took."""
    _, plans, order, _ = best
    robots = fleet.robots
    explain_unplanned(fleet, plans, order)
    _note_blocked_starts(fleet.scenario, plans, order)
    note_groups(plans)
    for message in parking_warnings(fleet.scenario, [robots[i] for i in order], plans):
        warnings.warn(message, UserWarning, stacklevel=3)
    stats = [p.stats for p in fleet.memo.values()]  # every search made, in orders kept or not
    timing = {
        "roadmap_s": maps.seconds,
        "intervals_s": sum(s.get("intervals_s", 0.0) + s.get("attach_s", 0.0) for s in stats),
        "search_s": sum(s.get("search_s", 0.0) for s in stats),
        "total_s": time.perf_counter() - t0,
    }
    if groups:  # the conflict-based searches (their low-level searches are not in search_s)
        timing["groups_s"] = sum(g.seconds for g in groups)
    names = [robots[i].name for i in order]
    rank = {n: k for k, n in enumerate(names)}
    maps.rows.sort(key=lambda r: rank[r["robot"]])
    return FleetPlan(plans, maps.rows, timing, fleet.attempts, names, maps.data, fleet.searches, fleet.improve,
                     [group_record(fleet, g) for g in groups])


def _note_blocked_starts(scenario, plans, order) -> None:
    """Say so in the reason of an unplanned robot when robots planned before it pass over its start.

    Robots planned earlier do not avoid the starts of later ones, so such a plan
    is not collision-free there; the reason names who passes.
    """
    robots = scenario.robots
    for pos, (i, plan) in enumerate(zip(order, plans)):
        if plan.solved or pos == 0:
            continue
        earlier = ObstacleSet(scenario.time.horizon, scenario.time.step)
        for j, other in zip(order[:pos], plans[:pos]):
            for body in robot_bodies(robots[j], other):
                earlier.add(body)
        verts = shape_vertices(robots[i].shape)
        pose = np.asarray([robots[i].start], float)
        names = earlier.owners(verts, pose)
        if names:
            plan.reason = (f"{plan.reason}; it stays at its start, which {', '.join(sorted(names))} (planned "
                           "before it) passes over: the plan is not collision-free there")


def path_intervals_of_plan(scenario, plan: dict) -> dict:
    """Safe intervals at the trajectory poses of each solved robot of an existing plan.

    Each robot is judged against the moving obstacles and every other robot of
    the plan (any order: a plan made elsewhere has no priorities we know of).

    Parameters
    ----------
    scenario : scenario.Scenario
    plan : dict
        A plan.json document.

    Returns
    -------
    dict
        Robot name -> one ``{"pose", "arrival", "departure", "intervals"}`` per pose it holds along its trajectory.
    """
    from ..safety import node_intervals

    robots = {r.name: r for r in scenario.robots}
    rows_of = {e["name"]: np.asarray(e["trajectory"], dtype=float) for e in plan["robots"]}
    bodies = {}
    for name, rows in rows_of.items():
        verts = shape_vertices(robots[name].shape)
        bodies[name] = Body(name, verts, Motion(PathMotion(rows[:, 0], rows[:, 1:4])))
    out = {}
    for entry in plan["robots"]:
        if not entry.get("solved"):
            continue
        name = entry["name"]
        obstacles = ObstacleSet(scenario.time.horizon, scenario.time.step)
        for body in obstacle_bodies(scenario):
            obstacles.add(body)
        for other, body in bodies.items():
            if other != name:
                obstacles.add(body)
        rows = rows_of[name]
        ivs = node_intervals(obstacles, bodies[name].verts, rows[:, 1:4], scenario.planner.margin)
        visits = []
        for k, row in enumerate(rows):
            if visits and np.allclose(visits[-1]["pose"], row[1:4]):
                visits[-1]["departure"] = float(row[0])
                continue
            visits.append({"pose": row[1:4].tolist(), "arrival": float(row[0]), "departure": None,
                           "intervals": ivs.of(k)})
        for a, b in zip(visits[:-1], visits[1:]):
            if a["departure"] is None:
                a["departure"] = a["arrival"]
        out[name] = visits
    return out
