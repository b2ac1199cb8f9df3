"""What a search takes and gives: :class:`SearchProblem`, :class:`SearchResult`, and :func:`per_traversal`.

The search knows graphs, intervals and times only: CSR adjacency with a
travel time per entry, the safe intervals of every node, and a function that
gives the forbidden departure times of an edge traversal.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

__all__ = ["SearchProblem", "SearchResult", "per_traversal"]

INF = float("inf")


def per_traversal(fn: Callable) -> Callable:
    """``SearchProblem.unsafe_departures`` from ``fn(edges, forwards, t_los, t_his) -> [(lo, hi), ...]``.

    ``fn`` answers traversal by traversal (lists in, a list out); an answer may
    be ``(lo, hi, known_lo, known_hi)``, exact over that window.
    """
    def departures(keys, t_los, t_his):
        got = fn((keys // 2).tolist(), (keys % 2 == 1).tolist(), t_los.tolist(), t_his.tolist())
        lens = np.fromiter((len(r[0]) for r in got), np.int64, len(got))
        lo = np.concatenate([np.asarray(r[0], dtype=float) for r in got] + [np.zeros(0)])
        hi = np.concatenate([np.asarray(r[1], dtype=float) for r in got] + [np.zeros(0)])
        known = np.array([(r[2], r[3]) if len(r) == 4 else (np.nan, np.nan) for r in got], dtype=float).reshape(-1, 2)
        return keys, np.concatenate([[0], np.cumsum(lens)]), lo, hi, known[:, 0], known[:, 1]
    return departures


@dataclass
class SearchProblem:
    """One query.

    Attributes
    ----------
    indptr, indices, edge_of : numpy.ndarray
        CSR adjacency: the neighbours of ``u`` are ``indices[indptr[u]:indptr[u+1]]``,
        ``edge_of`` the undirected edge id of each entry.
    edge_time : numpy.ndarray
        Travel time of each undirected edge (forward, when ``edge_time_back`` is given).
    edge_tail : numpy.ndarray
        First node of each undirected edge (a traversal from it is "forward").
    iv_ptr, iv_lo, iv_hi : numpy.ndarray or None
        Safe intervals of each node, CSR; or None with ``intervals`` given.
    unsafe_departures : callable
        ``(keys, t_los, t_his) -> (keys, ptr, lo, hi, known_lo, known_hi)``,
        all arrays: forbidden departure times of several traversals, keyed
        ``2 * edge + forward`` (sorted, distinct), each needed exact for
        departures within ``[t_los[k], t_his[k]]``. The search asks for the
        moves of the state it expands together with those of the states next
        in its open list, so one call computes a batch. The answer gives
        traversal ``keys[j]`` the sorted, disjoint closed intervals
        ``lo[ptr[j]:ptr[j + 1]]`` to ``hi[...]``, exact over ``[known_lo[j],
        known_hi[j]]``; where that window does not hold the one asked for (NaN,
        say) the answer counts for the asked window only. Its keys may come
        in any order and may include keys not asked for (computed along, say),
        which are taken when their window holds what the search knew of them.
        :func:`per_traversal` makes one from a function answering traversal by
        traversal.
    heuristic : numpy.ndarray
        Lower bound on the time from each node to the goal (consistent).
    start, goal : int
    release : float
        Earliest departure from the start.
    horizon : float
        Arrivals later than this are not considered.
    """

    indptr: np.ndarray
    indices: np.ndarray
    edge_of: np.ndarray
    edge_time: np.ndarray
    edge_tail: np.ndarray
    iv_ptr: np.ndarray
    iv_lo: np.ndarray
    iv_hi: np.ndarray
    unsafe_departures: Callable
    heuristic: np.ndarray
    start: int
    goal: int
    release: float = 0.0
    horizon: float = INF
    start_time: float = 0.0
    crossings: np.ndarray | None = None
    """Per node, how many goals of robots planned later it touches; among paths of equal time the
    search takes one that touches fewest (their optimality is unchanged)."""
    edge_turn: np.ndarray | None = None
    """Per undirected edge, how much it turns (degrees); among paths of equal time and equal crossings the
    search takes one that turns least in all (their optimality is unchanged)."""
    edge_time_back: np.ndarray | None = None
    """Travel time of each edge backward (from its second node), where it differs from ``edge_time`` (a
    differential robot that may not reverse); inf: that way is not allowed. The heuristic must bound both."""
    intervals: Callable | None = None
    """``nodes -> (counts, lo, hi)``: safe intervals of some nodes, ``counts[k]`` of them for
    ``nodes[k]``, node after node in ``lo``/``hi``; asked for lazily in batches (instead of the CSR
    arrays) as the search reaches them."""
    known_edges: tuple | None = None
    """``(key_map, start, count, lo, hi)``: forbidden departures known for all times, not asked of
    ``unsafe_departures``: traversal ``2 * edge + forward`` has run ``r = key_map[...]``,
    ``lo[start[r]:start[r] + count[r]]`` to ``hi[start[r]:start[r] + count[r]]``, closed intervals;
    -1: ask, -2: nothing forbidden, ever."""
    tick: Callable | None = None
    """Called with the states expanded so far, every ``driver.TICK_S`` seconds of a long search (progress)."""
    from_start: np.ndarray | None = None
    """A lower bound on the time from ``start`` to each node (a straight line at full speed, say); node
    intervals are fetched in order of it plus the heuristic. Without it the search makes the static
    shortest times over the graph."""


@dataclass
class SearchResult:
    """Outcome of a search: ``steps`` are ``(node, arrival, departure)``; the last departure is None."""

    solved: bool
    arrival: float | None
    steps: list = field(default_factory=list)
    reason: str | None = None
    expansions: int = 0
    generated: int = 0
    pruned: bool = False  # some move was cut by the horizon: a later horizon might succeed
    intervals: tuple = ()  # (counts, lo, hi): the safe intervals of each node of the steps, node after node
