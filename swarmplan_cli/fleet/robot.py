"""One robot's query: attach its poses, project the moving bodies, run SIPP, make the trajectory.

A mission is a list of legs. Leg ``l`` drives from the previous stop (or the
start) to stop ``l`` with the footprint in force then, on that footprint's
roadmap; at the stop the robot holds the pose for ``dwell`` seconds with the
old footprint, after which the new one applies. The search runs over one
layered graph: one copy of the query graph per leg, joined by *dwell moves*
from stop ``l`` in layer ``l`` to the same pose in layer ``l + 1``, and a last
one-node layer where the robot parks with its final footprint. A dwell move
takes ``dwell`` seconds; it may start only when the stop stays safe for the
old footprint throughout, and it must end in a safe interval of the stop for
the new footprint. SIPP on this graph is time-optimal over the whole mission,
not leg by leg. A robot with a plain ``goal`` is a one-leg mission without
dwell.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from functools import partial
from typing import Callable

import numpy as np
from scipy.spatial import cKDTree

from ..util import ragged, unique
from ..geometry import StaticWorld, turn_between
from ..geometry import circumradius
from ..safety import INF, EdgeSafety, LazyNodeIntervals, ObstacleSet, SegmentBoxes, merge_intervals, node_intervals
from ..util import Kept
from ..roadmap import attach_lattice
from ..scenario import lattice_frame
from ..roadmap import Roadmap, attach, edge_times
from ..search import SearchProblem, SearchResult, lower_bounds, per_traversal, sipp

__all__ = ["Leg", "MissionGraph", "RobotPlan", "mission_graph", "plan_robot", "trajectory_rows", "imprint_key",
           "roadmap_edge_ids"]


@dataclass(frozen=True)
class Leg:
    """One leg of a mission: drive with ``verts`` on ``roadmap`` to ``goal``, hold ``dwell`` s, then become ``next_verts``."""

    verts: np.ndarray
    roadmap: Roadmap
    goal: tuple
    dwell: float
    next_verts: np.ndarray
    next_shape: object = None  # scenario shape after the dwell (None: unchanged)


@dataclass
class RobotPlan:
    """Result of planning one robot."""

    name: str
    solved: bool
    arrival: float | None
    trajectory: list  # rows [t, x, y, theta_deg]
    reason: str | None = None
    path_length: float = 0.0
    wait_time: float = 0.0
    stats: dict = field(default_factory=dict)
    # (steps, poses, counts, lo, hi): the nodes visited and their safe intervals, as arrays (not compared)
    visits: tuple = field(default=(), compare=False)
    stops: list = field(default_factory=list)  # [{"goal", "arrival_time", "depart_time"}]
    switches: list = field(default_factory=list)  # [(time, leg index)]: end of each stop's dwell
    footprints: list = field(default_factory=list)  # [(from, scenario shape)], filled in by the fleet planner

    @property
    def path_nodes(self) -> list:
        """``(pose, arrival, departure, safe intervals)`` of each node visited (made when asked)."""
        if not self.visits:
            return []
        steps, poses, counts, lo, hi = self.visits
        ends, lo, hi = np.cumsum(counts).tolist(), lo.tolist(), hi.tolist()
        return [(pose, a, d, list(zip(lo[end - n:end], hi[end - n:end])))
                for (_, a, d), pose, end, n in zip(steps, poses.tolist(), ends, counts.tolist())]


POSE_TIE = 1e-9  # m and degrees: consecutive visits this close are one pose held


def trajectory_rows(poses: np.ndarray, steps: list, start_time: float = 0.0, arrival: float | None = None) -> list:
    """Rows ``[t, x, y, theta]`` for a visit list ``(pose index, arrival, departure)``.

    One row per vertex visited plus one at the end of each wait; the heading is
    unwrapped so consecutive rows turn the short way. Holding the last pose
    after ``arrival`` needs no row; the last row is at ``arrival`` (by default
    the last visit's).
    """
    rows = []
    theta = None
    for k, ((node, arrive, depart), (x, y, th)) in enumerate(zip(steps, poses[[s[0] for s in steps]].tolist())):
        theta = th if theta is None else theta + turn_between(theta, th)  # unwrapped: the short way round
        if rows and all(abs(u - v) <= POSE_TIE for u, v in zip(rows[-1][1:], (x, y, theta))):
            x, y, theta = rows[-1][1:]  # the same pose up to rounding (a stop's copy in the next layer): held exactly
        t_in = start_time if k == 0 else arrive
        if not rows or rows[-1] != [float(t_in), x, y, theta]:
            rows.append([float(t_in), x, y, theta])
        if depart is not None and depart > t_in + 1e-12:
            rows.append([float(depart), x, y, theta])
    # the robot stays at its last pose anyway: a final hold (the last dwell) needs no row, but a wait
    # before the arrival (a release, a wait for the dwell to begin) ends in one
    until = rows[-1][0] if arrival is None else float(arrival)
    while len(rows) > 1 and rows[-1][1:] == rows[-2][1:] and rows[-2][0] >= until - 1e-12:
        rows.pop()
    if rows[-1][0] > until + 1e-12 and rows[-1][1:] == rows[-2][1:]:
        rows[-1][0] = until
    return rows


@dataclass
class _Layer:
    offset: int
    nodes: np.ndarray
    edges: np.ndarray
    durations: np.ndarray
    ivs: LazyNodeIntervals | None
    safety: EdgeSafety | None
    entry: int  # local index of the pose the layer starts from
    exit: int  # local index of the stop it ends at
    csr: tuple = ()  # the query graph's (indptr, indices, edge_of)
    shared: bool = False  # the query graph is one robots share (QueryGraph.shared)


SHARED_KEPT = 32
_SHARED = Kept(limit=SHARED_KEPT)  # (ids of shared read-only arrays, what) -> (the arrays, value)


def _of_shared(shared: bool, arrays: tuple, what, compute):
    """``compute()``, kept for ``arrays`` of a query graph robots share (``QueryGraph.shared``: a lattice's own).

    Other graphs (a PRM's query graph is new for every robot) get it computed
    each time. The arrays' identity is checked, so a graph built again is not
    mistaken for the one kept.
    """
    if not shared:
        return compute()
    key = (tuple(id(a) for a in arrays), what)
    hit = _SHARED.get(key)
    if hit is None or any(x is not a for x, a in zip(hit[0], arrays)):
        hit = (arrays, compute())
        _SHARED.put(key, hit)
    return hit[1]


_OF_SCENARIO: dict = {}  # what -> (scenario, value), for the last scenario planned


def _of_scenario(scenario, what, compute):
    """``compute()``, kept while the same scenario object is planned (its fleet asks for it once per robot)."""
    hit = _OF_SCENARIO.get(what)
    if hit is None or hit[0] is not scenario:
        hit = _OF_SCENARIO[what] = (scenario, compute())
    return hit[1]


def imprint_key(roadmap: Roadmap, verts: np.ndarray, speed: float, turn_rate: float) -> tuple:
    """What robots must share to share :class:`intervals.Imprints`: roadmap, footprint and travel times."""
    return id(roadmap), np.ascontiguousarray(verts, dtype=float).tobytes(), float(speed), float(turn_rate)


def roadmap_edge_ids(edges: np.ndarray, roadmap_edges: np.ndarray, n_nodes: int):
    """Index of each edge of a query graph among the roadmap's edges (-1: not one of them), and whether it is reversed there.

    The query graph's first nodes are the roadmap's nodes.
    """
    if len(roadmap_edges) == 0:
        return np.full(len(edges), -1, dtype=np.int64), np.zeros(len(edges), dtype=bool)
    lo, hi = np.minimum(roadmap_edges[:, 0], roadmap_edges[:, 1]), np.maximum(roadmap_edges[:, 0], roadmap_edges[:, 1])
    keys = lo.astype(np.int64) * n_nodes + hi
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    q_lo, q_hi = np.minimum(edges[:, 0], edges[:, 1]), np.maximum(edges[:, 0], edges[:, 1])
    q = q_lo.astype(np.int64) * n_nodes + q_hi
    pos = np.minimum(np.searchsorted(sorted_keys, q), len(keys) - 1)
    found = sorted_keys[pos] == q
    ids = np.where(found, order[pos], -1)
    flip = found & (edges[:, 0] != roadmap_edges[np.maximum(ids, 0), 0])
    return ids, flip


def _unsafe_to_hold(safe_lists, dwell: float):
    """Start times ``t`` for which holding a node during ``[t, t + dwell]`` is not safe.

    ``safe_lists`` is the node's safe intervals as ``(lo list, hi list)``.

    Holding is safe when some safe interval ``[a, b]`` has ``a <= t`` and
    ``t + dwell <= b``; the forbidden starts are the complement, as the closed
    sorted intervals the search expects.
    """
    safe = list(zip(*safe_lists))
    lo = [-INF] + [b - dwell for _, b in safe]
    hi = [a for a, _ in safe] + [INF]
    keep = [k for k in range(len(lo)) if hi[k] > lo[k]]
    _, mlo, mhi = merge_intervals(np.zeros(len(keep), dtype=int), np.array([lo[k] for k in keep]),
                                  np.array([hi[k] for k in keep]), 1)
    return mlo, mhi


@dataclass
class MissionGraph:
    """A robot's mission as one layered graph, with its static travel times: what no moving body changes.

    Built by :func:`mission_graph` and handed to :func:`plan_robot`, so that a
    robot planned again (in another order) is not attached and searched
    statically again.
    """

    layers: list  # _Layer per leg (ivs and safety unset)
    degrees: list  # (start degree, goal degree) per leg
    park: int  # the parking node, last of the graph
    edge_tail: np.ndarray  # first node of each edge: the layers' edges (offset), then the dwell moves
    times_all: np.ndarray
    n_layer_edges: int
    edge_layer: np.ndarray  # layer of each edge (-1: a dwell move)
    edge_local: np.ndarray  # its index in the layer (or among the dwell moves)
    indptr: np.ndarray
    indices: np.ndarray
    edge_of: np.ndarray
    offsets: np.ndarray  # first node of each layer, the parking node last
    heuristic: np.ndarray  # static shortest time from each node to the end of the mission
    s_node: int
    park_pose: np.ndarray
    park_verts: np.ndarray
    build_s: float = 0.0  # time spent building it, not yet counted in a plan's attach_s

    @property
    def nbytes(self) -> int:
        """Memory its own arrays take (a query graph robots share is not counted)."""
        own = [self.edge_tail, self.times_all, self.edge_layer, self.edge_local, self.indptr, self.indices,
               self.edge_of, self.offsets, self.heuristic]
        for layer in self.layers:
            if not layer.shared:
                own += [layer.nodes, layer.edges, layer.durations]
        return sum(a.nbytes for a in own)

    @property
    def static_time(self) -> float:
        """Shortest time through the whole mission with no moving body about (inf when there is no path)."""
        return float(self.heuristic[self.s_node])


def mission_graph(robot, legs: list[Leg], world: StaticWorld, scenario) -> MissionGraph:
    """The layered graph of a robot's mission (see the module's docstring) and its static shortest times."""
    t0 = time.perf_counter()
    planner = scenario.planner
    start = np.asarray(robot.start, dtype=float)
    layers: list[_Layer] = []
    offset = 0
    here = start
    degrees = []
    for leg in legs:
        goal = np.asarray(leg.goal, dtype=float)
        if planner.roadmap is not None:  # a lattice: query poses join it the way grid planners do
            qg = attach_lattice(leg.roadmap, world, leg.verts, planner, np.stack([here, goal]),
                                cell=_of_scenario(scenario, "cell", lambda: lattice_frame(scenario)[0]),
                                connect=planner.roadmap.lattice.connect)
        else:
            qg = attach(leg.roadmap, world, leg.verts, planner, np.stack([here, goal]))
        s, g = int(qg.query_nodes[0]), int(qg.query_nodes[1])
        durations = _of_shared(qg.shared, (qg.edges,), ("times", float(robot.speed), float(robot.turn_rate)),
                               lambda: edge_times(qg.nodes, qg.edges, robot.speed, robot.turn_rate))
        layers.append(_Layer(offset, qg.nodes, qg.edges, durations, None, None, s, g, (qg.indptr, qg.indices, qg.edge_of),
                             qg.shared))
        degrees.append((int(qg.indptr[s + 1] - qg.indptr[s]), int(qg.indptr[g + 1] - qg.indptr[g])))
        offset += len(qg.nodes)
        here = goal

    # ---- one graph: layers, dwell moves between them, the parking node last
    park = offset
    n_total = offset + 1
    edge_parts, time_parts = [], []
    for layer in layers:
        edge_parts.append(layer.edges + layer.offset)
        time_parts.append(layer.durations)
    n_layer_edges = sum(len(e) for e in edge_parts)
    dwell_edges = []
    for k, (layer, leg) in enumerate(zip(layers, legs)):
        nxt = layers[k + 1].offset + layers[k + 1].entry if k + 1 < len(layers) else park
        dwell_edges.append((layer.offset + layer.exit, nxt))
        time_parts.append(np.array([leg.dwell]))
    edges_all = np.concatenate(edge_parts + [np.array(dwell_edges, dtype=np.int64)])
    times_all = np.concatenate(time_parts)
    edge_layer = np.concatenate([np.full(len(layer.edges), i) for i, layer in enumerate(layers)] + [np.full(len(legs), -1)])
    edge_local = np.concatenate([np.arange(len(layer.edges)) for layer in layers] + [np.arange(len(legs))])

    # CSR: layer edges both ways, dwell moves one way only, each row by neighbour
    if len(layers) == 1:  # the query graph's own CSR with the dwell move added at the end of its row (park is last)
        ip, ix, eo = layers[0].csr
        ex = layers[0].exit
        indptr = np.concatenate([ip[:ex + 1], ip[ex + 1:] + 1, [ip[-1] + 1]])
        indices, edge_of = np.insert(ix, ip[ex + 1], park), np.insert(eo, ip[ex + 1], n_layer_edges)
    else:
        src = np.concatenate([edges_all[:n_layer_edges, 0], edges_all[:n_layer_edges, 1], edges_all[n_layer_edges:, 0]])
        dst = np.concatenate([edges_all[:n_layer_edges, 1], edges_all[:n_layer_edges, 0], edges_all[n_layer_edges:, 1]])
        eid = np.concatenate([np.arange(n_layer_edges), np.arange(n_layer_edges), n_layer_edges + np.arange(len(legs))])
        order = np.lexsort((dst, src))
        indptr = np.searchsorted(src[order], np.arange(n_total + 1))
        indices, edge_of = dst[order], eid[order]

    offsets = np.array([layer.offset for layer in layers] + [park])

    # consistent heuristic: the static shortest time to the end of the mission over the whole graph
    if len(layers) == 1:
        # reversed, the graph is the layer's (both ways alike) and the dwell move from the park node
        ip, ix, eo = layers[0].csr
        weights = _of_shared(layers[0].shared, (eo,), ("weights", float(robot.speed), float(robot.turn_rate)),
                             lambda: times_all[eo])
        heuristic = lower_bounds(np.append(ip, ip[-1] + 1), np.append(ix, layers[0].exit),
                                 np.append(weights, times_all[-1]), park, reversed_graph=True)
    else:
        heuristic = lower_bounds(indptr, indices, times_all[edge_of], park)
    # a query graph of this robot alone keeps no CSR of its own: the mission's (built from it) serves
    layers = [layer if layer.shared else replace(layer, csr=()) for layer in layers]
    return MissionGraph(layers, degrees, park, edges_all[:, 0].copy(), times_all, n_layer_edges, edge_layer, edge_local,
                        indptr, indices, edge_of, offsets, heuristic, layers[0].offset + layers[0].entry,
                        np.asarray(legs[-1].goal, dtype=float)[None, :], legs[-1].next_verts,
                        build_s=time.perf_counter() - t0)


def plan_robot(robot, legs: list[Leg], world: StaticWorld, obstacles: ObstacleSet, scenario, later_goals=(),
               imprints: dict | None = None, progress: Callable[[str], None] | None = None,
               graph: MissionGraph | None = None) -> RobotPlan:
    """Plan one robot's mission against the static world and every body in ``obstacles``.

    ``later_goals`` are ``(x, y, radius)`` discs around where robots planned
    after this one will park: among equally fast paths, one that touches
    fewest of them is taken. ``imprints`` maps :func:`imprint_key` to
    :class:`intervals.Imprints` holding every body of ``obstacles``; roadmap
    edges and nodes of a leg with one are read from it.
    ``progress``, when given, hears how a long search is getting on.
    ``graph`` is the mission's :func:`mission_graph` when the caller keeps it
    (made here otherwise).
    Never raises for an unsolvable query: the result says why.
    """
    t_start = time.perf_counter()
    planner = scenario.planner
    margin, step, horizon = planner.margin, scenario.time.step, scenario.time.horizon
    start = np.asarray(robot.start, dtype=float)
    if graph is None:
        graph = mission_graph(robot, legs, world, scenario)
        graph.build_s = 0.0  # counted below, from t_start
    layers = [replace(layer) for layer in graph.layers]  # this plan's intervals and edge checks go on copies
    degrees, park, park_pose, park_verts = graph.degrees, graph.park, graph.park_pose, graph.park_verts
    n_total = park + 1
    times_all, n_layer_edges = graph.times_all, graph.n_layer_edges
    edge_layer, edge_local, offsets = graph.edge_layer, graph.edge_local, graph.offsets
    indptr, indices, edge_of = graph.indptr, graph.indices, graph.edge_of
    heuristic, s_node = graph.heuristic, graph.s_node
    built_s, graph.build_s = graph.build_s, 0.0  # counted in the first plan made on it
    t_graph = time.perf_counter()
    for layer, leg in zip(layers, legs):
        key = imprint_key(leg.roadmap, leg.verts, robot.speed, robot.turn_rate)
        imp = (imprints or {}).get(key)
        ids, flip = (_of_shared(layer.shared, (layer.edges, imp.edges), "ids",
                                lambda: roadmap_edge_ids(layer.edges, imp.edges, len(layer.nodes)))
                     if imp is not None else (None, None))
        grow = circumradius(leg.verts) + margin
        # a graph robots share gets its nodes' and edges' boxes once (a PRM's query graph is new for each robot)
        shared = layer.shared
        node_boxes = _of_shared(shared, (layer.nodes,), ("node boxes", grow),
                                lambda: SegmentBoxes(layer.nodes[:, :2], layer.nodes[:, :2], grow)) if shared else None
        edge_boxes = _of_shared(
            shared, (layer.edges, layer.nodes), ("edge boxes", grow),
            lambda: SegmentBoxes(layer.nodes[layer.edges[:, 0], :2], layer.nodes[layer.edges[:, 1], :2], grow),
        ) if shared else None
        layer.ivs = LazyNodeIntervals(obstacles, leg.verts, layer.nodes, margin, imp, node_boxes)
        layer.safety = EdgeSafety(obstacles, leg.verts, layer.nodes, layer.edges, layer.durations, margin, step,
                                  imp, ids, flip, edge_boxes, whole=imp is not None or not scenario.dynamic_obstacles)
    t_iv = time.perf_counter()
    lazy_s = [0.0]  # time spent on node intervals during the search, reported as intervals
    made: dict = {}  # the parking node's intervals and the dwell moves' forbidden starts, made when first asked

    def park_csr():
        if "park" not in made:
            last = layers[-1]
            if np.array_equal(park_verts, legs[-1].verts) and np.array_equal(last.nodes[last.exit], park_pose[0]):
                made["park"] = last.ivs.csr([last.exit])  # it parks as it arrived: the goal node's own intervals
            else:
                park_ivs = node_intervals(obstacles, park_verts, park_pose, margin)
                made["park"] = (np.diff(park_ivs.ptr), park_ivs.lo, park_ivs.hi)
        return made["park"]

    def dwell_runs():
        """``(ptr, lo, hi)``: when starting to hold each stop for its dwell is not safe, stop after stop."""
        if "dwell" not in made:
            forbid = [_unsafe_to_hold(layer.ivs([layer.exit])[0], leg.dwell) for layer, leg in zip(layers, legs)]
            made["dwell"] = (np.concatenate([[0], np.cumsum([len(lo) for lo, _ in forbid])]),
                             np.concatenate([lo for lo, _ in forbid] + [np.zeros(0)]),
                             np.concatenate([hi for _, hi in forbid] + [np.zeros(0)]))
        return made["dwell"]

    def intervals(nodes):
        """Safe intervals ``(counts, lo, hi)`` of graph nodes, each from its layer's footprint (computed on demand)."""
        t = time.perf_counter()
        nodes = np.asarray(nodes, dtype=np.int64)
        which = np.searchsorted(offsets, nodes, side="right") - 1
        parts, at = [], []
        for li in unique(which).tolist():
            ks = np.flatnonzero(which == li)
            if li == len(layers):
                parts.append(tuple(np.tile(x, len(ks)) for x in park_csr()))
            else:
                parts.append(layers[li].ivs.csr(nodes[ks] - offsets[li]))
            at.append(ks)
        if len(parts) == 1:
            out = parts[0]
        else:  # back in the order asked, node after node
            counts = np.concatenate([c for c, _, _ in parts])
            order = np.argsort(np.concatenate(at), kind="stable")
            owner, local = ragged(counts[order])
            pick = (np.cumsum(counts) - counts)[order][owner] + local
            out = (counts[order], np.concatenate([lo for _, lo, _ in parts])[pick],
                   np.concatenate([hi for _, _, hi in parts])[pick])
        lazy_s[0] += time.perf_counter() - t
        return out

    # each layer's edge checks in the array form the search takes; the layers' edges are consecutive blocks
    asks = [layer.safety.departures if layer.safety.batched
            else per_traversal(partial(layer.safety.unsafe_many, windows=True)) for layer in layers]
    first_edge = np.concatenate([[0], np.cumsum([len(layer.edges) for layer in layers])])
    one_leg = len(layers) == 1  # then the layer's edges keep their ids and the one dwell move follows them

    def unsafe_departures(keys, t_los, t_his):
        if one_leg and keys[-1] < 2 * n_layer_edges:  # keys come sorted: no dwell move among them
            return asks[0](keys, t_los, t_his)
        parts = []  # (keys, first and end of each one's run in lo/hi, lo, hi, known_lo, known_hi)
        layer_of = edge_layer[keys // 2]
        for li in unique(layer_of).tolist():
            rows = np.flatnonzero(layer_of == li)
            if li < 0:  # dwell moves: from the stops' own intervals, for all times
                d = edge_local[keys[rows] // 2]
                dwell_ptr, dwell_lo, dwell_hi = dwell_runs()
                parts.append((keys[rows], dwell_ptr[d], dwell_ptr[d + 1], dwell_lo, dwell_hi,
                              np.full(len(rows), -INF), np.full(len(rows), INF)))
            else:
                base = 2 * first_edge[li]
                got, ptr, lo, hi, k_lo, k_hi = asks[li](keys[rows] - base, t_los[rows], t_his[rows])
                parts.append((got + base, ptr[:-1], ptr[1:], lo, hi, k_lo, k_hi))
        lens = np.concatenate([end - first for _, first, end, *_ in parts])
        shift = np.cumsum([0] + [len(part[3]) for part in parts])[:-1]
        owner, local = ragged(lens)
        at = np.concatenate([part[1] + sh for part, sh in zip(parts, shift)])[owner] + local
        return (np.concatenate([part[0] for part in parts]), np.concatenate([[0], np.cumsum(lens)]),
                np.concatenate([part[3] for part in parts])[at], np.concatenate([part[4] for part in parts])[at],
                np.concatenate([part[5] for part in parts]), np.concatenate([part[6] for part in parts]))

    crossings = None
    if len(later_goals):
        goals = np.asarray(later_goals, dtype=float)
        crossings = np.zeros(n_total, dtype=np.int64)
        # per layer, the nodes near each goal from a tree over its nodes (kept for a shared lattice graph),
        # a little wide; the strict test decides
        for layer, leg in zip(layers, legs):
            nodes = layer.nodes
            reach = circumradius(leg.verts)
            tree = _of_shared(layer.shared, (nodes,), "tree", lambda: cKDTree(nodes[:, :2]))
            near = tree.query_ball_point(goals[:, :2], (goals[:, 2] + reach + margin) * (1 + 1e-9) + 1e-12)
            of = np.repeat(np.arange(len(goals)), [len(k) for k in near])
            hits = np.concatenate([np.asarray(k, dtype=np.int64) for k in near] + [np.zeros(0, dtype=np.int64)])
            keep = np.hypot(nodes[hits, 0] - goals[of, 0], nodes[hits, 1] - goals[of, 1]) < reach + goals[of, 2] + margin
            crossings[layer.offset:layer.offset + len(nodes)] = np.bincount(hits[keep], minlength=len(nodes))
        crossings[park] = np.count_nonzero(np.hypot(park_pose[0, 0] - goals[:, 0], park_pose[0, 1] - goals[:, 1])
                                           < circumradius(park_verts) + goals[:, 2] + margin)

    edge_tail = graph.edge_tail

    # one leg: the search reads what is known for all times itself (imprinted edges, edges nothing comes near)
    known_edges = layers[0].safety.known_for_all_times(2 * len(times_all)) if one_leg else None

    # no path from the start is shorter than the straight line, at full speed
    poses = np.concatenate([layer.nodes for layer in layers] + [park_pose])
    from_start = np.hypot(poses[:, 0] - start[0], poses[:, 1] - start[1]) / robot.speed

    cap = min(horizon, robot.release + 2.0 * float(min(heuristic[s_node], horizon)) + 10.0)
    while True:
        if not np.isfinite(heuristic[s_node]):
            result = SearchResult(False, None, reason="start and goal are not connected on the roadmap "
                                  "(no path even without moving obstacles)")
            break
        problem = SearchProblem(
            indptr, indices, edge_of, times_all, edge_tail, None, None, None,
            unsafe_departures, heuristic, s_node, park, release=robot.release, horizon=cap, intervals=intervals,
            crossings=crossings, known_edges=known_edges, from_start=from_start,
            tick=None if progress is None else
            (lambda n: progress(f"planning {robot.name}: {n} states expanded in {time.perf_counter() - t_start:.0f} s")),
        )
        result = sipp(problem)
        if result.solved or not result.pruned or cap >= horizon:
            break
        cap = min(horizon, 2.0 * cap)
    t_end = time.perf_counter()
    stats = {
        "attach_s": t_graph - t_start + built_s,
        "intervals_s": t_iv - t_graph + lazy_s[0],  # node intervals, computed as the search reaches nodes
        "search_s": t_end - t_iv - lazy_s[0],  # includes lazily computed edge checks
        "expansions": result.expansions,
        "edges_checked": sum(layer.safety.computed for layer in layers),
        "start_degree": degrees[0][0],
        "goal_degree": degrees[-1][1],
        # not even the static world lets it through: no planning order can help
        "static": not bool(np.isfinite(heuristic[s_node])),
    }
    if not result.solved:
        reason = result.reason
        for k, (ds, dg) in enumerate(degrees):
            what = "the goal" if len(legs) == 1 else f"stop {k}"
            if ds == 0:
                reason = "the start cannot be connected to the roadmap" if k == 0 else f"stop {k - 1} cannot be left on the roadmap"
                break
            if dg == 0:
                reason = f"{what} cannot be connected to the roadmap"
                break
        row = [0.0, *(float(v) for v in start)]
        return RobotPlan(robot.name, False, None, [row], reason, stats=stats)

    steps = result.steps
    on_path = [u for u, _, _ in steps]
    layer_of = dict(zip(on_path, (np.searchsorted(offsets, on_path, side="right") - 1).tolist()))
    # the parking node repeats the last stop: its arrival is the end of the last dwell
    stops, switches, moving = [], [], 0.0
    for (u, a_u, d_u), (v, a_v, _) in zip(steps[:-1], steps[1:]):
        lu, lv = layer_of[u], layer_of[v]
        if lu != lv:  # a dwell move from stop lu
            stops.append({"goal": [float(x) for x in legs[lu].goal], "arrival_time": float(d_u), "depart_time": None})
            switches.append((float(a_v), lu))
        else:
            moving += float(a_v - d_u)
    for k, st in enumerate(stops):
        # it leaves the stop when it departs from the next layer's entry (or never, for the last)
        nxt = [d for (u, a, d) in steps if layer_of[u] == k + 1 and u == layers[k + 1].offset + layers[k + 1].entry] if k + 1 < len(layers) else []
        st["depart_time"] = float(nxt[0]) if nxt and nxt[0] is not None else None
    visits = (steps, poses[on_path], *result.intervals)
    arrival = stops[-1]["arrival_time"] if stops else float(result.arrival)
    rows = trajectory_rows(poses, steps, arrival=arrival)
    arr = np.asarray(rows)
    length = float(np.sum(np.hypot(np.diff(arr[:, 1]), np.diff(arr[:, 2])))) if len(arr) > 1 else 0.0
    waits = max(0.0, float(result.arrival) - moving - sum(leg.dwell for leg in legs))
    return RobotPlan(robot.name, True, arrival, rows, None, length, waits, stats, visits, stops, switches)
