"""Scenario format v1: the models, the YAML loader and its limits, map files, and the input checks.

Takes a YAML file or its text, as ``spec/scenario-format.md`` describes it, and the map files it names.
Gives a validated, frozen :class:`Scenario`, its JSON schema, the maps it names as cells on the floor,
and the known motions of its moving bodies as functions of time.
Promises: a scenario it returns is well formed and geometrically sane (starts and goals free of static
obstacles, motions that can be evaluated); every refusal is a :class:`ScenarioError` naming the place
(every schema error of the file, one line each; the line in the file for a problem the input checks
find; a :class:`MapError` naming the file and line, for a map file read on its own). Loading warns
(``UserWarning``) of a robot whose angles look like radians.

Modules, in the order a file goes through them: ``limits`` (sizes against hostile input),
``yaml_reader`` (file to YAML data), ``fields`` and ``models`` (the schema), ``validation_errors``
(schema errors, one line each), ``map_files`` (reading maps), ``map_cells`` (maps on the floor),
``checks`` (what the schema cannot say), ``load`` (those steps in order), ``placed`` (static obstacles
as polygons on the floor); ``errors`` (the error
type) and ``motion`` (q(t) of moving bodies) stand apart. ``Motion`` here is that q(t), made from a
scenario's motion block (``models.Motion``) by ``from_spec``.
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "errors": ["ScenarioError"],
    "limits": ["MAX_FILE_BYTES"],
    "load": ["load_scenario", "load_scenario_warned", "map_file_bytes", "parse_scenario", "scenario_json_schema"],
    "map_cells": ["cell_boxes", "expand_maps", "lattice_frame", "load_grid", "load_occupancy", "merge_cells", "obstacle_cells"],
    "map_files": ["MapError", "read_movingai", "read_occupancy"],
    "models": ["Capacity", "DynamicObstacle", "Planner", "Robot", "Scenario", "Shape", "StaticObstacle"],
    "placed": ["static_polygons"],
    "motion": ["CircleMotionQ", "Motion", "PathMotion", "ScaleProfile", "from_spec", "stationary"],
})
