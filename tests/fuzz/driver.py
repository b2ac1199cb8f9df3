"""One fuzz case through the CLI, in-process (Typer's ``CliRunner``), and the properties it must keep.

``swarmplan run``, then ``swarmplan validate`` on the plan it wrote, then ``swarmplan render``:

* no traceback (an exception other than ``SystemExit`` left a command), no exit code outside 0, 1, 2;
* ``run`` exit 0: ``validate`` exits 0 on the plan;
* ``run`` exit 1: every unplanned robot of plan.json has a reason, and ``validate`` exits 0 or 1 (a plan
  with unplanned robots may hold no violation, or the standing robots' only);
* ``run`` exit 2: nothing is written;
* the same seed gives the same scenario bytes, and (``twice``) a second run of it the same plan.json bytes,
  ``timing`` aside;
* ``render`` (``render=True``) of a plan that ``run`` wrote exits 0.
"""

from __future__ import annotations

import json
import shutil
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from typer.testing import CliRunner

from swarmplan_cli.cli import app

from scenarios import random_scenario

_RUNNER = CliRunner()


@dataclass
class Case:
    """What one case did: the exit code of ``run`` and the properties it broke (empty: none)."""

    seed: int
    exit_code: int | None = None
    failures: list[str] = field(default_factory=list)
    scenario_text: str = ""


def scenario_text(seed: int) -> str:
    """The YAML text of the scenario of ``seed``."""
    return yaml.safe_dump(random_scenario(seed), sort_keys=False)


def _invoke(args: list[str]):
    result = _RUNNER.invoke(app, args, catch_exceptions=True)
    crash = None
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        exc = result.exception
        ours = [f for f in traceback.extract_tb(exc.__traceback__) if "swarmplan_cli" in f.filename]
        where = f"{Path(ours[-1].filename).name}:{ours[-1].lineno} {ours[-1].name}: " if ours else ""
        crash = f"{where}{type(exc).__name__}: {exc}"
    return result, crash


def _without_timing(path: Path) -> bytes:
    """plan.json without its timing, and with the roadmap cache files by name only (two caches are compared)."""
    doc = json.loads(path.read_text())
    doc.pop("timing", None)
    for group in doc.get("groups") or []:  # how long each conflict-based search took, and so how far it got
        if isinstance(group, dict):
            group.pop("seconds", None)
            group.pop("expansions", None)
    for roadmap in doc.get("roadmaps") or []:
        if isinstance(roadmap, dict) and roadmap.get("file"):
            roadmap["file"] = Path(roadmap["file"]).name
    return json.dumps(doc, sort_keys=True).encode()


def run_case(seed: int, work: Path, *, pictures: bool = False, twice: bool = True, render: bool = True) -> Case:
    """Take the scenario of ``seed`` through run, validate and render in ``work`` (a fresh folder is best).

    Parameters
    ----------
    seed : int
        Seed of :func:`scenarios.random_scenario`.
    work : Path
        Folder for the scenario file, the outputs and the roadmap cache.
    pictures : bool
        Let ``run`` draw its pictures (small, no GIF); else ``--no-pictures``.
    twice : bool
        Run the scenario a second time (fresh output folder and cache) and compare plan.json bytes.
    render : bool
        Draw the plan again with ``swarmplan render`` (the slowest step: about a second).

    Returns
    -------
    Case
        The exit code of ``run`` and every property broken.
    """
    case = Case(seed)
    text = scenario_text(seed)
    case.scenario_text = text
    if scenario_text(seed) != text:
        case.failures.append("the same seed gave another scenario")
    work.mkdir(parents=True, exist_ok=True)
    path = work / f"fuzz-{seed}.yaml"
    path.write_text(text)
    out, cache = work / "out", work / "cache"
    run_args = ["run", str(path), "--out", str(out), "--cache-dir", str(cache), "--quiet", "--no-gif"]
    run_args += ["--dpi", "30"] if pictures else ["--no-pictures"]
    result, crash = _invoke(run_args)
    case.exit_code = result.exit_code
    plan = out / "plan.json"
    if not _check_run(case, result, crash, plan):
        return case
    _check_validate(case, path, plan, result.exit_code)
    if render:
        _check_render(case, path, plan, work / "render")
    if twice:
        _check_again(case, path, plan, result.exit_code, work)
    return case


def _check_run(case: Case, result, crash, plan: Path) -> bool:
    """The properties of ``run``'s exit code and plan.json; whether there is a plan to check further."""
    if crash:
        case.failures.append(f"run: traceback: {crash}")
        return False
    if result.exit_code not in (0, 1, 2):
        case.failures.append(f"run: exit {result.exit_code}: {result.output[-300:]}")
        return False
    if result.exit_code == 2:
        if plan.exists():
            case.failures.append("run: exit 2 but plan.json written")
        return False
    if not plan.is_file():
        case.failures.append(f"run: exit {result.exit_code} and no plan.json")
        return False
    doc = json.loads(plan.read_text())
    unplanned = [r for r in doc["robots"] if not r["solved"]]
    if result.exit_code == 0 and unplanned:
        case.failures.append(f"run: exit 0 with unplanned robots {[r['name'] for r in unplanned]}")
    if result.exit_code == 1:
        if not unplanned:
            case.failures.append("run: exit 1 but every robot planned")
        for r in unplanned:
            if not (isinstance(r.get("reason"), str) and r["reason"].strip()):
                case.failures.append(f"run: unplanned robot {r['name']!r} without a reason")
    return True


def _check_validate(case: Case, path: Path, plan: Path, run_exit: int) -> None:
    """``validate`` runs without a traceback, and passes a plan that ``run`` called complete."""
    checked, crash = _invoke(["validate", str(path), str(plan)])
    if crash:
        case.failures.append(f"validate: traceback: {crash}")
    elif run_exit == 0 and checked.exit_code != 0:
        case.failures.append(f"validate: exit {checked.exit_code} on a plan of exit 0: {_violations(checked.output)}")
    elif checked.exit_code not in (0, 1):
        case.failures.append(f"validate: exit {checked.exit_code}: {checked.output[-300:]}")


def _check_render(case: Case, path: Path, plan: Path, out: Path) -> None:
    """``render`` draws the plan again (small, no GIF) with exit 0."""
    drawn, crash = _invoke(["render", str(path), str(plan), "--out", str(out), "--no-gif", "--dpi", "30"])
    if crash:
        case.failures.append(f"render: traceback: {crash}")
    elif drawn.exit_code != 0:
        case.failures.append(f"render: exit {drawn.exit_code}: {drawn.output[-300:]}")


def _check_again(case: Case, path: Path, plan: Path, run_exit: int, work: Path) -> None:
    """A second ``run`` gives the same exit code and the same plan.json bytes, timing aside."""
    again_out = work / "again"
    # a fresh cache: plan.json says whether a roadmap came from the cache
    again, crash = _invoke(["run", str(path), "--out", str(again_out), "--cache-dir", str(work / "cache-again"),
                            "--quiet", "--no-pictures"])
    if crash:
        case.failures.append(f"second run: traceback: {crash}")
    elif again.exit_code != run_exit:
        case.failures.append(f"second run: exit {again.exit_code}, first {run_exit}")
    elif _without_timing(again_out / "plan.json") != _without_timing(plan):
        case.failures.append("second run: another plan.json (timing aside)")


def _violations(output: str) -> str:
    lines = [ln for ln in output.splitlines() if ln.strip()]
    return " | ".join(lines[:4])


def fresh(work: Path) -> Path:
    """``work`` emptied (created when missing)."""
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    return work
