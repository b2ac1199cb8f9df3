"""The check at the sampled instants: every robot placed at each, tested against the floor, the obstacles and
the other robots.

Work is vectorized over time: every robot's footprints at all sampled instants form one shapely array, moving
obstacles one array each. Before exact shapely tests, pairs are sorted out in numpy: centres farther apart than
the sum of the circumradii surely miss, centres closer than the sum of the inner radii (largest discs about the
body origins inside the polygons) surely touch; samples at which a robot stands still share one polygon and are
tested once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely

from ..geometry import shape_vertices
from ..scenario import from_spec
from .between import _obstacle_mover, _robot_mover
from .findings import _blamed, _Findings
from .plan_format import _RobotPlan
from .poses import _floor_room, _inner_radius, _interp_rows, _place
from .report import Violation
from .rules import _check_footprints, _check_rows, _check_stops, _expected_footprints
from .tolerances import FLOOR_TOL

#: refuse to build more placed footprints than this (memory guard)
MAX_FOOTPRINTS = 20_000_000


def _sample_times(scenario, plans: list[_RobotPlan], dt: float) -> np.ndarray:
    """Every ``dt`` on ``[0, horizon]`` (on to the last row if it is later and affordable), plus event times."""
    rows_t = np.concatenate([rp.rows[:, 0] for rp in plans])
    horizon = float(scenario.time.horizon)
    budget = MAX_FOOTPRINTS // max(len(plans), 1) - len(rows_t)
    t_end = max(horizon, float(rows_t.max()))
    n = max(int(math.ceil(t_end / dt - 1e-9)), 1)
    if n >= budget:
        t_end = horizon
        n = max(int(math.ceil(t_end / dt - 1e-9)), 1)
        if n >= budget:
            raise ValueError(f"{n} instants x {len(plans)} robots is too many footprints to check; use a larger dt")
    parts = [np.linspace(0.0, t_end, n + 1), rows_t]
    parts += [np.array([fp[0] for fp in rp.footprints]) for rp in plans if rp.footprints]
    parts.append(np.array([rp.spec.release for rp in plans]))
    for ob in scenario.dynamic_obstacles:
        parts.append(from_spec(ob.motion, ob.scale).knots(0.0, t_end))
    t = np.unique(np.concatenate(parts))
    return t[t >= 0.0]


# --------------------------------------------------------------------------- robots at every instant


@dataclass
class _Fleet:
    """Every robot at every sampled instant: poses, footprints, circumradii.

    Consecutive samples at which a robot keeps its pose and footprint share one polygon object; ``rep`` maps
    every flat index (robot * T + sample) to the first sample of its run, so exact tests of parked robots are
    done once per run and not once per sample.
    """

    times: np.ndarray
    names: list  # robot names, in plan order
    pos: np.ndarray  # (R, T, 2) body origins
    rad: np.ndarray  # (R, T) circumradius about the body origin (sure-miss filter)
    inr: np.ndarray  # (R, T) inner radius about the body origin (sure-hit filter)
    flat: np.ndarray  # (R * T,) footprint polygons, at robot * T + sample
    rep: np.ndarray  # (R * T,) flat index of the first sample of each one's run
    movers: list = field(default_factory=list)  # each robot's footprints at any instant, for the check between


def _place_fleet(scenario, plans: list[_RobotPlan], times: np.ndarray, out: _Findings) -> _Fleet:
    """Every robot placed at every instant, with its row rules, stops, floor and footprints checked on the way."""
    T, R = len(times), len(plans)
    fleet = _Fleet(times, [rp.spec.name for rp in plans], np.empty((R, T, 2)), np.empty((R, T)), np.empty((R, T)),
                   np.empty(R * T, dtype=object), np.empty(R * T, dtype=np.int64))
    W, H = float(scenario.floor.width), float(scenario.floor.height)
    for r, rp in enumerate(plans):
        _place_robot(r, rp, scenario, fleet, W, H, out)
    return fleet


def _place_robot(r: int, rp: _RobotPlan, scenario, fleet: _Fleet, W: float, H: float, out: _Findings) -> None:
    """Robot ``r``: its rules from the rows, its footprints at every instant and its mover; the floor checked."""
    times = fleet.times
    T = len(times)
    _check_rows(rp, scenario, out)
    switches = _check_stops(rp, out)
    if rp.solved:
        poses = _interp_rows(rp.rows, times)
    else:
        poses = np.broadcast_to(np.asarray(rp.spec.start, dtype=float), (T, 3))
    fleet.pos[r] = poses[:, :2]
    shapes, froms, which = _footprints_in_force(rp, switches, times, out)
    excess = _place_footprints(r, poses, shapes, which, fleet, W, H)
    fleet.movers.append(_robot_mover(rp, shapes, froms, which, times, fleet.pos[r], fleet.rad[r],
                                     fleet.flat[r * T : (r + 1) * T], -excess, W, H))
    bad = np.flatnonzero(excess > FLOOR_TOL)
    out.valued_hit("floor", rp.spec.name, None, bad, excess[bad], "leaves the floor by up to {:.4g} m")

    _check_footprints(rp, shapes, which, switches, times, out)


def _footprints_in_force(rp: _RobotPlan, switches: list, times: np.ndarray, out: _Findings):
    """``(shapes, froms, which)``: the footprints, when each starts, and the one in force at each instant.

    The plan's declaration counts (the scenario shape before its first entry); a robot with legs whose plan
    declares none gets the scenario's sequence, and a violation.
    """
    declared = rp.footprints
    if not declared and rp.spec.legs and switches:
        out.violations.append(
            Violation(0.0, rp.spec.name, None, "footprint",
                      "the plan lists no footprints for a robot with legs; checked with the scenario's")
        )
        declared = _expected_footprints(rp.spec, switches)
    shapes = [rp.spec.shape] + [s for _, s in declared]
    froms = np.array([fp[0] for fp in declared])
    which = np.searchsorted(froms, times, side="right") if len(froms) else np.zeros(len(times), dtype=int)
    return shapes, froms, which


def _place_footprints(r: int, poses, shapes: list, which, fleet: _Fleet, W: float, H: float) -> np.ndarray:
    """Robot ``r``'s polygons (one per run of equal pose and footprint), radii and run starts into ``fleet``;
    returns how far each sample's footprint is out of the floor (negative: inside by that much)."""
    T = len(fleet.times)
    same = np.all(poses[1:] == poses[:-1], axis=1) & (which[1:] == which[:-1])
    run_id = np.concatenate([[0], np.cumsum(~same)])
    starts = np.concatenate([[0], np.flatnonzero(~same) + 1])
    fleet.rep[r * T : (r + 1) * T] = r * T + starts[run_id]
    polys = np.empty(len(starts), dtype=object)
    excess_u = np.empty(len(starts))
    for k in np.unique(which):
        sel = np.flatnonzero(which[starts] == k)
        verts = shape_vertices(shapes[k])
        placed = _place(verts, poses[starts[sel]])
        polys[sel] = shapely.polygons(placed)
        excess_u[sel] = -_floor_room(placed, W, H)
        fleet.rad[r, which == k] = float(np.max(np.hypot(verts[:, 0], verts[:, 1])))
        fleet.inr[r, which == k] = _inner_radius(verts)
    fleet.flat[r * T : (r + 1) * T] = polys[run_id]
    return excess_u[run_id]


# --------------------------------------------------------------------------- static obstacles


def _check_statics(scenario, fleet: _Fleet, out: _Findings):
    """Static obstacles (un-dilated): contact is a violation, the dilation band a note.

    Returns ``(statics, names)``: the obstacles' polygons (None without any) and their names.
    """
    if not scenario.static_obstacles:
        return None, []
    T = len(fleet.times)
    dilation = float(scenario.planner.dilation)
    flat, rep, names = fleet.flat, fleet.rep, fleet.names
    statics = np.empty(len(scenario.static_obstacles), dtype=object)
    statics[:] = [
        shapely.polygons(_place(shape_vertices(s.shape), np.asarray([s.pose], dtype=float))[0])
        for s in scenario.static_obstacles
    ]
    s_names = [s.name for s in scenario.static_obstacles]
    tree = shapely.STRtree(statics)
    uniq = np.flatnonzero(rep == np.arange(len(rep)))  # run starts; each robot's sample 0 is one
    run_len = np.diff(np.append(uniq, len(rep)))

    ui, si = tree.query(flat[uniq], predicate="intersects")
    fi, si = _expand(uniq, run_len, ui, si)
    for r, s, p in _groups(fi, si, T):
        out.collision("static", names[r], s_names[s], fi[p] % T, flat, fi[p], statics, si[p])
    if dilation > 0:
        ui, si = tree.query(flat[uniq], predicate="dwithin", distance=dilation)
        d = shapely.distance(flat[uniq[ui]], statics[si])
        keep = (d > 0) & (d < dilation - 1e-12)
        fi, si, d = _expand(uniq, run_len, ui[keep], si[keep], d[keep])
        for r, s, p in _groups(fi, si, T):
            out.close("dilation", names[r], s_names[s], fi[p] % T, d[p], dilation)
    return statics, s_names


def _expand(uniq: np.ndarray, run_len: np.ndarray, u: np.ndarray, *values):
    """Per-run hits ``u`` (indices into the run starts ``uniq``) to per-sample flat indices (and repeated
    values)."""
    n = run_len[u]
    offset = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
    return (np.repeat(uniq[u], n) + offset, *(np.repeat(v, n) for v in values))


def _groups(flat_idx: np.ndarray, other_idx: np.ndarray, T: int):
    """Yield ``(robot, other, positions)`` for each (robot, other) pair among query hits.

    ``flat_idx`` indexes the flat robot-footprint array (``robot * T + sample``),
    ``other_idx`` the obstacle array; ``positions`` index both, sorted by sample.
    """
    if not len(flat_idx):
        return
    robot = flat_idx // T
    order = np.lexsort((flat_idx, other_idx, robot))
    key = robot[order] * (int(other_idx.max()) + 1) + other_idx[order]
    for seg in np.split(order, np.flatnonzero(np.diff(key)) + 1):
        yield int(robot[seg[0]]), int(other_idx[seg[0]]), seg


# --------------------------------------------------------------------------- moving obstacles


def _check_moving(scenario, fleet: _Fleet, out: _Findings) -> list:
    """Moving obstacles, placed with their motion and scale at every instant; returns their movers."""
    margin = float(scenario.planner.margin)
    return [_check_obstacle(ob, fleet, margin, out) for ob in scenario.dynamic_obstacles]


def _check_obstacle(ob, fleet: _Fleet, margin: float, out: _Findings):
    """One moving obstacle against every robot: contact is a violation, the margin a note."""
    times = fleet.times
    motion = from_spec(ob.motion, ob.scale)
    opose = motion.pose(times)
    oscale = motion.scales(times)
    verts = shape_vertices(ob.shape)
    opolys = shapely.polygons(_place(verts, opose, oscale))
    orad = np.max(np.hypot(verts[None, :, 0] * oscale[:, 0:1], verts[None, :, 1] * oscale[:, 1:2]), axis=1)
    oinr = _inner_radius(verts) * np.min(oscale, axis=1)
    mover = _obstacle_mover(ob.name, verts, motion, times, opose, orad, opolys)
    for r in range(len(fleet.names)):
        _robot_and_obstacle(r, ob.name, opose, orad, oinr, opolys, fleet, margin, out)
    return mover


def _robot_and_obstacle(r: int, ob_name: str, opose, orad, oinr, opolys, fleet: _Fleet, margin: float,
                        out: _Findings) -> None:
    """Robot ``r`` and one moving obstacle at the instants their circumcircles (and margin) meet."""
    T = len(fleet.times)
    pos, rad, inr, flat, names = fleet.pos, fleet.rad, fleet.inr, fleet.flat, fleet.names
    centre = np.hypot(pos[r, :, 0] - opose[:, 0], pos[r, :, 1] - opose[:, 1])
    cand = np.flatnonzero(centre <= rad[r] + orad + margin + 1e-9)
    if not len(cand):
        return
    fps = flat[r * T + cand]
    # sure to touch when the inner discs overlap (each a disc inside its body: an origin outside the
    # polygon has none)
    inter = (centre[cand] < (inr[r, cand] + oinr[cand]) * (1 - 1e-9)) & (inr[r, cand] > 0) & (oinr[cand] > 0)
    inter[~inter] = shapely.intersects(fps[~inter], opolys[cand][~inter])
    out.collision("dynamic", names[r], ob_name, cand[inter], flat, r * T + cand[inter], opolys, cand[inter])
    if margin > 0:
        rest = cand[~inter]
        dd = shapely.distance(flat[r * T + rest], opolys[rest])
        close = dd < margin - 1e-12
        out.close("margin", names[r], ob_name, rest[close], dd[close], margin)


# --------------------------------------------------------------------------- robot pairs


def _check_pairs(scenario, plans: list[_RobotPlan], fleet: _Fleet, out: _Findings) -> None:
    """Robot pairs: circumradius pre-filter in numpy, exact tests on candidates."""
    margin = float(scenario.planner.margin)
    for i in range(len(plans) - 1):
        _pairs_with(i, plans, fleet, margin, out)


def _pairs_with(i: int, plans: list[_RobotPlan], fleet: _Fleet, margin: float, out: _Findings) -> None:
    """Robot ``i`` and every robot after it in plan order."""
    T, R = len(fleet.times), len(plans)
    pos, rad, inr, flat, rep, names = fleet.pos, fleet.rad, fleet.inr, fleet.flat, fleet.rep, fleet.names
    d = np.hypot(pos[i + 1 :, :, 0] - pos[i, None, :, 0], pos[i + 1 :, :, 1] - pos[i, None, :, 1])
    cand_j, cand_t = np.nonzero(d <= rad[i, None, :] + rad[i + 1 :] + margin + 1e-9)
    if not len(cand_t):
        return
    d = d[cand_j, cand_t]
    cand_j = cand_j + i + 1
    fa = i * T + cand_t  # flat indices of both footprints
    fb = cand_j * T + cand_t
    # one exact test per distinct pair of polygons (parked robots repeat theirs), none
    # where the inner discs already overlap
    key = rep[fa] * (R * T) + rep[fb]
    ukey, first, inv = np.unique(key, return_index=True, return_inverse=True)
    ra, rb = inr[i, cand_t[first]], inr[cand_j[first], cand_t[first]]
    sure = (d[first] < (ra + rb) * (1 - 1e-9)) & (ra > 0) & (rb > 0)
    u_inter = sure.copy()
    test = first[~sure]
    u_inter[~sure] = shapely.intersects(flat[fa[test]], flat[fb[test]])
    inter = u_inter[inv]
    dist = None
    if margin > 0:
        u_dist = np.full(len(ukey), np.inf)
        test = first[~u_inter]
        u_dist[~u_inter] = shapely.distance(flat[fa[test]], flat[fb[test]])
        dist = u_dist[inv]
    cuts = np.flatnonzero(np.diff(cand_j)) + 1  # np.nonzero gives candidates grouped by j
    for seg in np.split(np.arange(len(cand_j)), cuts):
        j = int(cand_j[seg[0]])
        culprit, victim = _blamed(plans, i, j)
        hit = seg[inter[seg]]
        out.collision("robot", names[culprit], names[victim], cand_t[hit], flat, fa[hit], flat, fb[hit])
        if dist is not None:
            close = seg[~inter[seg] & (dist[seg] < margin - 1e-12)]
            out.close("margin", names[culprit], names[victim], cand_t[close], dist[close], margin)
