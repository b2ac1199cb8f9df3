"""A scenario's static obstacles placed on the floor, as polygons (map obstacles as their merged boxes)."""

from __future__ import annotations

import numpy as np
import shapely

from ..geometry import place, polygons, shape_vertices
from .map_cells import obstacle_cells

__all__ = ["static_polygons"]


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
    MapError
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
