"""Finding the scenario files of a folder."""

from __future__ import annotations

import os
from pathlib import Path

import yaml

__all__ = ["find_scenarios"]

MAP_FILE_BYTES = 64 * 1024  # a ROS map YAML is a few lines; larger files are not read to find out


def _is_map_file(path: Path) -> bool:
    """Whether a YAML file is a ROS map_server map (``image``, ``resolution``, no ``robots``), not a scenario."""
    try:
        if path.stat().st_size > MAP_FILE_BYTES:
            return False
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return False  # a scenario that cannot be read is reported as such
    return isinstance(data, dict) and "image" in data and "resolution" in data and "robots" not in data


def find_scenarios(folder) -> tuple[list[Path], list[tuple[str, str]]]:
    """Every ``*.yaml`` under a folder, recursively, in sorted path order.

    Directories are walked without following symbolic links. Names starting
    with a dot (hidden files and folders, and the temporary files of atomic
    writes) are skipped, and so are ROS map_server map files (a mapping with
    ``image`` and ``resolution`` and no ``robots``), which scenarios use as
    occupancy maps.

    Parameters
    ----------
    folder : str or os.PathLike
        The folder to search.

    Returns
    -------
    files : list of Path
        Scenario files (anything not a directory whose name ends in
        ``.yaml``, but map files), sorted by their path relative to ``folder``.
    problems : list of (str, str)
        Sub-folders that could not be listed: relative path and message.

    Raises
    ------
    OSError
        When ``folder`` itself cannot be listed.
    """
    root = Path(folder)
    files, problems = [], []
    top_error: list[OSError] = []

    def failed(exc: OSError) -> None:
        where = Path(exc.filename) if exc.filename else root
        if where == root:
            top_error.append(exc)
        else:
            rel = where.relative_to(root).as_posix() + "/"
            problems.append((rel, f"{rel}: cannot read the folder ({exc.strerror or exc})"))

    for base, dirs, names in os.walk(root, onerror=failed):
        dirs[:] = [d for d in dirs if not d.startswith(".")]
        for name in names:
            if name.endswith(".yaml") and not name.startswith(".") and not _is_map_file(Path(base) / name):
                files.append(Path(base) / name)
    if top_error:
        raise top_error[0]
    files.sort(key=lambda p: p.relative_to(root).parts)
    problems.sort()
    return files, problems
