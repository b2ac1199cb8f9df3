"""From a scenario to its static world and the roadmap each robot needs (built or cached)."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .collision import StaticWorld
from .geometry import place, polygons, shape_vertices
from .roadmap import Roadmap, RoadmapCache, build_roadmap, roadmap_key

__all__ = ["static_world", "RoadmapSpec", "roadmap_specs", "get_roadmap"]


def static_world(scenario) -> StaticWorld:
    """The floor and the placed static obstacles of a scenario, grown by ``planner.dilation``."""
    polys = [
        polygons(place(shape_vertices(o.shape), np.asarray(o.pose)))[0] for o in scenario.static_obstacles
    ]
    return StaticWorld(scenario.floor.width, scenario.floor.height, polys, scenario.planner.dilation)


@dataclass(frozen=True)
class RoadmapSpec:
    """One roadmap a scenario needs: a footprint, its rotation setting, and who uses it."""

    key: str
    verts: np.ndarray
    rotation: bool
    heading: float
    robots: tuple[str, ...]


def _payload(scenario, verts, rotation, heading) -> dict:
    p = scenario.planner
    return {
        "floor": [scenario.floor.width, scenario.floor.height],
        "static": [o.model_dump(mode="json") for o in scenario.static_obstacles],
        "footprint": np.round(verts, 12).tolist(),
        "rotation": rotation,
        "heading": None if rotation else heading,
        "planner": {
            "samples": p.samples, "min_edges": p.min_edges, "max_edge": p.max_edge, "dilation": p.dilation,
            "resolution": p.resolution.model_dump(mode="json"), "seed": p.seed,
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
    for robot in scenario.robots:
        for shape in footprints_of(robot):
            verts = shape_vertices(shape)
            heading = float(robot.start[2])
            key = roadmap_key(_payload(scenario, verts, robot.rotation, heading))
            entry = found.setdefault(key, [verts, robot.rotation, heading, []])
            if robot.name not in entry[3]:
                entry[3].append(robot.name)
    return [RoadmapSpec(k, v[0], v[1], v[2], tuple(v[3])) for k, v in found.items()]


def get_roadmap(spec: RoadmapSpec, world: StaticWorld, planner, cache: RoadmapCache | None):
    """The roadmap of ``spec`` from the cache, or built (and saved) when missing.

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
    rm: Roadmap = build_roadmap(world, spec.verts, planner, rotation=spec.rotation, heading=spec.heading, key=spec.key)
    if cache is not None:
        cache.save(rm)
    return rm, False, time.perf_counter() - t0
