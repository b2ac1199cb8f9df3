"""The models of scenario format version 1, key for key as ``spec/scenario-format.md`` gives them.

Each model is frozen and forbids unknown keys; the field types (:mod:`.fields`) refuse text where
numbers or flags are wanted. What a schema cannot say (self-crossing polygons, duplicate names,
starts and goals in walls, ...) is checked afterwards by :mod:`.checks`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal, Union

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    PrivateAttr,
    Tag,
    model_validator,
)

from .fields import (
    _NUMBER,
    Bool,
    Finite,
    Int,
    Name,
    NonNegative,
    Point,
    Pose,
    Positive,
    _real,
    _scale_kind,
    _version,
    _Vertices,
    _whole,
)
from .limits import MAX_ATTEMPTS, MAX_FLOOR_SIZE, MAX_MIN_EDGES, MAX_ROBOTS, MAX_SAMPLES

__all__ = [
    "Scenario",
    "Shape",
]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Floor(_Model):
    """The floor rectangle [0, width] x [0, height] (m); the origin is its bottom-left corner."""

    width: _real(gt=0, le=MAX_FLOOR_SIZE) = Field(description="Along x (m).")
    height: _real(gt=0, le=MAX_FLOOR_SIZE) = Field(description="Along y (m).")


class Time(_Model):
    """Planning horizon and the sampling step of moving obstacles."""

    horizon: Positive = Field(60.0, description="T (s): plans must end by T; obstacles are known on [0, T].")
    step: Positive = Field(0.05, description="Δt (s): sampling step of moving obstacles.")


class Resolution(_Model):
    """Step of the collision checks along roadmap edges."""

    translation: Positive = Field(0.05, description="Metres between checked poses.")
    rotation: Positive = Field(5.0, description="Degrees between checked poses.")


LATTICE_REACH = 5.1  # cells (5 and the (5, 1) steps): docs/design/roadmap.md, 'Any-angle lattice'


class Lattice(_Model):
    """A roadmap over the centres of a square lattice of cells, instead of sampled PRM nodes."""

    connect: Annotated[Literal[4, 8, 16], _NUMBER] = Field(
        8, description="Neighbours joined to each cell: 4 (sides), 8 (and diagonals) or 16 (and knight moves)."
    )
    cell: Positive | None = Field(
        None, description="Cell size (m); default: the first map obstacle's cell (resolution), else 1."
    )
    origin: Point | None = Field(
        None, description="Corner of the lattice's cell (0, 0) (m); default: the first map obstacle's origin, else [0, 0]."
    )
    reach: Positive = Field(
        LATTICE_REACH, description="With planner.moves any-angle: the lattice also joins each cell centre to every "
        "cell centre it sees up to this many cells away (moves that repeat a shorter one left out)."
    )
    corners: bool = Field(
        True, description="With planner.moves any-angle, for robots that do not rotate: poses just outside the "
        "corners of the obstacles (grown by the footprint) join the lattice, joined by straight moves up to reach "
        "cells long, so that paths can bend where a shortest path does."
    )


class RoadmapChoice(_Model):
    """Which roadmap to build instead of the default sampled PRM."""

    lattice: Lattice = Field(description="Nodes at cell centres, edges to lattice neighbours.")


class Planner(_Model):
    """Roadmap (PRM or lattice) and search settings."""

    samples: _whole(ge=1, le=MAX_SAMPLES) = Field(
        1000, description="Collision-free PRM nodes to keep (start and goal come on top)."
    )
    min_edges: _whole(ge=1, le=MAX_MIN_EDGES) = Field(
        6, description="Every node is connected to at least this many neighbours where any are reachable."
    )
    max_edge: Positive | None = Field(None, description="Longest edge (m); null: no limit beyond min_edges.")
    dilation: NonNegative = Field(0.05, description="ε_dil (m): static obstacles are grown by this much.")
    margin: NonNegative = Field(
        0.0, description="Extra clearance (m) kept from moving obstacles and other robots."
    )
    resolution: Resolution = Field(Resolution(), description="Edge collision-check step.")
    seed: _whole(ge=0) = Field(1, description="Seed of the roadmap sampler.")
    reorder_attempts: _whole(ge=0, le=MAX_ATTEMPTS) = Field(
        10, description="Orders tried among equal-priority robots when one fails."
    )
    improve_attempts: _whole(ge=0, le=MAX_ATTEMPTS) = Field(
        0, description="Orders tried, once every robot is planned, that move a robot which waits long before the "
        "equal-priority robot it waits for; one is kept when it lowers the sum of arrival times."
    )
    order: Literal["file", "shortest-first"] = Field(
        "file", description="First order tried among equal-priority robots: file order, or shortest-first (by each "
        "robot's shortest travel time with no moving body about, on its roadmap; ties in file order), which often "
        "gives a lower sum of arrival times."
    )
    roadmap: RoadmapChoice | None = Field(
        None, description="{lattice: {connect: 8}} for a lattice roadmap; absent or null: the sampled PRM."
    )
    fleet: Literal["prioritized", "conflict-based", "auto"] = Field(
        "auto", description="prioritized: robots planned one after another in priority order; conflict-based: "
        "conflict-based search (continuous time, SIPP below) over all robots jointly, for the least sum of arrival "
        "times on the roadmaps; auto: prioritized, then each robot it leaves unplanned is planned jointly with the "
        "robots that block it (the rest kept as they move), the group growing up to group_limit robots."
    )
    group_limit: _whole(ge=2, le=MAX_ATTEMPTS) = Field(
        8, description="Most robots planned jointly in one group by fleet: auto."
    )
    time_limit: Positive = Field(
        60.0, description="Seconds after the fleet plan begins past which no conflict-based search goes on "
        "(the best plan found by then is kept; robots left unplanned say so)."
    )
    turning_slack: NonNegative = Field(
        0.05, description="A rotating robot may arrive up to this fraction of its travel time later than its "
        "fastest plan to turn no further than its start and goal headings need (each leg the short way round); "
        "0: the fastest plan, however much it turns."
    )
    moves: Literal["any-angle", "roadmap"] | None = Field(
        None, description="any-angle (the default): a robot may also drive straight between roadmap nodes that see "
        "each other (on a PRM near its static shortest path; on a lattice, its any-angle neighbourhood, see "
        "roadmap.lattice.reach), never later than roadmap moves alone; roadmap: along roadmap edges only."
    )

    @property
    def straight_moves(self) -> bool:
        """Whether robots may drive straight between roadmap nodes (``moves``, or its default for the roadmap)."""
        return self.moves != "roadmap"

    @property
    def lattice_corners(self) -> bool:
        """Whether an any-angle lattice holds corner poses (``roadmap.lattice.corners``)."""
        return self.lattice_reach is not None and bool(self.roadmap.lattice.corners)

    @property
    def lattice_reach(self) -> float | None:
        """The reach (cells) of a lattice's any-angle neighbourhood; None on a PRM or with roadmap moves."""
        return float(self.roadmap.lattice.reach) if self.roadmap is not None and self.straight_moves else None


class Rectangle(_Model):
    """Centred on the body origin, width along body x."""

    width: Positive
    height: Positive
    rotate: Finite | None = Field(None, description="Turn of the shape about the body origin (deg, counter-clockwise).")


class Regular(_Model):
    """Regular polygon centred on the body origin, first vertex on body +x."""

    sides: _Vertices
    radius: Positive = Field(description="Circumradius (m).")
    rotate: Finite | None = Field(None, description="Turn of the shape about the body origin (deg, counter-clockwise).")


class Circle(_Model):
    """Regular polygon of `points` vertices circumscribing the circle."""

    radius: Positive
    points: _Vertices = 16
    rotate: Finite | None = Field(None, description="Turn of the shape about the body origin (deg, counter-clockwise).")


class Ellipse(_Model):
    """Polygon of `points` vertices circumscribing the ellipse (width along body x)."""

    width: Positive
    height: Positive
    points: _Vertices = 24
    rotate: Finite | None = Field(None, description="Turn of the shape about the body origin (deg, counter-clockwise).")


class Shape(_Model):
    """A footprint in the body frame: exactly one of the keys is given."""

    polygon: Annotated[list[Point], Field(min_length=3, max_length=4096)] | None = Field(
        None, description="Control points [x, y], 3 or more, either winding; a simple polygon of positive area."
    )
    rectangle: Rectangle | None = None
    regular: Regular | None = None
    circle: Circle | None = None
    ellipse: Ellipse | None = None
    rotate: Finite | None = Field(
        None, description="Turn of the shape about the body origin (deg, counter-clockwise), for any kind;"
        " a rectangle, regular, circle or ellipse may give it inside its own mapping instead."
    )

    @model_validator(mode="after")
    def _exactly_one(self):
        given = [k for k in ("polygon", "rectangle", "regular", "circle", "ellipse") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                "a shape needs exactly one of polygon, rectangle, regular, circle, ellipse"
                + (f" (got {', '.join(given)})" if given else "")
            )
        inner = getattr(getattr(self, given[0]), "rotate", None)
        if self.rotate is not None and inner is not None:
            raise ValueError(f"rotate is given twice (beside {given[0]} and inside it); give it once")
        return self


class Waypoint(_Model):
    """A pose at a time; poses are interpolated linearly between waypoints."""

    t: Finite = Field(description="Time (s); strictly increasing along the list.")
    pose: Pose


class CircleMotion(_Model):
    """Uniform motion on a circle: origin at center + radius·(cos φ, sin φ), φ = phase ± 360°·t/period."""

    center: Point
    radius: Positive
    period: Positive = Field(description="Seconds per turn.")
    phase: Finite = Field(0.0, description="φ at t = 0 (deg).")
    clockwise: Bool = False
    heading: Literal["tangent", "fixed"] = Field(
        "tangent", description="tangent: body +x along the direction of travel; fixed: keeps theta."
    )
    theta: Finite = Field(0.0, description="Heading (deg) when heading is fixed.")


class Motion(_Model):
    """Exactly one of `waypoints` (optionally with `repeat`) or `circle`."""

    waypoints: Annotated[list[Waypoint], Field(min_length=1, max_length=100_000)] | None = Field(
        None, description="Poses over time, held before the first and after the last."
    )
    repeat: Bool = Field(
        False, description="Loop the waypoints with period last.t - first.t; the last pose must equal the first."
    )
    circle: CircleMotion | None = None

    @model_validator(mode="after")
    def _exactly_one(self):
        if (self.waypoints is None) == (self.circle is None):
            raise ValueError("motion needs exactly one of waypoints, circle")
        if self.circle is not None and self.repeat:
            raise ValueError("repeat applies to waypoints only")
        return self


class ScaleKey(_Model):
    """Footprint scale at a time, about the body origin along the body axes."""

    t: Finite = Field(description="Time (s); strictly increasing along the list.")
    value: Annotated[
        Union[Annotated[Positive, Tag("number")], Annotated[tuple[Positive, Positive], Tag("pair")]],
        Discriminator(_scale_kind),
        Field(description="One factor for both axes, or [sx, sy]."),
    ]


_MapFile = Annotated[str, Field(min_length=1, max_length=4096)]


class _MapSource(_Model):
    """A map file; a relative path is relative to the scenario file's folder."""

    _path: Path | None = PrivateAttr(None)

    def path(self) -> Path:
        """The map file: resolved against the scenario file's folder when loaded from a file."""
        return self._path if self._path is not None else Path(self.file)


class GridMap(_MapSource):
    """A MovingAI ``.map`` grid: ``.``, ``G``, ``S`` free, ``@``, ``O``, ``T``, ``W`` blocked."""

    file: _MapFile = Field(description="Path of the .map file, relative to the scenario file.")
    cell: Positive = Field(1.0, description="Cell size (m).")
    origin: Point = Field((0.0, 0.0), description="Where the map's bottom-left corner lies on the floor (m).")


class OccupancyMap(_MapSource):
    """A ROS map_server map: a YAML file (image, resolution, origin, thresholds, negate) and its PGM/PNG image."""

    file: _MapFile = Field(description="Path of the map's YAML file, relative to the scenario file.")
    origin: Point | None = Field(
        None, description="Where the map's bottom-left corner lies on the floor (m); default: the YAML's origin."
    )
    unknown: Literal["blocked", "free"] = Field(
        "blocked", description="What pixels between free_thresh and occupied_thresh become."
    )


class StaticObstacle(_Model):
    """An obstacle that never moves: a shape at a pose, or the blocked cells of a map file."""

    model_config = ConfigDict(
        json_schema_extra={"oneOf": [{"required": [k]} for k in ("shape", "grid", "occupancy")]}
    )

    name: Name
    shape: Shape | None = Field(None, description="Footprint; give exactly one of shape, grid, occupancy.")
    pose: Pose = Field((0.0, 0.0, 0.0), description="Pose of the shape (not used by maps).")
    grid: GridMap | None = Field(None, description="Blocked cells of a MovingAI .map file.")
    occupancy: OccupancyMap | None = Field(None, description="Occupied cells of a ROS map_server map.")

    @model_validator(mode="after")
    def _exactly_one(self):
        given = [k for k in ("shape", "grid", "occupancy") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                "a static obstacle needs exactly one of shape, grid, occupancy"
                + (f" (got {', '.join(given)})" if given else "")
            )
        if self.shape is None and "pose" in self.model_fields_set:
            raise ValueError(f"pose places a shape; a {given[0]} map is placed by its origin (remove pose)")
        return self


class DynamicObstacle(_Model):
    """An obstacle that moves (and may grow) along a known motion."""

    name: Name
    shape: Shape
    motion: Motion
    scale: Annotated[list[ScaleKey], Field(min_length=1, max_length=100_000)] | None = Field(
        None, description="Scale keyframes, linear between them and held outside them."
    )


class Leg(_Model):
    """One stop of a robot with several stops."""

    goal: Pose
    dwell: NonNegative = Field(0.0, description="Seconds held at the stop with the old footprint.")
    shape: Shape | None = Field(None, description="Footprint from the end of the dwell on; default: unchanged.")


class Robot(_Model):
    """A robot to plan: one start and either a goal or a list of legs."""

    name: Name
    shape: Shape = Field(description="Footprint (at the start, for a robot with legs).")
    start: Pose
    goal: Pose | None = Field(None, description="Where the robot parks; give goal or legs, not both.")
    legs: list[Leg] | None = Field(None, description="Stops visited in order, instead of goal.")
    speed: Positive = Field(1.0, description="m/s, constant while moving.")
    rotation: Bool = Field(False, description="May the heading change along the path?")
    turn_rate: Positive = Field(90.0, description="deg/s; used when rotation is true.")
    kinematics: Literal["holonomic", "differential"] = Field(
        "holonomic", description="holonomic: translates and turns at once, in any direction; differential: turns"
        " on the spot, then drives straight along its heading, then turns (needs rotation: true).")
    reverse: Bool = Field(False, description="differential: may it drive backward along its heading?")
    acceleration: Positive | None = Field(None, description="m/s^2; each move starts and ends at rest. Absent:"
                                          " full speed at once.")
    angular_acceleration: Positive | None = Field(None, description="deg/s^2, for turns likewise. Absent: full"
                                                  " turn rate at once.")
    priority: Int = Field(0, description="Lower plans first; equal priorities may be re-ordered, file order first.")
    release: NonNegative = Field(0.0, description="Earliest departure (s); the robot sits at its start until then.")


class Expect(_Model):
    """What a regression run expects; read by `swarmplan check` only."""

    solved: Bool | None = Field(None, description="false: the scenario must be reported unsolvable.")
    arrival: dict[str, NonNegative] = Field({}, description="Arrival time (s) per robot name.")
    tolerance: NonNegative = Field(0.05, description="Relative tolerance on arrival times.")


class CapacityRobot(_Model):
    """A robot of the file copied into the drawn fleets, and its share of them."""

    robot: Name = Field(description="Name of a robot of the file; copies keep its footprint, speed, rotation, turn rate.")
    weight: Positive = Field(1.0, description="Relative share of this robot among the copies.")


class Station(_Model):
    """A named pose a copied robot may start or end at."""

    name: Name
    pose: Pose = Field(description="Where the robot stands; a robot with rotation: false keeps its own heading.")


class Region(_Model):
    """A polygon on the floor inside which free poses are drawn."""

    name: Name
    polygon: Annotated[list[Point], Field(min_length=3, max_length=4096)] = Field(
        description="Corners [x, y] on the floor, 3 or more, either winding."
    )


class Tasks(_Model):
    """Where the drawn robots start and end: exactly one of ``stations`` or ``regions``."""

    stations: Annotated[list[Station], Field(min_length=2, max_length=100_000)] | None = Field(
        None, description="Each robot gets a distinct start station and a distinct goal station (not its start)."
    )
    regions: Annotated[list[Region], Field(min_length=1, max_length=1000)] | None = Field(
        None, description="Starts and goals drawn inside these polygons: free for the footprint, apart from each other."
    )

    @model_validator(mode="after")
    def _exactly_one(self):
        if (self.stations is None) == (self.regions is None):
            raise ValueError("tasks needs exactly one of stations, regions")
        return self


class SizeRange(_Model):
    """Fleet sizes from, to (included) by step."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    start: _whole(ge=1, le=MAX_ROBOTS) = Field(alias="from", description="First fleet size.")
    stop: _whole(ge=1, le=MAX_ROBOTS) = Field(alias="to", description="Last fleet size (included when on a step).")
    step: _whole(ge=1, le=MAX_ROBOTS) = Field(1, description="Between two sizes.")


class Capacity(_Model):
    """How ``swarmplan capacity`` draws fleets: the robots copied, where their tasks come from, the sizes tried."""

    fleet: Annotated[list[CapacityRobot], Field(min_length=1, max_length=1000)] = Field(
        description="The robots to copy, each with a weight."
    )
    tasks: Tasks
    sizes: Annotated[list[_whole(ge=1, le=MAX_ROBOTS)], Field(min_length=1, max_length=MAX_ROBOTS)] | SizeRange = Field(
        description="Fleet sizes to try: a list, or {from, to, step}."
    )
    trials: _whole(ge=1, le=100_000) = Field(10, description="Random task draws per fleet size.")
    seed: _whole(ge=0) = Field(0, description="Seed of the draws: the same seed gives the same trials.")

    def size_list(self) -> list[int]:
        """The fleet sizes, ascending, each once."""
        if isinstance(self.sizes, SizeRange):
            return list(range(self.sizes.start, self.sizes.stop + 1, self.sizes.step))
        return sorted(set(self.sizes))


class Scenario(_Model):
    """A swarmplan scenario (format version 1): floor, entities, planner settings, expectations."""

    version: Annotated[Literal[1], BeforeValidator(_version)] = Field(description="Format version; always 1.")
    name: Name = Field(description="[a-z0-9][a-z0-9_-]*; names the output folder.")
    description: str = Field("", description="Free text.")
    floor: Floor
    time: Time = Time()
    planner: Planner = Planner()
    static_obstacles: list[StaticObstacle] = []
    dynamic_obstacles: list[DynamicObstacle] = []
    robots: Annotated[list[Robot], Field(min_length=1, max_length=MAX_ROBOTS)]
    expect: Expect | None = None
    capacity: Capacity | None = Field(None, description="Read by `swarmplan capacity` only: how to draw fleets.")
