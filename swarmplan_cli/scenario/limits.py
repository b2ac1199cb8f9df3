"""The size limits that keep a hostile scenario or map file from exhausting time or memory.

Every limit is checked where the input is read: :mod:`.yaml_reader` (file size, YAML nodes and
aliases), the schema in :mod:`.models` (counts and sizes of fields), :mod:`.checks` (time steps,
check steps, lattice cells) and :mod:`.map_files` (map files, cells).
"""

from __future__ import annotations

__all__ = [
    "MAX_FILE_BYTES",
    "MAX_ALIAS_NODES",
    "MAX_NODES",
    "MAX_SAMPLES",
    "MAX_MIN_EDGES",
    "MAX_ATTEMPTS",
    "MAX_TIME_STEPS",
    "MAX_FLOOR_SIZE",
    "MAX_ROBOTS",
    "MAX_TRANSLATION_STEPS",
    "MAX_ROTATION_STEPS",
    "MAX_LATTICE_CELLS",
    "MAX_MAP_BYTES",
    "MAX_YAML_BYTES",
    "MAX_MAP_CELLS",
]

# --------------------------------------------------------------------------
# Scenario files
# --------------------------------------------------------------------------

#: Largest scenario file read, in bytes.
MAX_FILE_BYTES = 4 * 1024 * 1024
#: How many nodes YAML aliases may add to a document beyond those written out.
MAX_ALIAS_NODES = 100_000
#: Most YAML nodes (mappings, lists, scalars, counted with aliases expanded) in one file.
MAX_NODES = 250_000
#: Size limits that keep a hostile file from exhausting memory.
MAX_SAMPLES = 200_000
MAX_MIN_EDGES = 1_000
MAX_ATTEMPTS = 1_000_000  # orders tried: more would never end anyway
MAX_TIME_STEPS = 2_000_000
MAX_FLOOR_SIZE = 10_000.0
MAX_ROBOTS = 1_000
MAX_TRANSLATION_STEPS = 1_000_000
MAX_ROTATION_STEPS = 100_000
MAX_LATTICE_CELLS = 1024 * 1024

#: The file-size limit in words, for messages.
_LIMIT_TEXT = f"{MAX_FILE_BYTES / 2**20:g} MiB limit for scenario files"

# --------------------------------------------------------------------------
# Map files
# --------------------------------------------------------------------------

#: Largest map file (text map, YAML or image) read, in bytes.
MAX_MAP_BYTES = 64 * 1024 * 1024
#: Largest ROS map description (YAML) read, in bytes.
MAX_YAML_BYTES = 64 * 1024
#: Most cells in one map (16 Mi: 4096 x 4096).
MAX_MAP_CELLS = 4096 * 4096
