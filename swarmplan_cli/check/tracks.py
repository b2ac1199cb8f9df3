"""Bodies through time for the validator: robots along their trajectory rows, moving obstacles along their motion.

A track is evaluated at any times on demand (no body is ever placed at every sampled instant of the plan), and
cut into segments: time spans with an axis-aligned box in x, y that holds the whole body during the span. The
broad phase (``broad``) pairs segments whose boxes meet; only those spans are sampled and tested exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from ..geometry import shape_vertices
from ..scenario import from_spec
from .poses import _floor_room, _inner_radius, _interp_rows, _place


@dataclass
class _State:
    """A track at some times: poses, footprint in force, scale, circumradius and inner radius at each."""

    ts: np.ndarray
    poses: np.ndarray  # (n, 3)
    which: np.ndarray  # (n,) footprint index
    scale: np.ndarray | None  # (n, 2) or None
    rad: np.ndarray  # (n,)
    inr: np.ndarray  # (n,)


class _Track:
    """Common part of robot and obstacle tracks."""

    name: str
    verts: list
    events: np.ndarray  # times at which the body changes its rate or footprint (sampled for its pairs)

    def polys(self, ts) -> np.ndarray:
        """Its polygons at times ``ts``."""
        return self.polys_of(self.state(np.asarray(ts, dtype=float)))

    def polys_of(self, st: _State, sel=None) -> np.ndarray:
        """Its polygons at the states ``st`` (those at ``sel`` only, when given)."""
        sel = np.arange(len(st.ts)) if sel is None else np.asarray(sel)
        out = np.empty(len(sel), dtype=object)
        which = st.which[sel]
        for k in np.unique(which):
            pick = which == k
            scale = None if st.scale is None else st.scale[sel[pick]]
            out[pick] = shapely.polygons(_place(self.verts[k], st.poses[sel[pick]], scale))
        return out


class _RobotTrack(_Track):
    """A robot along its trajectory rows (at its start when unplanned), with its footprints in force."""

    def __init__(self, rp, shapes: list, froms: np.ndarray, width: float, height: float):
        self.name = rp.spec.name
        self.rows = rp.rows if rp.solved else np.asarray([[0.0, *rp.spec.start]], dtype=float)
        self.froms = froms
        self.verts = [shape_vertices(sh) for sh in shapes]
        self.rad_k = np.array([float(np.max(np.hypot(v[:, 0], v[:, 1]))) for v in self.verts])
        self.inr_k = np.array([_inner_radius(v) for v in self.verts])
        self.width, self.height = width, height
        rows = self.rows
        self.travel = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(rows[:, 1]), np.diff(rows[:, 2])))])
        self.turn = np.concatenate([[0.0], np.cumsum(np.radians(np.abs(np.diff(rows[:, 3]))))])
        self.events = np.unique(np.concatenate([rows[:, 0], froms, [rp.spec.release]]))

    def _which(self, ts):
        return np.searchsorted(self.froms, ts, side="right") if len(self.froms) else np.zeros(len(ts), dtype=int)

    def state(self, ts) -> _State:
        """The robot at times ``ts``."""
        ts = np.asarray(ts, dtype=float)
        which = self._which(ts)
        return _State(ts, _interp_rows(self.rows, ts), which, None, self.rad_k[which], self.inr_k[which])

    def disp(self, t0, t1, st0: _State, st1: _State) -> np.ndarray:
        """How far any point of it moves at most within each ``[t0, t1]`` (its travel plus radius times turn)."""
        r = np.maximum(st0.rad, st1.rad)
        d = np.diff(np.interp(np.stack([t0, t1]), self.rows[:, 0], self.travel), axis=0)[0]
        d += r * np.diff(np.interp(np.stack([t0, t1]), self.rows[:, 0], self.turn), axis=0)[0]
        return np.maximum(d, 0.0)

    def room_of(self, st: _State) -> np.ndarray:
        """Its footprints' room from the floor's walls at the states ``st`` (negative: out by that much)."""
        out = np.empty(len(st.ts))
        for k in np.unique(st.which):
            pick = st.which == k
            out[pick] = _floor_room(_place(self.verts[k], st.poses[pick]), self.width, self.height)
        return out

    def room(self, ts) -> np.ndarray:
        """Its footprints' room from the floor's walls at times ``ts``."""
        return self.room_of(self.state(np.asarray(ts, dtype=float)))

    def segments(self, t_end: float, bounds: np.ndarray):
        """``(t0, t1, boxes)``: its row segments (moving ones cut at ``bounds``), its holds before the first row
        and after the last to ``t_end``, each with the box of its origin's path grown by its largest circumradius.

        The ends of a segment are its rows' poses (a row pair with equal times, a jump, gets a box over both),
        kept in ``self.ends`` (``(n, 3)`` poses at both ends) for :func:`_swept`.
        """
        rows = self.rows
        first, last = rows[:1], rows[-1:]
        q0 = np.concatenate([first, rows[:-1], last])
        q1 = np.concatenate([first, rows[1:], last])
        q0[0, 0], q1[-1, 0] = 0.0, max(t_end, float(last[0, 0]))
        keep = np.ones(len(q0), dtype=bool)  # zero-time row pairs are instants too, not empty holds
        keep[0], keep[-1] = q1[0, 0] > q0[0, 0], q1[-1, 0] > q0[-1, 0] or not keep[:-1].any()
        q0, q1 = q0[keep], q1[keep]
        moving = np.any(q0[:, 1:] != q1[:, 1:], axis=1)
        t0, t1, parent = _cut(q0[:, 0], q1[:, 0], moving, bounds)
        span = q1[parent, 0] - q0[parent, 0]
        f0 = np.where(span > 0, (t0 - q0[parent, 0]) / np.where(span > 0, span, 1.0), 0.0)[:, None]
        f1 = np.where(span > 0, (t1 - q0[parent, 0]) / np.where(span > 0, span, 1.0), 1.0)[:, None]
        e0 = q0[parent, 1:] + f0 * (q1[parent, 1:] - q0[parent, 1:])
        e1 = q0[parent, 1:] + f1 * (q1[parent, 1:] - q0[parent, 1:])
        self.ends = (e0, e1)
        r = float(self.rad_k.max())
        boxes = np.concatenate([np.minimum(e0[:, :2], e1[:, :2]) - r, np.maximum(e0[:, :2], e1[:, :2]) + r], axis=1)
        return t0, t1, boxes


class _ObstacleTrack(_Track):
    """A moving obstacle with its motion and scale."""

    def __init__(self, ob, t_end: float):
        self.name = ob.name
        self.motion = from_spec(ob.motion, ob.scale)
        self.verts = [shape_vertices(ob.shape)]
        v = self.verts[0]
        self.radius = float(np.max(np.hypot(v[:, 0], v[:, 1])))
        self.inner = _inner_radius(v)
        self.events = self.motion.knots(0.0, t_end)
        self.settle = max(self.motion.path.settles(), self.motion.scale.settles())

    def state(self, ts) -> _State:
        """The obstacle at times ``ts``."""
        ts = np.asarray(ts, dtype=float)
        pose, scale = self.motion.pose(ts), self.motion.scales(ts)
        v = self.verts[0]
        rad = np.max(np.hypot(v[None, :, 0] * scale[:, 0:1], v[None, :, 1] * scale[:, 1:2]), axis=1)
        return _State(ts, pose, np.zeros(len(ts), dtype=int), scale, rad, self.inner * np.min(scale, axis=1))

    def disp(self, t0, t1, st0=None, st1=None) -> np.ndarray:
        """How far any point of it moves at most within each ``[t0, t1]``."""
        return np.maximum(np.asarray(self.motion.max_displacement(t0, t1, self.radius), dtype=float), 0.0)

    def segments(self, t_end: float, bounds: np.ndarray):
        """``(t0, t1, boxes)``: pieces between ``bounds`` (one after it settles), each the box of the body at
        its start grown by how far any point of it moves within the piece."""
        inner = bounds[(bounds > 0) & (bounds < t_end)]
        inner = inner[: np.searchsorted(inner, self.settle, side="left") + 1]  # up to the first at or past it
        t = np.unique(np.concatenate([[0.0, t_end], inner]))
        t0, t1 = (t[:-1], t[1:]) if len(t) > 1 else (t, t)
        b = shapely.bounds(self.polys(t0))
        grow = self.disp(t0, t1)[:, None]
        return t0, t1, np.concatenate([b[:, :2] - grow, b[:, 2:] + grow], axis=1)


def _cut(t0: np.ndarray, t1: np.ndarray, moving: np.ndarray, bounds: np.ndarray):
    """Spans ``[t0, t1]`` that ``moving`` marks cut at the ``bounds`` inside them; the others kept whole.
    ``(starts, ends, span of each)``."""
    lo = np.searchsorted(bounds, t0, side="right")
    hi = np.searchsorted(bounds, t1, side="left")
    n = np.where(moving, np.maximum(hi - lo, 0), 0)
    if not n.any():
        return t0, t1, np.arange(len(t0))
    reps = n + 1
    seg = np.repeat(np.arange(len(t0)), reps)
    k = np.arange(int(reps.sum())) - np.repeat(np.cumsum(reps) - reps, reps)  # piece number in its span
    inner = bounds[np.minimum(lo[seg] + k, len(bounds) - 1)]
    starts = np.where(k == 0, t0[seg], bounds[np.minimum(lo[seg] + k - 1, len(bounds) - 1)])
    ends = np.where(k == n[seg], t1[seg], inner)
    return starts, ends, seg


def _swept(track: _RobotTrack, pick: np.ndarray, t0: np.ndarray, t1: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """A region holding the robot throughout its segments ``pick`` (indices into its last :meth:`segments`):
    the convex hull of its footprints at both ends when it only translates with one footprint (every intermediate
    footprint is a convex combination of the two), else the segment's box."""
    e0, e1 = track.ends[0][pick], track.ends[1][pick]
    out = shapely.box(boxes[:, 0], boxes[:, 1], boxes[:, 2], boxes[:, 3])
    w0, w1 = track._which(t0), track._which(t1)
    inside = np.searchsorted(track.froms, t1, side="left") - np.searchsorted(track.froms, t0, side="right")
    hull = (e0[:, 2] == e1[:, 2]) & (w0 == w1) & (inside <= 0)
    if hull.any():
        pick = np.flatnonzero(hull)
        s0 = _State(t0[pick], e0[pick], w0[pick], None, track.rad_k[w0[pick]], track.inr_k[w0[pick]])
        s1 = _State(t1[pick], e1[pick], w1[pick], None, track.rad_k[w1[pick]], track.inr_k[w1[pick]])
        both = shapely.multipolygons(np.stack([track.polys_of(s0), track.polys_of(s1)], axis=1))
        out[pick] = shapely.convex_hull(both)
    return out
