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


def plan_entry(name, rows, *, solved=True, **extra) -> dict:
    """One robot of a hand-made plan.json: trajectory ``rows`` of ``[t, x, y, theta]``."""
    out = {
        "name": name,
        "solved": solved,
        "arrival_time": rows[-1][0] if solved else None,
        "path_length": 0.0,
        "wait_time": 0.0,
        "trajectory": [list(map(float, r)) for r in rows],
        "reason": None if solved else "no collision-free path on the roadmap before the horizon",
    }
    out.update(extra)
    return out


def plan_of(*entries) -> dict:
    """A hand-made plan.json document holding ``entries`` (see :func:`plan_entry`)."""
    solved = all(e["solved"] for e in entries)
    arrivals = [e["arrival_time"] for e in entries]
    return {
        "format": "swarmplan-plan/1",
        "scenario": {"name": "validate-test", "file": "x.yaml", "sha256": "0"},
        "solved": solved,
        "makespan": max(arrivals) if solved else None,
        "sum_of_arrival_times": sum(arrivals) if solved else None,
        "robots": list(entries),
    }


def validated_plan(sc, tmp_path):
    """``(fleet plan, plan.json document, validation report)`` of scenario ``sc``, checked by the dense-time validator."""
    from swarmplan_cli.check import validate_plan
    from swarmplan_cli.fleet import plan_scenario
    from swarmplan_cli.output import plan_document

    fleet = plan_scenario(sc, None)
    path = tmp_path / "s.yaml"
    path.write_text("x")
    doc = plan_document(sc, path, fleet)
    return fleet, doc, validate_plan(sc, doc)
