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

import heapq
from bisect import bisect_right
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

__all__ = ["SearchProblem", "SearchResult", "sipp", "earliest_departure", "lower_bounds"]

INF = float("inf")
LOOK_AHEAD = 3.0  # s: forbidden departures are first asked for this far past the earliest possible one
ALL_AT_ONCE = 3000  # nodes: a graph up to this size has all its node intervals computed in one batch
PREFETCH = 63  # open-list entries (its first six heap levels) whose edges come along when some must be computed
TIE = 1e-9  # s: arrivals this close count as equal; the one crossing fewer later robots' goals wins
TIE_DIGITS = 9  # f is rounded to this many decimals in the open list, so such ties meet


def lower_bounds(indptr: np.ndarray, indices: np.ndarray, weights: np.ndarray, goal: int) -> np.ndarray:
    """Shortest travel time from every node to ``goal`` on the graph, ignoring time (inf where unreachable).

    Waiting only adds time, so this bounds every timed arrival from below; as
    true graph distances, the bounds are consistent. ``weights`` is the travel
    time of each CSR entry.
    """
    return _graph_times(indptr, indices, weights, goal, to_node=True)


def _graph_times(indptr, indices, weights, node: int, to_node: bool) -> np.ndarray:
    """Static shortest times to (or from) ``node`` over the CSR graph."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    n = len(indptr) - 1
    src = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
    dst = np.asarray(indices, dtype=np.int64)
    same_row = src[1:] == src[:-1]
    if not np.any(same_row & (dst[1:] <= dst[:-1])):
        # each row's neighbours ascending and distinct (as attach builds them): the arrays are the matrix
        graph = csr_matrix((np.asarray(weights, dtype=float), dst, np.asarray(indptr)), shape=(n, n))
        return dijkstra(graph.T.tocsr() if to_node else graph, directed=True, indices=node)
    if to_node:  # distances *to* the node: run on the reversed graph
        src, dst = dst, src
    # parallel entries reduced to the fastest
    key = src * n + dst
    order = np.lexsort((weights, key))
    key, w = key[order], np.asarray(weights, dtype=float)[order]
    first = np.ones(len(key), dtype=bool)
    first[1:] = key[1:] != key[:-1]
    key, w = key[first], w[first]
    graph = csr_matrix((w, (key // n, key % n)), shape=(n, n))
    return dijkstra(graph, directed=True, indices=node)


def earliest_departure(t: float, lo: np.ndarray, hi: np.ndarray) -> float:
    """Earliest time >= t outside the closed, sorted, disjoint intervals ``[lo, hi]`` (end points are free)."""
    k = bisect_right(lo, t) - 1 if len(lo) else -1
    if k >= 0 and t < hi[k]:
        return float(hi[k])
    return t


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
        ``(edges, forwards, t_los, t_his, ahead=None) -> [(lo, hi), ...]``:
        forbidden departure times of several traversals, each exact for
        departures within ``[t_los[k], t_his[k]]``. ``ahead``, when given, is
        a function returning more requests in the same form, likely to come
        soon; the callee may compute them along with the ones it must.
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
    """``nodes -> [(lo list, hi list), ...]``: safe intervals of some nodes, asked for lazily in
    batches (instead of the CSR arrays) as the search reaches them."""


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


def sipp(p: SearchProblem, max_expansions: int = 2_000_000) -> SearchResult:
    """Time-optimal path from ``p.start`` to ``p.goal`` on the roadmap, or the reason there is none."""
    indptr, indices, edge_of = p.indptr, p.indices, p.edge_of
    edge_time, edge_tail, h = p.edge_time.tolist(), p.edge_tail.tolist(), p.heuristic.tolist()
    if p.intervals is None:
        ptr, lo_all, hi_all = p.iv_ptr, p.iv_lo, p.iv_hi

        def intervals_of(nodes):
            return [(lo_all[ptr[v]:ptr[v + 1]].tolist(), hi_all[ptr[v]:ptr[v + 1]].tolist()) for v in nodes]
    else:
        intervals_of = p.intervals
    # states are (node, safe interval), numbered as the nodes' intervals become known
    iv_lo: list[float] = []
    iv_hi: list[float] = []
    node_of: list[int] = []
    first_state: dict[int, int] = {}  # node -> its first state; its states are consecutive
    n_states: dict[int, int] = {}

    if p.intervals is not None:
        # Nodes are fetched in order of the static bound on any path through them (time from the start
        # plus the heuristic to the goal): the search expands states by f = g + h with g at least that
        # time from the start, so each batch holds the nodes it will reach until f passes the bound.
        # A small graph is fetched whole in the first batch.
        if len(indptr) - 1 <= ALL_AT_ONCE:
            tube = np.where(np.isfinite(p.heuristic), 0.0, INF)
        else:
            tube = _graph_times(indptr, indices, p.edge_time[edge_of], p.start, to_node=False) + p.heuristic
        ranked = np.argsort(tube, kind="stable")
        ranked = ranked[np.isfinite(tube[ranked])].tolist()
        tube = tube.tolist()
    bound, next_ranked = -INF, 0  # nodes fetched so far: the ranked ones with tube <= bound

    def learn(nodes):
        """Fetch the safe intervals of the nodes not known yet, in one batch."""
        nonlocal bound, next_ranked
        new = [v for v in dict.fromkeys(nodes) if v not in first_state]
        if new and p.intervals is not None:
            grown = bound + max(1.0, 0.25 * abs(bound)) if bound > -INF else -INF
            bound = max(max(tube[v] for v in new), grown)
            while next_ranked < len(ranked) and tube[ranked[next_ranked]] <= bound:
                if ranked[next_ranked] not in first_state:
                    new.append(ranked[next_ranked])
                next_ranked += 1
            new = list(dict.fromkeys(new))
        if new:
            for v, (lo, hi) in zip(new, intervals_of(new)):
                first_state[v] = len(iv_lo)
                n_states[v] = len(lo)
                iv_lo.extend(lo)
                iv_hi.extend(hi)
                node_of.extend([v] * len(lo))

    t0 = p.start_time
    learn([p.start, p.goal])
    s_iv = None
    for k in range(first_state[p.start], first_state[p.start] + n_states[p.start]):
        if iv_lo[k] <= t0 <= iv_hi[k]:
            s_iv = k
            break
    if s_iv is None:
        return SearchResult(False, None, reason=f"the start is not free of moving bodies at t={t0:g}")
    if iv_hi[s_iv] < p.release:
        return SearchResult(
            False, None, reason=f"the start is reached by a moving body at t={iv_hi[s_iv]:.2f}, before the release"
        )
    goal_last = first_state[p.goal] + n_states[p.goal] - 1
    if n_states[p.goal] == 0 or iv_hi[goal_last] != INF:
        return SearchResult(False, None, reason="the goal is not free for good before the horizon")

    g = {s_iv: t0}
    parent: dict[int, tuple[int, float]] = {s_iv: (-1, t0)}
    closed = set()
    depart_floor = max(p.release, t0)
    # heap entries: (f, crossings, -g, state, node); f is rounded so that paths of equal time (up to
    # rounding) are told apart by how many nodes they pass that robots planned later need, then the
    # deepest first (on a lattice, where many paths tie, that expands far fewer states)
    cross = p.crossings.tolist() if p.crossings is not None else None
    pen = {s_iv: 0}
    heap = [(round(t0 + h[p.start], TIE_DIGITS), 0, -t0, s_iv, p.start)]
    expansions = generated = 0
    horizon = p.horizon
    pruned = False

    asked = set()  # (state, arrival) whose edges were asked for ahead of time

    def ahead():
        """Requests for the states near the top of the open list not asked for yet."""
        ask_e, ask_f, ask_lo, ask_hi = [], [], [], []
        for _, _, ngw, sw, w in heap[:PREFETCH]:
            gw = -ngw
            if sw in closed or gw != g[sw] or sw == goal_last or (sw, gw) in asked:
                continue
            asked.add((sw, gw))
            w_leave, w_moves, _, w_near, w_fwd, _ = moves_of(w, gw, sw)
            ask_e += [e for _, e in w_moves]
            ask_f += w_fwd
            ask_lo += [w_leave] * len(w_moves)
            ask_hi += w_near
        return ask_e, ask_f, ask_lo, ask_hi

    out_of: dict[int, list] = {}  # node -> [(neighbour, edge, travel time, forward)]

    def adjacency(u):
        adj = out_of.get(u)
        if adj is None:
            adj = out_of[u] = [(int(indices[k]), int(edge_of[k]), edge_time[int(edge_of[k])],
                                edge_tail[int(edge_of[k])] == u) for k in range(indptr[u], indptr[u + 1])]
        return adj

    def moves_of(u, gu, si):
        """Departure floor, moves within the horizon, and the windows asked for, out of state si."""
        leave = max(gu, depart_floor) if u == p.start else gu
        hi_u = iv_hi[si]
        adj = adjacency(u)
        moves, full_hi, near_hi, forwards, cut = [], [], [], [], False
        for v, e, tau, fwd in adj:
            if leave + tau > horizon:
                cut = True
                continue
            moves.append((v, e))
            fh = min(hi_u, horizon - tau)
            full_hi.append(fh)
            near_hi.append(min(fh, leave + LOOK_AHEAD))
            forwards.append(fwd)
        return leave, moves, full_hi, near_hi, forwards, cut

    def reachable(v, tau, leave, hi_u):
        """Safe intervals of v that a departure in [leave, hi_u] can arrive in: (state, first, last departure)."""
        for sj in range(first_state[v], first_state[v] + n_states[v]):
            lo_v, hi_v = iv_lo[sj], iv_hi[sj]
            if hi_v < leave + tau:
                continue
            if lo_v > hi_u + tau:
                break
            yield sj, max(leave, lo_v - tau), min(hi_u, hi_v - tau)

    while heap:
        f, c, gu, si, u = heapq.heappop(heap)
        gu = -gu
        if si in closed or gu != g[si] or c != pen[si]:
            continue  # superseded by a better entry
        closed.add(si)
        expansions += 1
        if si == goal_last:
            return SearchResult(True, gu, _steps(parent, si, g, node_of), None, expansions, generated)
        if expansions > max_expansions:
            return SearchResult(False, None, reason=f"search stopped after {max_expansions} expansions",
                                expansions=expansions, generated=generated)
        hi_u = iv_hi[si]
        leave, moves, full_hi, near_hi, forwards, cut = moves_of(u, gu, si)
        pruned = pruned or cut
        if not moves:
            continue
        learn([v for v, _ in moves])
        # Ask for the forbidden departures a short way ahead first; look further only when the
        # earliest free departure lies beyond what is known exactly. When something must be
        # computed, the edges of the states next in line come along in the same batch.
        forbidden = p.unsafe_departures([e for _, e in moves], forwards, [leave] * len(moves), near_hi, ahead)
        # successor intervals of each move, with the earliest free departure into each
        found = []
        again = []  # moves whose earliest free departure lies beyond the window known exactly
        for idx, ((v, e), (ulo, uhi)) in enumerate(zip(moves, forbidden)):
            for sj, first, last in reachable(v, edge_time[e], leave, hi_u):
                t = _free_from(first, last, ulo, uhi)
                if near_hi[idx] < t <= last and near_hi[idx] < full_hi[idx]:
                    again.append(idx)
                    break
                found.append((idx, sj, t, last))
        if again:
            fetched = p.unsafe_departures([moves[i][1] for i in again], [forwards[i] for i in again],
                                          [leave] * len(again), [full_hi[i] for i in again], ahead)
            redo = set(again)
            found = [f for f in found if f[0] not in redo]
            for idx, (ulo, uhi) in zip(again, fetched):
                v, e = moves[idx]
                for sj, first, last in reachable(v, edge_time[e], leave, hi_u):
                    found.append((idx, sj, _free_from(first, last, ulo, uhi), last))
        for idx, sj, t, last in found:
            if t > last:
                continue
            v, e = moves[idx]
            arrive = max(t + edge_time[e], iv_lo[sj])  # no rounding below the interval's start
            if arrive > horizon:
                pruned = True
                continue
            if sj in closed or h[v] == INF:
                continue
            old = g.get(sj, INF)
            c = pen[si] + (cross[v] if cross is not None else 0)
            if arrive < old - TIE or (arrive <= old + TIE and c < pen[sj]):
                g[sj] = arrive
                pen[sj] = c
                parent[sj] = (si, t)
                generated += 1
                heapq.heappush(heap, (round(arrive + h[v], TIE_DIGITS), c, -arrive, sj, v))
    return SearchResult(False, None, reason="no collision-free path on the roadmap before the horizon",
                        expansions=expansions, generated=generated, pruned=pruned)


def _free_from(first: float, last: float, ulo, uhi) -> float:
    """Earliest departure >= first outside the forbidden intervals (> last when none by last)."""
    t = first
    # each jump lands on an end point, which is allowed
    while t <= last:
        nt = earliest_departure(t, ulo, uhi)
        if nt == t:
            break
        t = nt
    return t


def _steps(parent, si, g, node_of):
    chain = []
    cur = si
    while cur != -1:
        prev, dep = parent[cur]
        chain.append((cur, dep))
        cur = prev
    chain.reverse()
    steps = []
    for k, (state, _dep) in enumerate(chain):
        arrive = g[state]
        depart = chain[k + 1][1] if k + 1 < len(chain) else None
        steps.append((node_of[state], arrive, depart))
    return steps
