"""Safe Interval Path Planning over ``(node, safe interval)`` states, with waiting.

Takes a graph in CSR form with travel times, node safe intervals and a function of forbidden departures.
Gives the earliest arrival at the goal and the timed path to it.
Promises: time-optimal on the graph given, with a consistent heuristic; it knows no geometry.
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "driver": ["SearchProblem", "SearchResult", "lower_bounds", "per_traversal", "sipp"],
})
