"""Why a robot could not be planned, in words that name the cause: a body and a time, or the robots in the way.

The search says only what it met (``search.driver``): a start taken at t = 0 or before the release, a goal
that is not free for good, or no path before the horizon. Once the fleet's order is kept, each robot left
unplanned in it is looked at again here, against the bodies it was planned against, and its reason is made
precise (docs/design/fleet.md, "Reasons that say why"):

- no path: the horizon is shorter than the static shortest time; or the robot gets through when the robots
  planned before it are left out (they are named); or the goal is free for good only later than the robot
  could be there (the body that comes back last is named); or the start is hit by a body (named, with
  the time); else the search's words stay;
- the start or the goal refused: the bodies there and when;
- start and goal not connected on the roadmap: whether the footprint fits through the free space between them
  at all (``geometry.free``: no motion joins them, only with less than ``SPARE`` to spare, or with room to
  spare, so the roadmap is too sparse there), when that can be told.

The search, and the plans, are not changed: only ``RobotPlan.reason``.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from ..geometry import (APART, JOINED, NARROW, angle_delta, circumradius, disc_free_space, footprint_free_space,
                        inradius, joined_in, shape_vertices)
from ..scenario import lattice_frame
from ..safety import INF, ObstacleSet, standing_bodies
from .bodies import footprint_schedule, obstacle_bodies, robot_bodies
from .robot import plan_robot

__all__ = ["explain_unplanned"]

# the search's reasons (search/driver.py), by their first words
NO_PATH = "no collision-free path on the roadmap before the horizon"
START_AT_0 = "the start is not free of moving bodies at t="
START_BEFORE_RELEASE = "the start is reached by a moving body at t="
GOAL_NOT_FREE = "the goal is not free for good before the horizon"
NOT_CONNECTED = "start and goal are not connected on the roadmap (no path even without moving obstacles)"  # robot.py
# a start, stop or goal with no edge to the roadmap (trajectory.unsolved_plan), by their last words
NO_EDGE = ("cannot be connected to the roadmap", "cannot be left on the roadmap")
SPARE = 0.01  # m: room around the footprint along the way for "it fits, the roadmap is too sparse"
FREE_SPACE_LIMIT = 200_000  # static obstacle vertices past which the free space is not worked out
NEAR = 1e-9  # s: runs of bodies that begin this close together begin together


def _s(t: float) -> str:
    """A time for a message: seconds to 0.01, trailing zeros dropped."""
    return f"{round(t, 2):g} s"


SHOWN = 8  # names listed in a reason, then "and N more"


def _names(names) -> str:
    names = sorted(set(names))
    more = f" and {len(names) - SHOWN} more" if len(names) > SHOWN else ""
    return ", ".join(names[:SHOWN]) + more


def explain_unplanned(fleet, plans: list, order: list) -> None:
    """Give every unplanned robot of ``plans`` (planned in ``order``) a reason that names its cause.

    Parameters
    ----------
    fleet : attempts.Attempts
        The fleet plan's state: the scenario, the world, the moving obstacles (``base``), the
        robots' missions and mission graphs.
    plans : list of RobotPlan
        The plans of the order kept, in that order; reasons are rewritten in place.
    order : list of int
        Robot indices, the order planned.
    """
    robots = fleet.robots
    # a static failure's reason is final, but for one cut by the horizon (the search's NO_PATH), which says by how much
    todo = [pos for pos, plan in enumerate(plans) if not plan.solved and plan.reason
            and (not plan.stats.get("static") or plan.reason == NO_PATH or _off_the_roadmap(plan.reason))]
    if not todo:
        return
    obstacles = fleet.base.copy()  # the moving obstacles, then each robot as the order reaches it
    asked = set(todo)
    for pos in range(todo[-1] + 1):
        i, plan = order[pos], plans[pos]
        if pos in asked:
            why = _Why(fleet, robots[i], obstacles, {robots[j].name for j in order[:pos]})
            plan.reason = why.reason(plan.reason)
        for body in robot_bodies(robots[i], plan):
            obstacles.add(body)


class _Why:
    """The reason of one unplanned robot, from the bodies it was planned against."""

    def __init__(self, fleet, robot, obstacles: ObstacleSet, earlier: set):
        self.fleet, self.robot, self.obstacles, self.earlier = fleet, robot, obstacles, earlier
        self.scenario = fleet.scenario
        self.margin = self.scenario.planner.margin
        self.graph = fleet.graph_of(robot)
        self.legs = fleet.mission_of(robot)
        # (start, period) of each moving obstacle that repeats itself, by name
        self.periods = {b.name: b.motion.period() for b in obstacle_bodies(self.scenario) if b.motion.period()}

    def at_start(self, obstacles: ObstacleSet):
        return standing_bodies(obstacles, self.legs[0].verts, self.robot.start, self.margin)

    def at_goal(self, obstacles: ObstacleSet):
        return standing_bodies(obstacles, self.graph.park_verts, self.graph.park_pose[0], self.margin)

    def reason(self, said: str) -> str:
        """The search's reason ``said``, made precise."""
        if said.startswith(START_AT_0):
            there = [(n, hi) for n, lo, hi in self.at_start(self.obstacles) if lo <= 0.0 <= hi]
            return said + ": " + "; ".join(
                f"{n} is there {'for good' if hi == INF else 'until ' + _s(hi)}" for n, hi in there) if there else said
        if said.startswith(START_BEFORE_RELEASE):
            runs = [(n, lo) for n, lo, _ in self.at_start(self.obstacles) if lo > 0.0]
            if not runs:
                return said
            first = min(lo for _, lo in runs)
            who = _names(n for n, lo in runs if lo <= first + NEAR)
            return f"the start is reached by {who} at {_s(first)}, before the release at {_s(self.robot.release)}"
        if said.startswith(GOAL_NOT_FREE):
            stay = [(n, lo) for n, lo, hi in self.at_goal(self.obstacles) if hi == INF]
            return said + ": " + "; ".join(self._stays(n, lo) for n, lo in stay) if stay else said
        if said == NO_PATH:
            return self._no_path() or said
        if _off_the_roadmap(said):
            return f"{said}: {self._not_connected()}"
        return said

    def _stays(self, name: str, lo: float) -> str:
        """A body at the goal from ``lo`` to the horizon: for good, or (a repeating one) on this pass."""
        rep = self.periods.get(name)
        if rep is None:
            return f"{name} is there from {_s(lo)} on"
        return (f"{name} comes back every {rep[1]:.1f} s (a repeating motion) and is there from {_s(lo)} to past the"
                f" horizon ({_s(self.scenario.time.horizon)}), so no wait at the goal lasts to the horizon")

    def _not_connected(self) -> str:
        """Does the footprint fit through the free space between start and goal: what can be told, and what to do."""
        legs, robot, world = self.legs, self.robot, self.fleet.world
        p = self.scenario.planner
        if p.roadmap is None:
            denser = f"raise planner.samples ({p.samples} now)"
        else:
            cell, _ = lattice_frame(self.scenario)
            denser = f"use a finer lattice (planner.roadmap.lattice.cell, {cell:g} m now)"
        grown = f"static obstacles grown by planner.dilation = {p.dilation:g} m"
        if int(shapely.get_num_coordinates(world.dilated).sum()) > FREE_SPACE_LIMIT:
            return (f"the static world is too large to tell here whether the footprint fits between start and goal;"
                    f" if it does, the roadmap is too sparse: {denser}")
        ends = [robot.start] + [leg.goal for leg in legs]
        verdicts = [self._fits(leg.verts, ends[k], ends[k + 1]) for k, leg in enumerate(legs)]
        where = [self._where(k) for k in range(len(legs))]
        for k, v in enumerate(verdicts):
            if v == APART:
                turning = ", not even turning on the way" if robot.rotation else ""
                return (f"the footprint does not fit through the free space between {where[k]}{turning}"
                        f" ({grown}, floor edges): no roadmap can join them")
        for k, v in enumerate(verdicts):
            if v == NARROW:
                return (f"the footprint fits between {where[k]} only with less than {SPARE * 100:g} cm to spare"
                        f" somewhere on the way ({grown}), too tight for the roadmap: widen the gap or lower"
                        f" planner.dilation")
        if all(v == JOINED for v in verdicts):
            ends_ = "start and goal" if len(legs) == 1 else "the ends of every leg"
            return (f"the footprint fits through the free space between {ends_} with at least {SPARE * 100:g} cm to"
                    f" spare, so the roadmap is too sparse there: {denser}")
        k = next(k for k, v in enumerate(verdicts) if v is None)
        inner = ", a disc inside it at every heading does" if inradius(legs[k].verts) > 0.0 else ""
        return (f"could not tell whether the turning footprint fits through the free space between {where[k]} (a disc"
                f" around it at every heading does not with {SPARE * 100:g} cm to spare{inner}); if it does, the"
                f" roadmap is too sparse: {denser}")

    def _where(self, k: int) -> str:
        """The two ends of leg ``k``, in words."""
        if len(self.legs) == 1:
            return "start and goal"
        src = "the start" if k == 0 else f"stop {k - 1}"  # stops counted from 0, as in plan.json
        return f"{src} and stop {k}"

    def _fits(self, verts: np.ndarray, a, b):
        """``APART``, ``JOINED`` or ``NARROW`` for a leg from pose ``a`` to ``b`` with footprint ``verts``; None: not told.

        Without rotation the footprint translates at its heading: the free space is exact. With rotation, the
        disc inscribed about the origin (inside the footprint at every heading) tells ``APART``, the
        circumscribed one (holding it at every heading, so it can turn anywhere) tells ``JOINED``, and a
        holonomic robot whose ends share a heading may also translate at it.
        """
        world, robot = self.fleet.world, self.robot
        if not robot.rotation:
            return joined_in(footprint_free_space(world, verts, float(a[2])), a, b, SPARE)
        r_in = inradius(verts)
        if r_in > 0.0 and joined_in(disc_free_space(world, r_in, outside=False), a, b, SPARE) == APART:
            return APART
        if joined_in(disc_free_space(world, circumradius(verts), outside=True), a, b, SPARE) == JOINED:
            return JOINED
        if robot.kinematics != "differential" and abs(float(angle_delta(a[2], b[2]))) < 1e-9:
            if joined_in(footprint_free_space(world, verts, float(a[2])), a, b, SPARE) == JOINED:
                return JOINED
        return None

    def _no_path(self) -> str | None:
        horizon, release = self.scenario.time.horizon, self.robot.release
        travel = self.graph.static_time
        need = release + travel
        if need >= horizon:
            parts = f" (release {_s(release)} + travel {_s(travel)})" if release > 0 else ""
            return (f"the horizon is shorter than the shortest travel time: needs at least {_s(math.ceil(need * 100) / 100)}"
                    f"{parts}, horizon {_s(horizon)}")
        if self.earlier:
            blocked = self._robots_in_the_way()
            if blocked:
                return blocked
        return self._goal_late(need) or self._start_hit()

    def _robots_in_the_way(self) -> str | None:
        """With only the moving obstacles, is there a path? Then name the earlier robots it meets."""
        alone = plan_robot(self.robot, self.legs, self.fleet.world, self.fleet.base, self.scenario,
                           graph=self.graph)
        if not alone.solved:
            return None
        met = _met_on(self.robot, alone, self.obstacles, self.margin) & self.earlier
        who = f": {_names(met)}" if met else ""
        return f"blocked by robots planned earlier{who} (without them it would arrive at {_s(alone.arrival)})"

    def _goal_late(self, need: float) -> str | None:
        """The goal is free for good only after the robot could be there: the body that comes back last."""
        runs = self.at_goal(self.fleet.base)
        if not runs:
            return None
        free = max(hi for _, _, hi in runs)
        if free <= need:
            return None
        last = [(n, lo) for n, lo, hi in runs if hi >= free - NEAR]
        back = min(lo for _, lo in last)
        return (f"the goal never stays free in time: {_names(n for n, _ in last)} comes back to it until {_s(free)}"
                f" (last at {_s(back)}), and no path waits that out before the horizon (the robot could be"
                f" there at {_s(need)})")

    def _start_hit(self) -> str | None:
        """The start is hit by a moving body: the first one, and when."""
        runs = [(n, lo) for n, lo, _ in self.at_start(self.fleet.base) if lo > 0.0]
        if not runs:
            return None
        first = min(lo for _, lo in runs)
        who = _names(n for n, lo in runs if lo <= first + NEAR)
        return f"the start is hit by {who} at {_s(first)}, before the robot can get away"


def _off_the_roadmap(reason: str) -> bool:
    """Is ``reason`` the search's "not connected", or a start, stop or goal with no edge to the roadmap?"""
    return reason == NOT_CONNECTED or reason.endswith(NO_EDGE)


def _met_on(robot, plan, obstacles: ObstacleSet, margin: float) -> set:
    """Names of the bodies that come near the robot along ``plan``'s trajectory, while it is there.

    Each row-to-row segment is swept with the footprint then in force, over its time span only (and
    the last pose from the arrival on); a turn is covered by growing the clearance by how far the turn
    moves a point of the footprint.
    """
    rows = np.asarray(plan.trajectory, dtype=float)
    seg_a, seg_b = rows[:-1], rows[1:]
    park = np.array([[rows[-1, 0], *rows[-1, 1:]]])
    a = np.concatenate([seg_a, park])
    b = np.concatenate([seg_b, np.array([[INF, *rows[-1, 1:]]])])
    schedule = footprint_schedule(robot, plan)
    froms = [t for t, _ in schedule] + [INF]
    met = set()
    for (t_from, shape), t_to in zip(schedule, froms[1:]):
        verts = shape_vertices(shape)
        turn = np.abs(np.radians(b[:, 3] - a[:, 3]))
        grow = margin + circumradius(verts) * np.minimum(turn, 2.0)
        during = (b[:, 0] >= t_from) & (a[:, 0] <= t_to)
        still = during & (a[:, 1] == b[:, 1]) & (a[:, 2] == b[:, 2])
        for pick, moving in ((still, False), (during & ~still, True)):
            if not np.any(pick):
                continue
            xa = a[pick, 1:3]
            xb = b[pick, 1:3] if moving else xa
            _, p, _, _ = obstacles.sweeps(verts, xa, xb, a[pick, 3], grow[pick], t_lo=np.maximum(a[pick, 0], t_from),
                                          t_hi=np.minimum(b[pick, 0], t_to))
            met |= {obstacles.names[k] for k in np.unique(obstacles.body_of(p))}
    return met
