"""Safe Interval Path Planning (Phillips & Likhachev, 2011) over a roadmap: the driver of the compiled loop.

States are ``(node, safe interval)``; each keeps its earliest arrival, which
dominates every later arrival in the same interval because waiting is free and
safe there. With a consistent heuristic the first goal state popped in an
interval that stays safe for ever is time-optimal on the roadmap.

:func:`sipp` runs in a few steps: the problem's arrays in the layout the
compiled loop reads (:class:`_Graph`), the states of the nodes whose intervals
are known (:class:`_States`, filled all at once or batch by batch), the start
and goal states, then :class:`_Run`, which calls :func:`core.run` and answers
what it stops to ask for (node intervals, room in the open list, forbidden
departures) until it ends; the parents of the goal state give the path.
"""

from __future__ import annotations

import time

import numpy as np

from ..util import ragged
from .problem import INF, SearchProblem, SearchResult

__all__ = ["sipp", "lower_bounds"]

# what each setting is for and the measurements behind it: docs/design/search.md, 'Node intervals in batches',
# 'Forbidden departures: look ahead, then prefetch' and 'Open list and progress'
LOOK_AHEAD = 3.0  # s: forbidden departures are first asked for this far past the earliest possible one
ALL_AT_ONCE = 3000  # nodes: a graph up to this size has all its node intervals computed in one batch
FIRST_SLACK = 5.0  # s: the first batch of node intervals reaches this far past the static shortest time
PREFETCH = 63  # open-list entries (its first six heap levels) whose edges come along when some must be computed
PREFETCH_REQUESTS = 768  # ... until this many traversals are asked for in one batch (a dense graph reaches it first)
TICK_S = 2.0  # s between two progress calls of a long search
TIE = 1e-9  # s: arrivals this close count as equal; the one crossing fewer later robots' goals wins
TIE_DIGITS = 9  # f is rounded to this many decimals in the open list, so such ties meet
TURN_UNIT = 1e-3  # deg: an edge's turning (SearchProblem.edge_turn) counts in whole units of this in the tie-break
TURN_SPAN = 2 ** 40  # one crossing outweighs this many turning units (over 10**9 degrees): crossings come first


def lower_bounds(indptr: np.ndarray, indices: np.ndarray, weights: np.ndarray, goal: int,
                 reversed_graph: bool = False, within: float | None = None, until: tuple | None = None) -> np.ndarray:
    """Shortest travel time from every node to ``goal`` on the graph, ignoring time (inf where unreachable).

    Waiting only adds time, so this bounds every timed arrival from below; as
    true graph distances, the bounds are consistent. ``weights`` is the travel
    time of each CSR entry; with ``reversed_graph`` the CSR given is already
    the graph with every entry turned round (no transpose is made).

    With ``within`` (s) only the nodes within that time are exact, the others inf or more than ``within``;
    with ``until`` ``(node, ratio, cap)``, those within ``t + min(ratio * t, cap)`` (and a little more) of the
    time ``t`` of ``node`` (:func:`core.dijkstra_within`): a shortest-path corridor needs no more.
    """
    return _graph_times(indptr, indices, weights, goal, to_node=not reversed_graph, within=within, until=until)


def _graph_times(indptr, indices, weights, node: int, to_node: bool, within=None, until=None) -> np.ndarray:
    """Static shortest times to (or from) ``node`` over the CSR graph (all of them, or as :func:`lower_bounds`
    bounds them)."""
    from .core import dijkstra, dijkstra_within

    indptr = np.ascontiguousarray(indptr, dtype=np.int64)
    dst = np.ascontiguousarray(indices, dtype=np.int64)
    weights = np.ascontiguousarray(weights, dtype=float)
    if to_node:  # distances *to* the node: run on the reversed graph
        n = len(indptr) - 1
        src = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
        order = np.argsort(dst, kind="stable")
        indptr = np.searchsorted(dst[order], np.arange(n + 1)).astype(np.int64)
        dst, weights = src[order], weights[order]
    if within is None and until is None:
        return dijkstra(indptr, dst, weights, int(node))
    target, ratio, cap = until if until is not None else (-1, 0.0, 0.0)
    return dijkstra_within(indptr, dst, weights, int(node), int(target), float(ratio), float(cap),
                           INF if within is None else float(within))


def sipp(p: SearchProblem, max_expansions: int = 2_000_000) -> SearchResult:
    """Time-optimal path from ``p.start`` to ``p.goal`` on the roadmap, or the reason there is none.

    The expansions run compiled (:mod:`.core`) over what is known of the
    nodes' intervals and the edges' forbidden departures; whenever they need
    more, it is asked of ``p`` here and the search goes on where it stopped.

    Parameters
    ----------
    p : SearchProblem
        The graph, its intervals and forbidden departures, the start and goal.
    max_expansions : int, optional
        States expanded before the search gives up.

    Returns
    -------
    SearchResult
        Solved with the timed steps of the path, or the reason it is not.
    """
    from . import core

    g = _Graph(p)
    st = _States(g.n)
    nodes = _AllIntervals(p, g, st) if p.intervals is None else _IntervalBatches(p, g, st)
    t0 = p.start_time
    nodes.learn([p.start, p.goal])
    s_iv, goal_last, refusal = _end_states(p, st, t0)
    if refusal is not None:
        return SearchResult(False, None, reason=refusal)
    run = _Run(core, p, g, st, s_iv, goal_last, max_expansions)
    try:
        status = run.until_done(nodes.learn)
    finally:
        run.edges.release()
    return _outcome(core, status, st, goal_last, run.ints, max_expansions)


class _Graph:
    """The problem's graph as the compiled loop reads it: contiguous int64 and float arrays."""

    def __init__(self, p: SearchProblem):
        self.n = len(p.indptr) - 1
        self.n_edges = len(p.edge_time)
        self.indptr = np.ascontiguousarray(p.indptr, dtype=np.int64)
        self.indices = np.ascontiguousarray(p.indices, dtype=np.int64)
        self.edge_of = np.ascontiguousarray(p.edge_of, dtype=np.int64)
        forward = np.asarray(p.edge_time, dtype=float)
        back = forward if p.edge_time_back is None else np.asarray(p.edge_time_back, dtype=float)
        self.edge_time = np.ascontiguousarray(np.column_stack([forward, back]))  # (m, 2): forward, backward
        self.edge_tail = np.ascontiguousarray(p.edge_tail, dtype=np.int64)
        self.heuristic = np.ascontiguousarray(p.heuristic, dtype=float)
        self.cross = (np.zeros(1, dtype=np.int64) if p.crossings is None
                      else np.ascontiguousarray(p.crossings, dtype=np.int64))
        self.edge_pen = np.zeros(1, dtype=np.int64)
        if p.edge_turn is not None:  # turning ties after crossings: one int64 penalty, compared lexicographically
            self.edge_pen = np.rint(np.abs(np.asarray(p.edge_turn, dtype=float)) / TURN_UNIT).astype(np.int64)
            if p.crossings is not None:
                self.cross = self.cross * TURN_SPAN
        self.degree = int(np.diff(self.indptr).max()) if self.n else 0


class _AllIntervals:
    """Node intervals given whole (the problem's CSR arrays): every node's states are made at once."""

    def __init__(self, p: SearchProblem, g: _Graph, st: _States):
        ptr, lo_all, hi_all = (np.asarray(x) for x in (p.iv_ptr, p.iv_lo, p.iv_hi))
        st.add(np.arange(g.n), np.diff(ptr), np.asarray(lo_all, float), np.asarray(hi_all, float))

    def learn(self, nodes) -> None:
        """Nothing to fetch: every node is known."""


class _IntervalBatches:
    """Node intervals asked of ``p.intervals`` in batches, in order of a static bound on any path through them.

    The bound is the time from the start plus the heuristic to the goal: the
    search expands states by f = g + h with g at least that time from the
    start, so each batch holds the nodes it will reach until f passes the
    bound. A small graph is fetched whole in the first batch.
    """

    def __init__(self, p: SearchProblem, g: _Graph, st: _States):
        self.p, self.st = p, st
        if g.n <= ALL_AT_ONCE:
            self.tube = np.where(np.isfinite(g.heuristic), 0.0, INF)
        else:
            from_start = p.from_start
            if from_start is None:
                from_start = _graph_times(g.indptr, g.indices, g.edge_time.min(axis=1)[g.edge_of], p.start, to_node=False)
            self.tube = from_start + g.heuristic
        self.reached = np.isfinite(self.tube)  # the others cannot lead to the goal
        self.bound = -INF

    def learn(self, nodes) -> None:
        """Fetch the safe intervals of the nodes not known yet, in one batch (in node order)."""
        known = self.st.first
        nodes = np.asarray(nodes, dtype=np.int64)
        new = nodes[known[nodes] < 0]
        if not len(new):
            return
        bound = self.bound
        grown = bound + max(1.0, 0.25 * abs(bound)) if bound > -INF else -INF
        bound = self.bound = max(float(self.tube[new].max()) + (FIRST_SLACK if grown == -INF else 0.0), grown)
        fetch_now = (self.tube <= bound) & self.reached & (known < 0)
        fetch_now[new] = True
        new = np.flatnonzero(fetch_now)
        counts, lo, hi = self.p.intervals(new)
        self.st.add(new, np.asarray(counts, dtype=np.int64), np.asarray(lo, float), np.asarray(hi, float))


def _end_states(p: SearchProblem, st: _States, t0: float):
    """``(start state, goal's last state, None)``, or ``(None, None, why the search cannot begin)``."""
    s_iv = None
    first = int(st.first[p.start])
    for k in range(first, first + int(st.count[p.start])):
        if st.iv_lo[k] <= t0 <= st.iv_hi[k]:
            s_iv = k
            break
    if s_iv is None:
        return None, None, f"the start is not free of moving bodies at t={t0:g}"
    if st.iv_hi[s_iv] < p.release:
        return None, None, f"the start is reached by a moving body at t={st.iv_hi[s_iv]:.2f}, before the release"
    goal_last = int(st.first[p.goal] + st.count[p.goal] - 1)
    if st.count[p.goal] == 0 or st.iv_hi[goal_last] != INF:
        return None, None, "the goal is not free for good before the horizon"
    return s_iv, goal_last, None


class _Run:
    """The arrays :func:`core.run` works in, kept across its calls, and the answers to what it stops to ask for."""

    def __init__(self, core, p: SearchProblem, g: _Graph, st: _States, s_iv: int, goal_last: int,
                 max_expansions: int):
        self.core, self.p, self.g, self.st = core, p, g, st
        t0 = p.start_time
        scale = 10.0 ** TIE_DIGITS
        self.heap = _open_list(t0, g.heuristic[p.start], s_iv, scale)
        st.g[s_iv], st.pen[s_iv], st.par_dep[s_iv] = t0, 0, t0
        self.edges = _EdgeAnswers(core, g.n_edges, p.known_edges)
        # requests out: the nodes of one expansion, and the traversals of it and of the PREFETCH states next in line
        self.req_nodes = np.zeros(max(g.degree, 1), dtype=np.int64)
        n_req = max(g.degree, 1) * (PREFETCH + 1)
        self.req = [np.zeros(n_req, dtype=np.int64), np.zeros(n_req, dtype=np.int64), np.zeros(n_req), np.zeros(n_req)]
        self.ints, self.floats = _settings(core, p, goal_last, max_expansions, t0, scale)

    def until_done(self, learn) -> int:
        """Call the compiled loop, answering its needs (``learn`` for node intervals), until it ends; its status."""
        core, p, g, st, ints = self.core, self.p, self.g, self.st, self.ints
        last_tick = time.perf_counter()
        while True:
            if p.tick is not None and time.perf_counter() - last_tick >= TICK_S:
                p.tick(int(ints[core.I_EXPANSIONS]))
                last_tick = time.perf_counter()
            e = self.edges
            status = core.run(g.indptr, g.indices, g.edge_of, g.edge_time, g.edge_tail, g.heuristic, g.cross, g.edge_pen,
                              st.first, st.count, st.iv_lo, st.iv_hi, st.node_of, st.g, st.pen, st.par, st.par_dep,
                              st.closed, st.asked, *self.heap, e.w_lo, e.w_hi, e.e_start, e.e_len, *e.pool, *e.x_store,
                              self.req_nodes, *self.req, ints, self.floats)
            if status == core.NEED_NODES:
                learn(self.req_nodes[:ints[core.I_N_NODES]])
            elif status == core.NEED_ROOM:
                cap = max(2 * len(self.heap[0]), int(ints[core.I_ROOM]))
                self.heap = [np.concatenate([a, np.zeros(cap - len(a), dtype=a.dtype)]) for a in self.heap]
            elif status == core.NEED_EDGES:
                e.learn(self.req, int(ints[core.I_N_REQ]), p.unsafe_departures)
            else:
                return status


def _open_list(t0: float, h_start, s_iv: int, scale: float) -> list:
    """The open list holding the start state alone: arrays ``(f, pen, -g, state)``, room for 1024 entries.

    f is rounded so that paths of equal time (up to rounding) are told apart
    by how many nodes they pass that robots planned later need, then by how
    much they turn (``pen`` holds both), then the deepest first (on a lattice, where many paths tie, that expands far fewer
    states: see docs/design/search.md, 'Ties').
    """
    cap = 1024  # grown when the loop asks for room
    heap = [np.zeros(cap), np.zeros(cap, dtype=np.int64), np.zeros(cap), np.zeros(cap, dtype=np.int64)]
    heap[0][0], heap[2][0], heap[3][0] = np.rint((t0 + h_start) * scale) / scale, -t0, s_iv
    return heap


def _settings(core, p: SearchProblem, goal_last: int, max_expansions: int, t0: float, scale: float):
    """The loop's ``ints`` (counters and settings) and ``floats`` (settings), see core's ``I_`` and ``F_``."""
    ints = np.zeros(core.N_INTS, dtype=np.int64)
    ints[[core.I_PENDING, core.I_HEAP_N, core.I_GOAL_LAST, core.I_START, core.I_MAX_EXP, core.I_CROSS,
          core.I_PREFETCH, core.I_REQ_CAP, core.I_TURN]] = [-1, 1, goal_last, p.start, max_expansions,
                                                            p.crossings is not None, PREFETCH, PREFETCH_REQUESTS,
                                                            p.edge_turn is not None]
    floats = np.zeros(core.N_FLOATS)
    floats[[core.F_DEPART_FLOOR, core.F_HORIZON, core.F_LOOK_AHEAD, core.F_TIE, core.F_TIE_SCALE]] = [
        max(p.release, t0), p.horizon, LOOK_AHEAD, TIE, scale]
    return ints, floats


class _EdgeAnswers:
    """The forbidden departures known per traversal ``2 * edge + forward``, and the window each is exact over.

    Traversal ``key`` forbids ``pool[0][e_start[key]:e_start[key] + e_len[key]]``
    to ``pool[1][...]``, exact for departures in ``[w_lo[key], w_hi[key]]``
    (empty while unknown); ``x_store`` is the problem's ``known_edges`` (or
    "ask" for every traversal), read by the loop before these.
    """

    def __init__(self, core, n_edges: int, known_edges):
        self.n_keys = 2 * n_edges
        self.w_lo, self.w_hi, self.e_start, self.e_len = _key_arrays(self.n_keys)
        self._written = []  # the keys learnt, reset when the arrays go back to _FREE_KEY_ARRAYS
        self.pool = [np.zeros(256), np.zeros(256)]
        self.pool_n = 0
        if known_edges is not None:
            self.x_store = [np.ascontiguousarray(x, dtype=t)
                            for x, t in zip(known_edges, (np.int64, np.int64, np.int64, float, float))]
        else:
            self.x_store = [np.full(2 * n_edges, core.ASK, dtype=np.int64), np.zeros(0, dtype=np.int64),
                            np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0)]

    def learn(self, req: list, n_all: int, unsafe_departures) -> None:
        """Ask ``unsafe_departures`` for the first ``n_all`` requests and keep what the answer makes known.

        The requests are what this expansion needs, and what the states next in
        line will, answered together. An answer is exact over the window asked
        for, or over a wider one the callee says it knows (when it holds the
        asked one); a key not asked for is taken when its window holds what the
        search knew of it.
        """
        keys, rows = np.unique(2 * req[0][:n_all] + req[1][:n_all], return_index=True)
        t_lo, t_hi = req[2][rows], req[3][rows]  # a traversal asked twice: its first window (this expansion's)
        got, ptr, lo, hi, k_lo, k_hi = unsafe_departures(keys, t_lo, t_hi)
        row = np.minimum(np.searchsorted(keys, got), len(keys) - 1)
        asked = keys[row] == got
        a_lo, a_hi = np.where(asked, t_lo[row], INF), np.where(asked, t_hi[row], -INF)
        holds = (k_lo <= a_lo) & (k_hi >= a_hi)
        take = np.flatnonzero(asked | (holds & (k_lo <= self.w_lo[got]) & (k_hi >= self.w_hi[got])))
        lens = np.diff(ptr)[take]
        owner, local = ragged(lens)
        size = self.pool_n + len(owner)
        if size > len(self.pool[0]):
            self.pool = [np.concatenate([a, np.zeros(max(size, 2 * len(a)) - len(a))]) for a in self.pool]
        at = ptr[take][owner] + local
        self.pool[0][self.pool_n:size], self.pool[1][self.pool_n:size] = lo[at], hi[at]
        keys = got[take]
        self._written.append(keys)
        self.e_start[keys], self.e_len[keys] = self.pool_n + np.cumsum(lens) - lens, lens
        self.pool_n = size
        holds = holds[take]
        self.w_lo[keys] = np.where(holds, k_lo[take], a_lo[take])
        self.w_hi[keys] = np.where(holds, k_hi[take], a_hi[take])

    def release(self) -> None:
        """Give the per-key arrays back, as fresh ones are (every key unknown), for the next search of this size."""
        if self.w_lo is None:
            return
        for keys in self._written:
            self.w_lo[keys], self.w_hi[keys], self.e_start[keys], self.e_len[keys] = INF, -INF, 0, 0
        free = _FREE_KEY_ARRAYS.get(self.n_keys)
        if free is None:
            while len(_FREE_KEY_ARRAYS) >= KEY_ARRAYS_SIZES:
                del _FREE_KEY_ARRAYS[next(iter(_FREE_KEY_ARRAYS))]
            free = _FREE_KEY_ARRAYS[self.n_keys] = []
        if len(free) < KEY_ARRAYS_KEPT:
            free.append((self.w_lo, self.w_hi, self.e_start, self.e_len))
        self.w_lo = self.w_hi = self.e_start = self.e_len = None
        self._written = []


# Per-key arrays of searches done, by size, reset (every key unknown): a search of a graph of that size takes
# them instead of four new ones. On a large roadmap (an any-angle lattice of 170 000 edges: 11 MB) making them
# afresh took about a third of a search; a search touches few of its keys, so resetting those is cheap.
_FREE_KEY_ARRAYS: dict[int, list] = {}
KEY_ARRAYS_KEPT = 1  # free sets kept per size (a search while another runs makes its own)
KEY_ARRAYS_SIZES = 2  # sizes kept: the one first kept goes for a third


def _key_arrays(n_keys: int) -> tuple:
    """``(w_lo, w_hi, e_start, e_len)`` of ``n_keys`` traversal keys, every one unknown (INF, -INF, 0, 0)."""
    free = _FREE_KEY_ARRAYS.get(n_keys)
    if free:
        return free.pop()
    return (np.full(n_keys, INF), np.full(n_keys, -INF), np.zeros(n_keys, dtype=np.int64),
            np.zeros(n_keys, dtype=np.int64))


def _outcome(core, status: int, st: _States, goal_last: int, ints: np.ndarray, max_expansions: int) -> SearchResult:
    """The :class:`SearchResult` of the loop's final ``status``."""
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
