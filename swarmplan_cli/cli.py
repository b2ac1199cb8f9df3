"""The ``swarmplan`` command line: options, exit codes and printing only."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Optional

import typer

from . import __version__
from .scenario import ScenarioError, load_scenario_warned, scenario_json_schema

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Time-optimal, collision-free trajectories for shape-aware robot fleets.",
    pretty_exceptions_enable=False,
)

_state = {"debug": False}


def _fail(message: str, code: int = 2) -> None:
    if _state["debug"] and sys.exc_info()[0] is not None:
        # the traceback, then the same one-line message and exit code as without --debug
        import traceback

        traceback.print_exc()
    # a message of several problems (one per line): the later lines under the first one's text
    typer.echo("error: " + message.replace("\n", "\n       "), err=True)
    raise typer.Exit(code)


def _load(path: Path):
    """The scenario, its loading warnings shown (``warning: ...``); a refusal exits 2 with every problem."""
    try:
        sc, warned = load_scenario_warned(path)
    except ScenarioError as exc:
        _fail(str(exc))
    for message in warned:
        typer.echo(f"warning: {message}", err=True)
    return sc


def _print_version(value: bool) -> None:
    if value:
        typer.echo(f"swarmplan {__version__}")
        raise typer.Exit(0)


@app.callback()
def _main(
    debug: bool = typer.Option(False, "--debug", help="Show a traceback on errors."),
    version: bool = typer.Option(False, "--version", is_eager=True, callback=_print_version,
                                 help="Print the version and exit."),
) -> None:
    _state["debug"] = debug


@app.command()
def schema() -> None:
    """Print the JSON Schema of the scenario format."""
    typer.echo(json.dumps(scenario_json_schema(), indent=2))


class _Stopped(BaseException):
    """Raised from the signal handlers; not caught by click, so files being written are cleaned up."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _on_signal(signum, _frame):
    raise _Stopped(signum)


def main() -> None:
    """Entry point of the ``swarmplan`` console script."""
    import signal

    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    try:
        app()
    except _Stopped as stop:
        name = "interrupted (Ctrl-C)" if stop.signum == signal.SIGINT else "terminated"
        sys.stderr.write(f"swarmplan: {name}; files being written were discarded, earlier ones are intact\n")
        sys.stdout.flush()
        sys.stderr.flush()
        # Leave at once: exit handlers would join worker pools that were just stopped, and every
        # file is written atomically, so nothing is left to finish.
        os._exit(130 if stop.signum == signal.SIGINT else 143)


# ---------------------------------------------------------------- commands

def _progress(quiet: bool):
    if quiet or not sys.stderr.isatty():
        return None
    return lambda msg: typer.echo(f"… {msg}", err=True)


def _folder(path: Path, what: str) -> None:
    """Make sure ``path`` is a folder that can be written to (created when missing), or fail with exit 2."""
    _folders((path, what))


def _folders(*wanted: tuple[Path, str]) -> None:
    """:func:`_folder` for several ``(path, what)``: all are checked before any is created (a bad one leaves no
    empty folder behind)."""
    for path, what in wanted:
        if path.exists():
            if not path.is_dir():
                _fail(f"{path}: {what} must be a folder, not a file")
            if not os.access(path, os.W_OK | os.X_OK):
                _fail(f"{path}: cannot write to the {what} folder (permission denied)")
            continue
        base = path.parent
        while not base.exists() and base != base.parent:
            base = base.parent
        if not base.is_dir():
            _fail(f"{path}: cannot create the {what} folder: {base} is not a folder")
        if not os.access(base, os.W_OK | os.X_OK):
            _fail(f"{path}: cannot create the {what} folder: permission denied in {base}")
    for path, what in wanted:
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            _fail(f"{path}: cannot create the {what} folder: {exc.strerror or exc}")


def _cache(cache_dir: Path):
    from .roadmap import RoadmapCache

    _folder(cache_dir, "--cache-dir")
    return RoadmapCache(cache_dir)


@app.command("build-roadmap")
def build_roadmap_cmd(
    scenario: Path = typer.Argument(..., help="Scenario YAML file."),
    cache_dir: Path = typer.Option(Path("outputs/roadmaps"), "--cache-dir", help="Roadmap cache folder."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """Build (or find in the cache) every roadmap a scenario needs."""
    import warnings

    from .roadmap import get_roadmap, roadmap_specs, static_world

    sc = _load(scenario)
    cache = _cache(cache_dir)
    world = static_world(sc)
    rows = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for spec in roadmap_specs(sc):
            rm, cached, secs = get_roadmap(spec, world, sc.planner, cache)
            rows.append({
                "robots": list(spec.robots), "key": spec.key, "nodes": int(len(rm.nodes)),
                "edges": int(len(rm.edges)), "seconds": round(secs, 4), "file": str(cache.path(spec.key)),
                "cached": cached,
            })
    for w in caught:
        typer.echo(f"warning: {w.message}", err=True)
    if as_json:
        typer.echo(json.dumps({"scenario": sc.name, "roadmaps": rows}, indent=2))
        return
    for r in rows:
        typer.echo(
            f"{', '.join(r['robots'])}: {r['nodes']} nodes, {r['edges']} edges, {r['seconds']:.3f} s, "
            f"{'cached' if r['cached'] else 'built'} -> {r['file']}"
        )


@app.command()
def run(
    scenario: Path = typer.Argument(..., help="Scenario YAML file."),
    out: Optional[Path] = typer.Option(None, "--out", help="Output folder (default outputs/<name>/)."),
    cache_dir: Optional[Path] = typer.Option(None, "--cache-dir", help="Roadmap cache folder (default: roadmaps/ beside the output folder, in its parent; outputs/roadmaps/ without --out)."),
    seed: Optional[int] = typer.Option(None, "--seed", min=0, help="Override planner.seed."),
    pictures: bool = typer.Option(True, "--pictures/--no-pictures", help="Draw pictures beside plan.json (--no-pictures: none at all, GIF included)."),
    gif: bool = typer.Option(True, "--gif/--no-gif", help="Draw the animation GIF."),
    frames: Optional[int] = typer.Option(None, "--frames", min=2, help="Number of GIF frames (default 10 per simulated second, at most 300)."),
    dpi: int = typer.Option(100, "--dpi", min=30, max=600, help="Resolution of the pictures."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress display on stderr (it only shows in a terminal)."),
) -> None:
    """Plan every robot of a scenario and write plan.json (and pictures) to the output folder.

    Exit code 0 when every robot is planned, 1 when some robot could not be, 2 on bad input.
    """
    import warnings

    from .output import plan_document, write_json
    from .fleet import plan_scenario

    sc = _load(scenario)
    if seed is not None:
        sc = sc.model_copy(update={"planner": sc.planner.model_copy(update={"seed": seed})})
    out_dir = out if out is not None else Path("outputs") / sc.name
    if cache_dir is None:  # beside the output folder: outputs/roadmaps/ for the default outputs/<name>/
        cache_dir = out_dir.parent / "roadmaps"
    _folders((out_dir, "--out"), (cache_dir, "--cache-dir"))  # before planning, which may take long
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fleet = plan_scenario(sc, _cache(cache_dir), progress=_progress(quiet))
    for w in caught:
        typer.echo(f"warning: {w.message}", err=True)
    doc = plan_document(sc, scenario, fleet)
    write_json(out_dir / "plan.json", doc)
    written = []
    if pictures:
        from .output import render_run

        say = _progress(quiet)
        if say:
            say("drawing pictures")
        written = render_run(sc, doc, out_dir, roadmaps=fleet.roadmap_data, path_intervals=fleet.path_intervals(),
                             gif=gif, frames=frames, dpi=dpi)
    _drop_stale_pictures(out_dir, written)
    _print_plan(doc)
    typer.echo(f"wrote {out_dir / 'plan.json'}")
    typer.echo(f"roadmap cache: {cache_dir}")
    raise typer.Exit(0 if doc["solved"] else 1)


PICTURES = ("snapshots.png", "animation.gif", "roadmap.png", "intervals.png")


def _drop_stale_pictures(out_dir: Path, written) -> None:
    """Remove pictures of an earlier run that this run did not redraw (they would show another plan)."""
    keep = {Path(p).name for p in written}
    for name in PICTURES:
        if name not in keep and (out_dir / name).is_file():
            (out_dir / name).unlink()


def _print_plan(doc: dict) -> None:
    legs = any("done_time" in r for r in doc["robots"])  # a 'done' column (arrival plus the last dwell) then
    typer.echo(f"{'robot':<16} {'solved':<7} {'arrival':>9} {'length':>8} {'wait':>7}" + (f" {'done':>9}" if legs else ""))
    for r in doc["robots"]:
        arr = f"{r['arrival_time']:.2f}" if r["arrival_time"] is not None else "-"
        length = f"{r['path_length']:.2f}" if r.get("path_length") is not None else "-"
        wait = f"{r['wait_time']:.2f}" if r.get("wait_time") is not None else "-"
        done = f"{r['done_time']:.2f}" if r.get("done_time") is not None else "-"
        done = f" {done:>9}" if legs else ""
        typer.echo(f"{r['name']:<16} {'yes' if r['solved'] else 'no':<7} {arr:>9} {length:>8} {wait:>7}{done}")
        if r["reason"]:
            typer.echo(f"  reason: {r['reason']}")
    order = doc.get("order", {})
    improve = order.get("improve", {})
    if len(order.get("planned", [])) > 1:
        parts = [f"{order['attempts']} attempt{'s' if order['attempts'] > 1 else ''}"]
        if doc["settings"].get("improve_attempts"):
            if improve.get("tried"):
                parts.append(f"{improve['tried']} more tried for a lower sum of arrival times, {improve['kept']} kept")
            else:
                parts.append("no other order to try for a lower sum of arrival times")
        typer.echo(f"planned in the order {', '.join(order['planned'])} ({'; '.join(parts)})")
    t = doc["timing"]
    ms = f"{doc['makespan']:.2f} s" if doc["makespan"] is not None else "-"
    typer.echo(
        f"makespan {ms}; roadmap {t['roadmap_s']:.3f} s, intervals {t['intervals_s']:.3f} s, "
        f"search {t['search_s']:.3f} s, total {t['total_s']:.3f} s"
    )


def _load_plan(path: Path, sc):
    from .check import PlanFormatError, check_plan_format, load_plan

    try:
        plan = load_plan(path)
        check_plan_format(plan, sc)
    except PlanFormatError as exc:
        msg = str(exc)
        _fail(msg if msg.startswith(str(path)) else f"{path}: {msg}")
    return plan


@app.command()
def validate(
    scenario: Path = typer.Argument(..., help="Scenario YAML file."),
    plan: Path = typer.Argument(..., help="plan.json to check (ours or another tool's)."),
    dt: float = typer.Option(0.01, "--dt", min=1e-4, max=1.0,
                             help="Step of the checked instants (s); contacts between them are looked for too."),
) -> None:
    """Check a plan densely in time: floor, static and moving obstacles, other robots, speeds, start and goal.

    Between the checked instants, contact is looked for by conservative advancement.

    Exit code 0 when clean, 1 on any violation, 2 on unreadable input.
    """
    from .check import format_report, validate_plan

    sc = _load(scenario)
    doc = _load_plan(plan, sc)
    try:
        report = validate_plan(sc, doc, dt=dt)
    except ValueError as exc:
        _fail(f"{plan}: {exc}")
    import hashlib

    made_for = (doc.get("scenario") or {}).get("sha256") if isinstance(doc.get("scenario"), dict) else None
    if made_for and made_for != hashlib.sha256(scenario.read_bytes()).hexdigest():
        typer.echo(f"info: {plan} was made for another version of {scenario} (sha256 differs)")
    for r in doc.get("robots", []):
        if isinstance(r, dict) and r.get("solved") is False:
            typer.echo(f"info: {r.get('name')} is not planned and stays at its start: {r.get('reason') or 'no reason given'}")
    typer.echo(format_report(report))
    raise typer.Exit(0 if report.ok else 1)


def _cached_roadmaps(doc: dict):
    """The roadmaps a plan of ours names, from their cache files (None when any is missing)."""
    import warnings

    from .roadmap import RoadmapCache

    out, seen = [], {}
    for entry in doc.get("roadmaps") or []:
        if not isinstance(entry, dict) or not entry.get("file") or not entry.get("key"):
            return None
        key = entry["key"]
        if key not in seen:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                rm = RoadmapCache(Path(entry["file"]).parent).load(key)
            if rm is None:
                return None
            seen[key] = {"robots": [], "nodes": rm.nodes, "edges": rm.edges, "rotation": rm.rotation}
            out.append(seen[key])
        seen[key]["robots"].append(entry.get("robot"))
    return out or None


@app.command()
def render(
    scenario: Path = typer.Argument(..., help="Scenario YAML file."),
    plan: Path = typer.Argument(..., help="plan.json to draw (ours or another tool's)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Output folder (default: the plan's folder)."),
    at: Optional[float] = typer.Option(None, "--at", help="Mark this instant (e.g. a validator's collision time) in red."),
    gif: bool = typer.Option(True, "--gif/--no-gif", help="Draw the animation GIF."),
    frames: Optional[int] = typer.Option(None, "--frames", min=2, help="Number of GIF frames."),
    dpi: int = typer.Option(100, "--dpi", min=30, max=600, help="Resolution of the pictures."),
) -> None:
    """Draw snapshots, animation and safe-interval chart of an existing plan."""
    from .fleet import path_intervals_of_plan
    from .output import render_run

    sc = _load(scenario)
    doc = _load_plan(plan, sc)
    if at is not None and not (0.0 <= at <= sc.time.horizon):
        _fail(f"--at {at:g}: must be a time within the scenario's [0, {sc.time.horizon:g}] s")
    out_dir = out if out is not None else plan.parent
    _folder(out_dir, "--out")
    written = render_run(sc, doc, out_dir, roadmaps=_cached_roadmaps(doc), path_intervals=path_intervals_of_plan(sc, doc),
                         gif=gif, frames=frames, dpi=dpi, at=at)
    for p in written:
        typer.echo(f"wrote {p}")


@app.command()
def check(
    folder: Path = typer.Argument(..., help="Folder of scenarios (searched recursively for *.yaml)."),
    jobs: Optional[int] = typer.Option(None, "--jobs", "-j", min=1, help="Parallel processes (default: number of cores)."),
    update: bool = typer.Option(False, "--update", help="Rewrite each file's expect block from the current results."),
    junit: Optional[Path] = typer.Option(None, "--junit", help="Also write a JUnit XML report here."),
    cache_dir: Path = typer.Option(Path("outputs/roadmaps"), "--cache-dir", help="Roadmap cache folder."),
    out: Optional[Path] = typer.Option(None, "--out", help="Also write each plan to OUT/<name>/plan.json."),
    allow_unsolved: bool = typer.Option(False, "--allow-unsolved",
                                        help="A scenario without an expect block that is not solved passes."),
) -> None:
    """Plan every scenario of a folder and compare with its expect block; every plan is validated too.

    A scenario without an expect block that is not solved is reported "unsolved (no expectation)" and fails,
    unless --allow-unsolved is given.
    Exit code 0 when all pass, 1 when any fails, 2 when the folder cannot be used or a scenario is unreadable.
    """
    from .check import check_folder

    if junit is not None and junit.is_dir():
        _fail(f"{junit}: --junit must be a file, not a folder")
    _folders((cache_dir, "--cache-dir"), *([(out, "--out")] if out is not None else []),
             *([(junit.parent, "--junit")] if junit is not None else []))
    raise typer.Exit(check_folder(folder, jobs=jobs, update=update, junit=junit, cache_dir=cache_dir,
                                  out_dir=out, echo=typer.echo, allow_unsolved=allow_unsolved))
