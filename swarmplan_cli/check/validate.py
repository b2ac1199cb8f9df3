"""An independent checker of ``plan.json`` files against their scenario.

``swarmplan validate SCENARIO PLAN`` reads a plan written by swarmplan or by
any other tool and checks it in dense time (sampled every ``dt`` up to the last
instant anything moves, plus every trajectory row time and event, and between
the samples by conservative advancement): floor bounds, static and moving
obstacles, other robots, speed and turn-rate limits, start, goal, release,
horizon, stops and footprints.

It deliberately shares no collision code with the planner: footprints are
placed here with numpy (rotation and translation of the body vertices) and
tested with plain shapely 2 predicates on the placed polygons, so a mistake in
the planner's own geometry cannot hide itself.

The steps, each in its module: the plan is read and its format checked
(``plan_format``); the rules its rows alone decide are checked (``rules``);
every robot and moving obstacle becomes a track cut into segments with boxes
(``tracks``); the broad phase pairs segments whose boxes meet (``broad``); in
the windows it gives, bodies are tested at the sampled instants (``instants``)
and the intervals between them cleared or walked by conservative advancement
(``between``), all driven by ``sweep``; the findings are collapsed into
reported intervals (``findings``, ``report``).
"""

from __future__ import annotations

import math

from ..scenario import expand_maps
from .findings import _Findings
from .instants import _build_world, _sample_times, _static_polygons
from .plan_format import _parse_plan
from .report import Note, ValidationReport
from .rules import _check_summary
from .sweep import _check_fleet

__all__ = ["validate_plan"]


def validate_plan(scenario, plan: dict, *, dt: float = 0.01) -> ValidationReport:
    """Check a plan against its scenario at densely sampled instants.

    Parameters
    ----------
    scenario : swarmplan_cli.scenario.Scenario
        The scenario.
    plan : dict
        Parsed ``plan.json``; its format is checked first.
    dt : float, optional
        Sampling step (s), from 0 to the last instant anything moves (the
        last row, release or footprint change of any robot, or the horizon
        while a moving obstacle has not settled; the state then stands for
        every later instant); every trajectory row time, footprint change,
        release time and obstacle knot is sampled as well. Any plan is
        checked, in windows of time per pair of bodies: memory does not grow
        with robots times instants.

    Returns
    -------
    ValidationReport
        Violations (kinds ``floor``, ``static``, ``dynamic``, ``robot``,
        ``speed``, ``start``, ``goal``, ``release``, ``horizon``, ``stop``,
        ``footprint``, ``summary``) and notes (``dilation``, ``margin``,
        ``scenario``). Contact counts: touching an obstacle or another robot is
        a violation; touching the floor's boundary from inside is not.

    Raises
    ------
    PlanFormatError
        The plan is not a readable plan for this scenario.
    ValueError
        ``dt`` is not a positive number.
    """
    scenario = expand_maps(scenario)  # map cells become plain rectangle obstacles
    plans = _parse_plan(plan, scenario)
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive number, got {dt!r}")
    times, is_grid, t_end = _sample_times(scenario, plans, float(dt))
    out = _Findings(times, rest=t_end < float(scenario.time.horizon))

    _check_summary(plan, plans, out)
    _note_other_scenario(plan, scenario, out)
    world = _build_world(scenario, plans, times, is_grid, t_end, out)
    statics, s_names = _static_polygons(scenario)
    _check_fleet(world, float(dt), statics, s_names, float(scenario.planner.dilation))
    out.finish()
    return ValidationReport(out.violations, out.notes, len(times))


def _note_other_scenario(plan: dict, scenario, out: _Findings) -> None:
    """A note when the plan names another scenario than the one it is validated against."""
    sc_name = plan.get("scenario", {}).get("name") if isinstance(plan.get("scenario"), dict) else None
    if isinstance(sc_name, str) and sc_name != scenario.name:
        detail = f"plan is for scenario {sc_name!r}, validating against {scenario.name!r}"
        out.notes.append(Note(0.0, "plan", None, "scenario", detail))
