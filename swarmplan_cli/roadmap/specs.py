"""The roadmaps a scenario needs, one per kind of robot, and each one read from the cache or built."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..geometry import StaticWorld, shape_vertices
from ..scenario import lattice_frame
from .cache import RoadmapCache, roadmap_key
from .floor import _static_entry
from .graph import Roadmap
from .lattice import CORNER_CELLS, CORNER_OFFSET, CORNER_SPACING
from .prm import build_roadmap

__all__ = ["RoadmapSpec", "roadmap_specs", "get_roadmap"]


@dataclass(frozen=True)
class RoadmapSpec:
    """One roadmap a scenario needs: a footprint, its rotation setting, and who uses it."""

    key: str
    verts: np.ndarray
    rotation: bool
    heading: float
    robots: tuple[str, ...]
    lattice: tuple | None = None  # (cell, (x, y) origin, connect) of a lattice roadmap; None: PRM
    reach: float | None = None  # a lattice's any-angle reach in cells (planner.moves any-angle); None: connect only
    shape: object = None  # the scenario shape of the footprint (the first robot's that has it)


def _payload(scenario, verts, rotation, heading, lattice, static, reach=None) -> dict:
    """Everything one roadmap of the scenario depends on, for its key (:func:`.cache.roadmap_key`)."""
    p = scenario.planner
    if lattice is None:
        roadmap = {"kind": "prm", "samples": p.samples, "min_edges": p.min_edges, "seed": p.seed}
    else:
        cell, origin, connect = lattice
        roadmap = {"kind": "lattice", "cell": cell, "origin": list(origin), "connect": connect}
        if reach is not None:  # absent for roadmap moves: their keys (and cache files) are those of before
            roadmap["reach"] = reach
            if scenario.planner.lattice_corners:
                roadmap["corners"] = [CORNER_OFFSET, CORNER_SPACING, CORNER_CELLS]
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
    """The distinct roadmaps of a scenario, in robot file order; robots that share one are listed together.

    Parameters
    ----------
    scenario : scenario.Scenario

    Returns
    -------
    list of RoadmapSpec
        One per distinct key: robots (and legs) alike in footprint, rotation and
        heading share one.
    """
    found: dict[str, list] = {}
    lattice, reach = None, None
    if scenario.planner.roadmap is not None:
        cell, origin = lattice_frame(scenario)
        lattice = (cell, origin, int(scenario.planner.roadmap.lattice.connect))
        reach = scenario.planner.lattice_reach
    static = [_static_entry(o) for o in scenario.static_obstacles]  # the same for every robot
    keys: dict = {}
    for robot in scenario.robots:
        for shape in footprints_of(robot):
            verts = shape_vertices(shape)
            heading = float(robot.start[2])
            # robots alike share one key: same footprint, rotation and heading (as text: -0.0 is not 0.0 there)
            ask = (verts.tobytes(), robot.rotation, None if robot.rotation else repr(heading))
            if ask not in keys:
                keys[ask] = roadmap_key(_payload(scenario, verts, robot.rotation, heading, lattice, static, reach))
            key = keys[ask]
            entry = found.setdefault(key, [verts, robot.rotation, heading, [], shape])
            if robot.name not in entry[3]:
                entry[3].append(robot.name)
    return [RoadmapSpec(k, v[0], v[1], v[2], tuple(v[3]), lattice, reach, v[4]) for k, v in found.items()]


def get_roadmap(spec: RoadmapSpec, world: StaticWorld, planner, cache: RoadmapCache | None):
    """The roadmap of ``spec`` from the cache, or built (and saved) when missing.

    ``planner.roadmap`` chooses the kind: a lattice (:func:`.lattice.build_lattice`,
    over ``spec.lattice``'s cell, origin and neighbourhood) or, when None, the
    sampled PRM (:func:`.prm.build_roadmap`).

    Parameters
    ----------
    spec : RoadmapSpec
        From :func:`roadmap_specs`.
    world : StaticWorld
        The scenario's static world (:func:`.floor.static_world`).
    planner : scenario.Planner
    cache : RoadmapCache or None
        Where roadmaps are read and saved; None: always built, never saved.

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
            reach=spec.reach if spec.lattice is not None else planner.lattice_reach,
            corners=planner.lattice_corners,
        )
    else:
        rm = build_roadmap(world, spec.verts, planner, rotation=spec.rotation, heading=spec.heading, key=spec.key)
    if cache is not None:
        cache.save(rm)
    return rm, False, time.perf_counter() - t0
