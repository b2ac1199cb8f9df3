"""Scenario format version 1: YAML to a validated, frozen model.

The models mirror ``spec/scenario-format.md`` key for key. Loading (size and
alias limits, YAML errors with line and column, messages with the field path)
lives in :func:`load_scenario`.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, model_validator

NAME_PATTERN = r"^[a-z0-9][a-z0-9_-]*$"

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Name = Annotated[str, Field(pattern=NAME_PATTERN, max_length=64)]


def _pose_with_heading(value):
    if isinstance(value, (list, tuple)) and len(value) == 2:
        return [*value, 0.0]
    return value


Pose = Annotated[tuple[Finite, Finite, Finite], BeforeValidator(_pose_with_heading)]
Point = tuple[Finite, Finite]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Floor(_Model):
    width: Positive
    height: Positive


class Time(_Model):
    horizon: Positive = 60.0
    step: Positive = 0.05


class Resolution(_Model):
    translation: Positive = 0.05
    rotation: Positive = 5.0


class Planner(_Model):
    samples: Annotated[int, Field(ge=1)] = 1000
    min_edges: Annotated[int, Field(ge=1)] = 6
    max_edge: Positive | None = None
    dilation: NonNegative = 0.05
    margin: NonNegative = 0.0
    resolution: Resolution = Resolution()
    seed: int = 1
    reorder_attempts: Annotated[int, Field(ge=0)] = 10


class Rectangle(_Model):
    width: Positive
    height: Positive


class Regular(_Model):
    sides: Annotated[int, Field(ge=3, le=1024)]
    radius: Positive


class Circle(_Model):
    radius: Positive
    points: Annotated[int, Field(ge=3, le=1024)] = 16


class Ellipse(_Model):
    width: Positive
    height: Positive
    points: Annotated[int, Field(ge=3, le=1024)] = 24


class Shape(_Model):
    """Exactly one of the keys is given."""

    polygon: Annotated[list[Point], Field(min_length=3, max_length=4096)] | None = None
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
    t: Finite
    pose: Pose


class CircleMotion(_Model):
    center: Point
    radius: Positive
    period: Positive
    phase: Finite = 0.0
    clockwise: bool = False
    heading: Literal["tangent", "fixed"] = "tangent"
    theta: Finite = 0.0


class Motion(_Model):
    """Exactly one of ``waypoints`` (optionally with ``repeat``) or ``circle``."""

    waypoints: Annotated[list[Waypoint], Field(min_length=1, max_length=100_000)] | None = None
    repeat: bool = False
    circle: CircleMotion | None = None

    @model_validator(mode="after")
    def _exactly_one(self):
        if (self.waypoints is None) == (self.circle is None):
            raise ValueError("motion needs exactly one of waypoints, circle")
        if self.circle is not None and self.repeat:
            raise ValueError("repeat applies to waypoints only")
        return self


class ScaleKey(_Model):
    t: Finite
    value: Positive | tuple[Positive, Positive]


class StaticObstacle(_Model):
    name: Name
    shape: Shape
    pose: Pose = (0.0, 0.0, 0.0)


class DynamicObstacle(_Model):
    name: Name
    shape: Shape
    motion: Motion
    scale: Annotated[list[ScaleKey], Field(min_length=1, max_length=100_000)] | None = None


class Leg(_Model):
    goal: Pose
    dwell: NonNegative = 0.0
    shape: Shape | None = None


class Robot(_Model):
    name: Name
    shape: Shape
    start: Pose
    goal: Pose | None = None
    legs: list[Leg] | None = None
    speed: Positive = 1.0
    rotation: bool = False
    turn_rate: Positive = 90.0
    priority: int = 0
    release: NonNegative = 0.0


class Expect(_Model):
    solved: bool | None = None
    arrival: dict[str, Finite] = {}
    tolerance: NonNegative = 0.05


class Scenario(_Model):
    version: Literal[1]
    name: Name
    description: str = ""
    floor: Floor
    time: Time = Time()
    planner: Planner = Planner()
    static_obstacles: list[StaticObstacle] = []
    dynamic_obstacles: list[DynamicObstacle] = []
    robots: Annotated[list[Robot], Field(min_length=1)]
    expect: Expect | None = None


class ScenarioError(Exception):
    """A scenario file that cannot be used; ``str()`` is the one-line message for the user."""


def load_scenario(path) -> Scenario:
    """Read and validate a scenario file (minimal version; hardened loader to follow)."""
    import yaml
    from pathlib import Path

    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        return Scenario.model_validate(data)
    except Exception as exc:  # placeholder until the full loader lands
        raise ScenarioError(f"{path}: {exc}") from exc


def scenario_json_schema() -> dict:
    """JSON Schema of the scenario format, from the models."""
    return Scenario.model_json_schema()
