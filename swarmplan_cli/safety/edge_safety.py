"""Edge safety: forbidden departure times of edge traversals.

An edge traversal is cut into sub-motions only where it turns; sub-motion
``j`` is the footprint at its mid heading, grown by half its turn's sweep,
translating over edge times ``[s_j, s_{j+1}]``. Clipping it against a piece
(:mod:`geometry.contact`) gives the edge times ``[s_in, s_out]`` at which it is too
close, so departures ``[t0 - s_out, t1 - s_in]`` meet the piece; their union
is the edge's unsafe set. A straight move is one sub-motion: exact in space,
and exact in time up to the piece's pad.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from ..geometry import angle_delta, circumradius, move_pieces
from ..util import ragged, union, unique
from .bodies import ObstacleSet
from .broad_phase import SegmentBoxes
from .interval_sets import INF, IntervalStore, _split, merge_intervals
from .turns import NAME_TOL, StillContacts, grid_cell, turn_cells

if TYPE_CHECKING:
    from .projections import Imprints

__all__ = ["EdgeSafety"]


# see docs/design/safety.md, 'Spatial batches of edges' and 'Checking a search's edges all at once'
NEAR_EDGES = 2.0  # m: computing an edge's departures, those of the edges this near it come along (see departures)
BULK_NEAR = 4_000_000  # edge x chunk pairs up to which a search's edges are all checked for moving bodies at once
# see docs/design/safety.md, 'Turns on a heading grid'
TURN_GRID = True  # a kinematic robot's turns on the spot are cut on a heading grid shared by its edges
TURN_CELL = 0.5  # the grid's cell turns a footprint's farthest point by at most this many steps


def _departures(q, t0, t1, f_lo, f_hi, tau, back, n: int) -> tuple:
    """Unsafe departures of ``n`` one-heading traversals from their contacts, as CSR (see :func:`merge_intervals`).

    Row k meets a piece present over ``[t0, t1]`` between parameters
    ``f_lo`` and ``f_hi`` of the edge as the roadmap lists it (travel time
    ``tau``); a traversal the other way (``back``) is there over
    ``[1 - f_hi, 1 - f_lo]``. The robot is inside between edge times s_in and
    s_out, so departures in ``[t0 - s_out, t1 - s_in]`` meet the piece.
    """
    s_in = np.where(back, 1.0 - f_hi, f_lo) * tau
    s_out = np.where(back, 1.0 - f_lo, f_hi) * tau
    return merge_intervals(q, t0 - s_out, t1 - s_in, n)


@njit(cache=True)
def _both_ways_bounds(q, t0, t1, f_lo, f_hi, tau, n):
    """``(group, lo, hi)`` that :func:`_departures` merges for the contacts read forward (groups ``q``, first)
    and backward (``q + n``, after), each bound computed as it computes it."""
    m = len(q)
    group, lo, hi = np.empty(2 * m, dtype=np.int64), np.empty(2 * m), np.empty(2 * m)
    for i in range(m):
        group[i], group[m + i] = q[i], q[i] + n
        lo[i] = t0[i] - f_hi[i] * tau[i]  # forward: s_out = f_hi * tau, s_in = f_lo * tau
        hi[i] = t1[i] - f_lo[i] * tau[i]
        lo[m + i] = t0[i] - (1.0 - f_lo[i]) * tau[i]  # backward: s_out = (1 - f_lo) tau, s_in = (1 - f_hi) tau
        hi[m + i] = t1[i] - (1.0 - f_hi[i]) * tau[i]
    return group, lo, hi


class EdgeSafety:
    """Unsafe departure times of edge traversals, computed lazily and cached.

    Parameters
    ----------
    obstacles : ObstacleSet
    verts : numpy.ndarray
        Robot footprint.
    nodes : numpy.ndarray
        ``(n, 3)`` node poses.
    edges : numpy.ndarray
        ``(m, 2)`` undirected edges.
    durations : numpy.ndarray
        Travel time of each edge.
    margin, step : float
        Clearance kept, and the longest sub-motion in time.
    imprints : Imprints, optional
        Unsafe departures of roadmap edges, computed ahead for every body in
        ``obstacles``; edges mapped to one by ``imprint_ids``
        (``imprint_flip`` when the roadmap lists it the other way) are read
        from it.
    edge_boxes : SegmentBoxes, optional
        The edges grown by the footprint's circumradius plus ``margin``, for
        a graph many robots share: which edges a moving body comes near is
        then found for all of them at once through it.
    whole : bool, optional
        Compute every traversal asked for over all departure times, not only
        the window asked for (default: with ``imprints``). It pays when the
        moving bodies pass each edge only a few times, as robots planned
        before do; bodies that circle until the horizon are better asked for
        by window.
    kinematics : geometry.Kinematics, optional
        A robot's kinematics other than today's: a traversal is then the
        segments of its move (:func:`geometry.move_pieces`: a differential
        robot's turns and drive), each swept like a sub-motion, its times
        those of the rows the plan gives it (an accelerated profile's samples).
    """

    def __init__(self, obstacles: ObstacleSet, verts, nodes, edges, durations, margin: float, step: float,
                 imprints: Imprints | None = None, imprint_ids=None, imprint_flip=None,
                 edge_boxes: SegmentBoxes | None = None, whole: bool | None = None, kinematics=None):
        self.obstacles = obstacles
        self.edge_boxes = edge_boxes
        self.imprints = imprints
        # see docs/design/safety.md, 'Whole-horizon edge checks'
        # every traversal asked for is computed for all departure times at once: with imprints (the few edges a
        # fleet robot's own poses add), or when told (the moving bodies pass each edge a few times only)
        self.whole = imprints is not None if whole is None else bool(whole)
        # the imprinted roadmap edge of each edge (-1 for one the roadmap does not have), and whether it
        # runs the other way there
        self.imprint_id_array = None if imprints is None else np.asarray(imprint_ids)
        self.imprint_flip_array = None if imprints is None else np.asarray(imprint_flip, dtype=bool)
        self._imprint_lists = None  # the same as lists, for the per-request loop, made when first needed
        self.verts = verts
        self.nodes = nodes
        self.edges = edges
        self.durations = durations
        self.margin = float(margin)
        self.step = float(step)
        self.radius = circumradius(verts)
        self._cache: dict[tuple[int, bool], tuple] = {}
        self.computed = 0
        # whether a moving body may come near each edge: learnt for the edges asked for (-1 unknown)
        self.near = np.full(len(edges), -1, dtype=np.int8)
        self.kinematics = kinematics
        # a kinematic robot's turns on the spot: cut on one heading grid, each still piece swept once
        self._turn_cell = grid_cell(self.radius, TURN_CELL * max(self.step, 1e-3))
        self._still = StillContacts(obstacles, verts) if kinematics is not None else None
        self._places = None  # each node's place among the distinct (x, y) of the nodes, made when first needed
        # one heading and translations at constant speed: obstacles in C-space are reused
        self.fixed = kinematics is None and len(nodes) > 0 and np.ptp(nodes[:, 2]) == 0.0
        self._empty = (np.zeros(0), np.zeros(0))
        # One heading, every departure, and the edges near those asked for computed along in one pass: the
        # answers are kept per traversal key ``2 * edge + forward`` in arrays, both ways of an edge at once.
        self.batched = self.whole and self.fixed and edge_boxes is not None
        self._store = IntervalStore(2 * len(edges)) if self.batched else None
        self._done = np.zeros(len(edges), dtype=bool) if self.batched else None
        # one heading, every departure, asked traversal by traversal: each edge's contacts, swept once for both
        # ways (edge -> (t0, t1, s_lo, s_hi)); see docs/design/safety.md, 'Both ways from one sweep'
        self._contacts: dict[int, tuple] = {}
        # one heading and every departure without edge boxes (a PRM robot's own query graph): answered in arrays
        # too, the traversals asked for only, kept per key (docs/design/safety.md, 'Traversals in arrays')
        self.direct = self.whole and self.fixed and not self.batched
        self._known = IntervalStore(2 * len(edges)) if self.direct else None
        self._key_done = np.zeros(2 * len(edges), dtype=bool) if self.direct else None

    @property
    def arrays(self) -> bool:
        """Whether :meth:`departures` answers (batched, or direct: whole-horizon at one heading)."""
        return self.batched or self.direct

    def unsafe(self, edge: int, forward: bool, t_lo: float = 0.0, t_hi: float = INF):
        """Sorted, disjoint closed intervals of forbidden departure times of one traversal.

        Exact for departures in ``[t_lo, t_hi]`` (only moving bodies present
        then are looked at); ``forward`` is the direction
        ``edges[edge, 0] -> edges[edge, 1]``.
        """
        return self.unsafe_many([edge], [forward], [t_lo], [t_hi])[0]

    def _missing(self, edges, forwards, t_los, t_his, out=None, known=None):
        """The requests that must be computed, as ``(k, edge, forward, lo, hi)``; the others are answered in ``out``.

        ``known[k]`` is set to the window of departures each answer is exact over.
        """
        idx = range(len(edges))
        if self.imprints is not None:
            if self._imprint_lists is None:
                self._imprint_lists = (self.imprint_id_array.tolist(), self.imprint_flip_array.tolist())
            (ids, flip), idx = self._imprint_lists, []
            for k, (e, fwd) in enumerate(zip(edges, forwards)):
                if ids[e] < 0:
                    idx.append(k)
                elif out is not None:
                    out[k] = self.imprints.edge(ids[e], fwd != flip[e])  # for all times (known's default)
        near = self.near
        unknown = [edges[k] for k in idx if near[edges[k]] < 0]
        if unknown:
            self._learn_near(np.array(unknown))
        todo = []
        whole = self.whole
        for k in idx:
            e, fwd, t_lo, t_hi = edges[k], forwards[k], t_los[k], t_his[k]
            if not near[e]:
                continue
            if whole:
                t_lo, t_hi = -INF, INF
            hit = self._cache.get((e, fwd))
            if hit is not None and hit[0] <= t_lo and t_hi <= hit[1]:
                if out is not None:
                    out[k] = hit[2]
                    known[k] = hit[:2]
                continue
            lo, hi = (min(t_lo, hit[0]), max(t_hi, hit[1])) if hit is not None else (t_lo, t_hi)
            todo.append((k, e, fwd, lo, hi))
        return todo

    def _learn_near(self, edges: np.ndarray) -> None:
        """Whether a moving body may come near each of ``edges`` (into ``self.near``); with ``edge_boxes``, of every edge."""
        if self.edge_boxes is not None:
            self.near[:] = 0
            self.near[self.edge_boxes.near(self.obstacles)] = 1
            return
        ij = self.edges[edges]
        self.near[edges] = self.obstacles.near_segments(self.nodes[ij[:, 0], :2], self.nodes[ij[:, 1], :2],
                                                        self.radius + self.margin)

    def known_for_all_times(self, n_keys: int) -> tuple:
        """What a search may read without asking, as ``SearchProblem.known_edges`` over ``n_keys`` traversal keys.

        Traversal ``2 * edge + forward`` maps to the imprints' run of its
        roadmap edge when it has one, to -2 when no moving body comes near the
        edge (found for every edge at once when that is cheap), and to -1 (ask)
        otherwise.
        """
        m = len(self.edges)
        if self.imprints is not None:
            # the kept map itself: copied below only if some key is written (a lattice's robots write none)
            key_map = self.imprints.key_map(self.imprint_id_array, self.imprint_flip_array, n_keys, copy=False)
            store = self.imprints.edge_store
            start, count, lo, hi = store.start, store.count, store.lo, store.hi
            ask = np.flatnonzero(self.imprint_id_array < 0)
        else:
            key_map = np.full(n_keys, -1, dtype=np.int64)
            start, count, lo, hi = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0)
            if n_keys >= 2 * m:  # every edge asked: by masks over all of them (a lattice's 170,000: a few ms less)
                unknown = np.flatnonzero(self.near < 0)
                if len(unknown) and (self.edge_boxes is not None
                                     or len(unknown) * self.obstacles.n_chunks() <= BULK_NEAR):
                    self._learn_near(unknown)
                key_map[:2 * m].reshape(m, 2)[self.near == 0] = -2  # both traversals of each clear edge
                return key_map, start, count, lo, hi
            ask = np.arange(m)
        unknown = ask[self.near[ask] < 0]
        if len(unknown) and (self.edge_boxes is not None or len(unknown) * self.obstacles.n_chunks() <= BULK_NEAR):
            self._learn_near(unknown)
        clear = ask[self.near[ask] == 0]
        if len(clear):
            if self.imprints is not None:
                key_map = key_map.copy()
            key_map[2 * clear] = key_map[2 * clear + 1] = -2
        return key_map, start, count, lo, hi

    def unsafe_many(self, edges, forwards, t_los, t_his, windows: bool = False):
        """Forbidden departure times of several traversals, computed together.

        Traversal ``k`` is exact for departures in ``[t_los[k], t_his[k]]``.
        Results are cached per edge and direction and reused while a later
        window fits inside one already computed; the rest are computed in one
        vectorized pass over all their sub-motions.

        Returns
        -------
        list of (numpy.ndarray, numpy.ndarray)
            ``(lo, hi)`` per requested traversal; with ``windows``,
            ``(lo, hi, known_lo, known_hi)``, where the answer is exact for
            departures in ``[known_lo, known_hi]``, which holds the window asked for.
        """
        if self.batched or self.direct:
            return self._batched_answers(edges, forwards, t_los, t_his, windows)
        out = [self._empty] * len(edges)
        known = [(-INF, INF)] * len(edges)  # what no moving body comes near, and imprints, hold for all times
        todo = self._missing(edges, forwards, t_los, t_his, out, known)
        if todo:
            self._compute_requests(todo, out, known)
        if windows:
            return [(lo, hi, *w) for (lo, hi), w in zip(out, known)]
        return out

    def _batched_answers(self, edges, forwards, t_los, t_his, windows: bool) -> list:
        """:meth:`unsafe_many` in batched mode: read from :meth:`departures`, exact for all times."""
        keys = 2 * np.asarray(edges, dtype=np.int64) + np.asarray(forwards, dtype=bool)
        got, ptr, lo, hi, _, _ = self.departures(keys, t_los, t_his)
        at = np.searchsorted(got, keys).tolist()
        p = ptr.tolist()
        if windows:
            return [(lo[p[k]:p[k + 1]], hi[p[k]:p[k + 1]], -INF, INF) for k in at]
        return [(lo[p[k]:p[k + 1]], hi[p[k]:p[k + 1]]) for k in at]

    def _compute_requests(self, todo: list, out: list, known: list) -> None:
        """Compute the requests ``(k, edge, forward, lo, hi)`` of :meth:`_missing` into ``out[k]`` and ``known[k]``.

        A traversal asked twice in one batch is computed once, over both
        windows; each answer is cached with the window it is exact over. A
        traversal known over part of its window already is computed over the
        rest only (see :meth:`_widened`).
        """
        merged: dict = {}
        for k, e, fwd, lo, hi in todo:
            m = merged.get((e, fwd))
            merged[(e, fwd)] = (min(lo, m[0]), max(hi, m[1]), m[2] + [k]) if m else (lo, hi, [k])
        keys = list(merged)
        for key, res in zip(keys, self._widened(keys, merged)):
            lo, hi, ks = merged[key]
            self._cache[(int(key[0]), bool(key[1]))] = (lo, hi, res)
            for k in ks:
                out[k] = res
                known[k] = (lo, hi)

    def _widened(self, keys: list, windows: dict) -> list:
        """The ``(lo, hi)`` answers of traversals ``keys`` over ``windows[key][:2]``, each cached answer widened.

        A traversal cached over ``[c_lo, c_hi]`` inside its window ``[lo, hi]``
        is computed over ``[lo, c_lo]`` and ``[c_hi, hi]`` only, and those
        departures joined to the cached ones: the pieces met over the three
        windows are those met over ``[lo, hi]`` (each piece's contact is its
        own), so the union is the answer a computation over ``[lo, hi]``
        gives. A traversal whose waiting window grows step by step (a robot
        waiting a long time near a moving body) is then swept once per instant,
        not once per step.
        """
        cache = self._cache
        rows, es, fw, los, his = [], [], [], [], []  # one row per window to compute, of key ``rows[j]``
        for j, (e, fwd) in enumerate(keys):
            lo, hi = windows[(e, fwd)][:2]
            hit = cache.get((int(e), bool(fwd)))
            parts = [(lo, hi)] if hit is None else [w for w in ((lo, hit[0]), (hit[1], hi)) if w[1] > w[0]]
            for w_lo, w_hi in parts:
                rows.append(j)
                es.append(e)
                fw.append(fwd)
                los.append(w_lo)
                his.append(w_hi)
        ptr, lo, hi = self._compute(np.array(es, dtype=np.int64), np.array(fw, dtype=bool), np.array(los, dtype=float),
                                    np.array(his, dtype=float), csr=True)
        rows = np.array(rows, dtype=np.int64)
        widen = [j for j, (e, fwd) in enumerate(keys) if (int(e), bool(fwd)) in cache]
        if not widen:  # one computed window per key, in order
            return _split(ptr, lo, hi)
        # every key's new departures, and the cached ones of the keys widened, merged per key
        group = [rows[np.repeat(np.arange(len(rows)), np.diff(ptr))]]
        c_lo, c_hi = [lo], [hi]
        for j in widen:
            old = cache[(int(keys[j][0]), bool(keys[j][1]))][2]
            group.append(np.full(len(old[0]), j, dtype=np.int64))
            c_lo.append(np.asarray(old[0], dtype=float))
            c_hi.append(np.asarray(old[1], dtype=float))
        return _split(*merge_intervals(np.concatenate(group), np.concatenate(c_lo), np.concatenate(c_hi), len(keys)))

    def departures(self, keys, t_los, t_his) -> tuple:
        """Forbidden departure times of traversals ``keys`` (``2 * edge + forward``), in arrays.

        The form :attr:`search.SearchProblem.unsafe_departures` takes:
        ``(keys, ptr, lo, hi, known_lo, known_hi)``, where traversal ``keys[j]``
        has ``lo[ptr[j]:ptr[j + 1]]`` to ``hi[...]``, exact for departures in
        ``[known_lo[j], known_hi[j]]`` (which holds the window asked for). Every
        key asked for is there, and so are both ways of the edges near them
        that were computed along (the search reaches those next, and
        one pass over many edges costs little more than over a few), all for
        every departure, and the keys come sorted. Batched mode only (see
        :attr:`batched`); :meth:`unsafe_many` answers in every mode.
        """
        if self.direct:
            return self._direct_departures(unique(np.asarray(keys, dtype=np.int64)))
        if not self.batched:
            raise ValueError("departures: only at one heading for every departure (see arrays)")
        keys = np.asarray(keys, dtype=np.int64)
        edges = keys // 2
        unknown = edges[self.near[edges] < 0]
        if len(unknown):
            self._learn_near(unique(unknown))
        if self.imprints is not None:
            self._copy_imprinted(edges)
        batch = self._compute_around(edges)
        if batch is not None:
            keys = np.concatenate([keys, 2 * batch, 2 * batch + 1])
        keys = unique(keys)
        store = self._store
        _, lo, hi = store.gather(keys)
        n = len(keys)
        return keys, np.concatenate([[0], np.cumsum(store.count[keys])]), lo, hi, np.full(n, -INF), np.full(n, INF)

    def _direct_departures(self, keys: np.ndarray) -> tuple:
        """:meth:`departures` of the traversals ``keys`` (sorted, distinct) alone, without edge boxes.

        The same answers as :meth:`unsafe_many` computes request by request: imprinted edges read from the
        imprints, edges no moving body comes near clear, the others computed together, in the order asked, for
        every departure (so the same sweeps, of the same edges, as that would make).
        """
        edges = keys // 2
        n = len(keys)
        imprinted = (self.imprint_id_array[edges] >= 0) if self.imprints is not None else np.zeros(n, dtype=bool)
        unknown = edges[~imprinted & (self.near[edges] < 0)]
        if len(unknown):
            self._learn_near(unknown)
        mine = ~imprinted & (self.near[edges] == 1)
        new = keys[mine & ~self._key_done[keys]]
        if len(new):
            ptr, lo, hi = self._compute(new // 2, (new % 2).astype(bool), np.full(len(new), -INF),
                                        np.full(len(new), INF), csr=True)
            self._known.put(new, ptr, lo, hi)
            self._key_done[new] = True
        counts = np.zeros(n, dtype=np.int64)
        parts = []  # (rows, their intervals' owner among the rows, lo, hi)
        rows = np.flatnonzero(mine)
        if len(rows):
            owner, lo, hi = self._known.gather(keys[rows])
            counts[rows] = self._known.count[keys[rows]]
            parts.append((rows, owner, lo, hi))
        rows = np.flatnonzero(imprinted)
        if len(rows):
            e = edges[rows]
            theirs = 2 * self.imprint_id_array[e] + ((keys[rows] % 2 == 1) != self.imprint_flip_array[e])
            store = self.imprints.edge_store
            owner, lo, hi = store.gather(theirs)
            counts[rows] = store.count[theirs]
            parts.append((rows, owner, lo, hi))
        ptr = np.concatenate([[0], np.cumsum(counts)])
        lo_all, hi_all = np.zeros(int(ptr[-1])), np.zeros(int(ptr[-1]))
        for rows, owner, lo, hi in parts:  # each row's intervals at its place, in order
            at = ptr[rows][owner] + (np.arange(len(owner)) - (np.cumsum(counts[rows]) - counts[rows])[owner])
            lo_all[at], hi_all[at] = lo, hi
        return keys, ptr, lo_all, hi_all, np.full(n, -INF), np.full(n, INF)

    def _copy_imprinted(self, edges: np.ndarray) -> None:
        """Imprinted edges among ``edges`` are read from the imprints into the store, both ways, once.

        Nothing is imprinted during a plan, so what is copied stays right.
        """
        done = self._done
        on = edges[(self.imprint_id_array[edges] >= 0) & ~done[edges]]
        if len(on):
            on = unique(on)
            own = np.concatenate([2 * on + 1, 2 * on])
            theirs = np.concatenate(self.imprints.traversal_keys(self.imprint_id_array[on],
                                                                 self.imprint_flip_array[on]))
            _, lo, hi = self.imprints.edge_store.gather(theirs)
            self._store.put(own, np.concatenate([[0], np.cumsum(self.imprints.edge_store.count[theirs])]), lo, hi)
            done[on] = True

    def _compute_around(self, edges: np.ndarray):
        """Compute into the store the edges of ``edges`` that a body comes near and not known yet, and along with
        them those within NEAR_EDGES, both ways and for every departure.

        Returns the edges computed (sorted), or None when there were none to compute.
        """
        done = self._done
        need = edges[(self.near[edges] == 1) & ~done[edges]]
        if not len(need):
            return None
        need = unique(need)
        ij = self.edges[need]
        a, b = self.nodes[ij[:, 0], :2], self.nodes[ij[:, 1], :2]
        around = self.edge_boxes.meeting(np.minimum(a, b) - NEAR_EDGES, np.maximum(a, b) + NEAR_EDGES)
        around = around[(self.near[around] == 1) & ~done[around]]
        if self.imprints is not None:
            around = around[self.imprint_id_array[around] < 0]
        batch = union(need, around)
        ptr, lo, hi = self.both_ways(batch)
        # forward first, as both_ways gives them
        self._store.put(np.concatenate([2 * batch + 1, 2 * batch]), ptr, lo, hi)
        done[batch] = True
        return batch

    def _compute(self, edges, forwards, t_lo, t_hi, csr: bool = False):
        """Unsafe departures of traversals ``edges[k]`` (direction ``forwards[k]``) in windows ``[t_lo, t_hi]``.

        A list of ``(lo, hi)``, or with ``csr`` the ``(ptr, lo, hi)`` of :func:`merge_intervals`.
        """
        self.computed += len(edges)
        tau = self.durations[edges]
        if self.fixed:
            if self.whole and np.all(t_lo == -INF) and np.all(t_hi == INF):
                q, t0, t1, f_lo, f_hi = self._swept_once(edges)
            else:
                q, t0, t1, f_lo, f_hi = self._translations(edges, t_lo, t_hi + tau)
            out = _departures(q, t0, t1, f_lo, f_hi, tau[q], ~np.asarray(forwards, dtype=bool)[q], len(edges))
            return out if csr else _split(*out)
        if self.kinematics is not None:
            out = self._moving(edges, forwards, t_lo, t_hi)
        else:
            out = self._turning(edges, forwards, t_lo, t_hi, tau)
        return out if csr else _split(*out)

    def _moving(self, edges, forwards, t_lo, t_hi):
        """Unsafe departures (CSR) of traversals under :attr:`kinematics`, in windows ``[t_lo, t_hi]``.

        Each segment of a move (a turn, a drive; :func:`geometry.move_pieces`) is straight in space:
        it is cut where it turns and swept like :meth:`_turning`'s sub-motions, and a contact's place
        along it is made a time through the segment's rows (their profile positions, in which the
        motion is straight between rows: the inverse is exact for the rows the plan states).
        """
        ij = self.edges[edges]
        ij = np.where(np.asarray(forwards, dtype=bool)[:, None], ij, ij[:, ::-1])
        move, p0, p1, start, kptr, kt, ku = move_pieces(self.nodes[ij[:, 0]], self.nodes[ij[:, 1]], self.kinematics)
        knots_of, _ = ragged(np.diff(kptr))
        xs = 2.0 * knots_of + ku  # each segment's positions, apart from the next's

        def time_at(sg, u):  # edge time at profile position u of segment sg
            return start[sg] + np.interp(2.0 * sg + u, xs, kt)

        turn = p1[:, 2] - p0[:, 2]  # unwrapped along the move
        rot_sweep = self.radius * np.radians(np.abs(turn))
        parts = np.maximum(1, np.ceil(rot_sweep / max(self.step, 1e-3))).astype(int)
        # turns on the spot are cut on the heading grid, their still pieces asked once, when every traversal is
        # asked for all times (docs/design/safety.md, 'Turns on a heading grid'); the other segments as before
        spot = (p0[:, 0] == p1[:, 0]) & (p0[:, 1] == p1[:, 1]) & (turn != 0.0) & TURN_GRID & self.whole
        parts[spot] = 0
        sg, sub = ragged(parts)
        frac0, frac1 = sub / parts[sg], (sub + 1) / parts[sg]
        seg_a = p0[sg, :2] + frac0[:, None] * (p1[sg, :2] - p0[sg, :2])
        seg_b = p0[sg, :2] + frac1[:, None] * (p1[sg, :2] - p0[sg, :2])
        heading = p0[sg, 2] + 0.5 * (frac0 + frac1) * turn[sg]
        grow = self.margin + 0.5 * (rot_sweep / np.maximum(parts, 1))[sg]
        s_start, s_end = time_at(sg, frac0), time_at(sg, frac1)
        mv = move[sg]
        q, p, f_lo, f_hi = self.obstacles.sweeps(
            self.verts, seg_a, seg_b, heading, grow, t_lo[mv] + s_start, t_hi[mv] + s_end, cache=False
        )
        t0, t1 = self.obstacles.spans(p)
        span = frac1[q] - frac0[q]
        s_in, s_out = time_at(sg[q], frac0[q] + f_lo * span), time_at(sg[q], frac0[q] + f_hi * span)
        group, lo, hi = mv[q], t0 - s_out, t1 - s_in
        turns = np.flatnonzero(spot)
        if len(turns):
            owner, lo_h, hi_h, frac0, frac1, cell_of, side = turn_cells(p0[turns, 2], p1[turns, 2], self._turn_cell)
            sg = turns[owner]
            mv = move[sg]
            s_start, s_end = time_at(sg, frac0), time_at(sg, frac1)
            names = self._turn_names(ij[mv], p0[sg], p1[sg], cell_of, side)
            # the others are the traversal's own (its heading of travel): named by traversal, segment and end
            k = sg - np.searchsorted(move, mv)
            own = 2 * np.asarray(edges, dtype=np.int64)[mv] + np.asarray(forwards, dtype=bool)[mv]
            base = (len(self.nodes) * int(round(360.0 / self._turn_cell)) + 4 * len(self.nodes))
            names = np.where((names < 0) & (side > 0), base + 8 * own + 2 * k + (side == 2), names)
            # a named piece may be swept as another edge's, its heading the same within NAME_TOL (unwrapped apart)
            grow = self.margin + self.radius * np.radians(0.5 * (hi_h - lo_h) + 2.0 * NAME_TOL)
            q, t0, t1, f_lo, f_hi = self._still.contacts(names, p0[sg, :2], 0.5 * (lo_h + hi_h), grow,
                                                         t_lo[mv] + s_start, t_hi[mv] + s_end)
            span = frac1[q] - frac0[q]
            s_in, s_out = time_at(sg[q], frac0[q] + f_lo * span), time_at(sg[q], frac0[q] + f_hi * span)
            group, lo, hi = (np.concatenate(x) for x in ((group, mv[q]), (lo, t0 - s_out), (hi, t1 - s_in)))
        return merge_intervals(group, lo, hi, len(edges))

    def _turn_names(self, ij, p0, p1, cell_of, side):
        """Names (:class:`StillContacts`) of turn pieces of moves ``ij`` (directed node pairs) on segments from
        ``p0`` to ``p1``: a full cell by its place and cell, an end piece at its node's own heading by the node,
        the end and the way it turns; -1 for the others."""
        if self._places is None:
            self._places = np.unique(self.nodes[:, :2], axis=0, return_inverse=True)[1].reshape(-1)
        n_cells = int(round(360.0 / self._turn_cell))
        at_a = (p0[:, 0] == self.nodes[ij[:, 0], 0]) & (p0[:, 1] == self.nodes[ij[:, 0], 1])
        at_b = (p0[:, 0] == self.nodes[ij[:, 1], 0]) & (p0[:, 1] == self.nodes[ij[:, 1], 1])
        node = np.where(at_a, ij[:, 0], ij[:, 1])
        placed = at_a | at_b
        names = np.where((cell_of >= 0) & placed, self._places[node] * n_cells + cell_of, -1)
        for s, h in ((1, p0[:, 2]), (2, p1[:, 2])):  # an end piece holding the turn's start, or its end
            own = (side == s) & placed & (np.abs(angle_delta(h, self.nodes[node, 2])) <= NAME_TOL)
            up = p1[:, 2] > p0[:, 2]
            names = np.where(own, len(self.nodes) * n_cells + 4 * node + 2 * (s - 1) + up, names)
        return names

    def _turning(self, edges, forwards, t_lo, t_hi, tau):
        """Unsafe departures (CSR) of traversals that may turn, in windows ``[t_lo, t_hi]`` (travel times ``tau``).

        Translation is clipped exactly; a turn is cut into sub-motions, each
        at its mid heading and grown by the farthest a point moves turning
        half of it.
        """
        ij = self.edges[edges]
        ij = np.where(forwards[:, None], ij, ij[:, ::-1])
        a, b = self.nodes[ij[:, 0]], self.nodes[ij[:, 1]]
        turn = angle_delta(a[:, 2], b[:, 2])
        rot_sweep = self.radius * np.radians(np.abs(turn))
        parts = np.maximum(1, np.ceil(rot_sweep / max(self.step, 1e-3))).astype(int)
        owner, local = ragged(parts)
        frac0, frac1 = local / parts[owner], (local + 1) / parts[owner]
        pa, pb = a[owner, :2], b[owner, :2]
        seg_a = pa + frac0[:, None] * (pb - pa)
        seg_b = pa + frac1[:, None] * (pb - pa)
        heading = a[owner, 2] + 0.5 * (frac0 + frac1) * turn[owner]
        grow = self.margin + 0.5 * (rot_sweep / parts)[owner]
        s_start, s_end = tau[owner] * frac0, tau[owner] * frac1
        q, p, f_lo, f_hi = self.obstacles.sweeps(
            self.verts, seg_a, seg_b, heading, grow, t_lo[owner] + s_start, t_hi[owner] + s_end, cache=False
        )
        t0, t1 = self.obstacles.spans(p)
        # the robot is inside between edge times s_in and s_out, so departures in [t0 - s_out, t1 - s_in] meet the piece
        span = s_end[q] - s_start[q]
        s_in, s_out = s_start[q] + f_lo * span, s_start[q] + f_hi * span
        return merge_intervals(owner[q], t0 - s_out, t1 - s_in, len(edges))

    def _translations(self, edges, t_lo=None, t_hi=None):
        """Contacts of the footprint translating along edges as the roadmap lists them (one heading).

        Returns ``(edge row, piece t0, piece t1, s_lo, s_hi)`` per contact; a
        traversal the other way meets the same pieces over ``[1 - s_hi, 1 - s_lo]``.
        Only pieces present in ``[t_lo[k], t_hi[k]]`` are looked at, when given.
        """
        ij = self.edges[edges]
        a, b = self.nodes[ij[:, 0]], self.nodes[ij[:, 1]]
        grow = np.full(len(edges), self.margin)
        q, p, f_lo, f_hi = self.obstacles.sweeps(self.verts, a[:, :2], b[:, :2], a[:, 2], grow, t_lo, t_hi, cache=True)
        t0, t1 = self.obstacles.spans(p)
        return q, t0, t1, f_lo, f_hi

    def _swept_once(self, edges):
        """:meth:`_translations` for every departure, each edge swept once whichever way it is asked for.

        Sweeping an edge again (the other way, later) would meet the same pieces with the same half-planes (made
        when it was first swept) and give the same contacts, so they are kept per edge instead; the sweep of
        the edges not met yet is the one the search would make, less repeated rows.
        """
        edges = np.asarray(edges, dtype=np.int64)
        kept = self._contacts
        new = [e for e in dict.fromkeys(edges.tolist()) if e not in kept]
        if new:
            new_arr = np.array(new, dtype=np.int64)
            q, t0, t1, f_lo, f_hi = self._translations(new_arr, np.full(len(new), -INF), np.full(len(new), INF))
            order = np.argsort(q, kind="stable")
            q, t0, t1, f_lo, f_hi = q[order], t0[order], t1[order], f_lo[order], f_hi[order]
            ends = np.searchsorted(q, np.arange(len(new) + 1))
            for k, e in enumerate(new):
                a, b = ends[k], ends[k + 1]
                kept[e] = (t0[a:b], t1[a:b], f_lo[a:b], f_hi[a:b])
        parts = [kept[e] for e in edges.tolist()]
        counts = np.fromiter((len(p[0]) for p in parts), np.int64, len(parts))
        q = np.repeat(np.arange(len(parts)), counts)
        cols = [np.concatenate([p[c] for p in parts]) if len(parts) else np.zeros(0) for c in range(4)]
        return q, cols[0], cols[1], cols[2], cols[3]

    def both_ways(self, edges):
        """Unsafe departures of both traversals of each edge, for all times.

        CSR over ``2 * len(edges)`` traversals (see :func:`merge_intervals`):
        each edge forward, then each edge backward.
        """
        n = len(edges)
        if not self.fixed:
            return self._compute(np.concatenate([edges, edges]), np.repeat([True, False], n),
                                 np.full(2 * n, -INF), np.full(2 * n, INF), csr=True)
        self.computed += 2 * n
        tau = self.durations[edges]
        q, t0, t1, f_lo, f_hi = self._translations(edges, np.full(n, -INF), np.full(n, INF))
        # every contact read forward (traversals 0..n-1), then backward (n..2n-1): what _departures makes of the
        # contacts tiled twice, in one compiled pass
        c = np.ascontiguousarray
        group, lo, hi = _both_ways_bounds(c(q, dtype=np.int64), c(t0, dtype=float), c(t1, dtype=float),
                                          c(f_lo, dtype=float), c(f_hi, dtype=float), c(tau[q], dtype=float), n)
        return merge_intervals(group, lo, hi, 2 * n)
