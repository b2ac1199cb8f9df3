"""The ``swarmplan`` command line: options, exit codes and printing only."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Optional

import typer

from . import __version__
from .scenario import ScenarioError, load_scenario, scenario_json_schema

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Time-optimal, collision-free trajectories for shape-aware robot fleets.",
    pretty_exceptions_enable=False,
)

_state = {"debug": False}


def _fail(message: str, code: int = 2) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def _load(path: Path):
    try:
        return load_scenario(path)
    except ScenarioError as exc:
        if _state["debug"]:
            raise
        _fail(str(exc))


@app.callback()
def _main(
    debug: bool = typer.Option(False, "--debug", help="Show a traceback on errors."),
    version: bool = typer.Option(False, "--version", help="Print the version and exit."),
) -> None:
    _state["debug"] = debug
    if version:
        typer.echo(f"swarmplan {__version__}")
        raise typer.Exit(0)


@app.command()
def schema() -> None:
    """Print the JSON Schema of the scenario format."""
    typer.echo(json.dumps(scenario_json_schema(), indent=2))


def main() -> None:
    try:
        app()
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        sys.exit(130)


# ---------------------------------------------------------------- commands

def _progress(quiet: bool):
    if quiet or not sys.stderr.isatty():
        return None
    return lambda msg: typer.echo(f"… {msg}", err=True)


def _cache(cache_dir: Path):
    from .roadmap import RoadmapCache

    return RoadmapCache(cache_dir)


@app.command("build-roadmap")
def build_roadmap_cmd(
    scenario: Path = typer.Argument(..., help="Scenario YAML file."),
    cache_dir: Path = typer.Option(Path("outputs/roadmaps"), "--cache-dir", help="Roadmap cache folder."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """Build (or find in the cache) every roadmap a scenario needs."""
    import warnings

    from .world import get_roadmap, roadmap_specs, static_world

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
    cache_dir: Path = typer.Option(Path("outputs/roadmaps"), "--cache-dir", help="Roadmap cache folder."),
    seed: Optional[int] = typer.Option(None, "--seed", help="Override planner.seed."),
    pictures: bool = typer.Option(True, "--pictures/--no-pictures", help="Draw PNG pictures beside plan.json."),
    gif: bool = typer.Option(True, "--gif/--no-gif", help="Draw the animation GIF."),
    frames: Optional[int] = typer.Option(None, "--frames", min=2, help="Number of GIF frames (default 10 per simulated second, at most 300)."),
    dpi: int = typer.Option(100, "--dpi", min=30, max=600, help="Resolution of the pictures."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress messages."),
) -> None:
    """Plan every robot of a scenario and write plan.json (and pictures) to the output folder.

    Exit code 0 when every robot is planned, 1 when some robot could not be, 2 on bad input.
    """
    import warnings

    from .export import plan_document, write_json
    from .multi import plan_scenario

    sc = _load(scenario)
    if seed is not None:
        sc = sc.model_copy(update={"planner": sc.planner.model_copy(update={"seed": seed})})
    out_dir = out if out is not None else Path("outputs") / sc.name
    if out_dir.exists() and not out_dir.is_dir():
        _fail(f"{out_dir}: --out must be a folder, not a file")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fleet = plan_scenario(sc, _cache(cache_dir), progress=_progress(quiet))
    for w in caught:
        typer.echo(f"warning: {w.message}", err=True)
    doc = plan_document(sc, scenario, fleet)
    write_json(out_dir / "plan.json", doc)
    if pictures:
        try:
            from .render import render_run
        except ImportError:
            render_run = None
        if render_run is not None:
            render_run(sc, doc, out_dir, fleet=fleet, gif=gif, frames=frames, dpi=dpi)
    _print_plan(doc)
    typer.echo(f"wrote {out_dir / 'plan.json'}")
    raise typer.Exit(0 if doc["solved"] else 1)


def _print_plan(doc: dict) -> None:
    typer.echo(f"{'robot':<16} {'solved':<7} {'arrival':>9} {'length':>8} {'wait':>7}")
    for r in doc["robots"]:
        arr = f"{r['arrival_time']:.2f}" if r["arrival_time"] is not None else "-"
        length = f"{r['path_length']:.2f}" if r.get("path_length") is not None else "-"
        wait = f"{r['wait_time']:.2f}" if r.get("wait_time") is not None else "-"
        typer.echo(f"{r['name']:<16} {'yes' if r['solved'] else 'no':<7} {arr:>9} {length:>8} {wait:>7}")
        if r["reason"]:
            typer.echo(f"  reason: {r['reason']}")
    t = doc["timing"]
    ms = f"{doc['makespan']:.2f} s" if doc["makespan"] is not None else "-"
    typer.echo(
        f"makespan {ms}; roadmap {t['roadmap_s']:.3f} s, intervals {t['intervals_s']:.3f} s, "
        f"search {t['search_s']:.3f} s, total {t['total_s']:.3f} s"
    )
