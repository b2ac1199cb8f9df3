"""Planned robots as moving bodies for the robots after them, and the imprints that hold those bodies.

A planned robot follows its trajectory with the footprint in force at each
time; an unplanned one stays at its start. On a roadmap that enough robots
share, the bodies are imprinted once onto the whole roadmap
(:class:`safety.Imprints`) instead of being asked for by every search.
"""

from __future__ import annotations

import hashlib

import numpy as np

from ..util import Kept
from ..geometry import circumradius, shape_vertices
from ..safety import Body, Imprints, ObstacleSet
from ..scenario import Motion, PathMotion, from_spec, stationary
from ..roadmap import edge_times, kept_for
from .graph import imprint_key
from .kinematic import kinematics_of
from .trajectory import RobotPlan

__all__ = ["IMPRINT_FROM", "footprint_schedule", "imprint_node_ids", "obstacle_bodies", "parking_disc",
           "robot_bodies"]


def obstacle_bodies(scenario) -> list[Body]:
    """The scenario's moving and growing obstacles as moving bodies, in file order."""
    return [Body(ob.name, shape_vertices(ob.shape), from_spec(ob.motion, ob.scale)) for ob in scenario.dynamic_obstacles]


def robot_bodies(robot, plan: RobotPlan | None) -> list[Body]:
    """The moving bodies a robot is for robots planned after it (at its start when unplanned).

    A robot whose footprint changes at its stops is one body per footprint,
    each for the time that footprint is in force.

    Parameters
    ----------
    robot : scenario.Robot
    plan : RobotPlan or None
        Its plan (None, or unsolved: it stays at its start).

    Returns
    -------
    list of Body
    """
    if plan is None or not plan.solved:
        return [Body(robot.name, shape_vertices(robot.shape), stationary(robot.start))]
    rows = np.asarray(plan.trajectory, dtype=float)
    # an accelerated plan's rows sample its speed profile (1 cm apart from it): as a body it is cut by how far
    # it moves, not at each row (docs/design/safety.md, 'Accelerated bodies cut by travel')
    accelerated = robot.acceleration is not None or robot.angular_acceleration is not None
    motion = Motion(PathMotion(rows[:, 0], rows[:, 1:4]), by_travel=accelerated)
    schedule = footprint_schedule(robot, plan)
    bodies = []
    for k, (t_from, shape) in enumerate(schedule):
        t_to = schedule[k + 1][0] if k + 1 < len(schedule) else float("inf")
        bodies.append(Body(robot.name, shape_vertices(shape), motion, t_from, t_to))
    return bodies


def footprint_schedule(robot, plan: RobotPlan) -> list:
    """``[(from, shape)]``: the robot's footprint in force from each time on.

    Parameters
    ----------
    robot : scenario.Robot
    plan : RobotPlan
        A solved plan; its ``switches`` say when each stop's dwell ends.

    Returns
    -------
    list
        ``(time, scenario shape)`` pairs, the first at 0; consecutive shapes differ.
    """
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
    """``(x, y, radius)``: a disc around where the robot parks for good (its last goal, last footprint).

    Parameters
    ----------
    robot : scenario.Robot

    Returns
    -------
    tuple of float
        The last goal's position and the circumradius of the last footprint.
    """
    goal, shape = robot.goal, robot.shape
    for leg in robot.legs or []:
        goal = leg.goal
        shape = leg.shape if leg.shape is not None else shape
    return float(goal[0]), float(goal[1]), circumradius(shape_vertices(shape))


IMPRINT_FROM = 8  # robots of one roadmap, footprint and speed: docs/design/fleet.md, "Imprint from eight robots"
# a PRM class's imprints hold the moves to and between its robots' corner poses too (hall, 25 robots: 3.4 -> 1.9 s
# of CPU); an imprinted move's departures differ from those its search would compute in the last bits (up to
# 2e-14 s on the hall: the half-planes are made from another piece), so turning this on changed plans by that
# much (docs/design/fleet.md, 'Corner moves imprinted')
IMPRINT_CORNERS = True


def _imprint_classes(scenario, legs_of, obstacles: ObstacleSet, bodies: list, graph_of=None):
    """:class:`Imprints` for each roadmap, footprint and speed that enough robots share, holding ``bodies``.

    Projecting each planned robot once onto the whole roadmap pays when many
    robots come after it; a few robots ask only for what their searches reach.
    Roadmaps with rotation are left out: a turning edge is checked as many
    sub-motions, and projecting a body onto all of them costs more than the
    searches ask for (see docs/design/fleet.md, "No imprints with rotation").

    With ``graph_of`` (robot -> its :class:`graph.MissionGraph`), the straight moves between roadmap nodes of
    the robots of a class are imprinted with the roadmap's edges (see docs/design/fleet.md, "Straight moves
    imprinted").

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
            key = imprint_key(leg.roadmap, leg.verts, robot.speed, robot.turn_rate, kinematics_of(robot))
            users.setdefault(key, set()).add(i)
            legs_by_key[key] = (leg, robot)
    out = {}
    for key, who in users.items():
        leg, robot = legs_by_key[key]
        rm = leg.roadmap
        if len(who) < IMPRINT_FROM or rm.rotation or len(key) > 4:  # a key with kinematics: moves not imprinted
            continue
        extra = more = None
        # a PRM robot's straight moves are its own (hall, 25 robots: 13.6x -> 3.2x imprinted); an any-angle
        # lattice's are its edges, imprinted with it (docs/design/roadmap.md, 'Any-angle lattice')
        if graph_of is not None and scenario.planner.straight_moves and scenario.planner.roadmap is None:
            more, extra = _straight_pairs(rm, [scenario.robots[i] for i in sorted(who)], legs_of, graph_of, key)
        edges, durations, boxes = _imprint_frame(rm, leg.verts, robot.speed, robot.turn_rate, scenario.planner.margin,
                                                 extra, more)
        imp = Imprints(obstacles.horizon, obstacles.step, leg.verts, rm.nodes, edges, durations,
                       scenario.planner.margin, boxes, more)
        imp.add(bodies)
        out[key] = imp
    return out, {key: users[key] for key in out}


KEPT_FRAMES = 4
_FRAMES = Kept(limit=KEPT_FRAMES)  # (roadmap key, footprint, speed, turn rate, margin) -> what imprints on it share


def _pose_rows(poses: np.ndarray) -> np.ndarray:
    """Each pose as one opaque row of its bytes, so that poses are matched exactly (sorted, searched)."""
    poses = np.ascontiguousarray(poses, dtype=float)
    return poses.view(np.dtype((np.void, poses.dtype.itemsize * 3))).ravel()


def _more_of(layer, n: int, heading: float) -> np.ndarray:
    """Local indices of the layer's nodes past the roadmap's ``n`` that are neither its entry nor its exit (its
    corner poses) and stand at the roadmap's ``heading`` (so that imprinted moves are translations, as the
    roadmap's)."""
    ids = np.arange(n, len(layer.nodes))
    keep = (ids != layer.entry) & (ids != layer.exit) & (layer.nodes[ids, 2] == heading)
    return ids[keep]


def imprint_node_ids(layer, n: int, more_nodes: np.ndarray) -> np.ndarray:
    """The imprint node of each node of a PRM ``layer`` (:class:`graph._Layer`): the roadmap's ``n`` nodes keep
    their numbers, a corner pose found among ``more_nodes`` (sorted as :func:`_pose_rows`) is ``n`` plus its row
    there, and every other node (the query poses) is -1."""
    ids = np.full(len(layer.nodes), -1, dtype=np.int64)
    ids[:n] = np.arange(n)
    if len(more_nodes) and len(layer.nodes) > n:
        mine = _more_of(layer, n, float(more_nodes[0, 2]))
        rows, keys = _pose_rows(more_nodes), _pose_rows(layer.nodes[mine])
        at = np.minimum(np.searchsorted(rows, keys), len(rows) - 1)
        hit = rows[at] == keys
        ids[mine[hit]] = n + at[hit]
    return ids


def _straight_pairs(rm, robots: list, legs_of, graph_of, key) -> tuple:
    """The corner poses and the straight moves of the robots' legs of imprint class ``key`` on roadmap ``rm``.

    Returns ``(more_nodes, pairs)``: the corner poses of their layers at the roadmap's heading, sorted as
    :func:`_pose_rows` (numbered ``len(rm.nodes)`` on), and the moves of the layers between roadmap nodes and those
    poses that are not roadmap edges, each the way the first layer holding it lists it (see docs/design/fleet.md,
    'Corner moves imprinted').
    """
    n = len(rm.nodes)
    layers = []
    for robot in robots:
        for layer, leg in zip(graph_of(robot).layers, legs_of(robot)):
            if imprint_key(leg.roadmap, leg.verts, robot.speed, robot.turn_rate, kinematics_of(robot)) == key:
                layers.append(layer)
    more = np.zeros((0, 3))
    if IMPRINT_CORNERS and n and np.ptp(rm.nodes[:, 2]) == 0.0:  # one heading: its corner poses come along
        found = [layer.nodes[_more_of(layer, n, float(rm.nodes[0, 2]))] for layer in layers]
        if found:
            rows = np.unique(_pose_rows(np.concatenate(found)))
            more = np.frombuffer(rows.tobytes(), dtype=float).reshape(-1, 3).copy()
    total = n + len(more)
    lo, hi = np.minimum(rm.edges[:, 0], rm.edges[:, 1]), np.maximum(rm.edges[:, 0], rm.edges[:, 1])
    own = np.sort(lo.astype(np.int64) * total + hi)  # an edge i < j as the number i * total + j
    found, ways = [], []
    for layer in layers:
        e = imprint_node_ids(layer, n, more)[layer.edges]
        e = e[(e[:, 0] >= 0) & (e[:, 1] >= 0)]
        keys = np.minimum(e[:, 0], e[:, 1]).astype(np.int64) * total + np.maximum(e[:, 0], e[:, 1])
        at = np.minimum(np.searchsorted(own, keys), max(len(own) - 1, 0))
        new = own[at] != keys if len(own) else np.ones(len(keys), dtype=bool)
        found.append(keys[new])
        ways.append(e[new] if len(more) else np.sort(e[new], axis=1))
    if not found:
        return more, np.zeros((0, 2), dtype=np.int64)
    # a corner pose's move the way the layers list it (the poses in the order they were made): it is swept from the
    # end its searches sweep it from
    keys, first = np.unique(np.concatenate(found), return_index=True)
    return more, np.concatenate(ways)[first].astype(np.int64)


def _imprint_frame(rm, verts, speed: float, turn_rate: float, margin: float, extra: np.ndarray | None = None,
                   more_nodes: np.ndarray | None = None):
    """``(edges, durations, boxes)`` of imprints on a roadmap: its edges with the lower node first, then the
    ``extra`` node pairs (straight moves, over the roadmap's nodes and then ``more_nodes``), their travel times,
    and the dict their :class:`safety.SegmentBoxes` are kept in.

    They are kept for the next scenario on the same roadmap (by content, see
    :func:`roadmap.kept_for`) and straight moves, so that its edges are not binned again for
    every plan (see docs/design/fleet.md, "Imprint frames kept by roadmap").
    """
    extra = np.zeros((0, 2), dtype=np.int64) if extra is None else np.asarray(extra, dtype=np.int64)
    more = np.zeros((0, 3)) if more_nodes is None else np.ascontiguousarray(more_nodes, dtype=float)

    def build():
        edges = np.sort(rm.edges, axis=1) if len(rm.edges) else rm.edges.copy()
        if len(extra):
            edges = np.concatenate([edges.astype(np.int64), extra])
        durations = edge_times(np.concatenate([rm.nodes, more]) if len(more) else rm.nodes, edges, speed, turn_rate)
        for arr in (edges, durations):
            arr.flags.writeable = False  # shared by the imprints of every scenario on this roadmap
        return edges, durations, {}

    key = (rm.key, np.asarray(verts, float).tobytes(), float(speed), float(turn_rate), float(margin),
           hashlib.sha1(extra.tobytes()).hexdigest() if len(extra) else "",
           hashlib.sha1(more.tobytes()).hexdigest() if len(more) else "")
    return kept_for(_FRAMES, key, rm, build)
