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
