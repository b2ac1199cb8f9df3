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
from .broad_phase import _ByCell, _chunk_boxes, _lap_periods, _laps_meeting, _near_contacts, _near_pieces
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
        self._store = None  # the pieces in flat arrays, appended to body by body (:class:`_Store`)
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
        """The pieces of every body in flat arrays, brought up to date when first asked for after a body was added.

        ``(t0, t1, pad, owner, centre, reach, n_parts, start, edges, angles,
        first, chain)``: each piece's span, pad, body, centre, reach and number of
        convex parts; each part's start; the edge chains of each shape's parts;
        each piece's first part; each part's chain.

        The arrays are appended to body by body (:class:`_Store`), and the grids over them are levels of
        geometrically shrinking size (:class:`_Levels`), so that a set that grows by one body between
        queries (a fleet, each planned robot a body for the next) does not copy and bin all it holds again
        each time (see docs/design/safety.md, 'Sets that grow body by body').
        """
        if self._built is None:
            if self._store is None:
                self._store = _Store()
            st = self._store
            for part in self._parts[st.bodies:]:
                st.append(part)
            # the grid holds one piece of each kind; a repeating body's later laps are found through it
            # (see docs/design/safety.md, 'Laps of repeating bodies')
            self._laps = st.laps()
            self._convex = st.convex
            self._elem_key = st.elem_key.view
            self._chunks = st.chunks()
            self._kinds = st.kinds_view()
            self._built = st.views()
        return self._built

    @property
    def _boxes(self) -> np.ndarray:
        """``(4, K)`` boxes ``x0, y0, x1, y1`` of the kinds of piece (made when asked: the grids hold their own)."""
        self._arrays()
        return self._store.kind_boxes(0, len(self._kinds))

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

    def _grid(self) -> list:
        """The boxes of the kinds of piece binned on grids, one per level: ``[(first kind, end, _ByCell)]``,
        brought up to date when a query first needs them."""
        self._arrays()
        st = self._store
        return st.kind_levels.update(len(self._kinds), st.kind_boxes_lohi)

    def _sweep_pieces(self, query, lo, hi, r, t_lo, t_hi, cache):
        """:meth:`sweeps` when no body repeats: the pieces near each segment (box ``[lo, hi]``, its time window,
        reach within ``r``) in one compiled pass over each level's grid of piece boxes, then their exact clip."""
        verts, a, b, heading, grow, still = query
        t0, t1, _pad, _owner, pc, reach = self._arrays()[:6]
        c = np.ascontiguousarray
        win = t_lo is not None
        head = (c(lo), c(hi), c(a), c(b), c(r), c(t_lo, dtype=float) if win else np.zeros(0),
                c(t_hi, dtype=float) if win else np.zeros(0), win)
        levels = self._grid()

        def level_args(s, e, g):
            return (*head, g.origin, g.cell, g.shape, g.ptr, g.order, g.big, g.lo, g.hi, t0[s:e], t1[s:e], pc[s:e],
                    reach[s:e])

        if (cache and self._convex and np.ptp(heading) == 0.0 and len(convex_parts(verts)) == 1
                and self._n_shapes <= FUSED_SHAPES):
            return self._fused_contacts(verts, float(heading[0]), grow, still, levels, level_args)
        q, p = _by_query([_shifted(_near_pieces(*level_args(s, e, g)), s) for s, e, g in levels])
        row, s_lo, s_hi = self._contacts(verts, a, b, heading, grow, q, p, cache, still)
        return q[row], p[row], s_lo, s_hi

    def _fused_contacts(self, verts, heading: float, grow, still, levels, level_args):
        """Candidates and their exact clip in one compiled pass (:func:`_near_contacts`) per level, over
        half-planes made ahead for every piece (one row per shape).

        For one convex footprint at one heading against convex pieces of few
        shapes (robots that do not turn); ``level_args(s, e, grid)`` are the
        arguments of :func:`_near_pieces` for the pieces ``s..e`` of a level.
        """
        built = self._arrays()
        pieces = (*built[7:10], built[11])
        plane_cache = self._planes.cache(verts, heading, pieces)
        plane_cache.complete(self._planes.rows(plane_cache, pieces, self._elem_key))
        nx, ny, sup = plane_cache.planes
        first, pad = built[10], built[2]
        g_row = np.ascontiguousarray(grow, dtype=float)
        outs = [_shifted(_near_contacts(*level_args(s, e, g), first[s:e], pad[s:e], plane_cache.slot, plane_cache.shift,
                                        nx, ny, sup, g_row, still), s) for s, e, g in levels]
        return _by_query(outs)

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
        levels = self._grid()
        c = np.ascontiguousarray
        kc, kr = self._store.kind_centre.view, self._store.kind_reach.view
        none_t = np.zeros(0)
        head = (c(lo), c(hi), c(a), c(b), c(r), none_t, none_t, False)
        return _by_query([_shifted(_near_pieces(*head, g.origin, g.cell, g.shape, g.ptr, g.order, g.big, g.lo, g.hi,
                                                none_t, none_t, kc[s:e], kr[s:e]), s) for s, e, g in levels])

    def _laps_in_window(self, q, j, t_lo, t_hi):
        """The (query ``q``, kind ``j``) pairs with a lap in the query's window ``[t_lo[q], t_hi[q]]``.

        Returns ``(pair, lap, pair of each lap)``: the pairs kept, every lap
        in a window (a piece), and the index among the pairs kept of each lap's pair.
        """
        t0, t1 = self._arrays()[:2]
        lap_start, lap_count, lap_order, period = self._laps
        c = np.ascontiguousarray
        # _repeats with the window, then the exact test of the spans, in one compiled pass
        src, piece = _laps_meeting(c(j, dtype=np.int64), c(np.asarray(t_lo, float)[q]), c(np.asarray(t_hi, float)[q]),
                                   lap_start, lap_count, lap_order, period, t0, t1)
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
        st = self._store
        out = np.zeros(len(a), dtype=bool)
        for _s, _e, g in st.chunk_levels.update(st.chunk_lo.n, st.chunk_lohi):
            out |= g.meeting(lo, hi, mark_binned=False)
        return out


# Levels: see docs/design/safety.md, 'Sets that grow body by body'
GROWTH = 1.25  # an appended array's capacity grows by this factor when full (a fleet's set holds 100s of MB)
LEVEL_RATIO = 4  # a level of boxes is merged into the one before it once it holds a quarter as many


class _Grow:
    """An array appended to in place, its capacity grown geometrically (``view``: the part in use)."""

    def __init__(self, tail: tuple = (), dtype=float):
        self.a = np.zeros((0, *tail), dtype=dtype)
        self.n = 0

    def extend(self, x: np.ndarray) -> None:
        need = self.n + len(x)
        if need > len(self.a):
            grown = np.empty((max(need, int(GROWTH * len(self.a)) + 64), *self.a.shape[1:]), dtype=self.a.dtype)
            grown[:self.n] = self.a[:self.n]
            self.a = grown
        self.a[self.n:need] = x
        self.n = need

    def widen(self, width: int) -> None:
        """Pad every row on axis 1 to ``width`` with zeros in front (edge chains: zero-length edges, angle 0)."""
        old = self.a.shape[1]
        if width > old:
            grown = np.zeros((len(self.a), width, *self.a.shape[2:]), dtype=self.a.dtype)
            grown[:self.n, width - old:] = self.a[:self.n]
            self.a = grown

    @property
    def view(self) -> np.ndarray:
        return self.a[:self.n]


class _Levels:
    """Boxes binned on grids (:class:`_ByCell`) level by level: boxes ``s..e`` of each level ``(s, e, grid)``.

    Boxes are only appended. New ones make a new last level, merged with
    the one before while it holds at least ``1 / LEVEL_RATIO`` as many, so
    the levels shrink geometrically: a few of them, and each box is binned
    again only a few times as the set grows. A query asks every level; the
    grid passes keep exactly the boxes that meet, so the pairs found are those of one grid over all.
    """

    def __init__(self):
        self.levels: list = []

    def update(self, n: int, boxes) -> list:
        """The levels holding boxes ``0..n``; ``boxes(s, e)`` gives ``(lo, hi)`` of boxes ``s..e``."""
        end = self.levels[-1][1] if self.levels else 0
        if n > end:
            levels = self.levels + [(end, n, None)]
            while len(levels) >= 2 and LEVEL_RATIO * (levels[-1][1] - levels[-1][0]) >= levels[-2][1] - levels[-2][0]:
                (s, _, _), (_, e, _) = levels[-2:]
                levels[-2:] = [(s, e, None)]
            self.levels = [(s, e, _ByCell(*boxes(s, e)) if g is None else g) for s, e, g in levels]
        return self.levels


class _Store:
    """The pieces of a set's bodies in flat arrays, appended to body by body.

    Each body's pieces follow those of the bodies before it: their base (first piece of their kind), their
    parts' chains and their first parts count from the set's first. The kinds, the laps and the chunk boxes
    are appended per body too: a body's kinds are among its own pieces, its laps among its kinds, its chunks
    never reach past it. Once a body repeats, every piece before it is a kind of one lap.
    """

    def __init__(self):
        self.bodies = 0
        self.t0, self.t1, self.pad, self.reach = _Grow(), _Grow(), _Grow(), _Grow()
        self.owner, self.n_parts, self.shape = (_Grow(dtype=np.int64) for _ in range(3))
        self.first = _Grow(dtype=np.int64)
        self.centre = _Grow((2,))
        self.start, self.chain, self.elem_key = _Grow((2,)), _Grow(dtype=np.int64), _Grow(dtype=np.int64)
        self.edges, self.angles = _Grow((1, 2)), _Grow((1,))
        self.width = 0  # of the widest chain
        self.max_parts = 0
        self.convex = True
        self.repeats = False  # some body repeats: kinds, their centres and reach, and the laps are kept
        self.kinds, self.kind_centre, self.kind_reach = _Grow(dtype=np.int64), _Grow((2,)), _Grow()
        self.lap_start, self.lap_count, self.lap_order = (_Grow(dtype=np.int64) for _ in range(3))
        self.period = _Grow()
        self.chunk_lo, self.chunk_hi, self.chunk_cut = _Grow((2,)), _Grow((2,)), _Grow(dtype=np.int64)
        self.kind_levels, self.chunk_levels = _Levels(), _Levels()

    def append(self, part: tuple) -> None:
        """Append one body's pieces (a tuple of :meth:`ObstacleSet.add`)."""
        t0, t1, pad, owner, centre, reach, n_parts, start, edges, angles, base, shape, chain = part
        off, n, off_elem, off_chain = self.t0.n, len(t0), self.start.n, self.edges.n
        for store, x in ((self.t0, t0), (self.t1, t1), (self.pad, pad), (self.owner, owner), (self.centre, centre),
                         (self.reach, reach), (self.n_parts, n_parts), (self.start, start),
                         (self.shape, shape), (self.chain, chain + off_chain)):
            store.extend(x)
        # every chain padded to the widest's width with zero-length edges in front (angle 0 keeps them sorted)
        w = edges.shape[1]
        self.width = width = max(self.width, w)
        self.edges.widen(width)
        self.angles.widen(width)
        self.edges.extend(edges if w == width else np.pad(edges, ((0, 0), (width - w, 0), (0, 0))))
        self.angles.extend(angles if w == width else np.pad(angles, ((0, 0), (width - w, 0))))
        self.first.extend((off_elem + np.concatenate([[0], np.cumsum(n_parts)[:-1]])).astype(np.int64)
                          if n else np.zeros(0, dtype=np.int64))
        self.convex = self.convex and bool(np.all(n_parts == 1))
        # each part of each piece: which shape's part it translates (the same key, the same half-planes but their offsets)
        most = max(self.max_parts, int(n_parts.max()) if n else 0)
        if most != self.max_parts and self.elem_key.n:  # the key's base grew: every key again
            piece, local = ragged(self.n_parts.view[:off])
            self.elem_key = _Grow(dtype=np.int64)
            self.elem_key.extend(self.shape.view[piece] * most + local)
        self.max_parts = most
        piece, local = ragged(n_parts)
        self.elem_key.extend(shape[piece] * (most if len(piece) else 1) + local)
        kinds = np.flatnonzero(base == np.arange(n))
        if len(kinds) < n and not self.repeats:
            self._start_laps(off)
        if self.repeats:
            self._append_laps(off, base, kinds, n)
        chunks = _chunk_boxes(owner[kinds], centre[kinds], reach[kinds])
        if chunks is not None:
            self.chunk_lo.extend(chunks[0])
            self.chunk_hi.extend(chunks[1])
            self.chunk_cut.extend(chunks[2] + (self.kinds.n - len(kinds) if self.repeats else off))
        self.bodies += 1

    def _start_laps(self, n: int) -> None:
        """The first repeating body: the ``n`` pieces before it are each a kind of its own, of one lap."""
        self.repeats = True
        every = np.arange(n, dtype=np.int64)
        for store, x in ((self.kinds, every), (self.kind_centre, self.centre.view[:n]),
                         (self.kind_reach, self.reach.view[:n]), (self.lap_start, every),
                         (self.lap_count, np.ones(n, dtype=np.int64)), (self.lap_order, every),
                         (self.period, np.full(n, np.inf))):
            store.extend(x)

    def _append_laps(self, off: int, base: np.ndarray, kinds: np.ndarray, n: int) -> None:
        """The kinds and laps of the body whose pieces start at ``off``: by kind, each kind's laps in time order,
        and the period between them (inf when they are not evenly apart)."""
        order = np.argsort(base, kind="stable") + off  # by kind, in time order within one
        counts = np.bincount(base, minlength=n)[kinds]
        start = self.lap_order.n + np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
        self.kinds.extend(kinds + off)
        self.kind_centre.extend(self.centre.view[kinds + off])
        self.kind_reach.extend(self.reach.view[kinds + off])
        self.lap_order.extend(order)
        self.lap_start.extend(start)
        self.lap_count.extend(counts)
        self.period.extend(_lap_periods(self.t0.view, start, counts, self.lap_order.view))

    def views(self) -> tuple:
        """The columns in use, as :meth:`ObstacleSet._arrays` gives them."""
        return (self.t0.view, self.t1.view, self.pad.view, self.owner.view, self.centre.view, self.reach.view,
                self.n_parts.view, self.start.view, self.edges.view, self.angles.view, self.first.view,
                self.chain.view)

    def laps(self):
        """``(start, count, order, period)`` of the laps of each kind, None when no body repeats.

        The laps of kind ``k`` are pieces ``order[start[k]:start[k] + count[k]]``, in time order.
        """
        if not self.repeats:
            return None
        return self.lap_start.view, self.lap_count.view, self.lap_order.view, self.period.view

    def kinds_view(self) -> np.ndarray:
        return self.kinds.view if self.repeats else np.arange(self.t0.n)

    def chunks(self):
        """``(lo, hi, first kind)`` of the chunk boxes (:func:`_chunk_boxes`), None with no piece."""
        return None if self.chunk_lo.n == 0 else (self.chunk_lo.view, self.chunk_hi.view, self.chunk_cut.view)

    def kind_boxes_lohi(self, s: int, e: int):
        """``(lo, hi)`` of the boxes of kinds ``s..e`` (each kind's reach around its centre)."""
        if self.repeats:
            c, r = self.kind_centre.view[s:e], self.kind_reach.view[s:e]
        else:
            c, r = self.centre.view[s:e], self.reach.view[s:e]
        return np.column_stack([c[:, 0] - r, c[:, 1] - r]), np.column_stack([c[:, 0] + r, c[:, 1] + r])

    def kind_boxes(self, s: int, e: int) -> np.ndarray:
        lo, hi = self.kind_boxes_lohi(s, e)
        return np.concatenate([lo.T, hi.T])

    def chunk_lohi(self, s: int, e: int):
        return self.chunk_lo.view[s:e], self.chunk_hi.view[s:e]


def _shifted(found: tuple, s: int) -> tuple:
    """A level's ``(query, piece, ...)`` rows with its pieces counted from the set's first (``s`` before it)."""
    return (found[0], found[1] + s, *found[2:])


def _by_query(found: list) -> tuple:
    """The rows ``(query, piece, ...)`` of every level, by query (a level's order kept within a query)."""
    if len(found) == 1:
        return found[0]
    cols = [np.concatenate(c) for c in zip(*found)]
    order = np.argsort(cols[0], kind="stable")
    return tuple(c[order] for c in cols)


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
