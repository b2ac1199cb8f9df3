"""Scenario text or file to a validated :class:`Scenario`: the loader's steps in order, and the JSON Schema.

:func:`parse_scenario` takes YAML text through the reader (:mod:`.yaml_reader`), the models
(:mod:`.models`, their errors made one line by :mod:`.validation_errors`) and the input checks
(:mod:`.checks`); :func:`load_scenario` reads the file first. :func:`scenario_json_schema` gives
the JSON Schema for editors.
"""

from __future__ import annotations

from pathlib import Path

from pydantic import ValidationError

from .checks import _check_semantics
from .errors import ScenarioError, _Invalid, _kind
from .limits import _LIMIT_TEXT, MAX_FILE_BYTES
from .models import Scenario
from .validation_errors import _from_validation
from .yaml_reader import _read_text, _yaml_data

__all__ = ["load_scenario", "parse_scenario", "scenario_json_schema"]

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
        the format, or describes something impossible (see :mod:`.checks`).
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
