"""Random valid scenarios of format v1, small enough to plan in well under a second or two.

:func:`random_scenario` draws every feature of ``docs/spec/scenario-format.md``: floors, static
obstacles of every shape kind (polygons non-convex and with their origin off their centre), moving
obstacles (``circle`` with either heading, ``waypoints`` with and without ``repeat``, ``scale``
keyframes of one factor or two), robots of every shape kind with rotation on and off, turn rates,
kinematics (differential, reverse, accelerations), speeds, priorities, releases and legs (dwells and footprint changes), on a PRM or a lattice. All the
randomness comes from ``numpy.random.default_rng(seed)``: one seed, one mapping.

Starts and stops are drawn where the robot's footprint fits (inside the floor, clear of the dilated
static obstacles, checked with shapely), so that most cases are planned; a few are refused on
purpose (:data:`REFUSED_SHARE`: a stop drawn anywhere), so that the refusal path runs too.
"""

from __future__ import annotations

import numpy as np
import shapely
from shapely import affinity

from swarmplan_cli.geometry import shape_vertices
from swarmplan_cli.scenario import Shape

#: Share of cases whose last robot's goal is drawn with no fit test (often refused, exit 2).
REFUSED_SHARE = 0.05
SHAPE_KINDS = ("rectangle", "regular", "circle", "ellipse", "polygon", "polygon-offcentre")


def _r(x, nd: int = 3) -> float:
    return round(float(x), nd)


def random_shape(rng: np.random.Generator, size: float, kind: str | None = None) -> dict:
    """A shape mapping of about ``size`` metres of circumradius.

    ``polygon`` is a star-shaped polygon (non-convex when its radii differ enough, either winding);
    ``polygon-offcentre`` is the same, moved so that the body origin is off its centre, possibly
    outside it.
    """
    kind = kind or SHAPE_KINDS[rng.integers(len(SHAPE_KINDS))]
    if kind == "rectangle":
        return {"rectangle": {"width": _r(size * rng.uniform(0.6, 2.0)), "height": _r(size * rng.uniform(0.4, 1.4))}}
    if kind == "regular":
        return {"regular": {"sides": int(rng.integers(3, 9)), "radius": _r(size)}}
    if kind == "circle":
        out = {"radius": _r(size * rng.uniform(0.7, 1.0))}
        if rng.random() < 0.5:
            out["points"] = int(rng.integers(3, 20))
        return {"circle": out}
    if kind == "ellipse":
        out = {"width": _r(2 * size * rng.uniform(0.5, 1.0)), "height": _r(2 * size * rng.uniform(0.25, 0.8))}
        if rng.random() < 0.5:
            out["points"] = int(rng.integers(4, 30))
        return {"ellipse": out}
    n = int(rng.integers(3, 9))
    # keep neighbouring angles apart, so that no vertex repeats and the area is not zero
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False) + rng.uniform(0, 0.5 * 2 * np.pi / n, n)
    radii = size * rng.uniform(0.35, 1.0, n)
    pts = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
    if kind == "polygon-offcentre":
        pts += rng.uniform(-1.2, 1.2, 2) * size
    if rng.random() < 0.5:
        pts = pts[::-1]
    return {"polygon": [[_r(x), _r(y)] for x, y in pts]}


def _placed(shape: dict, pose) -> shapely.Polygon:
    body = shapely.Polygon(shape_vertices(Shape.model_validate(shape)))
    body = affinity.rotate(body, pose[2], origin=(0, 0))
    return affinity.translate(body, pose[0], pose[1])


class _Floor:
    """The floor and the static obstacles grown by the dilation, to draw poses where a footprint fits."""

    def __init__(self, rng, width, height, obstacles, dilation):
        self.rng, self.width, self.height = rng, width, height
        self.box = shapely.box(0, 0, width, height).buffer(-1e-3)
        self.blocked = [_placed(o["shape"], o["pose"]).buffer(dilation + 0.02) for o in obstacles]
        # robots start apart and park apart (an input check): the footprints placed so far
        self.starts, self.parked = [], []

    def fits(self, shape: dict, pose, avoid=()) -> bool:
        body = _placed(shape, pose)
        return (self.box.contains(body) and not any(body.intersects(b) for b in self.blocked)
                and not any(body.intersects(b) for b in avoid))

    def pose(self, shape: dict, heading=None, tries: int = 40, avoid=()):
        """A pose where ``shape`` fits, clear of ``avoid`` (heading drawn unless given), or ``None`` after ``tries`` draws."""
        for _ in range(tries):
            th = heading if heading is not None else _r(self.rng.uniform(-180, 180), 1)
            pose = [_r(self.rng.uniform(0, self.width), 2), _r(self.rng.uniform(0, self.height), 2), th]
            if self.fits(shape, pose, avoid):
                return pose
        return None


def _motion(rng, width, height, horizon) -> dict:
    kind = rng.integers(3)
    if kind == 0:
        circle = {
            "center": [_r(rng.uniform(0, width), 2), _r(rng.uniform(0, height), 2)],
            "radius": _r(rng.uniform(0.3, 0.4 * min(width, height))),
            "period": _r(rng.uniform(4.0, 20.0)),
        }
        if rng.random() < 0.5:
            circle["phase"] = _r(rng.uniform(-180, 360), 1)
        if rng.random() < 0.5:
            circle["clockwise"] = bool(rng.random() < 0.5)
        if rng.random() < 0.4:
            circle["heading"] = "fixed"
            circle["theta"] = _r(rng.uniform(-180, 180), 1)
        return {"circle": circle}
    n = int(rng.integers(1, 5))
    times = np.cumsum(rng.uniform(0.5, horizon / 3, n)) - rng.uniform(0, 1.0)
    pts = [[_r(rng.uniform(-0.5, width + 0.5), 2), _r(rng.uniform(-0.5, height + 0.5), 2),
            _r(rng.uniform(-360, 360), 1)] for _ in range(n)]
    repeat = kind == 2 and n >= 2
    if repeat:
        pts[-1] = list(pts[0])
    out = {"waypoints": [{"t": _r(t, 2), "pose": p} for t, p in zip(times, pts)]}
    if repeat:
        out["repeat"] = True
    return out


def _scale(rng, horizon) -> list:
    n = int(rng.integers(1, 4))
    times = np.sort(rng.choice(np.arange(0, int(horizon) + 1), n, replace=False)).astype(float)
    keys = []
    for t in times:
        if rng.random() < 0.5:
            value = _r(rng.uniform(0.3, 2.0))
        else:
            value = [_r(rng.uniform(0.3, 2.0)), _r(rng.uniform(0.3, 2.0))]
        keys.append({"t": float(t), "value": value})
    return keys


def _robot(rng, i, floor: _Floor, horizon, careless: bool):
    size = rng.uniform(0.15, 0.4)
    shape = random_shape(rng, size)
    rotation = bool(rng.random() < 0.5)
    start = floor.pose(shape, avoid=floor.starts)
    if start is None:
        return None
    robot = {"name": f"r{i}", "shape": shape, "start": start}
    heading = None if rotation else start[2]
    if rng.random() < 0.25:  # legs: stops with dwells and footprint changes
        legs, current = [], shape
        n_legs = int(rng.integers(1, 4))
        for k in range(n_legs):
            leg = {}
            new = random_shape(rng, rng.uniform(0.15, 0.4)) if rng.random() < 0.5 else None
            avoid = floor.parked if k == n_legs - 1 else ()  # the last stop is where it parks
            goal = floor.pose(current, heading, avoid=avoid)
            if goal is None or (new is not None and not floor.fits(new, goal, avoid)):
                new = None
                if goal is None:
                    return None
            leg["goal"] = goal
            if rng.random() < 0.6:
                leg["dwell"] = _r(rng.uniform(0, 3), 2)
            if new is not None:
                leg["shape"] = new
                current = new
            legs.append(leg)
        robot["legs"] = legs
    else:
        goal = floor.pose(shape, heading, avoid=floor.parked)
        if careless:
            th = heading if heading is not None else 0.0
            goal = [_r(rng.uniform(0, floor.width), 2), _r(rng.uniform(0, floor.height), 2), th]
        if goal is None:
            return None
        robot["goal"] = goal
    floor.starts.append(_placed(shape, start))
    last = robot["legs"][-1] if "legs" in robot else robot
    final = next((leg["shape"] for leg in reversed(robot.get("legs", [])) if "shape" in leg), shape)
    floor.parked.append(_placed(final, last["goal"]))
    if rng.random() < 0.3:
        robot["speed"] = _r(rng.uniform(0.3, 2.0))
    if rotation or rng.random() < 0.2:
        robot["rotation"] = rotation
    if rotation and rng.random() < 0.5:
        robot["turn_rate"] = _r(rng.uniform(30, 360), 1)
    if rng.random() < 0.3:
        robot["priority"] = int(rng.integers(-2, 3))
    if rng.random() < 0.3:
        robot["release"] = _r(rng.uniform(0, horizon / 4), 2)
    return robot


def random_scenario(seed: int) -> dict:
    """A YAML-ready mapping of a random scenario of format v1, the same for the same ``seed``.

    Parameters
    ----------
    seed : int
        Seed of ``numpy.random.default_rng``, the only source of randomness.

    Returns
    -------
    dict
        The scenario, with plain Python values only (``yaml.safe_dump`` writes it).
    """
    rng = np.random.default_rng(seed)
    width, height = _r(rng.uniform(3.0, 9.0), 2), _r(rng.uniform(3.0, 9.0), 2)
    horizon = _r(rng.uniform(12.0, 40.0), 1)
    planner = {
        "samples": int(rng.integers(30, 160)),
        "min_edges": int(rng.integers(2, 7)),
        "dilation": float(rng.choice([0.02, 0.05, 0.1])),
        "seed": int(rng.integers(0, 1000)),
    }
    if rng.random() < 0.2:
        planner["margin"] = float(rng.choice([0.02, 0.05]))
    if rng.random() < 0.2:
        planner["max_edge"] = _r(rng.uniform(1.0, 4.0), 2)
    if rng.random() < 0.2:
        planner["resolution"] = {"translation": _r(rng.uniform(0.05, 0.1)), "rotation": _r(rng.uniform(5, 10), 1)}
    if rng.random() < 0.3:
        planner["reorder_attempts"] = int(rng.integers(0, 5))
    if rng.random() < 0.3:
        planner["improve_attempts"] = int(rng.integers(0, 3))
    if rng.random() < 0.3:
        planner["order"] = "shortest-first"
    if rng.random() < 0.25:
        lattice = {"connect": int(rng.choice([4, 8, 16]))}
        if rng.random() < 0.7:
            lattice["cell"] = _r(rng.uniform(0.4, 1.0), 2)
        if rng.random() < 0.3:
            lattice["origin"] = [_r(rng.uniform(-0.5, 0.5), 2), _r(rng.uniform(-0.5, 0.5), 2)]
        planner["roadmap"] = {"lattice": lattice}
    # drawn from a stream of its own, so that each seed's scenario stays the one the named seeds were found with
    draw = np.random.default_rng([seed, 20]).random()
    if draw < 0.4:  # otherwise the default: any-angle on a PRM, roadmap on a lattice
        planner["moves"] = "roadmap" if draw < 0.2 else "any-angle"
    # planner.fleet from a stream of its own too (absent: the default, auto); short time limits keep runs quick
    fleet = np.random.default_rng([seed, 21])
    if fleet.random() < 0.3:
        planner["fleet"] = str(fleet.choice(["prioritized", "conflict-based", "auto"]))
        planner["time_limit"] = _r(fleet.uniform(0.5, 3.0), 1)
        if fleet.random() < 0.5:
            planner["group_limit"] = int(fleet.integers(2, 9))

    slack = np.random.default_rng([seed, 22])  # its own stream too; absent: the default 0.05
    if slack.random() < 0.3:
        planner["turning_slack"] = float(slack.choice([0.0, 0.01, 0.2]))

    statics = []
    for i in range(int(rng.integers(0, 5))):
        statics.append({
            "name": f"s{i}",
            "shape": random_shape(rng, rng.uniform(0.2, 0.25 * min(width, height))),
            "pose": [_r(rng.uniform(0, width), 2), _r(rng.uniform(0, height), 2), _r(rng.uniform(-180, 180), 1)],
        })
    dynamics = []
    for i in range(int(rng.integers(0, 4))):
        obstacle = {"name": f"d{i}", "shape": random_shape(rng, rng.uniform(0.15, 0.5)),
                    "motion": _motion(rng, width, height, horizon)}
        if rng.random() < 0.3:
            obstacle["scale"] = _scale(rng, horizon)
        dynamics.append(obstacle)

    floor = _Floor(rng, width, height, statics, planner["dilation"])
    careless = rng.random() < REFUSED_SHARE
    robots = []
    for i in range(int(rng.integers(1, 5))):
        robot = _robot(rng, i, floor, horizon, careless and i == 0)
        if robot is not None:
            robots.append(robot)
    # kinematics from a stream of their own too (seeds found before them keep their scenarios)
    kin = np.random.default_rng([seed, 24])
    for robot in robots:
        if robot.get("rotation") and kin.random() < 0.25:
            robot["kinematics"] = "differential"
            if kin.random() < 0.5:
                robot["reverse"] = True
        if kin.random() < 0.2:
            robot["acceleration"] = _r(kin.uniform(0.5, 3.0), 2)
        if robot.get("rotation") and kin.random() < 0.2:
            robot["angular_acceleration"] = _r(kin.uniform(90.0, 720.0), 1)
    if not robots:  # a floor too cluttered for any footprint: an empty one with a small circle
        statics = []
        robots = [{"name": "r0", "shape": {"circle": {"radius": 0.2}}, "start": [0.5, 0.5, 0],
                   "goal": [_r(width - 0.5, 2), _r(height - 0.5, 2), 0]}]
    out = {
        "version": 1,
        "name": f"fuzz-{seed}",
        "floor": {"width": width, "height": height},
        "time": {"horizon": horizon, "step": float(rng.choice([0.05, 0.1, 0.2]))},
        "planner": planner,
        "static_obstacles": statics,
        "dynamic_obstacles": dynamics,
        "robots": robots,
    }
    return out
