"""What a refusal looks like: :class:`ScenarioError`, and how input values are shown in its messages.

Every problem with a scenario becomes one :class:`ScenarioError` whose text is one line,
``<file>: <place>: <what is wanted>``. The input checks raise :class:`_Invalid` (a place and a
message) and the loader adds the file name. :func:`_short` and :func:`_kind` render the values a
message quotes, so that every message shows them alike.
"""

from __future__ import annotations

import re
from typing import Any

__all__ = ["ScenarioError"]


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
