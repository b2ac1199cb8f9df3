"""Conflict-based search (continuous time) over a group of robots, with SIPP as the low level.

Each robot of the group is planned alone by :func:`robot.plan_robot` against
the bodies outside the group (obstacles, robots kept as they are) and its own
:class:`constraints.Constraints`. A node of the constraint tree holds one plan
per robot and costs their sum of arrival times; the cheapest node is looked
at first. Its first conflict is the earliest pair of *segments* (a robot
standing at a node of its mission graph, or making one move) of two robots
that the safety layer finds in contact both ways: segment ``A`` of one robot
against the body of segment ``B`` of the other (the other's trajectory during
``B``, with its footprint then), and ``B`` against ``A``'s. The safety layer
never misses a contact, so one side found free is free. The conflict splits
the node in two: one robot may not do what it did during the times that
collide with the other's segment, as the same sweep computes them (a move may
not start from its departure to the end of the forbidden run holding it, as in
CCBS; a node may not be occupied during the run of unsafe times that meets its
stay), and the other likewise. Every geometric question goes to ``safety``.
"""

from __future__ import annotations

import heapq
import itertools
import time
from dataclasses import dataclass, replace

import numpy as np

from ..geometry import circumradius, shape_vertices
from ..safety import INF, EdgeSafety, ObstacleSet, node_intervals
from .bodies import footprint_schedule, robot_bodies
from .constraints import Constraints
from .kinematic import kinematics_of
from .robot import plan_robot

__all__ = ["GroupResult", "plan_group"]

TOL = 1e-9  # s: times this close are one


@dataclass
class GroupResult:
    """What a conflict-based search over a group gave: plans by robot index (None: not solved), and its cost."""

    robots: list
    plans: dict | None
    expansions: int = 0
    seconds: float = 0.0
    timed_out: bool = False
    exhausted: bool = False  # every constraint tree node was looked at: no joint plan with the rest kept

    @property
    def solved(self) -> bool:
        return self.plans is not None


@dataclass
class _Segment:
    """A robot standing at ``node`` during ``[t0, t1]`` (``key`` -1), or starting move ``key`` at ``t0``."""

    t0: float
    t1: float
    node: int
    key: int
    box: tuple


@dataclass
class _Plan:
    """A robot's plan in the tree, with its segments (and their spans and boxes as arrays)."""

    serial: int
    plan: object
    segments: list

    def __post_init__(self):
        segs = self.segments
        self.spans = np.array([(s.t0, s.t1) for s in segs], dtype=float).reshape(-1, 2)
        self.boxes = np.array([s.box for s in segs], dtype=float).reshape(-1, 4)


class _Group:
    """What the search over one group shares: the robots' graphs and legs, the outside bodies, the caches."""

    def __init__(self, fleet, members: list[int], obstacles: ObstacleSet):
        self.fleet, self.members, self.obstacles = fleet, members, obstacles
        sc = fleet.scenario
        self.margin, self.step, self.horizon = sc.planner.margin, sc.time.step, sc.time.horizon
        self.checks: dict = {}  # (robot, segment, robot, segment) -> conflict or None (segments by _ident)
        self.bodies: dict = {}  # (robot, segment) -> its body
        self.kept: dict = {}  # (robot, constraints) -> its plan
        self.serial = itertools.count()  # plans are numbered: the conflicts of two plans are kept by their numbers
        self.pairs: dict = {}  # (plan number, plan number, most) -> their first conflicts
        self.poses: dict = {}  # robot -> the poses of its mission graph's nodes
        self.reach = {}
        for i in members:
            robot = fleet.robots[i]
            shapes = [robot.shape] + [leg.shape for leg in (robot.legs or []) if leg.shape is not None]
            self.reach[i] = max(circumradius(shape_vertices(s)) for s in shapes) + self.margin
        self.low_level = 0

    def plan(self, i: int, constraints: Constraints) -> _Plan | None:
        """Robot ``i`` planned alone with ``constraints`` (None when it cannot be)."""
        fleet = self.fleet
        robot = fleet.robots[i]
        self.low_level += 1
        plan = plan_robot(robot, fleet.mission_of(robot), fleet.world, self.obstacles, fleet.scenario, (), None,
                          None, fleet.graph_of(robot), constraints=constraints)
        if not plan.solved:
            return None
        plan.footprints = footprint_schedule(robot, plan)
        if i not in self.poses:
            self.poses[i] = _poses(fleet.graph_of(robot))
        return _Plan(next(self.serial), plan, _segments(fleet.graph_of(robot), self.poses[i], plan, self.reach[i]))

    def plan_kept(self, i: int, constraints: Constraints) -> _Plan | None:
        """:meth:`plan`, kept by the robot and its constraints (a conflict looked at again plans nothing)."""
        key = (i, _key({i: constraints}))
        if key not in self.kept:
            self.kept[key] = self.plan(i, constraints)
        return self.kept[key]

    def body(self, i: int, p: _Plan, k: int) -> ObstacleSet:
        """The body of segment ``k`` of robot ``i``'s plan ``p``: its trajectory then, as a set of one robot.

        Kept by what the segment is (its node, move and times), for every plan that holds the same segment.
        """
        seg = p.segments[k]
        key = (i, _ident(seg))
        if key not in self.bodies:
            obs = ObstacleSet(self.horizon, self.step)
            for b in robot_bodies(self.fleet.robots[i], p.plan):
                lo, hi = max(b.t_from, seg.t0), min(b.t_to, seg.t1)
                if hi >= lo:
                    obs.add(replace(b, t_from=lo, t_to=hi))
            self.bodies[key] = obs
        return self.bodies[key]

    def unsafe(self, i: int, seg: _Segment, obs: ObstacleSet) -> tuple[np.ndarray, np.ndarray]:
        """Robot ``i``'s unsafe times for ``seg``'s action against ``obs``: occupancy of its node, or departures."""
        graph = self.fleet.graph_of(self.fleet.robots[i])
        legs = self.fleet.mission_of(self.fleet.robots[i])
        if seg.key < 0:
            verts, pose = _node_pose(graph, legs, seg.node)
            return _occupancy(obs, verts, pose, self.margin)
        e, fwd = seg.key // 2, seg.key % 2 == 1
        li = int(graph.edge_layer[e])
        if li < 0:  # a dwell move: holding the stop for the dwell
            lu = int(np.searchsorted(graph.offsets, seg.node, side="right") - 1)
            verts, pose = _node_pose(graph, legs, seg.node)
            lo, hi = _occupancy(obs, verts, pose, self.margin)
            return lo - legs[lu].dwell, hi
        layer, le = graph.layers[li], int(graph.edge_local[e])
        a, b = layer.edges[le]
        es = EdgeSafety(obs, legs[li].verts, layer.nodes[[a, b]], np.array([[0, 1]]), layer.durations[le:le + 1],
                        self.margin, self.step, kinematics=kinematics_of(self.fleet.robots[i]))
        lo, hi = es.unsafe(0, bool(fwd))
        return np.asarray(lo, float), np.asarray(hi, float)


def _node_pose(graph, legs, node: int):
    """The footprint and pose of a node of a mission graph."""
    li = int(np.searchsorted(graph.offsets, node, side="right") - 1)
    if li >= len(graph.layers):
        return graph.park_verts, np.asarray(graph.park_pose[0], float)
    layer = graph.layers[li]
    return legs[li].verts, np.asarray(layer.nodes[node - layer.offset], float)


def _occupancy(obs: ObstacleSet, verts, pose, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Closed runs of times at which standing at ``pose`` is not safe (the gaps between its safe intervals)."""
    safe = node_intervals(obs, verts, pose[None, :], margin).of(0)
    lo, hi, t = [], [], 0.0
    for a, b in safe:
        if a > t + TOL:
            lo.append(t)
            hi.append(a)
        t = b
    if t < INF:
        lo.append(t)
        hi.append(INF)
    if not safe:
        lo, hi = [0.0], [INF]
    return np.asarray(lo, float), np.asarray(hi, float)


def _segments(graph, poses: np.ndarray, plan, reach: float) -> list[_Segment]:
    """A solved plan as segments: each stay at a node, each move, in time order (the last stay lasts for ever).

    ``poses`` are the mission graph's node poses (:func:`_poses`).
    """
    steps = plan.visits[0]
    poses = poses[:, :2].tolist()
    out = []
    for k, (u, arr, dep) in enumerate(steps):
        t0 = 0.0 if k == 0 else float(arr)
        t1 = INF if dep is None else float(dep)
        x, y = poses[u]
        out.append(_Segment(t0, t1, int(u), -1, (x - reach, y - reach, x + reach, y + reach)))
        if dep is None:
            break
        v, arr_v = steps[k + 1][0], float(steps[k + 1][1])
        key = _move_key(graph, int(u), int(v), arr_v - float(dep))
        x2, y2 = poses[v]
        out.append(_Segment(float(dep), arr_v, int(u), key,
                            (min(x, x2) - reach, min(y, y2) - reach, max(x, x2) + reach, max(y, y2) + reach)))
    return out


def _poses(graph) -> np.ndarray:
    """Poses of every node of a mission graph, the parking node last."""
    return np.concatenate([layer.nodes for layer in graph.layers] + [graph.park_pose])


def _move_key(graph, u: int, v: int, tau: float) -> int:
    """The traversal key ``2 * edge + forward`` of the move ``u -> v`` that takes ``tau``."""
    row = slice(graph.indptr[u], graph.indptr[u + 1])
    cands = graph.edge_of[row][graph.indices[row] == v]
    e = int(cands[np.argmin(np.abs(graph.times_all[cands] - tau))])
    return 2 * e + int(graph.edge_tail[e] == u)


def _ident(seg: _Segment) -> tuple:
    """What a segment is, whichever plan holds it: its node, move and times."""
    return seg.node, seg.key, seg.t0, seg.t1


def _violated(g: _Group, i: int, seg: _Segment, lo: np.ndarray, hi: np.ndarray):
    """The run of unsafe times ``seg`` falls in, as the constraint that forbids it (None: it is safe)."""
    if seg.key < 0:  # a stay: the first unsafe run that meets it
        hit = np.flatnonzero((lo < seg.t1 - TOL) & (hi > seg.t0 + TOL))
        if len(hit) == 0:
            return None
        return ("node", seg.node, float(lo[hit[0]]), float(hi[hit[0]]))
    hit = np.flatnonzero((lo <= seg.t0 + TOL) & (seg.t0 < hi - TOL))
    if len(hit) == 0:
        return None
    return ("move", seg.key, seg.t0, float(hi[hit[0]]))


def _conflicts(g: _Group, i: int, pi: _Plan, j: int, pj: _Plan, most: int) -> list:
    """The first ``most`` conflicts of robots ``i`` and ``j`` (by ``i``'s segments): ``(time, on i, on j)``.

    Only segments that overlap in time and whose boxes meet are checked (found for all pairs at once).
    """
    key = (pi.serial, pj.serial, most)
    if key in g.pairs:
        return g.pairs[key]
    a_t, b_t, a_b, b_b = pi.spans, pj.spans, pi.boxes, pj.boxes
    meet = ((a_t[:, None, 0] <= b_t[None, :, 1] + TOL) & (b_t[None, :, 0] <= a_t[:, None, 1] + TOL)
            & (a_b[:, None, 0] <= b_b[None, :, 2]) & (b_b[None, :, 0] <= a_b[:, None, 2])
            & (a_b[:, None, 1] <= b_b[None, :, 3]) & (b_b[None, :, 1] <= a_b[:, None, 3]))
    out = []
    for a, b in np.argwhere(meet).tolist():
        sa, sb = pi.segments[a], pj.segments[b]
        check = (i, _ident(sa), j, _ident(sb))
        if check not in g.checks:
            g.checks[check] = _pair(g, i, pi, a, j, pj, b)
        found = g.checks[check]
        if found is not None:
            out.append(found)
            if len(out) >= most:
                break
    g.pairs[key] = out
    return out


def _pair(g: _Group, i: int, pi: _Plan, a: int, j: int, pj: _Plan, b: int):
    """Whether segment ``a`` of ``i`` and ``b`` of ``j`` are in contact both ways; the constraints if so."""
    sa, sb = pi.segments[a], pj.segments[b]
    on_i = _violated(g, i, sa, *g.unsafe(i, sa, g.body(j, pj, b)))
    if on_i is None:
        return None
    on_j = _violated(g, j, sb, *g.unsafe(j, sb, g.body(i, pi, a)))
    if on_j is None:
        return None
    return max(sa.t0, sb.t0), on_i, on_j


def _first_conflicts(g: _Group, plans: dict, most: int) -> list:
    """The earliest conflicts among the plans, at most ``most``: ``(time, i, constraint, j, constraint)``."""
    found = []
    members = g.members
    for x, i in enumerate(members):
        for j in members[x + 1:]:
            found += [(c[0], i, c[1], j, c[2]) for c in _conflicts(g, i, plans[i], j, plans[j], most)]
    return sorted(found, key=lambda c: c[0])[:most]


def _key(cons: dict) -> tuple:
    """The constraints of a tree node, as one hashable value (times to the nanosecond)."""
    return tuple((i, tuple(sorted((k, tuple((round(a, 9), round(b, 9)) for a, b in v)) for k, v in c.nodes.items())),
                  tuple(sorted((k, tuple((round(a, 9), round(b, 9)) for a, b in v)) for k, v in c.moves.items())))
                 for i, c in sorted(cons.items()))


def _cost(plans: dict) -> float:
    return sum(p.plan.arrival for p in plans.values())


# conflicts of a node whose children are made, to split on a cardinal one, in groups of more than two robots
# (two: the first conflict); docs/design/fleet.md, "Conflict-based search": 4 solved room k = 15 in 37 expansions
# where the first conflict had not in 30 s, and lost trade-places (two robots) in 60 s where the first took 20 s
CARDINAL_AMONG = 4
FIRST_UNLESS_CARDINAL = True  # without a cardinal conflict among them, split on the first (else on the one whose
# cheaper child costs most)


def _split(g: _Group, found: list, plans: dict, cons: dict, cost: float) -> list:
    """The children of a node: those of its first cardinal conflict among ``found`` (both children cost more),
    else of the one whose cheaper child costs most (the first of equals). Children that cannot be planned are
    left out."""
    best, best_rank = None, None
    for _, i, on_i, j, on_j in found:
        kids = []
        for who, (kind, where, lo, hi) in ((i, on_i), (j, on_j)):
            new = cons[who].adding(kind, where, lo, hi)
            p = g.plan_kept(who, new)
            if p is not None:
                child, child_cons = dict(plans), dict(cons)
                child[who], child_cons[who] = p, new
                kids.append((child, child_cons))
        rank = min((_cost(c) for c, _ in kids), default=INF)
        if best_rank is None or (not FIRST_UNLESS_CARDINAL and rank > best_rank + TOL):
            best, best_rank = kids, rank
        if rank > cost + TOL and all(_cost(c) > cost + TOL for c, _ in kids):
            return kids  # cardinal
    return best


def plan_group(fleet, members: list[int], obstacles: ObstacleSet, until: float | None,
               max_nodes: int = 100_000) -> GroupResult:
    """Conflict-based search over robots ``members`` of ``fleet``, every body of ``obstacles`` kept as it moves.

    Parameters
    ----------
    fleet : attempts.Attempts
        The fleet's robots, their mission graphs and the static world.
    members : list of int
        Indices of the robots planned together.
    obstacles : ObstacleSet
        Every moving body outside the group (obstacles, robots kept).
    until : float or None
        A ``time.perf_counter()`` reading after which the search stops (the result then says ``timed_out``).
    max_nodes : int
        Constraint-tree nodes looked at, at most.

    Returns
    -------
    GroupResult
        Plans of minimum sum of arrival times on the mission graphs (when solved).
    """
    t0 = time.perf_counter()
    g = _Group(fleet, list(members), obstacles)
    root = {}
    for i in g.members:
        p = g.plan(i, Constraints())
        if p is None:
            return GroupResult(g.members, None, 0, time.perf_counter() - t0, exhausted=True)
        root[i] = p
    tie = itertools.count()
    heap = [(_cost(root), 0, next(tie), root, {i: Constraints() for i in g.members})]
    expansions, seen = 0, set()
    while heap:
        if (until is not None and time.perf_counter() > until) or expansions >= max_nodes:
            return GroupResult(g.members, None, expansions, time.perf_counter() - t0, timed_out=True)
        cost, _, _, plans, cons = heapq.heappop(heap)
        expansions += 1
        found = _first_conflicts(g, plans, CARDINAL_AMONG if len(g.members) > 2 else 1)
        if not found:
            return GroupResult(g.members, {i: p.plan for i, p in plans.items()}, expansions, time.perf_counter() - t0)
        for child, child_cons in _split(g, found, plans, cons, cost):
            key = _key(child_cons)
            if key not in seen:  # the same constraints reached by another way: the same node
                seen.add(key)
                heapq.heappush(heap, (_cost(child), -sum(len(c) for c in child_cons.values()), next(tie), child,
                                      child_cons))
    return GroupResult(g.members, None, expansions, time.perf_counter() - t0, exhausted=True)
