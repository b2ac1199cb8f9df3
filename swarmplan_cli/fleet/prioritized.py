"""Prioritized planning of a fleet: each planned robot becomes a moving body for the next.

Robots are planned in ascending ``priority``, ties in file order. A robot that
cannot be planned stays at its start for the whole horizon. When one fails,
robots of equal priority may be re-ordered: the failed robot moves just before
the last robot planned before it that passes over its start or a goal (to the
front of its priority group when it fails again, as AA-SIPP-m's rescheduling
does), within ``planner.reorder_attempts`` further attempts; the attempt that
plans most robots is kept. With ``planner.improve_attempts``, orders that move
a long-waiting robot before the one it waits for are tried once all are
planned, and kept when they lower the sum of arrival times."""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..geometry import circumradius, shape_vertices
from ..safety import Body, Imprints, ObstacleSet
from ..util import Kept
from ..scenario import Motion, PathMotion, from_spec, stationary
from .graph import Leg, MissionGraph, imprint_key, mission, mission_graph
from .robot import plan_robot
from .trajectory import RobotPlan
from ..roadmap import RoadmapCache, edge_times, kept_for
from ..roadmap import get_roadmap, roadmap_specs, static_world

__all__ = ["FleetPlan", "plan_scenario", "robot_bodies", "footprint_schedule", "initial_order", "path_intervals_of_plan"]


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

    def path_intervals(self) -> dict:
        """Safe intervals of the nodes along each solved robot's path (for the interval chart)."""
        return {
            r.name: [{"pose": pose, "arrival": a, "departure": d, "intervals": iv} for pose, a, d, iv in r.path_nodes]
            for r in self.robots if r.solved
        }

    @property
    def solved(self) -> bool:
        return all(r.solved for r in self.robots)


def robot_bodies(robot, plan: RobotPlan | None) -> list[Body]:
    """The moving bodies a robot is for robots planned after it (at its start when unplanned).

    A robot whose footprint changes at its stops is one body per footprint,
    each for the time that footprint is in force.
    """
    if plan is None or not plan.solved:
        return [Body(robot.name, shape_vertices(robot.shape), stationary(robot.start))]
    rows = np.asarray(plan.trajectory, dtype=float)
    motion = Motion(PathMotion(rows[:, 0], rows[:, 1:4]))
    schedule = footprint_schedule(robot, plan)
    bodies = []
    for k, (t_from, shape) in enumerate(schedule):
        t_to = schedule[k + 1][0] if k + 1 < len(schedule) else float("inf")
        bodies.append(Body(robot.name, shape_vertices(shape), motion, t_from, t_to))
    return bodies


def footprint_schedule(robot, plan: RobotPlan) -> list:
    """``[(from, shape)]``: the robot's footprint in force from each time on."""
    out = [(0.0, robot.shape)]
    shape = robot.shape
    for t, leg_index in plan.switches:
        leg = robot.legs[leg_index] if robot.legs else None
        if leg is not None and leg.shape is not None:
            shape = leg.shape
        out.append((t, shape))
    # drop switches that keep the same shape
    merged = [out[0]]
    for t, sh in out[1:]:
        if sh != merged[-1][1]:
            merged.append((t, sh))
    return merged


def parking_disc(robot) -> tuple[float, float, float]:
    """``(x, y, radius)``: a disc around where the robot parks for good (its last goal, last footprint)."""
    goal, shape = robot.goal, robot.shape
    for leg in robot.legs or []:
        goal = leg.goal
        shape = leg.shape if leg.shape is not None else shape
    return float(goal[0]), float(goal[1]), circumradius(shape_vertices(shape))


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


# Projecting the moving obstacles onto a whole roadmap costs about what a few searches spend asking for
# the edges they reach (measured with `make bench` on the hall and `make bench-peers`): roadmaps that at
# least IMPRINT_FROM robots share (of one footprint and speed) get imprints; on them, a planned robot's
# body is imprinted when one of those robots comes after it (which was 5-10 % faster than leaving the
# last seven to the searches: hall N = 50 and 100, bench-peers lattice k = 10 and 30).
IMPRINT_FROM = 8
KEEP_STATES = True  # with improve_attempts, attempts start from the state kept after a shared prefix
STATE_BUDGET = 256 * 2**20  # bytes the kept states of one order may take (they are kept more sparsely beyond)
TIME_TIE = 1e-9  # relative: static travel times this close are equal for planner.order shortest-first
PROJECTED_BUDGET = 32 * 2**20  # bytes of robots' imprints kept for plans that come back in later orders
# bytes of robots' mission graphs kept for their next plan (in another order, or after the first pass of
# planner.order shortest-first has made them all): a PRM robot's holds its query graph, a copy of the roadmap
GRAPH_BUDGET = 128 * 2**20


def _imprint_classes(scenario, legs_of, obstacles: ObstacleSet, bodies: list):
    """:class:`Imprints` for each roadmap, footprint and speed that enough robots share, holding ``bodies``.

    Projecting each planned robot once onto the whole roadmap pays when many
    robots come after it; a few robots ask only for what their searches reach.
    Roadmaps with rotation are left out: a turning edge is checked as many
    sub-motions, and projecting a body onto all of them costs more than the
    searches ask for.

    Returns
    -------
    imprints : dict
        :func:`graph.imprint_key` -> :class:`Imprints`.
    users : dict
        The same keys -> indices of the robots that use each.
    """
    users: dict[tuple, set] = {}
    legs_by_key = {}
    for i, robot in enumerate(scenario.robots):
        for leg in legs_of(robot):
            key = imprint_key(leg.roadmap, leg.verts, robot.speed, robot.turn_rate)
            users.setdefault(key, set()).add(i)
            legs_by_key[key] = (leg, robot)
    out = {}
    for key, who in users.items():
        leg, robot = legs_by_key[key]
        rm = leg.roadmap
        if len(who) < IMPRINT_FROM or rm.rotation:
            continue
        edges, durations, boxes = _imprint_frame(rm, leg.verts, robot.speed, robot.turn_rate, scenario.planner.margin)
        imp = Imprints(obstacles.horizon, obstacles.step, leg.verts, rm.nodes, edges, durations,
                       scenario.planner.margin, boxes)
        imp.add(bodies)
        out[key] = imp
    return out, {key: users[key] for key in out}


KEPT_FRAMES = 4
_FRAMES = Kept(limit=KEPT_FRAMES)  # (roadmap key, footprint, speed, turn rate, margin) -> what imprints on it share


def _imprint_frame(rm, verts, speed: float, turn_rate: float, margin: float):
    """``(edges, durations, boxes)`` of imprints on a roadmap: its edges with the lower node first, their travel
    times, and the dict their :class:`intervals.SegmentBoxes` are kept in.

    They are kept for the next scenario on the same roadmap (by content, see
    :func:`roadmap.kept_for`), so that its edges are not binned again for
    every plan.
    """
    def build():
        edges = np.sort(rm.edges, axis=1) if len(rm.edges) else rm.edges.copy()
        durations = edge_times(rm.nodes, edges, speed, turn_rate)
        for arr in (edges, durations):
            arr.flags.writeable = False  # shared by the imprints of every scenario on this roadmap
        return edges, durations, {}

    key = (rm.key, np.asarray(verts, float).tobytes(), float(speed), float(turn_rate), float(margin))
    return kept_for(_FRAMES, key, rm, build)


def initial_order(scenario, static_times=None) -> list[int]:
    """Robot indices by ascending priority, ties in file order.

    With ``planner.order: shortest-first``, equal priorities go by
    ``static_times[i]`` (robot ``i``'s shortest travel time with no moving
    body about) before file order.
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
    """
    say = progress or (lambda _m: None)
    t0 = time.perf_counter()
    world = static_world(scenario)
    p = scenario.planner
    if scenario.static_obstacles and p.dilation <= 0.0:
        # with a dilation, moves are checked at poses close enough for it to cover the gap between them
        # (StaticWorld.motions_valid); without one nothing does
        warnings.warn("planner.dilation is 0: nothing covers the gap between the poses checked along a move, so a"
                      " move may graze a static obstacle between them, which swarmplan validate reports as contact;"
                      " with any dilation > 0 moves are checked at poses close enough for it to cover the gap",
                      UserWarning, stacklevel=2)
    elif scenario.static_obstacles and p.dilation < 0.25 * p.resolution.translation:
        warnings.warn(f"planner.dilation {p.dilation:g} m is under a quarter of planner.resolution.translation"
                      f" ({p.resolution.translation:g} m): for it to cover the gap between checked poses, moves are"
                      f" checked every {2 * p.dilation:g} m, {p.resolution.translation / (2 * p.dilation):.0f} times as"
                      f" many poses (a dilation of {0.5 * p.resolution.translation:g} m keeps the usual step)",
                      UserWarning, stacklevel=2)
    roadmaps, by_key, roadmap_s, roadmap_data = [], {}, 0.0, []
    specs = roadmap_specs(scenario)
    for spec in specs:
        say(f"roadmap for {', '.join(spec.robots)}")
        rm, cached, secs = get_roadmap(spec, world, scenario.planner, cache)
        roadmap_s += secs
        by_key[spec.key] = rm
        roadmap_data.append({"robots": list(spec.robots), "nodes": rm.nodes, "edges": rm.edges, "rotation": rm.rotation})
        for name in spec.robots:
            roadmaps.append({
                "robot": name, "nodes": int(len(rm.nodes)), "edges": int(len(rm.edges)), "key": spec.key,
                "file": str(cache.path(spec.key)) if cache is not None else None, "cached": cached,
            })

    def roadmap_for(robot):
        def of(shape):
            verts = shape_vertices(shape)
            spec = next(sp for sp in specs if robot.name in sp.robots and np.array_equal(sp.verts, verts))
            return by_key[spec.key]
        return of

    base = ObstacleSet(scenario.time.horizon, scenario.time.step)
    base_bodies = [Body(ob.name, shape_vertices(ob.shape), from_spec(ob.motion, ob.scale)) for ob in scenario.dynamic_obstacles]
    for body in base_bodies:
        base.add(body)
    legs_of = {}

    def mission_of(robot):
        if robot.name not in legs_of:
            legs_of[robot.name] = mission(robot, roadmap_for(robot))
        return legs_of[robot.name]

    graphs = Kept(budget=GRAPH_BUDGET)  # robots' mission graphs by name: no order changes them

    def graph_of(robot) -> MissionGraph:
        graph = graphs.get(robot.name)
        if graph is None:
            graph = mission_graph(robot, mission_of(robot), world, scenario)
            graphs.put(robot.name, graph, graph.nbytes)
        return graph

    base_imprints, imprint_users = _imprint_classes(scenario, mission_of, base, base_bodies)

    robots = scenario.robots
    memo: dict[tuple, RobotPlan] = {}
    searches = 0
    improve = {"tried": 0, "kept": 0}  # orders tried for a lower sum of arrival times, and kept
    discs = [parking_disc(r) for r in robots]  # where each robot parks, avoided by those planned before it
    # With orders tried for a lower sum of arrival times, each re-plans the robots from some position of the
    # order kept: the obstacles and imprints after each robot of it are kept, so that an attempt starts there
    # instead of adding (and imprinting) every body before it again.
    keep_states = KEEP_STATES and scenario.planner.improve_attempts > 0
    states: dict[tuple, tuple] = {}  # prefix of an order -> (obstacles, imprints, imprints holding all of them)
    stride: dict = {}  # robots between two kept states, set at the first (from the size of the imprints then)

    def attempt(order, give_up, until=None):
        """Plan the robots in ``order``; plans of a prefix planned before are reused.

        ``give_up(pos, blockers)`` is asked at the first failure whether another
        order will be tried, so that planning stops there. Past ``until`` (a
        ``time.perf_counter()`` reading) no robot is planned any more. Returns
        the plans, the first failed position (or None), its blockers, the set
        of every planned body, and whether ``give_up`` said yes.
        """
        nonlocal searches
        plans, failed_pos, blockers, stopped = [], None, set(), False
        obstacles = base.copy()
        imprints = {key: imp.copy() for key, imp in base_imprints.items()}
        fresh = set(imprints)  # the imprints that hold every body added so far
        first = _resume(order, imprints)
        if first:
            snap_obstacles, snap_imprints, snap_fresh = states[tuple(order[:first])]
            obstacles = snap_obstacles.copy()
            imprints = {key: imp.copy() for key, imp in snap_imprints.items()}
            fresh = set(snap_fresh)
            plans = [memo[tuple(order[:p + 1])] for p in range(first)]
        for pos in range(first, len(order)):
            i = order[pos]
            prefix = tuple(order[: pos + 1])
            plan = memo.get(prefix)
            if plan is None and until is not None and time.perf_counter() > until:
                return plans, pos, set(), obstacles, True  # out of time: the caller drops this order
            if plan is None:
                robot = robots[i]
                say(f"planning {robot.name} ({pos + 1}/{len(order)}, "
                    + (f"attempt {attempts})" if not improve["tried"] else
                       f"order {improve['tried']} tried for a lower sum of arrival times)"))
                later = [discs[j] for j in order[pos + 1:]]
                plan = plan_robot(robot, mission_of(robot), world, obstacles, scenario, later, imprints, progress,
                                  graph_of(robot))
                searches += 1
                plan.footprints = footprint_schedule(robot, plan) if plan.solved else [(0.0, robot.shape)]
                memo[prefix] = plan
            plans.append(plan)
            if not plan.solved and failed_pos is None and not plan.stats.get("static"):
                failed_pos = pos
                blockers = _blockers(robots[i], obstacles, scenario.planner.margin)
                stopped = give_up(pos, blockers)
                if stopped:
                    break  # planning the rest of this order would be thrown away
            if pos + 1 == len(order) and not scenario.planner.improve_attempts:
                break  # the last robot's bodies: no robot comes after it, and no order is tried for a lower sum
            bodies = robot_bodies(robots[i], plan)
            for body in bodies:
                obstacles.add(body)
            after = set(order[pos + 1:])
            for key, imp in imprints.items():
                if imprint_users[key] & after:  # no robot of the class reads it otherwise
                    imp.merge_in(imprint_of(key, imp, i, plan, lambda: obstacles.last(len(bodies))))
                else:
                    fresh.discard(key)
            if keep_states and pos + 1 < len(order) and (pos + 1) % _state_stride(imprints, len(order)) == 0:
                states[prefix] = (obstacles.copy(), {key: imp.copy() for key, imp in imprints.items()}, set(fresh))
        return plans, failed_pos, blockers, obstacles, stopped

    # (imprint key, robot, its plan) -> Imprint: a robot planned again the same is not projected again
    projected = Kept(budget=PROJECTED_BUDGET)

    def imprint_of(key, imp, i, plan, bodies):
        """Robot ``i``'s imprint under ``plan`` on ``imp`` (``bodies()``: its bodies, as a set)."""
        sig = (key, i, plan.solved, np.asarray(plan.trajectory, dtype=float).tobytes(), repr(plan.footprints))
        hit = projected.get(sig)
        if hit is None:
            hit = imp.project(bodies())
            projected.put(sig, hit, hit.nbytes)
        return hit

    def _state_stride(imprints, n: int) -> int:
        """Keep a state after every this many robots, so that an order's states fit in STATE_BUDGET bytes."""
        if "stride" not in stride:
            size = sum(imp.nbytes for imp in imprints.values()) + 4096
            stride["stride"] = max(1, math.ceil(n * size / STATE_BUDGET))
        return stride["stride"]

    def _resume(order, imprints) -> int:
        """How many robots of ``order`` a kept state after them lets an attempt skip (0: none).

        The state after a prefix serves when every robot of it was planned
        (a failure there must be looked at with the bodies before it) and it
        holds every imprint a robot after it reads.
        """
        if not keep_states:
            return 0
        limit = len(order) - 1
        for p in range(len(order) - 1):
            plan = memo.get(tuple(order[:p + 1]))
            if plan is None or (not plan.solved and not plan.stats.get("static")):
                limit = p
                break
        for n in range(limit, 0, -1):
            snap = states.get(tuple(order[:n]))
            if snap is not None:
                rest = set(order[n:])
                if all(key in snap[2] for key in imprints if imprint_users[key] & rest):
                    return n
        return 0

    def keep_states_of(order) -> None:
        """Only the states after prefixes of ``order`` are kept: the next orders tried branch from it."""
        mine = {tuple(order[:n]) for n in range(1, len(order))}
        for key in [k for k in states if k not in mine]:
            del states[key]

    shortest = [graph_of(r).static_time for r in robots] if scenario.planner.order == "shortest-first" else None
    order = initial_order(scenario, shortest)
    tried, best, attempts, moved = set(), None, 0, set()
    while order is not None and tuple(order) not in tried:
        tried.add(tuple(order))
        attempts += 1
        budget_left = attempts <= scenario.planner.reorder_attempts

        def give_up(pos, blockers):
            if not budget_left:
                return False
            nxt = _next_order(order, pos, robots, blockers, moved)
            return nxt is not None and tuple(nxt) not in tried

        plans, failed_pos, blockers, obstacles, stopped = attempt(order, give_up)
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
            keep_states_of(order)

    # Better orders for the sum of arrival times: a robot that waits long for one planned before it
    # is moved just before that one, and the new order is kept when the fleet arrives sooner.
    def flowtime(plans):
        return sum(p.arrival for p in plans if p.solved)

    # only when every robot that any order could plan is planned (the others fail in every order)
    if all(p.solved or p.stats.get("static") for p in best[1]):
        _, plans, order, obstacles = best
        keep_states_of(order)
        flow = flowtime(plans)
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
            new_plans, failed_pos, _, new_obstacles, _ = attempt(new_order, lambda _pos, _b: True, improve_until)
            if failed_pos is None and flowtime(new_plans) < flow - 1e-9:
                order, plans, obstacles = new_order, new_plans, new_obstacles
                flow = flowtime(plans)
                improve["kept"] += 1
                skip = {who}
            keep_states_of(order)
        best = (best[0], plans, order, obstacles)
    states.clear()

    _, plans, order, _ = best
    _note_blocked_starts(scenario, plans, order)
    stats = [p.stats for p in memo.values()]  # every search made, in orders kept or not
    timing = {
        "roadmap_s": roadmap_s,
        "intervals_s": sum(s.get("intervals_s", 0.0) + s.get("attach_s", 0.0) for s in stats),
        "search_s": sum(s.get("search_s", 0.0) for s in stats),
        "total_s": time.perf_counter() - t0,
    }
    names = [robots[i].name for i in order]
    rank = {n: k for k, n in enumerate(names)}
    roadmaps.sort(key=lambda r: rank[r["robot"]])
    return FleetPlan(plans, roadmaps, timing, attempts, names, roadmap_data, searches, improve)


def path_intervals_of_plan(scenario, plan: dict) -> dict:
    """Safe intervals at the trajectory poses of each solved robot of an existing plan.

    Each robot is judged against the moving obstacles and every other robot of
    the plan (any order: a plan made elsewhere has no priorities we know of).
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
        for ob in scenario.dynamic_obstacles:
            obstacles.add(Body(ob.name, shape_vertices(ob.shape), from_spec(ob.motion, ob.scale)))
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
