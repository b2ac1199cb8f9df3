"""The input checks: what the schema of :mod:`.models` cannot say about a scenario.

:func:`_check_semantics` goes through a validated scenario in file order and raises
:class:`_Invalid` (a place and a message) at the first problem: limits on time and check steps,
names used twice, polygons that cross themselves or have no area, map files that cannot be used,
lattices with too many cells, times that do not increase, repeating motions that do not close,
missions without a goal, headings that cannot change, starts and goals that leave the floor or
overlap a (dilated) static obstacle, and robots whose starts, or whose last stops, overlap. :func:`_radians_hints` says which robots' angles look like
radians (a warning, not a refusal).
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from ..geometry import place, polygon_problem, shape_vertices
from .errors import _Invalid, _short
from .limits import MAX_LATTICE_CELLS, MAX_ROTATION_STEPS, MAX_TIME_STEPS, MAX_TRANSLATION_STEPS
from .map_cells import lattice_frame, obstacle_cells
from .map_files import MapError
from .models import DynamicObstacle, Robot, Scenario, Shape


def _same_heading(a: float, b: float) -> bool:
    return abs((b - a + 180.0) % 360.0 - 180.0) <= 1e-9


def _collinear(verts: np.ndarray) -> bool:
    """All points on one line (a polygon of zero area that GEOS calls invalid)."""
    d = verts - verts[0]
    cross = d[:, 0, None] * d[None, :, 1] - d[:, 1, None] * d[None, :, 0]
    scale = max(float(np.max(np.abs(d))), 1e-300) ** 2
    return bool(np.max(np.abs(cross)) <= 1e-12 * scale)


def _shape_ok(shape: Shape, where: str, name: str) -> np.ndarray:
    verts = shape_vertices(shape)
    problem = polygon_problem(verts)
    if problem == "crosses itself" and _collinear(verts):
        problem = "has zero area"
    if problem:
        raise _Invalid(where, f"the polygon of {name!r} {problem}")
    return verts


class _Floor:
    """The floor and the dilated static obstacles (map cells included), for start and goal checks.

    ``obstacles`` holds, per static obstacle, its body-frame vertices or the
    ``(k, 4)`` boxes of its map.
    """

    def __init__(self, scenario: Scenario, obstacles: list[np.ndarray]):
        self.width = scenario.floor.width
        self.height = scenario.floor.height
        self.dilation = scenario.planner.dilation
        geoms, names, boxes = [], [], []
        for item, o in zip(obstacles, scenario.static_obstacles):
            if o.shape is not None:
                geoms.append(np.asarray([shapely.Polygon(place(item, np.asarray(o.pose))[0])], dtype=object))
                names.append(o.name)
                boxes.append(None)
            else:
                geoms.append(shapely.box(item[:, 0], item[:, 1], item[:, 2], item[:, 3]))
                names.extend([o.name] * len(item))
                boxes.extend(item.tolist())
        grown = np.concatenate(geoms) if geoms else np.zeros(0, dtype=object)
        if self.dilation > 0 and len(grown):
            grown = shapely.buffer(grown, self.dilation, quad_segs=8)
        self.names, self.boxes = names, boxes
        self.tree = shapely.STRtree(grown)

    def check(self, verts: np.ndarray, pose: tuple, where: str, what: str) -> None:
        body = place(verts, np.asarray(pose, dtype=float))[0]
        lo, hi = body.min(axis=0), body.max(axis=0)
        if lo[0] < 0 or lo[1] < 0 or hi[0] > self.width or hi[1] > self.height:
            raise _Invalid(
                where,
                f"{what} leaves the floor [0, {_short(self.width)}] x [0, {_short(self.height)}]"
                f" (it spans x {lo[0]:.4g}..{hi[0]:.4g}, y {lo[1]:.4g}..{hi[1]:.4g})",
            )
        hits = self.tree.query(shapely.Polygon(body), predicate="intersects")
        if len(hits):
            first = int(np.min(hits))
            grown = f" grown by dilation {_short(self.dilation)} m" if self.dilation > 0 else ""
            cells = ""
            if self.boxes[first] is not None:
                x0, y0, x1, y1 = self.boxes[first]
                cells = f" (its blocked cells x {x0:.4g}..{x1:.4g}, y {y0:.4g}..{y1:.4g})"
            raise _Invalid(where, f"{what} overlaps static obstacle {self.names[first]!r}{cells}{grown}")


def _check_limits(sc: Scenario) -> None:
    steps = sc.time.horizon / sc.time.step
    if steps > MAX_TIME_STEPS:
        raise _Invalid(
            "time.step",
            f"horizon / step is {steps:.0f} steps; at most {MAX_TIME_STEPS} are supported (make step larger)",
        )
    res = sc.planner.resolution
    extent = max(sc.floor.width, sc.floor.height)
    if extent / res.translation > MAX_TRANSLATION_STEPS:
        raise _Invalid(
            "planner.resolution.translation",
            f"must be at least {extent / MAX_TRANSLATION_STEPS:.3g} on this floor: at most"
            f" {MAX_TRANSLATION_STEPS} steps across it are supported (got {_short(res.translation)})",
        )
    if 360.0 / res.rotation > MAX_ROTATION_STEPS:
        raise _Invalid(
            "planner.resolution.rotation",
            f"must be at least {360.0 / MAX_ROTATION_STEPS:.3g}: at most {MAX_ROTATION_STEPS} steps"
            f" per turn are supported (got {_short(res.rotation)})",
        )


def _check_lattice(sc: Scenario) -> None:
    """A lattice roadmap must have a bounded number of cells on the floor (maps are read already)."""
    if sc.planner.roadmap is None:
        return
    cell, origin = lattice_frame(sc)
    nx = math.floor((sc.floor.width - origin[0]) / cell) - math.ceil(-origin[0] / cell) + 1
    ny = math.floor((sc.floor.height - origin[1]) / cell) - math.ceil(-origin[1] / cell) + 1
    if max(nx, 0) * max(ny, 0) > MAX_LATTICE_CELLS:
        raise _Invalid(
            "planner.roadmap.lattice.cell",
            f"gives about {nx} x {ny} lattice cells on the floor; at most {MAX_LATTICE_CELLS} are supported"
            f" (make cell larger than {_short(cell)})",
        )


def _check_increasing(items, where: str, what: str) -> None:
    """Times ``items[k].t`` must increase strictly; the first that does not is reported at ``where[k].t``."""
    for k in range(1, len(items)):
        if not items[k].t > items[k - 1].t:
            raise _Invalid(
                f"{where}[{k}].t",
                f"must be greater than the previous {what}'s t ({_short(items[k - 1].t)}); times must"
                f" increase strictly (got {_short(items[k].t)})",
            )


def _check_motion(obstacle: DynamicObstacle, where: str) -> None:
    motion = obstacle.motion
    if motion.waypoints is not None:
        wps = motion.waypoints
        _check_increasing(wps, f"{where}.motion.waypoints", "waypoint")
        if motion.repeat:
            if len(wps) < 2:
                raise _Invalid(f"{where}.motion.repeat", "repeat: true needs at least two waypoints")
            a, b = wps[0].pose, wps[-1].pose
            if not (math.isclose(a[0], b[0], abs_tol=1e-9) and math.isclose(a[1], b[1], abs_tol=1e-9)
                    and _same_heading(a[2], b[2])):
                raise _Invalid(
                    f"{where}.motion.waypoints[{len(wps) - 1}].pose",
                    f"with repeat: true the last pose must equal the first {_short(list(a))}"
                    f" (got {_short(list(b))})",
                )
    _check_increasing(obstacle.scale or [], f"{where}.scale", "keyframe")


def _check_robot(robot: Robot, where: str, floor: _Floor, horizon: float) -> tuple[np.ndarray, np.ndarray]:
    """One robot: its footprints, its mission, its headings, its release, and the poses it stands at.

    Returns its footprint at the start and the one it keeps for good at its last stop.
    """
    verts = _shape_ok(robot.shape, f"{where}.shape", robot.name)
    leg_verts = [
        _shape_ok(leg.shape, f"{where}.legs[{i}].shape", robot.name) if leg.shape is not None else None
        for i, leg in enumerate(robot.legs or [])
    ]
    stops = _robot_stops(robot, where)
    if robot.kinematics == "differential" and not robot.rotation:
        raise _Invalid(f"{where}.kinematics", "differential needs rotation: true (it turns on the spot to drive"
                       " along its heading)")
    if robot.reverse and robot.kinematics != "differential":
        raise _Invalid(f"{where}.reverse", "only a kinematics: differential robot is limited to its heading;"
                       " a holonomic one drives any way already")
    if not robot.rotation:
        _check_headings(robot, stops)
    if robot.release >= horizon:
        raise _Invalid(
            f"{where}.release", f"must be less than time.horizon ({_short(horizon)}) (got {_short(robot.release)})"
        )
    _check_stands(robot, where, floor, verts, leg_verts)
    final = verts
    for leg_shape in leg_verts:
        final = final if leg_shape is None else leg_shape
    return verts, final


def _first_overlap(geoms: list) -> tuple[int, int] | None:
    """The first pair ``(i, j)``, ``i < j``, of placed footprints that overlap or touch, by ``j`` then ``i``.

    One STRtree query of every footprint against all of them (no loop over pairs).
    """
    tree = shapely.STRtree(geoms)
    a, b = tree.query(np.asarray(geoms, dtype=object), predicate="intersects")
    keep = a < b
    if not np.any(keep):
        return None
    a, b = a[keep], b[keep]
    first = np.lexsort((a, b))[0]
    return int(a[first]), int(b[first])


def _check_apart(sc: Scenario, footprints: list[tuple[np.ndarray, np.ndarray]]) -> None:
    """No two robots' start footprints overlap or touch, nor two robots' footprints parked at their last stops.

    Robots all stand at their starts at t = 0 (before a ``release`` too), so overlapping starts collide
    whatever the releases. A robot parks at its last stop for good, with the footprint it has after the
    last dwell; the stops before are visits that other robots can wait out, and are not compared.
    """
    robots = sc.robots
    if len(robots) < 2:
        return
    starts = [shapely.Polygon(place(v, np.asarray(r.start, dtype=float))[0]) for r, (v, _) in zip(robots, footprints)]
    pair = _first_overlap(starts)
    if pair is not None:
        i, j = pair
        raise _Invalid(
            f"robots[{j}].start",
            f"the footprint of {robots[j].name!r} at its start overlaps (or touches) that of {robots[i].name!r}"
            " at its start; robots must start apart (move one of the starts)",
            also=f"robots[{i}].start",
        )
    lasts = [r.goal if r.goal is not None else r.legs[-1].goal for r in robots]
    places = [
        f"robots[{k}].goal" if r.goal is not None else f"robots[{k}].legs[{len(r.legs) - 1}].goal"
        for k, r in enumerate(robots)
    ]
    parked = [shapely.Polygon(place(f, np.asarray(p, dtype=float))[0]) for p, (_, f) in zip(lasts, footprints)]
    pair = _first_overlap(parked)
    if pair is not None:
        i, j = pair
        raise _Invalid(
            places[j],
            f"the footprint of {robots[j].name!r} parked at its goal overlaps (or touches) that of"
            f" {robots[i].name!r} at its goal; robots park apart for good (move one of the goals)",
            also=places[i],
        )
def _robot_stops(robot: Robot, where: str) -> list[tuple[str, tuple]]:
    """The place and pose of each stop: the goal, or each leg's goal; a robot needs one or the other."""
    legs = robot.legs
    if robot.goal is not None and legs is not None:
        raise _Invalid(where, "has both goal and legs; give one of them")
    if robot.goal is None and legs is None:
        raise _Invalid(where, "needs a goal or legs")
    if legs is not None and not legs:
        raise _Invalid(f"{where}.legs", "must list at least one stop")
    return [(f"{where}.goal", robot.goal)] if robot.goal is not None else [
        (f"{where}.legs[{i}].goal", leg.goal) for i, leg in enumerate(legs)
    ]


def _check_headings(robot: Robot, stops: list[tuple[str, tuple]]) -> None:
    """Without rotation, every stop keeps the start's heading."""
    for stop_place, pose in stops:
        if not _same_heading(robot.start[2], pose[2]):
            raise _Invalid(
                stop_place,
                f"heading {_short(pose[2])} differs from the start's {_short(robot.start[2])}; with"
                " rotation: false the heading cannot change (set rotation: true or match the start)",
            )


def _check_stands(robot: Robot, where: str, floor: _Floor, verts: np.ndarray, leg_verts: list) -> None:
    """The start and every stop, with the footprint the robot has there (a leg's new one from its stop on)."""
    footprint = f"the footprint of {robot.name!r}"
    floor.check(verts, robot.start, f"{where}.start", footprint)
    if robot.goal is not None:
        floor.check(verts, robot.goal, f"{where}.goal", footprint)
        return
    current = verts
    for i, leg in enumerate(robot.legs):
        floor.check(current, leg.goal, f"{where}.legs[{i}].goal", footprint)
        if leg_verts[i] is not None:
            current = leg_verts[i]
            new = f"the new footprint of {robot.name!r} at this stop"
            floor.check(current, leg.goal, f"{where}.legs[{i}].shape", new)


class _Names:
    """The names used so far and where: obstacles and robots share one name space."""

    def __init__(self):
        self._seen: dict[str, str] = {}

    def claim(self, entity, where: str) -> None:
        """Record ``entity.name`` as used at ``where``; a name already used is an error."""
        if entity.name in self._seen:
            raise _Invalid(
                f"{where}.name", f"duplicate name {entity.name!r} (already used by {self._seen[entity.name]})"
            )
        self._seen[entity.name] = where


def _static_footprints(sc: Scenario, names: _Names) -> list[np.ndarray]:
    """Each static obstacle's body-frame vertices, or the ``(k, 4)`` boxes of its map (read here)."""
    obstacles = []
    for i, obstacle in enumerate(sc.static_obstacles):
        where = f"static_obstacles[{i}]"
        names.claim(obstacle, where)
        if obstacle.shape is not None:
            obstacles.append(_shape_ok(obstacle.shape, f"{where}.shape", obstacle.name))
            continue
        kind = "grid" if obstacle.grid is not None else "occupancy"
        try:
            obstacles.append(obstacle_cells(obstacle).boxes)
        except MapError as exc:
            raise _Invalid(f"{where}.{kind}.file", f"cannot use the map: {exc}") from None
    return obstacles


def _check_dynamic_obstacles(sc: Scenario, names: _Names) -> None:
    for i, obstacle in enumerate(sc.dynamic_obstacles):
        where = f"dynamic_obstacles[{i}]"
        names.claim(obstacle, where)
        _shape_ok(obstacle.shape, f"{where}.shape", obstacle.name)
        _check_motion(obstacle, where)


def _check_expect(sc: Scenario) -> None:
    """Expected arrivals name robots of the scenario."""
    if sc.expect is not None:
        robots = [r.name for r in sc.robots]
        for name in sc.expect.arrival:
            if name not in robots:
                listed = ", ".join(robots[:8]) + (", ..." if len(robots) > 8 else "")
                raise _Invalid(f"expect.arrival.{name}", f"no robot is named {name!r} (robots: {listed})")


def _check_semantics(sc: Scenario) -> None:
    """Everything the schema cannot say, in file order; raises :class:`_Invalid`."""
    _check_limits(sc)
    names = _Names()
    obstacles = _static_footprints(sc, names)
    _check_lattice(sc)
    _check_dynamic_obstacles(sc, names)
    floor = _Floor(sc, obstacles)
    footprints = []
    for i, robot in enumerate(sc.robots):
        names.claim(robot, f"robots[{i}]")
        footprints.append(_check_robot(robot, f"robots[{i}]", floor, sc.time.horizon))
    _check_apart(sc, footprints)
    _check_expect(sc)
    if sc.capacity is not None:
        _check_capacity(sc, floor)


#: Candidate poses tried per region and footprint to find out that a region has free space at all.
REGION_PROBES = 4096


def _check_capacity(sc: Scenario, floor: _Floor) -> None:
    """The ``capacity`` block: robots that exist, sizes that make sense, stations and regions a copy fits in."""
    cap = sc.capacity
    robots = {r.name: r for r in sc.robots}
    copied = []
    for i, entry in enumerate(cap.fleet):
        if entry.robot not in robots:
            raise _Invalid(f"capacity.fleet[{i}].robot",
                           f"no robot named {entry.robot!r} in robots (have {', '.join(sorted(robots))})")
        copied.append(robots[entry.robot])
    sizes = cap.size_list()
    if not sizes:
        raise _Invalid("capacity.sizes", f"from {cap.sizes.start} to {cap.sizes.stop} gives no size (from > to)")
    if cap.tasks.stations is not None:
        _check_stations(cap.tasks.stations, copied, floor, max(sizes))
    else:
        for i, region in enumerate(cap.tasks.regions):
            _check_region(region, f"capacity.tasks.regions[{i}]", copied, floor)


def _station_pose(robot: Robot, pose: tuple) -> tuple:
    """Where a copy of ``robot`` stands at a station: its own start heading when it cannot turn."""
    return pose if robot.rotation else (pose[0], pose[1], robot.start[2])


def _check_stations(stations, copied: list, floor: _Floor, largest: int) -> None:
    seen: dict[str, int] = {}
    for j, station in enumerate(stations):
        where = f"capacity.tasks.stations[{j}]"
        if station.name in seen:
            raise _Invalid(f"{where}.name", f"duplicate station name {station.name!r} (stations[{seen[station.name]}])")
        seen[station.name] = j
        for robot in copied:
            floor.check(shape_vertices(robot.shape), _station_pose(robot, station.pose), f"{where}.pose",
                        f"the footprint of {robot.name!r}")
    if len(stations) < largest:
        raise _Invalid("capacity.tasks.stations",
                       f"{len(stations)} stations for fleets of up to {largest} robots: each robot needs its own"
                       f" start station and its own goal station (add stations or lower capacity.sizes)")


def _check_region(region, where: str, copied: list, floor: _Floor) -> None:
    """A simple polygon holding at least one free pose for each copied footprint (probed on a grid)."""
    verts = np.asarray(region.polygon, dtype=float)
    problem = polygon_problem(verts)
    if problem:
        raise _Invalid(f"{where}.polygon", f"the polygon of region {region.name!r} {problem}")
    area = shapely.Polygon(verts)
    x0, y0, x1, y1 = area.bounds
    side = int(math.sqrt(REGION_PROBES))
    gx, gy = np.meshgrid(np.linspace(x0, x1, side), np.linspace(y0, y1, side))
    points = np.column_stack([gx.ravel(), gy.ravel()])
    points = points[shapely.contains_xy(area, points[:, 0], points[:, 1])]
    for robot in copied:
        poses = np.column_stack([points, np.full(len(points), robot.start[2])])
        if not len(_free_poses(shape_vertices(robot.shape), poses, floor)):
            raise _Invalid(where, f"region {region.name!r} has no free pose for the footprint of {robot.name!r}"
                           " (it is blocked by static obstacles, off the floor, or too small)")


def _free_poses(verts: np.ndarray, poses: np.ndarray, floor: _Floor) -> np.ndarray:
    """The poses at which the footprint stays on the floor and clear of the dilated static obstacles."""
    if not len(poses):
        return poses
    bodies = place(verts, poses)
    lo, hi = bodies.min(axis=1), bodies.max(axis=1)
    on = (lo[:, 0] >= 0) & (lo[:, 1] >= 0) & (hi[:, 0] <= floor.width) & (hi[:, 1] <= floor.height)
    poses, bodies = poses[on], bodies[on]
    if len(poses) and len(floor.tree.geometries):
        hit = floor.tree.query(shapely.polygons(bodies), predicate="intersects")[0]
        poses = np.delete(poses, np.unique(hit), axis=0)
    return poses


_TURN = 2.0 * math.pi


def _radians_hints(sc: Scenario) -> list[str]:
    """A hint for each robot whose angles look like radians, where degrees are meant.

    Such a robot has every heading (start and each stop) within ±2π, at least one of them
    non-zero, and a ``turn_rate`` below 2π: numbers that read as radians and rad/s. The hint
    gives the values in degrees. It is a warning only: a valid scenario loads either way.
    """
    hints = []
    for robot in sc.robots:
        stops = [robot.goal] if robot.goal is not None else [leg.goal for leg in robot.legs or []]
        headings = [("start", robot.start[2])] + [
            ("goal" if robot.goal is not None else f"legs[{i}].goal", pose[2]) for i, pose in enumerate(stops)
        ]
        values = [h for _, h in headings]
        if not (robot.turn_rate < _TURN and all(abs(h) <= _TURN for h in values) and any(h != 0 for h in values)):
            continue
        degrees = ", ".join(f"{what} heading {_short(round(math.degrees(h), 1))}" for what, h in headings)
        hints.append(
            f"robot {robot.name!r}: angles are in degrees; did you mean {degrees}"
            f" and turn_rate {_short(round(math.degrees(robot.turn_rate), 1))} (deg/s)?"
        )
    return hints
