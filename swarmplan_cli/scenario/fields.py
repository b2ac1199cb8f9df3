"""The field types of format v1: numbers, flags, names, poses and points, as pydantic annotations.

Each type refuses what pydantic's lax mode would take (text for a number, true/false for a number,
text for a flag) with a message in the words of the scenario format, and carries its bounds into
the JSON Schema.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import BeforeValidator, Field, WithJsonSchema
from pydantic_core import PydanticCustomError

from .errors import _kind, _short

NAME_PATTERN = r"^[a-z0-9][a-z0-9_-]*$"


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
