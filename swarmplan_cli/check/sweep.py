"""The validator over the whole fleet: segments, the broad phase, then the exact checks on what it leaves.

Every robot and moving obstacle is cut into segments (``tracks``); the broad phase (``broad``) finds which
segments can meet the floor's walls, a static obstacle or each other, as windows of sampled instants per robot
or per pair of bodies; the instants of each window are tested (``instants``) and the intervals between them
cleared or walked by conservative advancement (``between``). Memory stays bounded by the largest window of one
pair, not by robots times instants.
"""

from __future__ import annotations

import numpy as np
import shapely

from .between import _Between
from .broad import _segment_pairs, _static_candidates, _windows
from .instants import PIECE_S, _pair_instants, _robot_floor, _robot_statics, _World
from .tracks import _swept


def _segments(w: _World, dt: float):
    """``(t0, t1, boxes, body, own)`` of every body's segments (robots first; ``own``: the index among its
    body's), moving ones cut about PIECE_S apart."""
    grid = np.flatnonzero(w.is_grid)
    bounds = w.times[grid[:: max(1, int(round(PIECE_S / dt)))]]
    parts = [tr.segments(w.t_end, bounds) for tr in w.robots + w.obstacles]
    counts = [len(p[0]) for p in parts]
    body = np.repeat(np.arange(len(parts)), counts)
    own = np.arange(len(body)) - np.repeat(np.cumsum(counts) - counts, counts)  # index among its body's
    return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]),
            np.concatenate([p[2] for p in parts]), body, own)


def _check_fleet(w: _World, dt: float, statics, s_names, dilation: float) -> None:
    """Floor, static obstacles, moving obstacles and robot pairs, where the broad phase finds them close."""
    t0, t1, boxes, body, own = _segments(w, dt)
    R = len(w.robots)
    walk = _Between()
    is_rob = body < R

    # the floor: segments whose box reaches past a wall
    out = is_rob & ((boxes[:, 0] < 0) | (boxes[:, 1] < 0) | (boxes[:, 2] > w.width) | (boxes[:, 3] > w.height))
    for r, first, last in _grouped(*_windows(body[out], t0[out], t1[out], w.times)):
        idx, win, st, room = _robot_floor(w, r, first, last)
        walk.floor(w.robots[r], win, st, room)

    # static obstacles: the region a robot sweeps in a segment within the dilation of one
    if statics is not None:
        reach = max(dilation, 0.0) + 1e-6
        tree = shapely.STRtree(statics)
        rs = np.flatnonzero(is_rob)
        near, _ = _static_candidates(tree, shapely.box(*boxes[rs].T), reach)
        rs = np.unique(rs[near])  # segments whose box is near one; the region they sweep, tested next
        swept = np.empty(len(rs), dtype=object)
        for r in np.unique(body[rs]).tolist():
            m = body[rs] == r
            swept[m] = _swept(w.robots[r], own[rs[m]], t0[rs[m]], t1[rs[m]], boxes[rs[m]])
        si, _ = _static_candidates(tree, swept, reach)
        seg = rs[np.unique(si)]
        for r, first, last in _grouped(*_windows(body[seg], t0[seg], t1[seg], w.times)):
            idx, win, st, polys = _robot_statics(w, r, first, last, tree, statics, s_names, dilation)
            walk.statics(w.robots[r], win, st, polys, tree, statics, s_names)

    # pairs of bodies: boxes grown by half the margin each
    grown = boxes + np.array([-1.0, -1.0, 1.0, 1.0]) * (0.5 * w.margin + 1e-6)
    i, j = _segment_pairs(t0, t1, grown, body, R, w.t_end)
    n = len(w.robots) + len(w.obstacles)
    key = body[i].astype(np.int64) * n + body[j]
    for k, first, last in _grouped(*_windows(key, np.maximum(t0[i], t0[j]), np.minimum(t1[i], t1[j]), w.times)):
        a, b = divmod(int(k), n)
        idx, win, sa, sb, centre, names = _pair_instants(w, a, b, first, last)
        kind = "robot" if b < R else "dynamic"
        walk.pair(kind, names, w.body(a), w.body(b), win, sa, sb, centre)
    walk.report(w.out)


def _grouped(key: np.ndarray, first: np.ndarray, last: np.ndarray):
    """Yield ``(key, firsts, lasts)`` per key of windows sorted by key."""
    if not len(key):
        return
    cuts = np.flatnonzero(np.diff(key)) + 1
    for ks, fs, ls in zip(np.split(key, cuts), np.split(first, cuts), np.split(last, cuts)):
        yield int(ks[0]), fs, ls
