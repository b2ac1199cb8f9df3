"""A capacity study from start to end: the trials drawn, run as jobs, summed up and written.

:func:`run_study` makes one job per ``(size, trial)``, runs them through a :class:`~swarmplan_cli.util.Jobs`
(serial, an embedded ``LocalCluster`` or a scheduler), and writes ``capacity.json``, ``capacity.csv``, the
plan of each size's first failing trial and ``capacity.png``. An interruption (Ctrl-C) cancels the jobs not
yet run and writes the trials finished so far (``interrupted: true``) before it goes on.
"""

from __future__ import annotations

import hashlib
import shutil
import time
from pathlib import Path
from typing import Callable

from .files import write_failed_trial, write_tables
from .summary import capacity_answer, size_summary
from .draw import trial_seed
from ..scenario import map_file_bytes
from .trial import run_trial, study_payload

__all__ = ["STUDY_FORMAT", "run_study", "sizes_problem", "study_jobs"]

STUDY_FORMAT = "swarmplan-capacity/1"


def sizes_problem(sc, sizes: list[int] | None) -> str | None:
    """Why fleet sizes given instead of the block's cannot be drawn (``<place>: <what>``), or None."""
    stations = sc.capacity.tasks.stations
    if sizes and stations is not None and max(sizes) > len(stations):
        return (f"capacity.tasks.stations: {len(stations)} stations for --sizes up to {max(sizes)}: each robot"
                " needs its own start station and its own goal station")
    return None


def study_jobs(sc, path: Path, sizes: list[int], trials: int, seed: int, cache_dir=None,
               planner: dict | None = None) -> list[dict]:
    """One job per ``(size, trial)``, sizes ascending, each carrying the scenario's text and map files (and
    ``planner``, keys of the scenario's planner block overridden in every trial, when given)."""
    text = Path(path).read_text(encoding="utf-8")
    payload = study_payload(text, str(path), map_file_bytes(sc, path))
    extra = {"planner": dict(planner)} if planner else {}
    return [{"study": payload, "size": n, "trial": k, "seed": trial_seed(seed, n, k),
             "cache_dir": str(cache_dir) if cache_dir is not None else None, "keep_plan": True, **extra}
            for n in sizes for k in range(trials)]


def run_study(sc, path, jobs, *, out_dir, sizes=None, trials=None, seed=None, success=0.95, delay=None,
              cache_dir=None, plot=True, progress: Callable[[int, int], None] | None = None,
              time_limit: float | None = None) -> dict:
    """Run a capacity study and write its files.

    Parameters
    ----------
    sc : scenario.Scenario
        The loaded scenario, with a ``capacity`` block.
    path : str or os.PathLike
        Its file (its text and map files go to the workers).
    jobs : util.Jobs
        Where the trials run (entered).
    out_dir : str or os.PathLike
        Folder for ``capacity.json``, ``capacity.csv``, ``capacity.png`` and ``failed-n<size>/``.
    sizes : list of int, optional
        Fleet sizes (default the block's).
    trials, seed : int, optional
        Trials per size and the study's seed (default the block's).
    success : float, optional
        Success rate a size needs to count towards the capacity.
    delay : float, optional
        Mean delay (s) whose first excess is reported.
    cache_dir : str or os.PathLike, optional
        The roadmap cache; a worker uses it when it can write there.
    plot : bool, optional
        Draw ``capacity.png``.
    progress : callable, optional
        ``progress(finished, total)`` after each trial.
    time_limit : float, optional
        ``planner.time_limit`` of every trial (default the scenario's); ``settings.time_limit`` of the
        document is the one used.

    Returns
    -------
    dict
        The ``capacity.json`` document.
    """
    cap = sc.capacity
    sizes = sorted(set(sizes)) if sizes else cap.size_list()
    trials = trials if trials is not None else cap.trials
    seed = seed if seed is not None else cap.seed
    planner = {"time_limit": float(time_limit)} if time_limit is not None else None
    work = study_jobs(sc, path, sizes, trials, seed, cache_dir, planner)
    settings = {"sizes": sizes, "trials": trials, "seed": seed, "success": success, "delay": delay,
                "mode": jobs.mode, "time_limit": planner["time_limit"] if planner else sc.planner.time_limit}
    results: dict[int, dict] = {}
    t0 = time.perf_counter()

    def done(i: int, ok: bool, value) -> None:
        if not ok:  # the job itself was lost (its workers kept dying): that trial's error
            value = {**_blank(work[i]), "error": True, "reason": f"job lost: {type(value).__name__}: {value}"}
        results[i] = value
        if progress:
            progress(len(results), len(work))

    interrupted = True
    try:
        jobs.run(run_trial, work, done, name="trial", costs=[job["size"] for job in work])  # larger fleets take longer
        interrupted = False
    finally:
        doc = _document(sc, path, settings, [results[i] for i in sorted(results)], sizes, interrupted,
                        time.perf_counter() - t0)
        _write(doc, Path(out_dir), results, sc, path, plot and not interrupted, planner)
    return doc


def _blank(job: dict) -> dict:
    return {"size": job["size"], "trial": job["trial"], "seed": job["seed"], "success": False, "reason": None,
            "error": False, "robots": job["size"], "planned": 0, "makespan": None, "mean_delay": None,
            "max_delay": None, "plan_s": 0.0, "plan_cpu_s": 0.0, "violations": 0}


def _document(sc, path, settings: dict, trials: list[dict], sizes: list[int], interrupted: bool, wall: float):
    rows = [{k: v for k, v in t.items() if k not in ("plan", "robots_data")} for t in trials]
    per_size = [size_summary(n, [t for t in rows if t["size"] == n]) for n in sizes]
    per_size = [s for s in per_size if s["trials"]]
    answer = capacity_answer(per_size, settings["success"], settings["delay"])
    data = Path(path).read_bytes()
    return {"format": STUDY_FORMAT,
            "scenario": {"name": sc.name, "file": str(path), "sha256": hashlib.sha256(data).hexdigest()},
            "settings": settings, "interrupted": interrupted, "wall_s": wall, "summary": answer,
            "sizes": per_size, "trials": rows}


def _write(doc: dict, out_dir: Path, results: dict, sc, path, plot: bool, planner: dict | None = None) -> None:
    write_tables(doc, out_dir)
    first: dict[int, dict] = {}
    for t in sorted(results.values(), key=lambda t: (t["size"], t["trial"])):
        if not t["success"] and t.get("plan") is not None and t["size"] not in first:
            first[t["size"]] = t
    for old in out_dir.glob("failed-n*"):
        if old.is_dir() and old.name not in {f"failed-n{n}" for n in first}:
            shutil.rmtree(old, ignore_errors=True)
    for t in first.values():
        write_failed_trial(out_dir / f"failed-n{t['size']}", t, sc, path, planner)
    if plot and doc["sizes"]:
        from .plot import plot_study

        plot_study(doc, out_dir / "capacity.png")
