"""One trial of a capacity study, as a Dask job: what it carries, and what a worker does with it.

A job carries the scenario's text and the bytes of the map files it names (:func:`study_payload`), so a
worker needs no shared file system: it writes them once into a folder of its own, parses the scenario once
and keeps it, with its roadmap cache, for every later trial of the same study (:func:`run_trial`). The user's
cache folder is used when the worker can write to it, else a folder of the worker's own.

The delay of a robot is its arrival minus its travel time alone on the floor: the same robot, start and goal
planned with no other robot and no moving obstacle, on the same roadmap (``docs/design/study.md``); those
plans are kept per worker by ``(robot, start, goal)``.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import time
import warnings
from pathlib import Path

import yaml

from ..check import validate_plan
from ..fleet import plan_scenario
from ..output import plan_document
from ..roadmap import RoadmapCache, static_world
from ..scenario import parse_scenario
from ..util import Kept
from .draw import DrawError, draw_robots, trial_data

__all__ = ["run_trial", "study_payload"]

#: Violations quoted in a failing trial's reason.
QUOTED = 2


def study_payload(text: str, source: str, maps: dict[str, bytes]) -> dict:
    """What every job of a study carries: the scenario text, its name in messages, its map files' bytes."""
    digest = hashlib.sha256(text.encode())
    for name in sorted(maps):
        digest.update(name.encode() + b"\0" + maps[name])
    return {"text": text, "source": source, "maps": maps, "key": digest.hexdigest()}


class _Study:
    """A study as one worker keeps it: the files written out, the scenario parsed, its caches."""

    def __init__(self, payload: dict, cache_dir):
        depth = max([Path(n).parts.count("..") for n in payload["maps"]] + [0])
        root = Path(tempfile.mkdtemp(prefix="swarmplan-study-"))
        self.folder = root.joinpath(*[f"d{i}" for i in range(depth)]) if depth else root
        self.folder.mkdir(parents=True, exist_ok=True)
        for name, data in payload["maps"].items():
            target = (self.folder / name).resolve()
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
        self.path = self.folder / "scenario.yaml"
        self.path.write_text(payload["text"], encoding="utf-8")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.scenario = parse_scenario(payload["text"], payload["source"], base_dir=self.folder)
        self.data = yaml.safe_load(payload["text"])
        self.world = static_world(self.scenario) if self.scenario.capacity.tasks.regions else None
        self.cache = RoadmapCache(_cache_folder(cache_dir, root))
        self.alone: dict[tuple, float | None] = {}


def _cache_folder(cache_dir, root: Path) -> Path:
    """The user's roadmap cache when this worker can write there, else one of the worker's own."""
    if cache_dir:
        path = Path(cache_dir)
        if path.is_dir() and os.access(path, os.W_OK | os.X_OK):
            return path
    return root / "roadmaps"


_STUDIES = Kept(limit=4)  # per worker process: the studies seen lately, by payload key


def _study(job: dict) -> _Study:
    payload = job["study"]
    found = _STUDIES.get(payload["key"])
    if found is None:
        found = _Study(payload, job.get("cache_dir"))
        _STUDIES.put(payload["key"], found)
    return found


def run_trial(job: dict) -> dict:
    """Plan and validate one trial (a Dask task; never raises).

    Parameters
    ----------
    job : dict
        ``study`` (:func:`study_payload`), ``size``, ``trial``, ``seed`` (the trial's), ``cache_dir`` (the
        user's roadmap cache, used when writable here), ``keep_plan`` (return a failing trial's plan) and, when
        given, ``planner`` (keys of the scenario's planner block overridden).

    Returns
    -------
    dict
        ``size``, ``trial``, ``seed``, ``success``, ``reason`` (None on success), ``error`` (the trial raised),
        ``robots``, ``planned``, ``makespan``, ``mean_delay``, ``max_delay`` (seconds; None when not every
        robot is planned), ``plan_s`` (wall time of planning) and ``plan_cpu_s`` (its CPU time), ``violations``; ``plan`` (plan.json) and
        ``robots_data`` (the drawn robots) for a failing trial when ``keep_plan``.
    """
    out = {"size": job["size"], "trial": job["trial"], "seed": job["seed"], "success": False, "reason": None,
           "error": False, "robots": job["size"], "planned": 0, "makespan": None, "mean_delay": None,
           "max_delay": None, "plan_s": 0.0, "plan_cpu_s": 0.0, "violations": 0}
    try:
        _run_into(out, job)
    except DrawError as exc:
        out["reason"] = f"tasks: {exc}"
    except Exception as exc:  # a trial that raises is that trial's error; the study goes on
        out["error"] = True
        out["reason"] = f"{type(exc).__name__}: {' '.join(str(exc).split())[:300] or 'no message'}"
    return out


def _run_into(out: dict, job: dict) -> None:
    study = _study(job)
    robots = draw_robots(study.scenario, job["size"], job["seed"], study.world)
    data = trial_data(study.data, robots, job["size"], job["trial"])
    if job.get("planner"):  # planner keys the study overrides (capacity --time-limit)
        data["planner"] = {**(data.get("planner") or {}), **job["planner"]}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = parse_scenario(yaml.safe_dump(data, sort_keys=False), job["study"]["source"], base_dir=study.folder)
        t0, c0 = time.perf_counter(), time.thread_time()
        fleet = plan_scenario(sc, study.cache)
        out["plan_s"] = time.perf_counter() - t0
        out["plan_cpu_s"] = time.thread_time() - c0
    doc = plan_document(sc, study.path, fleet)
    solved = [r for r in fleet.robots if r.solved]
    out["planned"] = len(solved)
    report = validate_plan(sc, doc)
    out["violations"] = len(report.violations)
    out["success"] = bool(fleet.solved and report.ok)
    if out["success"]:
        out["makespan"] = doc["makespan"]
        alone = [(r.arrival, _alone(study, sc, r.name)) for r in fleet.robots]
        delays = [max(a - t, 0.0) for a, t in alone if t is not None]
        if delays:
            out["mean_delay"] = sum(delays) / len(delays)
            out["max_delay"] = max(delays)
    elif not fleet.solved:
        first = next(r for r in fleet.robots if not r.solved)
        out["reason"] = f"{len(fleet.robots) - len(solved)} of {len(fleet.robots)} not planned; {first.name}: {first.reason}"
    else:
        quoted = "; ".join(f"t={v.time:.2f} {v.robot}{' x ' + v.other if v.other else ''}: {v.kind}"
                           for v in report.violations[:QUOTED])
        out["reason"] = f"validator: {len(report.violations)} violations: {quoted}"
    if job.get("keep_plan") and not out["success"]:
        out["plan"] = doc
        out["robots_data"] = robots


def _alone(study: _Study, sc, name: str) -> float | None:
    """The robot's arrival planned alone: no other robot, no moving obstacle (kept by type, start and goal)."""
    robot = next(r for r in sc.robots if r.name == name)
    key = (robot.model_dump_json(exclude={"name"}),)
    if key not in study.alone:
        solo = sc.model_copy(update={"robots": [robot], "dynamic_obstacles": []})
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            plan = plan_scenario(solo, study.cache).robots[0]
        study.alone[key] = plan.arrival if plan.solved else None  # cannot be, once planned among others
    return study.alone[key]
