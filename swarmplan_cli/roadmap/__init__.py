"""Roadmaps over the static world: the PRM, the lattice, query attachment and the roadmap cache.

Takes a scenario (its floor, static obstacles, robots' footprints and planner settings) or, stage by stage, the
static world, a footprint and the planner settings.
Gives the static world (:func:`static_world`), the roadmaps the robots need (:func:`roadmap_specs`,
:func:`get_roadmap`: nodes ``(x, y, theta)``, undirected edges, :func:`edge_times`), and per robot a
:class:`QueryGraph` with its start, goal and stops attached (:func:`attach`, :func:`attach_lattice`) as CSR,
densified with straight moves near a path when asked (:class:`StraightMoves`, ``straight``).
Promises: every node and every edge is valid against the dilated static obstacles; the same settings and seed
give the same roadmap, whether built or read from the cache; attaching query poses never changes the roadmap.
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "cache": ["CACHE_FORMAT", "RoadmapCache", "kept_for", "roadmap_key"],
    "floor": ["static_world"],
    "graph": ["QueryGraph", "Roadmap", "edge_times", "query_graph"],
    "lattice": ["OFFSETS", "any_angle_offsets", "attach_lattice", "build_lattice", "lattice_cells"],
    "prm": ["attach", "build_roadmap"],
    "straight": ["STRAIGHT_CORRIDOR", "STRAIGHT_REACH", "StraightMoves", "straighten"],
    "specs": ["RoadmapSpec", "get_roadmap", "roadmap_specs"],
})
