"""Safe Interval Path Planning over ``(node, safe interval)`` states, with waiting.

Takes a :class:`SearchProblem`: a graph in CSR form with travel times, the safe intervals of its nodes (or a
function that gives them in batches), a function of the forbidden departures of edge traversals, and a consistent
heuristic (:func:`lower_bounds` gives one).
Gives a :class:`SearchResult`: the earliest arrival at the goal and the timed path to it, or the reason there is none.
Promises: the path is time-optimal on the graph given; every arrival and wait lies in a safe interval of its node
and no move departs at a forbidden time; it knows no geometry (``problem`` says what it takes, ``driver`` runs
it, ``core`` is the compiled expansion loop).
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "driver": ["lower_bounds", "sipp"],
    "problem": ["SearchProblem", "SearchResult", "per_traversal"],
})
