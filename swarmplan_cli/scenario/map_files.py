"""Standard map files read as grids of blocked cells: MovingAI ``.map`` grids and ROS map_server occupancy maps.

:func:`read_movingai` and :func:`read_occupancy` give a boolean grid, True where a cell is blocked,
row 0 the top row (as in both formats); :mod:`.map_cells` places it on the floor. Every problem
with a file (missing, unreadable, malformed header, a size that disagrees with the header, an
unknown character, a bad image) raises :class:`MapError` with a one-line message naming the file
and, where there is one, the line.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .limits import MAX_MAP_BYTES, MAX_MAP_CELLS, MAX_YAML_BYTES

__all__ = ["MapError", "read_movingai", "read_occupancy"]

#: MovingAI terrain characters: passable and impassable.
FREE_CHARS = ".GS"
BLOCKED_CHARS = "@OTW"

_LUT = np.full(256, 2, dtype=np.uint8)  # 0 free, 1 blocked, 2 unknown character
_LUT[np.frombuffer(FREE_CHARS.encode(), dtype=np.uint8)] = 0
_LUT[np.frombuffer(BLOCKED_CHARS.encode(), dtype=np.uint8)] = 1


class MapError(Exception):
    """A map file that cannot be used.

    ``str()`` is one line: ``<file>: line <L>: <what>`` or ``<file>: <what>``.

    Parameters
    ----------
    file : str or os.PathLike
        The map (or image) file.
    line : int or None
        1-based line of the problem in a text file, or None.
    message : str
        What is wrong and what is wanted.
    """

    def __init__(self, file, line: int | None, message: str):
        self.file = str(file)
        self.line = line
        self.message = message
        where = f"{self.file}: line {line}" if line is not None else self.file
        super().__init__(re.sub(r"[\r\n]+", " ", f"{where}: {message}"))

    def __reduce__(self):
        return type(self), (self.file, self.line, self.message)


# --------------------------------------------------------------------------
# Reading files
# --------------------------------------------------------------------------


def _read_bytes(path: Path) -> bytes:
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        raise MapError(path, None, "no such file") from None
    except OSError as exc:
        raise MapError(path, None, f"cannot read the file ({exc.strerror or exc})") from None
    if path.is_dir():
        raise MapError(path, None, "is a directory, not a map file")
    if size > MAX_MAP_BYTES:
        raise MapError(path, None, f"file is {size / 2**20:.1f} MiB, over the {MAX_MAP_BYTES // 2**20} MiB limit")
    try:
        with open(path, "rb") as handle:
            data = handle.read(MAX_MAP_BYTES + 1)
    except OSError as exc:
        raise MapError(path, None, f"cannot read the file ({exc.strerror or exc})") from None
    if len(data) > MAX_MAP_BYTES:
        raise MapError(path, None, f"file is larger than the {MAX_MAP_BYTES // 2**20} MiB limit")
    return data


def _header_int(path, lineno: int, key: str, value: str) -> int:
    if not re.fullmatch(r"[0-9]+", value):
        raise MapError(path, lineno, f"{key} must be a positive whole number (got {value[:20]!r})")
    number = int(value)
    if number < 1:
        raise MapError(path, lineno, f"{key} must be at least 1 (got {number})")
    return number


# --------------------------------------------------------------------------
# MovingAI .map
# --------------------------------------------------------------------------


def read_movingai(path) -> np.ndarray:
    """Read a MovingAI ``.map`` file.

    The header has the lines ``type <name>``, ``height <H>`` and
    ``width <W>`` (in any order, each once), then the line ``map``, then H
    rows of W characters: ``.``, ``G``, ``S`` are free and ``@``, ``O``,
    ``T``, ``W`` are blocked. Blank lines after the last row are ignored.

    Parameters
    ----------
    path : str or os.PathLike
        The map file.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` bool, True where the cell is blocked; row 0 is the file's
        first row (the top of the map).

    Raises
    ------
    MapError
        Missing or unreadable file, malformed header, rows that disagree with
        the header's size, or an unknown character (with its line).
    """
    path = Path(path)
    text = _read_bytes(path).decode("latin-1")
    lines = text.split("\n")
    header, at, k = _movingai_header(path, lines)
    height, width = int(header["height"]), int(header["width"])
    if height * width > MAX_MAP_CELLS:
        raise MapError(path, None, f"{height} x {width} cells is over the {MAX_MAP_CELLS}-cell limit")
    rows = _movingai_rows(path, lines, k, height, width, at)
    return _movingai_codes(path, rows, k, height, width) == 1


def _movingai_header(path: Path, lines: list[str]) -> tuple[dict, dict[str, int], int]:
    """The header's values, the line of each, and the index of the first line after ``map``."""
    header: dict[str, int | str] = {}
    at: dict[str, int] = {}
    k = 0
    while True:
        if k >= len(lines):
            missing = [key for key in ("type", "height", "width") if key not in header]
            what = f"missing header line(s) {', '.join(missing)} and " if missing else ""
            raise MapError(path, None, f"{what}no 'map' line; a MovingAI map starts with type, height, width, map")
        lineno, line = k + 1, lines[k].strip()
        k += 1
        if not line:
            continue
        word, _, value = line.partition(" ")
        word, value = word.lower(), value.strip()
        if word == "map" and not value:
            break
        if word not in ("type", "height", "width"):
            raise MapError(
                path, lineno, f"unexpected header line {line[:30]!r}; the header is type, height, width, then map"
            )
        if word in header:
            raise MapError(path, lineno, f"{word} is given twice")
        if not value:
            raise MapError(path, lineno, f"{word} needs a value")
        header[word] = value if word == "type" else _header_int(path, lineno, word, value)
        at[word] = lineno
    missing = [key for key in ("type", "height", "width") if key not in header]
    if missing:
        raise MapError(path, k, f"header line(s) {', '.join(missing)} missing before 'map'")
    return header, at, k


def _movingai_rows(path: Path, lines: list[str], k: int, height: int, width: int, at: dict[str, int]) -> list[str]:
    """The map rows (from line index ``k`` on), as many and as long as the header says."""
    rows = [row.rstrip("\r \t") for row in lines[k:]]
    while rows and not rows[-1]:
        rows.pop()
    if len(rows) > height:
        raise MapError(path, k + height + 1, f"more than {height} map rows; the header (line {at['height']}) says height {height}")
    if len(rows) < height:
        raise MapError(path, at["height"], f"height is {height}, but the file has {len(rows)} map rows")
    lengths = np.fromiter((len(r) for r in rows), dtype=np.int64, count=height)
    bad = np.flatnonzero(lengths != width)
    if len(bad):
        r = int(bad[0])
        raise MapError(path, k + r + 1, f"row {r} has {lengths[r]} characters, but the header says width {width}")
    return rows


def _movingai_codes(path: Path, rows: list[str], k: int, height: int, width: int) -> np.ndarray:
    """``(H, W)`` codes of the rows' characters: 0 free, 1 blocked; an unknown character is an error."""
    codes = _LUT[np.frombuffer("".join(rows).encode("latin-1"), dtype=np.uint8)].reshape(height, width)
    unknown = np.argwhere(codes == 2)
    if len(unknown):
        r, c = (int(v) for v in unknown[0])
        raise MapError(
            path, k + r + 1,
            f"unknown character {rows[r][c]!r} at column {c + 1}; free cells are {FREE_CHARS!r},"
            f" blocked cells {BLOCKED_CHARS!r}",
        )
    return codes


# --------------------------------------------------------------------------
# ROS map_server occupancy maps
# --------------------------------------------------------------------------


def _yaml_lines(text: str) -> dict:
    """1-based line of each top-level key of a YAML mapping (for messages)."""
    import yaml

    node = yaml.compose(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    if not isinstance(node, yaml.MappingNode):
        return {}
    return {k.value: k.start_mark.line + 1 for k, _ in node.value if isinstance(k, yaml.ScalarNode)}


def _brief(value) -> str:
    """A short rendering of a YAML value that never walks a nested (possibly aliased) structure."""
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    text = repr(value)
    return text if len(text) <= 30 else text[:27] + "..."


def _ros_number(path, lines, data, key, default=None, *, lo=None, hi=None, strict_lo=False):
    if key not in data:
        if default is None:
            raise MapError(path, None, f"missing key {key!r}")
        return default
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise MapError(path, lines.get(key), f"{key} must be a number (got {_brief(value)})")
    value = float(value)
    if lo is not None and (value <= lo if strict_lo else value < lo):
        raise MapError(path, lines.get(key), f"{key} must be {'greater than' if strict_lo else 'at least'} {lo:g} (got {value:g})")
    if hi is not None and value > hi:
        raise MapError(path, lines.get(key), f"{key} must be at most {hi:g} (got {value:g})")
    return value


def _image_values(path: Path) -> np.ndarray:
    """Grey level of every pixel in [0, 1] (0 black, 1 white); colour channels are averaged."""
    from PIL import Image, UnidentifiedImageError

    _read_bytes(path)  # existence, size limit
    try:
        with Image.open(path) as img:
            w, h = img.size
            if w * h > MAX_MAP_CELLS:
                raise MapError(path, None, f"{h} x {w} pixels is over the {MAX_MAP_CELLS}-cell limit")
            mode = img.mode
            if mode in ("I;16", "I;16B", "I;16L", "I"):
                arr = np.asarray(img.convert("I"), dtype=float)
                top = 65535.0 if mode.startswith("I;16") or arr.max(initial=0) > 255 else 255.0
                values = arr / top
            elif mode == "F":
                values = np.asarray(img, dtype=float)
                values = values / max(float(values.max(initial=0.0)), 1.0)
            elif mode in ("1", "L", "P"):
                values = np.asarray(img.convert("L"), dtype=float) / 255.0
            else:  # LA, RGB, RGBA, CMYK, ...: mean of the colour channels, alpha ignored
                values = np.asarray(img.convert("RGB"), dtype=float).mean(axis=2) / 255.0
    except MapError:
        raise
    except (UnidentifiedImageError, Image.DecompressionBombError, OSError, ValueError, SyntaxError) as exc:
        raise MapError(path, None, f"cannot read the image ({exc})") from None
    return np.clip(values, 0.0, 1.0)


@dataclass(frozen=True)
class _Occupancy:
    blocked: np.ndarray
    resolution: float
    origin: tuple[float, float]
    files: tuple[Path, ...]


def read_occupancy(path, unknown: str = "blocked") -> _Occupancy:
    """Read a ROS map_server map: its YAML description and the PGM/PNG image it names.

    Keys used: ``image`` (relative to the YAML file), ``resolution`` (m per
    pixel), ``origin`` ``[x, y, yaw]`` (the bottom-left pixel's corner; yaw
    must be 0), ``occupied_thresh`` (default 0.65), ``free_thresh`` (default
    0.196), ``negate`` (default 0) and ``mode`` (``trinary`` or ``scale``;
    ``raw`` is refused). A pixel of grey level ``v`` in [0, 1] has occupancy
    ``p = 1 - v`` (``p = v`` with ``negate``); it is blocked when
    ``p > occupied_thresh``, free when ``p < free_thresh``, and unknown in
    between.

    Parameters
    ----------
    path : str or os.PathLike
        The YAML file.
    unknown : {'blocked', 'free'}
        What unknown pixels become.

    Returns
    -------
    object
        With ``blocked`` (``(H, W)`` bool, row 0 the image's top row),
        ``resolution``, ``origin`` ``(x, y)`` and ``files`` (the files read).

    Raises
    ------
    MapError
        Missing file, YAML that is not a map description, a bad value (with
        its line), or an image that cannot be read.
    """
    path = Path(path)
    data, lines = _ros_description(path)
    image, resolution, occupied, free, negate, origin = _ros_settings(path, data, lines)
    image_path = Path(image) if os.path.isabs(image) else path.parent / image
    values = _image_values(image_path)
    blocked = _ros_blocked(values, negate, occupied, free, unknown)
    return _Occupancy(blocked, resolution, (float(origin[0]), float(origin[1])), (path, image_path))


def _ros_description(path: Path) -> tuple[dict, dict]:
    """The map description's YAML mapping, and the line of each of its top-level keys."""
    import yaml

    raw = _read_bytes(path)
    if len(raw) > MAX_YAML_BYTES:
        raise MapError(path, None, f"file is over the {MAX_YAML_BYTES // 1024} KiB limit for map descriptions")
    try:
        text = raw.decode("utf-8")
        data = yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
        lines = _yaml_lines(text)
    except UnicodeDecodeError:
        raise MapError(path, None, "not UTF-8 text; a ROS map description is a YAML file") from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        raise MapError(path, mark.line + 1 if mark else None, f"invalid YAML ({exc.problem or exc.context})") from None
    except yaml.YAMLError as exc:
        raise MapError(path, None, f"invalid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise MapError(path, None, "must be a mapping with image, resolution, origin (a ROS map_server YAML file)")
    return data, lines


def _ros_settings(path: Path, data: dict, lines: dict) -> tuple:
    """``image``, ``resolution``, the two thresholds, ``negate`` and ``origin``, each checked (``mode`` too)."""
    image = data.get("image")
    if not isinstance(image, str) or not image:
        raise MapError(path, lines.get("image"), "missing key 'image'" if image is None else "image must be a file name")
    resolution = _ros_number(path, lines, data, "resolution", lo=0.0, strict_lo=True)
    occupied = _ros_number(path, lines, data, "occupied_thresh", 0.65, lo=0.0, hi=1.0)
    free = _ros_number(path, lines, data, "free_thresh", 0.196, lo=0.0, hi=1.0)
    if free > occupied:
        raise MapError(path, lines.get("free_thresh"), f"free_thresh ({free:g}) must not exceed occupied_thresh ({occupied:g})")
    negate = data.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise MapError(path, lines.get("negate"), f"negate must be 0 or 1 (got {_brief(negate)})")
    mode = data.get("mode", "trinary")
    if not isinstance(mode, str) or mode not in ("trinary", "scale"):
        raise MapError(path, lines.get("mode"), f"mode must be trinary or scale (got {_brief(mode)})")
    return image, resolution, occupied, free, negate, _ros_origin(path, data, lines)


def _ros_origin(path: Path, data: dict, lines: dict) -> list:
    """``origin`` as ``[x, y]`` or ``[x, y, yaw]`` finite numbers, with yaw 0."""
    origin = data.get("origin")
    if origin is None:
        raise MapError(path, None, "missing key 'origin'")
    if (not isinstance(origin, list) or len(origin) not in (2, 3)
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in origin)):
        got = f"{len(origin)} items" if isinstance(origin, list) else _brief(origin)
        raise MapError(path, lines.get("origin"), f"origin must be [x, y, yaw] numbers (got {got})")
    if len(origin) == 3 and abs(float(origin[2])) > 1e-12:
        raise MapError(path, lines.get("origin"), f"origin yaw must be 0; rotated maps are not supported (got {origin[2]})")
    return origin


def _ros_blocked(values: np.ndarray, negate, occupied: float, free: float, unknown: str) -> np.ndarray:
    """Blocked pixels: occupancy over ``occupied``, and the unknown ones too when ``unknown`` is 'blocked'."""
    occupancy = values if negate else 1.0 - values
    blocked = occupancy > occupied
    if unknown == "blocked":
        blocked |= occupancy >= free
    elif unknown != "free":
        raise ValueError(f"unknown must be 'blocked' or 'free', got {unknown!r}")
    return blocked
