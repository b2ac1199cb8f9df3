"""q(t): pose and scale of an entity over time, evaluated at arrays of times.

One type, :class:`Motion`, serves moving obstacles (waypoints, circles, scale
keyframes) and planned robots (their trajectories are waypoint lists). Besides
the pose it gives cumulative travel, turn and scale change, from which a bound
on how far any point of the body moves between two times follows; the safe
interval code uses that bound to make sampled steps conservative.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..util import ragged

INF = float("inf")
TRAVEL_CUT = 1.0  # a piece cut by travel moves at most this many steps at the top rate (see Motion._cut_by_travel)
# and lasts at most this many steps (inf: no bound). Measured (docs/design/safety.md, 'Accelerated bodies cut by
# travel'): 1 keeps the pieces of a step (only the knots' cuts go) and saves little; inf saves the most
TRAVEL_SPAN = float("inf")

__all__ = ["Motion", "PathMotion", "CircleMotionQ", "ScaleProfile", "from_spec", "stationary"]


class _Profile:
    """Piecewise-linear values over knot times, held outside, optionally repeating."""

    def __init__(self, times, values, repeat: bool = False):
        self.times = np.asarray(times, dtype=float)
        self.values = np.atleast_2d(np.asarray(values, dtype=float))
        if self.values.shape[0] != len(self.times):
            self.values = self.values.T
        self.repeat = bool(repeat) and len(self.times) > 1
        self.period = float(self.times[-1] - self.times[0]) if len(self.times) > 1 else 0.0
        steps = np.diff(self.values, axis=0)
        self._seg_len = np.hypot.reduce(steps, axis=1) if len(steps) else np.zeros(0)
        self._cum = np.concatenate([[0.0], np.cumsum(self._seg_len)])

    def _local(self, t):
        t = np.asarray(t, dtype=float)
        if not self.repeat:
            return t, np.zeros_like(t)
        rel = np.maximum(t - self.times[0], 0.0)
        laps = np.floor(rel / self.period)
        return self.times[0] + rel - laps * self.period, laps

    def value(self, t) -> np.ndarray:
        tl, _ = self._local(t)
        return np.stack([np.interp(tl, self.times, self.values[:, k]) for k in range(self.values.shape[1])], axis=-1)

    def cumulative(self, t) -> np.ndarray:
        """Length of the path the values have travelled (Euclidean norm) from the first knot to t."""
        tl, laps = self._local(t)
        return np.interp(tl, self.times, self._cum) + laps * self._cum[-1]

    def knots(self, t0: float, t1: float) -> np.ndarray:
        if not self.repeat:
            k = self.times
        else:
            n0 = max(int(np.floor((t0 - self.times[0]) / self.period)), 0)
            n1 = max(int(np.ceil((t1 - self.times[0]) / self.period)), 0)
            laps = np.arange(n0, n1 + 1)[:, None] * self.period
            k = (self.times[None, :] + laps).ravel()
        return k[(k > t0) & (k < t1)]


class ScaleProfile:
    """Scale keyframes ``(t, [sx, sy])``; constant 1 when there are none."""

    def __init__(self, times=None, values=None):
        if times is None or len(times) == 0:
            times, values = [0.0], [[1.0, 1.0]]
        self._p = _Profile(times, values)
        self.max_scale = float(np.max(self._p.values))
        self.constant = bool(np.all(self._p.values == self._p.values[0]))

    def __call__(self, t) -> np.ndarray:
        return self._p.value(t)

    def cumulative(self, t) -> np.ndarray:
        return self._p.cumulative(t)

    def knots(self, t0, t1):
        return self._p.knots(t0, t1)

    def settles(self) -> float:
        """The time of the last keyframe, after which the scale is held."""
        return float(self._p.times[-1])


class PathMotion:
    """Waypoints ``(t, x, y, theta_deg)``, linear between them, held outside, optional repeat."""

    def __init__(self, times, poses, repeat: bool = False):
        poses = np.asarray(poses, dtype=float).reshape(-1, 3)
        self._xy = _Profile(times, poses[:, :2], repeat)
        self._th = _Profile(times, np.radians(poses[:, 2:3]), repeat)

    def pose(self, t) -> np.ndarray:
        xy = self._xy.value(t)
        th = np.degrees(self._th.value(t))
        return np.concatenate([xy, th], axis=-1)

    def travel(self, t):
        return self._xy.cumulative(t)

    def turn(self, t):
        return self._th.cumulative(t)

    def knots(self, t0, t1):
        return self._xy.knots(t0, t1)

    def settles(self) -> float:
        """The time after which the path no longer changes (inf for a looping one)."""
        return INF if self._xy.repeat else float(self._xy.times[-1])

    def repeats(self):
        """``(t_start, period)`` of a looping path, else None."""
        return (float(self._xy.times[0]), self._xy.period) if self._xy.repeat and self._xy.period > 0 else None


class CircleMotionQ:
    """Body origin on a circle: ``center + radius (cos phi, sin phi)``, ``phi = phase ± 360 t / period``."""

    def __init__(self, center, radius, period, phase=0.0, clockwise=False, heading="tangent", theta=0.0):
        self.center = np.asarray(center, dtype=float)
        self.radius = float(radius)
        self.period = float(period)
        self.phase = float(phase)
        self.sign = -1.0 if clockwise else 1.0
        self.tangent = heading == "tangent"
        self.theta = float(theta)

    def _phi(self, t):
        return self.phase + self.sign * 360.0 * np.asarray(t, dtype=float) / self.period

    def pose(self, t) -> np.ndarray:
        phi = self._phi(t)
        r = np.radians(phi)
        x = self.center[0] + self.radius * np.cos(r)
        y = self.center[1] + self.radius * np.sin(r)
        th = phi + self.sign * 90.0 if self.tangent else np.full_like(phi, self.theta)
        return np.stack([x, y, th], axis=-1)

    def travel(self, t):
        return 2.0 * np.pi * self.radius * np.asarray(t, dtype=float) / self.period

    def turn(self, t):
        t = np.asarray(t, dtype=float)
        return 2.0 * np.pi * t / self.period if self.tangent else np.zeros_like(t)

    def knots(self, t0, t1):
        return np.zeros(0)

    def settles(self) -> float:
        """A circle never stops."""
        return INF

    def repeats(self):
        """``(0, period)``: a circle repeats itself every turn."""
        return (0.0, self.period) if self.period > 0 else None


@dataclass(frozen=True)
class Motion:
    """Pose and scale over time of one body.

    Parameters
    ----------
    path : PathMotion or CircleMotionQ
        Where the body origin is and which way it faces.
    scale : ScaleProfile
        Scale along the body axes, about the body origin.
    """

    path: object
    scale: ScaleProfile = field(default_factory=ScaleProfile)
    # pieces cut by how far the body moves, not by time (see :meth:`pieces`): for a path of many rows that
    # slows down and speeds up (an accelerated robot's plan), whose knots need no pieces of their own
    by_travel: bool = False

    def pose(self, t) -> np.ndarray:
        """``(T, 3)`` poses ``[x, y, theta_deg]`` at times ``t``."""
        return self.path.pose(np.atleast_1d(np.asarray(t, dtype=float)))

    def scales(self, t) -> np.ndarray:
        """``(T, 2)`` scale factors at times ``t``."""
        return self.scale(np.atleast_1d(np.asarray(t, dtype=float)))

    def knots(self, t0: float, t1: float) -> np.ndarray:
        """Times in ``(t0, t1)`` where the motion changes its rate."""
        return np.union1d(self.path.knots(t0, t1), self.scale.knots(t0, t1))

    def max_displacement(self, ta, tb, body_radius: float) -> np.ndarray:
        """Upper bound on how far any point of the body moves within ``[ta, tb]``.

        Uses |dp| <= |dc| + |dtheta| * s_max * R + |ds| * R for a point at
        body radius at most R (c the origin, s the scale).
        """
        ta = np.asarray(ta, dtype=float)
        tb = np.asarray(tb, dtype=float)
        travel = self.path.travel(tb) - self.path.travel(ta)
        turn = self.path.turn(tb) - self.path.turn(ta)
        grow = self.scale.cumulative(tb) - self.scale.cumulative(ta)
        return travel + body_radius * (self.scale.max_scale * turn + grow)

    def period(self):
        """``(t_start, period)`` when the body repeats itself every ``period`` s from ``t_start`` on, else None."""
        # a changing scale is held after its last keyframe: the body does not repeat
        return self.path.repeats() if self.scale.constant else None

    def _cut(self, ta: float, tb: float, step: float, body_radius: float):
        """Piece ends on ``[ta, tb]``: at most ``step`` long, broken at knots, still runs merged."""
        n = max(int(np.ceil((tb - ta) / step - 1e-9)), 1)
        # once the body has settled, every piece would be still and merged: the grid stops there (the
        # points before are the ones np.linspace(ta, tb, n + 1) gives)
        settle = max(self.path.settles(), self.scale.settles())
        if ta < settle < tb:
            dt = (tb - ta) / n
            m = min(int(np.floor((settle - ta) / dt)) + 1, n)
            grid = np.union1d(np.concatenate([np.arange(m) * dt + ta, [settle, tb]]), self.knots(ta, tb))
        else:
            grid = np.union1d(np.linspace(ta, tb, n + 1), self.knots(ta, tb))
        t0, t1 = grid[:-1], grid[1:]
        still = self.max_displacement(t0, t1, body_radius) <= 1e-12
        keep = np.ones(len(grid), dtype=bool)
        keep[1:-1] = ~(still[:-1] & still[1:])
        grid = grid[keep]
        return grid[:-1], grid[1:]

    def _reach(self, t, body_radius: float) -> np.ndarray:
        """How far a point of the body may have moved from time 0 to ``t`` (the sum :meth:`max_displacement`
        bounds a span by, taken from 0): non-decreasing, piecewise linear between knots."""
        t = np.asarray(t, dtype=float)
        return self.path.travel(t) + body_radius * (self.scale.max_scale * self.path.turn(t) + self.scale.cumulative(t))

    def _cut_by_travel(self, ta: float, tb: float, step: float, body_radius: float):
        """Piece ends on ``[ta, tb]`` such that a point of the body moves at most ``step`` times the body's
        fastest rate within each, and each stretch at rest is one piece.

        A piece may hold knots (rows): the bound of :meth:`max_displacement` holds across them. So an
        accelerated move gives pieces as far apart as a move at its top rate does, however many rows its
        profile has, and none that is shorter for a knot.
        """
        settle = max(self.path.settles(), self.scale.settles())
        knots = np.union1d([ta, tb], self.knots(ta, tb))
        if ta < settle < tb:
            knots = np.union1d(knots, [settle])
        reach = self._reach(knots, body_radius)
        dr, dt = np.diff(reach), np.diff(knots)
        moving = dr > 1e-12
        if not np.any(moving):
            return np.array([ta]), np.array([tb])
        budget = TRAVEL_CUT * step * float(np.max(dr[moving] / np.maximum(dt[moving], 1e-300)))
        # stretches of consecutive moving spans, and their ends
        edge = np.diff(np.concatenate([[False], moving, [False]]).astype(np.int8))
        first, last = np.flatnonzero(edge == 1), np.flatnonzero(edge == -1)  # spans first..last-1 move
        grid = [knots[[0, -1]], knots[first], knots[last]]
        for i, j in zip(first.tolist(), last.tolist()):
            r, k = reach[i:j + 1], knots[i:j + 1]
            n = max(int(np.ceil((r[-1] - r[0]) / budget - 1e-9)), 1)
            if n > 1:
                grid.append(np.interp(r[0] + (r[-1] - r[0]) * np.arange(1, n) / n, r, k))  # r rises strictly
        grid = np.unique(np.concatenate(grid))
        if np.isfinite(TRAVEL_SPAN):  # moving pieces no longer than TRAVEL_SPAN steps either
            t0, t1 = grid[:-1], grid[1:]
            still = self.max_displacement(t0, t1, body_radius) <= 1e-12
            n = np.where(still, 1, np.maximum(np.ceil((t1 - t0) / (TRAVEL_SPAN * step) - 1e-9), 1)).astype(np.int64)
            if np.any(n > 1):
                owner, local = ragged(n)
                grid = np.append(t0[owner] + (t1 - t0)[owner] * local / n[owner], grid[-1])
        return grid[:-1], grid[1:]

    def _centres(self, t0, t1, body_radius: float) -> np.ndarray:
        """The time in each piece the body is placed at: its midpoint, or (cut by travel) where the body is
        halfway through the piece's reach, so that its pad is half of what the piece moves."""
        t0, t1 = np.asarray(t0, dtype=float), np.asarray(t1, dtype=float)
        tm = 0.5 * (t0 + t1)
        if not self.by_travel or not len(t0):
            return tm
        knots = np.union1d(np.concatenate([t0, t1]), self.knots(float(t0[0]), float(t1[-1])))
        knots = knots[np.isfinite(knots)]
        reach = self._reach(knots, body_radius)
        r0, r1 = self._reach(t0, body_radius), self._reach(np.minimum(t1, knots[-1]), body_radius)
        # reach is non-decreasing: the first time it is halfway (np.interp takes the last of equal values)
        at = np.searchsorted(reach, 0.5 * (r0 + r1), side="left")
        at = np.clip(at, 1, len(knots) - 1)
        ka, kb, ra, rb = knots[at - 1], knots[at], reach[at - 1], reach[at]
        with np.errstate(invalid="ignore", divide="ignore"):
            mid = np.where(rb > ra, ka + (0.5 * (r0 + r1) - ra) / (rb - ra) * (kb - ka), ka)
        keep = (r1 - r0 > 1e-12) & np.isfinite(t1)
        return np.where(keep, np.clip(mid, t0, t1), tm)

    def pieces(self, horizon: float, step: float, body_radius: float):
        """Cut ``[0, horizon]`` into pieces with a conservative sweep bound each.

        Pieces last at most ``step`` and break at every knot; consecutive pieces
        in which nothing moves are merged into one. For each piece the body at
        the midpoint pose, grown by ``pad``, contains the body at every instant
        of the piece. A body that repeats itself (see :meth:`period`) is cut
        into laps of identical pieces, so that their geometry can be shared.

        With ``by_travel`` (and no repeat), pieces are cut by how far the body
        moves instead (:meth:`_cut_by_travel`: no point moves more within one
        than the fastest point of the body does in ``step``), and the body is
        placed where it is halfway through each piece's motion: a pad is then at
        most what a piece of ``step`` at the top rate has, whatever the speed
        profile.

        Returns
        -------
        t0, t1, mid_pose, mid_scale, pad : numpy.ndarray
        base : numpy.ndarray
            Index of the piece whose pose, scale and pad this one repeats
            (its own index for the first of each kind).
        """
        rep = self.period()
        if self.by_travel and rep is None:
            t0, t1 = self._cut_by_travel(0.0, horizon, step, body_radius)
            k0, k1, base = t0, t1, np.arange(len(t0))
        elif rep is None or rep[0] + rep[1] >= horizon:
            t0, t1 = self._cut(0.0, horizon, step, body_radius)
            k0, k1, base = t0, t1, np.arange(len(t0))
        else:
            ts, per = rep
            h0, h1 = self._cut(0.0, ts, step, body_radius) if ts > 0 else (np.zeros(0), np.zeros(0))
            l0, l1 = self._cut(ts, ts + per, step, body_radius)
            # one lap more than the horizon needs, so the last piece reaches it; each piece ends where the
            # next one starts, computed the same way, so that no instant falls between two laps
            laps = int(np.ceil((horizon - ts) / per)) + 1
            starts = (ts + np.repeat(np.arange(laps + 1) * per, len(l0)) + np.tile(l0 - ts, laps + 1))
            c0, c1 = starts[:-len(l0)], starts[1:len(starts) - len(l0) + 1]
            keep = c0 < horizon
            t0 = np.concatenate([h0, c0[keep]])
            t1 = np.concatenate([h1, np.minimum(c1[keep], horizon)])
            base = np.concatenate([np.arange(len(h0)), len(h0) + np.tile(np.arange(len(l0)), laps)[keep]])
            k0, k1 = np.concatenate([h0, l0]), np.concatenate([h1, l1])
        # pose, scale and pad of each kind of piece, from the whole piece (before any cut at the horizon)
        tm = self._centres(k0, k1, body_radius)
        pad = np.maximum(self.max_displacement(k0, tm, body_radius), self.max_displacement(tm, k1, body_radius))
        pose, scale = self.pose(tm), self.scales(tm)
        return t0, t1, pose[base], scale[base], pad[base], base


def stationary(pose) -> Motion:
    """A body that never moves."""
    return Motion(PathMotion([0.0], [pose]))


def from_spec(motion, scale=None) -> Motion:
    """Build a :class:`Motion` from scenario ``motion`` and ``scale`` models."""
    if motion.circle is not None:
        c = motion.circle
        path = CircleMotionQ(c.center, c.radius, c.period, c.phase, c.clockwise, c.heading, c.theta)
    else:
        wps = motion.waypoints
        path = PathMotion([w.t for w in wps], [w.pose for w in wps], motion.repeat)
    if scale:
        vals = [(k.value, k.value) if isinstance(k.value, (int, float)) else k.value for k in scale]
        prof = ScaleProfile([k.t for k in scale], vals)
    else:
        prof = ScaleProfile()
    return Motion(path, prof)
