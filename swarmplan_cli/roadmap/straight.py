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
from ..util import Kept
from .graph import QueryGraph, query_graph
from .lattice import _valid_motions

__all__ = ["StraightMoves", "straighten", "STRAIGHT_REACH", "STRAIGHT_CORRIDOR"]

#: Longest straight move added, in median edge lengths of the graph (see docs/design/roadmap.md).
STRAIGHT_REACH = 3.0
#: Half-width of the corridor around the static shortest path, in median edge lengths.
STRAIGHT_CORRIDOR = 1.5
TURN_TO_NODE = False  # a heading layer's copy also turns on the spot to its graph node (see docs/design/roadmap.md)
# moves checked, shared by the robots of one world and footprint (docs/design/roadmap.md, 'Straight moves in
# fleets'); a store past CHECKED_LIMIT moves starts again
CHECKED_KEPT = 4
CHECKED_LIMIT = 4_000_000
_CHECKED = Kept(limit=CHECKED_KEPT)  # (world id, footprint, resolution, max_edge) -> (world, _Checked)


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

    Parameters are those of :func:`straighten`, and for a graph with rotation (no lattice, no ``corners``):

    headings : sequence of float, optional
        Headings of *heading layers* (deg), in order: ``around(along, layers=True)`` adds a copy of each corridor
        node at each of them (where valid), joined by translations within a layer, by moves within
        ``turn_limit`` between neighbouring layers, and by turns on the spot between the node's copies (and to the
        node itself with ``TURN_TO_NODE``);
        a copy meets a graph node only where their headings agree (start and goal poses).
    layer_corners : numpy.ndarray, optional
        ``(k, 3)`` valid poses at the layers' headings (corner poses at each), joined to their layer like copies.

    :meth:`around` gives the densified graph for one corridor.
    """

    def __init__(self, qg: QueryGraph, world: StaticWorld, verts: np.ndarray, planner, *,
                 corners: np.ndarray | None = None, turn_limit: float | None = None, headings=(),
                 layer_corners: np.ndarray | None = None, checked_later: bool = False):
        self.qg, self.world, self.verts, self.planner = qg, world, verts, planner
        self.turn_limit = turn_limit
        # the caller checks every move by the robot's own motion (a differential robot turns, drives, turns):
        # moves are not first checked as translation and rotation together, which would cut some it can drive
        self.checked_later = checked_later
        # every corner pose is numbered after the graph's nodes, so that a move keeps its number across corridors
        self.nodes = qg.nodes if corners is None or not len(corners) else np.concatenate([qg.nodes, corners])
        # heading layers: a copy of every node of the graph at each of ``headings``, then the layers' corner
        # poses, numbered after the rest; layer_of: the layer of each node (-1: none)
        self.n_base, self.headings = len(self.nodes), tuple(float(h) for h in headings)
        self.layer_of = np.full(len(self.nodes), -1, dtype=np.int64)
        if self.headings:
            n_q = len(qg.nodes)
            copies = [np.column_stack([qg.nodes[:, :2], np.full(n_q, h)]) for h in self.headings]
            lc = np.zeros((0, 3)) if layer_corners is None else np.asarray(layer_corners, dtype=float)
            lc_layer = np.argmin(np.abs(angle_delta(lc[:, 2][:, None], np.array(self.headings)[None, :])), axis=1)
            self.nodes = np.concatenate([self.nodes, *copies, lc])
            self.layer_of = np.concatenate([self.layer_of, np.repeat(np.arange(len(self.headings)), n_q), lc_layer])
        self.n_copies = len(self.headings) * len(qg.nodes)
        self._copy_state = np.zeros(self.n_copies, dtype=np.int8)  # 0 unknown, 1 valid, 2 not
        lengths = np.hypot(*(qg.nodes[qg.edges[:, 1], :2] - qg.nodes[qg.edges[:, 0], :2]).T)
        self.step = float(np.median(lengths)) if len(lengths) else 0.0
        self.reach = STRAIGHT_REACH * self.step
        if planner.max_edge is not None:
            self.reach = min(self.reach, float(planner.max_edge))
        self.width = STRAIGHT_CORRIDOR * self.step
        # the graph's edges as numbers i * n + j (i < j), sorted: pairs that are edges already are left out
        n = len(self.nodes)
        # (stable: the roadmap's edges come first and sorted, so the sort mostly merges runs)
        self._have = np.sort(np.minimum(qg.edges[:, 0], qg.edges[:, 1]).astype(np.int64) * n
                             + np.maximum(qg.edges[:, 0], qg.edges[:, 1]), kind="stable") if len(qg.edges) else None
        # moves checked, by the poses they join (robots of one fleet share most of them)
        self._checked = _checked_store(world, verts, planner)
        self._gid = self._checked.ids(self.nodes)
        self._pose_index = None  # pose bytes -> node number, made when a chain is first given

    def around(self, along: np.ndarray, layers: bool = False, chain: np.ndarray | None = None) -> QueryGraph:
        """The query graph with the valid straight moves of the corridor around the points ``along``.

        With ``layers`` (and ``headings`` given), the corridor holds the heading layers too (:meth:`_copies_of`,
        :meth:`_layer_rule`, :meth:`_turns_in_place`). ``chain``: poses of nodes (of any graph :meth:`around`
        gave) joined pairwise by straight moves however far apart, for a robot that stops at every vertex.
        """
        qg, nodes, n = self.qg, self.nodes, len(self.nodes)
        if not self.step > 0.0 or not len(along):
            return qg
        corridor = _in_corridor(nodes[:self.n_base], along, self.width)
        copies = self._copies_of(corridor) if layers and self.headings else np.zeros(0, dtype=np.int64)
        first = self.n_base + self.n_copies
        if len(copies) and n > first:  # the layers' corner poses in the corridor come along
            copies = np.concatenate([copies, first + _in_corridor(nodes[first:], along, self.width)])
        pairs = _pairs_among(nodes, np.concatenate([corridor, copies]), self.reach)
        if len(copies):
            pairs = self._layer_rule(pairs)
        if chain is not None and len(chain):
            pairs = np.unique(np.concatenate([pairs, self._chain_pairs(chain)]), axis=0)
        pairs = _new_pairs(pairs, self._have, n)
        if self.turn_limit is not None:
            pairs = _turning_moves(nodes, pairs, self.turn_limit)
        if len(copies):
            pairs = np.concatenate([pairs, self._turns_in_place(copies)])
        # a move from pose a to pose b, whoever's graph it is in: checked once (from a, as the graph lists it)
        if not self.checked_later:  # (the store of checked moves is shared with robots that do not check later)
            keys = self._gid[pairs[:, 0]] * _Checked.SPAN + self._gid[pairs[:, 1]]
            ok, fresh = self._checked.lookup(keys)
            if len(fresh):
                ok[fresh] = _valid(self.world, self.verts, nodes[pairs[fresh, 0]], nodes[pairs[fresh, 1]],
                                   self.planner)
                self._checked.keep(keys[fresh], ok[fresh])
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

    def _chain_pairs(self, chain: np.ndarray) -> np.ndarray:
        """Pairs ``i < j`` of this graph's nodes at the poses ``chain`` (every pair whose positions differ)."""
        if self._pose_index is None:
            self._pose_index = {pose.tobytes(): k for k, pose in enumerate(np.ascontiguousarray(self.nodes))}
        ids = np.array(sorted({self._pose_index[pose.tobytes()] for pose in np.ascontiguousarray(chain, dtype=float)
                               if pose.tobytes() in self._pose_index}), dtype=np.int64)
        if len(ids) < 2:
            return np.zeros((0, 2), dtype=np.int64)
        i, j = np.triu_indices(len(ids), 1)
        a, b = ids[i], ids[j]
        apart = _apart(self.nodes[:, :2], a, b)
        return np.column_stack([a[apart], b[apart]])

    def _copies_of(self, corridor: np.ndarray) -> np.ndarray:
        """The valid heading-layer copies of the graph's nodes among ``corridor`` (copies at a node's own heading
        left out: the node serves), checked once each."""
        n_q = len(self.qg.nodes)
        orig = corridor[corridor < n_q]
        ids = (self.n_base + n_q * np.arange(len(self.headings))[:, None] + orig[None, :]).ravel()
        local = ids - self.n_base
        fresh = local[self._copy_state[local] == 0]
        if len(fresh):
            same = np.abs(angle_delta(self.qg.nodes[fresh % n_q, 2], self.nodes[self.n_base + fresh, 2])) <= 1e-9
            ok = ~same
            if ok.any():
                ok[ok] = self.world.poses_valid(self.verts, self.nodes[self.n_base + fresh[ok]])
            self._copy_state[fresh] = np.where(ok, 1, 2)
        return ids[self._copy_state[local] == 1]

    def _layer_rule(self, pairs: np.ndarray) -> np.ndarray:
        """The pairs heading layers keep: within one layer, between neighbouring layers, within the graph's own
        nodes, and between a copy and a node at its heading; not the turning ones between a copy and a graph
        node."""
        la, lb = self.layer_of[pairs[:, 0]], self.layer_of[pairs[:, 1]]
        still = np.abs(angle_delta(self.nodes[pairs[:, 0], 2], self.nodes[pairs[:, 1], 2])) <= 1e-9
        return pairs[(la == lb) | ((la >= 0) & (lb >= 0) & (np.abs(la - lb) == 1)) | still]

    def _turns_in_place(self, copies: np.ndarray) -> np.ndarray:
        """Turns on the spot between the copies of one node, and with ``TURN_TO_NODE`` between each copy and its
        node (corner poses of the layers aside)."""
        n_q = len(self.qg.nodes)
        copies = copies[copies < self.n_base + self.n_copies]
        origin = (copies - self.n_base) % n_q
        parts = [np.column_stack([origin, copies])] if TURN_TO_NODE else [np.zeros((0, 2), dtype=np.int64)]
        order = np.argsort(origin, kind="stable")
        o, c = origin[order], copies[order]
        for gap in range(1, len(self.headings)):  # copies of one node are consecutive once sorted by node
            same = o[gap:] == o[:-gap]
            parts.append(np.column_stack([c[:-gap][same], c[gap:][same]]))
        return np.sort(np.concatenate(parts), axis=1).astype(np.int64)


def _in_corridor(nodes: np.ndarray, along: np.ndarray, width: float) -> np.ndarray:
    """The nodes within ``width`` of the points ``along``, ascending.

    Only the nodes in the box of ``along`` grown by a little more than ``width`` are asked of the tree (the
    others are farther): the same answer for a fraction of the queries when the corridor is short.
    """
    pad = width * (1.0 + 1e-9) + 1e-12
    lo, hi = along[:, :2].min(axis=0) - pad, along[:, :2].max(axis=0) + pad
    xy = nodes[:, :2]
    box = np.flatnonzero((xy[:, 0] >= lo[0]) & (xy[:, 0] <= hi[0]) & (xy[:, 1] >= lo[1]) & (xy[:, 1] <= hi[1]))
    near = cKDTree(along).query_ball_point(xy[box], r=width, return_length=True)
    return box[near > 0]


def _pairs_among(nodes: np.ndarray, ids: np.ndarray, reach: float) -> np.ndarray:
    """Pairs ``i < j`` of the nodes ``ids``, at most ``reach`` apart in the plane (pure turns aside)."""
    if len(ids) < 2:
        return np.zeros((0, 2), dtype=np.int64)
    xy = nodes[:, :2]
    local = cKDTree(xy[ids]).query_pairs(reach, output_type="ndarray")
    pairs = ids[local]
    a, b = pairs[:, 0], pairs[:, 1]
    moved = _apart(xy, a, b)
    a, b = a[moved], b[moved]
    # each pair low node first (np.sort along rows, for two columns, at a tenth of the time)
    return np.column_stack([np.minimum(a, b), np.maximum(a, b)]).astype(np.int64)


def _apart(xy: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Which node pairs ``(a[k], b[k])`` lie at different positions (a pair at one position is a pure turn)."""
    return (xy[a, 0] != xy[b, 0]) | (xy[a, 1] != xy[b, 1])


def _new_pairs(pairs: np.ndarray, have: np.ndarray | None, n: int) -> np.ndarray:
    """The pairs ``i < j`` that are not edges already (``have``: the edges as sorted numbers ``i * n + j``)."""
    if not len(pairs) or have is None:
        return pairs
    keys = pairs[:, 0] * n + pairs[:, 1]
    at = np.minimum(np.searchsorted(have, keys), len(have) - 1)
    return pairs[have[at] != keys]


class _Checked:
    """Straight moves checked against one static world for one footprint, by the poses they join.

    Each pose met gets a number (:meth:`ids`, by its exact bytes); a move from pose number ``a`` to ``b`` is the
    key ``a * SPAN + b``. Whether a move is valid depends on its two poses alone, so the robots of a fleet,
    whose corridors cross the same roadmap nodes and corner poses, check each move once.
    """

    SPAN = 2 ** 31

    def __init__(self):
        self._rows = np.zeros(0, dtype=np.dtype((np.void, 24)))  # poses met, sorted by their bytes
        self._row_id = np.zeros(0, dtype=np.int64)
        self._keys, self._ok = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=bool)  # moves checked, sorted
        self._last = (np.zeros((0, 3), dtype=np.int64), np.zeros(0, dtype=np.int64))  # poses last numbered (bits)

    def ids(self, poses: np.ndarray) -> np.ndarray:
        """The number of each pose (``(n, 3)``), new poses numbered as they come.

        The poses numbered last that begin the array alike (the roadmap's nodes, which every query graph starts
        with) keep their numbers without a search.
        """
        poses = np.ascontiguousarray(poses, dtype=float)
        bits = poses.view(np.int64)
        last, last_ids = self._last
        m = min(len(last), len(bits))
        differ = np.flatnonzero(np.any(last[:m] != bits[:m], axis=1))
        same = int(differ[0]) if len(differ) else m
        out = np.empty(len(poses), dtype=np.int64)
        out[:same] = last_ids[:same]
        out[same:] = self._search(poses[same:])
        self._last = (bits.copy(), out.copy())
        return out

    def _search(self, poses: np.ndarray) -> np.ndarray:
        """:meth:`ids` of poses by their bytes among those met."""
        rows = np.ascontiguousarray(poses).view(self._rows.dtype).ravel()
        at = np.minimum(np.searchsorted(self._rows, rows), max(len(self._rows) - 1, 0))
        out = np.where(self._rows[at] == rows, self._row_id[at], -1) if len(self._rows) else np.full(len(rows), -1)
        new = np.flatnonzero(out < 0)
        if len(new):
            fresh, first, inverse = np.unique(rows[new], return_index=True, return_inverse=True)
            numbers = len(self._rows) + np.arange(len(fresh))
            out[new] = numbers[inverse.ravel()]
            where = np.searchsorted(self._rows, fresh)
            self._rows = np.insert(self._rows, where, fresh)
            self._row_id = np.insert(self._row_id, where, numbers)
        return out.astype(np.int64)

    def lookup(self, keys: np.ndarray) -> tuple:
        """``(valid, fresh)``: what is known of moves ``keys`` (False where not), and the indices not checked yet."""
        ok = np.zeros(len(keys), dtype=bool)
        if not len(self._keys):
            return ok, np.arange(len(keys))
        at = np.minimum(np.searchsorted(self._keys, keys), len(self._keys) - 1)
        known = self._keys[at] == keys
        ok[known] = self._ok[at[known]]
        return ok, np.flatnonzero(~known)

    def keep(self, keys: np.ndarray, ok: np.ndarray) -> None:
        """Record moves ``keys`` (distinct, not known yet) as checked, valid where ``ok``."""
        if len(self._keys) + len(keys) > CHECKED_LIMIT:
            self._keys, self._ok = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=bool)
        order = np.argsort(keys, kind="stable")
        keys, ok = keys[order], ok[order]
        where = np.searchsorted(self._keys, keys)
        self._keys, self._ok = np.insert(self._keys, where, keys), np.insert(self._ok, where, ok)


def _checked_store(world: StaticWorld, verts: np.ndarray, planner) -> _Checked:
    """The :class:`_Checked` moves of ``world`` and footprint ``verts`` (a turning move is checked at the
    planner's resolution), kept while that world is in use."""
    res = planner.resolution
    key = (id(world), np.ascontiguousarray(verts, dtype=float).tobytes(), float(res.translation),
           float(res.rotation))
    hit = _CHECKED.get(key)
    if hit is None or hit[0] is not world:
        hit = (world, _Checked())
        _CHECKED.put(key, hit)
    return hit[1]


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
