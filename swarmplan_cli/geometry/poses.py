"""Pose arithmetic: the short way from one heading to another, and poses along straight motions.

Poses are ``(x, y, theta)`` with theta in degrees, as in the scenario files.
"""

from __future__ import annotations

import numpy as np

__all__ = ["angle_delta", "turn_between", "interpolate_motions"]


def angle_delta(a_deg, b_deg) -> np.ndarray:
    """Signed shortest turn from heading a to heading b, in (-180, 180] degrees."""
    d = np.mod(np.asarray(b_deg, dtype=float) - np.asarray(a_deg, dtype=float) + 180.0, 360.0) - 180.0
    return np.where(d == -180.0, 180.0, d)


def turn_between(a_deg: float, b_deg: float) -> float:
    """:func:`angle_delta` of two floats, without numpy's per-call cost (the same arithmetic)."""
    d = (b_deg - a_deg + 180.0) % 360.0 - 180.0
    return 180.0 if d == -180.0 else d


def interpolate_motions(a: np.ndarray, b: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Poses along straight motions a[i] -> b[i], ``counts[i]`` evenly spaced poses each, ends included.

    The heading turns the short way. Returns the ``(sum(counts), 3)`` poses, motion by motion.
    """
    owner = np.repeat(np.arange(len(a)), counts)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    local = np.arange(owner.size) - start[owner]
    frac = local / np.maximum(counts[owner] - 1, 1)
    delta = np.column_stack([b[:, 0] - a[:, 0], b[:, 1] - a[:, 1], angle_delta(a[:, 2], b[:, 2])])
    return a[owner] + frac[:, None] * delta[owner]
