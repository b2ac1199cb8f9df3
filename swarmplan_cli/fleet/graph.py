"""One robot's mission as one layered graph, and what robots sharing a query graph keep of it.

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

Robots that share a query graph (a lattice's, all at one heading) share what is
computed of it too (``_of_shared``: travel times, node and edge boxes, node trees),
and ``imprint_key`` / ``roadmap_edge_ids`` say which robots may share imprints
of the bodies planned before them and how their edges map onto the roadmap's.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from ..util import Kept
from ..geometry import StaticWorld, angle_delta, corner_poses, shape_vertices
from ..safety import EdgeSafety, LazyNodeIntervals
from ..scenario import lattice_frame
from ..roadmap import Roadmap, StraightMoves, attach, attach_lattice, edge_times, query_graph
from ..search import lower_bounds
from .kinematic import directed_times, kinematics_of

INF = float("inf")

__all__ = ["Leg", "MissionGraph", "PackedGraph", "imprint_key", "mission", "mission_graph", "mission_static",
           "packed_graph", "roadmap_edge_ids", "unpacked_graph"]


@dataclass(frozen=True)
class Leg:
    """One leg of a mission: drive with ``verts`` on ``roadmap`` to ``goal``, hold ``dwell`` s, then become ``next_verts``."""

    verts: np.ndarray
    roadmap: Roadmap
    goal: tuple
    dwell: float
    next_verts: np.ndarray
    next_shape: object = None  # scenario shape after the dwell (None: unchanged)


def mission(robot, roadmap_of: Callable) -> list[Leg]:
    """The legs of a robot: its ``legs``, or one leg to its ``goal``.

    Parameters
    ----------
    robot : scenario.Robot
    roadmap_of : callable
        ``roadmap_of(shape)``: the roadmap the robot drives on with that footprint.

    Returns
    -------
    list of Leg
        One per stop, in mission order; each leg's footprint is the one in force since the stop before.
    """
    shape = robot.shape
    legs = []
    for leg in robot.legs or [None]:
        goal = robot.goal if leg is None else leg.goal
        dwell = 0.0 if leg is None else leg.dwell
        new = shape if leg is None or leg.shape is None else leg.shape
        legs.append(Leg(shape_vertices(shape), roadmap_of(shape), tuple(goal), float(dwell), shape_vertices(new),
                        None if leg is None else leg.shape))
        shape = new
    return legs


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


STRAIGHT_SLACK = 0.1  # the first corridor holds the nodes of static paths this much longer than the shortest,
STRAIGHT_SLACK_EDGES = 4.0  # ... but at most this many median edge times longer (a long path's would be wide)
STRAIGHT_ROUNDS = 3  # corridors made around ever shorter static paths, at most
HEADING_LAYERS = True  # a rotating robot on a PRM gets heading layers in its any-angle corridor (read when used)
CHAIN_MOVES = True  # a robot with acceleration gets straight moves between all nodes of its static paths (read when used)
LAYER_STEP = 90.0  # deg: heading layers from a rotating robot's start heading to its goal's are at most this apart
# (60 spent 2-10x the search time of 90 on bench/turning.py's carts, for little less turning)
CORNER_OFFSET = 0.1  # corner poses lie this fraction of the dilation (at least 1 cm's) outside the C-obstacles
CORNER_SPACING = 1.0  # ... and at most one in a square this many dilations wide (a rounded corner gives a few)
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


def imprint_key(roadmap: Roadmap, verts: np.ndarray, speed: float, turn_rate: float, kin=None) -> tuple:
    """What robots must share to share :class:`safety.Imprints`: roadmap, footprint, travel times and kinematics.

    Parameters
    ----------
    roadmap : Roadmap
    verts : ndarray
        The footprint's vertices, ``(n, 2)``.
    speed, turn_rate : float
        The robot's top speed (m/s) and turn rate.
    kin : geometry.Kinematics, optional
        Its :func:`.kinematic.kinematics_of` (None: today's model, the only one imprinted).

    Returns
    -------
    tuple
        A hashable key (the roadmap by identity, the footprint by its bytes).
    """
    key = id(roadmap), np.ascontiguousarray(verts, dtype=float).tobytes(), float(speed), float(turn_rate)
    return key if kin is None else key + (kin,)


_EDGE_ORDER = Kept(limit=8)  # id of a roadmap's edge array -> (it, the order of its edges, their nodes in it, top node)


def roadmap_edge_ids(edges: np.ndarray, roadmap_edges: np.ndarray, n_nodes: int):
    """Index of each edge of a query graph among the roadmap's edges, and whether it is reversed there.

    Parameters
    ----------
    edges : ndarray
        The query graph's edges, ``(m, 2)`` node pairs; its first nodes are the roadmap's nodes.
    roadmap_edges : ndarray
        The roadmap's edges, ``(k, 2)``.
    n_nodes : int
        Number of nodes of the query graph.

    Returns
    -------
    ids : ndarray of int64
        Index of each query edge among ``roadmap_edges``, -1 for one that is not among them.
    flip : ndarray of bool
        Whether the query edge runs the other way round from the roadmap's.
    """
    if len(roadmap_edges) == 0:
        return np.full(len(edges), -1, dtype=np.int64), np.zeros(len(edges), dtype=bool)
    # the order of the roadmap's edges by (lower, higher) node is kept (every robot on it asks): it is the
    # order of their numbers for any node count above their nodes
    hit = _EDGE_ORDER.get(id(roadmap_edges))
    if hit is None or hit[0] is not roadmap_edges:
        lo = np.minimum(roadmap_edges[:, 0], roadmap_edges[:, 1]).astype(np.int64)
        hi = np.maximum(roadmap_edges[:, 0], roadmap_edges[:, 1]).astype(np.int64)
        order = np.argsort(lo * (int(hi.max()) + 1) + hi, kind="stable")
        hit = (roadmap_edges, order, lo[order], hi[order], int(hi.max()))
        _EDGE_ORDER.put(id(roadmap_edges), hit)
    _, order, lo_sorted, hi_sorted, top = hit
    if n_nodes <= top:  # not a node count above them: sorted by this one's numbers
        lo, hi = np.minimum(roadmap_edges[:, 0], roadmap_edges[:, 1]), np.maximum(roadmap_edges[:, 0], roadmap_edges[:, 1])
        keys = lo.astype(np.int64) * n_nodes + hi
        order = np.argsort(keys, kind="stable")
        sorted_keys = keys[order]
    else:
        sorted_keys = lo_sorted * n_nodes + hi_sorted
    q_lo, q_hi = np.minimum(edges[:, 0], edges[:, 1]), np.maximum(edges[:, 0], edges[:, 1])
    q = q_lo.astype(np.int64) * n_nodes + q_hi
    pos = np.minimum(np.searchsorted(sorted_keys, q), len(sorted_keys) - 1)
    found = sorted_keys[pos] == q
    ids = np.where(found, order[pos], -1)
    flip = found & (edges[:, 0] != roadmap_edges[np.maximum(ids, 0), 0])
    return ids, flip


@dataclass
class MissionGraph:
    """A robot's mission as one layered graph, with its static travel times: what no moving body changes.

    Built by :func:`mission_graph` and handed to :func:`robot.plan_robot`, so
    that a robot planned again (in another order) is not attached and searched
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
    turns: np.ndarray | None = None  # |turn| (deg) of each edge, for the search's tie-break (None: no rotation)
    times_back: np.ndarray | None = None  # travel time of each edge backward, where it differs (kinematics)

    @property
    def nbytes(self) -> int:
        """Memory its own arrays take (a query graph robots share is not counted)."""
        own = [self.edge_tail, self.times_all, self.edge_layer, self.edge_local, self.indptr, self.indices,
               self.edge_of, self.offsets, self.heuristic] + ([] if self.turns is None else [self.turns])
        for layer in self.layers:
            if not layer.shared:
                own += [layer.nodes, layer.edges, layer.durations]
        return sum(a.nbytes for a in own)

    @property
    def static_time(self) -> float:
        """Shortest time through the whole mission with no moving body about (inf when there is no path)."""
        return float(self.heuristic[self.s_node])


def mission_graph(robot, legs: list[Leg], world: StaticWorld, scenario) -> MissionGraph:
    """The layered graph of a robot's mission (see the module's docstring) and its static shortest times.

    Parameters
    ----------
    robot : scenario.Robot
    legs : list of Leg
        The robot's :func:`mission`.
    world : StaticWorld
        The static obstacles the query poses are attached around.
    scenario : scenario.Scenario

    Returns
    -------
    MissionGraph
        Its ``build_s`` is the time building it took.
    """
    t0 = time.perf_counter()
    layers, degrees = _leg_layers(robot, legs, world, scenario)
    return _assembled(robot, legs, layers, degrees, t0)


def mission_static(robot, legs: list[Leg], world: StaticWorld, scenario):
    """What a robot's static shortest time is read from, made with no more than it needs.

    Parameters
    ----------
    robot : scenario.Robot
    legs : list of Leg
        The robot's :func:`mission`.
    world : StaticWorld
    scenario : scenario.Scenario

    Returns
    -------
    PackedGraph or MissionGraph
        For a mission of one leg on a query graph robots share (a lattice robot's), its :class:`PackedGraph`:
        the layer and the static shortest times, without the mission's arrays (:func:`unpacked_graph` makes
        them when the robot is planned); else its :func:`mission_graph`. Either holds the same static times
        (``static_time``).
    """
    t0 = time.perf_counter()
    layers, degrees = _leg_layers(robot, legs, world, scenario)
    if len(layers) == 1 and layers[0].shared:
        layer = layers[0]
        return PackedGraph((layer,), tuple(degrees), _one_layer_heuristic(robot, layer, legs[0].dwell))
    return _assembled(robot, legs, layers, degrees, t0)


def _assembled(robot, legs: list[Leg], layers: list[_Layer], degrees: list, t0: float,
               heuristic: np.ndarray | None = None) -> MissionGraph:
    """The mission graph of the layers of :func:`_leg_layers` (``t0``: when building it began; ``heuristic``:
    its static shortest times when known)."""
    park = sum(len(layer.nodes) for layer in layers)  # the parking node follows the layers' nodes
    if len(layers) == 1 and layers[0].shared:  # a lattice robot's: made from the layer's arrays, kept
        edge_tail, times_all, times_back, edge_layer, edge_local, n_layer_edges = _one_shared_layer(layers[0],
                                                                                                    legs[0])
        edges_all = None
    else:
        edges_all, times_all, times_back, edge_layer, edge_local, n_layer_edges = _joined_edges(layers, legs, park)
        edge_tail = edges_all[:, 0].copy()
    indptr, indices, edge_of = _mission_csr(layers, edges_all, n_layer_edges, park)
    offsets = np.array([layer.offset for layer in layers] + [park])
    # the heuristic bounds both ways of an edge: the quicker one's time
    either = times_all if times_back is None else np.minimum(times_all, times_back)
    if heuristic is None:
        heuristic = _mission_heuristic(robot, layers, either, indptr, indices, edge_of, park)
    # a query graph of this robot alone keeps no CSR of its own: the mission's (built from it) serves
    layers = [layer if layer.shared else replace(layer, csr=()) for layer in layers]
    turns = _edge_turns(layers, len(edge_tail) - n_layer_edges) if robot.rotation else None
    return MissionGraph(layers, degrees, park, edge_tail, times_all, n_layer_edges, edge_layer, edge_local,
                        indptr, indices, edge_of, offsets, heuristic, layers[0].offset + layers[0].entry,
                        np.asarray(legs[-1].goal, dtype=float)[None, :], legs[-1].next_verts,
                        build_s=time.perf_counter() - t0, times_back=times_back, turns=turns)


@dataclass(frozen=True)
class PackedGraph:
    """What a :class:`MissionGraph` is made again from, small: per layer, the query graph's nodes and edges
    beyond its roadmap's (or the layer itself, when robots share its query graph), and the static shortest
    times when some layer is the robot's own.

    The rest (CSR, travel times, the mission's arrays) is a function of those and is made again by
    :func:`unpacked_graph`, much more quickly than the attachment and straight moves that found them
    (docs/design/fleet.md, "Mission graphs packed").
    """

    layers: tuple  # per layer: the _Layer (shared), or (extra nodes, extra edges, entry, exit, offset)
    degrees: tuple
    heuristic: np.ndarray | None = None

    @property
    def static_time(self) -> float | None:
        """:attr:`MissionGraph.static_time` of the graph it packs, when its static times are kept (None else)."""
        if self.heuristic is None:
            return None
        first = self.layers[0]
        entry, offset = (first.entry, first.offset) if isinstance(first, _Layer) else (first[2], first[4])
        return float(self.heuristic[offset + entry])

    @property
    def nbytes(self) -> int:
        own = [a for layer in self.layers if not isinstance(layer, _Layer) for a in layer[:2]]
        return sum(a.nbytes for a in own) + (0 if self.heuristic is None else self.heuristic.nbytes)


def _edge_keys(edges: np.ndarray, n: int) -> np.ndarray:
    """Undirected edges ``i <= j`` as the numbers ``i * n + j`` (sorted when the edges are)."""
    return np.minimum(edges[:, 0], edges[:, 1]).astype(np.int64) * n + np.maximum(edges[:, 0], edges[:, 1])


def _merged_edges(roadmap_edges: np.ndarray, extra: np.ndarray, n: int):
    """The sorted distinct edges of a query graph of ``n`` nodes: its roadmap's and the ``extra`` ones (sorted,
    none of them the roadmap's); and where the extra ones go among the roadmap's (for :func:`numpy.insert`)."""
    own = _edge_keys(roadmap_edges, n)
    more = _edge_keys(extra, n)
    at = np.searchsorted(own, more)
    key = np.insert(own, at, more)
    return np.column_stack([key // n, key % n]), at


_ROADMAP_TIMES = Kept(limit=4)  # (roadmap arrays' ids, speed, turn rate, whether no node turns) -> (arrays, times)


def _merged_times(rm: Roadmap, nodes: np.ndarray, extra: np.ndarray, at: np.ndarray, speed: float,
                  turn_rate: float) -> np.ndarray:
    """:func:`roadmap.edge_times` of the edges of :func:`_merged_edges`, the roadmap's edges' times kept.

    Each edge's time is its own (elementwise), once it is known whether any node of ``nodes`` turns; the
    roadmap's nodes lead ``nodes``.
    """
    th = nodes[:, 2]
    key = (id(rm.nodes), id(rm.edges), float(speed), float(turn_rate), bool(len(th) and np.all(th == th[0])))
    hit = _ROADMAP_TIMES.get(key)
    if hit is None or hit[0][0] is not rm.nodes or hit[0][1] is not rm.edges:
        hit = ((rm.nodes, rm.edges), edge_times(nodes, rm.edges, speed, turn_rate))
        _ROADMAP_TIMES.put(key, hit)
    return np.insert(hit[1], at, edge_times(nodes, extra, speed, turn_rate))


def packed_graph(graph: MissionGraph, legs: list[Leg]) -> PackedGraph | None:
    """``graph`` packed (see :class:`PackedGraph`); None when a layer's query graph does not hold its roadmap
    (so that packing would not save the work)."""
    out = []
    for layer, leg in zip(graph.layers, legs):
        if layer.shared:
            out.append(layer)
            continue
        rm = leg.roadmap
        n_rm, n = len(rm.nodes), len(layer.nodes)
        own = _edge_keys(rm.edges, n) if len(rm.edges) else np.zeros(0, dtype=np.int64)
        if n < n_rm or layer.nodes[:n_rm].tobytes() != np.ascontiguousarray(rm.nodes, dtype=float).tobytes() \
                or (len(own) and not np.all(own[1:] > own[:-1])):
            return None
        keys = _edge_keys(layer.edges, n)
        at = np.minimum(np.searchsorted(own, keys), max(len(own) - 1, 0))
        extra = layer.edges[~(own[at] == keys)] if len(own) else layer.edges
        if len(extra) + len(rm.edges) != len(layer.edges) or not np.array_equal(
                _merged_edges(rm.edges, extra, n)[0], layer.edges):
            return None  # the roadmap's edges are not all among the layer's
        out.append((layer.nodes[n_rm:].copy(), extra.astype(np.int32 if n < 2**31 else np.int64), layer.entry,
                    layer.exit, layer.offset))
    # the static times too when they are what a graph of the robot's own layers holds most of (roadmap moves: a
    # Dijkstra less each time); not when its straight moves take more (more graphs fit the budget). Layers all
    # shared (a lattice's) pack to nothing but the static times: a Dijkstra over the whole lattice less each time
    extra_bytes = sum(a.nbytes for item in out if not isinstance(item, _Layer) for a in item[:2])
    own_layer = any(not isinstance(item, _Layer) for item in out)
    keep = not own_layer or extra_bytes <= graph.heuristic.nbytes
    return PackedGraph(tuple(out), tuple(graph.degrees), graph.heuristic if keep else None)


def unpacked_graph(packed: PackedGraph, robot, legs: list[Leg], world: StaticWorld, scenario) -> MissionGraph:
    """The :class:`MissionGraph` that ``packed`` was made of, array for array (``build_s``: the time this took)."""
    t0 = time.perf_counter()
    planner = scenario.planner
    kin = kinematics_of(robot)
    layers = []
    for item, leg in zip(packed.layers, legs):
        if isinstance(item, _Layer):
            layers.append(item)
            continue
        extra_nodes, extra, s, g, offset = item
        rm = leg.roadmap
        nodes = np.concatenate([rm.nodes, extra_nodes]) if len(extra_nodes) else rm.nodes.copy()
        extra = extra.astype(np.int64)
        edges, at = _merged_edges(rm.edges, extra, len(nodes))
        qg = query_graph(nodes, edges, np.array([s, g], dtype=np.int64))
        if kin is None:
            durations = _merged_times(rm, qg.nodes, extra, at, robot.speed, robot.turn_rate)
        else:
            durations = _edge_times(qg, leg, world, robot, planner, kin)
        layers.append(_Layer(offset, qg.nodes, qg.edges, durations, None, None, s, g,
                             (qg.indptr, qg.indices, qg.edge_of), qg.shared))
    return _assembled(robot, legs, layers, list(packed.degrees), t0, packed.heuristic)


def _edge_turns(layers: list[_Layer], n_dwell: int) -> np.ndarray:
    """How far each edge of the mission turns (deg, the short way): the layers' edges, then the dwell moves (none)."""
    parts = [np.abs(angle_delta(layer.nodes[layer.edges[:, 0], 2], layer.nodes[layer.edges[:, 1], 2]))
             for layer in layers]
    return np.concatenate(parts + [np.zeros(n_dwell)])


def _leg_layers(robot, legs: list[Leg], world: StaticWorld, scenario) -> tuple[list[_Layer], list]:
    """One layer per leg: its query graph (start or last stop to the leg's goal) and static travel times.

    Returns the layers (node offsets consecutive) and ``(start degree, goal degree)`` of each.
    """
    planner = scenario.planner
    kin = kinematics_of(robot)
    layers: list[_Layer] = []
    offset = 0
    here = np.asarray(robot.start, dtype=float)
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
        # a lattice holds its straight moves in its own neighbourhood (planner.lattice_reach)
        if planner.straight_moves and planner.roadmap is None:  # the straightened graph comes with its travel times
            qg, durations = _straightened(qg, leg, world, robot, planner, s, g, scenario, kin)
        else:
            durations = _of_shared(qg.shared, (qg.edges,), ("times", float(robot.speed), float(robot.turn_rate), kin),
                                   lambda: _edge_times(qg, leg, world, robot, planner, kin))
        layers.append(_Layer(offset, qg.nodes, qg.edges, durations, None, None, s, g, (qg.indptr, qg.indices, qg.edge_of),
                             qg.shared))
        degrees.append((int(qg.indptr[s + 1] - qg.indptr[s]), int(qg.indptr[g + 1] - qg.indptr[g])))
        offset += len(qg.nodes)
        here = goal
    return layers, degrees


def _edge_times(qg, leg: Leg, world: StaticWorld, robot, planner, kin) -> np.ndarray:
    """Travel time of each edge of ``qg``: ``(m,)`` for today's model, else ``(m, 2)`` forward and backward
    (:func:`.kinematic.directed_times`, inf where the static world forbids that way)."""
    if kin is None:
        return edge_times(qg.nodes, qg.edges, robot.speed, robot.turn_rate)
    return np.column_stack(directed_times(qg.nodes, qg.edges, kin, world, leg.verts, planner, leg.roadmap))


def _either(times: np.ndarray) -> np.ndarray:
    """Each edge's time the quicker way: the times themselves when they are one per edge."""
    return times if times.ndim == 1 else times.min(axis=1)


def _straightened(qg, leg: Leg, world: StaticWorld, robot, planner, s: int, g: int, scenario, kin=None):
    """The leg's PRM query graph with straight moves in the corridor of its static shortest paths from ``s`` to ``g``,
    and the travel time of each of its edges.

    The corridor follows the shortest paths of the graph as it is straightened: a round that shortens the
    path widens it around the new one, for at most ``STRAIGHT_ROUNDS`` rounds. A robot that rotates on a PRM
    then gets heading layers in the corridor (:class:`roadmap.StraightMoves`: its nodes at the start's and
    goal's headings, and the corner poses at those headings): one corridor with them, then up to
    ``STRAIGHT_ROUNDS - 1`` more while the path shortens.
    """
    pad = max(planner.dilation, 0.01)
    corners = None
    if not leg.roadmap.rotation:  # a translating robot's path may bend at the C-obstacles' corners
        corners = corner_poses(world, leg.verts, float(qg.nodes[s, 2]), CORNER_OFFSET * pad, CORNER_SPACING * pad)
    # not for differential drive: on diff-drive-cell its arrivals were 8-24 % earlier with layers, but its
    # planning took about 4x as long (every layer move is three sub-motions to check)
    differential = kin is not None and kin.differential
    headings = _layer_headings(qg, s, g) if HEADING_LAYERS and leg.roadmap.rotation and not differential else ()
    layer_corners = np.concatenate([corner_poses(world, leg.verts, h, CORNER_OFFSET * pad, CORNER_SPACING * pad)
                                    for h in headings]) if headings else None
    times = _of_shared(qg.shared, (qg.edges,), ("times", float(robot.speed), float(robot.turn_rate), kin),
                       lambda: _edge_times(qg, leg, world, robot, planner, kin))
    # robots on a graph they share would share the moves checked on it (a PRM's query graph is the robot's own)
    moves = _of_shared(qg.shared, (qg.nodes, qg.edges, world),
                       ("straight moves", np.ascontiguousarray(leg.verts, dtype=float).tobytes(), planner.max_edge, differential),
                       lambda: StraightMoves(qg, world, leg.verts, planner, corners=corners,
                                             turn_limit=float(robot.turn_rate / robot.speed) if leg.roadmap.rotation
                                             else None, headings=headings, layer_corners=layer_corners,
                                             checked_later=differential))
    # the rounds without layers first, so that the graph holds the one straight moves alone give
    # a robot that stops at every vertex gets the straight moves between all nodes of its shortest paths so far
    chain = np.zeros((0, 3)) if CHAIN_MOVES and kin is not None and kin.acceleration else None
    state = (np.zeros((0, 2)), INF, qg, times, chain)
    state = _rounds(state, moves, (leg, world, robot, planner, kin), s, g, layers=False)
    if headings and len(state[0]):
        state = _rounds(state, moves, (leg, world, robot, planner, kin), s, g, layers=True)
    return state[2], state[3]


def _rounds(state: tuple, moves: StraightMoves, timing: tuple, s: int, g: int, layers: bool) -> tuple:
    """Up to ``STRAIGHT_ROUNDS`` corridors, each around the points so far and the static shortest paths of the
    graph before it, while they shorten the path; ``state`` is ``(points, best time, graph, its edge times, chain)``.

    With ``layers`` the corridors hold the heading layers, and the first is made whatever the path (the layers
    are new), around the paths that would be shortest if turning took no time (with slack): the layers' own
    nodes lie along them, not along the paths a slow turn makes shortest. ``timing`` is ``(leg, world, robot,
    planner, kin)``, what the edges' travel times are made of. ``chain`` (last in ``state``; None: not asked
    for) is the poses of the nodes on the static shortest paths so far, each round's added, joined pairwise
    whatever their distance.
    """
    along, best, dense, times, chain = state
    leg, world, robot, planner, kin = timing
    for k in range(STRAIGHT_ROUNDS):
        if layers and k == 0:  # around the paths that would be shortest if turning took no time
            free = edge_times(dense.nodes, dense.edges, robot.speed, INF)
            on_path, now = _on_shortest_paths(dense, free, s, g, True)
            if np.isfinite(now):
                along = np.concatenate([along, dense.nodes[on_path, :2]])
                dense = moves.around(along, layers=True, chain=chain)
                times = _edge_times(dense, leg, world, robot, planner, kin)
            continue
        on_path, now = _on_shortest_paths(dense, _either(times), s, g, k == 0)
        if not now < best - 1e-9 * max(1.0, now):
            break
        best = now
        along = np.concatenate([along, dense.nodes[on_path, :2]])
        if chain is not None:
            path = _on_shortest_paths(dense, _either(times), s, g)[0] if k == 0 else on_path  # no slack
            chain = np.concatenate([chain, dense.nodes[path]])
        dense = moves.around(along, layers=layers, chain=chain)
        times = _edge_times(dense, leg, world, robot, planner, kin)
    return along, best, dense, times, chain


def _layer_headings(qg, s: int, g: int) -> tuple:
    """The headings of the leg's heading layers: its start's, then steps of at most ``LAYER_STEP`` the short way
    round to its goal's (modulo 360; one layer when they agree)."""
    hs, hg = float(qg.nodes[s, 2]), float(qg.nodes[g, 2])
    need = float(angle_delta(hs, hg))
    steps = int(np.ceil(abs(need) / LAYER_STEP - 1e-9))
    return (hs,) + tuple(hs + need * k / steps for k in range(1, steps)) + ((hg,) if steps else ())


def _on_shortest_paths(qg, times: np.ndarray, s: int, g: int, slack: bool = False):
    """``(mask of the nodes on a static shortest path from s to g, its time)``, the time inf without a path; with
    ``slack``, of the paths up to ``STRAIGHT_SLACK`` longer (at most ``STRAIGHT_SLACK_EDGES`` median edge times)."""
    weights = times[qg.edge_of]
    ratio, cap = (0.0, 0.0)
    if slack and len(times):
        ratio, cap = STRAIGHT_SLACK, STRAIGHT_SLACK_EDGES * float(np.median(times))
    # only the nodes within the test's bound of start and goal are settled (the others cannot pass it)
    to_goal = lower_bounds(qg.indptr, qg.indices, weights, g, reversed_graph=True, until=(s, ratio, cap))
    best = float(to_goal[s])
    if not np.isfinite(best):
        return np.zeros(len(qg.nodes), dtype=bool), INF
    more = min(ratio * best, cap)
    bound = best + more + 1e-9 * max(1.0, best)
    from_start = lower_bounds(qg.indptr, qg.indices, weights, s, reversed_graph=True,
                              within=bound * (1.0 + 1e-9) + 1e-9)
    return from_start + to_goal <= bound, best


def _joined_edges(layers: list[_Layer], legs: list[Leg], park: int):
    """The mission's edges: each layer's (offset), then one dwell move per leg to the next layer's entry (or park).

    Returns ``(edges, travel times, times backward (None: the same), layer of each edge (-1: a dwell move), index
    in its layer or among the dwell moves, number of layer edges)``.
    """
    edge_parts, time_parts, back_parts = [], [], []
    directed = any(layer.durations.ndim == 2 for layer in layers)
    for layer in layers:
        edge_parts.append(layer.edges + layer.offset)
        d = layer.durations
        time_parts.append(d if d.ndim == 1 else d[:, 0])
        back_parts.append(d if d.ndim == 1 else d[:, 1])
    n_layer_edges = sum(len(e) for e in edge_parts)
    dwell_edges = []
    for k, (layer, leg) in enumerate(zip(layers, legs)):
        nxt = layers[k + 1].offset + layers[k + 1].entry if k + 1 < len(layers) else park
        dwell_edges.append((layer.offset + layer.exit, nxt))
        time_parts.append(np.array([leg.dwell]))
        back_parts.append(np.array([leg.dwell]))
    edges_all = np.concatenate(edge_parts + [np.array(dwell_edges, dtype=np.int64)])
    times_all = np.concatenate(time_parts)
    times_back = np.concatenate(back_parts) if directed else None
    edge_layer = np.concatenate([np.full(len(layer.edges), i) for i, layer in enumerate(layers)] + [np.full(len(legs), -1)])
    edge_local = np.concatenate([np.arange(len(layer.edges)) for layer in layers] + [np.arange(len(legs))])
    return edges_all, times_all, times_back, edge_layer, edge_local, n_layer_edges


def _one_shared_layer(layer: _Layer, leg: Leg):
    """:func:`_joined_edges` of a mission of one leg on a query graph robots share, less the edges themselves:
    ``(first node of each edge, travel times, times backward or None, layer of each edge, index in it, number of
    layer edges)``, the same arrays. The layer and index of each edge are the same for every robot on it (kept,
    read only); the rest is the layer's arrays with the dwell move appended.
    """
    m, d = len(layer.edges), layer.durations
    edge_tail = np.empty(m + 1, dtype=np.int64)
    edge_tail[:m], edge_tail[m] = layer.edges[:, 0], layer.exit
    times_all = np.empty(m + 1)
    times_all[:m], times_all[m] = (d if d.ndim == 1 else d[:, 0]), leg.dwell
    times_back = None
    if d.ndim == 2:
        times_back = np.empty(m + 1)
        times_back[:m], times_back[m] = d[:, 1], leg.dwell

    def numbering():
        edge_layer = np.concatenate([np.full(m, 0), np.full(1, -1)])
        edge_local = np.concatenate([np.arange(m), np.arange(1)])
        for arr in (edge_layer, edge_local):
            arr.flags.writeable = False
        return edge_layer, edge_local

    edge_layer, edge_local = _of_shared(True, (layer.edges,), "edge numbering", numbering)
    return edge_tail, times_all, times_back, edge_layer, edge_local, m


def _inserted(a: np.ndarray, at: int, value) -> np.ndarray:
    """``np.insert(a, at, value)`` of a 1-d array and one value, by slices."""
    out = np.empty(len(a) + 1, dtype=a.dtype)
    out[:at], out[at], out[at + 1:] = a[:at], value, a[at:]
    return out


def _mission_csr(layers: list[_Layer], edges_all: np.ndarray | None, n_layer_edges: int, park: int):
    """``(indptr, indices, edge_of)`` of the mission graph.

    Layer edges go both ways, dwell moves one way only; each row is sorted by neighbour.
    """
    if len(layers) == 1:  # the query graph's own CSR with the dwell move added at the end of its row (park is last)
        ip, ix, eo = layers[0].csr
        ex = layers[0].exit
        indptr = np.concatenate([ip[:ex + 1], ip[ex + 1:] + 1, [ip[-1] + 1]])
        return indptr, _inserted(ix, int(ip[ex + 1]), park), _inserted(eo, int(ip[ex + 1]), n_layer_edges)
    n_dwell = len(edges_all) - n_layer_edges
    src = np.concatenate([edges_all[:n_layer_edges, 0], edges_all[:n_layer_edges, 1], edges_all[n_layer_edges:, 0]])
    dst = np.concatenate([edges_all[:n_layer_edges, 1], edges_all[:n_layer_edges, 0], edges_all[n_layer_edges:, 1]])
    eid = np.concatenate([np.arange(n_layer_edges), np.arange(n_layer_edges), n_layer_edges + np.arange(n_dwell)])
    order = np.lexsort((dst, src))
    indptr = np.searchsorted(src[order], np.arange(park + 2))
    return indptr, dst[order], eid[order]


def _mission_heuristic(robot, layers: list[_Layer], times_all, indptr, indices, edge_of, park: int) -> np.ndarray:
    """Consistent heuristic: the static shortest time from each node to the end of the mission over the whole graph."""
    if len(layers) == 1:
        return _one_layer_heuristic(robot, layers[0], times_all[-1], lambda eo: times_all[eo])
    return lower_bounds(indptr, indices, times_all[edge_of], park)


def _one_layer_heuristic(robot, layer: _Layer, dwell: float, weights_of=None) -> np.ndarray:
    """:func:`_mission_heuristic` of a mission of one leg: ``weights_of(edge_of)`` gives the times (the quicker
    way) of the layer's CSR entries, from the layer's own durations by default (the same values)."""
    # reversed, the graph is the layer's (both ways alike) and the dwell move from the park node
    ip, ix, eo = layer.csr
    if weights_of is None:
        d = layer.durations
        either = d if d.ndim == 1 else np.minimum(d[:, 0], d[:, 1])
        weights_of = either.__getitem__
    what = ("weights", float(robot.speed), float(robot.turn_rate), kinematics_of(robot))
    weights = _of_shared(layer.shared, (eo,), what, lambda: weights_of(eo))
    if dwell == 0.0:  # no dwell: the times to the stop itself, the same, with no copy of the graph
        return np.append(lower_bounds(ip, ix, weights, layer.exit, reversed_graph=True), 0.0)
    park = len(layer.nodes)
    return lower_bounds(np.append(ip, ip[-1] + 1), np.append(ix, layer.exit), np.append(weights, dwell), park,
                        reversed_graph=True)
