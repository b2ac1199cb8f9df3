"""A scenario's floor and static obstacles, as the :class:`~swarmplan_cli.geometry.StaticWorld` every roadmap of
it is checked against (the last few kept by content)."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import shapely

from ..geometry import StaticWorld, place, polygons, shape_vertices
from ..scenario import obstacle_cells
from ..util import Kept

__all__ = ["static_world", "static_polygons"]


def static_polygons(scenario) -> list:
    """Every static obstacle placed in the floor frame: one polygon per shape, one rectangle per merged map box.

    Parameters
    ----------
    scenario : scenario.Scenario

    Returns
    -------
    list of shapely.Polygon
        Not dilated, in file order; a map obstacle contributes one rectangle per merged box.

    Raises
    ------
    maps.MapError
        A map file cannot be used (it changed since the scenario was loaded).
    """
    polys = []
    for o in scenario.static_obstacles:
        if o.shape is not None:
            polys.append(polygons(place(shape_vertices(o.shape), np.asarray(o.pose)))[0])
        else:
            b = obstacle_cells(o).boxes
            polys.extend(shapely.box(b[:, 0], b[:, 1], b[:, 2], b[:, 3]).tolist())
    return polys


def static_world(scenario) -> StaticWorld:
    """The floor and the placed static obstacles (map cells included) of a scenario, grown by ``planner.dilation``.

    The last few are kept by content: scenarios on one floor (``swarmplan check`` of a folder, a benchmark)
    share one, its grown obstacles and their tree made once (see docs/design/roadmap.md, 'Kept in memory').
    """
    p = scenario.planner
    key = json.dumps([scenario.floor.width, scenario.floor.height, p.dilation,
                      [_static_entry(o) for o in scenario.static_obstacles]], sort_keys=True)
    world = _WORLDS.get(key)
    if world is None:
        world = StaticWorld(scenario.floor.width, scenario.floor.height, static_polygons(scenario), p.dilation)
        _WORLDS.put(key, world)
    return world


WORLDS_KEPT = 4
_WORLDS = Kept(limit=WORLDS_KEPT)  # content key -> StaticWorld


def _static_entry(o) -> dict:
    """An obstacle for the cache key: a map by the hash of its merged boxes (its content), not its path."""
    if o.shape is not None:
        return o.model_dump(mode="json", exclude={"grid", "occupancy"})
    boxes = np.ascontiguousarray(obstacle_cells(o).boxes, dtype="<f8")
    return {"name": o.name, "map": hashlib.sha256(boxes.tobytes()).hexdigest()}
