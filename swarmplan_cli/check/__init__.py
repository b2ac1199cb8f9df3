"""Checking plans: the independent validator, and the regression over a scenario folder.

Takes a scenario and a plan.json document (the validator reads nothing of the planner), or a folder.
Gives a report of violations (contacts, speeds, turn rates, stops) found in dense time, and a regression table.
Promises: a contact anywhere in time, between its samples included, is reported.

The validator is ``validate`` (``validate_plan``) and the modules it runs: ``plan_format``, ``rules``,
``tracks``, ``broad``, ``sweep``, ``instants``, ``between``, ``findings``, ``report`` (and ``poses``,
``tolerances``); the regression is the
``regress`` subpackage, the one part of ``check`` that uses the planner. ``shortest`` is the exact
shortest path of a translating robot among the static obstacles (configuration-space obstacles, visibility
graph, Dijkstra): a yardstick for the planner's path lengths, independent of it like the validator.
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "plan_format": ["PlanFormatError", "check_plan_format", "load_plan"],
    "report": ["ValidationReport", "Violation", "format_report"],
    "validate": ["validate_plan"],
    "shortest": ["ExactPath", "configuration_obstacles", "exact_shortest_path", "free_space", "visibility_path"],
    "regress.expect": ["rewrite_expect"],
    "regress.discovery": ["find_scenarios"],
    "regress.running": ["check_folder", "check_scenario"],
})
