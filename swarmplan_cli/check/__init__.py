"""Checking plans: the independent validator, and the regression over a scenario folder.

Takes a scenario and a plan.json document (the validator reads nothing of the planner), or a folder.
Gives a report of violations (contacts, speeds, turn rates, stops) found in dense time, and a regression table.
Promises: a contact anywhere in time, between its samples included, is reported.
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "regress": ["check_folder", "check_scenario", "find_scenarios", "rewrite_expect"],
    "validate": ["PlanFormatError", "ValidationReport", "Violation", "check_plan_format", "format_report", "load_plan", "validate_plan"],
})
