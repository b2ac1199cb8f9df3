"""Pydantic's validation errors to :class:`ScenarioError` messages in the words of the format, one line each.

:func:`_from_validation` takes every problem pydantic found (an unknown key first when the first is a
missing key of the same mapping: the typo is usually why the key is missing, and a missing key that
is a misspelt key's close match is left out), names each place as a key path (``robots[0].speed``)
and says what is wanted there, with a close match for a misspelt key.
"""

from __future__ import annotations

import difflib
import re
import types
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import BaseModel, ValidationError

from .errors import ScenarioError, _kind, _short
from .fields import _UNION_TAGS
from .models import Scenario, Shape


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


SHOWN_KEYS = 6  # keys named in "must be a mapping with ..."


def _keys_of(class_name) -> str:
    """The keys of the format's mapping ``class_name`` in words (``"with t, pose"``), or "" when not one of ours."""
    from . import models

    model = getattr(models, str(class_name), None)
    if not (isinstance(model, type) and issubclass(model, BaseModel)):
        return ""
    if model is Shape:
        return "with one kind of shape: " + ", ".join(k for k in model.model_fields if k != "rotate")
    needed = [k for k, f in model.model_fields.items() if f.is_required()]
    other = [k for k, f in model.model_fields.items() if not f.is_required()]
    if len(other) > SHOWN_KEYS:
        other = other[:SHOWN_KEYS] + ["..."]
    if needed:
        return "with " + ", ".join(needed) + (f" (and optionally {', '.join(other)})" if other else "")
    return "of " + ", ".join(other) if other else ""


def _wanted(error: dict) -> str:
    """What a pydantic error asks for, in the words of the scenario format."""
    kind = error["type"]
    ctx = error.get("ctx") or {}
    value = error.get("input")
    if kind == "missing":
        return "missing required key"
    if kind in ("model_type", "model_attributes_type") and _keys_of(ctx.get("class_name")):
        return f"must be a mapping {_keys_of(ctx.get('class_name'))} (got {_kind(value)})"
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


def _problem(error: dict) -> tuple[str, str]:
    """The place and message of one pydantic error."""
    loc = tuple(error["loc"])
    if error["type"] == "extra_forbidden":
        return _unknown_key(loc)
    if loc[-1:] == ("[key]",):
        return _place(loc[:-2]), f"key {_short(loc[-2])} {_wanted(error)}"
    return _place(loc), _wanted(error)


def _misspelt(errors: list[dict]) -> dict[tuple, list[str]]:
    """The unknown keys of each mapping, by the mapping's location."""
    unknown: dict[tuple, list[str]] = {}
    for error in errors:
        if error["type"] == "extra_forbidden":
            unknown.setdefault(tuple(error["loc"][:-1]), []).append(str(error["loc"][-1]))
    return unknown


def _explained(missing: dict, unknown: dict[tuple, list[str]]) -> bool:
    """A missing key whose mapping has an unknown key that is its misspelling (the typo says it all)."""
    key = str(missing["loc"][-1])
    return any(difflib.get_close_matches(other, [key], n=1) for other in unknown.get(tuple(missing["loc"][:-1]), ()))


def _from_validation(exc: ValidationError, source: str) -> ScenarioError:
    """Every problem pydantic found, one line each, the first one as the error's place and message.

    The first problem is pydantic's first, except that an unknown key is preferred to a missing key
    of the same mapping: it is usually the typo that made the key go missing. A missing key whose
    mapping has an unknown key close to its name (its misspelling) is not listed; repeated lines are
    listed once.
    """
    errors = exc.errors(include_url=False)
    first = errors[0]
    if first["type"] == "missing":
        for other in errors:
            if other["type"] == "extra_forbidden" and other["loc"][:-1] == first["loc"][:-1]:
                first = other
                break
    unknown = _misspelt(errors)
    problems = [_problem(first)]
    seen = set(problems)
    for error in errors:
        if error is first or (error["type"] == "missing" and _explained(error, unknown)):
            continue
        problem = _problem(error)
        if problem not in seen:
            seen.add(problem)
            problems.append(problem)
    (place_, message), rest = problems[0], problems[1:]
    return ScenarioError(source, place_, message, more=[(p, m, None) for p, m in rest])
