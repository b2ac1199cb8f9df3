"""Scenario format version 1: YAML to a validated, frozen model.

The models mirror ``spec/scenario-format.md`` key for key. :func:`load_scenario`
reads a file with limits against hostile input (file size, alias expansion,
nesting), turns YAML and validation problems into one-line
:class:`ScenarioError` messages naming the file and the place in it, and then
checks what a schema cannot express (self-crossing polygons, duplicate names,
start and goal poses that collide with the floor's walls or static obstacles,
and so on). :func:`scenario_json_schema` gives the JSON Schema for editors.
"""

from __future__ import annotations

import difflib
import math
import re
import stat
import types
from pathlib import Path
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import numpy as np
import shapely
import yaml
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    PrivateAttr,
    Tag,
    ValidationError,
    WithJsonSchema,
    model_validator,
)
from pydantic_core import PydanticCustomError

from ..geometry import place, polygon_problem, shape_vertices
from .maps import MapError, lattice_frame, obstacle_cells

__all__ = [
    "Scenario",
    "ScenarioError",
    "load_scenario",
    "parse_scenario",
    "scenario_json_schema",
]

NAME_PATTERN = r"^[a-z0-9][a-z0-9_-]*$"

#: Largest scenario file read, in bytes.
MAX_FILE_BYTES = 4 * 1024 * 1024
#: How many nodes YAML aliases may add to a document beyond those written out.
MAX_ALIAS_NODES = 100_000
#: Most YAML nodes (mappings, lists, scalars, counted with aliases expanded) in one file.
MAX_NODES = 250_000
#: Size limits that keep a hostile file from exhausting memory.
MAX_SAMPLES = 200_000
MAX_MIN_EDGES = 1_000
MAX_ATTEMPTS = 1_000_000  # orders tried: more would never end anyway
MAX_TIME_STEPS = 2_000_000
MAX_FLOOR_SIZE = 10_000.0
MAX_ROBOTS = 1_000
MAX_TRANSLATION_STEPS = 1_000_000
MAX_ROTATION_STEPS = 100_000
MAX_LATTICE_CELLS = 1024 * 1024

SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"

# --------------------------------------------------------------------------
# Field types
# --------------------------------------------------------------------------


def _short(value: Any, limit: int = 40) -> str:
    """A short one-line rendering of an input value for messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if value.is_integer() and abs(value) < 1e15:
            return str(int(value))
        text = repr(value)
    elif isinstance(value, int):
        text = str(value)
    elif isinstance(value, str):
        text = repr(value)
    elif isinstance(value, (list, tuple)):
        text = "[" + ", ".join(_short(v, limit) for v in value[:8]) + (", ..." if len(value) > 8 else "") + "]"
    elif isinstance(value, dict):
        return "a mapping"
    else:
        text = type(value).__name__
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _kind(value: Any) -> str:
    """What sort of YAML value this is, for type errors."""
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, (list, tuple)):
        return "a list"
    if isinstance(value, str):
        return f"text {_short(value)}"
    return _short(value)


def _number(value: Any) -> Any:
    """Refuse text and true/false where a number is wanted (pydantic's lax mode would take them)."""
    if isinstance(value, bool):
        raise PydanticCustomError("number_bool", "must be a number, not true or false (got {got})",
                                  {"got": str(value).lower()})
    if isinstance(value, str):
        try:
            hint = "; remove the quotes" if math.isfinite(float(value)) else ""
        except ValueError:
            hint = ""
        raise PydanticCustomError(
            "number_text", "must be a number, not text (got {got}{hint})", {"got": _short(value), "hint": hint}
        )
    return value


def _boolean(value: Any) -> Any:
    """Refuse text where true or false is wanted."""
    if isinstance(value, str):
        raise PydanticCustomError(
            "bool_text", "must be true or false, not text (got {got})", {"got": _short(value)}
        )
    return value


def _count_of(value: Any) -> str:
    if isinstance(value, (list, tuple)):
        return "1 number" if len(value) == 1 else f"{len(value)} numbers"
    return _kind(value)


def _pose_with_heading(value: Any) -> Any:
    """Accept ``[x, y]`` for ``[x, y, 0]``; anything but a 2- or 3-list is an error."""
    if not isinstance(value, (list, tuple)) or len(value) not in (2, 3):
        got = _count_of(value)
        raise PydanticCustomError("pose_shape", "must be [x, y] or [x, y, theta] (got {got})", {"got": got})
    return [*value, 0.0] if len(value) == 2 else value


def _point(value: Any) -> Any:
    """A point is exactly ``[x, y]``."""
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        got = _count_of(value)
        raise PydanticCustomError("point_shape", "must be [x, y] (got {got})", {"got": got})
    return value


def _version(value: Any) -> Any:
    if isinstance(value, bool) or not isinstance(value, int) or value != 1:
        raise PydanticCustomError(
            "version", "unsupported format version {got}: this swarmplan reads version 1", {"got": _short(value)}
        )
    return value


def _scale_kind(value: Any) -> str:
    return "pair" if isinstance(value, (list, tuple)) else "number"


_NUMBER = BeforeValidator(_number)


def _real(**bounds):
    """A finite float with bounds; text is refused (bounds first, so they reach the JSON Schema)."""
    return Annotated[float, Field(allow_inf_nan=False, **bounds), _NUMBER]


def _whole(**bounds):
    """An integer with bounds; text is refused."""
    return Annotated[int, Field(**bounds), _NUMBER]


Finite = _real()
Positive = _real(gt=0)
NonNegative = _real(ge=0)
Int = _whole()
Bool = Annotated[bool, BeforeValidator(_boolean)]
Name = Annotated[
    str,
    Field(
        pattern=NAME_PATTERN,
        max_length=64,
        description="Lowercase letters, digits, '_' and '-', starting with a letter or digit.",
    ),
]

_POSE_SCHEMA = {
    "type": "array",
    "items": {"type": "number"},
    "minItems": 2,
    "maxItems": 3,
    "description": "[x, y] or [x, y, theta]: metres and degrees; theta defaults to 0.",
}
Pose = Annotated[
    tuple[Finite, Finite, Finite],
    BeforeValidator(_pose_with_heading),
    WithJsonSchema(_POSE_SCHEMA),
]
Point = Annotated[tuple[Finite, Finite], BeforeValidator(_point)]
_Vertices = _whole(ge=3, le=1024)

# Segments that pydantic adds to an error location for the members of a union.
_UNION_TAGS = ("number", "pair")

# --------------------------------------------------------------------------
# Models
# --------------------------------------------------------------------------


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


class Rectangle(_Model):
    """Centred on the body origin, width along body x."""

    width: Positive
    height: Positive


class Regular(_Model):
    """Regular polygon centred on the body origin, first vertex on body +x."""

    sides: _Vertices
    radius: Positive = Field(description="Circumradius (m).")


class Circle(_Model):
    """Regular polygon of `points` vertices circumscribing the circle."""

    radius: Positive
    points: _Vertices = 16


class Ellipse(_Model):
    """Polygon of `points` vertices circumscribing the ellipse (width along body x)."""

    width: Positive
    height: Positive
    points: _Vertices = 24


class Shape(_Model):
    """A footprint in the body frame: exactly one of the keys is given."""

    polygon: Annotated[list[Point], Field(min_length=3, max_length=4096)] | None = Field(
        None, description="Control points [x, y], 3 or more, either winding; a simple polygon of positive area."
    )
    rectangle: Rectangle | None = None
    regular: Regular | None = None
    circle: Circle | None = None
    ellipse: Ellipse | None = None

    @model_validator(mode="after")
    def _exactly_one(self):
        given = [k for k in ("polygon", "rectangle", "regular", "circle", "ellipse") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                "a shape needs exactly one of polygon, rectangle, regular, circle, ellipse"
                + (f" (got {', '.join(given)})" if given else "")
            )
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
    priority: Int = Field(0, description="Lower plans first; equal priorities may be re-ordered, file order first.")
    release: NonNegative = Field(0.0, description="Earliest departure (s); the robot sits at its start until then.")


class Expect(_Model):
    """What a regression run expects; read by `swarmplan check` only."""

    solved: Bool | None = Field(None, description="false: the scenario must be reported unsolvable.")
    arrival: dict[str, NonNegative] = Field({}, description="Arrival time (s) per robot name.")
    tolerance: NonNegative = Field(0.05, description="Relative tolerance on arrival times.")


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


# --------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------


class ScenarioError(Exception):
    """A scenario that cannot be used.

    ``str()`` is the one-line message for the user,
    ``<file>: <place>: <what is wanted>`` (or ``<file>: <what>`` for problems
    with the file as a whole).

    Parameters
    ----------
    file : str
        The file name as the user gave it.
    place : str or None
        Key path in the file (``robots[0].speed``), ``line L, column C`` for
        YAML syntax errors, or None.
    message : str
        What is wrong and what is wanted.
    """

    def __init__(self, file: str, place: str | None, message: str):
        self.file = str(file)
        self.place = place
        self.message = message
        parts = [self.file] + ([place] if place else []) + [message]
        super().__init__(re.sub(r"[\r\n]+", " ", ": ".join(parts)))

    def __reduce__(self):
        return type(self), (self.file, self.place, self.message)


class _Invalid(Exception):
    """A semantic problem at a place; becomes a :class:`ScenarioError` with the file name."""

    def __init__(self, place: str, message: str):
        super().__init__(place, message)
        self.place = place
        self.message = message


# --------------------------------------------------------------------------
# Reading and YAML
# --------------------------------------------------------------------------

_BaseLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
# libyaml's loader composes in C; the Python composer put first takes over
# composition, on top of libyaml's fast events. SafeLoader has it already.
_BASES = (_BaseLoader,) if issubclass(_BaseLoader, yaml.composer.Composer) else (yaml.composer.Composer, _BaseLoader)


class _Loader(*_BASES):
    """Safe loader (libyaml's parser when available) with a composer that keeps count.

    The composer counts every node it builds and, for each alias use, the
    size of the value the alias stands for, so the size of the fully expanded
    document is known while composing. It stops as soon as aliases add more
    than :data:`MAX_ALIAS_NODES` nodes or the document exceeds
    :data:`MAX_NODES` nodes: a "billion laughs" file fails after composing a
    few hundred nodes. It also refuses aliases to a value that contains them
    and duplicate keys in a mapping.

    It also reads YAML 1.2 floats such as ``1e3`` and ``1.5e-3`` as numbers:
    PyYAML follows YAML 1.1, where an exponent without a dot or sign makes
    text, while editors (YAML 1.2) show them as numbers.
    """

    def __init__(self, stream: str):
        _BaseLoader.__init__(self, stream)
        yaml.composer.Composer.__init__(self)
        self._nodes = 0
        self._alias_nodes = 0
        self._sizes: dict[int, int] = {}

    def compose_node(self, parent, index):
        event = self.peek_event()
        if isinstance(event, yaml.AliasEvent):
            target = self.anchors.get(event.anchor)
            if target is not None:
                size = self._sizes.get(id(target))
                if size is None:
                    raise yaml.composer.ComposerError(
                        None, None, "an alias refers to a value that contains it", event.start_mark
                    )
                self._alias_nodes += size
                self._count(size, event.start_mark)
            return super().compose_node(parent, index)
        before = self._nodes
        self._count(1, event.start_mark)
        node = super().compose_node(parent, index)
        if event.anchor is not None:
            self._sizes[id(node)] = self._nodes - before
        if isinstance(node, yaml.MappingNode):
            _no_duplicate_keys(node)
        return node

    def _count(self, added: int, mark) -> None:
        self._nodes += added
        if self._alias_nodes > MAX_ALIAS_NODES:
            raise yaml.composer.ComposerError(
                None, None, f"aliases expand past {MAX_ALIAS_NODES} nodes; refusing to expand them", mark
            )
        if self._nodes > MAX_NODES:
            raise yaml.composer.ComposerError(
                None, None, f"more than {MAX_NODES} values in one file; this is the supported limit", mark
            )


def _no_duplicate_keys(node: yaml.MappingNode) -> None:
    seen: dict[tuple[str, str], yaml.Node] = {}
    for key, _ in node.value:
        if isinstance(key, yaml.ScalarNode):
            first = seen.setdefault((key.tag, key.value), key)
            if first is not key:
                raise yaml.composer.ComposerError(
                    None, None, f"duplicate key {key.value!r} (first at line {first.start_mark.line + 1})",
                    key.start_mark,
                )


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)

# Characters YAML does not allow in a stream (as PyYAML's reader defines them).
_NON_PRINTABLE = re.compile("[^\x09\x0a\x0d\x20-\x7e\x85\xa0-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


_LIMIT_TEXT = f"{MAX_FILE_BYTES / 2**20:g} MiB limit for scenario files"


def _line_col(text: str, index: int) -> str:
    line = text.count("\n", 0, index) + 1
    column = index - (text.rfind("\n", 0, index) + 1) + 1
    return f"line {line}, column {column}"


def _mark(mark) -> str:
    return f"line {mark.line + 1}, column {mark.column + 1}"


def _read_text(path: Path) -> str:
    """The file's text, refusing what is not a readable UTF-8 file of at most 4 MiB."""
    source = str(path)
    try:
        info = path.stat()
    except FileNotFoundError:
        raise ScenarioError(source, None, "no such file") from None
    except OSError as exc:
        raise ScenarioError(source, None, f"cannot read the file ({exc.strerror or exc})") from None
    if stat.S_ISDIR(info.st_mode):
        raise ScenarioError(source, None, "is a directory, not a scenario file")
    if stat.S_ISREG(info.st_mode) and info.st_size > MAX_FILE_BYTES:
        raise ScenarioError(source, None, f"file is {info.st_size / 2**20:.1f} MiB, over the {_LIMIT_TEXT}")
    try:
        with open(path, "rb") as handle:
            data = handle.read(MAX_FILE_BYTES + 1)
    except PermissionError:
        raise ScenarioError(source, None, "cannot read the file (permission denied)") from None
    except OSError as exc:
        raise ScenarioError(source, None, f"cannot read the file ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:
        raise ScenarioError(source, None, f"file is larger than the {_LIMIT_TEXT}")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise ScenarioError(
            source,
            None,
            f"not UTF-8 text: byte 0x{data[exc.start]:02x} at offset {exc.start} (line {line});"
            " save the file as UTF-8",
        ) from None
    return text


def _yaml_data(text: str, source: str) -> Any:
    """Parse YAML safely: one document, bounded aliases, no duplicate keys."""
    bad = _NON_PRINTABLE.search(text)
    if bad:
        raise ScenarioError(
            source, _line_col(text, bad.start()), f"character U+{ord(bad.group()):04X} is not allowed in YAML"
        )
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        return loader.construct_document(node)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        problem = exc.problem or exc.context or "invalid YAML"
        if exc.context and exc.problem:
            if exc.context.startswith("while") and exc.context_mark is not None:
                problem += f" ({exc.context} from line {exc.context_mark.line + 1})"
            else:
                problem = f"{exc.context}, {exc.problem}"
        raise ScenarioError(source, _mark(mark) if mark is not None else None, problem) from None
    except yaml.YAMLError as exc:
        raise ScenarioError(source, None, f"invalid YAML ({str(exc).splitlines()[0]})") from None
    except RecursionError:
        raise ScenarioError(source, None, "values are nested too deeply") from None
    except (ValueError, TypeError, OverflowError) as exc:
        raise ScenarioError(source, None, f"cannot read a value ({exc})") from None
    finally:
        loader.dispose()


# --------------------------------------------------------------------------
# Validation errors to one line
# --------------------------------------------------------------------------


def _place(loc: tuple) -> str:
    out = ""
    previous = None
    for seg in loc:
        if isinstance(seg, int):
            out += f"[{seg}]"
        elif previous == "value" and seg in _UNION_TAGS:
            pass
        else:
            out += f".{seg}" if out else str(seg)
        previous = seg
    return out or "top level"


def _strip_type(tp: Any) -> Any:
    """Remove ``Annotated`` and ``| None`` around a type."""
    while True:
        origin = get_origin(tp)
        if origin is Annotated:
            tp = get_args(tp)[0]
            continue
        if origin in (Union, types.UnionType):
            args = [a for a in get_args(tp) if a is not type(None)]
            if len(args) == 1:
                tp = args[0]
                continue
        return tp


def _model_at(loc: tuple) -> type[BaseModel] | None:
    """The model class found at a validation error's location, if any."""
    tp: Any = Scenario
    for seg in loc:
        tp = _strip_type(tp)
        if isinstance(seg, int):
            if get_origin(tp) is not list:
                return None
            tp = get_args(tp)[0]
        elif isinstance(tp, type) and issubclass(tp, BaseModel):
            field = tp.model_fields.get(seg)
            if field is None:
                return None
            tp = field.annotation
        else:
            return None
    tp = _strip_type(tp)
    return tp if isinstance(tp, type) and issubclass(tp, BaseModel) else None


def _unknown_key(loc: tuple) -> tuple[str, str]:
    key = loc[-1]
    parent = loc[:-1]
    model = _model_at(parent)
    what = "unknown shape kind" if model is Shape else "unknown key"
    if model is None:
        return _place(parent), f"{what} {_short(key)}"
    allowed = list(model.model_fields)
    close = difflib.get_close_matches(str(key), allowed, n=1)
    hint = f"did you mean {close[0]!r}? " if close else ""
    return _place(parent), f"{what} {_short(key)} ({hint}allowed: {', '.join(allowed)})"


_TYPE_WANTED = {
    "float_type": "must be a number",
    "float_parsing": "must be a number",
    "int_type": "must be a whole number",
    "int_parsing": "must be a whole number",
    "int_from_float": "must be a whole number",
    "bool_type": "must be true or false",
    "bool_parsing": "must be true or false",
    "string_type": "must be text",
    "list_type": "must be a list",
    "tuple_type": "must be a list",
    "dict_type": "must be a mapping",
    "model_type": "must be a mapping",
    "model_attributes_type": "must be a mapping",
}


def _wanted(error: dict) -> str:
    """What a pydantic error asks for, in the words of the scenario format."""
    kind = error["type"]
    ctx = error.get("ctx") or {}
    value = error.get("input")
    if kind == "missing":
        return "missing required key"
    if kind in _TYPE_WANTED:
        return f"{_TYPE_WANTED[kind]} (got {_kind(value)})"
    if kind == "finite_number":
        return f"must be a finite number; NaN and infinity are not allowed (got {_short(value)})"
    bounds = {
        "greater_than": ("must be greater than", "gt", ""),
        "greater_than_equal": ("must be at least", "ge", ""),
        "less_than": ("must be less than", "lt", ""),
        "less_than_equal": ("must be at most", "le", ", the supported limit"),
    }
    if kind in bounds:
        words, key, note = bounds[kind]
        return f"{words} {_short(ctx.get(key))}{note} (got {_short(value)})"
    if kind in ("too_short", "too_long"):
        words = "at least" if kind == "too_short" else "at most"
        count = ctx.get("min_length" if kind == "too_short" else "max_length")
        note = ", the supported limit" if kind == "too_long" and ctx.get("field_type") == "List" else ""
        noun = "item" if count == 1 else "items"
        return f"must have {words} {count} {noun}{note} (got {ctx.get('actual_length')})"
    if kind == "string_pattern_mismatch":
        return (
            "must be lowercase letters, digits, '_' or '-', starting with a letter or digit"
            f" (got {_short(value)})"
        )
    if kind == "string_too_long":
        return f"must be at most {ctx.get('max_length')} characters long (got {len(value)})"
    if kind == "literal_error":
        return f"must be {ctx.get('expected')} (got {_short(value)})"
    msg = error.get("msg", "is not valid")
    if kind in ("value_error", "assertion_error"):
        return re.sub(r"^(Value error|Assertion failed), ", "", msg)
    if kind in ("number_text", "number_bool", "bool_text", "pose_shape", "point_shape", "version"):
        return msg
    msg = re.sub(r"^(Input|String|List|Tuple|Dictionary) should ", "must ", msg)
    return f"{msg} (got {_short(value)})"


def _from_validation(exc: ValidationError, source: str) -> ScenarioError:
    """One-line error from the first problem pydantic found.

    An unknown key is preferred to a missing key of the same mapping: it is
    usually the typo that made the key go missing.
    """
    errors = exc.errors(include_url=False)
    first = errors[0]
    if first["type"] == "missing":
        for other in errors:
            if other["type"] == "extra_forbidden" and other["loc"][:-1] == first["loc"][:-1]:
                first = other
                break
    loc = tuple(first["loc"])
    if first["type"] == "extra_forbidden":
        place_, message = _unknown_key(loc)
    elif loc[-1:] == ("[key]",):
        place_, message = _place(loc[:-2]), f"key {_short(loc[-2])} {_wanted(first)}"
    else:
        place_, message = _place(loc), _wanted(first)
    return ScenarioError(source, place_, message)


# --------------------------------------------------------------------------
# Checks beyond the schema
# --------------------------------------------------------------------------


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


def _check_robot(robot: Robot, where: str, floor: _Floor, horizon: float) -> None:
    verts = _shape_ok(robot.shape, f"{where}.shape", robot.name)
    legs = robot.legs
    leg_verts = [
        _shape_ok(leg.shape, f"{where}.legs[{i}].shape", robot.name) if leg.shape is not None else None
        for i, leg in enumerate(legs or [])
    ]
    if robot.goal is not None and legs is not None:
        raise _Invalid(where, "has both goal and legs; give one of them")
    if robot.goal is None and legs is None:
        raise _Invalid(where, "needs a goal or legs")
    if legs is not None and not legs:
        raise _Invalid(f"{where}.legs", "must list at least one stop")
    stops = [(f"{where}.goal", robot.goal)] if robot.goal is not None else [
        (f"{where}.legs[{i}].goal", leg.goal) for i, leg in enumerate(legs)
    ]
    if not robot.rotation:
        for stop_place, pose in stops:
            if not _same_heading(robot.start[2], pose[2]):
                raise _Invalid(
                    stop_place,
                    f"heading {_short(pose[2])} differs from the start's {_short(robot.start[2])}; with"
                    " rotation: false the heading cannot change (set rotation: true or match the start)",
                )
    if robot.release >= horizon:
        raise _Invalid(
            f"{where}.release", f"must be less than time.horizon ({_short(horizon)}) (got {_short(robot.release)})"
        )
    footprint = f"the footprint of {robot.name!r}"
    floor.check(verts, robot.start, f"{where}.start", footprint)
    if robot.goal is not None:
        floor.check(verts, robot.goal, f"{where}.goal", footprint)
        return
    current = verts
    for i, leg in enumerate(legs):
        floor.check(current, leg.goal, f"{where}.legs[{i}].goal", footprint)
        if leg_verts[i] is not None:
            current = leg_verts[i]
            new = f"the new footprint of {robot.name!r} at this stop"
            floor.check(current, leg.goal, f"{where}.legs[{i}].shape", new)


def _check_semantics(sc: Scenario) -> None:
    """Everything the schema cannot say, in file order; raises :class:`_Invalid`."""
    _check_limits(sc)
    seen: dict[str, str] = {}

    def named(entity, where: str) -> None:
        if entity.name in seen:
            raise _Invalid(
                f"{where}.name", f"duplicate name {entity.name!r} (already used by {seen[entity.name]})"
            )
        seen[entity.name] = where

    obstacles = []
    for i, obstacle in enumerate(sc.static_obstacles):
        where = f"static_obstacles[{i}]"
        named(obstacle, where)
        if obstacle.shape is not None:
            obstacles.append(_shape_ok(obstacle.shape, f"{where}.shape", obstacle.name))
            continue
        kind = "grid" if obstacle.grid is not None else "occupancy"
        try:
            obstacles.append(obstacle_cells(obstacle).boxes)
        except MapError as exc:
            raise _Invalid(f"{where}.{kind}.file", f"cannot use the map: {exc}") from None
    _check_lattice(sc)
    for i, obstacle in enumerate(sc.dynamic_obstacles):
        where = f"dynamic_obstacles[{i}]"
        named(obstacle, where)
        _shape_ok(obstacle.shape, f"{where}.shape", obstacle.name)
        _check_motion(obstacle, where)
    floor = _Floor(sc, obstacles)
    for i, robot in enumerate(sc.robots):
        named(robot, f"robots[{i}]")
        _check_robot(robot, f"robots[{i}]", floor, sc.time.horizon)
    if sc.expect is not None:
        robots = [r.name for r in sc.robots]
        for name in sc.expect.arrival:
            if name not in robots:
                listed = ", ".join(robots[:8]) + (", ..." if len(robots) > 8 else "")
                raise _Invalid(f"expect.arrival.{name}", f"no robot is named {name!r} (robots: {listed})")


# --------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------


def _resolve_maps(scenario: Scenario, base_dir: Path) -> None:
    """Record each map file's path resolved against the scenario file's folder."""
    for o in scenario.static_obstacles:
        for spec in (o.grid, o.occupancy):
            if spec is not None:
                spec._path = Path(spec.file) if Path(spec.file).is_absolute() else base_dir / spec.file


def parse_scenario(text: str, source: str = "<string>", *, base_dir=None) -> Scenario:
    """Validate scenario text.

    Parameters
    ----------
    text : str
        The YAML text of a scenario.
    source : str, optional
        Name used for the file in messages.
    base_dir : str or os.PathLike, optional
        Folder that relative map paths (``grid.file``, ``occupancy.file``)
        are relative to; default the current directory.

    Returns
    -------
    Scenario
        The validated, frozen scenario.

    Raises
    ------
    ScenarioError
        When the text is not valid YAML, exceeds a size limit, does not match
        the format, or describes something impossible (see the module doc).
    """
    if len(text) > MAX_FILE_BYTES:
        raise ScenarioError(source, None, f"text is larger than the {_LIMIT_TEXT}")
    if text.startswith("\ufeff"):
        text = text[1:]
    data = _yaml_data(text, source)
    if data is None:
        raise ScenarioError(
            source, None, "the file is empty; a scenario is a mapping with version, name, floor, robots"
        )
    if not isinstance(data, dict):
        raise ScenarioError(
            source, "top level", f"must be a mapping with version, name, floor, robots (got {_kind(data)})"
        )
    try:
        scenario = Scenario.model_validate(data)
    except ValidationError as exc:
        raise _from_validation(exc, source) from None
    except RecursionError:
        raise ScenarioError(source, None, "values are nested too deeply") from None
    if base_dir is not None:
        _resolve_maps(scenario, Path(base_dir).absolute())
    try:
        _check_semantics(scenario)
    except _Invalid as exc:
        raise ScenarioError(source, exc.place, exc.message) from None
    return scenario


def load_scenario(path) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or os.PathLike
        The scenario file. It must be a regular (or streamed) UTF-8 file of
        at most 4 MiB.

    Returns
    -------
    Scenario
        The validated, frozen scenario. Relative map paths (``grid.file``,
        ``occupancy.file``) are resolved against the file's folder.

    Raises
    ------
    ScenarioError
        With a one-line message ``<file>: <place>: <what is wanted>``.
    """
    path = Path(path)
    return parse_scenario(_read_text(path), str(path), base_dir=path.parent)


def scenario_json_schema() -> dict:
    """JSON Schema (draft 2020-12) of the scenario format, from the models.

    Returns
    -------
    dict
        A schema a YAML language server can use to complete and check
        scenario files.
    """
    schema = Scenario.model_json_schema()
    schema.pop("title", None)
    return {"$schema": SCHEMA_DIALECT, "title": "swarmplan scenario (format version 1)", **schema}
