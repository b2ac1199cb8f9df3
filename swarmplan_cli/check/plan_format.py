"""Reading ``plan.json`` and checking its format: what a readable plan is, before any rule is checked."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import shapely
from pydantic import ValidationError

from ..geometry import shape_vertices
from ..scenario import Shape

__all__ = ["PLAN_FORMAT", "MAX_PLAN_BYTES", "PlanFormatError", "load_plan", "check_plan_format"]

PLAN_FORMAT = "swarmplan-plan/1"
MAX_PLAN_BYTES = 64 * 1024 * 1024


class PlanFormatError(Exception):
    """The plan is not a readable swarmplan plan.

    ``str()`` is a one-line message naming the place in the plan, e.g.
    ``robots[1].trajectory[3]: t decreases``.
    """



def _reject_constant(name):
    raise PlanFormatError(f"{name} is not a JSON number")


def _no_duplicate_keys(pairs):
    out = {}
    for key, value in pairs:
        if key in out:
            raise PlanFormatError(f"duplicate key {key!r}")
        out[key] = value
    return out


def load_plan(path) -> dict:
    """Read a plan file.

    Parameters
    ----------
    path : str or os.PathLike
        A ``plan.json`` file.

    Returns
    -------
    dict
        The parsed JSON object (not yet checked against a scenario; see
        :func:`check_plan_format`).

    Raises
    ------
    PlanFormatError
        The file cannot be read, is larger than 64 MiB, is not UTF-8, is not
        JSON (``NaN``/``Infinity`` and duplicate keys included) or its top
        level is not an object. The message starts with the path.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            if size > MAX_PLAN_BYTES:
                raise PlanFormatError(f"{path}: file is {size} bytes, larger than the 64 MiB limit")
            raw = fh.read(MAX_PLAN_BYTES + 1)
    except PlanFormatError:
        raise
    except OSError as exc:
        raise PlanFormatError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if len(raw) > MAX_PLAN_BYTES:
        raise PlanFormatError(f"{path}: file is larger than the 64 MiB limit")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise PlanFormatError(f"{path}: not UTF-8 (byte {exc.start})") from None
    try:
        data = json.loads(text, parse_constant=_reject_constant, object_pairs_hook=_no_duplicate_keys)
    except PlanFormatError as exc:
        raise PlanFormatError(f"{path}: {exc}") from None
    except json.JSONDecodeError as exc:
        hint = "; it looks like a scenario (YAML), not a plan.json" if _looks_like_scenario(text) else ""
        raise PlanFormatError(f"{path}: line {exc.lineno} column {exc.colno}: {exc.msg}{hint}") from None
    except RecursionError:
        raise PlanFormatError(f"{path}: nested too deeply") from None
    if not isinstance(data, dict):
        raise PlanFormatError(f"{path}: the top level must be a JSON object, not {_type_name(data)}")
    return data


def _looks_like_scenario(text: str) -> bool:
    """Whether text that is not JSON has a scenario's top-level keys (``version:`` and ``robots:``) at line starts."""
    keys = {line.split(":", 1)[0] for line in text.splitlines()[:2000] if line[:1].isalpha() and ":" in line}
    return {"version", "robots"} <= keys


def _type_name(value) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


def _number(value, where: str, *, nullable: bool = False) -> float | None:
    if value is None and nullable:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        want = "a number or null" if nullable else "a number"
        raise PlanFormatError(f"{where}: must be {want}, not {_type_name(value)}")
    try:
        out = float(value)
    except OverflowError:
        out = math.inf
    if not math.isfinite(out):
        raise PlanFormatError(f"{where}: must be a finite number")
    return out


def _get(obj: dict, key: str, where: str):
    if key not in obj:
        raise PlanFormatError(f"{where}: missing key {key!r}")
    return obj[key]


@dataclass
class _RobotPlan:
    """One robot's entry, parsed and type-checked."""

    index: int  # position in the plan (planning order)
    spec: object  # scenario Robot
    solved: bool
    arrival: float | None
    rows: np.ndarray  # (K, 4)
    footprints: list  # [(from, Shape)]
    stops: list | None  # [(arrival_time or None)] or None


def _parse_shape(value, where: str) -> Shape:
    if not isinstance(value, dict):
        raise PlanFormatError(f"{where}: must be a shape object, not {_type_name(value)}")
    try:
        shape = Shape.model_validate(value)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in err.get("loc", ()))
        raise PlanFormatError(f"{where}{loc}: {err.get('msg', 'invalid shape')}") from None
    verts = shape_vertices(shape)
    if len(np.unique(verts, axis=0)) != len(verts):
        raise PlanFormatError(f"{where}: polygon repeats a point")
    poly = shapely.polygons(verts)
    if not shapely.is_valid(poly):
        raise PlanFormatError(f"{where}: polygon crosses itself")
    if shapely.area(poly) <= 1e-12:
        raise PlanFormatError(f"{where}: polygon has zero area")
    return shape


def _parse_trajectory(value, where: str) -> np.ndarray:
    if not isinstance(value, list):
        raise PlanFormatError(f"{where}: must be a list of [t, x, y, theta] rows, not {_type_name(value)}")
    if not value:
        raise PlanFormatError(f"{where}: must have at least one row")
    rows = np.empty((len(value), 4), dtype=float)
    for k, row in enumerate(value):
        rw = f"{where}[{k}]"
        if not isinstance(row, list) or len(row) != 4:
            raise PlanFormatError(f"{rw}: must be a row [t, x, y, theta] of 4 numbers")
        for c, name in enumerate(("t", "x", "y", "theta")):
            rows[k, c] = _number(row[c], f"{rw}: {name}")
        if k and rows[k, 0] < rows[k - 1, 0]:
            raise PlanFormatError(f"{rw}: t decreases ({rows[k, 0]:g} after {rows[k - 1, 0]:g})")
    return rows


def _parse_plan(plan, scenario) -> list[_RobotPlan]:
    """The plan's robots in plan order, type-checked against ``scenario``; :class:`PlanFormatError` otherwise."""
    robots = _parse_top(plan)
    by_name = {r.name: r for r in scenario.robots}
    seen: dict[str, int] = {}
    out = []
    for i, entry in enumerate(robots):
        out.append(_parse_robot(entry, i, by_name, seen))
    missing = [r.name for r in scenario.robots if r.name not in seen]
    if missing:
        raise PlanFormatError(f"robots: scenario robot {missing[0]!r} is missing from the plan")
    return out


def _parse_top(plan) -> list:
    """The top level: ``format``, the summary's types; returns the ``robots`` list."""
    if not isinstance(plan, dict):
        raise PlanFormatError(f"plan: must be a JSON object, not {_type_name(plan)}")
    fmt = _get(plan, "format", "plan")
    if fmt != PLAN_FORMAT:
        raise PlanFormatError(f"format: expected {PLAN_FORMAT!r}, got {fmt!r}")
    if "solved" in plan and not isinstance(plan["solved"], bool):
        raise PlanFormatError(f"solved: must be true or false, not {_type_name(plan['solved'])}")
    for key in ("makespan", "sum_of_arrival_times"):
        if key in plan:
            _number(plan[key], key, nullable=True)
    robots = _get(plan, "robots", "plan")
    if not isinstance(robots, list):
        raise PlanFormatError(f"robots: must be a list, not {_type_name(robots)}")
    return robots


def _parse_robot(entry, i: int, by_name: dict, seen: dict) -> _RobotPlan:
    """Entry ``robots[i]``; ``seen`` (name to position) gains its name."""
    where = f"robots[{i}]"
    if not isinstance(entry, dict):
        raise PlanFormatError(f"{where}: must be an object, not {_type_name(entry)}")
    name = _get(entry, "name", where)
    if not isinstance(name, str):
        raise PlanFormatError(f"{where}.name: must be a string, not {_type_name(name)}")
    if name not in by_name:
        raise PlanFormatError(f"{where}.name: robot {name!r} is not in the scenario")
    if name in seen:
        raise PlanFormatError(f"{where}.name: robot {name!r} already appears at robots[{seen[name]}]")
    seen[name] = i
    spec = by_name[name]
    solved = _get(entry, "solved", where)
    if not isinstance(solved, bool):
        raise PlanFormatError(f"{where}.solved: must be true or false, not {_type_name(solved)}")
    arrival = _number(_get(entry, "arrival_time", where), f"{where}.arrival_time", nullable=True)
    if solved and arrival is None:
        raise PlanFormatError(f"{where}.arrival_time: a solved robot needs a number")
    if "done_time" in entry:  # optional (robots with legs): arrival plus the last dwell
        _number(entry["done_time"], f"{where}.done_time", nullable=True)
    rows = _parse_trajectory(_get(entry, "trajectory", where), f"{where}.trajectory")
    footprints = _parse_footprints(entry, where)
    stops = _parse_stops(entry, where)
    return _RobotPlan(i, spec, solved, arrival, rows, footprints, stops)


def _parse_footprints(entry: dict, where: str) -> list:
    """``[(from, Shape)]`` of the entry's ``footprints`` (empty when absent or null)."""
    footprints = []
    if entry.get("footprints") is not None:
        fps = entry["footprints"]
        if not isinstance(fps, list):
            raise PlanFormatError(f"{where}.footprints: must be a list, not {_type_name(fps)}")
        for k, fp in enumerate(fps):
            fw = f"{where}.footprints[{k}]"
            if not isinstance(fp, dict):
                raise PlanFormatError(f"{fw}: must be an object with from and shape")
            start = _number(_get(fp, "from", fw), f"{fw}.from")
            if footprints and start < footprints[-1][0]:
                raise PlanFormatError(f"{fw}.from: decreases ({start:g} after {footprints[-1][0]:g})")
            footprints.append((start, _parse_shape(_get(fp, "shape", fw), f"{fw}.shape")))
    return footprints


def _parse_stops(entry: dict, where: str) -> list | None:
    """Each stop's ``arrival_time`` (or None) of the entry's ``stops``; None when absent or null."""
    stops = None
    if entry.get("stops") is not None:
        raw = entry["stops"]
        if not isinstance(raw, list):
            raise PlanFormatError(f"{where}.stops: must be a list, not {_type_name(raw)}")
        stops = []
        for k, st in enumerate(raw):
            sw = f"{where}.stops[{k}]"
            if not isinstance(st, dict):
                raise PlanFormatError(f"{sw}: must be an object")
            stops.append(_number(st.get("arrival_time"), f"{sw}.arrival_time", nullable=True))
            if "depart_time" in st:
                _number(st["depart_time"], f"{sw}.depart_time", nullable=True)
    return stops


def check_plan_format(plan: dict, scenario) -> None:
    """Check that a parsed plan is a readable swarmplan plan for ``scenario``.

    Parameters
    ----------
    plan : dict
        Parsed ``plan.json`` (e.g. from :func:`load_plan`).
    scenario : swarmplan_cli.scenario.Scenario
        The scenario the plan claims to solve.

    Raises
    ------
    PlanFormatError
        Wrong ``format``, missing keys, wrong types, non-finite numbers,
        decreasing ``t`` in a trajectory or ``from`` in ``footprints``, bad
        footprint shapes, robot names that are unknown, repeated or missing.
        Semantic problems (collisions, poses, speeds) are not format errors;
        :func:`validate_plan` reports them.
    """
    _parse_plan(plan, scenario)
