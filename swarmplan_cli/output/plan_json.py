"""plan.json: build the document of `spec/plan-format.md` and write it atomically."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from ..util import write_bytes_atomic
from ..geometry import shape_to_dict

__all__ = ["PLAN_FORMAT", "plan_document", "write_json"]

PLAN_FORMAT = "swarmplan-plan/1"


def plan_document(scenario, scenario_path, fleet) -> dict:
    """The plan.json mapping of a fleet plan.

    Parameters
    ----------
    scenario : Scenario
        The scenario planned.
    scenario_path : str or os.PathLike
        Its YAML file; the document records the path and the SHA-256 of its bytes.
    fleet : FleetPlan
        The fleet's plan (``swarmplan_cli.fleet.plan_scenario``).

    Returns
    -------
    dict
        The document of ``spec/plan-format.md`` (format ``PLAN_FORMAT``); robots in
        the fleet plan's order; ``done_time`` (arrival plus the last stop's dwell), ``stops`` and
        ``footprints`` only for robots with legs.
    """
    data = Path(scenario_path).read_bytes()
    specs = {r.name: r for r in scenario.robots}
    robots = []
    for r in fleet.robots:
        entry = {
            "name": r.name,
            "solved": r.solved,
            "arrival_time": r.arrival,
            "path_length": round(r.path_length, 9) if r.solved else None,
            "wait_time": round(max(r.wait_time, 0.0), 9) if r.solved else None,
            "trajectory": r.trajectory,
            "reason": r.reason,
        }
        legs = specs[r.name].legs
        if legs:
            # the arrival at the last stop plus its dwell: when the robot is done there (arrival_time stays the sum's)
            entry["done_time"] = r.arrival + legs[-1].dwell if r.solved else None
            entry["stops"] = r.stops if r.solved else []
            entry["footprints"] = [{"from": t, "shape": shape_to_dict(sh)} for t, sh in r.footprints]
        if fleet.groups:  # only when some robot was planned in a group: plans by priority alone keep their bytes
            entry["planned"] = getattr(r, "planned", "priority")
        robots.append(entry)
    solved = fleet.solved
    arrivals = [r.arrival for r in fleet.robots]
    p = scenario.planner
    doc = {
        "format": PLAN_FORMAT,
        "scenario": {"name": scenario.name, "file": str(scenario_path), "sha256": hashlib.sha256(data).hexdigest()},
        "solved": solved,
        "makespan": max(arrivals) if solved else None,
        "sum_of_arrival_times": sum(arrivals) if solved else None,
        "robots": robots,
        "order": {"planned": fleet.order, "attempts": fleet.attempts, "improve": dict(fleet.improve)},
        "roadmaps": fleet.roadmaps,
        "timing": {k: round(v, 4) for k, v in fleet.timing.items()},
        "settings": {
            "samples": p.samples, "min_edges": p.min_edges, "dilation": p.dilation, "margin": p.margin,
            "step": scenario.time.step, "horizon": scenario.time.horizon, "seed": p.seed,
            "reorder_attempts": p.reorder_attempts, "improve_attempts": p.improve_attempts,
            "order": p.order,
        },
    }
    if fleet.groups:
        doc["groups"] = [dict(g) for g in fleet.groups]
        doc["settings"].update(fleet=p.fleet, group_limit=p.group_limit, time_limit=p.time_limit)
    return doc


def write_json(path, doc: dict) -> None:
    """Write a JSON document atomically, UTF-8, with a final newline.

    Parameters
    ----------
    path : str or os.PathLike
        The file written (replaced whole, never left half-written).
    doc : dict
        The document; one-space indents, non-ASCII kept, NaN and infinities refused
        (``ValueError``).
    """
    write_bytes_atomic(path, (json.dumps(doc, indent=1, ensure_ascii=False, allow_nan=False) + "\n").encode("utf-8"))
