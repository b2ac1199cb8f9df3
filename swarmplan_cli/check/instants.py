"""The check at the sampled instants: each robot tested against the floor, the obstacles and the other robots
where the broad phase says they can meet.

The instants are every ``dt`` up to the last instant anything moves (``_sample_times``) plus every event (rows,
releases, footprint switches, obstacle knots). No body is placed at every instant: a pair of bodies is sampled
only in the windows the broad phase (``broad``) gives it, at the ``dt`` instants and the events of the two (a
robot alone: its own). Before exact shapely tests, pairs are sorted out in numpy: centres farther apart than the
sum of the circumradii surely miss, centres closer than the sum of the inner radii (largest discs about the body
origins inside the polygons) surely touch; a run of instants at which neither body changes is tested once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from ..geometry import shape_vertices
from .findings import _blamed, _Findings
from .plan_format import _RobotPlan
from .poses import _place
from .report import Violation
from .rules import _check_footprints, _check_rows, _check_stops, _expected_footprints
from .tolerances import FLOOR_TOL
from .tracks import _ObstacleTrack, _RobotTrack, _State

#: a moving body's segments are cut at dt instants about this far apart (s) for the broad phase
PIECE_S = 1.0


def _sample_times(scenario, plans: list[_RobotPlan], dt: float):
    """``(times, grid, t_end)``: every ``dt`` on ``[0, t_end]`` and every event, and which of them are the dt
    instants.

    ``t_end`` is the last instant anything moves: the last trajectory row, release or footprint switch of any
    robot, or, while a moving obstacle has not settled, the horizon (the last row if later). After it every body
    is at rest, so the state at ``t_end`` (an instant) stands for every later one.
    """
    events = [np.concatenate([rp.rows[:, 0] for rp in plans]), np.array([rp.spec.release for rp in plans])]
    events += [np.array([fp[0] for fp in rp.footprints]) for rp in plans if rp.footprints]
    t_rob = max(float(np.max(p)) if len(p) else 0.0 for p in events)
    t_end = t_rob
    tracks = [_ObstacleTrack(ob, max(t_rob, float(scenario.time.horizon))) for ob in scenario.dynamic_obstacles]
    for tr in tracks:
        t_end = max(t_end, min(max(float(scenario.time.horizon), t_rob), tr.settle))
    n = int(math.floor(t_end / dt + 1e-9))
    grid = np.arange(n + 1) * dt
    grid = grid[grid <= t_end]
    parts = [grid, [t_end], *events] + [tr.motion.knots(0.0, t_end) for tr in tracks]
    t = np.unique(np.concatenate(parts))
    t = t[(t >= 0.0) & (t <= t_end)]
    is_grid = np.zeros(len(t), dtype=bool)
    is_grid[np.searchsorted(t, grid)] = True
    return t, is_grid, t_end


@dataclass
class _World:
    """What every check needs: the sampled instants, the tracks, the settings, the findings."""

    times: np.ndarray
    is_grid: np.ndarray
    t_end: float
    plans: list
    robots: list  # _RobotTrack per robot, plan order
    obstacles: list  # _ObstacleTrack per moving obstacle
    events: list  # per body (robots, then obstacles): sorted indices of its events among the instants
    margin: float
    width: float
    height: float
    out: _Findings

    def body(self, k: int):
        return self.robots[k] if k < len(self.robots) else self.obstacles[k - len(self.robots)]

    def local(self, first: np.ndarray, last: np.ndarray, bodies) -> tuple[np.ndarray, np.ndarray]:
        """Instants of windows ``first..last`` for ``bodies``: the dt ones, theirs and the windows' ends;
        ``(indices, window of each)``."""
        n = last - first + 1
        win = np.repeat(np.arange(len(first)), n)
        idx = np.repeat(first, n) + np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
        keep = self.is_grid[idx] | (idx == first[win]) | (idx == last[win])
        for b in bodies:
            ev = self.events[b]
            if len(ev):
                keep |= ev[np.minimum(np.searchsorted(ev, idx), len(ev) - 1)] == idx
        return idx[keep], win[keep]


def _build_world(scenario, plans: list[_RobotPlan], times, is_grid, t_end, out: _Findings) -> _World:
    """Every robot's rules, stops and footprints checked, and its track; the obstacles' tracks."""
    W, H = float(scenario.floor.width), float(scenario.floor.height)
    robots = []
    for rp in plans:
        _check_rows(rp, scenario, out)
        switches = _check_stops(rp, out)
        shapes, froms, which = _footprints_in_force(rp, switches, times, out)
        _check_footprints(rp, shapes, which, switches, times, out)
        robots.append(_RobotTrack(rp, shapes, froms, W, H))
    obstacles = [_ObstacleTrack(ob, t_end) for ob in scenario.dynamic_obstacles]
    events = []
    for tr in robots + obstacles:
        ev = tr.events[(tr.events >= 0) & (tr.events <= t_end)]
        events.append(np.searchsorted(times, ev))
    return _World(times, is_grid, t_end, plans, robots, obstacles, events, float(scenario.planner.margin), W, H, out)


def _footprints_in_force(rp: _RobotPlan, switches: list, times: np.ndarray, out: _Findings):
    """``(shapes, froms, which)``: the footprints, when each starts, and the one in force at each instant.

    The plan's declaration counts (the scenario shape before its first entry); a robot with legs whose plan
    declares none gets the scenario's sequence, and a violation.
    """
    declared = rp.footprints
    if not declared and rp.spec.legs and switches:
        out.violations.append(
            Violation(0.0, rp.spec.name, None, "footprint",
                      "the plan lists no footprints for a robot whose legs change its footprint; "
                      "checked with the footprints its scenario's legs give")
        )
        declared = _expected_footprints(rp.spec, switches)
    shapes = [rp.spec.shape] + [s for _, s in declared]
    froms = np.array([fp[0] for fp in declared])
    which = np.searchsorted(froms, times, side="right") if len(froms) else np.zeros(len(times), dtype=int)
    return shapes, froms, which


def _runs(states: list[_State], pick: np.ndarray) -> np.ndarray:
    """For positions ``pick`` (sorted), the position in ``pick`` of the first of each one's run of consecutive
    positions at which no state of ``states`` changes."""
    same = np.diff(pick) == 1
    for st in states:
        same &= np.all(st.poses[pick[1:]] == st.poses[pick[:-1]], axis=1) & (st.which[pick[1:]] == st.which[pick[:-1]])
        if st.scale is not None:
            same &= np.all(st.scale[pick[1:]] == st.scale[pick[:-1]], axis=1)
    starts = np.concatenate([[0], np.flatnonzero(~same) + 1])
    run_id = np.concatenate([[0], np.cumsum(~same)])
    return starts[run_id]


# --------------------------------------------------------------------------- static obstacles


def _static_polygons(scenario):
    """``(polygons, names)`` of the static obstacles (un-dilated); ``(None, [])`` without any."""
    if not scenario.static_obstacles:
        return None, []
    statics = np.empty(len(scenario.static_obstacles), dtype=object)
    statics[:] = [
        shapely.polygons(_place(shape_vertices(s.shape), np.asarray([s.pose], dtype=float))[0])
        for s in scenario.static_obstacles
    ]
    return statics, [s.name for s in scenario.static_obstacles]


def _robot_statics(w: _World, r: int, first, last, tree, statics, s_names, dilation: float):
    """Robot ``r`` against the static obstacles (``tree`` their STRtree) in its windows: contact a violation, the
    dilation band a note.

    Returns ``(indices, window, state, polygons)`` of its instants there, for the check between them.
    """
    tr = w.robots[r]
    idx, win = w.local(first, last, [r])
    st = tr.state(w.times[idx])
    rep = _runs([st], np.arange(len(idx)))
    uniq = np.unique(rep)
    polys = np.empty(len(idx), dtype=object)
    polys[uniq] = tr.polys_of(st, uniq)
    polys = polys[rep]
    ui, si = tree.query(polys[uniq], predicate="intersects")
    pos_of = np.searchsorted(uniq, rep)  # each instant's run, as a position in uniq
    seq = np.arange(len(idx)) + win  # consecutive for consecutive checked instants of one window
    _spread_static(w, tr.name, "collision", ui, si, None, pos_of, (idx, seq), polys, statics, s_names)
    if dilation > 0:
        ui, si = tree.query(polys[uniq], predicate="dwithin", distance=dilation)
        d = shapely.distance(polys[uniq[ui]], statics[si])
        keep = (d > 0) & (d < dilation - 1e-12)
        _spread_static(w, tr.name, dilation, ui[keep], si[keep], d[keep], pos_of, (idx, seq), polys, statics,
                       s_names)
    return idx, win, st, polys


def _spread_static(w, name, what, ui, si, d, pos_of, instants, polys, statics, s_names) -> None:
    """Hits of runs ``ui`` with statics ``si`` spread back to the instants of each run, reported per static."""
    idx, seq = instants
    for s in np.unique(si).tolist():
        runs = ui[si == s]
        at = np.flatnonzero(np.isin(pos_of, runs))
        if what == "collision":
            w.out.collision("static", name, s_names[s], idx[at], polys, at, statics, np.full(len(at), s), seq[at])
        else:
            dist = d[si == s][np.searchsorted(runs, pos_of[at])]
            w.out.close("dilation", name, s_names[s], idx[at], dist, what, seq[at])


# --------------------------------------------------------------------------- the floor


def _robot_floor(w: _World, r: int, first, last):
    """Robot ``r``'s room from the floor's walls in its windows; leaving by more than FLOOR_TOL a violation.

    Returns ``(indices, window, state, room)`` for the check between the instants.
    """
    tr = w.robots[r]
    idx, win = w.local(first, last, [r])
    st = tr.state(w.times[idx])
    room = tr.room_of(st)
    bad = np.flatnonzero(-room > FLOOR_TOL)
    seq = np.arange(len(idx)) + win
    w.out.valued_hit("floor", tr.name, None, idx[bad], -room[bad], "leaves the floor by up to {:.4g} m", seq[bad])
    return idx, win, st, room


# --------------------------------------------------------------------------- pairs of bodies


def _pair_instants(w: _World, a: int, b: int, first, last):
    """Bodies ``a < b`` (robot ``a``; robot or moving obstacle ``b``) at the instants of their windows: contact a
    violation, the margin a note. Returns what the check between the instants needs."""
    A, B = w.body(a), w.body(b)
    idx, win = w.local(first, last, [a, b])
    ts = w.times[idx]
    sa, sb = A.state(ts), B.state(ts)
    centre = np.hypot(sa.poses[:, 0] - sb.poses[:, 0], sa.poses[:, 1] - sb.poses[:, 1])
    names = _pair_names(w, a, b)
    cand = np.flatnonzero(centre <= sa.rad + sb.rad + w.margin + 1e-9)
    if not len(cand):
        return idx, win, sa, sb, centre, names
    rep = _runs([sa, sb], cand)  # positions in cand
    uniq, run_of = np.unique(rep, return_inverse=True)
    u = cand[uniq]
    pa, pb = A.polys_of(sa, u), B.polys_of(sb, u)
    # sure to touch when the inner discs overlap (an origin outside its polygon has none)
    sure = (centre[u] < (sa.inr[u] + sb.inr[u]) * (1 - 1e-9)) & (sa.inr[u] > 0) & (sb.inr[u] > 0)
    inter = sure.copy()
    inter[~sure] = shapely.intersects(pa[~sure], pb[~sure])
    hit = np.flatnonzero(inter[run_of])
    kind = "robot" if b < len(w.robots) else "dynamic"
    seq = np.arange(len(idx)) + win
    w.out.collision(kind, names[0], names[1], idx[cand[hit]], pa, run_of[hit], pb, run_of[hit], seq[cand[hit]])
    if w.margin > 0:
        dist = np.full(len(u), np.inf)
        dist[~inter] = shapely.distance(pa[~inter], pb[~inter])
        d = dist[run_of]
        close = np.flatnonzero(np.isfinite(d) & (d < w.margin - 1e-12))
        w.out.close("margin", names[0], names[1], idx[cand[close]], d[close], w.margin, seq[cand[close]])
    return idx, win, sa, sb, centre, names


def _pair_names(w: _World, a: int, b: int) -> tuple[str, str]:
    """``(reported robot, other)``: for two robots the one blamed (``findings._blamed``) first."""
    if b >= len(w.robots):
        return w.robots[a].name, w.body(b).name
    culprit, victim = _blamed(w.plans, a, b)
    return w.robots[culprit].name, w.robots[victim].name
