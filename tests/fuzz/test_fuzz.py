"""The fast slice of the scenario fuzzer: a fixed list of seeds through run, validate and render.

``make fuzz`` runs thousands of seeds (``tests/fuzz/run.py``); this slice keeps the properties of
:mod:`driver` in ``make test``, and seeds that once broke one.
"""

from __future__ import annotations

import collections

import pytest
import yaml

from driver import run_case, scenario_text
from scenarios import random_scenario
from swarmplan_cli.scenario import Scenario

#: Seeds that broke a property once: 5 and 26 (and 1291) crashed in cKDTree (roadmap/prm.py ``_tree``).
FOUND = [5, 26]
SEEDS = FOUND + [s for s in range(24) if s not in FOUND]


@pytest.mark.parametrize("seed", SEEDS)
def test_a_random_scenario_keeps_every_property(seed, tmp_path):
    case = run_case(seed, tmp_path, pictures=seed % 6 == 0, twice=seed % 4 == 0, render=seed % 3 == 0)
    assert case.exit_code in (0, 1, 2)
    assert not case.failures, case.failures


def test_the_same_seed_gives_the_same_scenario_and_another_seed_another():
    assert scenario_text(11) == scenario_text(11)
    assert scenario_text(11) != scenario_text(12)


def test_the_generator_reaches_every_feature():
    seen = collections.Counter()
    valid = 0
    for seed in range(300):
        data = random_scenario(seed)
        try:
            Scenario.model_validate(yaml.safe_load(yaml.safe_dump(data)))
            valid += 1
        except ValueError:
            pass
        p = data["planner"]
        seen["lattice" if "roadmap" in p else "prm"] += 1
        for key in ("max_edge", "margin", "resolution", "order", "improve_attempts", "reorder_attempts", "turning_slack"):
            seen[key] += key in p
        for o in data["static_obstacles"]:
            seen["static " + _kind(o["shape"])] += 1
        for o in data["dynamic_obstacles"]:
            m = o["motion"]
            seen["circle motion" if "circle" in m else "repeat" if m.get("repeat") else "waypoints"] += 1
            if "circle" in m:
                seen["heading " + m["circle"].get("heading", "tangent")] += 1
            for key in o.get("scale", []):
                seen["scale pair" if isinstance(key["value"], list) else "scale number"] += 1
        for r in data["robots"]:
            seen["robot " + _kind(r["shape"])] += 1
            seen["rotation" if r.get("rotation") else "no rotation"] += 1
            for key in ("turn_rate", "priority", "release", "speed", "reverse", "acceleration", "angular_acceleration"):
                seen[key] += key in r
            seen["differential"] += r.get("kinematics") == "differential"
            for leg in r.get("legs", []):
                seen["leg"] += 1
                seen["dwell"] += "dwell" in leg
                seen["footprint change"] += "shape" in leg
    kinds = ("rectangle", "regular", "circle", "ellipse", "polygon", "polygon off-centre", "polygon non-convex")
    wanted = ["lattice", "prm", "max_edge", "margin", "resolution", "order", "improve_attempts", "reorder_attempts",
              "turning_slack",
              "circle motion", "repeat", "waypoints", "heading tangent", "heading fixed", "scale pair", "scale number",
              "rotation", "no rotation", "turn_rate", "priority", "release", "speed", "leg", "dwell",
              "differential", "reverse", "acceleration", "angular_acceleration",
              "footprint change"] + [f"static {k}" for k in kinds] + [f"robot {k}" for k in kinds]
    assert [w for w in wanted if not seen[w]] == []
    assert valid == 300  # the schema takes every one (the checks may still refuse a few: exit 2)


def _kind(shape: dict) -> str:
    kind = next(iter(shape))
    if kind != "polygon":
        return kind
    import shapely

    pts = shape["polygon"]
    poly = shapely.Polygon(pts)
    if not poly.contains(shapely.Point(0, 0)):
        return "polygon off-centre"
    if poly.area < poly.convex_hull.area - 1e-9:
        return "polygon non-convex"
    return "polygon"
