"""One robot's mission planned: the layers' safety attached, SIPP run over the mission graph, the trajectory made.

The mission graph (:mod:`.graph`) is what no moving body changes; here the
moving bodies of ``obstacles`` (and the imprints holding them) become each
layer's node intervals and edge checks, answered lazily as the search asks.
"""

from __future__ import annotations

import time
from dataclasses import replace
from functools import partial
from typing import Callable

import numpy as np
from scipy.spatial import cKDTree

from ..util import ragged, unique
from ..geometry import StaticWorld, angle_delta, circumradius
from ..safety import INF, EdgeSafety, LazyNodeIntervals, ObstacleSet, SegmentBoxes, merge_intervals, node_intervals
from ..search import SearchProblem, SearchResult, per_traversal, sipp
from .graph import Leg, MissionGraph, _of_shared, imprint_key, mission_graph, roadmap_edge_ids
from .bodies import imprint_node_ids
from .kinematic import kinematics_of
from .trajectory import RobotPlan, solved_plan, unsolved_plan

__all__ = ["plan_robot"]

TURN_BEYOND_NEED = 1.0  # deg: a plan turning less than this beyond its legs' short arcs keeps its fastest path
ARC_EPS = 1e-6  # deg: a node's heading this close to an arc's end lies on it


def plan_robot(robot, legs: list[Leg], world: StaticWorld, obstacles: ObstacleSet, scenario, later_goals=(),
               imprints: dict | None = None, progress: Callable[[str], None] | None = None,
               graph: MissionGraph | None = None, constraints=None) -> RobotPlan:
    """Plan one robot's mission against the static world and every body in ``obstacles``.

    Never raises for an unsolvable query: the result says why.

    Parameters
    ----------
    robot : scenario.Robot
    legs : list of Leg
        The robot's mission (:func:`graph.mission`).
    world : StaticWorld
    obstacles : ObstacleSet
        Every moving body to keep clear of (obstacles, robots planned before).
    scenario : scenario.Scenario
    later_goals : sequence of (x, y, radius)
        Discs around where robots planned after this one will park: among
        equally fast paths, one that touches fewest of them is taken.
    imprints : dict, optional
        :func:`graph.imprint_key` -> :class:`safety.Imprints` holding every
        body of ``obstacles``; roadmap edges and nodes of a leg with one are
        read from it.
    progress : callable, optional
        Hears how a long search is getting on.
    graph : MissionGraph, optional
        The mission's :func:`graph.mission_graph` when the caller keeps it (made here otherwise).
    constraints : constraints.Constraints, optional
        Conflict-based search's constraints on this robot (nodes it may not occupy, moves it may not start, when).

    Returns
    -------
    RobotPlan
        Its ``stats`` say where the time went (``attach_s``, ``intervals_s``,
        ``search_s``), the expansions, and ``static``: no path even without
        moving bodies, or none that arrives before the horizon.
    """
    t_start = time.perf_counter()
    planner = scenario.planner
    margin, horizon = planner.margin, scenario.time.horizon
    start = np.asarray(robot.start, dtype=float)
    if graph is None:
        graph = mission_graph(robot, legs, world, scenario)
        graph.build_s = 0.0  # counted below, from t_start
    layers = [replace(layer) for layer in graph.layers]  # this plan's intervals and edge checks go on copies
    built_s, graph.build_s = graph.build_s, 0.0  # counted in the first plan made on it
    t_graph = time.perf_counter()
    _attach_safety(layers, legs, robot, obstacles, scenario, imprints)
    t_iv = time.perf_counter()
    asked = _MissionSafety(graph, layers, legs, obstacles, margin)
    crossings = _crossings(graph, layers, legs, later_goals, margin) if len(later_goals) else None
    # one leg: the search reads what is known for all times itself (imprinted edges, edges nothing comes near)
    known_edges = layers[0].safety.known_for_all_times(2 * len(graph.times_all)) if asked.one_leg else None
    if constraints and known_edges is not None:
        known_edges = constraints.asked_for(known_edges)  # a constrained move is asked for, not read
    # no path from the start is shorter than the straight line, at full speed
    poses = np.concatenate([layer.nodes for layer in layers] + [graph.park_pose])
    from_start = np.hypot(poses[:, 0] - start[0], poses[:, 1] - start[1]) / robot.speed
    tick = None if progress is None else partial(_say_expanded, progress, robot.name, t_start)
    searched = constraints.wrap(asked) if constraints else asked
    result = _search(graph, searched, robot, horizon, crossings, known_edges, from_start, tick)
    kin = kinematics_of(robot)
    slack = planner.turning_slack if constraints is None and kin is None else 0.0
    if result.solved and slack > 0 and graph.turns is not None:
        result = _turning_less(graph, searched, robot, result, poses, slack, crossings, known_edges, from_start, tick)
    t_end = time.perf_counter()
    stats = {
        "attach_s": t_graph - t_start + built_s,
        "intervals_s": t_iv - t_graph + asked.lazy_s,  # node intervals, computed as the search reaches nodes
        "search_s": t_end - t_iv - asked.lazy_s,  # includes lazily computed edge checks
        "expansions": result.expansions,
        "edges_checked": sum(layer.safety.computed for layer in layers),
        "start_degree": graph.degrees[0][0],
        "goal_degree": graph.degrees[-1][1],
        # not even the static world lets it through before the horizon: no planning order can help
        "static": not bool(robot.release + graph.heuristic[graph.s_node] <= horizon),
    }
    if not result.solved:
        return unsolved_plan(robot.name, start, legs, graph.degrees, result.reason, stats)
    return solved_plan(robot.name, legs, layers, graph.offsets, poses, result, stats, kin=kin)


def _attach_safety(layers: list, legs: list[Leg], robot, obstacles: ObstacleSet, scenario,
                   imprints: dict | None) -> None:
    """Give each layer its node intervals and edge checks against ``obstacles`` (computed as the search asks).

    A leg whose roadmap, footprint and speed have imprints reads the roadmap's
    edges and nodes from them.
    """
    margin, step = scenario.planner.margin, scenario.time.step
    kin = kinematics_of(robot)
    for layer, leg in zip(layers, legs):
        key = imprint_key(leg.roadmap, leg.verts, robot.speed, robot.turn_rate, kin)
        imp = (imprints or {}).get(key)
        ids, flip = (_of_shared(layer.shared, (layer.edges, imp.edges), "ids",
                                lambda: roadmap_edge_ids(layer.edges, imp.edges, len(layer.nodes)))
                     if imp is not None and not len(imp.more_nodes) else
                     _imprinted_ids(layer, leg.roadmap, imp) if imp is not None else (None, None))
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
                                  imp, ids, flip, edge_boxes, whole=imp is not None or not scenario.dynamic_obstacles,
                                  kinematics=kin)


def _imprinted_ids(layer, roadmap, imp) -> tuple:
    """``roadmap_edge_ids`` of a PRM layer's edges on imprints that hold corner poses' moves too: each node is
    first given its number there (:func:`bodies.imprint_node_ids`; the query poses have none)."""
    n = len(roadmap.nodes)
    mapped = imprint_node_ids(layer, n, imp.more_nodes)[layer.edges]
    on = (mapped[:, 0] >= 0) & (mapped[:, 1] >= 0)
    ids, flip = np.full(len(layer.edges), -1, dtype=np.int64), np.zeros(len(layer.edges), dtype=bool)
    ids[on], flip[on] = roadmap_edge_ids(mapped[on], imp.edges, n + len(imp.more_nodes))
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


class _MissionSafety:
    """What SIPP asks of a mission graph, answered from its layers: node safe intervals, forbidden departures.

    Its :meth:`intervals` and :meth:`unsafe_departures` are the search's
    ``SearchProblem.intervals`` and ``SearchProblem.unsafe_departures``. The
    parking node's intervals and the dwell moves' forbidden starts are made
    when first asked. ``lazy_s`` is the time spent on node intervals during
    the search (reported as intervals, not search).
    """

    def __init__(self, graph: MissionGraph, layers: list, legs: list[Leg], obstacles: ObstacleSet, margin: float):
        self.layers, self.legs, self.obstacles, self.margin = layers, legs, obstacles, margin
        self.offsets, self.edge_layer, self.edge_local = graph.offsets, graph.edge_layer, graph.edge_local
        self.n_layer_edges = graph.n_layer_edges
        self.park_pose, self.park_verts = graph.park_pose, graph.park_verts
        self.lazy_s = 0.0
        self._park = None  # the parking node's (counts, lo, hi)
        self._dwell = None  # the dwell moves' forbidden starts, (ptr, lo, hi)
        # each layer's edge checks in the array form the search takes; the layers' edges are consecutive blocks
        self.asks = [layer.safety.departures if layer.safety.arrays
                     else per_traversal(partial(layer.safety.unsafe_many, windows=True)) for layer in layers]
        self.first_edge = np.concatenate([[0], np.cumsum([len(layer.edges) for layer in layers])])
        self.one_leg = len(layers) == 1  # then the layer's edges keep their ids and the one dwell move follows them

    def park_csr(self):
        """``(counts, lo, hi)`` of the parking node, for the robot's last footprint."""
        if self._park is None:
            last = self.layers[-1]
            if (np.array_equal(self.park_verts, self.legs[-1].verts)
                    and np.array_equal(last.nodes[last.exit], self.park_pose[0])):
                # it parks as it arrived: the goal node's own intervals
                # (not every body asked again: docs/design/fleet.md, "Parking intervals from the goal node")
                self._park = last.ivs.csr([last.exit])
            else:
                park_ivs = node_intervals(self.obstacles, self.park_verts, self.park_pose, self.margin)
                self._park = (np.diff(park_ivs.ptr), park_ivs.lo, park_ivs.hi)
        return self._park

    def dwell_runs(self):
        """``(ptr, lo, hi)``: when starting to hold each stop for its dwell is not safe, stop after stop."""
        if self._dwell is None:
            forbid = [_unsafe_to_hold(layer.ivs([layer.exit])[0], leg.dwell)
                      for layer, leg in zip(self.layers, self.legs)]
            self._dwell = (np.concatenate([[0], np.cumsum([len(lo) for lo, _ in forbid])]),
                           np.concatenate([lo for lo, _ in forbid] + [np.zeros(0)]),
                           np.concatenate([hi for _, hi in forbid] + [np.zeros(0)]))
        return self._dwell

    def intervals(self, nodes):
        """Safe intervals ``(counts, lo, hi)`` of graph nodes, each from its layer's footprint (computed on demand)."""
        t = time.perf_counter()
        layers, offsets = self.layers, self.offsets
        nodes = np.asarray(nodes, dtype=np.int64)
        which = np.searchsorted(offsets, nodes, side="right") - 1
        parts, at = [], []
        for li in unique(which).tolist():
            ks = np.flatnonzero(which == li)
            if li == len(layers):
                parts.append(tuple(np.tile(x, len(ks)) for x in self.park_csr()))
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
        self.lazy_s += time.perf_counter() - t
        return out

    def unsafe_departures(self, keys, t_los, t_his):
        """Forbidden departures of traversals ``2 * edge + forward``, in the CSR form ``SearchProblem`` describes."""
        if self.one_leg and keys[-1] < 2 * self.n_layer_edges:  # keys come sorted: no dwell move among them
            return self.asks[0](keys, t_los, t_his)
        parts = []  # (keys, first and end of each one's run in lo/hi, lo, hi, known_lo, known_hi)
        layer_of = self.edge_layer[keys // 2]
        for li in unique(layer_of).tolist():
            rows = np.flatnonzero(layer_of == li)
            if li < 0:  # dwell moves: from the stops' own intervals, for all times
                d = self.edge_local[keys[rows] // 2]
                dwell_ptr, dwell_lo, dwell_hi = self.dwell_runs()
                parts.append((keys[rows], dwell_ptr[d], dwell_ptr[d + 1], dwell_lo, dwell_hi,
                              np.full(len(rows), -INF), np.full(len(rows), INF)))
            else:
                base = 2 * self.first_edge[li]
                got, ptr, lo, hi, k_lo, k_hi = self.asks[li](keys[rows] - base, t_los[rows], t_his[rows])
                parts.append((got + base, ptr[:-1], ptr[1:], lo, hi, k_lo, k_hi))
        lens = np.concatenate([end - first for _, first, end, *_ in parts])
        shift = np.cumsum([0] + [len(part[3]) for part in parts])[:-1]
        owner, local = ragged(lens)
        at = np.concatenate([part[1] + sh for part, sh in zip(parts, shift)])[owner] + local
        return (np.concatenate([part[0] for part in parts]), np.concatenate([[0], np.cumsum(lens)]),
                np.concatenate([part[3] for part in parts])[at], np.concatenate([part[4] for part in parts])[at],
                np.concatenate([part[5] for part in parts]), np.concatenate([part[6] for part in parts]))


def _crossings(graph: MissionGraph, layers: list, legs: list[Leg], later_goals, margin: float) -> np.ndarray:
    """How many of ``later_goals`` (discs robots planned later park in) each node of the mission graph touches."""
    goals = np.asarray(later_goals, dtype=float)
    crossings = np.zeros(graph.park + 1, dtype=np.int64)
    # per layer, the nodes near each goal from a tree over its nodes (kept for a shared lattice graph),
    # a little wide; the strict test decides
    for layer, leg in zip(layers, legs):
        nodes = layer.nodes
        reach = circumradius(leg.verts)
        # a query graph of the robot's own that holds its roadmap's nodes first: the roadmap's tree (kept) for
        # those, the few others tested against every goal
        rm_nodes = leg.roadmap.nodes
        if layer.shared:
            tree, n_tree = _of_shared(True, (nodes,), "tree", lambda: cKDTree(nodes[:, :2])), len(nodes)
        elif len(nodes) >= len(rm_nodes) > 0 and np.array_equal(nodes[:len(rm_nodes), :2], rm_nodes[:, :2]):
            tree = _of_shared(True, (rm_nodes,), "roadmap tree", lambda: cKDTree(rm_nodes[:, :2]))
            n_tree = len(rm_nodes)
        else:
            tree, n_tree = cKDTree(nodes[:, :2]), len(nodes)
        wide = (goals[:, 2] + reach + margin) * (1 + 1e-9) + 1e-12
        hits, of = _near_goals(tree, goals, wide)
        if n_tree < len(nodes):  # the nodes past the roadmap's, from a tree of their own
            more, who = _near_goals(cKDTree(nodes[n_tree:, :2]), goals, wide)
            hits, of = np.concatenate([hits, n_tree + more]), np.concatenate([of, who])
        keep = np.hypot(nodes[hits, 0] - goals[of, 0], nodes[hits, 1] - goals[of, 1]) < reach + goals[of, 2] + margin
        crossings[layer.offset:layer.offset + len(nodes)] = np.bincount(hits[keep], minlength=len(nodes))
    park_pose = graph.park_pose
    crossings[graph.park] = np.count_nonzero(np.hypot(park_pose[0, 0] - goals[:, 0], park_pose[0, 1] - goals[:, 1])
                                             < circumradius(graph.park_verts) + goals[:, 2] + margin)
    return crossings


def _near_goals(tree: cKDTree, goals: np.ndarray, radius: np.ndarray):
    """``(point, goal)`` of the tree's points within ``radius[k]`` of each goal ``k``."""
    near = tree.query_ball_point(goals[:, :2], radius)
    of = np.repeat(np.arange(len(goals)), [len(k) for k in near])
    return np.concatenate([np.asarray(k, dtype=np.int64) for k in near] + [np.zeros(0, dtype=np.int64)]), of


def _search(graph: MissionGraph, asked: _MissionSafety, robot, horizon: float, crossings, known_edges, from_start,
            tick, csr: tuple | None = None) -> SearchResult:
    """SIPP over the mission graph; while a move cut by the time cap may hide a path, again with the cap doubled.

    The cap starts at twice the static shortest time after the release (plus
    10 s) and never passes the horizon.
    """
    heuristic, s_node = graph.heuristic, graph.s_node
    indptr, indices, edge_of = csr if csr is not None else (graph.indptr, graph.indices, graph.edge_of)
    cap = min(horizon, robot.release + 2.0 * float(min(heuristic[s_node], horizon)) + 10.0)
    while True:
        if not np.isfinite(heuristic[s_node]):
            return SearchResult(False, None, reason="start and goal are not connected on the roadmap "
                                "(no path even without moving obstacles)")
        problem = SearchProblem(
            indptr, indices, edge_of, graph.times_all, graph.edge_tail, None, None, None,
            asked.unsafe_departures, heuristic, s_node, graph.park, release=robot.release, horizon=cap,
            intervals=asked.intervals, crossings=crossings, known_edges=known_edges, from_start=from_start, tick=tick,
            edge_turn=graph.turns,
            edge_time_back=graph.times_back,
        )
        result = sipp(problem)
        if result.solved or not result.pruned or cap >= horizon:
            return result
        cap = min(horizon, 2.0 * cap)


def _turning_less(graph: MissionGraph, asked, robot, fastest: SearchResult, poses: np.ndarray, slack: float,
                  crossings, known_edges, from_start, tick) -> SearchResult:
    """``fastest``, or a plan turning only within each leg's short arc from its start to its goal heading when it
    turns more than that, when the other arrives at most ``slack`` of its travel time later and turns less
    (docs/design/fleet.md, "Turning slack")."""
    heading = poses[:, 2]
    turned = _turned(fastest, heading)
    ends = [(layer.offset + layer.entry, layer.offset + layer.exit) for layer in graph.layers]
    arcs = np.array([float(angle_delta(heading[a], heading[b])) for a, b in ends])
    if turned <= float(np.abs(arcs).sum()) + TURN_BEYOND_NEED:
        return fastest
    on_arc = np.ones(len(poses), dtype=bool)  # the parking node (last) keeps its place
    for (a, _), arc, lo, hi in zip(ends, arcs, graph.offsets[:-1], graph.offsets[1:]):
        along = np.mod((heading[lo:hi] - heading[a]) * (1.0 if arc >= 0 else -1.0) + ARC_EPS, 360.0) - ARC_EPS
        on_arc[lo:hi] = along <= abs(arc) + ARC_EPS
    rows = np.repeat(np.arange(len(graph.indptr) - 1), np.diff(graph.indptr))
    keep = on_arc[rows] & on_arc[graph.indices]
    indptr = np.concatenate([[0], np.cumsum(np.bincount(rows[keep], minlength=len(graph.indptr) - 1))])
    limit = robot.release + (1.0 + slack) * (fastest.arrival - robot.release)
    result = _search(graph, asked, robot, limit, crossings, known_edges, from_start, tick,
                     csr=(indptr, graph.indices[keep], graph.edge_of[keep]))
    if result.solved and result.arrival <= limit and _turned(result, heading) < turned - TURN_BEYOND_NEED:
        result.expansions += fastest.expansions
        return result
    fastest.expansions += result.expansions
    return fastest


def _turned(result: SearchResult, heading: np.ndarray) -> float:
    """Total turning (deg) of a search path, each move the short way from its node's heading to the next's."""
    nodes = [step[0] for step in result.steps]
    return float(np.abs(angle_delta(heading[nodes[:-1]], heading[nodes[1:]])).sum())


def _say_expanded(progress: Callable[[str], None], name: str, t_start: float, n: int) -> None:
    """Tell ``progress`` how many states the search of robot ``name`` has expanded, and for how long it has run."""
    progress(f"planning {name}: {n} states expanded in {time.perf_counter() - t_start:.0f} s")
