"""Interval algebra: unions of closed intervals per group, and a store of sorted, disjoint runs per key.

Unsafe sets are closed throughout; their end points are safe, because the
neighbouring piece, which covers the same instant, was found clear. Sets
travel as CSR: group ``g`` holds ``lo[ptr[g]:ptr[g + 1]]`` to ``hi[...]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..util import ragged

__all__ = ["INF", "merge_intervals", "IntervalStore"]


INF = float("inf")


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
    ptr, m_lo, m_hi = _merge_runs(np.ascontiguousarray(group, dtype=np.int64), np.ascontiguousarray(lo, dtype=float),
                                  np.ascontiguousarray(hi, dtype=float), int(n_groups))
    if len(m_lo) < len(lo):  # views of buffers as long as the input: a kept result would keep them whole
        m_lo, m_hi = m_lo.copy(), m_hi.copy()
    return ptr, m_lo, m_hi


@njit(cache=True)
def _merge_runs(group, lo, hi, n_groups):
    """:func:`merge_intervals` compiled: intervals bucketed by group, each group's sorted by ``lo`` and swept once.

    An interval starts a new run when its ``lo`` lies above the run's highest
    ``hi`` so far by more than rounding (closed intervals: touching ones
    merge, and so do ones a few ulps apart, which leaves no safe instant of
    no width between them). NaN bounds only ever merge: a NaN ``lo`` sorts
    last and joins the group's last run, a NaN ``hi`` makes its run's end NaN. (The tolerance: see
    docs/design/safety.md, 'Merging intervals'.)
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
            idx = _sorted_by(idx, lo)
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


INSERTION_SORT = 32  # a group up to this long is sorted in place (most hold a few intervals), longer ones by argsort


@njit(cache=True)
def _sorted_by(idx, lo):
    """``idx`` in the order of a stable sort by ``lo[idx]``: the order ``np.argsort(lo[idx], kind="mergesort")``
    gives, found in place by insertion for a short group without NaN (a sort by ``<`` alone is stable and
    orders those alike), by that argsort otherwise."""
    m = len(idx)
    if m <= INSERTION_SORT:
        finite = True
        for k in range(m):
            if lo[idx[k]] != lo[idx[k]]:
                finite = False
                break
        if finite:
            for k in range(1, m):
                x = idx[k]
                key = lo[x]
                j = k - 1
                while j >= 0 and key < lo[idx[j]]:
                    idx[j + 1] = idx[j]
                    j -= 1
                idx[j + 1] = x
            return idx
    return idx[np.argsort(lo[idx], kind="mergesort")]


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
