"""The check between the sampled instants: contacts that last less than the sampling step.

Between two checked instants, bodies could still meet for less than ``dt``. Each pair (and each robot with the
floor and the static obstacles) is cleared for an interval when its distances at both ends add up to more than
the most its points can move in it (from the trajectory rows, and the obstacles' motions); the intervals that
are not cleared so are walked by conservative advancement (steps no longer than the distance over that speed
bound), so a contact between the instants is found and reported too.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import shapely

from ..geometry import shape_vertices
from .findings import _blamed
from .poses import _floor_room, _interp_rows, _place
from .report import Note, Violation
from .tolerances import FLOOR_TOL

CONTACT_TOL = 1e-9  # m: bodies this close between the checked instants count as touching
ADVANCE_STEPS = 200  # conservative-advancement steps per interval before the rest of it is sampled finely
FINE_SAMPLES = 256  # instants over the rest of an interval not cleared by advancing


@dataclass
class _Mover:
    """A body for the check between the checked instants: where it is at them, and where at any other."""

    name: str
    pos: np.ndarray  # (T, 2) body origin at the checked instants
    rad: np.ndarray  # (T - 1,) circumradius over each interval between two of them
    disp: np.ndarray  # (T - 1,) how far any point of the body moves at most within each interval
    samples: np.ndarray  # (T,) its polygons at the checked instants
    switch: np.ndarray  # (T - 1,) whether its footprint changes at the end of the interval (not at the instant)
    polys: object  # (times) -> shapely polygons there
    room: object = None  # (times) -> room from the floor's walls (robots), and
    room_at: np.ndarray | None = None  # (T,) that at the checked instants


class _RobotAt:
    """A robot at any time: its rows interpolated, the footprint in force placed there."""

    def __init__(self, rows: np.ndarray, froms: np.ndarray, verts: list, width: float, height: float):
        self.rows, self.froms, self.verts = rows, froms, verts
        self.width, self.height = width, height

    def _placed(self, ts, make):
        ts = np.asarray(ts, dtype=float)
        poses = _interp_rows(self.rows, ts)
        froms = self.froms
        which = np.searchsorted(froms, ts, side="right") if len(froms) else np.zeros(len(ts), dtype=int)
        out = np.empty(len(ts), dtype=object if make is None else float)
        for k in np.unique(which):
            sel = which == k
            at = _place(self.verts[k], poses[sel])
            out[sel] = shapely.polygons(at) if make is None else make(at)
        return out

    def polys(self, ts):
        """Its footprint polygons at times ``ts``."""
        return self._placed(ts, None)

    def room(self, ts):
        """Its footprints' room from the floor's walls at times ``ts``."""
        return self._placed(ts, self._room_of)

    def _room_of(self, at):
        return _floor_room(at, self.width, self.height)


def _robot_mover(rp, shapes, froms, which, times, pos, rad, samples, room_at, width, height) -> _Mover:
    """A robot along its trajectory rows (at its start when it was not planned), with its footprints in force."""
    rows = rp.rows if rp.solved else np.asarray([[0.0, *rp.spec.start]], dtype=float)
    at = _RobotAt(rows, froms, [shape_vertices(sh) for sh in shapes], width, height)

    # along a row segment the origin moves its travel and a point at radius R its travel plus R times the turn
    travel = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(rows[:, 1]), np.diff(rows[:, 2])))])
    turn = np.concatenate([[0.0], np.cumsum(np.radians(np.abs(np.diff(rows[:, 3]))))])
    r_int = np.maximum(rad[:-1], rad[1:])
    disp = np.diff(np.interp(times, rows[:, 0], travel)) + r_int * np.diff(np.interp(times, rows[:, 0], turn))
    return _Mover(rp.spec.name, pos, r_int, np.maximum(disp, 0.0), samples,
                  which[1:] != which[:-1], at.polys, at.room, room_at)


class _ObstacleAt:
    """A moving obstacle at any time, with its motion and scale."""

    def __init__(self, verts: np.ndarray, motion):
        self.verts, self.motion = verts, motion

    def polys(self, ts):
        """Its polygons at times ``ts``."""
        ts = np.asarray(ts, dtype=float)
        return shapely.polygons(_place(self.verts, self.motion.pose(ts), self.motion.scales(ts)))


def _obstacle_mover(name, verts, motion, times, opose, orad, samples) -> _Mover:
    """A moving obstacle with its motion and scale."""
    radius = float(np.max(np.hypot(verts[:, 0], verts[:, 1])))
    disp = motion.max_displacement(times[:-1], times[1:], radius)
    return _Mover(name, opose[:, :2], np.maximum(orad[:-1], orad[1:]), np.maximum(np.asarray(disp, float), 0.0),
                  samples, np.zeros(len(times) - 1, dtype=bool), _ObstacleAt(verts, motion).polys)


def _advance(t0, t1, speed, distance):
    """Conservative advancement over intervals ``[t0[k], t1[k]]``: from ``t0`` on, step by the distance between
    the bodies over ``speed[k]`` (a bound on how fast it can shrink), so no contact is stepped over.

    ``distance(k, t)`` gives the distances of intervals ``k`` at times ``t``. Returns ``(k, t, d)`` of the
    intervals where the bodies come within CONTACT_TOL (first time), and of those neither cleared nor found
    to touch after ADVANCE_STEPS steps and FINE_SAMPLES instants over the rest (``d`` their closest distance).
    """
    t = np.asarray(t0, dtype=float).copy()
    closest = np.full(len(t), np.inf)
    active = np.arange(len(t))
    hits = []
    for _ in range(ADVANCE_STEPS):
        if not len(active):
            break
        d = distance(active, t[active])
        closest[active] = np.minimum(closest[active], d)
        hit = d <= CONTACT_TOL
        hits.extend(zip(active[hit].tolist(), t[active[hit]].tolist(), d[hit].tolist()))
        # a floor on the step (1e-7 m of approach) keeps near misses from crawling
        t[active] += np.maximum(d, 1e-7) / np.maximum(speed[active], 1e-300)
        active = active[~hit & (t[active] < t1[active])]
    # left crawling (a bound far above the bodies' real approach, or a near miss): the rest of each interval
    # at FINE_SAMPLES instants
    unresolved = []
    if len(active):
        frac = np.linspace(0.0, 1.0, FINE_SAMPLES)
        ks = np.repeat(active, FINE_SAMPLES)
        ts = (t[active, None] + frac[None, :] * np.maximum(t1[active] - t[active], 0.0)[:, None]).ravel()
        d = distance(ks, ts).reshape(len(active), FINE_SAMPLES)
        first = np.argmax(d <= CONTACT_TOL, axis=1)
        hit = d[np.arange(len(active)), first] <= CONTACT_TOL
        hits.extend((int(k), float(ts.reshape(d.shape)[i, first[i]]), float(d[i, first[i]]))
                    for i, k in enumerate(active.tolist()) if hit[i])
        unresolved = [(int(k), float(t[k]), float(min(closest[k], d[i].min())))
                      for i, k in enumerate(active.tolist()) if not hit[i]]
    return hits, unresolved


def _check_between(times, robots, obstacles, plans, statics, static_names, width, height, out) -> None:
    """Contacts that fall between two checked instants, found by conservative advancement.

    Between two instants ``dt`` apart, bodies at distances ``d0`` and ``d1`` that move any of their points at
    most ``D`` (together) cannot meet when ``d0 + d1 > D``; the intervals where that does not hold are walked
    with steps no longer than the distance allows. Contacts found are violations of the same kinds as at the
    instants; an interval left unresolved (bodies within 1e-7 m for long) is a note.
    """
    if len(times) < 2:
        return
    walk = _Between(times)
    tree = shapely.STRtree(statics) if statics is not None and len(statics) else None
    for r, a in enumerate(robots):
        walk.floor(a)
        if tree is not None:
            walk.statics(a, tree, statics, static_names)
        walk.others(r, a, robots, obstacles, plans)
    walk.report(out)


class _Between:
    """The intervals between the checked instants, walked body by body; contacts and doubts kept per key."""

    def __init__(self, times: np.ndarray):
        self.times = times
        self.t0, self.t1 = times[:-1], times[1:]
        self.span = np.maximum(self.t1 - self.t0, 1e-300)
        self.found: dict = {}  # (kind, robot, other) -> [first time, intervals]
        self.unsure: dict = {}  # (kind, robot, other) -> [first time, closest distance, intervals]

    def check(self, kind, robot, other, ks, speed, distance, d0, d1, budget, switch) -> None:
        """Intervals ``ks`` (with end distances d0, d1 and the bodies' joint displacement ``budget``); one whose
        end shows a new footprint (``switch``) says nothing of the old one until then, and is walked."""
        # touching ends are reported already
        risky = (d0 > CONTACT_TOL) & (d1 > CONTACT_TOL) & ((d0 + d1 <= budget) | switch)
        ks = ks[risky]
        if not len(ks):
            return
        hits, left = _advance(self.t0[ks], self.t1[ks], speed[risky], lambda i, t: distance(ks[i], t))
        if hits:
            entry = self.found.setdefault((kind, robot, other), [np.inf, 0])
            entry[0] = min(entry[0], min(h[1] for h in hits))
            entry[1] += len(hits)
        if left:
            entry = self.unsure.setdefault((kind, robot, other), [np.inf, np.inf, 0])
            entry[0] = min(entry[0], min(x[1] for x in left))
            entry[1] = min(entry[1], min(x[2] for x in left))
            entry[2] += len(left)

    def floor(self, a: _Mover) -> None:
        """The floor: the footprint's room from the walls, less the tolerance the instants allow, so that only
        leaving the floor by more is a contact."""
        room = a.room_at + FLOOR_TOL + CONTACT_TOL
        ks = np.arange(len(self.t0))
        self.check("floor", a.name, None, ks, a.disp / self.span, functools.partial(_wall, a), room[:-1], room[1:],
                   a.disp, a.switch)

    def statics(self, a: _Mover, tree, statics, static_names) -> None:
        """Static obstacles near the footprint at an instant."""
        # only where it moves: standing still, it cannot come to touch what it did not touch at an instant
        moving = np.flatnonzero((a.disp > 0.0) | a.switch)
        here = a.samples
        near = np.union1d(moving, moving + 1)
        qi, si = tree.query(here[near], predicate="dwithin", distance=float(np.max(a.disp, initial=0.0)) + 1e-9)
        qi = near[qi]
        for s in np.unique(si).tolist():
            at = np.unique(qi[si == s])
            ks = np.intersect1d(np.concatenate([at, at - 1]), moving)
            ends = np.union1d(ks, ks + 1)
            d = np.full(len(self.times), np.inf)
            d[ends] = shapely.distance(here[ends], statics[s])
            self.check("static", a.name, static_names[s], ks, a.disp[ks] / self.span[ks],
                       functools.partial(_to_static, a, statics, s), d[ks], d[ks + 1], a.disp[ks], a.switch[ks])

    def others(self, r: int, a: _Mover, robots: list, obstacles: list, plans) -> None:
        """Moving obstacles, then the robots planned after robot ``r``."""
        others = [(ob, "dynamic", None) for ob in obstacles] + [(b, "robot", j) for j, b in enumerate(robots) if j > r]
        for b, kind, j in others:
            centre = np.hypot(a.pos[:, 0] - b.pos[:, 0], a.pos[:, 1] - b.pos[:, 1])
            gap = np.minimum(centre[:-1], centre[1:]) - a.rad - b.rad  # lower bounds of the distance
            budget = a.disp + b.disp
            ks = np.flatnonzero((2.0 * gap <= budget) | ((a.switch | b.switch) & (gap <= 0.0)))
            if not len(ks):
                continue
            ends = np.union1d(ks, ks + 1)
            d = np.full(len(self.times), np.inf)
            d[ends] = shapely.distance(a.samples[ends], b.samples[ends])
            robot, other = (robots[k].name for k in _blamed(plans, r, j)) if kind == "robot" else (a.name, b.name)
            self.check(kind, robot, other, ks, budget[ks] / self.span[ks], functools.partial(_apart, a, b),
                       d[ks], d[ks + 1], budget[ks], (a.switch | b.switch)[ks])

    def report(self, out) -> None:
        """Contacts found become violations, intervals left unresolved notes."""
        for (kind, robot, other), (t, n) in self.found.items():
            what = {"floor": "leaves the floor", "static": "touches", "dynamic": "touches", "robot": "touches"}[kind]
            out.violations.append(Violation(float(t), robot, other, kind,
                                            f"{what} between the checked instants, first at t={t:.6f}"
                                            f" ({n} interval{'s' if n != 1 else ''}; found by conservative"
                                            " advancement)"))
        for (kind, robot, other), (t, d, n) in self.unsure.items():
            out.notes.append(Note(float(t), robot, other, kind,
                                  f"stays within {d:.2g} m between the checked instants near t={t:.6f} and could"
                                  f" not be cleared ({n} interval{'s' if n != 1 else ''})"))


# Distance functions for _Between.check, ``(interval indices, times) -> distances`` (the indices are not needed).


def _wall(a: _Mover, ks, t):
    """Room from the floor's walls, less the tolerance the instants allow."""
    return a.room(t) + FLOOR_TOL + CONTACT_TOL


def _to_static(a: _Mover, statics, s: int, k, t):
    """Distance to static obstacle ``s``."""
    return shapely.distance(a.polys(t), statics[s])


def _apart(a: _Mover, b: _Mover, k, t):
    """Distance between two moving bodies."""
    return shapely.distance(a.polys(t), b.polys(t))
