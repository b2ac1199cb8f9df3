"""What a refusal looks like: :class:`ScenarioError`, and how input values are shown in its messages.

Every problem with a scenario is one line, ``<file>: <place>: <what is wanted>`` (``<file>: line
<L>: <place>: <what is wanted>`` when the line of the place is known). One :class:`ScenarioError`
holds every problem found in one pass (all the schema errors of a file; the first problem
otherwise): its text is one line per problem, at most :data:`MAX_SHOWN`, then ``... and N more``.
The input checks raise :class:`_Invalid` (a place and a message) and the loader adds the file name.
:func:`_short` and :func:`_kind` render the values a message quotes, so that every message shows
them alike.
"""

from __future__ import annotations

import re
from typing import Any

__all__ = ["ScenarioError"]

MAX_SHOWN = 20
"""Problems shown in a :class:`ScenarioError`'s text; the others are counted on a last line."""


def _line_text(file: str, place: str | None, message: str, line: int | None) -> str:
    parts = [file] + ([f"line {line}"] if line is not None else []) + ([place] if place else []) + [message]
    return re.sub(r"[\r\n]+", " ", ": ".join(parts))


class ScenarioError(Exception):
    """A scenario that cannot be used.

    ``str()`` is the message for the user: one line per problem,
    ``<file>: <place>: <what is wanted>`` (``<file>: line L: <place>: ...``
    when the problem's line in the file is known, ``<file>: <what>`` for
    problems with the file as a whole); at most :data:`MAX_SHOWN` lines of
    problems, then ``... and N more``. A single problem gives a single line.

    Parameters
    ----------
    file : str
        The file name as the user gave it.
    place : str or None
        Key path in the file (``robots[0].speed``) of the first problem,
        ``line L, column C`` for YAML syntax errors, or None.
    message : str
        What is wrong and what is wanted (first problem).
    line : int or None, optional
        The line (from 1) in the file of the first problem's place, when it is
        given apart from ``place``.
    more : sequence of (str or None, str, int or None), optional
        The other problems found, each ``(place, message, line)``, in order.

    Attributes
    ----------
    problems : list of (str or None, str, int or None)
        Every problem, the first one first, as ``(place, message, line)``.
    """

    def __init__(self, file: str, place: str | None, message: str, line: int | None = None, more=()):
        self.file = str(file)
        self.place = place
        self.message = message
        self.line = line
        self.problems = [(place, message, line)] + [tuple(p) for p in more]
        lines = [_line_text(self.file, p, m, n) for p, m, n in self.problems[:MAX_SHOWN]]
        if len(self.problems) > MAX_SHOWN:
            lines.append(f"... and {len(self.problems) - MAX_SHOWN} more")
        super().__init__("\n".join(lines))

    def __reduce__(self):
        return type(self), (self.file, self.place, self.message, self.line, tuple(self.problems[1:]))


class _Invalid(Exception):
    """A semantic problem at a place; becomes a :class:`ScenarioError` with the file name.

    ``also`` is another place the problem involves (the other robot of an overlap); the loader
    names it, with its line when known, at the end of the message.
    """

    def __init__(self, place: str, message: str, also: str | None = None):
        super().__init__(place, message)
        self.place = place
        self.message = message
        self.also = also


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
