"""The check between the sampled instants: contacts that last less than the sampling step.

Between two checked instants, bodies could still meet for less than ``dt``. Each pair (and each robot with the
floor and the static obstacles) is cleared for an interval when its distances at both ends add up to more than
the most its points can move in it (from the trajectory rows, and the obstacles' motions); the intervals that
are not cleared so are walked by conservative advancement (steps no longer than the distance over that speed
bound), so a contact between the instants is found and reported too.
"""

from __future__ import annotations

import numpy as np
import shapely

from .report import Note, Violation
from .tolerances import FLOOR_TOL

CONTACT_TOL = 1e-9  # m: bodies this close between the checked instants count as touching
ADVANCE_STEPS = 200  # conservative-advancement steps per interval before the rest of it is sampled finely
FINE_SAMPLES = 256  # instants over the rest of an interval not cleared by advancing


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


class _Between:
    """The intervals between the checked instants, walked pair by pair; contacts and doubts kept per key."""

    def __init__(self):
        self.found: dict = {}  # (kind, robot, other) -> [first time, intervals]
        self.unsure: dict = {}  # (kind, robot, other) -> [first time, closest distance, intervals]

    def check(self, kind, robot, other, t0, t1, budget, distance, d0, d1, switch) -> None:
        """Intervals ``[t0, t1]`` with end distances ``d0``, ``d1`` and the bodies' joint displacement
        ``budget``; ``distance(t)`` is their distance at times ``t``. One whose end shows a new footprint
        (``switch``) says nothing of the old one until then, and is walked."""
        # touching ends are reported already
        risky = (d0 > CONTACT_TOL) & (d1 > CONTACT_TOL) & ((d0 + d1 <= budget) | switch)
        if not risky.any():
            return
        t0, t1 = t0[risky], t1[risky]
        speed = budget[risky] / np.maximum(t1 - t0, 1e-300)
        hits, left = _advance(t0, t1, speed, lambda i, t: distance(t))
        if hits:
            entry = self.found.setdefault((kind, robot, other), [np.inf, 0])
            entry[0] = min(entry[0], min(h[1] for h in hits))
            entry[1] += len(hits)
        if left:
            entry = self.unsure.setdefault((kind, robot, other), [np.inf, np.inf, 0])
            entry[0] = min(entry[0], min(x[1] for x in left))
            entry[1] = min(entry[1], min(x[2] for x in left))
            entry[2] += len(left)

    def floor(self, tr, win, st, room) -> None:
        """The floor: the footprint's room from the walls, less the tolerance the instants allow, so that only
        leaving the floor by more is a contact."""
        k = np.flatnonzero(win[1:] == win[:-1])
        if not len(k):
            return
        t0, t1 = st.ts[k], st.ts[k + 1]
        budget = tr.disp(t0, t1, _at(st, k), _at(st, k + 1))
        room = room + FLOOR_TOL + CONTACT_TOL
        self.check("floor", tr.name, None, t0, t1, budget, lambda t: tr.room(t) + FLOOR_TOL + CONTACT_TOL,
                   room[k], room[k + 1], st.which[k] != st.which[k + 1])

    def statics(self, tr, win, st, polys, tree, statics, static_names) -> None:
        """Static obstacles near the footprint at the ends of the intervals in which it moves: standing still, it
        cannot come to touch what it did not touch at an instant."""
        k = np.flatnonzero(win[1:] == win[:-1])
        t0, t1 = st.ts[k], st.ts[k + 1]
        switch = st.which[k] != st.which[k + 1]
        budget = tr.disp(t0, t1, _at(st, k), _at(st, k + 1))
        moving = (budget > 0.0) | switch
        k, t0, t1, budget, switch = k[moving], t0[moving], t1[moving], budget[moving], switch[moving]
        if not len(k):
            return
        # intervals and statics within the interval's budget of the footprint at its start
        ki, si = tree.query(polys[k], predicate="dwithin", distance=float(np.max(budget)) + 1e-9)
        if not len(ki):
            return
        d0 = shapely.distance(polys[k[ki]], statics[si])
        d1 = shapely.distance(polys[k[ki] + 1], statics[si])
        b = budget[ki]
        risky = (d0 > CONTACT_TOL) & (d1 > CONTACT_TOL) & ((d0 + d1 <= b) | switch[ki])
        for s in np.unique(si[risky]).tolist():
            m = si == s
            self.check("static", tr.name, static_names[s], t0[ki[m]], t1[ki[m]], b[m],
                       lambda t, s=s: shapely.distance(tr.polys(t), statics[s]), d0[m], d1[m], switch[ki[m]])

    def pair(self, kind, names, A, B, win, sa, sb, centre) -> None:
        """Two bodies over the intervals of their windows: cleared by their circumcircles, then by their
        distances at both ends, the rest walked."""
        k = np.flatnonzero(win[1:] == win[:-1])
        if not len(k):
            return
        t0, t1 = sa.ts[k], sa.ts[k + 1]
        ra, rb = np.maximum(sa.rad[k], sa.rad[k + 1]), np.maximum(sb.rad[k], sb.rad[k + 1])
        gap = np.minimum(centre[k], centre[k + 1]) - ra - rb  # lower bounds of the distance
        budget = A.disp(t0, t1, _at(sa, k), _at(sa, k + 1)) + B.disp(t0, t1, _at(sb, k), _at(sb, k + 1))
        if kind == "robot":
            budget = np.minimum(budget, _relative(sa, sb, k))
        switch = (sa.which[k] != sa.which[k + 1]) | (sb.which[k] != sb.which[k + 1])
        sel = (2.0 * gap <= budget) | (switch & (gap <= 0.0))
        if not sel.any():
            return
        k, t0, t1, budget, switch = k[sel], t0[sel], t1[sel], budget[sel], switch[sel]
        ends = np.union1d(k, k + 1)
        d = np.full(len(sa.ts), np.inf)
        d[ends] = shapely.distance(A.polys_of(sa, ends), B.polys_of(sb, ends))
        d0, d1 = d[k], d[k + 1]
        if kind == "robot":
            keep = ~_swept_apart(A, B, sa, sb, k, d0, d1, budget, switch)
            k, t0, t1, budget, switch, d0, d1 = k[keep], t0[keep], t1[keep], budget[keep], switch[keep], d0[keep], d1[keep]
        self.check(kind, names[0], names[1], t0, t1, budget, lambda t: shapely.distance(A.polys(t), B.polys(t)),
                   d0, d1, switch)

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


def _at(st, k):
    """The state ``st`` at positions ``k`` (what the tracks' ``disp`` reads: radii)."""
    return type(st)(st.ts[k], st.poses[k], st.which[k], None if st.scale is None else st.scale[k], st.rad[k],
                    st.inr[k])


def _relative(sa, sb, k) -> np.ndarray:
    """How far two robots move relative to each other within intervals ``k``, where neither turns (inf where
    one does).

    The instants of a pair include both robots' rows, so within an interval each moves linearly; two translating
    bodies' distance changes no faster than their relative offset ``pb - pa``, which then moves in a straight
    line: two robots driving side by side are cleared at once instead of walked.
    """
    still = (sa.poses[k, 2] == sa.poses[k + 1, 2]) & (sb.poses[k, 2] == sb.poses[k + 1, 2])
    q0 = sb.poses[k, :2] - sa.poses[k, :2]
    q1 = sb.poses[k + 1, :2] - sa.poses[k + 1, :2]
    return np.where(still, np.hypot(q1[:, 0] - q0[:, 0], q1[:, 1] - q0[:, 1]), np.inf)


def _swept_apart(A, B, sa, sb, k, d0, d1, budget, switch) -> np.ndarray:
    """Which intervals ``k`` of two robots are cleared by the region one sweeps relative to the other.

    Only for the intervals the end distances do not clear, where neither robot turns or switches footprint. In
    ``B``'s frame ``A`` translates in a straight line (both do, within an interval), so every footprint it takes
    is a convex combination of its two ends: the convex hull of those holds them all, and a hull clear of ``B``
    (by more than CONTACT_TOL) clears the interval. Two robots passing at a hair's breadth, which the walk would
    step through in steps of that breadth, are cleared at once.
    """
    out = np.zeros(len(k), dtype=bool)
    test = (d0 > CONTACT_TOL) & (d1 > CONTACT_TOL) & (d0 + d1 <= budget) & ~switch
    test &= (sa.poses[k, 2] == sa.poses[k + 1, 2]) & (sb.poses[k, 2] == sb.poses[k + 1, 2])
    if not test.any():
        return out
    kk = k[test]
    end = _at(sa, kk + 1)
    end.poses = end.poses.copy()
    end.poses[:, :2] -= sb.poses[kk + 1, :2] - sb.poses[kk, :2]  # A at the interval's end, in B's frame at its start
    end.which = sa.which[kk]
    both = shapely.multipolygons(np.stack([A.polys_of(_at(sa, kk)), A.polys_of(end)], axis=1))
    out[test] = shapely.distance(shapely.convex_hull(both), B.polys_of(_at(sb, kk))) > CONTACT_TOL
    return out
