"""Small scenario builders shared by the tests."""

from __future__ import annotations

import copy

from swarmplan_cli.scenario import Scenario

BASE = {
    "version": 1,
    "name": "t",
    "floor": {"width": 10.0, "height": 10.0},
    "time": {"horizon": 40.0, "step": 0.05},
    "planner": {"samples": 300, "min_edges": 6, "dilation": 0.05, "seed": 1},
    "static_obstacles": [
        {"name": "block", "shape": {"rectangle": {"width": 2.0, "height": 4.0}}, "pose": [5.0, 5.0, 0]},
        {"name": "ell", "shape": {"polygon": [[1, 6], [3, 6], [3, 6.5], [1.5, 6.5], [1.5, 8], [1, 8]]}, "pose": [0, 0, 0]},
    ],
    "dynamic_obstacles": [],
    "robots": [
        {"name": "r1", "shape": {"regular": {"sides": 8, "radius": 0.3}}, "start": [1.0, 1.0, 0], "goal": [9.0, 9.0, 0]},
    ],
}


def scenario(**changes) -> Scenario:
    """The base scenario with top-level keys replaced."""
    data = copy.deepcopy(BASE)
    data.update(copy.deepcopy(changes))
    return Scenario.model_validate(data)


def write(tmp_path, data: dict, name: str = "s.yaml"):
    """Write a scenario mapping as YAML and return its path."""
    import yaml

    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path
