"""Moves between two poses under a robot's kinematics: their sub-motions, their timing, and their rows.

A move from pose ``a`` to pose ``b`` is a chain of *segments*, each a straight
interpolation in ``(x, y, theta)`` over a parameter ``u`` from 0 to 1:

* holonomic: one segment, translating and turning together (today's model);
* differential: turn on the spot to the heading of travel, drive straight
  along it (forward, or backward with ``reverse`` when that turns less in
  time), turn on the spot to ``b``'s heading. A move that does not translate
  is one turn.

Each segment starts and ends at rest. Without an acceleration it runs at the
top rate throughout (``u`` linear in time); with one its speed profile is
trapezoidal, or triangular when the segment is too short to reach the top
rate. :func:`move_rows` samples the profile so that the straight
interpolation between consecutive rows is within :data:`ROW_TOL` of it at
every instant (for every point of a footprint of ``radius``): the rows are the
motion a plan states, and the one every safety check sweeps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..util import ragged
from .poses import angle_delta

__all__ = ["Kinematics", "ROW_TOL", "move_pieces", "move_rows", "move_segments", "move_times", "profile_times",
           "differential_valid"]

ROW_TOL = 0.01  # m: rows are this close to the accelerated profile (the 1 cm plan.json promises)
SAMPLE_TOL = 0.98 * ROW_TOL  # what the sampling aims at: rounding keeps it within ROW_TOL
STILL = 1e-9  # m: a move shorter than this does not translate (a turn on the spot, or a stop's copy)
TURN_TIE = 1e-9  # deg: a differential turn smaller than this is none (headings unwrapped in floats drift by less)


@dataclass(frozen=True)
class Kinematics:
    """How a robot moves between poses: top rates, drive model and accelerations.

    Attributes
    ----------
    speed, turn_rate : float
        Top speed (m/s) and turn rate (deg/s).
    differential : bool
        Translates only along its heading (turn, drive, turn).
    reverse : bool
        A differential robot may drive backward.
    acceleration, angular_acceleration : float or None
        m/s^2 and deg/s^2; None: the rate is reached at once.
    radius : float
        Largest circumradius of the robot's footprints (how far a heading error moves a point).
    """

    speed: float
    turn_rate: float
    differential: bool = False
    reverse: bool = False
    acceleration: float | None = None
    angular_acceleration: float | None = None
    radius: float = 0.0


def _limits(d, turn, kin: Kinematics):
    """``(rate, acc)`` of segments moving ``d`` metres and turning ``turn`` degrees: top du/dt and d2u/dt2."""
    inf = np.inf
    acc_lin = inf if kin.acceleration is None else kin.acceleration
    acc_ang = inf if kin.angular_acceleration is None else kin.angular_acceleration
    d, turn = np.asarray(d, dtype=float), np.abs(np.asarray(turn, dtype=float))
    with np.errstate(divide="ignore"):
        rate = np.minimum(np.where(d > 0, kin.speed / d, inf), np.where(turn > 0, kin.turn_rate / turn, inf))
        acc = np.minimum(np.where(d > 0, acc_lin / d, inf), np.where(turn > 0, acc_ang / turn, inf))
    return rate, acc


def profile_times(rate, acc) -> tuple:
    """``(T, t1)`` of rest-to-rest profiles over ``u`` in [0, 1]: total time and time spent accelerating.

    ``rate`` inf: nothing moves (T = 0); ``acc`` inf: no acceleration phase.
    """
    rate, acc = np.asarray(rate, dtype=float), np.asarray(acc, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        tri = np.sqrt(1.0 / acc)  # accelerating half the way, then braking: the peak rate stays below the top
        t1 = np.where(np.isfinite(acc), np.minimum(rate / acc, tri), 0.0)
        trap = np.where(np.isfinite(acc), 1.0 / rate + rate / acc, 1.0 / rate)
        total = np.where(np.isfinite(acc) & (rate / acc >= tri), 2.0 * tri, trap)
    total = np.where(np.isinf(rate), 0.0, total)
    return total, np.where(np.isinf(rate), 0.0, t1)


def move_segments(a: np.ndarray, b: np.ndarray, kin: Kinematics) -> tuple:
    """The segments of moves ``a[i] -> b[i]``: ``(p0, p1, rate, acc)``, ``(n, S, 3)`` poses and ``(n, S)`` limits.

    Headings are unwrapped along a move (``p1``'s is ``p0``'s plus the turn), so the
    last segment ends at ``b``'s heading up to whole turns. Holonomic: ``S = 1``;
    differential: ``S = 3`` (turn, drive, turn; a segment that does not move has rate inf).
    """
    return _segments(a, b, kin)[:4]


def _segments(a: np.ndarray, b: np.ndarray, kin: Kinematics) -> tuple:
    """:func:`move_segments` and the segments' profile times: ``(p0, p1, rate, acc, total, t1)``.

    Every segment's limits and profile times are found in one pass over stacked rows (the
    turns of each heading driven along, and the drive): the same arithmetic, row by row, as
    asking for each apart.
    """
    a, b = np.atleast_2d(np.asarray(a, dtype=float)), np.atleast_2d(np.asarray(b, dtype=float))
    dx, dy = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    d = np.hypot(dx, dy)
    if not kin.differential:
        turn = angle_delta(a[:, 2], b[:, 2])
        p1 = np.column_stack([b[:, :2], a[:, 2] + turn])
        rate, acc = _limits(d, turn, kin)
        total, t1 = profile_times(rate, acc)
        return a[:, None, :], p1[:, None, :], rate[:, None], acc[:, None], total[:, None], t1[:, None]
    n = len(a)
    drives = d > STILL
    travel = np.degrees(np.arctan2(dy, dx))
    options = [travel, travel + 180.0] if kin.reverse else [travel]
    m = len(options)
    # rows: the turn in of each option, the turn out of each, then the drive
    turns = np.zeros((2 * m + 1, n))
    dist = np.zeros((2 * m + 1, n))
    for k, phi in enumerate(options):  # the heading driven along: the quickest of the allowed ones (forward on a tie)
        turns[k] = np.where(drives, angle_delta(a[:, 2], phi), angle_delta(a[:, 2], b[:, 2]))
        turns[m + k] = np.where(drives, angle_delta(phi, b[:, 2]), 0.0)
    turns[:2 * m] = np.where(np.abs(turns[:2 * m]) <= TURN_TIE, 0.0, turns[:2 * m])
    dist[2 * m] = np.where(drives, d, 0.0)
    rate_r, acc_r = _limits(dist, turns, kin)
    total_r, t1_r = profile_times(rate_r, acc_r)
    pick = np.zeros(n, dtype=np.int64)
    if m == 2:
        pick = (total_r[1] + total_r[3] < total_r[0] + total_r[2]).astype(np.int64)
    cols = np.arange(n)
    rows = np.stack([pick, np.full(n, 2 * m), m + pick], axis=1)  # (n, 3): turn in, drive, turn out
    t_in, t_out = turns[pick, cols], turns[m + pick, cols]
    rate, acc, total, t1 = (x[rows, cols[:, None]] for x in (rate_r, acc_r, total_r, t1_r))
    h1 = a[:, 2] + t_in
    p0 = np.stack([a, np.column_stack([a[:, :2], h1]), np.column_stack([b[:, :2], h1])], axis=1)
    p1 = np.stack([p0[:, 1], p0[:, 2], np.column_stack([b[:, :2], h1 + t_out])], axis=1)
    p1[:, 1, :2] = np.where(drives[:, None], b[:, :2], a[:, :2])  # a move that does not drive stays put
    p0[:, 2, :2] = p1[:, 1, :2]
    p1[:, 2, :2] = p1[:, 1, :2]
    return p0, p1, rate, acc, total, t1


def move_times(a: np.ndarray, b: np.ndarray, kin: Kinematics) -> np.ndarray:
    """Travel time of each move ``a[i] -> b[i]``: the sum of its segments' profile times."""
    return _segments(a, b, kin)[4].sum(axis=1)


def _samples(total, t1, acc, extent):
    """Times (within a segment) that rows are put at, and the segments' counts of them (each ends at ``total``).

    An accelerating phase of ``t1`` is cut into steps ``h`` short enough that the
    chord of ``u(t) = acc t^2 / 2`` is within ``SAMPLE_TOL`` of it over a segment of
    ``extent`` metres (error ``acc * extent * h^2 / 8``); braking mirrors it, and
    the cruise between needs no rows inside.
    """
    moving = total > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        h = np.sqrt(8.0 * SAMPLE_TOL / (acc * extent))
        steps = np.where(moving & (t1 > 0), np.ceil(t1 / np.where(h > 0, h, 1.0) - 1e-9), 0).astype(np.int64)
    cruise = (total - 2.0 * t1) > 1e-12 * np.maximum(1.0, total)
    counts = np.where(moving, np.where(steps > 0, 2 * steps + cruise, 1), 0)
    owner, local = ragged(counts)
    n, c = steps[owner], cruise[owner].astype(np.int64)
    tot, ta = total[owner], t1[owner]
    acc_t = ta * (local + 1) / np.maximum(n, 1)  # local < n: accelerating
    dec_t = tot - ta + ta * (local - n - c + 1) / np.maximum(n, 1)  # after the cruise point
    t = np.where(n == 0, tot, np.where(local < n, acc_t, np.where(local < n + c, tot - ta, dec_t)))
    return t, counts, owner


def _u_of(t, total, t1, rate, acc):
    """Profile position ``u`` in [0, 1] at segment times ``t``."""
    with np.errstate(invalid="ignore"):
        peak = np.where(np.isfinite(acc), acc * t1, rate)
        lin = np.where(np.isfinite(acc), 0.5 * acc * t1 ** 2 + peak * (t - t1), t * rate)
        u = np.where(t < t1, 0.5 * acc * t ** 2, np.where(t > total - t1, 1.0 - 0.5 * acc * (total - t) ** 2, lin))
    return np.clip(np.where(t >= total, 1.0, u), 0.0, 1.0)


def move_pieces(a: np.ndarray, b: np.ndarray, kin: Kinematics) -> tuple:
    """The segments of moves ``a[i] -> b[i]`` that take time, with their rows: what a sweep needs.

    Returns
    -------
    move : ndarray
        ``(S,)``: the move each segment belongs to (moves in order, their segments in order).
    p0, p1 : ndarray
        ``(S, 3)``: where each segment starts and ends (headings unwrapped along the move).
    start : ndarray
        ``(S,)``: when each segment starts, since the move's departure.
    kptr, kt, ku : ndarray
        Segment ``k``'s rows are ``kptr[k]:kptr[k + 1]``: at times ``kt`` since the segment's
        start (0 first, its duration last) it is at profile position ``ku`` (0 first, 1 last),
        increasing; in between it moves straight.
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    p0, p1, rate, acc, total, t1 = _segments(a, b, kin)
    n, s = rate.shape
    d = np.hypot(p1[..., 0] - p0[..., 0], p1[..., 1] - p0[..., 1])
    extent = d + kin.radius * np.radians(np.abs(p1[..., 2] - p0[..., 2]))
    before = np.concatenate([np.zeros((n, 1)), np.cumsum(total, axis=1)[:, :-1]], axis=1)
    seg = np.flatnonzero(total.ravel() > 0)
    pick = lambda x: x.reshape(n * s, *x.shape[2:])[seg]  # noqa: E731
    total, t1, rate, acc = pick(total), pick(t1), pick(rate), pick(acc)
    t, counts, owner = _samples(total, t1, acc, pick(extent))
    u = _u_of(t, total[owner], t1[owner], rate[owner], acc[owner])
    kptr = np.concatenate([[0], np.cumsum(counts + 1)])
    at = kptr[owner] + 1 + np.arange(len(t)) - (np.cumsum(counts) - counts)[owner]
    kt, ku = np.zeros(kptr[-1]), np.zeros(kptr[-1])
    kt[at], ku[at] = t, u
    return seg // s, pick(p0), pick(p1), pick(before), kptr, kt, ku


def move_rows(a: np.ndarray, b: np.ndarray, kin: Kinematics) -> tuple:
    """Timed poses of moves ``a[i] -> b[i]``, interpolated straight between them, as ragged arrays.

    Returns
    -------
    ptr : ndarray
        Move ``i`` has rows ``ptr[i]:ptr[i + 1]``: the first at ``a[i]`` at time 0,
        the last at ``b[i]`` (heading unwrapped) at the move's travel time.
    t : ndarray
        Time of each row since the move's departure.
    poses : ndarray
        ``(N, 3)`` pose of each row.
    """
    a = np.atleast_2d(np.asarray(a, dtype=float))
    move, p0, p1, start, kptr, kt, ku = move_pieces(a, b, kin)
    seg, local = ragged(np.diff(kptr))
    later = local > 0  # a segment's first row is the one before it
    seg, kt, ku = seg[later], kt[later], ku[later]
    per_move = np.bincount(move[seg], minlength=len(a))
    ptr = np.concatenate([[0], np.cumsum(per_move + 1)])
    mv = move[seg]
    at = ptr[mv] + 1 + np.arange(len(seg)) - np.concatenate([[0], np.cumsum(per_move)])[mv]
    out_t, out_p = np.zeros(ptr[-1]), np.zeros((ptr[-1], 3))
    out_p[ptr[:-1]] = a
    out_t[at] = start[seg] + kt
    out_p[at] = p0[seg] + ku[:, None] * (p1[seg] - p0[seg])
    return ptr, out_t, out_p


def differential_valid(world, verts: np.ndarray, a: np.ndarray, b: np.ndarray, kin: Kinematics,
                       res_translation: float, res_rotation: float) -> np.ndarray:
    """Which differential moves ``a[i] -> b[i]`` keep the footprint valid in the static world throughout.

    The turns on the spot are checked as a roadmap's motions are
    (:meth:`StaticWorld.motions_valid`, through :meth:`StaticWorld.turns_valid`'s arcs of
    headings kept per position), the drive exactly (:meth:`StaticWorld.translations_valid`, its
    ends through the same arcs); the end poses are taken as valid.
    """
    p0, p1, rate, _ = move_segments(a, b, kin)
    ok = np.ones(len(p0), dtype=bool)
    for k in (0, 2):  # the turns
        todo = np.flatnonzero(ok & np.isfinite(rate[:, k]))
        if len(todo):
            ok[todo] = world.turns_valid(verts, p0[todo, k], p1[todo, k], res_translation, res_rotation)
    todo = np.flatnonzero(ok & np.isfinite(rate[:, 1]))
    if len(todo):  # the drive's ends (at the nodes' positions) in the arcs of headings the turns found
        ends = world.spot_poses_valid(verts, np.concatenate([p0[todo, 1], p1[todo, 1]]))
        ok[todo] = ends[:len(todo)] & ends[len(todo):]
        todo = todo[ok[todo]]
        ok[todo] = world.translations_valid(verts, p0[todo, 1], p1[todo, 1], ends_valid=True)
    return ok
