"""Map cells on the floor: blocked cells merged into rectangles, map obstacles, the lattice frame.

A map's blocked cells (a boolean grid read by :mod:`.map_files`, row 0 the top row) become few
axis-aligned rectangles (:func:`merge_cells`): runs of blocked cells are merged along each row, then
runs with the same columns in consecutive rows are merged into one rectangle. The rectangles cover
exactly the blocked cells and nothing else.

Placement in the scenario frame (origin bottom-left, y up): with ``H`` rows, cell size ``cell`` and
bottom-left corner ``origin``, cell ``(i, j)`` is the square
``origin + cell * ([j, j + 1] x [H - 1 - i, H - i])``.

A map is read once and kept while its files are unchanged (:func:`load_grid`,
:func:`load_occupancy`). :func:`obstacle_cells` gives a scenario's map obstacle as cells,
:func:`lattice_frame` the cell and origin of its lattice roadmap, and :func:`expand_maps` the same
scenario with map obstacles as rectangle ``shape`` obstacles.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..util import Kept
from .map_files import read_movingai, read_occupancy
from .models import Rectangle, Shape, StaticObstacle

__all__ = [
    "MapCells",
    "merge_cells",
    "cell_boxes",
    "load_grid",
    "load_occupancy",
    "obstacle_cells",
    "lattice_frame",
    "expand_maps",
]


@dataclass(frozen=True)
class MapCells:
    """A map placed in the scenario frame.

    Attributes
    ----------
    blocked : numpy.ndarray
        ``(H, W)`` bool, True where a cell is blocked; row 0 is the top row.
    cell : float
        Cell size (m).
    origin : tuple of float
        Scenario-frame position of the map's bottom-left corner.
    boxes : numpy.ndarray
        ``(k, 4)`` merged rectangles ``(x0, y0, x1, y1)`` covering exactly the
        blocked cells.
    """

    blocked: np.ndarray
    cell: float
    origin: tuple[float, float]
    boxes: np.ndarray

    @property
    def size(self) -> tuple[float, float]:
        """Width and height of the map (m)."""
        h, w = self.blocked.shape
        return w * self.cell, h * self.cell


# --------------------------------------------------------------------------
# Cells to rectangles
# --------------------------------------------------------------------------


def merge_cells(blocked: np.ndarray) -> np.ndarray:
    """Merge blocked cells into few axis-aligned rectangles of cells.

    Runs of blocked cells are found along every row; runs with the same first
    and last column in consecutive rows are then merged into one rectangle.

    Parameters
    ----------
    blocked : numpy.ndarray
        ``(H, W)`` bool grid; row 0 is the top row.

    Returns
    -------
    numpy.ndarray
        ``(k, 4)`` int64 rows ``(row0, row1, col0, col1)``, half-open: the
        rectangle holds rows ``row0 .. row1 - 1`` and columns
        ``col0 .. col1 - 1``. They do not overlap and cover exactly the
        blocked cells; sorted by ``row0``, then ``col0``.

    Examples
    --------
    >>> merge_cells(np.array([[1, 1, 0], [1, 1, 0], [0, 0, 1]], dtype=bool)).tolist()
    [[0, 2, 0, 2], [2, 3, 2, 3]]
    """
    blocked = np.asarray(blocked, dtype=bool)
    if blocked.ndim != 2:
        raise ValueError("blocked must be a 2-D grid")
    h, w = blocked.shape
    padded = np.zeros((h, w + 2), dtype=np.int8)
    padded[:, 1:-1] = blocked
    step = np.diff(padded, axis=1)
    rows, c0 = np.nonzero(step == 1)  # row-major order: starts and ends pair up within a row
    _, c1 = np.nonzero(step == -1)
    if len(rows) == 0:
        return np.zeros((0, 4), dtype=np.int64)
    order = np.lexsort((rows, c1, c0))
    rows, c0, c1 = rows[order], c0[order], c1[order]
    new = np.ones(len(rows), dtype=bool)
    new[1:] = (c0[1:] != c0[:-1]) | (c1[1:] != c1[:-1]) | (rows[1:] != rows[:-1] + 1)
    first = np.flatnonzero(new)
    last = np.append(first[1:], len(rows)) - 1
    out = np.column_stack([rows[first], rows[last] + 1, c0[first], c1[first]]).astype(np.int64)
    return out[np.lexsort((out[:, 2], out[:, 0]))]


def cell_boxes(blocked: np.ndarray, cell: float = 1.0, origin=(0.0, 0.0)) -> np.ndarray:
    """The merged rectangles of a blocked-cell grid in the scenario frame.

    Parameters
    ----------
    blocked : numpy.ndarray
        ``(H, W)`` bool grid; row 0 is the top row.
    cell : float
        Cell size (m).
    origin : sequence of float
        Scenario-frame position of the grid's bottom-left corner.

    Returns
    -------
    numpy.ndarray
        ``(k, 4)`` float rows ``(x0, y0, x1, y1)``; cell ``(i, j)`` is
        ``origin + cell * ([j, j + 1] x [H - 1 - i, H - i])``.
    """
    h = np.asarray(blocked).shape[0]
    r = merge_cells(blocked).astype(float)
    ox, oy = float(origin[0]), float(origin[1])
    return np.column_stack([
        ox + r[:, 2] * cell, oy + (h - r[:, 1]) * cell, ox + r[:, 3] * cell, oy + (h - r[:, 0]) * cell,
    ])


# --------------------------------------------------------------------------
# Cached loading
# --------------------------------------------------------------------------

# kept while the files are unchanged: see docs/design/scenario.md, 'Kept map cells'
_CACHE_SIZE = 16
_CACHE = Kept(limit=_CACHE_SIZE)  # key -> (stamp of the files read, MapCells)


def _stamp(files) -> tuple:
    out = []
    for f in files:
        try:
            st = os.stat(f)
            out.append((str(f), st.st_mtime_ns, st.st_size))
        except OSError:
            out.append((str(f), None, None))
    return tuple(out)


def _cached(key: tuple, build, *args):
    """The cells kept under ``key`` while the files they were read from are unchanged, else ``build(*args)``."""
    hit = _CACHE.get(key)
    if hit is not None and _stamp(f for f, _, _ in hit[0]) == hit[0]:
        return hit[1]
    cells, files = build(*args)
    stamp = _stamp(files)
    cells.blocked.setflags(write=False)
    cells.boxes.setflags(write=False)
    _CACHE.put(key, (stamp, cells))
    return cells


def _build_grid(path: Path, cell, origin: tuple[float, float]):
    """A MovingAI map read and placed, and the files read."""
    blocked = read_movingai(path)
    return MapCells(blocked, float(cell), origin, cell_boxes(blocked, cell, origin)), (path,)


def _build_occupancy(path: Path, where: tuple[float, float] | None, unknown: str):
    """A ROS map read and placed (at ``where``, else at its YAML's origin), and the files read."""
    occ = read_occupancy(path, unknown)
    at = occ.origin if where is None else where
    return MapCells(occ.blocked, occ.resolution, at, cell_boxes(occ.blocked, occ.resolution, at)), occ.files

def load_grid(path, cell: float = 1.0, origin=(0.0, 0.0)) -> MapCells:
    """A MovingAI map placed in the scenario frame (read once, then cached while the file is unchanged).

    Parameters
    ----------
    path : str or os.PathLike
        The ``.map`` file.
    cell : float
        Cell size (m).
    origin : sequence of float
        Scenario-frame position of the map's bottom-left corner.

    Returns
    -------
    MapCells

    Raises
    ------
    MapError
        See :func:`read_movingai`.
    """
    path = Path(path).absolute()
    origin = (float(origin[0]), float(origin[1]))
    return _cached(("grid", str(path), float(cell), origin), _build_grid, path, cell, origin)


def load_occupancy(path, origin=None, unknown: str = "blocked") -> MapCells:
    """A ROS map_server map placed in the scenario frame (cached while its files are unchanged).

    Parameters
    ----------
    path : str or os.PathLike
        The map's YAML file.
    origin : sequence of float, optional
        Scenario-frame position of the map's bottom-left corner; default the
        YAML's ``origin``.
    unknown : {'blocked', 'free'}
        What pixels between the two thresholds become.

    Returns
    -------
    MapCells
        ``cell`` is the map's ``resolution``.

    Raises
    ------
    MapError
        See :func:`read_occupancy`.
    """
    path = Path(path).absolute()
    where = None if origin is None else (float(origin[0]), float(origin[1]))
    return _cached(("occupancy", str(path), where, unknown), _build_occupancy, path, where, unknown)


def obstacle_cells(obstacle) -> MapCells | None:
    """The map of a static obstacle given by ``grid`` or ``occupancy``; None for a ``shape`` obstacle.

    Parameters
    ----------
    obstacle : scenario.StaticObstacle
        The obstacle; map paths come from ``grid.path()`` / ``occupancy.path()``
        (resolved against the scenario file's folder by the loader).

    Raises
    ------
    MapError
        The map file cannot be used.
    """
    grid = getattr(obstacle, "grid", None)
    if grid is not None:
        return load_grid(grid.path(), grid.cell, grid.origin)
    occ = getattr(obstacle, "occupancy", None)
    if occ is not None:
        return load_occupancy(occ.path(), occ.origin, occ.unknown)
    return None


def lattice_frame(scenario) -> tuple[float, tuple[float, float]]:
    """Cell size and origin of a scenario's lattice roadmap.

    ``planner.roadmap.lattice.cell`` and ``origin`` when given; otherwise those
    of the first map obstacle (a grid's ``cell`` and ``origin``, an occupancy
    map's resolution and origin), else 1.0 and ``(0, 0)``.

    Raises
    ------
    MapError
        A map needed for the defaults cannot be used.
    """
    lattice = scenario.planner.roadmap.lattice if scenario.planner.roadmap is not None else None
    cell = lattice.cell if lattice is not None else None
    origin = lattice.origin if lattice is not None else None
    if cell is None or origin is None:
        first = next((o for o in scenario.static_obstacles if o.shape is None), None)
        cells = obstacle_cells(first) if first is not None else None
        if cells is not None:
            cell = cells.cell if cell is None else cell
            origin = cells.origin if origin is None else origin
    cell = 1.0 if cell is None else float(cell)
    origin = (0.0, 0.0) if origin is None else (float(origin[0]), float(origin[1]))
    return cell, origin


def expand_maps(scenario):
    """The same scenario with every map obstacle replaced by its merged rectangles as ``shape`` obstacles.

    Each rectangle keeps the map obstacle's name. Tools that only know
    ``shape`` obstacles (the plan checker, pictures) see the same floor.

    Parameters
    ----------
    scenario : scenario.Scenario

    Returns
    -------
    scenario.Scenario
        ``scenario`` itself when it has no map obstacle.
    """
    if all(o.shape is not None for o in scenario.static_obstacles):
        return scenario
    out = []
    for o in scenario.static_obstacles:
        cells = obstacle_cells(o)
        if cells is None:
            out.append(o)
            continue
        b = cells.boxes
        for x0, y0, x1, y1 in b.tolist():
            out.append(StaticObstacle(
                name=o.name, shape=Shape(rectangle=Rectangle(width=x1 - x0, height=y1 - y0)),
                pose=((x0 + x1) / 2.0, (y0 + y1) / 2.0, 0.0),
            ))
    return scenario.model_copy(update={"static_obstacles": out})
