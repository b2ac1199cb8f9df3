"""The files of a study: ``capacity.json``, ``capacity.csv``, and a failing trial's scenario and plan."""

from __future__ import annotations

import copy
import csv
import hashlib
import io
from pathlib import Path

import yaml

from ..output import write_json
from ..util import write_bytes_atomic
from .draw import trial_data

__all__ = ["CSV_COLUMNS", "write_failed_trial", "write_tables"]

CSV_COLUMNS = ("size", "trial", "seed", "success", "error", "reason", "robots", "planned", "makespan",
               "mean_delay", "max_delay", "plan_s", "plan_cpu_s", "violations")


def write_tables(doc: dict, out_dir: Path) -> None:
    """``capacity.json`` (the whole document) and ``capacity.csv`` (one row per trial), each atomically."""
    write_json(out_dir / "capacity.json", doc)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(CSV_COLUMNS)
    for t in doc["trials"]:
        writer.writerow(["" if t[c] is None else (f"{t[c]:.6g}" if isinstance(t[c], float) else t[c])
                         for c in CSV_COLUMNS])
    write_bytes_atomic(out_dir / "capacity.csv", buf.getvalue().encode("utf-8"))


def write_failed_trial(folder: Path, trial: dict, sc, path, planner: dict | None = None) -> None:
    """A failing trial as ``scenario.yaml`` and ``plan.json``, for ``swarmplan render``/``validate`` to read.

    Map files are named by absolute path, so the copy reads the study's own maps; ``planner``, the planner keys
    the study overrode (``capacity --time-limit``), are written into its planner block, so that it plans as the
    trial did.
    """
    data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    for o, model in zip(data.get("static_obstacles") or [], sc.static_obstacles):
        for kind, spec in (("grid", model.grid), ("occupancy", model.occupancy)):
            if spec is not None:
                o[kind]["file"] = str(spec.path().absolute())
    trial_doc = trial_data(data, copy.deepcopy(trial["robots_data"]), trial["size"], trial["trial"])
    if planner:
        trial_doc["planner"] = {**(trial_doc.get("planner") or {}), **planner}
    trial_yaml = yaml.safe_dump(trial_doc, sort_keys=False).encode("utf-8")
    scenario_file = folder / "scenario.yaml"
    write_bytes_atomic(scenario_file, trial_yaml)
    plan = dict(trial["plan"])
    plan["scenario"] = {**plan["scenario"], "file": str(scenario_file), "sha256": hashlib.sha256(trial_yaml).hexdigest()}
    write_json(folder / "plan.json", plan)
