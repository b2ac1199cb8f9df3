"""Capacity studies: how many robots fit on a floor, by planning many drawn fleets (``swarmplan capacity``).

Takes a scenario with a ``capacity`` block (``spec/scenario-format.md``): the robots to copy, where their tasks
come from, the fleet sizes and trials. It plans (``fleet.plan_scenario``) and validates (``check.validate_plan``)
every trial, so it sits above both, after ``check``.
Gives per fleet size the success rate with its 95 % Wilson interval, makespans, delays and plan times; the
capacity (the largest size whose success rate reaches the threshold); ``capacity.json``, ``capacity.csv``,
``capacity.png`` and the plan of each size's first failing trial.
Promises: the same seed gives the same trials and the same numbers (plan times aside), serially or on any
number of Dask workers; a trial that raises is that trial's error and the study goes on.

Modules: ``draw`` (a trial's seed, fleet and tasks), ``trial`` (a trial as a Dask job: its payload, what a
worker keeps, planning and validating), ``summary`` (Wilson interval, per size numbers, the answer), ``files``
(JSON, CSV, failing trials), ``plot`` (``capacity.png``), ``run`` (the study from jobs to files).
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "draw": ["DrawError", "draw_robots", "trial_data", "trial_seed"],
    "files": ["CSV_COLUMNS", "write_failed_trial", "write_tables"],
    "plot": ["plot_study"],
    "run": ["STUDY_FORMAT", "run_study", "sizes_problem", "study_jobs"],
    "summary": ["capacity_answer", "size_summary", "wilson_interval"],
    "trial": ["run_trial", "study_payload"],
})
