"""A fleet planned in one order after another, without doing again what an earlier order did.

An attempt plans the robots of one order, each against the moving obstacles
and every robot planned before it. What no order changes is made once per
fleet plan (each robot's legs and mission graph, the base imprints); a plan is
kept by the prefix of the order it was made after, so an order sharing a
prefix with one tried before reuses its plans; each robot's imprint is kept
by its plan; and with ``planner.improve_attempts`` the obstacles and imprints
after some robots of the order kept are kept, so that an attempt starts there.
"""

from __future__ import annotations

import math
import time
from functools import partial
from typing import Callable

import numpy as np

from ..util import Kept
from ..safety import ObstacleSet
from .bodies import _imprint_classes, footprint_schedule, obstacle_bodies, parking_disc, robot_bodies
from .graph import Leg, MissionGraph, PackedGraph, mission, mission_graph, mission_static, packed_graph, unpacked_graph
from .ordering import _blockers
from .robot import plan_robot
from .trajectory import RobotPlan

__all__ = ["Attempts", "GRAPH_BUDGET", "KEEP_STATES", "PACKED_BUDGET", "PROJECTED_BUDGET", "STATE_BUDGET"]

KEEP_STATES = True  # with improve_attempts, attempts start from the state kept after a shared prefix
STATE_BUDGET = 256 * 2**20  # bytes the kept states of one order may take (they are kept more sparsely beyond)
PROJECTED_BUDGET = 32 * 2**20  # bytes of robots' imprints kept for plans that come back in later orders
# bytes of robots' mission graphs kept for their next plan (in another order, or after the first pass of
# planner.order shortest-first has made them all): a PRM robot's holds its query graph, a copy of the roadmap
GRAPH_BUDGET = 128 * 2**20  # sized for fleets of PRM robots: docs/design/fleet.md, "What a fleet plan keeps"
# bytes of packed mission graphs (what a graph dropped from the ones above is made again from, quickly):
# docs/design/fleet.md, "Mission graphs packed"
PACKED_BUDGET = 320 * 2**20


class Attempts:
    """The robots of one scenario planned in the orders asked for, sharing what the orders have in common.

    Parameters
    ----------
    scenario : scenario.Scenario
    world : StaticWorld
    roadmap_of : callable
        ``roadmap_of(robot, shape)``: the roadmap the robot drives on with that footprint.
    say : callable
        Hears which robot is planned, before each search.
    progress : callable or None
        Handed to :func:`robot.plan_robot` (hears how a long search is getting on).

    Attributes
    ----------
    memo : dict
        Prefix of an order -> the plan of its last robot, made after the ones before it.
    searches : int
        Robots planned so far (a prefix shared by two orders counts once).
    attempts : int
        Orders tried after failures, the first order included (set by the caller).
    improve : dict
        ``{"tried", "kept"}``: orders tried for a lower sum of arrival times, and kept (counted by the caller).
    """

    def __init__(self, scenario, world, roadmap_of: Callable, say: Callable[[str], None],
                 progress: Callable[[str], None] | None):
        self.scenario, self.world, self.roadmap_of, self.say, self.progress = scenario, world, roadmap_of, say, progress
        self.robots = scenario.robots
        self.base = ObstacleSet(scenario.time.horizon, scenario.time.step)
        base_bodies = obstacle_bodies(scenario)
        for body in base_bodies:
            self.base.add(body)
        self.legs_of: dict[str, list[Leg]] = {}
        self.graphs = Kept(budget=GRAPH_BUDGET)  # robots' mission graphs by name: no order changes them
        self.packed = Kept(budget=PACKED_BUDGET)  # the same packed, for those dropped from graphs
        self.static_times: dict[str, float] = {}  # each robot's static shortest time, once its graph was made
        self.base_imprints, self.imprint_users = _imprint_classes(scenario, self.mission_of, self.base, base_bodies,
                                                                  self.graph_of)
        self.memo: dict[tuple, RobotPlan] = {}
        self.searches = 0
        self.attempts = 0
        self.improve = {"tried": 0, "kept": 0}
        # where each robot parks, avoided by those planned before it
        self.discs = [parking_disc(r) for r in self.robots]
        # With orders tried for a lower sum of arrival times, each re-plans the robots from some position of the
        # order kept: the obstacles and imprints after each robot of it are kept, so that an attempt starts there
        # instead of adding (and imprinting) every body before it again.
        # See docs/design/fleet.md, "Kept states for improvement attempts".
        self.keep_states = KEEP_STATES and scenario.planner.improve_attempts > 0
        # prefix of an order -> (obstacles, imprints, the keys of the imprints holding all of its bodies)
        self.states: dict[tuple, tuple] = {}
        self._stride = None  # robots between two kept states, set at the first (from the size of the imprints then)
        # (imprint key, robot, its plan) -> Imprint: a robot planned again the same is not projected again
        self.projected = Kept(budget=PROJECTED_BUDGET)

    def mission_of(self, robot) -> list[Leg]:
        """The robot's legs (made once per fleet plan)."""
        if robot.name not in self.legs_of:
            self.legs_of[robot.name] = mission(robot, partial(self.roadmap_of, robot))
        return self.legs_of[robot.name]

    def graph_of(self, robot) -> MissionGraph:
        """The robot's mission graph, kept (within ``GRAPH_BUDGET``) for its next plan, and packed (within
        ``PACKED_BUDGET``) for when it was dropped: made again from that, it is not attached again."""
        graph = self.graphs.get(robot.name)
        if graph is None:
            packed = self.packed.get(robot.name)
            if packed is not None:
                graph = unpacked_graph(packed, robot, self.mission_of(robot), self.world, self.scenario)
                self.graphs.put(robot.name, graph, graph.nbytes)
                self.static_times[robot.name] = graph.static_time
            else:
                graph = mission_graph(robot, self.mission_of(robot), self.world, self.scenario)
                self._keep_graph(robot, graph)
        return graph

    def _keep_graph(self, robot, graph: MissionGraph) -> None:
        """Keep a mission graph just made, and its packed form, for the robot's next plans."""
        packed = packed_graph(graph, self.mission_of(robot))
        if packed is not None:
            self.packed.put(robot.name, packed, packed.nbytes)
        self.graphs.put(robot.name, graph, graph.nbytes)
        self.static_times[robot.name] = graph.static_time

    def static_time(self, robot) -> float:
        """The robot's static shortest time through its mission (its mission graph's, made if not yet).

        A lattice robot's is read from its packed graph (:func:`graph.mission_static`): its mission graph is
        made when it is planned, once (made here too, it was made twice once more graphs were made than
        ``GRAPH_BUDGET`` holds, as shortest-first makes them all before planning any).
        """
        hit = self.static_times.get(robot.name)
        if hit is not None:
            return hit
        if self.graphs.get(robot.name) is None and self.packed.get(robot.name) is None:
            made = mission_static(robot, self.mission_of(robot), self.world, self.scenario)
            if isinstance(made, PackedGraph):
                self.packed.put(robot.name, made, made.nbytes)
                self.static_times[robot.name] = made.static_time
                return made.static_time
            self._keep_graph(robot, made)
            return made.static_time
        return self.graph_of(robot).static_time

    def attempt(self, order, give_up, until=None):
        """Plan the robots in ``order``; plans of a prefix planned before are reused.

        ``give_up(pos, blockers)`` is asked at the first failure whether another
        order will be tried, so that planning stops there. Past ``until`` (a
        ``time.perf_counter()`` reading) no robot is planned any more. Returns
        the plans, the first failed position (or None), its blockers, the set
        of every planned body, and whether ``give_up`` said yes.
        """
        plans, obstacles, imprints, fresh, first = self._start(order)
        failed_pos, blockers, stopped = None, set(), False
        for pos in range(first, len(order)):
            i = order[pos]
            plan = self.memo.get(tuple(order[: pos + 1]))
            if plan is None and until is not None and time.perf_counter() > until:
                return plans, pos, set(), obstacles, True  # out of time: the caller drops this order
            if plan is None:
                plan = self._plan(order, pos, obstacles, imprints)
            plans.append(plan)
            if not plan.solved and failed_pos is None and not plan.stats.get("static"):
                failed_pos = pos
                blockers = _blockers(self.robots[i], obstacles, self.scenario.planner.margin)
                stopped = give_up(pos, blockers)
                if stopped:
                    break  # planning the rest of this order would be thrown away
            if pos + 1 == len(order) and not self.scenario.planner.improve_attempts:
                break  # no robot reads its bodies: docs/design/fleet.md, "The last robot of an order is no body"
            self._add_bodies(order, pos, plan, obstacles, imprints, fresh)
        return plans, failed_pos, blockers, obstacles, stopped

    def _start(self, order):
        """``(plans, obstacles, imprints, fresh, first)`` an attempt at ``order`` starts from.

        From nothing planned (``first`` = 0), or from the state kept after the
        longest prefix that serves (see :meth:`_resume`). ``fresh``: the keys of
        the imprints that hold every body added so far.
        """
        obstacles = self.base.copy()
        imprints = {key: imp.copy() for key, imp in self.base_imprints.items()}
        fresh = set(imprints)
        plans = []
        first = self._resume(order, imprints)
        if first:
            snap_obstacles, snap_imprints, snap_fresh = self.states[tuple(order[:first])]
            obstacles = snap_obstacles.copy()
            imprints = {key: imp.copy() for key, imp in snap_imprints.items()}
            fresh = set(snap_fresh)
            plans = [self.memo[tuple(order[:p + 1])] for p in range(first)]
        return plans, obstacles, imprints, fresh, first

    def _plan(self, order, pos: int, obstacles: ObstacleSet, imprints: dict) -> RobotPlan:
        """Plan the robot at ``pos`` of ``order`` against ``obstacles``, and keep the plan by its prefix."""
        robot = self.robots[order[pos]]
        self.say(f"planning {robot.name} ({pos + 1}/{len(order)}, "
                 + (f"attempt {self.attempts})" if not self.improve["tried"] else
                    f"order {self.improve['tried']} tried for a lower sum of arrival times)"))
        later = [self.discs[j] for j in order[pos + 1:]]
        plan = plan_robot(robot, self.mission_of(robot), self.world, obstacles, self.scenario, later, imprints,
                          self.progress, self.graph_of(robot))
        self.searches += 1
        plan.footprints = footprint_schedule(robot, plan) if plan.solved else [(0.0, robot.shape)]
        self.memo[tuple(order[: pos + 1])] = plan
        return plan

    def _add_bodies(self, order, pos: int, plan: RobotPlan, obstacles: ObstacleSet, imprints: dict, fresh: set) -> None:
        """Make the robot at ``pos`` of ``order`` moving bodies for the robots after it; keep the state when due."""
        i = order[pos]
        bodies = robot_bodies(self.robots[i], plan)
        for body in bodies:
            obstacles.add(body)
        after = set(order[pos + 1:])
        for key, imp in imprints.items():
            if self.imprint_users[key] & after:  # no robot of the class reads it otherwise
                imp.merge_in(self._imprint_of(key, imp, i, plan, partial(obstacles.last, len(bodies))))
            else:
                fresh.discard(key)
        if self.keep_states and pos + 1 < len(order) and (pos + 1) % self._state_stride(imprints, len(order)) == 0:
            self.states[tuple(order[: pos + 1])] = (obstacles.copy(),
                                                    {key: imp.copy() for key, imp in imprints.items()}, set(fresh))

    def _imprint_of(self, key, imp, i: int, plan: RobotPlan, bodies: Callable):
        """Robot ``i``'s imprint under ``plan`` on ``imp`` (``bodies()``: its bodies, as a set)."""
        sig = (key, i, plan.solved, np.asarray(plan.trajectory, dtype=float).tobytes(), repr(plan.footprints))
        hit = self.projected.get(sig)
        if hit is None:
            hit = imp.project(bodies())
            self.projected.put(sig, hit, hit.nbytes)
        return hit

    def _state_stride(self, imprints: dict, n: int) -> int:
        """Keep a state after every this many robots, so that an order's states fit in STATE_BUDGET bytes."""
        if self._stride is None:
            size = sum(imp.nbytes for imp in imprints.values()) + 4096
            self._stride = max(1, math.ceil(n * size / STATE_BUDGET))
        return self._stride

    def _resume(self, order, imprints: dict) -> int:
        """How many robots of ``order`` a kept state after them lets an attempt skip (0: none).

        The state after a prefix serves when every robot of it was planned
        (a failure there must be looked at with the bodies before it) and it
        holds every imprint a robot after it reads.
        """
        if not self.keep_states:
            return 0
        limit = len(order) - 1
        for p in range(len(order) - 1):
            plan = self.memo.get(tuple(order[:p + 1]))
            if plan is None or (not plan.solved and not plan.stats.get("static")):
                limit = p
                break
        for n in range(limit, 0, -1):
            snap = self.states.get(tuple(order[:n]))
            if snap is not None:
                rest = set(order[n:])
                if all(key in snap[2] for key in imprints if self.imprint_users[key] & rest):
                    return n
        return 0

    def keep_states_of(self, order) -> None:
        """Only the states after prefixes of ``order`` are kept: the next orders tried branch from it."""
        mine = {tuple(order[:n]) for n in range(1, len(order))}
        for key in [k for k in self.states if k not in mine]:
            del self.states[key]
