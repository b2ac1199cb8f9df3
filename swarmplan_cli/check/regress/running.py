"""Running the regression: each scenario loaded, planned, validated and compared, in worker processes.

Each scenario file is loaded, planned, run through the dense-time validator
and compared with its ``expect`` block (``expect.py``); the plan must pass
:func:`~swarmplan_cli.check.validate_plan`: any violation fails the scenario
whatever ``expect`` says. A scenario without an ``expect`` block passes when
its plan validates. A file that cannot be read or is not a valid scenario is
that file's failure, with its one-line message; the other files still run.

Scenarios run on a Dask cluster (``engine``, a :class:`~swarmplan_cli.util.Jobs`: an embedded
``LocalCluster`` or a scheduler's workers; each job carries the file's bytes and its map files, see
:func:`check_job`), or in worker processes (:class:`concurrent.futures.ProcessPoolExecutor`, ``jobs``),
or in this process; the table is printed in path order whatever finishes first.

``plan_scenario`` and ``validate_plan`` are read from this module's globals
when a scenario is checked (tests replace them here).
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import hashlib
import os
import signal
import tempfile
import time
import warnings
from pathlib import Path

from ...fleet import plan_scenario
from ...output import plan_document, write_json
from ...roadmap import RoadmapCache
from ...scenario import ScenarioError, load_scenario_warned, map_file_bytes
from ...util import discard_in_flight, write_bytes_atomic
from ..validate import validate_plan
from .expect import UNSOLVED_NO_EXPECT, _compare, _update_files
from .discovery import find_scenarios
from .reports import _Table, junit_xml
from .results import ScenarioResult, _display, _one_line

__all__ = ["check_folder", "check_job", "check_scenario"]

#: Violations quoted per failing scenario (the rest are counted).
MAX_QUOTED = 3


# --------------------------------------------------------------------------
# One scenario (runs in a worker process)
# --------------------------------------------------------------------------


def check_scenario(path, *, root=None, cache_dir="outputs/roadmaps", keep_document=False) -> ScenarioResult:
    """Load, plan, validate and compare one scenario file; never raises.

    Parameters
    ----------
    path : str or os.PathLike
        The scenario file.
    root : str or os.PathLike, optional
        Folder the row name is relative to (default: the file's folder).
    cache_dir : str or os.PathLike or None, optional
        Roadmap cache folder; None builds roadmaps in memory.
    keep_document : bool, optional
        Keep the plan.json mapping in :attr:`ScenarioResult.document`.

    Returns
    -------
    ScenarioResult
        A failing result, with a one-line message, for any problem: an
        invalid file, violations, unmet expectations or an exception raised
        while planning.
    """
    t0 = time.perf_counter()
    path = Path(path)
    try:
        rel = path.relative_to(root).as_posix() if root is not None else path.name
    except ValueError:
        rel = path.as_posix()
    result = ScenarioResult(file=rel, path=str(path))
    try:
        _check_into(result, path, cache_dir, keep_document)
    except Exception as exc:  # one scenario must never end the run
        message = _one_line(exc) or "no message"
        result.failures.append(f"{type(exc).__name__} while checking: {message}")
        result.kind = "crash"
        result.summary = result.summary or "error"
    result.seconds = time.perf_counter() - t0
    return result


def _check_into(result: ScenarioResult, path: Path, cache_dir, keep_document: bool) -> None:
    try:
        sc, warned = load_scenario_warned(path)
    except ScenarioError as exc:
        result.failures.extend(str(exc).splitlines())  # every problem of the file, one failure line each
        result.kind = "scenario"
        result.summary = "error"
        return
    loaded = [_one_line(m) for m in warned]
    _read_expect(result, sc)
    doc = _plan_into(result, sc, path, cache_dir, keep_document)
    result.warnings = loaded + result.warnings
    _validate_into(result, sc, doc)


def _read_expect(result: ScenarioResult, sc) -> None:
    """The loaded scenario's name and ``expect`` block."""
    result.loaded = True
    result.name = sc.name
    if sc.expect is not None:
        result.has_expect = True
        result.tolerance = sc.expect.tolerance
        result.expected = {
            "solved": sc.expect.solved, "arrival": dict(sc.expect.arrival), "tolerance": sc.expect.tolerance,
        }


def _plan_into(result: ScenarioResult, sc, path: Path, cache_dir, keep_document: bool) -> dict:
    """Plan the scenario (warnings recorded); the plan's outcome into ``result``; returns its plan.json."""
    cache = RoadmapCache(cache_dir) if cache_dir is not None else None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fleet = plan_scenario(sc, cache)
    result.warnings = [_one_line(w.message) for w in caught]
    doc = plan_document(sc, path, fleet)
    result.sha256 = doc["scenario"]["sha256"]
    by_name = {r.name: r for r in fleet.robots}
    result.solved = bool(doc["solved"])
    result.makespan = doc["makespan"]
    result.arrival = {
        r.name: (float(by_name[r.name].arrival) if r.name in by_name and by_name[r.name].solved else None)
        for r in sc.robots
    }
    result.unplanned = {r.name: by_name[r.name].reason or "no reason given" for r in sc.robots
                        if r.name in by_name and not by_name[r.name].solved}
    if keep_document:
        result.document = doc
    return doc


def _validate_into(result: ScenarioResult, sc, doc: dict) -> None:
    """Validate the plan and compare with the expectations; violations fail the scenario whatever they say."""
    report = validate_plan(sc, doc)
    result.validator_ok = bool(report.ok)
    _compare(result, sc.expect)
    if not report.ok:
        n = len(report.violations)
        quoted = []
        for v in report.violations[:MAX_QUOTED]:
            who = v.robot if v.other is None else f"{v.robot} x {v.other}"
            quoted.append(f"t={v.time:.3f} {who}: {v.kind}: {_one_line(v.detail)}")
        more = f"; and {n - MAX_QUOTED} more" if n > MAX_QUOTED else ""
        result.failures.append(f"validator: {n} violation{'s' if n != 1 else ''}: " + "; ".join(quoted) + more)
        result.kind = "validator"


_stopping = False


def _stop_worker(signum, frame):
    # Exit at once, without an exception the pool's worker loop could catch and carry on from;
    # writes in progress leave no temporary file behind.
    global _stopping
    _stopping = True
    discard_in_flight()
    os._exit(128 + signum)


def _init_worker() -> None:
    """Worker set-up: Ctrl-C is the parent's to handle; SIGTERM ends the worker at once and cleanly.

    The temporary files of atomic writes in progress (roadmap cache files) are
    removed before the worker exits.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _stop_worker)


def _worker(path: str, root: str, cache_dir, keep_document: bool) -> ScenarioResult:
    """Process-pool entry point (top level so that it pickles)."""
    if _stopping:
        raise SystemExit(128 + signal.SIGTERM)
    return check_scenario(path, root=root, cache_dir=cache_dir, keep_document=keep_document)



# --------------------------------------------------------------------------
# One scenario as a Dask job: its bytes travel with it
# --------------------------------------------------------------------------


def _job(path: Path, root: Path, cache_dir, keep_document: bool) -> dict:
    """What a worker needs to check ``path``: the file's bytes and those of the map files it names."""
    try:
        data = path.read_bytes()
    except OSError:
        data = None  # the worker reports the file as unreadable, as it would be here
    maps = {}
    if data is not None:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                sc, _ = load_scenario_warned(path)
            maps = map_file_bytes(sc, path)
        except Exception:  # an invalid scenario or map is the worker's to report, with the file's message
            maps = {}
    return {"path": str(path), "root": str(root), "data": data, "maps": maps,
            "cache_dir": str(Path(cache_dir).absolute()) if cache_dir is not None else None, "keep": keep_document}


def _same_files(job: dict) -> bool:
    """Whether this worker sees the job's files, byte for byte, where the client did (one machine)."""
    path = Path(job["path"])
    try:
        if job["data"] is None or path.read_bytes() != job["data"]:
            return False
        return all((path.parent / rel).read_bytes() == data for rel, data in job["maps"].items())
    except OSError:
        return False


def check_job(job: dict) -> ScenarioResult:
    """:func:`check_scenario` of a job made by the client (a Dask task; never raises).

    On the machine that made the job (the files are there, unchanged) the file is checked where it is. Elsewhere
    its bytes and its map files are written into a temporary folder in the same places relative to each other,
    checked there, and the result names the client's paths. The roadmap cache is the job's folder when this
    worker can write there, else none (roadmaps built in memory).
    """
    path, root = Path(job["path"]), Path(job["root"])
    cache_dir = job["cache_dir"]
    if cache_dir is not None and not (Path(cache_dir).is_dir() and os.access(cache_dir, os.W_OK | os.X_OK)):
        cache_dir = None
    if _same_files(job) or job["data"] is None:
        return check_scenario(path, root=root, cache_dir=cache_dir, keep_document=job["keep"])
    with tempfile.TemporaryDirectory(prefix="swarmplan-check-") as tmp:
        rel = path.relative_to(root)
        depth = max([Path(n).parts.count("..") for n in job["maps"]] + [0])
        here_root = Path(tmp).joinpath(*[f"d{i}" for i in range(depth)])
        here = here_root / rel
        here.parent.mkdir(parents=True, exist_ok=True)
        here.write_bytes(job["data"])
        for name, data in job["maps"].items():
            target = (here.parent / name).resolve()
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
        result = check_scenario(here, root=here_root, cache_dir=cache_dir, keep_document=job["keep"])
    return _renamed(result, str(here), str(path))


def _renamed(result: ScenarioResult, here: str, there: str) -> ScenarioResult:
    """The result of a copy checked at ``here``, naming the original file ``there``."""
    result.path = there
    result.failures = [f.replace(here, there) for f in result.failures]
    result.warnings = [w.replace(here, there) for w in result.warnings]
    if result.document is not None:
        result.document["scenario"]["file"] = there
    return result


# --------------------------------------------------------------------------
# The folder
# --------------------------------------------------------------------------


def check_folder(folder, *, jobs=None, update=False, junit=None, cache_dir="outputs/roadmaps", out_dir=None,
                 echo=print, allow_unsolved=False, engine=None) -> int:
    """Plan every scenario of a folder and compare with the ``expect`` blocks (``swarmplan check``).

    Parameters
    ----------
    folder : str or os.PathLike
        Folder searched recursively for ``*.yaml`` files (see
        :func:`find_scenarios`), or one ``*.yaml`` (``*.yml``) scenario file.
    jobs : int, optional
        Worker processes; default ``os.cpu_count()``. 1 runs every scenario
        in this process.
    update : bool, optional
        Rewrite the ``expect`` block of each loadable file whose plan
        validates from its results (``solved``, arrivals rounded to 2
        decimals, the file's tolerance or :data:`DEFAULT_TOLERANCE`), after
        printing a unified diff; the rest of the file is kept byte for byte.
        The table, final line and exit code still describe the check against
        the expectations as they were.
    junit : str or os.PathLike, optional
        Write a JUnit XML report there (atomically).
    cache_dir : str or os.PathLike or None, optional
        Roadmap cache folder; None builds roadmaps in memory.
    out_dir : str or os.PathLike, optional
        Write each plan to ``out_dir/<scenario name>/plan.json``.
    echo : callable, optional
        Prints one line (default :func:`print`).
    allow_unsolved : bool, optional
        A scenario without an ``expect`` block that is not solved passes (its row still says
        "unsolved (no expectation)"); by default it fails.
    engine : util.Jobs, optional
        Run the scenarios as Dask jobs there (entered here, once the folder
        holds scenarios; ``jobs`` is then not used). A serial engine runs
        them in this process.

    Returns
    -------
    int
        0 when every scenario passed, 1 when any failed, 2 when the folder
        is missing, is not a folder, cannot be listed or holds no
        ``*.yaml`` file, when some scenario file is unreadable or invalid
        (reported as that file's failure; the others still run), or the
        JUnit report cannot be written. The last
        line printed before returning 0 or 1 is ``N passed, M failed``.

    Raises
    ------
    ValueError
        When ``jobs`` is less than 1.
    util.SchedulerUnreachable
        When ``engine`` names a scheduler that does not answer (before any
        line of the table).
    """
    if jobs is not None and jobs < 1:
        raise ValueError(f"jobs must be at least 1 (got {jobs})")
    root = Path(folder)
    listed = _scenario_files(root, echo)
    if listed is None:
        return 2
    files, problems = listed
    if root.is_file():  # one scenario file: its row named as in a check of its folder
        root = root.parent
    with engine if engine is not None else contextlib.nullcontext():
        run = _Run(root, files, problems, out_dir, echo, allow_unsolved)
        if engine is not None and not engine.serial:
            run.on_cluster(engine, cache_dir)
        else:
            run.scenarios(1 if engine is not None else jobs, cache_dir)
    run.unlisted_folders()
    results = run.results

    if update:
        _update_files(results, echo)

    junit_error = None
    if junit is not None:
        junit_error = _write_junit(junit, results, echo)

    failed = sum(not r.passed for r in results)
    echo(f"{len(results) - failed} passed, {failed} failed")
    if junit_error or any(r.kind == "scenario" for r in results):
        return 2  # unreadable input: reported as that file's failure above, the others still ran
    return 0 if failed == 0 else 1


def _scenario_files(root: Path, echo) -> tuple[list, list] | None:
    """``(files, problems)`` of :func:`find_scenarios`; None, said why, when there is nothing to check."""
    if not root.exists():
        echo(f"error: {_display(str(root))}: no such folder")
        return None
    if root.is_file() and root.suffix in (".yaml", ".yml"):
        return [root], []
    if not root.is_dir():
        echo(f"error: {_display(str(root))}: not a folder or a *.yaml scenario file")
        return None
    try:
        files, problems = find_scenarios(root)
    except OSError as exc:
        echo(f"error: {_display(str(root))}: cannot read the folder ({exc.strerror or exc})")
        return None
    if not files:
        echo(f"error: {_display(str(root))}: no *.yaml scenario files found")
        return None
    return files, problems


class _Run:
    """One run over a folder's files: each result printed (and its plan written) in path order as it comes."""

    def __init__(self, root: Path, files: list, problems: list, out_dir, echo, allow_unsolved: bool = False):
        self.root, self.files = root, files
        self.allow_unsolved = allow_unsolved
        self.keep = out_dir is not None
        self.out_path = Path(out_dir) if self.keep else None
        self.rels = [p.relative_to(root).as_posix() for p in files]
        self.failed_dirs = [
            ScenarioResult(file=rel, path=str(root / rel), failures=[msg], kind="scenario", summary="error")
            for rel, msg in problems
        ]
        self.table = _Table([_display(n) for n in self.rels + [r.file for r in self.failed_dirs]], echo)
        self.table.header()
        self.results: list[ScenarioResult] = []
        self.written: dict[str, str] = {}

    def finish(self, r: ScenarioResult) -> None:
        """One result in: its plan written when asked for, its row printed."""
        if self.allow_unsolved and UNSOLVED_NO_EXPECT in r.failures:
            r.failures.remove(UNSOLVED_NO_EXPECT)
            if not r.failures:
                r.kind = "ok"
        if self.keep:
            _write_plan(r, self.out_path, self.written)
        self.results.append(r)
        self.table.result(r)

    def scenarios(self, jobs, cache_dir) -> None:
        """Check every file: in this process with one worker, else in a pool."""
        workers = min(jobs or os.cpu_count() or 1, len(self.files))
        if workers <= 1:
            for path in self.files:
                self.finish(check_scenario(path, root=self.root, cache_dir=cache_dir, keep_document=self.keep))
        else:
            self._in_pool(workers, cache_dir)

    def on_cluster(self, engine, cache_dir) -> None:
        """Check every file as a Dask job of ``engine``; rows printed in path order as they come in."""
        work = [_job(p, self.root, cache_dir, self.keep) for p in self.files]
        held: dict[int, ScenarioResult] = {}
        nxt = 0

        def done(i: int, ok: bool, value) -> None:
            nonlocal nxt
            if not ok:  # the job was lost: its workers kept dying
                value = ScenarioResult(file=self.rels[i], path=str(self.files[i]), kind="crash", summary="error",
                                       failures=[f"{type(value).__name__}: {_one_line(value) or 'the worker died'}"])
            held[i] = value
            while nxt in held:
                self.finish(held.pop(nxt))
                nxt += 1

        engine.run(check_job, work, done, name="check")

    def _in_pool(self, workers: int, cache_dir) -> None:
        pool = concurrent.futures.ProcessPoolExecutor(max_workers=workers, initializer=_init_worker)
        try:
            futures = [pool.submit(_worker, str(p), str(self.root), cache_dir, self.keep) for p in self.files]
            for path, rel, future in zip(self.files, self.rels, futures):
                self.finish(_outcome(future, path, rel))
        except BaseException:  # Ctrl-C or SIGTERM in this process: stop the workers, then go
            _stop_pool(pool)
            raise
        pool.shutdown(wait=True)

    def unlisted_folders(self) -> None:
        """Sub-folders that could not be listed: each a failure row, after the files."""
        for r in self.failed_dirs:
            self.finish(r)


def _outcome(future, path: Path, rel: str) -> ScenarioResult:
    """A worker's result, or a crash row when the worker died."""
    try:
        return future.result()
    except Exception as exc:  # a worker that died (killed, out of memory)
        message = f"{type(exc).__name__}: {_one_line(exc) or 'the worker process died'}"
        return ScenarioResult(file=rel, path=str(path), kind="crash", summary="error", failures=[message])


def _stop_pool(pool) -> None:
    """Stop the workers now: cancel what has not started, terminate the rest, kill those that hang."""
    running = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in running:
        if process.is_alive():
            process.terminate()
    for process in running:
        process.join(timeout=10)
        if process.is_alive():  # stuck in native code: no clean way left
            process.kill()


def _write_plan(r: ScenarioResult, out_dir: Path, written: dict) -> None:
    doc, r.document = r.document, None
    if doc is None or r.name is None:
        return
    target = out_dir / r.name / "plan.json"
    if r.name in written:
        r.warnings.append(f"scenario name {r.name!r} is also used by {written[r.name]}; {target} not written")
        return
    try:
        write_json(target, doc)
    except (OSError, ValueError) as exc:
        r.failures.append(f"cannot write {target}: {_one_line(getattr(exc, 'strerror', None) or exc)}")
        if r.kind == "ok":
            r.kind = "crash"
        return
    written[r.name] = _display(r.file)


def _write_junit(junit, results: list[ScenarioResult], echo) -> str | None:
    """Write the JUnit report (atomically); the error line printed when it cannot be, else None."""
    try:
        write_bytes_atomic(junit, junit_xml(results))
    except OSError as exc:
        junit_error = f"error: {_display(str(junit))}: cannot write the JUnit report ({exc.strerror or exc})"
        echo(junit_error)
        return junit_error
    return None
