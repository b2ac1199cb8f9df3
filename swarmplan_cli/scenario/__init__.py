"""Scenario format v1: the models, the YAML loader and its limits, map files, and the input checks.

Takes a YAML file (or a mapping) as ``spec/scenario-format.md`` describes it.
Gives a validated :class:`Scenario`, its JSON schema, the maps it names as cells, and the known motions
of its moving bodies as functions of time.
Promises: a scenario it returns is well formed and geometrically sane (starts and goals free of static
obstacles, motions that can be evaluated); every refusal is a :class:`ScenarioError` naming the place.
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "maps": ["MapError", "cell_boxes", "expand_maps", "lattice_frame", "load_grid", "load_occupancy", "merge_cells", "obstacle_cells", "read_movingai", "read_occupancy"],
    "models": ["MAX_FILE_BYTES", "Scenario", "ScenarioError", "Shape", "load_scenario", "parse_scenario", "scenario_json_schema"],
    "motion": ["CircleMotionQ", "Motion", "PathMotion", "ScaleProfile", "from_spec", "stationary"],
})
