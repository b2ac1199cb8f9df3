"""Roadmaps over the static world: the PRM, the lattice, query attachment and the roadmap cache.

Takes the static world, a footprint and the planner settings.
Gives a roadmap (nodes ``(x, y, theta)``, edges with travel times) and a query graph with start and goal attached.
Promises: every node and every edge is valid against the dilated static obstacles; the same settings and
seed give the same roadmap, whether built or read from the cache.
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "lattice": ["OFFSETS", "attach_lattice", "build_lattice", "lattice_cells"],
    "prm": ["Roadmap", "RoadmapCache", "attach", "build_roadmap", "edge_times", "kept_for", "query_graph"],
    "world": ["get_roadmap", "roadmap_specs", "static_world"],
})
