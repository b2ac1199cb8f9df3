"""A scenario's floor and static obstacles, as the :class:`~swarmplan_cli.geometry.StaticWorld` every roadmap of
it is checked against (the last few kept by content)."""

from __future__ import annotations

import hashlib
import json

import numpy as np

from ..geometry import StaticWorld
from ..scenario import obstacle_cells, static_polygons
from ..util import Kept

__all__ = ["static_world"]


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
        entry = o.model_dump(mode="json", exclude={"grid", "occupancy"})
        # a shape's rotate left out (null) is dropped, so keys made before it existed still hold
        shape = entry["shape"]
        for part in [shape] + [v for v in shape.values() if isinstance(v, dict)]:
            if part.get("rotate", 0) is None:
                del part["rotate"]
        return entry
    boxes = np.ascontiguousarray(obstacle_cells(o).boxes, dtype="<f8")
    return {"name": o.name, "map": hashlib.sha256(boxes.tobytes()).hexdigest()}
