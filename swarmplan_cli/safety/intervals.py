"""Moving bodies projected onto a roadmap: safe intervals of nodes and safe departures on edges.

Each moving body (an obstacle, or a robot planned earlier) is cut into
space-time *pieces*: a time span ``[t0, t1]``, the body placed at the span's
midpoint, and a pad that bounds how far any of its points moves within the
span (see :meth:`motion.Motion.pieces`). Everything the body covers during the
span lies within ``pad`` of that polygon, so a test against the grown polygon
holds at every instant of the span, not only at samples.

* A node is unsafe during a piece's span when the robot's footprint there is
  within ``margin + pad`` of the piece.
* An edge traversal is cut into sub-motions only where it turns; sub-motion
  ``j`` is the footprint at its mid heading, grown by half its turn's sweep,
  translating over edge times ``[s_j, s_{j+1}]``. Clipping it against a piece
  (:mod:`contact`) gives the edge times ``[s_in, s_out]`` at which it is too
  close, so departures ``[t0 - s_out, t1 - s_in]`` meet the piece; their union
  is the edge's unsafe set. A straight move is one sub-motion: exact in space,
  and exact in time up to the piece's pad.

Closed unsafe sets are used throughout; their end points are safe, because the
neighbouring piece, which covers the same instant, was found clear.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..util import ragged, union, unique
from ..geometry import angle_delta
from ..geometry import TOUCH, chains, clip, clip_one, convex_parts, gentle, halfplanes, sum_clip
from ..geometry import circumradius, place
from ..util import Kept

__all__ = ["Body", "ObstacleSet", "merge_intervals", "NodeIntervals", "node_intervals", "standing_contacts",
           "safe_complement", "LazyNodeIntervals", "Imprints", "EdgeSafety", "IntervalStore"]

INF = float("inf")


@dataclass(frozen=True)
class Body:
    """A moving body: footprint ``verts`` following ``motion`` during ``[t_from, t_to]``."""

    name: str
    verts: np.ndarray
    motion: object
    t_from: float = 0.0
    t_to: float = INF


MAX_CACHED_HEADINGS = 16


class _PlaneCache:
    """C-obstacle half-planes of piece parts against one robot part at one heading, filled on first use.

    Parts that are translations of one another share a row: element ``i``
    reads row ``slot[i]`` for a query point moved by ``-shift[i]`` (a
    half-plane moved by ``d`` holds ``x`` exactly when the unmoved one holds
    ``x - d``).
    """

    def __init__(self, n_elems: int, robot, corners: bool, width: int):
        self.robot = robot  # chains of the reflected robot parts
        self.corners = corners
        self.width = width  # chain width of the pieces it was made for
        self.slot = np.full(n_elems, -1, dtype=np.int64)
        self.shift = np.zeros((n_elems, 2))
        self.planes = None  # (nx, ny, support), rows by slot
        self.used = 0
        self.complete_to = 0  # every element before this one has a row

    def grow(self, n_elems: int) -> None:
        """Make room for pieces appended to the set (their ids follow the old ones)."""
        if n_elems > len(self.slot):
            self.slot = np.concatenate([self.slot, np.full(n_elems - len(self.slot), -1, dtype=np.int64)])
            self.shift = np.concatenate([self.shift, np.zeros((n_elems - len(self.shift), 2))])

    def complete(self, compute) -> None:
        """Rows for every element not known yet (see :meth:`lookup`)."""
        missing = self.complete_to + np.flatnonzero(self.slot[self.complete_to:] < 0)
        if len(missing):
            self.lookup(missing, compute)
        elif self.planes is None:
            self.planes = tuple(np.zeros((1, 1)) for _ in range(3))
        self.complete_to = len(self.slot)  # elements are only appended: those before are known from now on

    def lookup(self, elem: np.ndarray, compute):
        """``(planes, rows, shift)`` of elements ``elem``; ``compute(ids)`` gives ``(planes, row, shift)`` of new ones."""
        idx = self.slot[elem]
        missing = idx < 0
        need = unique(elem[missing]) if missing.any() else ()
        if len(need):
            planes, row, shift = compute(need)
            width = max(planes[0].shape[1], self.planes[0].shape[1] if self.planes is not None else 0)
            n_new = len(planes[0])
            if self.planes is None or self.used + n_new > len(self.planes[0]) or width > self.planes[0].shape[1]:
                cap = max(2 * (self.used + n_new), 64)
                # unused columns are zero half-planes, which bound nothing
                grown = [np.zeros((cap, width)) for _ in planes]
                for old, new in zip(self.planes or (), grown):
                    new[:self.used, :old.shape[1]] = old[:self.used]
                self.planes = grown
            for store, new in zip(self.planes, planes):
                store[self.used:self.used + n_new, :new.shape[1]] = new  # rows not yet used are zeros
            self.slot[need] = self.used + row
            self.shift[need] = shift
            self.used += n_new
            idx = self.slot[elem]
        return self.planes, idx, self.shift[elem]


class ObstacleSet:
    """Space-time pieces of moving bodies, with a spatial index over them.

    Each piece is kept as the convex parts of its polygon (edge chains, see
    :mod:`contact`), so that a robot translating along a segment can be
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
        self._planes = Kept(limit=MAX_CACHED_HEADINGS)  # (footprint bytes, heading) -> _PlaneCache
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
        # the first piece kept of each kind stands for its repetitions (same pose, scale and pad)
        base = base[keep]
        if not np.all(np.diff(base) == 1):  # else every piece is its own kind (no laps)
            _, first_of, kind = np.unique(base, return_index=True, return_inverse=True)
            base = first_of[kind.ravel()]
        else:
            base = np.arange(len(base))
        parts = convex_parts(body.verts)
        n, k, v = len(t0), len(parts), parts.shape[1]
        # chains of one piece per shape; the others are its translations (their chains start further on)
        if n and np.ptp(pose[:, 2]) == 0.0 and np.ptp(scale, axis=0).max() == 0.0:  # one shape: it only translates
            rep, shape = np.zeros(1, dtype=np.int64), np.zeros(n, dtype=np.int64)
        else:
            _, rep, shape = np.unique(np.column_stack([pose[:, 2], scale]), axis=0, return_index=True,
                                      return_inverse=True)
            shape = shape.ravel()
        placed = np.stack([place(part, pose[rep], scale[rep]) for part in parts], axis=1).reshape(len(rep) * k, v, 2)
        r_start, r_edges, r_angles = chains(placed)
        row = (shape[:, None] * k + np.arange(k)).ravel()
        start = r_start[row] + np.repeat(pose[:, :2] - pose[rep[shape], :2], k, axis=0)
        edges, angles = r_edges[row], r_angles[row]
        reach = radius * np.max(scale, axis=1) + pad
        owner = np.full(n, len(self.names))
        self._parts.append((t0, t1, pad, owner, pose[:, :2], reach, np.full(n, k), start, edges, angles, base,
                            self._n_shapes + shape))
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
        if self._built is None:
            if self._parts:
                width = max(part[8].shape[1] for part in self._parts)
                cols = [np.concatenate(c) for c in zip(*(part[:8] for part in self._parts))]
                # pad every chain to one width with zero-length edges in front (angle 0 keeps them sorted)
                edges = np.concatenate([p[8] if p[8].shape[1] == width else
                                        np.pad(p[8], ((0, 0), (width - p[8].shape[1], 0), (0, 0))) for p in self._parts])
                angles = np.concatenate([p[9] if p[9].shape[1] == width else
                                         np.pad(p[9], ((0, 0), (width - p[9].shape[1], 0))) for p in self._parts])
                offsets = np.cumsum([0] + [len(p[0]) for p in self._parts[:-1]])
                base = np.concatenate([p[10] + off for p, off in zip(self._parts, offsets)])
            else:
                cols = [np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0, dtype=int), np.zeros((0, 2)),
                        np.zeros(0), np.zeros(0, dtype=int), np.zeros((0, 2))]
                edges, angles = np.zeros((0, 1, 2)), np.zeros((0, 1))
                base = np.zeros(0, dtype=np.int64)
            c, r = cols[4], cols[5]
            # the tree holds one piece of each kind; a repeating body's later laps are found through it
            kinds = np.flatnonzero(base == np.arange(len(base)))
            self._laps = None
            if len(kinds) < len(base):
                order = np.argsort(base, kind="stable")  # by kind, in time order within one
                counts = np.bincount(base, minlength=len(base))[kinds]
                start = np.concatenate([[0], np.cumsum(counts)[:-1]])
                self._laps = (start, counts, order, _lap_periods(cols[0], start, counts, order))
            self._boxes = np.stack([c[kinds, 0] - r[kinds], c[kinds, 1] - r[kinds],
                                    c[kinds, 0] + r[kinds], c[kinds, 1] + r[kinds]])
            self._chunk_cells = None  # the chunks binned on a grid, when a query first needs them
            self._by_cell = None  # the kinds binned on a grid, when a query first needs them
            self._kind_reach = None  # centres and reach of the kinds, for repeating bodies
            first = np.concatenate([[0], np.cumsum(cols[6])[:-1]]).astype(np.int64)
            # each part of each piece: which shape's part it translates (the same key, the same half-planes but their offsets)
            shape = np.concatenate([p[11] for p in self._parts]) if self._parts else np.zeros(0, dtype=np.int64)
            piece, local = ragged(cols[6])
            self._elem_key = shape[piece] * (int(cols[6].max()) if len(piece) else 1) + local
            self._convex = bool(np.all(cols[6] == 1))
            self._chunks = _chunk_boxes(cols[3][kinds], c[kinds], r[kinds])
            self._kinds = kinds
            self._built = (*cols, edges, angles, first)
        return self._built

    def __len__(self) -> int:
        return len(self._arrays()[0])

    def sweeps(self, verts, a, b, heading, grow, t_lo=None, t_hi=None, cache=False):
        """Where footprints translating along segments come near pieces.

        Footprint ``verts`` at heading ``heading[q]`` moves with its origin from
        ``a[q]`` to ``b[q]`` (``a == b`` for one standing still). A row is
        reported for each piece it comes within ``grow[q] + pad[piece]`` of,
        with the range of the segment parameter (0 at ``a``, 1 at ``b``) where
        it does (conservative, see :mod:`contact`); a piece may give several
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
        t0, t1, _pad, _owner, pc, reach = self._arrays()[:6]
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
        # pieces near each segment (in its time window, without repeating bodies) in one compiled pass over a
        # grid of the boxes of the kinds of piece
        if self._by_cell is None:
            kb = self._boxes
            self._by_cell = _ByCell(kb[:2].T, kb[2:].T)
        g = self._by_cell
        c = np.ascontiguousarray
        if self._laps is None:
            win = t_lo is not None
            args = (c(lo), c(hi), c(a), c(b), c(r), c(t_lo, dtype=float) if win else np.zeros(0),
                    c(t_hi, dtype=float) if win else np.zeros(0), win, g.origin, g.cell, g.shape,
                    g.ptr, g.order, g.big, g.lo, g.hi, t0, t1, pc, reach)
            if (cache and self._convex and np.ptp(heading) == 0.0 and len(convex_parts(verts)) == 1
                    and self._n_shapes <= FUSED_SHAPES):
                # one convex footprint at one heading against convex pieces of few shapes (robots that do not
                # turn): candidates and their exact clip in one compiled pass, over half-planes made ahead for
                # every piece (one row per shape)
                plane_cache = self._plane_cache(verts, float(heading[0]))
                plane_cache.complete(self._plane_rows(plane_cache))
                nx, ny, sup = plane_cache.planes
                first, pad = self._arrays()[10], self._arrays()[2]
                return _near_contacts(*args, first, pad, plane_cache.slot, plane_cache.shift, nx, ny, sup,
                                      c(grow, dtype=float), still)
            q, p = _near_pieces(*args)
            row, s_lo, s_hi = self._contacts(verts, a, b, heading, grow, q, p, cache, still)
            return q[row], p[row], s_lo, s_hi
        # Repeating bodies: each kind of piece is tested once (its span is not its laps', so no time window
        # here) and its contacts are handed to its laps (those in the time window, when one is given).
        kinds = self._kinds
        if self._kind_reach is None:
            self._kind_reach = (c(pc[kinds]), c(reach[kinds]))
        none_t = np.zeros(0)
        q, j = _near_pieces(c(lo), c(hi), c(a), c(b), c(r), none_t, none_t, False, g.origin, g.cell, g.shape,
                            g.ptr, g.order, g.big, g.lo, g.hi, none_t, none_t, *self._kind_reach)
        p = kinds[j]
        if t_lo is not None:
            src, piece = self._repeats(j, t_lo[q], t_hi[q])
            keep = (t1[piece] >= t_lo[q[src]]) & (t0[piece] <= t_hi[q[src]])
            src, piece = src[keep], piece[keep]
            # the pairs with a lap in the window, and each lap's index among them (src is sorted)
            new = np.ones(len(src), dtype=bool)
            new[1:] = src[1:] != src[:-1]
            live, x_row = src[new], np.cumsum(new) - 1
            q, p = q[live], p[live]
            row, s_lo, s_hi = self._contacts(verts, a, b, heading, grow, q, p, cache, still)
        else:
            row, s_lo, s_hi = self._contacts(verts, a, b, heading, grow, q, p, cache, still)
            touched = row[np.concatenate([[True], row[1:] != row[:-1]])] if len(row) else row  # row is sorted
            src, piece = self._repeats(j[touched])
            x_row = touched[src]
        # every lap of a row gets every contact of the row (contacts are sorted by row)
        per_row = np.bincount(row, minlength=len(q))
        first = np.cumsum(per_row) - per_row
        out, local = ragged(per_row[x_row])
        ci = first[x_row[out]] + local
        return q[row[ci]], piece[out], s_lo[ci], s_hi[ci]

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
        pad, n_parts, p_start, p_edges, p_ang, first = (self._arrays()[k] for k in (2, 6, 7, 8, 9, 10))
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
            planes, rows, shift = self._cached_halfplanes(verts, float(heads[0]), elem, rpart)
            s_lo, s_hi = clip(*planes, at - shift, u, d, rows)
        else:
            # each (piece part, robot part) sum made and clipped in one compiled pass, not kept
            r_start, r_edges, r_ang = _robot_chains(parts, heads)
            s_lo, s_hi = sum_clip(p_start, p_edges, p_ang, elem, r_start, r_edges, r_ang, rpart, at, u, d,
                                  corners=not gentle(parts))
        hit = s_lo <= s_hi
        return row[hit], s_lo[hit], s_hi[hit]

    def _plane_cache(self, verts, heading: float) -> _PlaneCache:
        """The half-plane cache of footprint ``verts`` at ``heading``, made room in for every piece part."""
        p_start, p_edges = self._arrays()[7:9]
        key = (np.ascontiguousarray(verts, dtype=float).tobytes(), heading)
        cache = self._planes.get(key)
        if cache is not None and cache.width != p_edges.shape[1]:
            cache = None  # a body with more vertices widened every chain: start again
        if cache is None:
            parts = convex_parts(verts)
            rob = _ROBOT_CHAINS.get(key)
            if rob is None:  # the same for every set (a fleet's imprints make a new set per robot)
                rob = _robot_chains(parts, np.array([heading]))
                _ROBOT_CHAINS.put(key, rob)
            cache = _PlaneCache(len(p_start) * len(parts), rob, not gentle(parts), p_edges.shape[1])
            self._planes.put(key, cache)
        cache.grow(len(p_start) * len(cache.robot[0]))  # bodies added since: their parts are not known yet
        return cache

    def _plane_rows(self, cache: _PlaneCache):
        """``ids -> (planes, row, shift)`` for :meth:`_PlaneCache.lookup`: one row per shape's part and robot part.

        The parts of other pieces of the shape are moved by the offset of their chain's start.
        """
        p_start, p_edges, p_ang = self._arrays()[7:10]
        nr = len(cache.robot[0])
        r_start, r_edges, r_ang = cache.robot

        def compute(ids):
            el, rp = ids // nr, ids % nr
            _, first, inv = np.unique(self._elem_key[el] * nr + rp, return_index=True, return_inverse=True)
            inv = inv.ravel()
            e0, r0 = el[first], rp[first]
            planes = halfplanes(p_start[e0], p_edges[e0], p_ang[e0], r_start[r0], r_edges[r0], r_ang[r0],
                                corners=cache.corners, compact=True)
            return planes, inv, p_start[el] - p_start[e0[inv]]

        return compute

    def _cached_halfplanes(self, verts, heading: float, elem, rpart):
        """C-obstacle half-planes of piece parts against robot parts at one heading, kept for reuse.

        Returns the cache's ``(nx, ny, support)`` arrays, the row of each
        element in them and the shift of each element from its row (see
        :class:`_PlaneCache`).
        """
        cache = self._plane_cache(verts, heading)
        return cache.lookup(elem * len(cache.robot[0]) + rpart, self._plane_rows(cache))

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


FUSED_SHAPES = 4096  # shapes (heading and scale) of a set's pieces up to which half-planes are made for all ahead
NEAR_EDGES = 2.0  # m: computing an edge's departures, those of the edges this near it come along (see departures)
BULK_NEAR = 4_000_000  # edge x chunk pairs up to which a search's edges are all checked for moving bodies at once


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


_ROBOT_CHAINS = Kept(limit=4 * MAX_CACHED_HEADINGS)  # (footprint bytes, heading) -> chains of its reflected parts


def _robot_chains(parts: np.ndarray, heads: np.ndarray):
    """Chains of the reflected robot parts at each heading; row ``h * len(parts) + i`` is part i at heads[h]."""
    poses = np.column_stack([np.zeros((len(heads), 2)), heads])
    rob = np.stack([place(part, poses) for part in parts], axis=1)
    return chains(-rob.reshape(len(heads) * len(parts), -1, 2))


def merge_intervals(group: np.ndarray, lo: np.ndarray, hi: np.ndarray, n_groups: int):
    """Union of closed intervals per group, as CSR.

    Parameters
    ----------
    group, lo, hi : numpy.ndarray
        Group index and bounds of each interval.
    n_groups : int
        Number of groups.

    Returns
    -------
    ptr, lo, hi : numpy.ndarray
        Group g's merged, sorted, disjoint intervals are ``lo[ptr[g]:ptr[g+1]]``, ``hi[...]``.
    """
    if len(lo) == 0:
        return np.zeros(n_groups + 1, dtype=np.int64), np.zeros(0), np.zeros(0)
    group = np.asarray(group)
    if group.min() < 0 or group.max() >= n_groups:
        raise ValueError(f"merge_intervals: groups must lie in [0, {n_groups})")
    return _merge_runs(np.ascontiguousarray(group, dtype=np.int64), np.ascontiguousarray(lo, dtype=float),
                       np.ascontiguousarray(hi, dtype=float), int(n_groups))


@njit(cache=True)
def _merge_runs(group, lo, hi, n_groups):
    """:func:`merge_intervals` compiled: intervals bucketed by group, each group's sorted by ``lo`` and swept once.

    An interval starts a new run when its ``lo`` lies above the run's highest
    ``hi`` so far by more than rounding (closed intervals: touching ones
    merge, and so do ones a few ulps apart, which leaves no safe instant of
    no width between them). NaN bounds only ever merge: a NaN ``lo`` sorts
    last and joins the group's last run, a NaN ``hi`` makes its run's end NaN.
    """
    ptr = np.zeros(n_groups + 1, dtype=np.int64)
    for g in group:
        ptr[g + 1] += 1
    for g in range(n_groups):
        ptr[g + 1] += ptr[g]
    fill = ptr[:-1].copy()
    bucket = np.empty(len(group), dtype=np.int64)
    for i in range(len(group)):
        bucket[fill[group[i]]] = i
        fill[group[i]] += 1
    m_lo, m_hi = np.empty(len(lo)), np.empty(len(lo))
    counts = np.zeros(n_groups, dtype=np.int64)
    n = 0
    for g in range(n_groups):
        a, b = ptr[g], ptr[g + 1]
        if a == b:
            continue
        idx = bucket[a:b]
        if b - a > 1:
            idx = idx[np.argsort(lo[idx], kind="mergesort")]
        cur_lo, cur_hi = lo[idx[0]], hi[idx[0]]
        for k in range(1, b - a):
            i = idx[k]
            gap = lo[i] - cur_hi
            if gap > 0.0 and (gap > 1e-12 * (1.0 + abs(cur_hi)) or not np.isfinite(cur_hi)):
                m_lo[n], m_hi[n] = cur_lo, cur_hi
                n += 1
                counts[g] += 1
                cur_lo, cur_hi = lo[i], hi[i]
            elif np.isnan(hi[i]) or hi[i] > cur_hi:
                cur_hi = hi[i]
        m_lo[n], m_hi[n] = cur_lo, cur_hi
        n += 1
        counts[g] += 1
    out = np.zeros(n_groups + 1, dtype=np.int64)
    for g in range(n_groups):
        out[g + 1] = out[g] + counts[g]
    return out, m_lo[:n], m_hi[:n]


@dataclass(frozen=True)
class NodeIntervals:
    """Safe intervals of every node, CSR: node i has ``lo[ptr[i]:ptr[i+1]]`` to ``hi[...]``."""

    ptr: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    def of(self, node: int):
        a, b = self.ptr[node], self.ptr[node + 1]
        return list(zip(self.lo[a:b].tolist(), self.hi[a:b].tolist()))


def node_intervals(obstacles: ObstacleSet, verts: np.ndarray, poses: np.ndarray, margin: float) -> NodeIntervals:
    """Safe intervals of a footprint standing at each of ``poses``.

    A pose nothing ever approaches has the single interval ``[0, inf)``; a
    pose unsafe at time 0 has no interval starting at 0.
    """
    n = len(poses)
    return safe_complement(*merge_intervals(*standing_contacts(obstacles, verts, poses, margin), n), n)


def standing_contacts(obstacles: ObstacleSet, verts: np.ndarray, poses: np.ndarray, margin: float):
    """``(pose index, t0, t1)`` of every piece that comes within ``margin`` of the footprint standing at a pose."""
    poses = np.asarray(poses, dtype=float)
    same = len(poses) > 0 and np.ptp(poses[:, 2]) == 0.0
    xy = poses[:, :2]
    q, p, _, _ = obstacles.sweeps(verts, xy, xy, poses[:, 2], margin, cache=same)
    return (q, *obstacles.spans(p))


def safe_complement(uptr: np.ndarray, ulo: np.ndarray, uhi: np.ndarray, n: int) -> NodeIntervals:
    """Safe intervals of ``n`` nodes from their merged unsafe intervals (CSR, as :func:`merge_intervals` gives them)."""
    counts = np.diff(uptr)
    # complement: gaps before, between and after the unsafe runs
    gap_lo_parts, gap_hi_parts, owner_parts = [], [], []
    idx = np.arange(n)
    first = uptr[:-1]
    has = counts > 0
    # before the first unsafe run (or everything, when none)
    lead_hi = np.where(has, ulo[np.minimum(first, max(len(ulo) - 1, 0))] if len(ulo) else INF, INF)
    lead_ok = ~has | (lead_hi > 0.0)
    gap_lo_parts.append(np.zeros(n)[lead_ok])
    gap_hi_parts.append(lead_hi[lead_ok])
    owner_parts.append(idx[lead_ok])
    if len(ulo):
        owner_u = np.repeat(idx, counts)
        last = np.zeros(len(ulo), dtype=bool)
        last[uptr[1:][has] - 1] = True
        nxt = np.concatenate([ulo[1:], [INF]])
        g_lo = uhi
        g_hi = np.where(last, INF, nxt)
        ok = np.isfinite(g_lo)
        gap_lo_parts.append(g_lo[ok])
        gap_hi_parts.append(g_hi[ok])
        owner_parts.append(owner_u[ok])
    owner = np.concatenate(owner_parts)
    glo = np.concatenate(gap_lo_parts)
    ghi = np.concatenate(gap_hi_parts)
    order = np.lexsort((glo, owner))
    owner, glo, ghi = owner[order], glo[order], ghi[order]
    ptr = np.concatenate([[0], np.cumsum(np.bincount(owner, minlength=n))])
    return NodeIntervals(ptr, glo, ghi)


class LazyNodeIntervals:
    """Safe intervals of a footprint at some of ``poses``, computed when asked for (a batch at a time).

    :meth:`csr` gives them as flat arrays, calling it gives ``(lo list, hi
    list)`` per node, as :func:`node_intervals` would; a node is computed
    once. With ``imprints`` (of the same footprint, on a roadmap whose nodes
    are the first poses), those nodes are read from it instead. With
    ``node_boxes`` (a :class:`SegmentBoxes` of the first poses, each a point
    grown by the footprint's circumradius plus ``margin``), poses no moving
    body comes near get ``[0, inf)`` without a contact test.
    """

    def __init__(self, obstacles: ObstacleSet, verts: np.ndarray, poses: np.ndarray, margin: float,
                 imprints: "Imprints | None" = None, node_boxes: "SegmentBoxes | None" = None):
        self.obstacles, self.verts, self.poses, self.margin = obstacles, verts, np.asarray(poses, float), margin
        self.imprints = imprints
        self.node_boxes = node_boxes
        self._near = None  # with node_boxes: which of its poses a moving body comes near
        self._known = IntervalStore(len(self.poses))  # kept for later searches
        self._have = np.zeros(len(self.poses), dtype=bool)

    def csr(self, nodes) -> tuple:
        """``(counts, lo, hi)``: the safe intervals of each of ``nodes``, node after node."""
        nodes = np.asarray(nodes, dtype=np.int64)
        new = unique(nodes[~self._have[nodes]])
        if len(new) and self.imprints is not None:
            mapped = new[new < len(self.imprints.nodes)]
            if len(mapped):
                self._keep(mapped, self.imprints.node_safe(mapped))
            new = new[new >= len(self.imprints.nodes)]
        if len(new) and self.node_boxes is not None:
            if self._near is None:
                self._near = np.zeros(self.node_boxes.n, dtype=bool)
                self._near[self.node_boxes.near(self.obstacles)] = True
            clear = new[new < self.node_boxes.n]
            clear = clear[~self._near[clear]]
            if len(clear):
                self._keep(clear, NodeIntervals(np.arange(len(clear) + 1), np.zeros(len(clear)), np.full(len(clear), INF)))
                new = new[self._have[new] == 0]
        if len(new):
            self._keep(new, node_intervals(self.obstacles, self.verts, self.poses[new], self.margin))
        _, lo, hi = self._known.gather(nodes)
        return self._known.count[nodes], lo, hi

    def _keep(self, nodes, ivs: "NodeIntervals") -> None:
        self._known.put(nodes, ivs.ptr, ivs.lo, ivs.hi)
        self._have[nodes] = True

    def __call__(self, nodes) -> list:
        counts, lo, hi = self.csr(nodes)
        return _split(np.concatenate([[0], np.cumsum(counts)]), lo.tolist(), hi.tolist())


@dataclass(frozen=True)
class Imprint:
    """What some bodies make unsafe on a roadmap (:meth:`Imprints.project`), as :meth:`IntervalStore.merge` takes it.

    ``edge`` is ``(keys, group, lo, hi)`` of the forbidden departures of
    traversals ``2 * edge + forward`` (interval ``i`` belongs to
    ``keys[group[i]]``), ``node`` the same of the nodes' unsafe times.
    """

    edge: tuple
    node: tuple

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for part in (self.edge, self.node) for a in part)


class Imprints:
    """What moving bodies make unsafe on one roadmap, per edge traversal and node, kept as bodies are added.

    For a fleet, where each planned robot becomes a body for all later ones:
    every body is projected once, over its whole time span, onto all the
    roadmap's edges and nodes it comes near (in one vectorized pass), instead
    of each later search asking for the edges it reaches. The sets are the
    same ones :class:`EdgeSafety` and :func:`node_intervals` compute against
    all the bodies together: exact for every departure time.

    Parameters
    ----------
    horizon, step : float
        As for :class:`ObstacleSet`.
    verts : numpy.ndarray
        Robot footprint.
    nodes, edges, durations : numpy.ndarray
        The roadmap's node poses, undirected edges and travel times (of one speed and turn rate).
    margin : float
        Clearance kept.
    boxes : dict, optional
        Where the :class:`SegmentBoxes` of the roadmap's edges and nodes are
        kept as they are first needed; imprints of one roadmap, footprint and
        margin may share one (they are the same).
    """

    def __init__(self, horizon: float, step: float, verts, nodes, edges, durations, margin: float,
                 boxes: dict | None = None):
        self.horizon, self.step, self.margin = float(horizon), float(step), float(margin)
        self.verts, self.nodes, self.edges, self.durations = verts, nodes, edges, durations
        self.radius = circumradius(verts)
        self.edge_store = IntervalStore(2 * len(edges))  # unsafe departures of traversal 2 * edge + forward
        self._node = IntervalStore(len(nodes))  # unsafe times of each node
        self._boxes: dict[str, SegmentBoxes] = {} if boxes is None else boxes  # edges and nodes, grown by the reach
        self._key_maps = None

    @property
    def nbytes(self) -> int:
        """Memory its stores take."""
        return self.edge_store.nbytes + self._node.nbytes

    def copy(self) -> "Imprints":
        """Another store with the same contents (for a new planning order)."""
        other = Imprints(self.horizon, self.step, self.verts, self.nodes, self.edges, self.durations, self.margin,
                         self._boxes)
        other.edge_store, other._node = self.edge_store.copy(), self._node.copy()
        return other

    def _near(self, kind: str, mine: ObstacleSet) -> np.ndarray:
        """Roadmap edges (``kind`` "edge") or nodes ("node") that a chunk of ``mine`` comes near (see :class:`SegmentBoxes`)."""
        boxes = self._boxes.get(kind)
        if boxes is None:
            a = self.nodes[self.edges[:, 0], :2] if kind == "edge" else self.nodes[:, :2]
            b = self.nodes[self.edges[:, 1], :2] if kind == "edge" else a
            boxes = self._boxes[kind] = SegmentBoxes(a, b, self.radius + self.margin)
        return boxes.near(mine)

    def add(self, bodies) -> None:
        """Project bodies (a list, or an :class:`ObstacleSet` holding them) onto every edge and node they come near."""
        self.merge_in(self.project(bodies))

    def project(self, bodies) -> "Imprint":
        """What bodies (a list, or an :class:`ObstacleSet` holding them) make unsafe here, without keeping it."""
        if isinstance(bodies, ObstacleSet):
            mine = bodies
        else:
            mine = ObstacleSet(self.horizon, self.step)
            for body in bodies:
                mine.add(body)
        edge = node = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0))
        if len(self.edges) == 0 or len(mine) == 0:
            return Imprint(edge, node)
        near = self._near("edge", mine)
        if len(near):
            es = EdgeSafety(mine, self.verts, self.nodes, self.edges, self.durations, self.margin, self.step)
            ptr, lo, hi = es.both_ways(near)
            edge = (np.concatenate([2 * near + 1, 2 * near]), ragged(np.diff(ptr))[0], lo, hi)
        near = self._near("node", mine)
        if len(near):
            q, t0, t1 = standing_contacts(mine, self.verts, self.nodes[near], self.margin)
            ptr, lo, hi = merge_intervals(q, t0, t1, len(near))  # merged: a kept imprint takes less room
            node = (near, ragged(np.diff(ptr))[0], lo, hi)
        return Imprint(edge, node)

    def merge_in(self, imprint: Imprint) -> None:
        """Union a :meth:`project` result (of this roadmap, footprint and margin) into the stores."""
        self.edge_store.merge(*imprint.edge)
        self._node.merge(*imprint.node)

    def key_map(self, ids: np.ndarray, flip: np.ndarray, n_keys: int) -> np.ndarray:
        """Traversal key ``2 * edge + forward`` of a query graph -> its roadmap edge's key here (-1: none); a fresh copy.

        ``ids``/``flip`` as :func:`planner.roadmap_edge_ids` gives them; the
        map is kept for the last ``ids`` array seen (robots of a lattice share one).
        """
        hit = self._key_maps
        if hit is None or hit[0] is not ids or hit[1] is not flip or len(hit[2]) != n_keys:
            key_map = np.full(n_keys, -1, dtype=np.int64)
            on = np.flatnonzero(ids >= 0)
            key_map[2 * on + 1], key_map[2 * on] = self.traversal_keys(ids[on], flip[on])
            hit = self._key_maps = (ids, flip, key_map)
        return hit[2].copy()

    @staticmethod
    def traversal_keys(ids: np.ndarray, flip: np.ndarray) -> tuple:
        """Keys here of the forward and the backward traversals of query edges on roadmap edges ``ids``
        (``flip``: listed the other way round there)."""
        f = np.asarray(flip).astype(np.int64)
        return 2 * ids + 1 - f, 2 * ids + f  # forward here is forward there unless flipped

    def edge(self, edge: int, forward: bool):
        """Forbidden departure times ``(lo, hi)`` of one traversal of a roadmap edge."""
        return self.edge_store.get(2 * edge + int(forward))

    def node_safe(self, nodes) -> NodeIntervals:
        """Safe intervals of roadmap nodes, CSR."""
        nodes = np.asarray(nodes, dtype=np.int64)
        _, lo, hi = self._node.gather(nodes)
        # the store's runs are sorted and disjoint already: they are the merged unsafe intervals
        ptr = np.concatenate([[0], np.cumsum(self._node.count[nodes])])
        return safe_complement(ptr, lo, hi, len(nodes))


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


def _split(ptr, lo, hi) -> list:
    """Per group ``(lo, hi)`` slices of CSR intervals (views of arrays, or lists of lists)."""
    p = ptr.tolist()
    return [(lo[a:b], hi[a:b]) for a, b in zip(p[:-1], p[1:])]


class IntervalStore:
    """Sorted, disjoint closed intervals per integer key, in flat arrays.

    Key ``k`` holds ``lo[start[k]:start[k] + count[k]]`` to ``hi[...]``
    (nothing while ``count[k]`` is 0). Merging writes a key's new run after
    the used part of the arrays, so runs handed out before stay valid until
    the arrays are compacted (when full).
    """

    def __init__(self, n_keys: int):
        self.start = np.zeros(n_keys, dtype=np.int64)
        self.count = np.zeros(n_keys, dtype=np.int64)
        self.lo, self.hi = np.zeros(256), np.zeros(256)
        self.used = 0

    def copy(self) -> "IntervalStore":
        """An independent store with the same runs."""
        other = IntervalStore(0)
        other.start, other.count = self.start.copy(), self.count.copy()
        other.lo, other.hi = self.lo[:self.used].copy(), self.hi[:self.used].copy()  # the next put makes room
        other.used = self.used
        return other

    @property
    def nbytes(self) -> int:
        return self.start.nbytes + self.count.nbytes + self.lo.nbytes + self.hi.nbytes

    def get(self, key: int):
        """``(lo, hi)`` of one key (views)."""
        a = self.start[key]
        return self.lo[a:a + self.count[key]], self.hi[a:a + self.count[key]]

    def gather(self, keys: np.ndarray):
        """``(index into keys, lo, hi)`` of every interval of the keys, key by key."""
        owner, local = ragged(self.count[keys])
        at = self.start[keys][owner] + local
        return owner, self.lo[at], self.hi[at]

    def merge(self, keys: np.ndarray, group: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        """Union intervals ``[lo[i], hi[i]]`` into key ``keys[group[i]]`` (``keys`` distinct)."""
        if len(lo) == 0:
            return
        o_group, o_lo, o_hi = self.gather(keys)
        self.put(keys, *merge_intervals(np.concatenate([group, o_group]), np.concatenate([lo, o_lo]),
                                        np.concatenate([hi, o_hi]), len(keys)))

    def put(self, keys: np.ndarray, ptr: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        """Set the runs of ``keys`` (distinct) to CSR intervals (sorted and disjoint per key)."""
        if self.used + len(lo) > len(self.lo):
            self._compact(len(lo))
        self.lo[self.used:self.used + len(lo)] = lo
        self.hi[self.used:self.used + len(lo)] = hi
        self.start[keys] = self.used + ptr[:-1]
        self.count[keys] = np.diff(ptr)
        self.used += len(lo)

    def _compact(self, more: int) -> None:
        """Copy the live runs to fresh arrays with room for ``more`` intervals after them."""
        live = np.flatnonzero(self.count)
        owner, lo, hi = self.gather(live)
        cap = max(2 * (len(lo) + more), 256)
        self.lo, self.hi = np.zeros(cap), np.zeros(cap)
        self.lo[:len(lo)], self.hi[:len(lo)] = lo, hi
        self.start[live] = np.cumsum(self.count[live]) - self.count[live]
        self.used = len(lo)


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
    """

    def __init__(self, obstacles: ObstacleSet, verts, nodes, edges, durations, margin: float, step: float,
                 imprints: Imprints | None = None, imprint_ids=None, imprint_flip=None,
                 edge_boxes: SegmentBoxes | None = None, whole: bool | None = None):
        self.obstacles = obstacles
        self.edge_boxes = edge_boxes
        self.imprints = imprints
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
        self.fixed = len(nodes) > 0 and np.ptp(nodes[:, 2]) == 0.0  # one heading: obstacles in C-space are reused
        self._empty = (np.zeros(0), np.zeros(0))
        # One heading, every departure, and the edges near those asked for computed along in one pass: the
        # answers are kept per traversal key ``2 * edge + forward`` in arrays, both ways of an edge at once.
        self.batched = self.whole and self.fixed and edge_boxes is not None
        self._store = IntervalStore(2 * len(edges)) if self.batched else None
        self._done = np.zeros(len(edges), dtype=bool) if self.batched else None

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
            key_map = self.imprints.key_map(self.imprint_id_array, self.imprint_flip_array, n_keys)
            store = self.imprints.edge_store
            start, count, lo, hi = store.start, store.count, store.lo, store.hi
            ask = np.flatnonzero(self.imprint_id_array < 0)
        else:
            key_map = np.full(n_keys, -1, dtype=np.int64)
            start, count, lo, hi = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0)
            ask = np.arange(m)
        unknown = ask[self.near[ask] < 0]
        if len(unknown) and (self.edge_boxes is not None or len(unknown) * self.obstacles.n_chunks() <= BULK_NEAR):
            self._learn_near(unknown)
        clear = ask[self.near[ask] == 0]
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
        if self.batched:
            keys = 2 * np.asarray(edges, dtype=np.int64) + np.asarray(forwards, dtype=bool)
            got, ptr, lo, hi, _, _ = self.departures(keys, t_los, t_his)
            at = np.searchsorted(got, keys).tolist()
            p = ptr.tolist()
            if windows:
                return [(lo[p[k]:p[k + 1]], hi[p[k]:p[k + 1]], -INF, INF) for k in at]
            return [(lo[p[k]:p[k + 1]], hi[p[k]:p[k + 1]]) for k in at]
        out = [self._empty] * len(edges)
        known = [(-INF, INF)] * len(edges)  # what no moving body comes near, and imprints, hold for all times
        todo = self._missing(edges, forwards, t_los, t_his, out, known)
        if todo:
            # a traversal asked twice in one batch is computed once, over both windows
            merged: dict = {}
            for k, e, fwd, lo, hi in todo:
                m = merged.get((e, fwd))
                merged[(e, fwd)] = (min(lo, m[0]), max(hi, m[1]), m[2] + [k]) if m else (lo, hi, [k])
            keys = list(merged)
            es = np.array([e for e, _ in keys])
            fw = np.array([f for _, f in keys])
            los = np.array([merged[k][0] for k in keys])
            his = np.array([merged[k][1] for k in keys])
            for key, res in zip(keys, self._compute(es, fw, los, his)):
                lo, hi, ks = merged[key]
                self._cache[(int(key[0]), bool(key[1]))] = (lo, hi, res)
                for k in ks:
                    out[k] = res
                    known[k] = (lo, hi)
        if windows:
            return [(lo, hi, *w) for (lo, hi), w in zip(out, known)]
        return out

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
        if not self.batched:
            raise ValueError("departures: only in batched mode (one heading, every departure, edge boxes)")
        keys = np.asarray(keys, dtype=np.int64)
        edges, done, store = keys // 2, self._done, self._store
        unknown = edges[self.near[edges] < 0]
        if len(unknown):
            self._learn_near(unique(unknown))
        if self.imprints is not None:
            # imprinted edges are read from the imprints, both ways, once (nothing is imprinted during a plan)
            on = edges[(self.imprint_id_array[edges] >= 0) & ~done[edges]]
            if len(on):
                on = unique(on)
                own = np.concatenate([2 * on + 1, 2 * on])
                theirs = np.concatenate(Imprints.traversal_keys(self.imprint_id_array[on], self.imprint_flip_array[on]))
                _, lo, hi = self.imprints.edge_store.gather(theirs)
                store.put(own, np.concatenate([[0], np.cumsum(self.imprints.edge_store.count[theirs])]), lo, hi)
                done[on] = True
        need = edges[(self.near[edges] == 1) & ~done[edges]]
        if len(need):
            need = unique(need)
            ij = self.edges[need]
            a, b = self.nodes[ij[:, 0], :2], self.nodes[ij[:, 1], :2]
            around = self.edge_boxes.meeting(np.minimum(a, b) - NEAR_EDGES, np.maximum(a, b) + NEAR_EDGES)
            around = around[(self.near[around] == 1) & ~done[around]]
            if self.imprints is not None:
                around = around[self.imprint_id_array[around] < 0]
            batch = union(need, around)
            ptr, lo, hi = self.both_ways(batch)
            store.put(np.concatenate([2 * batch + 1, 2 * batch]), ptr, lo, hi)  # forward first, as both_ways gives them
            done[batch] = True
            keys = np.concatenate([keys, 2 * batch, 2 * batch + 1])
        keys = unique(keys)
        _, lo, hi = store.gather(keys)
        n = len(keys)
        return keys, np.concatenate([[0], np.cumsum(store.count[keys])]), lo, hi, np.full(n, -INF), np.full(n, INF)

    def _compute(self, edges, forwards, t_lo, t_hi, csr: bool = False):
        """Unsafe departures of traversals ``edges[k]`` (direction ``forwards[k]``) in windows ``[t_lo, t_hi]``.

        A list of ``(lo, hi)``, or with ``csr`` the ``(ptr, lo, hi)`` of :func:`merge_intervals`.
        """
        self.computed += len(edges)
        tau = self.durations[edges]
        if self.fixed:
            q, t0, t1, f_lo, f_hi = self._translations(edges, t_lo, t_hi + tau)
            out = _departures(q, t0, t1, f_lo, f_hi, tau[q], ~np.asarray(forwards, dtype=bool)[q], len(edges))
            return out if csr else _split(*out)
        ij = self.edges[edges]
        ij = np.where(forwards[:, None], ij, ij[:, ::-1])
        a, b = self.nodes[ij[:, 0]], self.nodes[ij[:, 1]]
        turn = angle_delta(a[:, 2], b[:, 2])
        # Translation is clipped exactly; a turn is cut into sub-motions, each at its mid heading and grown
        # by the farthest a point moves turning half of it.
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
        out = merge_intervals(owner[q], t0 - s_out, t1 - s_in, len(edges))
        return out if csr else _split(*out)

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
        # every contact read forward (traversals 0..n-1), then backward (n..2n-1)
        t0, t1, f_lo, f_hi, tq = (np.tile(x, 2) for x in (t0, t1, f_lo, f_hi, tau[q]))
        return _departures(np.concatenate([q, q + n]), t0, t1, f_lo, f_hi, tq, np.repeat([False, True], len(q)), 2 * n)
