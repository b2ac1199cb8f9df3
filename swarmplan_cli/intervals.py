"""Moving bodies projected onto a roadmap: safe intervals of nodes and safe departures on edges.

Each moving body (an obstacle, or a robot planned earlier) is cut into
space-time *pieces*: a time span ``[t0, t1]``, the body placed at the span's
midpoint, and a pad that bounds how far any of its points moves within the
span (see :meth:`motion.Motion.pieces`). Everything the body covers during the
span lies within ``pad`` of that polygon, so a test against the grown polygon
holds at every instant of the span, not only at samples.

* A node is unsafe during a piece's span when the robot's footprint there is
  within ``margin + pad`` of the piece.
* An edge traversal is cut into sub-motions; sub-motion ``j`` occupies the
  robot footprint at its mid pose grown by half its own sweep bound, during
  ``[t + s_j, t + s_{j+1}]`` for departure time ``t``. Each conflicting
  (sub-motion, piece) pair forbids the departures
  ``[t0 - s_{j+1}, t1 - s_j]``; their union is the edge's unsafe set.

Closed unsafe sets are used throughout; their end points are safe, because the
neighbouring piece, which covers the same instant, was found clear.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from .collision import angle_delta, interpolate_motions
from .geometry import boxes_apart, circumradius, extent, oriented_boxes, place, polygons

__all__ = ["Body", "ObstacleSet", "merge_intervals", "NodeIntervals", "node_intervals", "EdgeSafety"]

INF = float("inf")


@dataclass(frozen=True)
class Body:
    """A moving body: footprint ``verts`` following ``motion`` during ``[t_from, t_to]``."""

    name: str
    verts: np.ndarray
    motion: object
    t_from: float = 0.0
    t_to: float = INF


class ObstacleSet:
    """Space-time pieces of moving bodies, with a spatial index over them.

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

    def add(self, body: Body) -> None:
        """Add one body (its pieces are computed now)."""
        radius = circumradius(body.verts)
        t0, t1, pose, scale, pad = body.motion.pieces(self.horizon, self.step, radius)
        lo, hi = max(body.t_from, 0.0), min(body.t_to, self.horizon)
        keep = (t1 >= lo) & (t0 <= hi)
        t0, t1 = np.maximum(t0[keep], lo), np.minimum(t1[keep], hi)
        t1 = np.where(t1 >= self.horizon, INF, t1)
        geoms = polygons(place(body.verts, pose[keep], scale[keep]))
        ext = extent(body.verts)
        reach = radius * np.max(scale[keep], axis=1) + pad[keep]
        inner = ext.inner * np.min(scale[keep], axis=1)
        boxes = oriented_boxes(ext, pose[keep], scale[keep]) + np.column_stack([np.zeros((keep.sum(), 3)), pad[keep], pad[keep]])
        owner = np.full(len(t0), len(self.names))
        self._parts.append((t0, t1, geoms, pad[keep], owner, pose[keep, :2], reach, inner, boxes))
        self.names.append(body.name)
        self._built = None

    def copy(self) -> "ObstacleSet":
        """A new set with the same bodies (pieces are shared, not recomputed)."""
        other = ObstacleSet(self.horizon, self.step)
        other._parts = list(self._parts)
        other.names = list(self.names)
        return other

    def _arrays(self):
        if self._built is None:
            if self._parts:
                cols = [np.concatenate(c) for c in zip(*self._parts)]
            else:
                cols = [np.zeros(0), np.zeros(0), np.zeros(0, dtype=object), np.zeros(0),
                        np.zeros(0, dtype=int), np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros((0, 5))]
            # boxes around each piece's reach (centre +- circumradius + pad) for the broad phase
            c, r = cols[5], cols[6]
            boxes = shapely.box(c[:, 0] - r, c[:, 1] - r, c[:, 0] + r, c[:, 1] + r)
            self._built = (*cols, shapely.STRtree(boxes))
        return self._built

    def __len__(self) -> int:
        return len(self._arrays()[0])

    def conflicts(self, geoms, poses, ext, grow, t_lo=None, t_hi=None):
        """Pairs (query, piece) where ``geoms[q]`` is within ``grow[q] + pad[piece]`` of the piece.

        Returns ``(q, t0, t1)``: query index and the piece's time span, one row
        per conflict; see :meth:`pairs` for the parameters.
        """
        q, p = self.pairs(geoms, poses, ext, grow, t_lo, t_hi)
        t0, t1 = self._arrays()[:2]
        return q, t0[p], t1[p]

    def owners(self, geoms, poses, ext, grow=0.0) -> set:
        """Names of the bodies that come within ``grow`` of any of ``geoms`` at some time."""
        _, p = self.pairs(geoms, poses, ext, grow)
        owner = self._arrays()[4]
        return {self.names[k] for k in np.unique(owner[p])}

    def pairs(self, geoms, poses, ext, grow, t_lo=None, t_hi=None):
        """Indices (query, piece) where ``geoms[q]`` is within ``grow[q] + pad[piece]`` of the piece.

        Parameters
        ----------
        geoms : numpy.ndarray of shapely.Polygon
            Query footprints.
        poses : numpy.ndarray
            ``(Q, 3)`` poses the queries are placed at.
        ext : geometry.Extent
            Bounds of the query footprint about its body origin.
        grow : float or numpy.ndarray
            Clearance asked of each query.
        t_lo, t_hi : numpy.ndarray, optional
            Only pieces whose span meets ``[t_lo[q], t_hi[q]]`` are considered.

        Returns
        -------
        q, p : numpy.ndarray
            Query and piece index, one row per conflict.

        Notes
        -----
        Phases: boxes from the spatial index, the time window, a circle test in
        numpy (far pairs out, pairs whose inscribed discs meet in for sure), a
        separating-axis test of oriented boxes, and the exact polygon distance
        for the pairs left in between.
        """
        t0, t1, pg, pad, _owner, pc, reach, p_in, p_box, tree = self._arrays()
        centers, radius, inner = poses[:, :2], ext.radius, ext.inner
        grow = np.broadcast_to(np.asarray(grow, dtype=float), (len(geoms),))
        if len(t0) == 0 or len(geoms) == 0:
            return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
        r = radius + grow
        qb = shapely.box(centers[:, 0] - r, centers[:, 1] - r, centers[:, 0] + r, centers[:, 1] + r)
        q, p = tree.query(qb)
        if len(q) and t_lo is not None:
            keep = (t1[p] >= t_lo[q]) & (t0[p] <= t_hi[q])
            q, p = q[keep], p[keep]
        if len(q):
            cd = np.hypot(*(centers[q] - pc[p]).T)
            keep = cd <= r[q] + reach[p]
            q, p, cd = q[keep], p[keep], cd[keep]
            sure = cd <= inner + p_in[p] + grow[q] + pad[p]
            unsure = np.flatnonzero(~sure)
            if len(unsure):
                q_box = oriented_boxes(ext, poses[q[unsure]], grow=grow[q[unsure]])
                far = boxes_apart(q_box, p_box[p[unsure]])
                keep = np.ones(len(q), dtype=bool)
                keep[unsure[far]] = False
                q, p, sure = q[keep], p[keep], sure[keep]
                unsure = np.flatnonzero(~sure)
            if len(unsure):
                hit = shapely.distance(geoms[q[unsure]], pg[p[unsure]]) <= grow[q[unsure]] + pad[p[unsure]]
                sure[unsure[hit]] = True
            q, p = q[sure], p[sure]
        return q, p

    def near_segments(self, a: np.ndarray, b: np.ndarray, grow: float) -> np.ndarray:
        """Which segments ``a[i] -> b[i]`` pass within ``grow`` of any piece's reach (broad phase)."""
        t0, t1, pg, pad, _owner, pc, reach, _in, _box, tree = self._arrays()
        out = np.zeros(len(a), dtype=bool)
        if len(t0) == 0 or len(a) == 0:
            return out
        lo, hi = np.minimum(a, b) - grow, np.maximum(a, b) + grow
        q, p = tree.query(shapely.box(lo[:, 0], lo[:, 1], hi[:, 0], hi[:, 1]))
        if len(q):
            # distance from each piece centre to the segment
            d = b[q] - a[q]
            w = pc[p] - a[q]
            s = np.clip(np.sum(w * d, axis=1) / np.maximum(np.sum(d * d, axis=1), 1e-300), 0.0, 1.0)
            gap = np.hypot(*(w - s[:, None] * d).T)
            out[q[gap <= grow + reach[p]]] = True
        return out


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
    order = np.lexsort((lo, group))
    g, lo, hi = group[order], lo[order], hi[order]
    # one running maximum over all groups, each group offset above the previous one;
    # offsets only steer the merge decision, the merged bounds are taken exactly
    both = np.concatenate([lo, hi])
    finite = np.abs(both[np.isfinite(both)])
    top = (float(finite.max()) if len(finite) else 0.0) + 1.0
    span = 8.0 * top
    off = g * span
    run = np.maximum.accumulate(np.clip(hi, -2.0 * top, 2.0 * top) + off)
    new = np.ones(len(lo), dtype=bool)
    new[1:] = (g[1:] != g[:-1]) | (np.clip(lo[1:], -2.0 * top, 2.0 * top) + off[1:] > run[:-1])
    starts = np.flatnonzero(new)
    m_lo = lo[starts]
    m_hi = np.maximum.reduceat(hi, starts)
    counts = np.bincount(g[starts], minlength=n_groups)
    ptr = np.concatenate([[0], np.cumsum(counts)])
    return ptr, m_lo, m_hi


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
    geoms = polygons(place(verts, poses))
    q, t0, t1 = obstacles.conflicts(geoms, poses, extent(verts), margin)
    uptr, ulo, uhi = merge_intervals(q, t0, t1, n)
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
    """

    def __init__(self, obstacles: ObstacleSet, verts, nodes, edges, durations, margin: float, step: float):
        self.obstacles = obstacles
        self.verts = verts
        self.nodes = nodes
        self.edges = edges
        self.durations = durations
        self.margin = float(margin)
        self.step = float(step)
        self.radius = circumradius(verts)
        self.ext = extent(verts)
        self._cache: dict[tuple[int, bool], tuple] = {}
        self.computed = 0
        a, b = nodes[edges[:, 0], :2], nodes[edges[:, 1], :2]
        self.near = obstacles.near_segments(a, b, self.radius + self.margin)
        self._empty = (np.zeros(0), np.zeros(0))

    def unsafe(self, edge: int, forward: bool, t_lo: float = 0.0, t_hi: float = INF):
        """Sorted, disjoint closed intervals of forbidden departure times of one traversal.

        Exact for departures in ``[t_lo, t_hi]`` (only moving bodies present
        then are looked at); ``forward`` is the direction
        ``edges[edge, 0] -> edges[edge, 1]``.
        """
        return self.unsafe_many([edge], [forward], t_lo, [t_hi])[0]

    def unsafe_many(self, edges, forwards, t_lo: float, t_his):
        """Forbidden departure times of several traversals, computed together.

        Results are cached per edge and direction and reused while a later
        window fits inside one already computed; the rest are computed in one
        vectorized pass over all their sub-motions.

        Returns
        -------
        list of (numpy.ndarray, numpy.ndarray)
            ``(lo, hi)`` per requested traversal.
        """
        out = [self._empty] * len(edges)
        todo = []
        for k, (e, fwd, t_hi) in enumerate(zip(edges, forwards, t_his)):
            if not self.near[e]:
                continue
            hit = self._cache.get((e, fwd))
            if hit is not None and hit[0] <= t_lo and t_hi <= hit[1]:
                out[k] = hit[2]
                continue
            lo, hi = (min(t_lo, hit[0]), max(t_hi, hit[1])) if hit is not None else (t_lo, t_hi)
            todo.append((k, e, fwd, lo, hi))
        if todo:
            ks, es, fw, los, his = (np.array(c) for c in zip(*todo))
            for k, e, f, lo, hi, res in zip(ks, es, fw, los, his, self._compute(es, fw, los, his)):
                self._cache[(int(e), bool(f))] = (lo, hi, res)
                out[k] = res
        return out

    def _compute(self, edges, forwards, t_lo, t_hi):
        """Unsafe departures of traversals ``edges[k]`` (direction ``forwards[k]``) in windows ``[t_lo, t_hi]``."""
        self.computed += len(edges)
        ij = self.edges[edges]
        ij = np.where(forwards[:, None], ij, ij[:, ::-1])
        a, b = self.nodes[ij[:, 0]], self.nodes[ij[:, 1]]
        tau = self.durations[edges]
        sweep = np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]) + self.radius * np.radians(np.abs(angle_delta(a[:, 2], b[:, 2])))
        parts = np.maximum.reduce([np.ones(len(edges)), np.ceil(tau / self.step), np.ceil(sweep / max(self.step, 1e-3))]).astype(int)
        # mid poses of the sub-motions: 2*parts+1 evenly spaced poses per traversal, odd ones are the midpoints
        dense = interpolate_motions(a, b, 2 * parts + 1)
        owner = np.repeat(np.arange(len(edges)), parts)
        first = np.concatenate([[0], np.cumsum(parts)[:-1]])
        local = np.arange(len(owner)) - first[owner]
        dense_first = np.concatenate([[0], np.cumsum(2 * parts + 1)[:-1]])
        poses = dense[dense_first[owner] + 2 * local + 1]
        geoms = polygons(place(self.verts, poses))
        grow = self.margin + 0.5 * (sweep / parts)[owner]
        s_start = (tau / parts)[owner] * local
        s_end = (tau / parts)[owner] * (local + 1)
        q, t0, t1 = self.obstacles.conflicts(
            geoms, poses, self.ext, grow, t_lo[owner] + s_start, t_hi[owner] + s_end
        )
        ptr, mlo, mhi = merge_intervals(owner[q], t0 - s_end[q], t1 - s_start[q], len(edges))
        return [(mlo[ptr[k]:ptr[k + 1]], mhi[ptr[k]:ptr[k + 1]]) for k in range(len(edges))]
