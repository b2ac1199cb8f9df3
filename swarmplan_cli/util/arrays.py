"""Array helpers: runs of a ragged array, and distinct values the quicker way for this package's arrays.

:func:`unique` sorts, where numpy 2 hashes integer arrays: see docs/design/util.md, 'Distinct ids'.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ragged", "unique", "union"]


def ragged(counts: np.ndarray):
    """``(owner, local)`` over runs of ``counts[i]`` items: item k is number ``local[k]`` of run ``owner[k]``.

    The items of runs starting at ``starts`` in a flat array are at ``starts[owner] + local``.

    Parameters
    ----------
    counts : numpy.ndarray
        Items per run (integers, none negative).

    Returns
    -------
    owner, local : numpy.ndarray
        ``sum(counts)`` entries each.
    """
    owner = np.repeat(np.arange(len(counts)), counts)
    return owner, np.arange(len(owner)) - np.repeat(np.cumsum(counts) - counts, counts)


def unique(a) -> np.ndarray:
    """The sorted distinct values of ``a`` (flattened), as ``np.unique(a)`` gives them for arrays without NaN."""
    s = np.sort(np.asarray(a), axis=None)
    if len(s) < 2:
        return s
    keep = np.empty(len(s), dtype=bool)
    keep[0] = True
    np.not_equal(s[1:], s[:-1], out=keep[1:])
    return s[keep]


def union(a, b) -> np.ndarray:
    """The sorted distinct values of ``a`` and ``b`` together, as ``np.union1d`` gives them (no NaN)."""
    return unique(np.concatenate([np.ravel(a), np.ravel(b)]))
