"""The spatial broad phase: which pieces (or chunks of them) boxes and segments may come near.

Boxes are binned on a grid (:class:`_ByCell`) and walked by compiled passes;
a repeating body's laps are found from one lap's pieces, a period apart.
Every pass keeps the boxes that touch exactly: it may keep a few pairs that
do not meet, never drop one that does.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from ..geometry import TOUCH, clip_one
from ..util import ragged

if TYPE_CHECKING:
    from .bodies import ObstacleSet

__all__ = ["SegmentBoxes"]


class SegmentBoxes:
    """Fixed segments grown by ``grow``, binned on a grid: which of them the chunks of a set of bodies come near.

    It finds the same segments as :meth:`ObstacleSet.near_segments` with that
    ``grow``, but is built once for segments asked about again and again (a
    roadmap's edges) and queried with the few chunk boxes instead of every
    segment against the chunks.
    """

    def __init__(self, a: np.ndarray, b: np.ndarray, grow: float):
        self.lo, self.hi = np.minimum(a, b) - grow, np.maximum(a, b) + grow
        self.n = len(a)
        self._cells = _ByCell(self.lo, self.hi)

    def near(self, obstacles: "ObstacleSet") -> np.ndarray:
        """Sorted indices of the segments whose grown box meets a chunk box of ``obstacles``."""
        obstacles._arrays()
        if obstacles._chunks is None:
            return np.zeros(0, dtype=np.int64)
        return self.meeting(*obstacles._chunks[:2])

    def meeting(self, c_lo: np.ndarray, c_hi: np.ndarray) -> np.ndarray:
        """Sorted indices of the segments whose grown box meets one of the boxes ``[c_lo[k], c_hi[k]]``."""
        if self.n == 0 or len(c_lo) == 0:
            return np.zeros(0, dtype=np.int64)
        return np.flatnonzero(self._cells.meeting(c_lo, c_hi, mark_binned=True))


# see docs/design/safety.md, 'Chunks of 16 pieces'
CHUNK = 16  # consecutive pieces of a body boxed together for the coarse broad phase


def _lap_periods(t0: np.ndarray, start: np.ndarray, count: np.ndarray, order: np.ndarray) -> np.ndarray:
    """Per kind of piece, the time between its consecutive laps when they are all that far apart (inf else)."""
    n = len(start)
    period = np.full(n, np.inf)
    many = count >= 2
    period[many] = t0[order[start[many] + 1]] - t0[order[start[many]]]
    owner, local = ragged(count)
    lap_t0 = t0[order[start[owner] + local]]
    want = t0[order[start[owner]]] + local * np.where(many, period, 0.0)[owner]
    tol = 1e-9 * (1.0 + np.abs(lap_t0))
    off = np.zeros(n, dtype=bool)
    bad = many[owner] & ~(np.abs(lap_t0 - want) <= tol * (1 + local))
    off[owner[bad]] = True
    period[off | ~(period > 0)] = np.inf
    return period


@njit(cache=True)
def _laps_meeting(kind, t_lo, t_hi, lap_start, lap_count, lap_order, period, t0, t1):
    """The laps of kinds ``kind[i]`` whose span meets ``[t_lo[i], t_hi[i]]``, in one compiled pass.

    Returns ``(pair, lap)``: each lap found and the pair ``i`` it is of, pairs in order and each pair's laps
    in time order. A kind whose laps are ``period`` apart has only the laps near the window looked at (a lap
    more on each side, for rounding), the others all; the spans are then tested exactly. The same laps, in
    the same order, as :meth:`ObstacleSet._repeats` with a window followed by the exact test of the spans.
    """
    n = len(kind)
    cap = max(16, 2 * n)
    out_i = np.empty(cap, dtype=np.int64)
    out_p = np.empty(cap, dtype=np.int64)
    m = 0
    for i in range(n):
        k = kind[i]
        count, s, p = lap_count[k], lap_start[k], period[k]
        first = 0
        if np.isfinite(p):
            k0 = lap_order[s]  # the kind's own piece, lap 0
            lo = np.floor((t_lo[i] - t1[k0]) / p) - 1.0
            hi = np.ceil((t_hi[i] - t0[k0]) / p) + 1.0
            lo = 0.0 if (lo != lo or lo == -np.inf) else (1e18 if lo == np.inf else min(max(lo, 0.0), 1e18))
            hi = -1.0 if (hi != hi or hi == -np.inf) else (1e18 if hi == np.inf else min(max(hi, -1.0), 1e18))
            first = int(min(lo, float(count)))
            count = max(int(min(hi, float(count - 1))) - first + 1, 0)
        for local in range(count):
            piece = lap_order[s + first + local]
            if t1[piece] >= t_lo[i] and t0[piece] <= t_hi[i]:
                if m == cap:
                    cap *= 2
                    out_i = np.concatenate((out_i, np.empty(cap - m, dtype=np.int64)))
                    out_p = np.concatenate((out_p, np.empty(cap - m, dtype=np.int64)))
                out_i[m] = i
                out_p[m] = piece
                m += 1
    return out_i[:m], out_p[:m]


def _chunk_boxes(owner: np.ndarray, centre: np.ndarray, reach: np.ndarray):
    """Boxes ``(lo, hi)``, each holding the reach of up to CHUNK consecutive pieces of one body, and the first piece of each."""
    if len(owner) == 0:
        return None
    body_start = np.flatnonzero(np.concatenate([[True], owner[1:] != owner[:-1]]))
    starts_of = np.repeat(body_start, np.diff(np.concatenate([body_start, [len(owner)]])))
    local = np.arange(len(owner)) - starts_of
    new = np.concatenate([[True], (owner[1:] != owner[:-1]) | (local[1:] % CHUNK == 0)])
    cut = np.flatnonzero(new)
    x0 = np.minimum.reduceat(centre[:, 0] - reach, cut)
    y0 = np.minimum.reduceat(centre[:, 1] - reach, cut)
    x1 = np.maximum.reduceat(centre[:, 0] + reach, cut)
    y1 = np.maximum.reduceat(centre[:, 1] + reach, cut)
    return np.column_stack([x0, y0]), np.column_stack([x1, y1]), cut


# binned on a grid, not sorted into runs: see docs/design/safety.md, 'Grid broad phase'
class _ByCell:
    """Boxes ``[lo, hi]`` binned on a grid by lower corner; the few larger than a cell are kept apart.

    Cells are as large as all but the largest 1 % of the boxes (and the grid
    at most 1024 cells a side), so the boxes a query box can meet have their
    corner in the cells it covers or in the row and column just below and
    left of it, or are among the large ones, which every query looks at.
    """

    def __init__(self, lo: np.ndarray, hi: np.ndarray):
        self.lo, self.hi = np.ascontiguousarray(lo, dtype=float), np.ascontiguousarray(hi, dtype=float)
        n = len(self.lo)
        self.origin = self.lo.min(axis=0) if n else np.zeros(2)
        extent = (self.lo.max(axis=0) - self.origin) if n else np.zeros(2)
        size = np.max(self.hi - self.lo, axis=1) if n else np.zeros(0)
        typical = float(np.partition(size, int(0.99 * (n - 1)))[int(0.99 * (n - 1))]) if n else 1.0
        self.cell = max(typical, float(extent.max()) / 1024.0 if n else 0.0, 1e-9)
        big = size > self.cell
        self.big = np.flatnonzero(big).astype(np.int64)
        small = np.flatnonzero(~big)
        ij = np.floor((self.lo[small] - self.origin) / self.cell).astype(np.int64)
        self.shape = np.ascontiguousarray((ij.max(axis=0) + 1) if len(small) else np.ones(2), dtype=np.int64)
        key = ij[:, 0] * self.shape[1] + ij[:, 1]
        order = np.argsort(key, kind="stable")
        self.order = small[order].astype(np.int64)
        self.ptr = np.searchsorted(key[order], np.arange(int(self.shape[0] * self.shape[1]) + 1)).astype(np.int64)

    def meeting(self, lo: np.ndarray, hi: np.ndarray, mark_binned: bool) -> np.ndarray:
        """Which binned boxes meet one of the query boxes ``[lo[q], hi[q]]`` (``mark_binned``), or which
        query boxes meet one of the binned boxes (otherwise); touching counts."""
        c = np.ascontiguousarray
        return _meeting(c(lo, dtype=float), c(hi, dtype=float), self.origin, self.cell, self.shape, self.ptr,
                        self.order, self.big, self.lo, self.hi, mark_binned)


@njit(cache=True)
def _cell_range(lo, hi, origin, cell, n):
    """Cells ``first..last`` (clamped to ``0..n - 1``) holding box corners that may meet ``[lo, hi]`` on one axis."""
    pad = 1e-12 * (abs(lo) + abs(hi) + cell + 1.0)  # rounding room: exactly touching boxes are kept
    f = math.floor((lo - cell - pad - origin) / cell)
    g = math.floor((hi + pad - origin) / cell)
    if not (f == f and g == g):  # NaN: every cell
        return 0, n - 1
    first = 0 if f < 0.0 else (n if f > n else int(f))
    last = -1 if g < 0.0 else (n - 1 if g > n - 1 else int(g))
    return first, last


@njit(cache=True, inline="always")  # inlined: a call per query would pass (and count references to) every array
def _box_candidates(x_lo, y_lo, x_hi, y_hi, origin, cell, shape, ptr, order, big, b_lo, b_hi, out, limit):
    """Puts the binned boxes ``[b_lo, b_hi]`` (:class:`_ByCell`) meeting box ``[x_lo, x_hi] x [y_lo, y_hi]``
    into ``out``, up to ``limit`` of them; how many."""
    x0, x1 = _cell_range(x_lo, x_hi, origin[0], cell, shape[0])
    y0, y1 = _cell_range(y_lo, y_hi, origin[1], cell, shape[1])
    n_cells = max(x1 - x0 + 1, 0) if y1 >= y0 else 0
    n = 0
    for c in range(n_cells + 1):
        if c < n_cells:
            row = (x0 + c) * shape[1]
            k0, k1 = ptr[row + y0], ptr[row + y1 + 1]
        else:
            k0, k1 = 0, len(big)  # the large boxes, last
        for k in range(k0, k1):
            j = order[k] if c < n_cells else big[k]
            if x_lo <= b_hi[j, 0] and x_hi >= b_lo[j, 0] and y_lo <= b_hi[j, 1] and y_hi >= b_lo[j, 1]:
                out[n] = j
                n += 1
                if n == limit:
                    return n
    return n


@njit(cache=True)
def _meeting(lo, hi, origin, cell, shape, ptr, order, big, b_lo, b_hi, mark_binned):
    """:meth:`_ByCell.meeting`: binned boxes ``[b_lo, b_hi]`` meeting a query box (``mark_binned``), or query boxes
    meeting a binned one."""
    out = np.zeros(len(b_lo) if mark_binned else len(lo), dtype=np.bool_)
    cand = np.empty(len(b_lo), dtype=np.int64)
    for q in range(len(lo)):
        n = _box_candidates(lo[q, 0], lo[q, 1], hi[q, 0], hi[q, 1], origin, cell, shape, ptr, order, big, b_lo, b_hi,
                            cand, len(b_lo) if mark_binned else 1)
        if not mark_binned:
            out[q] = n > 0
        for k in range(n if mark_binned else 0):
            out[cand[k]] = True
    return out


@njit(cache=True)
def _near_pieces(lo, hi, a, b, r, t_lo, t_hi, window, origin, cell, shape, ptr, order, big, b_lo, b_hi, t0, t1, centre,
                 reach):
    """``(query, piece)`` of every piece whose box meets query box ``[lo, hi]`` (in its time window, when
    ``window``) and whose reach comes within ``r[q]`` of segment ``a[q] -> b[q]``; queries in order.

    The piece boxes are binned on a grid, the large ones apart (:class:`_ByCell`).
    """
    cap = 64 + 8 * len(lo)
    out_q = np.empty(cap, dtype=np.int64)
    out_p = np.empty(cap, dtype=np.int64)
    cand = np.empty(len(b_lo), dtype=np.int64)
    n = 0
    for q in range(len(lo)):
        dx, dy = b[q, 0] - a[q, 0], b[q, 1] - a[q, 1]
        dd = max(dx * dx + dy * dy, 1e-300)
        n_cand = _box_candidates(lo[q, 0], lo[q, 1], hi[q, 0], hi[q, 1], origin, cell, shape, ptr, order, big, b_lo,
                                 b_hi, cand, len(b_lo))
        for i in range(n_cand):
            j = cand[i]
            if window and not (t1[j] >= t_lo[q] and t0[j] <= t_hi[q]):
                continue
            wx, wy = centre[j, 0] - a[q, 0], centre[j, 1] - a[q, 1]
            s = min(max((wx * dx + wy * dy) / dd, 0.0), 1.0)
            if math.hypot(wx - s * dx, wy - s * dy) > r[q] + reach[j]:
                continue
            if n == cap:
                cap *= 2
                out_q = np.concatenate((out_q, np.empty(cap - n, dtype=np.int64)))
                out_p = np.concatenate((out_p, np.empty(cap - n, dtype=np.int64)))
            out_q[n] = q
            out_p[n] = j
            n += 1
    return out_q[:n], out_p[:n]


@njit(cache=True)
def _near_contacts(lo, hi, a, b, r, t_lo, t_hi, window, origin, cell, shape, ptr, order, big, b_lo, b_hi, t0, t1,
                   centre, reach, first, pad, slot, shift, nx, ny, sup, grow, still):
    """:func:`_near_pieces` and the exact clip of each pair in one pass (one convex footprint at one heading,
    convex pieces): ``(query, piece, s_lo, s_hi)`` of every contact, as :meth:`ObstacleSet.sweeps` gives them.

    Piece ``j`` reads half-plane row ``slot[first[j]]`` for the query point moved by ``-shift[first[j]]``.
    """
    q_near, p_near = _near_pieces(lo, hi, a, b, r, t_lo, t_hi, window, origin, cell, shape, ptr, order, big, b_lo,
                                  b_hi, t0, t1, centre, reach)
    n = len(q_near)
    s_lo, s_hi = np.empty(n), np.empty(n)
    keep = np.zeros(n, dtype=np.bool_)
    for k in range(n):
        q, j = q_near[k], p_near[k]
        e = first[j]
        lo_k, hi_k = clip_one(nx, ny, sup, slot[e], a[q, 0] - shift[e, 0], a[q, 1] - shift[e, 1],
                              b[q, 0] - a[q, 0], b[q, 1] - a[q, 1], grow[q] + pad[j] + TOUCH, still)
        s_lo[k], s_hi[k] = lo_k, hi_k
        keep[k] = lo_k <= hi_k
    return q_near[keep], p_near[keep], s_lo[keep], s_hi[keep]
