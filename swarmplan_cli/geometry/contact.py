"""Where a translating footprint comes near a polygon: configuration-space obstacles, vectorized.

A convex robot part ``R`` whose origin moves along ``a + s u`` (``s`` in
``[0, 1]``) comes within ``d`` of a convex polygon ``O`` exactly when the point
``a + s u`` lies within ``d`` of the Minkowski sum ``O + (-R)``. That sum is
built by merging the two polygons' edge chains sorted by angle (O(n + m) per
pair, here one ``argsort`` over a batch), and the segment is clipped against
its faces pushed out by ``d`` (Cyrus-Beck). The faces alone give a region with
sharp corners; a cut through every corner, normal to the bisector of its two
faces, keeps the region within ``d (1 / cos(a / 4) - 1)`` of the true rounded
one (``a`` the corner's turn), never inside it, so the test is conservative:
it never misses a contact and over-reports by at most a fraction of ``d`` near
corners.

Non-convex polygons are split into convex parts once per shape.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import shapely
from numba import njit

__all__ = ["convex_parts", "chains", "gentle", "halfplanes", "clip", "clip_one", "clip_segments"]

TWO_PI = 2.0 * np.pi
TOUCH = 1e-9  # m: touching counts as contact; this absorbs rounding in the sums


def _ccw(verts: np.ndarray) -> np.ndarray:
    x, y = verts[:, 0], verts[:, 1]
    signed = float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    return verts if signed >= 0 else verts[::-1].copy()


def _is_convex(poly: shapely.Polygon) -> bool:
    return poly.convex_hull.area - poly.area <= 1e-12 * max(poly.area, 1e-300)


def _merge_convex(parts: list[shapely.Polygon]) -> list[shapely.Polygon]:
    """Greedily join neighbouring parts while the union stays convex (Hertel-Mehlhorn style)."""
    merged = True
    while merged:
        merged = False
        for i in range(len(parts)):
            for j in range(i + 1, len(parts)):
                if parts[i].intersection(parts[j]).length <= 1e-12:
                    continue
                union = shapely.union(parts[i], parts[j])
                if isinstance(union, shapely.Polygon) and _is_convex(union):
                    parts[i] = shapely.simplify(union, 0.0)
                    del parts[j]
                    merged = True
                    break
            if merged:
                break
    return parts


@lru_cache(maxsize=256)
def _parts_of(key: bytes, n: int) -> np.ndarray:
    verts = np.frombuffer(key, dtype=float).reshape(n, 2)
    poly = shapely.Polygon(verts)
    if _is_convex(poly):
        pieces = [verts]
    else:
        tris = list(shapely.get_parts(shapely.constrained_delaunay_triangles(poly)))
        if len(tris) <= 64:
            tris = _merge_convex(tris)
        pieces = [np.asarray(t.exterior.coords)[:-1] for t in tris]
    width = max(len(p) for p in pieces)
    # pad with the last vertex repeated: a zero-length edge changes no test below
    out = np.array([np.vstack([_ccw(p), np.repeat(_ccw(p)[-1:], width - len(p), axis=0)]) for p in pieces])
    out.setflags(write=False)
    return out


def convex_parts(verts: np.ndarray) -> np.ndarray:
    """Convex parts whose union is the simple polygon ``verts``.

    Returns
    -------
    numpy.ndarray
        ``(parts, V, 2)`` counter-clockwise vertices, each part padded to ``V``
        by repeating its last vertex. A convex polygon is its own single part.
    """
    verts = np.ascontiguousarray(verts, dtype=float)
    return _parts_of(verts.tobytes(), len(verts))


def chains(placed: np.ndarray):
    """Edge chains of convex counter-clockwise polygons, sorted by direction.

    Parameters
    ----------
    placed : numpy.ndarray
        ``(K, V, 2)`` vertices.

    Returns
    -------
    start : numpy.ndarray
        ``(K, 2)`` the vertex the sorted chain starts from: ``start + cumsum`` of the
        edges walks the polygon.
    edges : numpy.ndarray
        ``(K, V, 2)`` edge vectors in order of direction angle.
    angles : numpy.ndarray
        ``(K, V)`` their angles in ``[0, 2 pi)``; zero-length edges get 0.
    """
    e = np.roll(placed, -1, axis=1) - placed
    real = (e[..., 0] != 0.0) | (e[..., 1] != 0.0)
    ang = np.where(real, np.mod(np.arctan2(e[..., 1], e[..., 0]), TWO_PI), 0.0)
    order = np.argsort(ang, axis=1)
    ang = np.take_along_axis(ang, order, axis=1)
    e = np.take_along_axis(e, order[..., None], axis=1)
    # Where the sorted chain starts: placed so that it has the polygon's lowest x and lowest y.
    # Those do not depend on how ties between (nearly) parallel edges were ordered, where the
    # tail of the least-angle edge would.
    offsets = np.cumsum(e, axis=1) - e
    start = placed.min(axis=1) - offsets.min(axis=1)
    return start, e, ang


GENTLE = np.radians(45.0) + 1e-9  # corners that turn no more than this are left uncut


def gentle(parts: np.ndarray) -> bool:
    """Whether every corner of every convex part turns by at most 45 degrees.

    A Minkowski sum with such a polygon has no sharper corner (its normals
    include the polygon's), so the corner cuts can be left out: the region
    then exceeds the true one by at most ``d (1 / cos(22.5 deg) - 1) = 0.082 d``.
    """
    parts = np.ascontiguousarray(parts, dtype=float)
    return _gentle(parts.tobytes(), parts.shape)


@lru_cache(maxsize=256)
def _gentle(key: bytes, shape: tuple) -> bool:
    parts = np.frombuffer(key, dtype=float).reshape(shape)
    for part in parts:
        e = np.roll(part, -1, axis=0) - part
        e = e[np.hypot(e[:, 0], e[:, 1]) > 0]
        angles = np.arctan2(e[:, 1], e[:, 0])
        turns = np.mod(np.roll(angles, -1) - angles, TWO_PI)
        if np.any(turns > GENTLE):
            return False
    return True


def halfplanes(start_a, edges_a, ang_a, start_b, edges_b, ang_b, corners: bool = True, compact: bool = False):
    """Faces and corner cuts of the Minkowski sums ``A + B`` of convex polygons, one pair per row.

    ``A`` and ``B`` are given by their :func:`chains`. Without ``corners``
    only the faces are returned (see :func:`gentle`). With ``compact``,
    zero and repeated half-planes are dropped (see :func:`_compact`), so
    rows may come back narrower.

    Returns
    -------
    nx, ny, support : numpy.ndarray
        ``(K, F)`` each: the sum lies in ``nx x + ny y <= support`` (unit
        outward normals, zero for zero-length edges); pushed out by ``d``
        these half-planes contain every point within ``d`` of it.
    """
    if not compact:
        c = np.ascontiguousarray
        return _halfplanes(c(start_a, dtype=float), c(edges_a, dtype=float), c(ang_a, dtype=float),
                           c(start_b, dtype=float), c(edges_b, dtype=float), c(ang_b, dtype=float), bool(corners))
    *planes, reach = _halfplanes_plain(start_a, edges_a, ang_a, start_b, edges_b, ang_b, corners)
    return _compact(*planes, reach)


def _halfplanes_plain(start_a, edges_a, ang_a, start_b, edges_b, ang_b, corners: bool):
    """:func:`halfplanes` in numpy, and each sum's largest distance from the origin.

    Kept beside the compiled :func:`_halfplanes` for ``compact`` and as the tests' reference (see
    docs/design/geometry.md, 'Compiled half-planes').
    """
    ang = np.concatenate([ang_a, ang_b], axis=1)
    order = np.argsort(ang, axis=1)
    e = np.take_along_axis(np.concatenate([edges_a, edges_b], axis=1), order[..., None], axis=1)
    v = (start_a + start_b)[:, None, :] + np.cumsum(e, axis=1) - e
    length = np.hypot(e[..., 0], e[..., 1])
    real = length > 0.0
    inv = np.divide(1.0, length, out=np.zeros_like(length), where=real)
    fx, fy = e[..., 1] * inv, -e[..., 0] * inv
    vx, vy = v[..., 0], v[..., 1]
    reach = np.max(np.hypot(vx, vy), axis=1)
    if not corners:
        return fx, fy, fx * vx + fy * vy, reach
    # the face before each vertex, skipping zero-length ones (cyclically)
    idx = np.where(real, np.arange(real.shape[1]), -1)
    upto = np.maximum.accumulate(idx, axis=1)
    prev = np.roll(upto, 1, axis=1)
    prev[:, 0] = upto[:, -1]
    prev = np.maximum(np.where(prev < 0, upto[:, -1:], prev), 0)
    bx, by = fx + np.take_along_axis(fx, prev, axis=1), fy + np.take_along_axis(fy, prev, axis=1)
    bl = np.hypot(bx, by)
    inv = np.divide(1.0, bl, out=np.zeros_like(bl), where=bl > 1e-12)
    bx, by = bx * inv, by * inv
    nx, ny = np.concatenate([fx, bx], axis=1), np.concatenate([fy, by], axis=1)
    return nx, ny, np.concatenate([fx * vx + fy * vy, bx * vx + by * vy], axis=1), reach


@njit(cache=True, inline="always")
def _sum_row(sx, sy, edges_a, ang_a, ka, edges_b, ang_b, kb, corners, nx, ny, sup, r, scratch):
    """Half-planes of ``A[ka] + B[kb]`` (chains as :func:`chains` gives them; ``(sx, sy)`` the sum of their
    starts) into row ``r`` of nx, ny, sup: the two sorted chains merged (a first on equal angles, as a stable
    sort of both), faces, corner cuts."""
    na, nb = ang_a.shape[1], ang_b.shape[1]
    n = na + nb
    ex, ey, fx, fy, vx, vy, real = scratch[0], scratch[1], scratch[2], scratch[3], scratch[4], scratch[5], scratch[6]
    i = j = 0
    for m in range(n):
        if j >= nb or (i < na and ang_a[ka, i] <= ang_b[kb, j]):
            ex[m], ey[m] = edges_a[ka, i, 0], edges_a[ka, i, 1]
            i += 1
        else:
            ex[m], ey[m] = edges_b[kb, j, 0], edges_b[kb, j, 1]
            j += 1
    cx = cy = 0.0
    last = -1
    for m in range(n):
        cx += ex[m]
        cy += ey[m]
        vx[m] = (sx + cx) - ex[m]
        vy[m] = (sy + cy) - ey[m]
        length = math.hypot(ex[m], ey[m])
        real[m] = 1.0 if length > 0.0 else 0.0
        inv = 1.0 / length if length > 0.0 else 0.0
        fx[m] = ey[m] * inv
        fy[m] = -ex[m] * inv
        nx[r, m], ny[r, m], sup[r, m] = fx[m], fy[m], fx[m] * vx[m] + fy[m] * vy[m]
        if length > 0.0:
            last = m
    if not corners:
        return
    upto = -1
    for m in range(n):
        # the face before vertex m: the last real one before it, cyclically
        prev = upto if m > 0 else last
        if prev < 0:
            prev = last
        if prev < 0:
            prev = 0
        bx = fx[m] + fx[prev]
        by = fy[m] + fy[prev]
        bl = math.hypot(bx, by)
        inv = 1.0 / bl if bl > 1e-12 else 0.0
        bx, by = bx * inv, by * inv
        nx[r, n + m], ny[r, n + m], sup[r, n + m] = bx, by, bx * vx[m] + by * vy[m]
        if real[m] > 0.0:
            upto = m


@njit(cache=True)
def _halfplanes(start_a, edges_a, ang_a, start_b, edges_b, ang_b, corners):
    """:func:`halfplanes` without ``compact``, compiled (:func:`_sum_row` for each row)."""
    K = ang_a.shape[0]
    n = ang_a.shape[1] + ang_b.shape[1]
    F = 2 * n if corners else n
    nx, ny, sup = np.empty((K, F)), np.empty((K, F)), np.empty((K, F))
    scratch = np.empty((7, n))
    for k in range(K):
        _sum_row(start_a[k, 0] + start_b[k, 0], start_a[k, 1] + start_b[k, 1], edges_a, ang_a, k, edges_b, ang_b, k,
                 corners, nx, ny, sup, k, scratch)
    return nx, ny, sup


def sum_clip(start_a, edges_a, ang_a, ia, start_b, edges_b, ang_b, ib, a, u, d, corners: bool = True, sa=None):
    """:func:`clip` of points ``a[k] + s u[k]`` against the half-planes of ``A[ia[k]] + B[ib[k]]`` pushed out
    by ``d[k]``, made row by row and not kept: ``(s_lo, s_hi)`` per row (``u`` None: standing still), the same
    as clip gives where ``s_lo <= s_hi`` (contact), and empty where it gives empty.

    ``sa``, when given, indexes ``start_a`` apart from the chains (``A[k]`` starts at ``start_a[sa[k]]``): one
    chain may then serve many translated polygons."""
    c = np.ascontiguousarray
    n = len(a)
    still = u is None
    s_lo, s_hi = np.empty(n), np.empty(n)
    _sum_clip_rows(c(start_a, dtype=float), c(ia if sa is None else sa, dtype=np.int64), c(edges_a, dtype=float),
                   c(ang_a, dtype=float), c(ia, dtype=np.int64),
                   c(start_b, dtype=float), c(edges_b, dtype=float), c(ang_b, dtype=float), c(ib, dtype=np.int64),
                   bool(corners), c(a, dtype=float), np.zeros((n, 2)) if still else c(u, dtype=float),
                   np.asarray(d, dtype=float) + TOUCH, still, s_lo, s_hi)
    return s_lo, s_hi


@njit(cache=True, inline="always")
def _chain_box(start, edges, ks, k):
    """Bounding box ``(x0, y0, x1, y1)`` of the polygon walked by chain ``k`` from ``start[ks]``."""
    x = x0 = x1 = start[ks, 0]
    y = y0 = y1 = start[ks, 1]
    for m in range(edges.shape[1]):
        x += edges[k, m, 0]
        y += edges[k, m, 1]
        x0, x1, y0, y1 = min(x0, x), max(x1, x), min(y0, y), max(y1, y)
    return x0, y0, x1, y1


@njit(cache=True, error_model="numpy")
def _sum_clip_rows(start_a, sa, edges_a, ang_a, ia, start_b, edges_b, ang_b, ib, corners, a, u, d, still, s_lo, s_hi):
    n = ang_a.shape[1] + ang_b.shape[1]
    F = 2 * n if corners else n
    nx, ny, sup = np.empty((1, F)), np.empty((1, F)), np.empty((1, F))
    scratch = np.empty((7, n))
    for i in range(len(a)):
        # The half-planes pushed out by d hold no point farther than sqrt(2) d from the sum (consecutive
        # normals, corner cuts included, are at most 90 degrees apart; 22.5 without them, on gentle sums), so a
        # segment whose box misses the sum's box grown by 1.5 d has no contact and needs no planes.
        ax0, ay0, ax1, ay1 = _chain_box(start_a, edges_a, sa[i], ia[i])
        bx0, by0, bx1, by1 = _chain_box(start_b, edges_b, ib[i], ib[i])
        px, py = a[i, 0], a[i, 1]
        qx, qy = px + u[i, 0], py + u[i, 1]
        grow = 1.5 * d[i] + 1e-9 * (1.0 + abs(ax0) + abs(ay0) + abs(ax1) + abs(ay1) + abs(px) + abs(py))
        if (min(px, qx) > ax1 + bx1 + grow or max(px, qx) < ax0 + bx0 - grow
                or min(py, qy) > ay1 + by1 + grow or max(py, qy) < ay0 + by0 - grow):
            s_lo[i], s_hi[i] = 1.0, -1.0
            continue
        _sum_row(start_a[sa[i], 0] + start_b[ib[i], 0], start_a[sa[i], 1] + start_b[ib[i], 1], edges_a, ang_a, ia[i],
                 edges_b, ang_b, ib[i], corners, nx, ny, sup, 0, scratch)
        s_lo[i], s_hi[i] = clip_one(nx, ny, sup, 0, a[i, 0], a[i, 1], u[i, 0], u[i, 1], d[i], still)


PARALLEL = 1e-12  # unit normals closer than this (L1) count as one direction


def _compact(nx: np.ndarray, ny: np.ndarray, support: np.ndarray, reach: np.ndarray):
    """The same regions with zero and repeated half-planes dropped, each row padded with zero ones.

    A robot and a body in the same orientation (octagons among octagons,
    discs among discs) have parallel edges, so about half of their sum's
    faces repeat a neighbour's direction. Half-planes whose normals differ by
    ``PARALLEL`` or less become one, with the first normal and the largest
    support, raised by what the normals' difference can move a point within
    ``reach`` (the rows' farthest vertex from the origin): the region only
    grows, by at most ``PARALLEL * reach`` per merge.
    """
    k, f = nx.shape
    if f < 2:
        return nx, ny, support
    zero = (nx == 0.0) & (ny == 0.0)
    order = np.argsort(zero, axis=1, kind="stable")  # real half-planes first, in their angle order
    nx, ny, support, zero = (np.take_along_axis(x, order, axis=1) for x in (nx, ny, support, zero))
    same = np.zeros((k, f), dtype=bool)
    same[:, 1:] = (np.abs(nx[:, 1:] - nx[:, :-1]) + np.abs(ny[:, 1:] - ny[:, :-1]) <= PARALLEL) & ~zero[:, 1:]
    cols = np.arange(f)
    head = np.maximum.accumulate(np.where(same, 0, cols), axis=1)  # first column of each run
    # angles wrap at +-pi: the last run may continue the first one
    rows = np.arange(k)
    last = np.maximum((~zero).sum(axis=1) - 1, 0)
    wrap = (last > 0) & (np.abs(nx[rows, last] - nx[:, 0]) + np.abs(ny[rows, last] - ny[:, 0]) <= PARALLEL)
    if wrap.any():
        tail = wrap[:, None] & (head == head[rows, last][:, None]) & ~zero
        same |= tail
        head = np.where(tail, 0, head)
    if not same.any():
        return nx, ny, support
    hx, hy = np.take_along_axis(nx, head, axis=1), np.take_along_axis(ny, head, axis=1)
    raised = support + (np.abs(nx - hx) + np.abs(ny - hy)) * reach[:, None]
    best = np.full((k, f), -np.inf)
    np.maximum.at(best, (np.repeat(np.arange(k), f), head.ravel()), raised.ravel())
    keep = ~same & ~zero
    width = max(int(keep.sum(axis=1).max()), 1)
    slot = np.argsort(~keep, axis=1, kind="stable")[:, :width]
    kept = np.take_along_axis(keep, slot, axis=1)
    return (np.where(kept, np.take_along_axis(nx, slot, axis=1), 0.0),
            np.where(kept, np.take_along_axis(ny, slot, axis=1), 0.0),
            np.where(kept, np.take_along_axis(best, slot, axis=1), 0.0))


def clip(nx, ny, support, a, u, d, rows=None):
    """Where points ``a + s u`` (``s`` in ``[0, 1]``) lie in the half-planes pushed out by ``d``, one row each.

    ``u`` may be None for points standing still (``s`` is then all of
    ``[0, 1]`` or nothing). With ``rows``, query ``i`` uses half-plane row
    ``rows[i]`` (a row shared by many queries is not copied for each).

    Returns
    -------
    s_lo, s_hi : numpy.ndarray
        The parameter range inside, per row; empty where ``s_lo > s_hi``.
    """
    n = len(a)
    if rows is None:
        rows = np.arange(n)
    still = u is None
    u = np.zeros((n, 2)) if still else u
    s_lo, s_hi = np.empty(n), np.empty(n)
    _clip_rows(np.ascontiguousarray(nx, dtype=float), np.ascontiguousarray(ny, dtype=float),
               np.ascontiguousarray(support, dtype=float), np.asarray(rows, dtype=np.int64),
               np.ascontiguousarray(a, dtype=float), np.ascontiguousarray(u, dtype=float),
               np.asarray(d, dtype=float) + TOUCH, still, s_lo, s_hi)
    return s_lo, s_hi


@njit(cache=True, error_model="numpy")
def _clip_rows(nx, ny, support, rows, a, u, d, still, s_lo, s_hi):
    """Cyrus-Beck clipping of each query against its half-plane row (faces of width zero bound nothing)."""
    for i in range(len(rows)):
        s_lo[i], s_hi[i] = clip_one(nx, ny, support, rows[i], a[i, 0], a[i, 1], u[i, 0], u[i, 1], d[i], still)


@njit(cache=True, error_model="numpy")
def clip_one(nx, ny, support, r, ax, ay, ux, uy, d, still):
    """``(s_lo, s_hi)`` of point ``(ax, ay) + s (ux, uy)`` in half-plane row ``r`` pushed out by ``d`` (see :func:`clip`)."""
    lo, hi = -np.inf, np.inf
    for f in range(nx.shape[1]):
        num = support[r, f] + d - nx[r, f] * ax - ny[r, f] * ay
        if still:
            if num < 0.0:
                lo = np.inf
                break
            continue
        den = nx[r, f] * ux
        den += ny[r, f] * uy
        den += 0.0  # -0.0 becomes +0.0: a face parallel to the motion must divide as if by +0
        ratio = num / den
        # entering faces (den < 0) bound s from below, leaving ones from above; a face parallel to the
        # motion gives +inf (no bound) when the point is inside it, -inf (nothing inside) when it is not,
        # and NaN (0/0) when it is on it, which no comparison takes: on the face counts as inside
        if den < 0.0:
            if ratio > lo:
                lo = ratio
        elif ratio < hi:
            hi = ratio
    if still:
        return (0.0, 1.0) if lo == -np.inf else (1.0, -1.0)
    return max(lo, 0.0), min(hi, 1.0)


def clip_segments(start_a, edges_a, ang_a, start_b, edges_b, ang_b, a, u, d):
    """Where points ``a + s u`` (``s`` in ``[0, 1]``) lie within ``d`` of ``A + B``, one pair per row.

    :func:`halfplanes` then :func:`clip`: the region tested contains every
    point within ``d`` of the sum (see the module notes).
    """
    return clip(*halfplanes(start_a, edges_a, ang_a, start_b, edges_b, ang_b), a, u, d)
