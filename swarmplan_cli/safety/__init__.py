"""Moving bodies projected onto a roadmap: safe intervals of nodes and safe departures of edges.

Takes moving bodies (obstacles, and robots planned earlier), a roadmap, a footprint and a margin.
Gives safe intervals per node and forbidden departure times per edge traversal.
Promises: every interval it returns is safe at every instant, for the footprint and margin given; it knows
no search. What it answers, and in which arrays, is the contract written in ``search/__init__.py``.

Its modules, in the order the work runs: ``bodies`` (bodies cut into space-time pieces, and where footprints
come near them), ``broad_phase`` (boxes on a grid, compiled passes), ``half_planes`` (configuration-space
obstacles kept per heading), ``interval_sets`` (unions of closed intervals, a store of runs per key),
``node_safety``, ``edge_safety``, and ``projections`` (a fleet's planned robots imprinted on a shared roadmap).
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "bodies": ["Body", "ObstacleSet"],
    "broad_phase": ["SegmentBoxes"],
    "interval_sets": ["INF", "IntervalStore", "merge_intervals"],
    "node_safety": ["LazyNodeIntervals", "NodeIntervals", "node_intervals", "safe_complement", "standing_bodies",
                    "standing_contacts"],
    "edge_safety": ["EdgeSafety"],
    "projections": ["Imprint", "Imprints"],
})
