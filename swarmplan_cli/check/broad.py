"""The validator's broad phase: which bodies can meet, and when.

Every track (``tracks``) is cut into segments, time spans each with a box in x, y holding the body throughout.
Pairs of segments whose time spans overlap and whose boxes (grown by the margin) meet are found bin by bin over
time, with a shapely STRtree of the boxes alive in each bin; the overlaps are turned into windows of sampled
instants (indices into the plan's sampled times), merged per pair of bodies. Only those windows are sampled and
tested exactly; outside them the two bodies are farther apart than the margin.
"""

from __future__ import annotations

import numpy as np
import shapely

#: at most this many time bins in the sweep (each with an STRtree of the boxes alive in it)
MAX_BINS = 400


def _bins(t0: np.ndarray, t1: np.ndarray, t_end: float):
    """``(bin of each segment's start, of its end, bin width, count)`` for the sweep over ``[0, t_end]``."""
    nb = int(max(1, min(MAX_BINS, np.ceil(t_end))))
    width = max(t_end / nb, 1e-9)
    lo = np.clip((t0 / width).astype(np.int64), 0, nb - 1)
    hi = np.clip((t1 / width).astype(np.int64), 0, nb - 1)
    return lo, hi, width, nb


def _segment_pairs(t0, t1, boxes, body, n_robots: int, t_end: float):
    """Pairs ``(i, j)`` of segments of two bodies, at least one a robot (``body[i] < body[j]``, robots first),
    whose time spans overlap and whose boxes meet."""
    lo, hi, width, nb = _bins(t0, t1, t_end)
    reps = hi - lo + 1
    seg = np.repeat(np.arange(len(t0)), reps)
    b = lo[seg] + np.arange(int(reps.sum())) - np.repeat(np.cumsum(reps) - reps, reps)
    order = np.argsort(b, kind="stable")
    seg, b = seg[order], b[order]
    geoms = shapely.box(boxes[:, 0], boxes[:, 1], boxes[:, 2], boxes[:, 3])
    cuts = np.flatnonzero(np.diff(b)) + 1
    out_i, out_j = [], []
    for members, this_bin in zip(np.split(seg, cuts), b[np.concatenate([[0], cuts])] if len(b) else []):
        if len(members) < 2:
            continue
        qi, qj = shapely.STRtree(geoms[members]).query(geoms[members], predicate="intersects")
        gi, gj = members[qi], members[qj]
        keep = (body[gi] < body[gj]) & (body[gi] < n_robots)
        gi, gj = gi[keep], gj[keep]
        s = np.maximum(t0[gi], t0[gj])
        e = np.minimum(t1[gi], t1[gj])
        # each pair once: in the bin where its overlap starts
        start_bin = np.clip((s / width).astype(np.int64), 0, nb - 1)
        keep = (s <= e) & (start_bin == this_bin)
        out_i.append(gi[keep])
        out_j.append(gj[keep])
    if not out_i:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.concatenate(out_i), np.concatenate(out_j)


def _windows(key: np.ndarray, s: np.ndarray, e: np.ndarray, times: np.ndarray):
    """Time spans ``[s, e]`` per ``key`` as merged windows of sampled instants: ``(key, first, last)`` with
    ``times[first] <= s`` and ``times[last] >= e`` (the instants just outside, so that windows end on samples),
    sorted by key and time, overlapping or touching windows of one key merged."""
    if not len(key):
        z = np.zeros(0, dtype=np.int64)
        return z, z, z
    T = len(times)
    first = np.clip(np.searchsorted(times, s, side="right") - 1, 0, T - 1)
    last = np.clip(np.searchsorted(times, e, side="left"), 0, T - 1)
    a = key.astype(np.int64) * (T + 1) + first
    z = key.astype(np.int64) * (T + 1) + last
    order = np.argsort(a, kind="stable")
    a, z = a[order], z[order]
    reach = np.maximum.accumulate(z)
    new = np.ones(len(a), dtype=bool)
    new[1:] = a[1:] > reach[:-1]
    starts = np.flatnonzero(new)
    ends = np.append(starts[1:], len(a)) - 1
    k = a[starts] // (T + 1)
    return k, a[starts] - k * (T + 1), reach[ends] - k * (T + 1)


def _static_candidates(tree, regions, reach: float):
    """``(region, static)`` pairs: the regions (boxes or swept regions of robot segments) within ``reach`` of a
    static obstacle of ``tree`` (their STRtree)."""
    if not len(regions):
        z = np.zeros(0, dtype=np.int64)
        return z, z
    return tree.query(regions, predicate="dwithin", distance=reach)
