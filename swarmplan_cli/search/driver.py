"""Safe Interval Path Planning (Phillips & Likhachev, 2011) over a roadmap.

The search knows graphs, intervals and times only: CSR adjacency with a
travel time per entry, the safe intervals of every node, and a function that
gives the forbidden departure times of an edge traversal. States are
``(node, safe interval)``; each keeps its earliest arrival, which dominates
every later arrival in the same interval because waiting is free and safe
there. With a consistent heuristic the first goal state popped in an interval
that stays safe for ever is time-optimal on the roadmap.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..util import ragged

__all__ = ["SearchProblem", "SearchResult", "sipp", "lower_bounds", "per_traversal"]

INF = float("inf")
LOOK_AHEAD = 3.0  # s: forbidden departures are first asked for this far past the earliest possible one
ALL_AT_ONCE = 3000  # nodes: a graph up to this size has all its node intervals computed in one batch
FIRST_SLACK = 5.0  # s: the first batch of node intervals reaches this far past the static shortest time
PREFETCH = 63  # open-list entries (its first six heap levels) whose edges come along when some must be computed
TICK_S = 2.0  # s between two progress calls of a long search
TIE = 1e-9  # s: arrivals this close count as equal; the one crossing fewer later robots' goals wins
TIE_DIGITS = 9  # f is rounded to this many decimals in the open list, so such ties meet


def lower_bounds(indptr: np.ndarray, indices: np.ndarray, weights: np.ndarray, goal: int,
                 reversed_graph: bool = False) -> np.ndarray:
    """Shortest travel time from every node to ``goal`` on the graph, ignoring time (inf where unreachable).

    Waiting only adds time, so this bounds every timed arrival from below; as
    true graph distances, the bounds are consistent. ``weights`` is the travel
    time of each CSR entry; with ``reversed_graph`` the CSR given is already
    the graph with every entry turned round (no transpose is made).
    """
    return _graph_times(indptr, indices, weights, goal, to_node=not reversed_graph)


def _graph_times(indptr, indices, weights, node: int, to_node: bool) -> np.ndarray:
    """Static shortest times to (or from) ``node`` over the CSR graph."""
    from .core import dijkstra

    indptr = np.ascontiguousarray(indptr, dtype=np.int64)
    dst = np.ascontiguousarray(indices, dtype=np.int64)
    weights = np.ascontiguousarray(weights, dtype=float)
    if to_node:  # distances *to* the node: run on the reversed graph
        n = len(indptr) - 1
        src = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
        order = np.argsort(dst, kind="stable")
        indptr = np.searchsorted(dst[order], np.arange(n + 1)).astype(np.int64)
        dst, weights = src[order], weights[order]
    return dijkstra(indptr, dst, weights, int(node))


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
        Travel time of each undirected edge.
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
    intervals: Callable | None = None
    """``nodes -> (counts, lo, hi)``: safe intervals of some nodes, ``counts[k]`` of them for
    ``nodes[k]``, node after node in ``lo``/``hi``; asked for lazily in batches (instead of the CSR
    arrays) as the search reaches them."""
    known_edges: tuple | None = None
    """``(key_map, start, count, lo, hi)``: forbidden departures known for all times, not asked of
    ``unsafe_departures``: traversal ``2 * edge + forward`` has run ``r = key_map[...]``,
    ``lo[start[r]:start[r] + count[r]]`` to ``hi[...]`` (see :class:`intervals.IntervalStore`);
    -1: ask, -2: nothing forbidden, ever."""
    tick: Callable | None = None
    """Called with the states expanded so far, every TICK_S seconds of a long search (progress)."""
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


def sipp(p: SearchProblem, max_expansions: int = 2_000_000) -> SearchResult:
    """Time-optimal path from ``p.start`` to ``p.goal`` on the roadmap, or the reason there is none.

    The expansions run compiled (:mod:`search_core`) over what is known of the
    nodes' intervals and the edges' forbidden departures; whenever they need
    more, it is asked of ``p`` here and the search goes on where it stopped.
    """
    from . import core

    n = len(p.indptr) - 1
    n_edges = len(p.edge_time)
    indptr = np.ascontiguousarray(p.indptr, dtype=np.int64)
    indices = np.ascontiguousarray(p.indices, dtype=np.int64)
    edge_of = np.ascontiguousarray(p.edge_of, dtype=np.int64)
    edge_time = np.ascontiguousarray(p.edge_time, dtype=float)
    edge_tail = np.ascontiguousarray(p.edge_tail, dtype=np.int64)
    heuristic = np.ascontiguousarray(p.heuristic, dtype=float)
    cross = (np.zeros(1, dtype=np.int64) if p.crossings is None
             else np.ascontiguousarray(p.crossings, dtype=np.int64))
    degree = int(np.diff(indptr).max()) if n else 0

    st = _States(n)
    if p.intervals is None:
        ptr, lo_all, hi_all = (np.asarray(x) for x in (p.iv_ptr, p.iv_lo, p.iv_hi))
        st.add(np.arange(n), np.diff(ptr), np.asarray(lo_all, float), np.asarray(hi_all, float))

        def learn(nodes):
            pass
    else:
        # Nodes are fetched in order of a static bound on any path through them (time from the start
        # plus the heuristic to the goal): the search expands states by f = g + h with g at least that
        # time from the start, so each batch holds the nodes it will reach until f passes the bound.
        # A small graph is fetched whole in the first batch.
        if n <= ALL_AT_ONCE:
            tube = np.where(np.isfinite(heuristic), 0.0, INF)
        else:
            from_start = p.from_start
            if from_start is None:
                from_start = _graph_times(indptr, indices, edge_time[edge_of], p.start, to_node=False)
            tube = from_start + heuristic
        reached = np.isfinite(tube)  # the others cannot lead to the goal
        fetch = {"bound": -INF}

        def learn(nodes):
            """Fetch the safe intervals of the nodes not known yet, in one batch (in node order)."""
            known = st.first
            nodes = np.asarray(nodes, dtype=np.int64)
            new = nodes[known[nodes] < 0]
            if not len(new):
                return
            bound = fetch["bound"]
            grown = bound + max(1.0, 0.25 * abs(bound)) if bound > -INF else -INF
            bound = fetch["bound"] = max(float(tube[new].max()) + (FIRST_SLACK if grown == -INF else 0.0), grown)
            fetch_now = (tube <= bound) & reached & (known < 0)
            fetch_now[new] = True
            new = np.flatnonzero(fetch_now)
            counts, lo, hi = p.intervals(new)
            st.add(new, np.asarray(counts, dtype=np.int64), np.asarray(lo, float), np.asarray(hi, float))

    t0 = p.start_time
    learn([p.start, p.goal])
    s_iv = None
    first = int(st.first[p.start])
    for k in range(first, first + int(st.count[p.start])):
        if st.iv_lo[k] <= t0 <= st.iv_hi[k]:
            s_iv = k
            break
    if s_iv is None:
        return SearchResult(False, None, reason=f"the start is not free of moving bodies at t={t0:g}")
    if st.iv_hi[s_iv] < p.release:
        return SearchResult(
            False, None, reason=f"the start is reached by a moving body at t={st.iv_hi[s_iv]:.2f}, before the release"
        )
    goal_last = int(st.first[p.goal] + st.count[p.goal] - 1)
    if st.count[p.goal] == 0 or st.iv_hi[goal_last] != INF:
        return SearchResult(False, None, reason="the goal is not free for good before the horizon")

    # heap entries: (f, crossings, -g, state); f is rounded so that paths of equal time (up to rounding)
    # are told apart by how many nodes they pass that robots planned later need, then the deepest first
    # (on a lattice, where many paths tie, that expands far fewer states)
    scale = 10.0 ** TIE_DIGITS
    cap = 1024  # grown when the loop asks for room
    heap = [np.zeros(cap), np.zeros(cap, dtype=np.int64), np.zeros(cap), np.zeros(cap, dtype=np.int64)]
    heap[0][0], heap[2][0], heap[3][0] = np.rint((t0 + heuristic[p.start]) * scale) / scale, -t0, s_iv
    st.g[s_iv], st.pen[s_iv], st.par_dep[s_iv] = t0, 0, t0
    # forbidden departures per traversal 2 * edge + forward, and the window each is exact over
    w_lo, w_hi = np.full(2 * n_edges, INF), np.full(2 * n_edges, -INF)
    e_start, e_len = np.zeros(2 * n_edges, dtype=np.int64), np.zeros(2 * n_edges, dtype=np.int64)
    pool = [np.zeros(256), np.zeros(256)]
    pool_n = 0
    if p.known_edges is not None:
        x_store = [np.ascontiguousarray(x, dtype=t) for x, t in zip(p.known_edges, (np.int64, np.int64, np.int64, float, float))]
    else:
        x_store = [np.full(2 * n_edges, core.ASK, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64),
                   np.zeros(0), np.zeros(0)]
    req_nodes = np.zeros(max(degree, 1), dtype=np.int64)
    n_req = max(degree, 1) * (PREFETCH + 1)
    req = [np.zeros(n_req, dtype=np.int64), np.zeros(n_req, dtype=np.int64), np.zeros(n_req), np.zeros(n_req)]
    ints = np.zeros(core.N_INTS, dtype=np.int64)
    ints[[core.I_PENDING, core.I_HEAP_N, core.I_GOAL_LAST, core.I_START, core.I_MAX_EXP, core.I_CROSS,
          core.I_PREFETCH]] = [-1, 1, goal_last, p.start, max_expansions, p.crossings is not None, PREFETCH]
    floats = np.zeros(core.N_FLOATS)
    floats[[core.F_DEPART_FLOOR, core.F_HORIZON, core.F_LOOK_AHEAD, core.F_TIE, core.F_TIE_SCALE]] = [
        max(p.release, t0), p.horizon, LOOK_AHEAD, TIE, scale]

    last_tick = time.perf_counter()
    while True:
        if p.tick is not None and time.perf_counter() - last_tick >= TICK_S:
            p.tick(int(ints[core.I_EXPANSIONS]))
            last_tick = time.perf_counter()
        status = core.run(indptr, indices, edge_of, edge_time, edge_tail, heuristic, cross,
                          st.first, st.count, st.iv_lo, st.iv_hi, st.node_of, st.g, st.pen, st.par, st.par_dep,
                          st.closed, st.asked, *heap, w_lo, w_hi, e_start, e_len, *pool, *x_store,
                          req_nodes, *req, ints, floats)
        if status == core.NEED_NODES:
            learn(req_nodes[:ints[core.I_N_NODES]])
        elif status == core.NEED_ROOM:
            cap = max(2 * len(heap[0]), int(ints[core.I_ROOM]))
            heap = [np.concatenate([a, np.zeros(cap - len(a), dtype=a.dtype)]) for a in heap]
        elif status == core.NEED_EDGES:
            # what this expansion needs, and what the states next in line will, answered together
            n_all = int(ints[core.I_N_REQ])
            keys, rows = np.unique(2 * req[0][:n_all] + req[1][:n_all], return_index=True)
            t_lo, t_hi = req[2][rows], req[3][rows]  # a traversal asked twice: its first window (this expansion's)
            got, ptr, lo, hi, k_lo, k_hi = p.unsafe_departures(keys, t_lo, t_hi)
            # exact over the window asked for, or over a wider one the callee says it knows (when it holds the
            # asked one); a key not asked for is taken when its window holds what the search knew of it
            row = np.minimum(np.searchsorted(keys, got), len(keys) - 1)
            asked = keys[row] == got
            a_lo, a_hi = np.where(asked, t_lo[row], INF), np.where(asked, t_hi[row], -INF)
            holds = (k_lo <= a_lo) & (k_hi >= a_hi)
            take = np.flatnonzero(asked | (holds & (k_lo <= w_lo[got]) & (k_hi >= w_hi[got])))
            lens = np.diff(ptr)[take]
            owner, local = ragged(lens)
            size = pool_n + len(owner)
            if size > len(pool[0]):
                pool = [np.concatenate([a, np.zeros(max(size, 2 * len(a)) - len(a))]) for a in pool]
            at = ptr[take][owner] + local
            pool[0][pool_n:size], pool[1][pool_n:size] = lo[at], hi[at]
            keys = got[take]
            e_start[keys], e_len[keys] = pool_n + np.cumsum(lens) - lens, lens
            pool_n = size
            holds = holds[take]
            w_lo[keys] = np.where(holds, k_lo[take], a_lo[take])
            w_hi[keys] = np.where(holds, k_hi[take], a_hi[take])
        else:
            break
    expansions, generated = int(ints[core.I_EXPANSIONS]), int(ints[core.I_GENERATED])
    if status == core.SOLVED:
        steps = _steps(st, goal_last)
        on_path = np.array([u for u, _, _ in steps], dtype=np.int64)
        counts = st.count[on_path]
        owner, local = ragged(counts)
        at = st.first[on_path][owner] + local
        return SearchResult(True, float(st.g[goal_last]), steps, None, expansions, generated,
                            intervals=(counts, st.iv_lo[at], st.iv_hi[at]))
    if status == core.TOO_MANY:
        return SearchResult(False, None, reason=f"search stopped after {max_expansions} expansions",
                            expansions=expansions, generated=generated)
    return SearchResult(False, None, reason="no collision-free path on the roadmap before the horizon",
                        expansions=expansions, generated=generated, pruned=bool(ints[core.I_PRUNED]))


class _States:
    """The search's states, ``(node, safe interval)``, numbered as the nodes' intervals become known."""

    def __init__(self, n_nodes: int):
        self.first = np.full(n_nodes, -1, dtype=np.int64)  # node -> its first state; its states are consecutive
        self.count = np.zeros(n_nodes, dtype=np.int64)
        self.size = 0
        self._alloc(64)

    def _alloc(self, cap: int) -> None:
        old = dict(self.__dict__)
        fresh = {"iv_lo": np.zeros(cap), "iv_hi": np.zeros(cap), "node_of": np.zeros(cap, dtype=np.int64),
                 "g": np.full(cap, INF), "pen": np.full(cap, np.iinfo(np.int64).max, dtype=np.int64),
                 "par": np.full(cap, -1, dtype=np.int64), "par_dep": np.zeros(cap),
                 "closed": np.zeros(cap, dtype=np.bool_), "asked": np.full(cap, np.nan)}
        for name, arr in fresh.items():
            if name in old:
                arr[:self.size] = old[name][:self.size]
            setattr(self, name, arr)

    def add(self, nodes, counts, lo, hi) -> None:
        """The states of ``nodes``, ``counts[k]`` intervals each, bounds ``lo``/``hi`` in node order."""
        total = int(counts.sum())
        if self.size + total > len(self.g):
            self._alloc(max(2 * len(self.g), self.size + total))
        s = self.size
        self.first[nodes] = s + np.cumsum(counts) - counts
        self.count[nodes] = counts
        self.iv_lo[s:s + total], self.iv_hi[s:s + total] = lo, hi
        self.node_of[s:s + total] = np.repeat(nodes, counts)
        self.size += total


def _steps(st: _States, si: int):
    """``(node, arrival, departure)`` along the parents from the start to state ``si``."""
    path = []
    while si != -1:
        path.append(si)
        si = int(st.par[si])
    path.reverse()
    steps = []
    for k, state in enumerate(path):
        depart = float(st.par_dep[path[k + 1]]) if k + 1 < len(path) else None
        steps.append((int(st.node_of[state]), float(st.g[state]), depart))
    return steps
