"""The ``swarmplan`` command line: options, exit codes and printing only."""

from __future__ import annotations

import inspect
import json
import os
import sys
from pathlib import Path
from typing import Optional

import typer
from typer.core import TyperCommand, TyperGroup

from . import __version__
from .scenario import ScenarioError, load_scenario_warned, scenario_json_schema

def _plain_flags(command, ctx) -> None:
    """No type beside a flag in the help (Typer shows ``<bool>`` there, which reads as if ``--quiet true`` were
    taken; a flag takes no value): an empty metavar, ``--help`` included."""
    for param in command.get_params(ctx):
        if getattr(param, "is_flag", False):
            param.metavar = ""


def _unwrapped(text: str | None) -> str | None:
    """A docstring's paragraphs (blank-line separated) each on one line: its line breaks are the source's
    wrapping, and the help, wrapped to the terminal, would break there too."""
    if not text:
        return text
    return "\n\n".join(" ".join(p.split()) for p in inspect.cleandoc(text).split("\n\n"))


class _Command(TyperCommand):
    """A command whose help shows no ``<bool>`` beside its flags and wraps its text to the terminal only."""

    def format_help(self, ctx, formatter):
        _plain_flags(self, ctx)
        self.help = _unwrapped(self.help)
        return super().format_help(ctx, formatter)


class _Group(TyperGroup):
    """The ``swarmplan`` group, its help as :class:`_Command`'s."""

    def format_help(self, ctx, formatter):
        _plain_flags(self, ctx)
        return super().format_help(ctx, formatter)


app = typer.Typer(
    cls=_Group,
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


@app.command(cls=_Command)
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

_TIME_LIMIT_HELP = ("Override planner.time_limit: seconds after the fleet plan begins past which no "
                    "conflict-based search goes on (above 0).")

_INTERVALS_HELP = ("Robots in intervals.png, longest waits first (default 12); 'all' for every robot, "
                   "12 a page: intervals-1.png, intervals-2.png, ...")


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


_CACHE_HELP = ("Roadmap cache folder (default: roadmaps/ beside the output folder, as for every command: "
               "outputs/roadmaps/ without --out, runs/roadmaps/ for --out runs/x).")


def _default_cache(out: Optional[Path]) -> Path:
    """The roadmap cache of an output folder ``out`` (None: the default ``outputs/<name>/``): ``roadmaps/`` beside it.

    One rule for run, capacity and build-roadmap (and check, whose plan folders are ``OUT/<name>/``), so that
    ``build-roadmap --out DIR`` fills the cache ``run --out DIR`` reads (docs/design/roadmap.md, "Where the cache
    goes").
    """
    return (out.parent if out is not None else Path("outputs")) / "roadmaps"


def _cache(cache_dir: Path):
    from .roadmap import RoadmapCache

    _folder(cache_dir, "--cache-dir")
    return RoadmapCache(cache_dir)


@app.command("build-roadmap", cls=_Command)
def build_roadmap_cmd(
    scenario: Path = typer.Argument(..., help="Scenario YAML file."),
    out: Optional[Path] = typer.Option(None, "--out", help="The output folder of the run to prepare, as run's --out: "
                                       "the roadmaps go to the cache that run --out DIR reads. Nothing else is "
                                       "written there."),
    cache_dir: Optional[Path] = typer.Option(None, "--cache-dir", help=_CACHE_HELP),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """Build (or find in the cache) every roadmap a scenario needs.

    The cache is the one run reads: roadmaps/ beside the output folder (outputs/roadmaps/ by default, runs/roadmaps/
    for --out runs/x).
    """
    import warnings

    import numpy as np

    from .geometry import describe_shape
    from .roadmap import get_roadmap, roadmap_specs, static_world

    sc = _load(scenario)
    cache = _cache(cache_dir if cache_dir is not None else _default_cache(out))
    world = static_world(sc)
    rows = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for spec in roadmap_specs(sc):
            rm, cached, secs = get_roadmap(spec, world, sc.planner, cache)
            size = np.ptp(spec.verts, axis=0)
            rows.append({
                "robots": list(spec.robots), "footprint": describe_shape(spec.shape), "rotation": bool(spec.rotation),
                "footprint_size": [round(float(size[0]), 4), round(float(size[1]), 4)],
                "key": spec.key, "nodes": int(len(rm.nodes)),
                "edges": int(len(rm.edges)), "seconds": round(secs, 4), "file": str(cache.path(spec.key).resolve()),
                "cached": cached,
            })
    for w in caught:
        typer.echo(f"warning: {w.message}", err=True)
    if as_json:
        typer.echo(json.dumps({"scenario": sc.name, "roadmaps": rows}, indent=2))
        return
    for r in rows:
        typer.echo(
            f"{', '.join(r['robots'])} (footprint {r['footprint']}, {'turns' if r['rotation'] else 'fixed heading'}): "
            f"{r['nodes']} nodes, {r['edges']} edges, {r['seconds']:.3f} s, "
            f"{'cached' if r['cached'] else 'built'} -> {r['file']}"
        )


@app.command(cls=_Command)
def run(
    scenario: Path = typer.Argument(..., help="Scenario YAML file."),
    out: Optional[Path] = typer.Option(None, "--out", help="Output folder (default outputs/<name>/)."),
    cache_dir: Optional[Path] = typer.Option(None, "--cache-dir", help=_CACHE_HELP),
    seed: Optional[int] = typer.Option(None, "--seed", min=0, help="Override planner.seed."),
    time_limit: Optional[float] = typer.Option(None, "--time-limit", metavar="SECONDS", help=_TIME_LIMIT_HELP),
    pictures: bool = typer.Option(True, "--pictures/--no-pictures", help="Draw pictures beside plan.json (--no-pictures: none at all, GIF included)."),
    gif: bool = typer.Option(True, "--gif/--no-gif", help="Draw the animation GIF."),
    frames: Optional[int] = typer.Option(None, "--frames", min=2, help="Number of GIF frames (default 10 per simulated second, at most 300)."),
    dpi: int = typer.Option(100, "--dpi", min=30, max=600, help="Resolution of the pictures."),
    intervals: str = typer.Option("12", "--intervals", metavar="N|all", help=_INTERVALS_HELP),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress display on stderr (it only shows in a terminal)."),
) -> None:
    """Plan every robot of a scenario and write plan.json (and pictures) to the output folder.

    Exit code 0 when every robot is planned, 1 when some robot could not be, 2 on bad input.
    """
    import warnings

    from .output import plan_document, write_json
    from .fleet import plan_scenario

    shown = _intervals_shown(intervals)
    limit = _time_limit_option(time_limit)
    sc = _load(scenario)
    if seed is not None:
        sc = sc.model_copy(update={"planner": sc.planner.model_copy(update={"seed": seed})})
    if limit is not None:
        sc = sc.model_copy(update={"planner": sc.planner.model_copy(update={"time_limit": limit})})
    out_dir = out if out is not None else Path("outputs") / sc.name
    chosen_cache = cache_dir is not None
    if cache_dir is None:
        cache_dir = _default_cache(out)
    _folders((out_dir, "--out"), (cache_dir, "--cache-dir"))  # before planning, which may take long
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fleet = plan_scenario(sc, _cache(cache_dir), progress=_progress(quiet))
    for w in caught:
        typer.echo(f"warning: {w.message}", err=True)
    if not chosen_cache:
        _elsewhere_in_the_default_cache(fleet.roadmaps, cache_dir, out)
    doc = plan_document(sc, scenario, fleet)
    write_json(out_dir / "plan.json", doc)
    # the results first: drawing a large fleet takes a while, and a Ctrl-C while drawing keeps the plan
    _print_plan(doc)
    typer.echo(f"wrote {out_dir / 'plan.json'}")
    typer.echo(f"roadmap cache: {cache_dir}")
    written = []
    if pictures:
        written = _draw(sc, doc, out_dir, fleet, _progress(quiet), gif=gif, frames=frames, dpi=dpi, intervals=shown)
    _drop_stale_pictures(out_dir, written)
    raise typer.Exit(0 if doc["solved"] else 1)


def _elsewhere_in_the_default_cache(rows: list, cache_dir: Path, out: Path) -> None:
    """A note when ``run --out`` built roadmaps that ``outputs/roadmaps/`` (build-roadmap's cache without --out)
    already held: how to use that one, or to fill this one."""
    default = _default_cache(None)
    if default.resolve() == cache_dir.resolve():
        return
    built = [r for r in rows if r.get("file") and not r.get("cached")]
    if built and all((default / Path(r["file"]).name).is_file() for r in built):
        typer.echo(f"note: {default} already held the roadmaps built now (build-roadmap and check without --out cache there);"
                   f" --cache-dir {default} reads them, build-roadmap --out {out} fills {cache_dir}", err=True)


def _draw(sc, doc: dict, out_dir: Path, fleet, say, **kw) -> list:
    """The run's pictures, with progress; a Ctrl-C keeps plan.json, drops the earlier run's pictures, exits 130."""
    import signal

    try:
        from .output import render_run  # matplotlib: a second or so

        return render_run(sc, doc, out_dir, roadmaps=fleet.roadmap_data, path_intervals=fleet.path_intervals(),
                          progress=(lambda what: say(f"drawing {what}")) if say else None, **kw)
    except (KeyboardInterrupt, _Stopped) as stop:
        if isinstance(stop, _Stopped) and stop.signum != signal.SIGINT:
            raise
        plan_time = (out_dir / "plan.json").stat().st_mtime_ns
        _drop_stale_pictures(out_dir, [p for p in out_dir.iterdir() if p.stat().st_mtime_ns >= plan_time])
        typer.echo(f"swarmplan: interrupted (Ctrl-C) while drawing; {out_dir / 'plan.json'} is complete, "
                   f"pictures not drawn are left out (swarmplan render draws them)", err=True)
        raise typer.Exit(130)


PICTURES = ("snapshots.png", "animation.gif", "roadmap.png", "intervals.png")


def _drop_stale_pictures(out_dir: Path, written) -> list[Path]:
    """Remove pictures of an earlier run that this run did not redraw (they would show another plan); returns them."""
    keep = {Path(p).name for p in written}
    pages = [p.name for p in out_dir.glob("intervals-*.png") if p.stem.split("-", 1)[1].isdigit()]
    gone = [out_dir / name for name in (*PICTURES, *pages) if name not in keep and (out_dir / name).is_file()]
    for path in gone:
        path.unlink()
    return gone


def _time_limit_option(value: Optional[float]) -> Optional[float]:
    """``--time-limit``: None (the scenario's planner.time_limit), or a number of seconds above 0; else exit 2."""
    import math

    if value is not None and not (math.isfinite(value) and value > 0.0):
        _fail(f"--time-limit {value:g}: must be a number of seconds above 0 (it overrides planner.time_limit)")
    return value


def _intervals_shown(value: str):
    """``--intervals``: a number of robots (at least 1), or None for ``all``; anything else exits 2."""
    if value.strip().lower() == "all":
        return None
    try:
        n = int(value)
    except ValueError:
        n = 0
    if n < 1:
        _fail(f"--intervals {value}: must be a number of robots (at least 1) or 'all'")
    return n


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
    if len(order.get("planned", [])) > 1 and order.get("attempts"):  # none with planner.fleet: conflict-based
        parts = [_many(order["attempts"], "attempt")]
        if doc["settings"].get("improve_attempts"):
            if improve.get("tried"):
                parts.append(f"{improve['tried']} more tried for a lower sum of arrival times, {improve['kept']} kept")
            else:
                parts.append("no other order to try for a lower sum of arrival times")
        typer.echo(f"planned in the order {', '.join(order['planned'])} ({'; '.join(parts)})")
    for g in doc.get("groups", []):
        outcome = "solved" if g.get("solved") else "not solved"
        typer.echo(f"planned jointly (conflict-based): {', '.join(g['robots'])}: {outcome}, "
                   f"{g['expansions']} expansions, {g['seconds']:.3f} s")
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


@app.command(cls=_Command)
def validate(
    scenario: Path = typer.Argument(..., help="Scenario YAML file."),
    plan: Path = typer.Argument(..., help="plan.json to check (ours or another tool's)."),
    dt: float = typer.Option(0.01, "--dt", min=1e-4, max=1.0,
                             help="Step of the checked instants (s); contacts between them are looked for too."),
    all_planned: bool = typer.Option(False, "--all-planned",
                                     help="Also fail (exit 1) when some robot of the plan is not planned."),
) -> None:
    """Check a plan densely in time: floor, static and moving obstacles, other robots, speeds, start and goal.

    Between the checked instants, contact is looked for by conservative advancement.

    Exit code 0 when clean, 1 on any violation (with --all-planned, also on an unplanned robot), 2 on unreadable input.
    """
    from .check import format_report, validate_plan

    sc = _load(scenario)
    doc = _load_plan(plan, sc)
    try:
        report = validate_plan(sc, doc, dt=dt)
    except ValueError as exc:
        _fail(f"{plan}: {exc}")
    import hashlib

    header = doc.get("scenario") if isinstance(doc.get("scenario"), dict) else {}
    made_for, named = header.get("sha256"), header.get("name")
    infos = []
    renamed = isinstance(named, str) and named != sc.name  # the validator's own note says so, not said twice
    if not renamed and made_for and made_for != hashlib.sha256(scenario.read_bytes()).hexdigest():
        infos.append(f"{plan} was made for another version of {scenario} (sha256 differs)")
    unplanned = [r for r in doc.get("robots", []) if isinstance(r, dict) and r.get("solved") is False]
    for r in unplanned:
        infos.append(f"{r.get('name')} is not planned and stays at its start: {r.get('reason') or 'no reason given'}")
    for line in infos:
        typer.echo(f"info: {line}")
    typer.echo(format_report(report, infos=len(infos)))
    if all_planned and unplanned and report.ok:
        typer.echo(f"FAIL (--all-planned): {_many(len(unplanned), 'robot')} not planned: "
                   f"{', '.join(str(r.get('name')) for r in unplanned)}")
    raise typer.Exit(0 if report.ok and not (all_planned and unplanned) else 1)


def _cached_roadmaps(doc: dict, sc=None):
    """The roadmaps a plan of ours names, from their cache files (None when any is missing).

    With the scenario ``sc``, each roadmap whose key is one of the scenario's also gets its footprint (``verts``).
    """
    import warnings

    from .roadmap import RoadmapCache, roadmap_specs

    footprints = {spec.key: spec.verts for spec in roadmap_specs(sc)} if sc is not None else {}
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
            seen[key] = {"robots": [], "nodes": rm.nodes, "edges": rm.edges, "rotation": rm.rotation,
                         "verts": footprints.get(key)}
            out.append(seen[key])
        seen[key]["robots"].append(entry.get("robot"))
    return out or None


@app.command(cls=_Command)
def render(
    scenario: Path = typer.Argument(..., help="Scenario YAML file."),
    plan: Path = typer.Argument(..., help="plan.json to draw (ours or another tool's)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Output folder (default: the plan's folder)."),
    at: Optional[float] = typer.Option(None, "--at", help="Mark this instant (e.g. a validator's collision time) in red."),
    gif: bool = typer.Option(True, "--gif/--no-gif", help="Draw the animation GIF."),
    frames: Optional[int] = typer.Option(None, "--frames", min=2, help="Number of GIF frames."),
    dpi: int = typer.Option(100, "--dpi", min=30, max=600, help="Resolution of the pictures."),
    intervals: str = typer.Option("12", "--intervals", metavar="N|all", help=_INTERVALS_HELP),
) -> None:
    """Draw snapshots, animation and safe-interval chart of an existing plan."""
    from .fleet import path_intervals_of_plan
    from .output import render_run

    shown = _intervals_shown(intervals)
    sc = _load(scenario)
    doc = _load_plan(plan, sc)
    if at is not None and not (0.0 <= at <= sc.time.horizon):
        _fail(f"--at {at:g}: must be a time within the scenario's [0, {sc.time.horizon:g}] s")
    out_dir = out if out is not None else plan.parent
    _folder(out_dir, "--out")
    written = render_run(sc, doc, out_dir, roadmaps=_cached_roadmaps(doc, sc), path_intervals=path_intervals_of_plan(sc, doc),
                         gif=gif, frames=frames, dpi=dpi, at=at, intervals=shown)
    for p in written:
        typer.echo(f"wrote {p}")
    # pictures in the folder older than the plan and not redrawn show another plan
    made = plan.stat().st_mtime_ns
    for path in _drop_stale_pictures(out_dir, [p for p in out_dir.iterdir() if p.stat().st_mtime_ns >= made]):
        typer.echo(f"removed {path} (drawn before this plan was written)")


@app.command(cls=_Command)
def export(
    plan: Path = typer.Argument(..., help="plan.json to export (ours or another tool's)."),
    fmt: str = typer.Option("csv", "--format", metavar="csv|ros|ros1",
                            help="csv: one file, a row per robot per sample; ros: a ROS 2 nav_msgs/Path YAML per "
                                 "robot; ros1: the same with ROS 1 field names."),
    rate: float = typer.Option(10.0, "--rate", min=0.001, max=10000.0, help="Samples per second."),
    with_rows: bool = typer.Option(False, "--with-rows",
                                   help="Also a sample at every row of the plan (its turns, stops and speed changes), "
                                        "so that interpolating the samples linearly gives the plan's motion."),
    out: Optional[Path] = typer.Option(None, "--out",
                                       help="Output folder (default: the plan's folder; for ros and ros1 its ros/)."),
) -> None:
    """Resample a plan at a fixed rate for other tools: CSV (robot,t,x,y,theta_deg,v) or ROS nav_msgs/Path YAML.

    Exit code 0 when written, 2 on an unreadable plan or bad option.
    """
    from .check import PlanFormatError, load_plan
    from .output import EXPORT_FORMATS, plan_samples, write_csv, write_ros_paths

    if fmt not in EXPORT_FORMATS:
        _fail(f"--format {fmt}: must be one of {', '.join(EXPORT_FORMATS)}")
    try:
        doc = load_plan(plan)
        samples, skipped = plan_samples(doc, rate, with_rows)
    except (PlanFormatError, ValueError) as exc:
        msg = str(exc)
        _fail(msg if msg.startswith(str(plan)) else f"{plan}: {msg}")
    out_dir = out if out is not None else (plan.parent if fmt == "csv" else plan.parent / "ros")
    _folder(out_dir, "--out")
    for name in skipped:
        typer.echo(f"warning: {_left_out(doc, name)}", err=True)
    try:
        written = [write_csv(samples, out_dir / "trajectories.csv")] if fmt == "csv" else \
            write_ros_paths(samples, out_dir, ros1=fmt == "ros1")
    except ValueError as exc:
        _fail(f"{plan}: {exc}")
    for p in written:
        typer.echo(f"wrote {p}")


def _left_out(doc: dict, name: str) -> str:
    """The export's warning for unplanned robot ``name``: which planned robots may drive through its start."""
    from .output import planned_before

    before = planned_before(doc, name)
    said = f"{name} is not planned: left out"
    if before == []:
        return said
    who = "robots planned before it" if before is None else \
        ", ".join(before[:3]) + (f" and {len(before) - 3} more" if len(before) > 3 else "")
    return (f"{said}; {who} did not avoid it standing at its start and may drive through it there "
            "(swarmplan validate says where)")


@app.command(cls=_Command)
def check(
    folder: Path = typer.Argument(..., help="Folder of scenarios (searched recursively for *.yaml), or one "
                                  "scenario file."),
    jobs: Optional[int] = typer.Option(None, "--jobs", "-j", min=1, help="Parallel processes of a local process pool instead of Dask (1: in this process)."),
    update: bool = typer.Option(False, "--update", help="Rewrite each file's expect block from the current results."),
    junit: Optional[Path] = typer.Option(None, "--junit", help="Also write a JUnit XML report here."),
    cache_dir: Optional[Path] = typer.Option(None, "--cache-dir", help="Roadmap cache folder (default: roadmaps/ in "
                                             "the --out folder, else outputs/roadmaps/: the one run reads for the "
                                             "same plan folders)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Also write each plan to OUT/<name>/plan.json."),
    allow_unsolved: bool = typer.Option(False, "--allow-unsolved",
                                        help="A scenario without an expect block that is not solved passes."),
    workers: Optional[int] = typer.Option(None, "--workers", min=1, help="Worker processes of the local Dask cluster (default: cores; 1: serial)."),
    serial: bool = typer.Option(False, "--serial", help="No cluster: every scenario in this process."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Address of a running Dask scheduler (tcp://host:8786)."),
) -> None:
    """Plan every scenario of a folder (or one scenario file) and compare with its expect block; every plan is
    validated too.

    A scenario without an expect block that is not solved is reported "unsolved (no expectation)" and fails,
    unless --allow-unsolved is given.

    Exit code 0 when all pass, 1 when any fails, 2 when the folder cannot be used, a scenario is unreadable
    or the scheduler does not answer.
    """
    from .check import check_folder
    from .util import SchedulerUnreachable

    if junit is not None and junit.is_dir():
        _fail(f"{junit}: --junit must be a file, not a folder")
    if jobs is not None and (workers is not None or serial or scheduler is not None):
        _fail("--jobs runs a local process pool: leave out --workers, --serial and --scheduler")
    engine = None if jobs is not None else _jobs(workers, serial, scheduler)
    if cache_dir is None:  # beside the plan folders OUT/<name>/, as run --out OUT/<name> has it
        cache_dir = (out if out is not None else Path("outputs")) / "roadmaps"
    _folders((cache_dir, "--cache-dir"), *([(out, "--out")] if out is not None else []),
             *([(junit.parent, "--junit")] if junit is not None else []))
    try:
        code = check_folder(folder, jobs=jobs, update=update, junit=junit, cache_dir=cache_dir, out_dir=out,
                            echo=typer.echo, allow_unsolved=allow_unsolved, engine=engine)
    except SchedulerUnreachable as exc:
        _fail(str(exc))
    raise typer.Exit(code)


def _sizes_option(text: Optional[str]) -> Optional[list[int]]:
    """``--sizes 5,10,20`` or ``--sizes 5:100:5`` (from:to:step, to included)."""
    if text is None:
        return None
    try:
        if ":" in text:
            bits = [int(b) for b in text.split(":")]
            if len(bits) not in (2, 3):
                raise ValueError
            start, stop, step = bits[0], bits[1], bits[2] if len(bits) == 3 else 1
            if step < 1:
                raise ValueError
            if stop < start:
                _fail(f"--sizes {text}: from:to:step runs from {start} up to {stop}, which is smaller; give"
                      f" {stop}:{start}:{step}")
            sizes = list(range(start, stop + 1, step))
        else:
            sizes = [int(b) for b in text.split(",") if b.strip()]
    except ValueError:
        _fail(f"--sizes {text}: give sizes as 5,10,20 or from:to:step (5:100:5)")
    if not sizes or min(sizes) < 1:
        _fail(f"--sizes {text}: give at least one fleet size, each 1 or more")
    return sizes


def _trial_counter(quiet: bool):
    """``progress(finished, total)`` drawing a bar on stderr (a terminal only), or None."""
    if quiet or not sys.stderr.isatty():
        return None

    def show(finished: int, total: int) -> None:
        filled = int(30 * finished / max(total, 1))
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (30 - filled)}] {finished}/{total} trials")
        if finished == total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return show


def _jobs(workers: Optional[int], serial: bool, scheduler: Optional[str]):
    from .util import Jobs

    if scheduler is not None and (serial or workers is not None):
        _fail("--scheduler runs on that cluster's workers: leave out --workers and --serial")
    return Jobs(workers=workers, scheduler=scheduler, serial=serial)


@app.command(cls=_Command)
def capacity(
    scenario: Path = typer.Argument(..., help="Scenario YAML file with a capacity block."),
    out: Optional[Path] = typer.Option(None, "--out", help="Output folder (default: NAME-capacity/ in outputs/, NAME the scenario's name)."),
    cache_dir: Optional[Path] = typer.Option(None, "--cache-dir", help=_CACHE_HELP),
    sizes: Optional[str] = typer.Option(None, "--sizes", help="Fleet sizes: 5,10,20 or from:to:step (overrides capacity.sizes)."),
    trials: Optional[int] = typer.Option(None, "--trials", min=1, help="Trials per size (overrides capacity.trials)."),
    seed: Optional[int] = typer.Option(None, "--seed", min=0, help="Seed of the draws (overrides capacity.seed)."),
    time_limit: Optional[float] = typer.Option(None, "--time-limit", metavar="SECONDS",
                                               help=_TIME_LIMIT_HELP.replace("Override", "Override in every trial")),
    success: float = typer.Option(0.95, "--success", min=0.0, max=1.0, help="Success rate a size needs to count."),
    delay: Optional[float] = typer.Option(None, "--delay", min=0.0, help="Also report the first size whose mean delay exceeds this (s)."),
    workers: Optional[int] = typer.Option(None, "--workers", min=1, help="Worker processes of the local Dask cluster (default: cores; 1: serial)."),
    serial: bool = typer.Option(False, "--serial", help="No cluster: every trial in this process."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Address of a running Dask scheduler (tcp://host:8786)."),
    plot: bool = typer.Option(True, "--plot/--no-plot", help="Draw capacity.png."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar on stderr (it only shows in a terminal)."),
) -> None:
    """How many robots fit: plan and validate many drawn fleets of each size, and report the capacity.

    Exit code 0 when the study ran, 2 on bad input or an unreachable scheduler, 130 on Ctrl-C (the trials
    finished by then are written).
    """
    from .study import run_study, sizes_problem
    from .util import SchedulerUnreachable

    limit = _time_limit_option(time_limit)
    sc = _load(scenario)
    if sc.capacity is None:
        _fail(f"{scenario}: capacity: the scenario has no capacity block (see docs/spec/scenario-format.md)")
    chosen = _sizes_option(sizes)
    problem = sizes_problem(sc, chosen)
    if problem:
        _fail(f"{scenario}: {problem}")
    out_dir = out if out is not None else Path("outputs") / f"{sc.name}-capacity"
    if cache_dir is None:
        cache_dir = _default_cache(out)
    _folders((out_dir, "--out"), (cache_dir, "--cache-dir"))
    engine = _jobs(workers, serial, scheduler)
    try:
        with engine:
            doc = run_study(sc, scenario, engine, out_dir=out_dir, sizes=chosen, trials=trials, seed=seed,
                            success=success, delay=delay, cache_dir=cache_dir.absolute(), plot=plot,
                            progress=_trial_counter(quiet), time_limit=limit)
    except SchedulerUnreachable as exc:
        _fail(str(exc))
    _print_study(doc)
    for name in ("capacity.json", "capacity.csv", "capacity.png"):
        if name != "capacity.png" or (plot and doc["sizes"]):
            typer.echo(f"wrote {out_dir / name}")


def _many(n: int, word: str) -> str:
    """``"1 robot"``, ``"3 robots"``."""
    return f"{n} {word}" + ("" if n == 1 else "s")


def _print_study(doc: dict) -> None:
    def num(v, fmt="{:.2f}"):
        return "-" if v is None else fmt.format(v)

    typer.echo(f"{'size':>5} {'trials':>6} {'success':>8} {'95% interval':>14} {'makespan':>9} {'p95':>8}"
               f" {'delay':>7} {'plan s':>7}")
    for r in doc["sizes"]:
        interval = f"[{r['wilson_low']:.2f}, {r['wilson_high']:.2f}]"
        typer.echo(f"{r['size']:>5} {r['trials']:>6} {r['success_rate']:>8.2f} {interval:>14}"
                   f" {num(r['makespan_mean']):>9} {num(r['makespan_p95']):>8} {num(r['delay_mean']):>7}"
                   f" {num(r['plan_s_mean']):>7}")
    s = doc["summary"]
    cap = "none of the sizes" if s["capacity"] is None else _many(s["capacity"], "robot")
    rule = f"success rate >= {s['success_threshold']:g}"
    if s.get("capacity_is_lower_bound"):
        cap, rule = f"at least {cap}", rule + " up to the largest size tried; try larger --sizes"
    mode = doc["settings"]["mode"]
    if mode.startswith("local "):
        mode = f"{mode.split()[1]} local Dask workers"
    elif mode != "serial":
        mode = f"Dask scheduler {mode}"
    typer.echo(f"capacity: {cap} ({rule}); {mode}, {doc['wall_s']:.1f} s")
    at = next((r for r in doc["sizes"] if r["size"] == s["capacity"]), None)
    if at is not None and at["wilson_low"] < s["success_threshold"]:
        typer.echo(f"note: from {_many(at['trials'], 'trial')}, the 95 % interval of the success rate at"
                   f" {_many(at['size'], 'robot')}"
                   f" reaches down to {at['wilson_low']:.2f}; more --trials narrow it")
    if s["delay_threshold"] is not None:
        at = "no size" if s["delay_exceeded_at"] is None else _many(s["delay_exceeded_at"], "robot")
        typer.echo(f"mean delay first exceeds {s['delay_threshold']:g} s at: {at}")
