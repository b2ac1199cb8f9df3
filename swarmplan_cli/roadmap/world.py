"""From a scenario to its static world and the roadmap each robot needs (built or cached)."""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass

import numpy as np
import shapely

from ..geometry import StaticWorld
from ..geometry import place, polygons, shape_vertices
from ..util import Kept
from ..scenario import lattice_frame, obstacle_cells
from .prm import Roadmap, RoadmapCache, build_roadmap, roadmap_key

__all__ = ["static_world", "static_polygons", "RoadmapSpec", "roadmap_specs", "get_roadmap"]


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
    share one, its grown obstacles and their tree made once.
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


@dataclass(frozen=True)
class RoadmapSpec:
    """One roadmap a scenario needs: a footprint, its rotation setting, and who uses it."""

    key: str
    verts: np.ndarray
    rotation: bool
    heading: float
    robots: tuple[str, ...]
    lattice: tuple | None = None  # (cell, (x, y) origin, connect) of a lattice roadmap; None: PRM


def _static_entry(o) -> dict:
    """An obstacle for the cache key: a map by the hash of its merged boxes (its content), not its path."""
    if o.shape is not None:
        return o.model_dump(mode="json", exclude={"grid", "occupancy"})
    boxes = np.ascontiguousarray(obstacle_cells(o).boxes, dtype="<f8")
    return {"name": o.name, "map": hashlib.sha256(boxes.tobytes()).hexdigest()}


def _payload(scenario, verts, rotation, heading, lattice, static) -> dict:
    p = scenario.planner
    if lattice is None:
        roadmap = {"kind": "prm", "samples": p.samples, "min_edges": p.min_edges, "seed": p.seed}
    else:
        cell, origin, connect = lattice
        roadmap = {"kind": "lattice", "cell": cell, "origin": list(origin), "connect": connect}
    return {
        "floor": [scenario.floor.width, scenario.floor.height],
        "static": static,
        "footprint": np.round(verts, 12).tolist(),
        "rotation": rotation,
        "heading": None if rotation else heading,
        "roadmap": roadmap,
        "planner": {
            "max_edge": p.max_edge, "dilation": p.dilation, "resolution": p.resolution.model_dump(mode="json"),
        },
    }


def footprints_of(robot) -> list:
    """Every shape a robot has during its mission: its own, then each leg's new one."""
    shapes = [robot.shape]
    for leg in robot.legs or []:
        if leg.shape is not None:
            shapes.append(leg.shape)
    return shapes


def roadmap_specs(scenario) -> list[RoadmapSpec]:
    """The distinct roadmaps of a scenario, in robot file order; robots that share one are listed together."""
    found: dict[str, list] = {}
    lattice = None
    if scenario.planner.roadmap is not None:
        cell, origin = lattice_frame(scenario)
        lattice = (cell, origin, int(scenario.planner.roadmap.lattice.connect))
    static = [_static_entry(o) for o in scenario.static_obstacles]  # the same for every robot
    keys: dict = {}
    for robot in scenario.robots:
        for shape in footprints_of(robot):
            verts = shape_vertices(shape)
            heading = float(robot.start[2])
            # robots alike share one key: same footprint, rotation and heading (as text: -0.0 is not 0.0 there)
            ask = (verts.tobytes(), robot.rotation, None if robot.rotation else repr(heading))
            if ask not in keys:
                keys[ask] = roadmap_key(_payload(scenario, verts, robot.rotation, heading, lattice, static))
            key = keys[ask]
            entry = found.setdefault(key, [verts, robot.rotation, heading, []])
            if robot.name not in entry[3]:
                entry[3].append(robot.name)
    return [RoadmapSpec(k, v[0], v[1], v[2], tuple(v[3]), lattice) for k, v in found.items()]


def get_roadmap(spec: RoadmapSpec, world: StaticWorld, planner, cache: RoadmapCache | None):
    """The roadmap of ``spec`` from the cache, or built (and saved) when missing.

    ``planner.roadmap`` chooses the kind: a lattice (:func:`lattice.build_lattice`,
    over ``spec.lattice``'s cell, origin and neighbourhood) or, when None, the
    sampled PRM (:func:`roadmap.build_roadmap`).

    Returns
    -------
    (Roadmap, bool, float)
        The roadmap, whether it came from the cache, and the seconds spent.
    """
    t0 = time.perf_counter()
    if cache is not None:
        hit = cache.load(spec.key)
        if hit is not None:
            return hit, True, time.perf_counter() - t0
    if planner.roadmap is not None:
        from .lattice import build_lattice

        cell, origin, connect = spec.lattice or (
            planner.roadmap.lattice.cell or 1.0, planner.roadmap.lattice.origin or (0.0, 0.0),
            planner.roadmap.lattice.connect,
        )
        rm: Roadmap = build_lattice(
            world, spec.verts, planner, rotation=spec.rotation, heading=spec.heading, key=spec.key,
            cell=cell, origin=origin, connect=connect,
        )
    else:
        rm = build_roadmap(world, spec.verts, planner, rotation=spec.rotation, heading=spec.heading, key=spec.key)
    if cache is not None:
        cache.save(rm)
    return rm, False, time.perf_counter() - t0
