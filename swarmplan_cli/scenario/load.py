"""Scenario text or file to a validated :class:`Scenario`: the loader's steps in order, and the JSON Schema.

:func:`parse_scenario` takes YAML text through the reader (:mod:`.yaml_reader`), the models
(:mod:`.models`, their errors made one line each by :mod:`.validation_errors`) and the input checks
(:mod:`.checks`), then warns of headings that look like radians; :func:`load_scenario` reads the
file first, and its input-check errors name their line in the file. :func:`scenario_json_schema` gives
the JSON Schema for editors.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import yaml

from pydantic import ValidationError

from .checks import _check_semantics, _radians_hints
from .errors import ScenarioError, _Invalid, _kind
from .limits import _LIMIT_TEXT, MAX_FILE_BYTES
from .models import Scenario
from .validation_errors import _from_validation
from .yaml_reader import _line_of, _read_text, _yaml_document

__all__ = ["load_scenario", "load_scenario_warned", "map_file_bytes", "parse_scenario", "scenario_json_schema"]

SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"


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
        the format (every schema error, one line each), or describes something
        impossible (see :mod:`.checks`).

    Warns
    -----
    UserWarning
        For a robot whose headings and turn rate look like radians (see
        :func:`.checks._radians_hints`).
    """
    return _parse(text, source, base_dir, lines=False)


def _parse(text: str, source: str, base_dir, *, lines: bool) -> Scenario:
    """:func:`parse_scenario`; with ``lines``, the input checks' errors also name their line in ``text``."""
    if len(text) > MAX_FILE_BYTES:
        raise ScenarioError(source, None, f"text is larger than the {_LIMIT_TEXT}")
    if text.startswith("\ufeff"):
        text = text[1:]
    data, root = _yaml_document(text, source)
    if data is None:
        raise ScenarioError(
            source, None, "the file is empty; a scenario is a mapping with version, name, floor, robots"
        )
    if not isinstance(data, dict):
        raise ScenarioError(
            source, "top level", f"must be a mapping with version, name, floor, robots (got {_kind(data)})"
        )
    if isinstance(data.get("format"), str) and data["format"].startswith("swarmplan-") and "version" not in data:
        raise ScenarioError(source, None, f"this is a {data['format']} file, not a scenario "
                            "(validate and render take SCENARIO then PLAN)")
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
        message = exc.message
        if exc.also:
            other = _line_of(root, exc.also) if lines else None
            message += f" ({exc.also}" + (f", line {other})" if other is not None else ")")
        raise ScenarioError(source, exc.place, message, _line_of(root, exc.place) if lines else None) from None
    for hint in _radians_hints(scenario):
        warnings.warn(hint, UserWarning, stacklevel=3)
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
        With a message of one line per problem, ``<file>: <place>: <what is
        wanted>`` (every schema error, at most 20 lines and ``... and N
        more``), ``<file>: line L: <place>: <what is wanted>`` for a problem
        found by the input checks.

    Warns
    -----
    UserWarning
        For a robot whose headings and turn rate look like radians.
    """
    path = Path(path)
    return _parse(_read_text(path), str(path), path.parent, lines=True)


def load_scenario_warned(path) -> tuple[Scenario, list[str]]:
    """:func:`load_scenario`, with the warnings it gave as messages instead of Python warnings.

    Returns
    -------
    tuple
        The scenario, and the text of every warning of its loading, in order
        (each one, even if the same warning was given before in this process).

    Raises
    ------
    ScenarioError
        As :func:`load_scenario`.
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scenario = load_scenario(path)
    return scenario, [str(w.message) for w in caught]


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


def map_file_bytes(sc, scenario_path) -> dict[str, bytes]:
    """The map files a loaded scenario names (a ROS map's image too), by path relative to the scenario's folder.

    What a worker on another machine needs besides the scenario's text to load it (written out in the same
    places relative to the text's file).

    Parameters
    ----------
    sc : Scenario
        Loaded from ``scenario_path``.
    scenario_path : str or os.PathLike
        Its file.

    Returns
    -------
    dict
        File bytes by relative path (``os.path.relpath`` from the scenario's folder, ``..`` parts included).
    """
    base = Path(scenario_path).absolute().parent
    out: dict[str, bytes] = {}
    for o in sc.static_obstacles:
        for spec in (o.grid, o.occupancy):
            if spec is None:
                continue
            path = spec.path()
            out[os.path.relpath(path, base)] = path.read_bytes()
            if spec is o.occupancy:
                meta = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
                image = Path(str(meta.get("image", "")))
                image = image if image.is_absolute() else path.parent / image
                if image.is_file():
                    out[os.path.relpath(image, base)] = image.read_bytes()
    return out
