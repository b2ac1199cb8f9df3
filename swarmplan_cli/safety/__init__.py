"""Moving bodies projected onto a roadmap: safe intervals of nodes and safe departures of edges.

Takes moving bodies (obstacles, and robots planned earlier), a roadmap, a footprint and a margin.
Gives safe intervals per node and forbidden departure times per edge traversal.
Promises: every interval it returns is safe at every instant, for the footprint and margin given; it knows
no search.
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "intervals": ["Body", "EdgeSafety", "INF", "Imprints", "LazyNodeIntervals", "ObstacleSet", "SegmentBoxes", "merge_intervals", "node_intervals"],
})
