"""Straight moves: a query graph densified with visibility edges in the corridor of its static shortest path.

A roadmap's paths zig-zag: a PRM's edges join random neighbours, a lattice's
point in 8 or 16 directions. A robot may instead drive straight between any
two nodes that see each other. Adding every such pair would square the
graph, so :func:`straighten` adds them where they pay: between the nodes of a
*corridor* (those within ``corridor`` of a node of a static shortest path
from start to goal) that lie within ``reach`` of each other. Each added move
is checked against the static world: a translation exactly, by the hulls it
sweeps (:meth:`StaticWorld.translations_valid`), a move that turns pose by
pose as roadmap edges are (:meth:`StaticWorld.motions_valid`); moving bodies
are the safety layer's business, which treats it as any other edge.

The roadmap's own edges stay, so the densified graph holds the plain one:
time-optimal search on it never arrives later than on the roadmap alone
(docs/design/roadmap.md, 'Straight moves').
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..geometry import StaticWorld, angle_delta
from .graph import QueryGraph, query_graph
from .lattice import _valid_motions

__all__ = ["StraightMoves", "straighten", "STRAIGHT_REACH", "STRAIGHT_CORRIDOR"]

#: Longest straight move added, in median edge lengths of the graph (see docs/design/roadmap.md).
STRAIGHT_REACH = 3.0
#: Half-width of the corridor around the static shortest path, in median edge lengths.
STRAIGHT_CORRIDOR = 1.5


def straighten(qg: QueryGraph, world: StaticWorld, verts: np.ndarray, planner, along: np.ndarray, *,
               corners: np.ndarray | None = None, turn_limit: float | None = None) -> QueryGraph:
    """The query graph with straight moves added between the nodes of the corridor around the points ``along``.

    Parameters
    ----------
    qg : QueryGraph
        A PRM's query graph (:func:`.prm.attach`); a lattice holds its straight moves in its own
        neighbourhood (:func:`.lattice.build_lattice` with ``reach``).
    world : StaticWorld
        The static world the moves are checked in.
    verts : numpy.ndarray
        Body-frame footprint, ``(n, 2)``.
    planner : scenario.Planner
        ``resolution`` and ``max_edge`` are used.
    along : numpy.ndarray
        ``(p, 2)`` points the corridor is around: the nodes of a static shortest path from start to goal, say.
    turn_limit : float, optional
        On a roadmap with rotation: the most a move may turn per metre (degrees), so that it goes at full
        speed (the robot's turn rate over its speed).
    corners : numpy.ndarray, optional
        ``(k, 3)`` valid poses (:func:`geometry.corner_poses`): those in the corridor become nodes too, joined
        by straight moves only, so that a path can bend where the shortest path of a translating robot does.

    Returns
    -------
    QueryGraph
        The same nodes (corner poses after them) and query nodes, the roadmap's edges and the valid straight
        moves; ``qg`` itself when there is nothing to add.
    """
    return StraightMoves(qg, world, verts, planner, corners=corners, turn_limit=turn_limit).around(along)


class StraightMoves:
    """Straight moves on one query graph, for corridors that grow: a move is checked once, whatever corridor holds it.

    Parameters are those of :func:`straighten`; :meth:`around` gives the densified graph for one corridor.
    """

    def __init__(self, qg: QueryGraph, world: StaticWorld, verts: np.ndarray, planner, *,
                 corners: np.ndarray | None = None, turn_limit: float | None = None):
        self.qg, self.world, self.verts, self.planner = qg, world, verts, planner
        self.turn_limit = turn_limit
        # every corner pose is numbered after the graph's nodes, so that a move keeps its number across corridors
        self.nodes = qg.nodes if corners is None or not len(corners) else np.concatenate([qg.nodes, corners])
        lengths = np.hypot(*(qg.nodes[qg.edges[:, 1], :2] - qg.nodes[qg.edges[:, 0], :2]).T)
        self.step = float(np.median(lengths)) if len(lengths) else 0.0
        self.reach = STRAIGHT_REACH * self.step
        if planner.max_edge is not None:
            self.reach = min(self.reach, float(planner.max_edge))
        self.width = STRAIGHT_CORRIDOR * self.step
        self._keys, self._ok = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=bool)  # moves checked, sorted

    def around(self, along: np.ndarray) -> QueryGraph:
        """The query graph with the valid straight moves of the corridor around the points ``along``."""
        qg, nodes, n = self.qg, self.nodes, len(self.nodes)
        if not self.step > 0.0 or not len(along):
            return qg
        pairs = _corridor_pairs(nodes, along, self.width, self.reach)
        pairs = _new_pairs(pairs, qg.edges, n)
        if self.turn_limit is not None:
            pairs = _turning_moves(nodes, pairs, self.turn_limit)
        keys = pairs[:, 0] * n + pairs[:, 1]
        at = np.minimum(np.searchsorted(self._keys, keys), max(len(self._keys) - 1, 0))
        known = (self._keys[at] == keys) if len(self._keys) else np.zeros(len(keys), dtype=bool)
        fresh = np.flatnonzero(~known)
        ok = np.zeros(len(keys), dtype=bool)
        ok[known] = self._ok[at[known]]
        if len(fresh):
            ok[fresh] = _valid(self.world, self.verts, nodes[pairs[fresh, 0]], nodes[pairs[fresh, 1]], self.planner)
            order = np.argsort(np.concatenate([self._keys, keys[fresh]]), kind="stable")
            self._keys = np.concatenate([self._keys, keys[fresh]])[order]
            self._ok = np.concatenate([self._ok, ok[fresh]])[order]
        pairs = pairs[ok]
        if not len(pairs):
            return qg
        if n > len(qg.nodes):  # corner poses that no move reaches are left out
            used = np.zeros(n, dtype=bool)
            used[:len(qg.nodes)] = True
            used[pairs.ravel()] = True
            renumber = np.cumsum(used) - 1
            nodes, pairs = nodes[used], renumber[pairs]
        return query_graph(nodes, np.concatenate([qg.edges, pairs]), qg.query_nodes)


def _corridor_pairs(nodes: np.ndarray, along: np.ndarray, width: float, reach: float) -> np.ndarray:
    """Pairs ``i < j`` of the nodes within ``width`` of ``along``, at most ``reach`` apart in the plane (pure turns
    aside)."""
    xy = nodes[:, :2]
    near = cKDTree(along).query_ball_point(xy, r=width, return_length=True)
    corridor = np.flatnonzero(near > 0)
    if len(corridor) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    local = cKDTree(xy[corridor]).query_pairs(reach, output_type="ndarray")
    pairs = corridor[local]
    moved = np.any(xy[pairs[:, 0]] != xy[pairs[:, 1]], axis=1)
    return np.sort(pairs[moved], axis=1).astype(np.int64)


def _new_pairs(pairs: np.ndarray, edges: np.ndarray, n: int) -> np.ndarray:
    """The pairs that are not edges already."""
    if not len(pairs) or not len(edges):
        return pairs
    have = np.minimum(edges[:, 0], edges[:, 1]).astype(np.int64) * n + np.maximum(edges[:, 0], edges[:, 1])
    return pairs[~np.isin(pairs[:, 0] * n + pairs[:, 1], have)]


def _turning_moves(nodes: np.ndarray, pairs: np.ndarray, turn_limit: float) -> np.ndarray:
    """The moves among ``pairs`` that turn at most ``turn_limit`` degrees per metre: at full speed, not turn-bound
    (a turning move is checked as many sub-motions, for the static world and for every moving body)."""
    a, b = nodes[pairs[:, 0]], nodes[pairs[:, 1]]
    turn = np.abs(angle_delta(a[:, 2], b[:, 2]))
    return pairs[turn <= turn_limit * np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]) + 1e-9]


def _valid(world: StaticWorld, verts, a: np.ndarray, b: np.ndarray, planner) -> np.ndarray:
    """Which moves are valid: translations by their swept hulls (exact), the others pose by pose as roadmap edges."""
    turn = np.abs(angle_delta(a[:, 2], b[:, 2])) > 1e-9
    ok = np.zeros(len(a), dtype=bool)
    ok[~turn] = world.translations_valid(verts, a[~turn], b[~turn], ends_valid=True)  # nodes are valid poses
    if turn.any():
        ok[turn] = _valid_motions(world, verts, a[turn], b[turn], planner)
    return ok
