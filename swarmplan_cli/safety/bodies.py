"""Moving bodies and their space-time pieces, with the queries that find where footprints come near them.

Each moving body (an obstacle, or a robot planned earlier) is cut into
space-time *pieces*: a time span ``[t0, t1]``, the body placed at the span's
midpoint, and a pad that bounds how far any of its points moves within the
span (see :meth:`scenario.motion.Motion.pieces`). Everything the body covers during the
span lies within ``pad`` of that polygon, so a test against the grown polygon
holds at every instant of the span, not only at samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import chains, circumradius, clip, convex_parts, gentle, place, sum_clip
from ..util import ragged
from .broad_phase import _ByCell, _chunk_boxes, _lap_periods, _near_contacts, _near_pieces
from .half_planes import _HalfPlanes, _robot_chains
from .interval_sets import INF

__all__ = ["Body", "ObstacleSet"]


@dataclass(frozen=True)
class Body:
    """A moving body: footprint ``verts`` following ``motion`` during ``[t_from, t_to]``."""

    name: str
    verts: np.ndarray
    motion: object
    t_from: float = 0.0
    t_to: float = INF


# the fused pass and its bound: see docs/design/safety.md, 'Fused candidates-and-clip pass'
FUSED_SHAPES = 4096  # shapes (heading and scale) of a set's pieces up to which half-planes are made for all ahead


class ObstacleSet:
    """Space-time pieces of moving bodies, with a spatial index over them.

    Each piece is kept as the convex parts of its polygon (edge chains, see
    :mod:`geometry.contact`), so that a robot translating along a segment can be
    clipped against it exactly.

    Parameters
    ----------
    horizon : float
        Bodies are known on ``[0, horizon]``; a piece that reaches the horizon
        is taken to last forever.
    step : float
        Longest piece of moving bodies (s).
    """

    def __init__(self, horizon: float, step: float):
        self.horizon = float(horizon)
        self.step = float(step)
        self._parts: list[tuple] = []
        self.names: list[str] = []
        self._built = None
        self._planes = _HalfPlanes()  # the half-plane caches, per footprint and heading
        self._n_shapes = 0  # pieces of one shape (heading and scale) are translations of each other

    def add(self, body: Body) -> None:
        """Add one body (its pieces are computed now)."""
        radius = circumradius(body.verts)
        t0, t1, pose, scale, pad, base = body.motion.pieces(self.horizon, self.step, radius)
        lo, hi = max(body.t_from, 0.0), min(body.t_to, self.horizon)
        keep = (t1 >= lo) & (t0 <= hi)
        t0, t1 = np.maximum(t0[keep], lo), np.minimum(t1[keep], hi)
        t1 = np.where(t1 >= self.horizon, INF, t1)
        pose, scale, pad = pose[keep], scale[keep], pad[keep]
        base = _first_of_kind(base[keep])
        parts = convex_parts(body.verts)
        n, k = len(t0), len(parts)
        rep, shape = _shapes(pose, scale)
        start, edges, angles, chain = _part_chains(parts, pose, scale, rep, shape)
        reach = radius * np.max(scale, axis=1) + pad
        owner = np.full(n, len(self.names))
        self._parts.append((t0, t1, pad, owner, pose[:, :2], reach, np.full(n, k), start, edges, angles, base,
                            self._n_shapes + shape, chain))
        self._n_shapes += len(rep)
        self.names.append(body.name)
        self._built = None  # the half-plane caches stay: pieces are only appended

    def last(self, n: int) -> "ObstacleSet":
        """A new set of the ``n`` bodies added last (pieces are shared, not recomputed)."""
        other = ObstacleSet(self.horizon, self.step)
        if n > 0:
            drop = len(self.names) - n  # owners count from the first body kept
            other._parts = [(*part[:3], part[3] - drop, *part[4:]) for part in self._parts[-n:]]
            other.names = self.names[-n:]
            other._n_shapes = self._n_shapes
        return other

    def copy(self) -> "ObstacleSet":
        """A new set with the same bodies (pieces are shared, not recomputed)."""
        other = ObstacleSet(self.horizon, self.step)
        other._parts = list(self._parts)
        other.names = list(self.names)
        other._n_shapes = self._n_shapes
        return other

    def _arrays(self):
        """The pieces of every body in flat arrays, built when first asked for after a body was added.

        ``(t0, t1, pad, owner, centre, reach, n_parts, start, edges, angles,
        first, chain)``: each piece's span, pad, body, centre, reach and number of
        convex parts; each part's start; the edge chains of each shape's parts;
        each piece's first part; each part's chain.
        """
        if self._built is None:
            cols, edges, angles, base, shape, chain = _stacked(self._parts)
            c, r = cols[4], cols[5]
            # the grid holds one piece of each kind; a repeating body's later laps are found through it
            # (see docs/design/safety.md, 'Laps of repeating bodies')
            kinds = np.flatnonzero(base == np.arange(len(base)))
            self._laps = _lap_index(cols[0], base, kinds)
            self._boxes = np.stack([c[kinds, 0] - r[kinds], c[kinds, 1] - r[kinds],
                                    c[kinds, 0] + r[kinds], c[kinds, 1] + r[kinds]])
            self._chunk_cells = None  # the chunks binned on a grid, when a query first needs them
            self._by_cell = None  # the kinds binned on a grid, when a query first needs them
            self._kind_reach = None  # centres and reach of the kinds, for repeating bodies
            first = np.concatenate([[0], np.cumsum(cols[6])[:-1]]).astype(np.int64)
            # each part of each piece: which shape's part it translates (the same key, the same half-planes but their offsets)
            piece, local = ragged(cols[6])
            self._elem_key = shape[piece] * (int(cols[6].max()) if len(piece) else 1) + local
            self._convex = bool(np.all(cols[6] == 1))
            self._chunks = _chunk_boxes(cols[3][kinds], c[kinds], r[kinds])
            self._kinds = kinds
            self._built = (*cols, edges, angles, first, chain)
        return self._built

    def __len__(self) -> int:
        return len(self._arrays()[0])

    def sweeps(self, verts, a, b, heading, grow, t_lo=None, t_hi=None, cache=False):
        """Where footprints translating along segments come near pieces.

        Footprint ``verts`` at heading ``heading[q]`` moves with its origin from
        ``a[q]`` to ``b[q]`` (``a == b`` for one standing still). A row is
        reported for each piece it comes within ``grow[q] + pad[piece]`` of,
        with the range of the segment parameter (0 at ``a``, 1 at ``b``) where
        it does (conservative, see :mod:`geometry.contact`); a piece may give several
        rows when the shapes are not convex.

        Parameters
        ----------
        verts : numpy.ndarray
            Body-frame footprint.
        a, b : numpy.ndarray
            ``(Q, 2)`` ends of each segment; ``b`` the very array ``a`` for
            footprints standing still (tested as such, which is quicker).
        heading : numpy.ndarray
            ``(Q,)`` headings (degrees).
        grow : float or numpy.ndarray
            Clearance asked of each query.
        t_lo, t_hi : numpy.ndarray, optional
            Only pieces whose span meets ``[t_lo[q], t_hi[q]]`` are considered.
        cache : bool
            Keep the configuration-space obstacles built for reuse by later
            calls; pays when the footprint comes back at the same heading
            (a robot that does not turn).

        Returns
        -------
        q, p, s_lo, s_hi : numpy.ndarray
            Query, piece, and the parameter range, one row per contact.
        """
        t0 = self._arrays()[0]
        still = a is b  # one array for both ends: footprints standing still
        a = np.atleast_2d(np.asarray(a, float))
        b = a if still else np.atleast_2d(np.asarray(b, float))
        grow = np.asarray(grow, dtype=float)
        if grow.ndim == 0:
            grow = np.full(len(a), float(grow))
        none = np.zeros(0, dtype=int)
        if len(t0) == 0 or len(a) == 0:
            return none, none, np.zeros(0), np.zeros(0)
        r = circumradius(verts) + grow
        lo, hi = np.minimum(a, b) - r[:, None], np.maximum(a, b) + r[:, None]
        query = (verts, a, b, heading, grow, still)
        if self._laps is None:
            return self._sweep_pieces(query, lo, hi, r, t_lo, t_hi, cache)
        return self._sweep_laps(query, lo, hi, r, t_lo, t_hi, cache)

    def _grid(self) -> _ByCell:
        """The boxes of the kinds of piece binned on a grid, made when a query first needs them."""
        if self._by_cell is None:
            kb = self._boxes
            self._by_cell = _ByCell(kb[:2].T, kb[2:].T)
        return self._by_cell

    def _sweep_pieces(self, query, lo, hi, r, t_lo, t_hi, cache):
        """:meth:`sweeps` when no body repeats: the pieces near each segment (box ``[lo, hi]``, its time window,
        reach within ``r``) in one compiled pass over the grid of piece boxes, then their exact clip."""
        verts, a, b, heading, grow, still = query
        t0, t1, _pad, _owner, pc, reach = self._arrays()[:6]
        g = self._grid()
        c = np.ascontiguousarray
        win = t_lo is not None
        args = (c(lo), c(hi), c(a), c(b), c(r), c(t_lo, dtype=float) if win else np.zeros(0),
                c(t_hi, dtype=float) if win else np.zeros(0), win, g.origin, g.cell, g.shape,
                g.ptr, g.order, g.big, g.lo, g.hi, t0, t1, pc, reach)
        if (cache and self._convex and np.ptp(heading) == 0.0 and len(convex_parts(verts)) == 1
                and self._n_shapes <= FUSED_SHAPES):
            return self._fused_contacts(verts, float(heading[0]), grow, still, args)
        q, p = _near_pieces(*args)
        row, s_lo, s_hi = self._contacts(verts, a, b, heading, grow, q, p, cache, still)
        return q[row], p[row], s_lo, s_hi

    def _fused_contacts(self, verts, heading: float, grow, still, near_args):
        """Candidates and their exact clip in one compiled pass (:func:`_near_contacts`), over half-planes made
        ahead for every piece (one row per shape).

        For one convex footprint at one heading against convex pieces of few
        shapes (robots that do not turn); ``near_args`` are those of
        :func:`_near_pieces`.
        """
        built = self._arrays()
        pieces = (*built[7:10], built[11])
        plane_cache = self._planes.cache(verts, heading, pieces)
        plane_cache.complete(self._planes.rows(plane_cache, pieces, self._elem_key))
        nx, ny, sup = plane_cache.planes
        first, pad = built[10], built[2]
        return _near_contacts(*near_args, first, pad, plane_cache.slot, plane_cache.shift, nx, ny, sup,
                              np.ascontiguousarray(grow, dtype=float), still)

    def _sweep_laps(self, query, lo, hi, r, t_lo, t_hi, cache):
        """:meth:`sweeps` with repeating bodies: each kind of piece is tested once (its span is not its laps', so
        no time window here) and its contacts are handed to its laps (those in the time window, when one is given)."""
        verts, a, b, heading, grow, still = query
        q, j = self._near_kinds(lo, hi, a, b, r)
        p = self._kinds[j]
        if t_lo is not None:
            live, piece, x_row = self._laps_in_window(q, j, t_lo, t_hi)
            q, p = q[live], p[live]
            row, s_lo, s_hi = self._contacts(verts, a, b, heading, grow, q, p, cache, still)
        else:
            row, s_lo, s_hi = self._contacts(verts, a, b, heading, grow, q, p, cache, still)
            touched = row[np.concatenate([[True], row[1:] != row[:-1]])] if len(row) else row  # row is sorted
            src, piece = self._repeats(j[touched])
            x_row = touched[src]
        return _to_laps(q, row, s_lo, s_hi, piece, x_row)

    def _near_kinds(self, lo, hi, a, b, r):
        """``(query, kind)`` of the kinds of piece whose box meets query box ``[lo, hi]`` and whose reach comes
        within ``r[q]`` of segment ``a[q] -> b[q]``, at any time; ``kind`` indexes ``self._kinds``."""
        g = self._grid()
        c = np.ascontiguousarray
        if self._kind_reach is None:
            pc, reach = self._arrays()[4:6]
            self._kind_reach = (c(pc[self._kinds]), c(reach[self._kinds]))
        none_t = np.zeros(0)
        return _near_pieces(c(lo), c(hi), c(a), c(b), c(r), none_t, none_t, False, g.origin, g.cell, g.shape,
                            g.ptr, g.order, g.big, g.lo, g.hi, none_t, none_t, *self._kind_reach)

    def _laps_in_window(self, q, j, t_lo, t_hi):
        """The (query ``q``, kind ``j``) pairs with a lap in the query's window ``[t_lo[q], t_hi[q]]``.

        Returns ``(pair, lap, pair of each lap)``: the pairs kept, every lap
        in a window (a piece), and the index among the pairs kept of each lap's pair.
        """
        t0, t1 = self._arrays()[:2]
        src, piece = self._repeats(j, t_lo[q], t_hi[q])
        keep = (t1[piece] >= t_lo[q[src]]) & (t0[piece] <= t_hi[q[src]])
        src, piece = src[keep], piece[keep]
        # the pairs with a lap in the window, and each lap's index among them (src is sorted)
        new = np.ones(len(src), dtype=bool)
        new[1:] = src[1:] != src[:-1]
        live, x_row = src[new], np.cumsum(new) - 1
        return live, piece, x_row

    def _repeats(self, kind, t_lo=None, t_hi=None):
        """Every piece of each of the kinds ``kind`` (tree indices): ``(index into kind, piece)``, in order.

        With a window ``[t_lo[k], t_hi[k]]`` per kind, only the laps that may meet it (a lap more on each
        side, for rounding), when the kind's laps are a period apart; the caller tests the spans exactly.
        """
        lap_start, lap_count, lap_order, period = self._laps
        first = np.zeros(len(kind), dtype=np.int64)
        count = lap_count[kind]
        if t_lo is not None:
            t0, t1 = self._arrays()[:2]
            p = period[kind]
            even = np.isfinite(p)
            k0 = lap_order[lap_start[kind]]  # the kind's own piece, lap 0
            with np.errstate(invalid="ignore", divide="ignore"):
                lo = np.floor((np.asarray(t_lo, float) - t1[k0]) / p) - 1
                hi = np.ceil((np.asarray(t_hi, float) - t0[k0]) / p) + 1
            lo = np.where(even, np.clip(np.nan_to_num(lo, nan=0.0, neginf=0.0, posinf=1e18), 0, 1e18), 0)
            hi = np.where(even, np.clip(np.nan_to_num(hi, nan=-1.0, neginf=-1.0, posinf=1e18), -1, 1e18), count - 1)
            first = np.minimum(lo, count).astype(np.int64)
            count = np.maximum(np.minimum(hi, count - 1).astype(np.int64) - first + 1, 0)
        src, local = ragged(count)
        return src, lap_order[lap_start[kind][src] + first[src] + local]

    def _contacts(self, verts, a, b, heading, grow, q, p, cache, still=False):
        """Exact test of the candidate rows (query q, piece p): ``(row, s_lo, s_hi)`` of each contact, by row."""
        if len(q) == 0:
            return np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0)
        pad, n_parts, p_start, c_edges, c_ang, first, chain = (self._arrays()[k] for k in (2, 6, 7, 8, 9, 10, 11))
        parts = convex_parts(verts)
        nr = len(parts)
        hq = heading[q]
        if hq.min() == hq.max():
            heads, which = hq[:1], np.zeros(len(q), dtype=np.int64)
        else:
            heads, which = np.unique(hq, return_inverse=True)
        # one row per (query, piece, piece part, robot part)
        if nr == 1 and self._convex:
            elem, rpart, row = first[p], which, np.arange(len(q))
        else:
            row, local = ragged(n_parts[p] * nr)
            elem = first[p][row] + local // nr
            rpart = which[row] * nr + local % nr
        qq = q[row]
        at = a[qq]
        u, d = None if still else b[qq] - a[qq], grow[qq] + pad[p[row]]
        if cache and len(heads) == 1:
            planes, rows, shift = self._planes.lookup(verts, float(heads[0]), elem, rpart,
                                                      (p_start, c_edges, c_ang, chain), self._elem_key)
            s_lo, s_hi = clip(*planes, at - shift, u, d, rows)
        else:
            # each (piece part, robot part) sum made and clipped in one compiled pass, not kept
            r_start, r_edges, r_ang = _robot_chains(parts, heads)
            s_lo, s_hi = sum_clip(p_start, c_edges, c_ang, chain[elem], r_start, r_edges, r_ang, rpart, at, u, d,
                                  corners=not gentle(parts), sa=elem)
        hit = s_lo <= s_hi
        return row[hit], s_lo[hit], s_hi[hit]

    def spans(self, pieces):
        """Time spans ``(t0, t1)`` of pieces."""
        t0, t1 = self._arrays()[:2]
        return t0[pieces], t1[pieces]

    def owners(self, verts, poses, grow=0.0, to=None, t_lo=None, t_hi=None) -> set:
        """Names of the bodies that come within ``grow`` of ``verts`` standing at any of ``poses``.

        With ``to``, the footprint moves from each pose to ``to[k]`` at the
        heading of ``poses[k]``; with ``t_lo``/``t_hi``, only pieces present
        in that time window count.
        """
        poses = np.atleast_2d(np.asarray(poses, float))
        ends = poses if to is None else np.atleast_2d(np.asarray(to, float))
        window = {}
        if t_lo is not None:
            window = {"t_lo": np.full(len(poses), float(t_lo)), "t_hi": np.full(len(poses), float(t_hi))}
        xy = poses[:, :2]
        _, p, _, _ = self.sweeps(verts, xy, xy if to is None else ends[:, :2], poses[:, 2], grow, **window)
        owner = self._arrays()[3]
        return {self.names[k] for k in np.unique(owner[p])}

    def body_of(self, pieces) -> np.ndarray:
        """Index in :attr:`names` of the body each of ``pieces`` belongs to."""
        return self._arrays()[3][np.asarray(pieces, dtype=np.int64)]

    def n_chunks(self) -> int:
        """How many boxes :meth:`near_segments` holds (each segment is tested against those binned near it)."""
        self._arrays()
        return 0 if self._chunks is None else len(self._chunks[0])

    def near_segments(self, a: np.ndarray, b: np.ndarray, grow: float) -> np.ndarray:
        """Which segments ``a[i] -> b[i]`` may pass within ``grow`` of some piece (a coarse broad phase).

        Boxes around runs of consecutive pieces of a body are tested, so a few
        segments are kept that no piece comes near; none that one does is dropped.
        """
        self._arrays()
        if self._chunks is None or len(a) == 0:
            return np.zeros(len(a), dtype=bool)
        lo, hi = np.minimum(a, b) - grow, np.maximum(a, b) + grow
        if self._chunk_cells is None:
            self._chunk_cells = _ByCell(*self._chunks[:2])
        return self._chunk_cells.meeting(lo, hi, mark_binned=False)


def _first_of_kind(base: np.ndarray) -> np.ndarray:
    """Each piece's first piece of its kind (same pose, scale and pad), which stands for its repetitions."""
    if not np.all(np.diff(base) == 1):  # else every piece is its own kind (no laps)
        _, first_of, kind = np.unique(base, return_index=True, return_inverse=True)
        return first_of[kind.ravel()]
    return np.arange(len(base))


def _shapes(pose: np.ndarray, scale: np.ndarray):
    """``(rep, shape)``: a piece of each shape (heading and scale), and the shape of each piece."""
    n = len(pose)
    if n and np.ptp(pose[:, 2]) == 0.0 and np.ptp(scale, axis=0).max() == 0.0:  # one shape: it only translates
        return np.zeros(1, dtype=np.int64), np.zeros(n, dtype=np.int64)
    _, rep, shape = np.unique(np.column_stack([pose[:, 2], scale]), axis=0, return_index=True,
                              return_inverse=True)
    return rep, shape.ravel()


def _part_chains(parts: np.ndarray, pose: np.ndarray, scale: np.ndarray, rep: np.ndarray, shape: np.ndarray):
    """Edge chains ``(start, edges, angles, chain)`` of the convex ``parts`` of every piece, piece after piece.

    Chains (``edges``, ``angles``) are made and kept for one piece per shape; the others are its translations:
    ``start`` gives where each piece's part starts, ``chain`` which chain it walks (see docs/design/safety.md,
    'Pieces of one shape share their chains and half-planes').
    """
    k, v = len(parts), parts.shape[1]
    placed = np.stack([place(part, pose[rep], scale[rep]) for part in parts], axis=1).reshape(len(rep) * k, v, 2)
    r_start, r_edges, r_angles = chains(placed)
    row = (shape[:, None] * k + np.arange(k)).ravel()
    start = r_start[row] + np.repeat(pose[:, :2] - pose[rep[shape], :2], k, axis=0)
    return start, r_edges, r_angles, row


def _stacked(parts: list):
    """The bodies' pieces (:meth:`ObstacleSet.add`) in flat arrays: ``(cols, edges, angles, base, shape, chain)``.

    ``cols`` are the eight per-piece and per-part columns, ``edges`` and
    ``angles`` the shapes' chains, ``base`` each piece's first of its kind,
    ``shape`` each piece's shape, counted over the whole set, and ``chain``
    each part's row in ``edges``.
    """
    if not parts:
        cols = [np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0, dtype=int), np.zeros((0, 2)),
                np.zeros(0), np.zeros(0, dtype=int), np.zeros((0, 2))]
        none = np.zeros(0, dtype=np.int64)
        return cols, np.zeros((0, 1, 2)), np.zeros((0, 1)), none, none, none
    width = max(part[8].shape[1] for part in parts)
    cols = [np.concatenate(c) for c in zip(*(part[:8] for part in parts))]
    # pad every chain to one width with zero-length edges in front (angle 0 keeps them sorted)
    edges = np.concatenate([p[8] if p[8].shape[1] == width else
                            np.pad(p[8], ((0, 0), (width - p[8].shape[1], 0), (0, 0))) for p in parts])
    angles = np.concatenate([p[9] if p[9].shape[1] == width else
                             np.pad(p[9], ((0, 0), (width - p[9].shape[1], 0))) for p in parts])
    offsets = np.cumsum([0] + [len(p[0]) for p in parts[:-1]])
    base = np.concatenate([p[10] + off for p, off in zip(parts, offsets)])
    chain_offsets = np.cumsum([0] + [len(p[8]) for p in parts[:-1]])
    chain = np.concatenate([p[12] + off for p, off in zip(parts, chain_offsets)])
    return cols, edges, angles, base, np.concatenate([p[11] for p in parts]), chain


def _lap_index(t0: np.ndarray, base: np.ndarray, kinds: np.ndarray):
    """``(start, count, order, period)`` of the laps of each kind of piece (``kinds``), or None when no body repeats.

    The laps of kind ``k`` are pieces ``order[start[k]:start[k] + count[k]]``, in time order.
    """
    if not len(kinds) < len(base):
        return None
    order = np.argsort(base, kind="stable")  # by kind, in time order within one
    counts = np.bincount(base, minlength=len(base))[kinds]
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    return start, counts, order, _lap_periods(t0, start, counts, order)


def _to_laps(q, row, s_lo, s_hi, piece, x_row):
    """Every lap of a row gets every contact of the row (contacts are sorted by row).

    ``piece[i]`` is a lap of row ``x_row[i]``; returns the
    ``(query, piece, s_lo, s_hi)`` of :meth:`ObstacleSet.sweeps`.
    """
    per_row = np.bincount(row, minlength=len(q))
    first = np.cumsum(per_row) - per_row
    out, local = ragged(per_row[x_row])
    ci = first[x_row[out]] + local
    return q[row[ci]], piece[out], s_lo[ci], s_hi[ci]
