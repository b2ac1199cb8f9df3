"""Safe Interval Path Planning over ``(node, safe interval)`` states, with waiting.

Takes a :class:`SearchProblem`: a graph in CSR form with travel times, the safe intervals of its nodes (or a
function that gives them in batches), a function of the forbidden departures of edge traversals, and a consistent
heuristic (:func:`lower_bounds` gives one).
Gives a :class:`SearchResult`: the earliest arrival at the goal and the timed path to it, or the reason there is none.
Promises: the path is time-optimal on the graph given; every arrival and wait lies in a safe interval of its node
and no move departs at a forbidden time; it knows no geometry (``problem`` says what it takes, ``driver`` runs
it, ``core`` is the compiled expansion loop).

The contract with whoever answers its questions (``safety`` does, for moving bodies), in arrays only:

* a traversal is keyed ``2 * edge + forward``; its forbidden departures come back as sorted, disjoint closed
  intervals, ``(keys, ptr, lo, hi, known_lo, known_hi)``, exact over ``[known_lo, known_hi]`` or, where that
  window does not hold the one asked for (NaN, say), over the window asked (``SearchProblem.unsafe_departures``);
* node intervals come as ``(counts, lo, hi)``: each node's safe intervals, node after node;
* ``SearchProblem.known_edges`` maps a key to a run of forbidden departures known for all times, or to -1
  (not known: ask) or -2 (nothing forbidden, ever).

You may change anything inside ``driver`` and ``core`` (states, open list, ties, batching, look-ahead) as long
as these meanings hold; nothing in ``safety`` depends on how the search asks.
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "driver": ["lower_bounds", "sipp"],
    "problem": ["SearchProblem", "SearchResult", "per_traversal"],
})
