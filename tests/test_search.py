"""SIPP against brute force on small random graphs with random safe intervals and edge constraints."""

import heapq
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmplan_cli.safety import merge_intervals
from swarmplan_cli.search import SearchProblem, per_traversal, sipp

INF = math.inf


def random_problem(seed: int, n: int = 7, horizon: float = 30.0):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, 6, (n, 2))
    pairs = {(k, k + 1) for k in range(n - 1)}  # a chain keeps it connected
    for _ in range(n):
        a, b = sorted(rng.choice(n, 2, replace=False).tolist())
        pairs.add((a, b))
    edges = np.array(sorted(pairs))
    times = np.hypot(*(pos[edges[:, 0]] - pos[edges[:, 1]]).T) / rng.uniform(0.8, 1.5)
    # unsafe node times: a few closed intervals, never for ever
    g, lo, hi = [], [], []
    for v in range(n):
        for _ in range(rng.integers(0, 4)):
            a = rng.uniform(0, horizon)
            g.append(v); lo.append(a); hi.append(a + rng.uniform(0.2, 4.0))
    uptr, ulo, uhi = merge_intervals(np.array(g, dtype=int), np.array(lo), np.array(hi), n)
    ivs = []
    for v in range(n):
        cuts = list(zip(ulo[uptr[v]:uptr[v + 1]], uhi[uptr[v]:uptr[v + 1]]))
        safe, t = [], 0.0
        for a, b in cuts:
            if a > t:
                safe.append((t, a))
            t = max(t, b)
        safe.append((t, INF))
        if cuts and cuts[0][0] <= 0.0:
            safe = [s for s in safe if s[0] > 0.0 or s[1] < 0]
        ivs.append(safe)
    ptr = np.cumsum([0] + [len(s) for s in ivs])
    ilo = np.array([a for s in ivs for a, _ in s])
    ihi = np.array([b for s in ivs for _, b in s])
    unsafe = {}
    for e in range(len(edges)):
        for fwd in (True, False):
            k = rng.integers(0, 3)
            a = np.sort(rng.uniform(0, horizon, k))
            b = a + rng.uniform(0.1, 3.0, k)
            _, mlo, mhi = merge_intervals(np.zeros(k, dtype=int), a, b, 1)
            unsafe[(e, fwd)] = (mlo, mhi)
    src = np.concatenate([edges[:, 0], edges[:, 1]])
    dst = np.concatenate([edges[:, 1], edges[:, 0]])
    eid = np.concatenate([np.arange(len(edges))] * 2)
    order = np.lexsort((dst, src))
    indptr = np.searchsorted(src[order], np.arange(n + 1))
    goal = n - 1
    heur = np.hypot(*(pos - pos[goal]).T) / 1.5 * 0.999
    # heuristic must be consistent with the edge times: use the graph lower bound instead
    heur = np.minimum(heur, dijkstra_static(n, edges, times, goal))
    release = float(rng.choice([0.0, 0.0, rng.uniform(0, 5)]))
    return SearchProblem(indptr, dst[order], eid[order], times, edges[:, 0], ptr, ilo, ihi,
                         per_traversal(lambda es, fs, a, b: [unsafe[(e, f)] for e, f in zip(es, fs)]), heur, 0, goal,
                         release=release, horizon=horizon), (edges, times, ivs, unsafe)


def dijkstra_static(n, edges, times, goal):
    dist = np.full(n, INF)
    dist[goal] = 0.0
    heap = [(0.0, goal)]
    adj = [[] for _ in range(n)]
    for (a, b), t in zip(edges.tolist(), times.tolist()):
        adj[a].append((b, t)); adj[b].append((a, t))
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        for v, t in adj[u]:
            if d + t < dist[v]:
                dist[v] = d + t
                heapq.heappush(heap, (d + t, v))
    return dist


def interval_at(ivs, v, t, eps=1e-9):
    for k, (a, b) in enumerate(ivs[v]):
        if a - eps <= t <= b + eps:
            return k
    return None


def departure_ok(unsafe, t):
    lo, hi = unsafe
    return not any(a <= t < b for a, b in zip(lo, hi))


def brute_force(problem, data):
    """Dijkstra over (node, exact time): every candidate departure, no interval states."""
    edges, times, ivs, unsafe = data
    n = len(ivs)
    adj = [[] for _ in range(n)]
    for e, (a, b) in enumerate(edges.tolist()):
        adj[a].append((b, e, True)); adj[b].append((a, e, False))
    k0 = interval_at(ivs, problem.start, 0.0)
    if k0 is None or ivs[problem.start][k0][1] < problem.release:
        return None
    heap = [(0.0, problem.start)]
    seen = set()
    while heap:
        t, u = heapq.heappop(heap)
        k = interval_at(ivs, u, t)
        # popped in time order: a robot here earlier in the same safe interval could have waited
        if (u, k) in seen:
            continue
        seen.add((u, k))
        if u == problem.goal and ivs[u][k][1] == INF:
            return t
        hi_u = ivs[u][k][1]
        floor = max(t, problem.release) if u == problem.start else t
        for v, e, fwd in adj[u]:
            tau = times[e]
            cands = {floor} | {b for b in unsafe[(e, fwd)][1] if floor <= b <= hi_u}
            cands |= {a - tau for a, _ in ivs[v] if floor <= a - tau <= hi_u}
            for d in cands:
                arr = d + tau
                if arr > problem.horizon or not departure_ok(unsafe[(e, fwd)], d):
                    continue
                if interval_at(ivs, v, arr) is not None:
                    heapq.heappush(heap, (arr, v))
    return None


def grid_brute_force(problem, data, dt=0.05):
    """A time-expanded graph on a grid of dt: wait one step, or move and wait up to the next grid time."""
    edges, times, ivs, unsafe = data
    n = len(ivs)
    adj = [[] for _ in range(n)]
    for e, (a, b) in enumerate(edges.tolist()):
        adj[a].append((b, e, True)); adj[b].append((a, e, False))
    if interval_at(ivs, problem.start, 0.0) is None:
        return None
    steps = int(problem.horizon / dt)
    seen = np.zeros((n, steps + 2), dtype=bool)
    heap = [(0, problem.start, 0.0)]
    best = None
    while heap:
        k, u, exact = heapq.heappop(heap)
        if seen[u, k]:
            continue
        seen[u, k] = True
        t = k * dt
        iv = interval_at(ivs, u, t)
        if iv is None:
            continue
        hi_u = ivs[u][iv][1]
        if u == problem.goal and hi_u == INF:
            best = exact if best is None else min(best, exact)
            continue
        if (k + 1) * dt <= hi_u and k + 1 <= steps:
            heapq.heappush(heap, (k + 1, u, (k + 1) * dt))
        if u == problem.start and t < problem.release:
            continue
        for v, e, fwd in adj[u]:
            arr = t + times[e]
            j = interval_at(ivs, v, arr)
            if arr > problem.horizon or j is None or not departure_ok(unsafe[(e, fwd)], t):
                continue
            kk = int(math.ceil(arr / dt - 1e-9))
            if kk * dt <= ivs[v][j][1] and kk <= steps + 1:
                heapq.heappush(heap, (kk, v, arr))
    return best


def check_path(problem, data, result):
    """The returned path obeys every constraint it was given."""
    edges, times, ivs, unsafe = data
    steps = result.steps
    assert steps[0][0] == problem.start and steps[-1][0] == problem.goal
    for (u, arr, dep), (v, arr_v, _) in zip(steps[:-1], steps[1:]):
        k = interval_at(ivs, u, arr)
        assert k is not None and dep <= ivs[u][k][1] + 1e-12 and dep >= arr - 1e-12
        e = next(e for e, (a, b) in enumerate(edges.tolist()) if {a, b} == {u, v})
        assert departure_ok(unsafe[(e, edges[e][0] == u)], dep)
        assert arr_v == pytest.approx(dep + times[e])
        assert interval_at(ivs, v, arr_v) is not None
    assert steps[0][2] is None or steps[0][2] >= problem.release - 1e-12


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10**6))
def test_sipp_equals_brute_force(seed):
    problem, data = random_problem(seed)
    result = sipp(problem)
    best = brute_force(problem, data)
    if best is None:
        assert not result.solved
        return
    assert result.solved
    assert result.arrival == pytest.approx(best, abs=1e-9)
    check_path(problem, data, result)
    grid = grid_brute_force(problem, data)
    if grid is not None:
        assert result.arrival <= grid + 1e-9  # never later than the time-expanded graph


def test_unsolvable_ends_with_reason():
    problem, data = random_problem(5)
    problem.horizon = 0.01
    result = sipp(problem)
    assert not result.solved and "horizon" in result.reason


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10**6))
def test_lazy_intervals_in_batches_give_the_same_plan(seed):
    """Node intervals asked for lazily, batch by batch along the static bound, change nothing."""
    import dataclasses

    import swarmplan_cli.search.driver as search

    problem, data = random_problem(seed, n=12)
    eager = sipp(problem)
    asked = []

    def intervals(nodes):
        asked.append(list(nodes))
        runs = [slice(problem.iv_ptr[v], problem.iv_ptr[v + 1]) for v in nodes]
        return (np.array([r.stop - r.start for r in runs], dtype=np.int64),
                np.concatenate([problem.iv_lo[r] for r in runs]), np.concatenate([problem.iv_hi[r] for r in runs]))

    lazy_problem = dataclasses.replace(problem, iv_ptr=None, iv_lo=None, iv_hi=None, intervals=intervals)
    old = search.ALL_AT_ONCE
    search.ALL_AT_ONCE = 0  # force batches even on a small graph
    try:
        lazy = sipp(lazy_problem)
    finally:
        search.ALL_AT_ONCE = old
    assert (lazy.solved, lazy.arrival, lazy.steps) == (eager.solved, eager.arrival, eager.steps)
    flat = [v for batch in asked for v in batch]
    assert len(flat) == len(set(flat))  # no node is asked for twice


@pytest.mark.parametrize("blocked", [1, 2])
def test_equal_time_paths_avoid_later_robots_goals(blocked):
    """A diamond with two equally fast ways: the one not touching a later robot's goal is taken, no slower."""
    edges = np.array([[0, 1], [0, 2], [1, 3], [2, 3]])
    times = np.array([1.0, 1.0, 1.0, 1.0])
    src = np.concatenate([edges[:, 0], edges[:, 1]])
    dst = np.concatenate([edges[:, 1], edges[:, 0]])
    eid = np.concatenate([np.arange(4)] * 2)
    order = np.lexsort((dst, src))
    indptr = np.searchsorted(src[order], np.arange(5))
    ptr, lo, hi = np.arange(5), np.zeros(4), np.full(4, INF)
    heur = np.array([2.0, 1.0, 1.0, 0.0])
    crossings = np.zeros(4, dtype=int)
    crossings[blocked] = 1
    problem = SearchProblem(indptr, dst[order], eid[order], times, edges[:, 0], ptr, lo, hi,
                            per_traversal(lambda es, fs, a, b: [(np.zeros(0), np.zeros(0))] * len(es)),
                            heur, 0, 3, crossings=crossings)
    result = sipp(problem)
    assert result.arrival == pytest.approx(2.0)
    assert [s[0] for s in result.steps] == [0, 3 - blocked, 3]


def test_graph_times_same_on_sorted_and_unsorted_csr():
    """The CSR arrays used as the matrix directly (rows ascending, no parallel entries) or rebuilt."""
    from swarmplan_cli.search.driver import _graph_times

    rng = np.random.default_rng(5)
    for _ in range(50):
        n, m = int(rng.integers(2, 25)), int(rng.integers(1, 60))
        src, dst, w = rng.integers(0, n, m), rng.integers(0, n, m), rng.uniform(0.1, 3.0, m)
        order = np.lexsort((dst, src))
        src, dst, w = src[order], dst[order], w[order]
        indptr = np.searchsorted(src, np.arange(n + 1))
        first = np.ones(m, dtype=bool)
        first[1:] = (src[1:] != src[:-1]) | (dst[1:] != dst[:-1])
        # the same graph with each parallel pair's slower entry dropped, which the direct path needs
        keep = first.copy()
        for k in np.flatnonzero(~first):
            j = k - 1
            while not keep[j]:
                j -= 1
            if w[k] < w[j]:
                keep[j], keep[k] = False, True
        s2, d2, w2 = src[keep], dst[keep], w[keep]
        indptr2 = np.searchsorted(s2, np.arange(n + 1))
        for to_node in (True, False):
            assert np.allclose(_graph_times(indptr, dst, w, 0, to_node), _graph_times(indptr2, d2, w2, 0, to_node))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10**6))
def test_windows_of_the_answers_change_nothing(seed):
    """Answers exact only over the window asked for, or for all times and saying so: the same arrival.

    The compiled loop keeps what it learns per traversal with the window it is exact over, asks
    again when an expansion needs more, and grows its open list and stores as it goes (a graph of
    60 nodes needs more than their first sizes).
    """
    import dataclasses

    problem, (edges, times, ivs, unsafe) = random_problem(seed, n=60, horizon=60.0)
    asked = []

    def windowed(es, fs, t_los, t_his):
        out = []
        for e, f, a, b in zip(es, fs, t_los, t_his):
            asked.append((e, f, a, b))
            lo, hi = unsafe[(e, f)]
            # what an exact-within-the-window answer may leave out: intervals wholly outside it
            keep = (hi >= a) & (lo <= b)
            out.append((lo[keep], hi[keep]))
        return out

    def whole(es, fs, t_los, t_his):
        return [(*unsafe[(e, f)], -INF, INF) for e, f in zip(es, fs)]

    def odd(es, fs, t_los, t_his):  # windows that do not hold the asked one count for the asked one only
        return [(*unsafe[(e, f)], float("nan"), INF) if k % 2 else (*unsafe[(e, f)], a + 0.5, b)
                for k, (e, f, a, b) in enumerate(zip(es, fs, t_los, t_his))]

    base = sipp(problem)
    narrow = sipp(dataclasses.replace(problem, unsafe_departures=per_traversal(windowed)))
    wide = sipp(dataclasses.replace(problem, unsafe_departures=per_traversal(whole)))
    doubtful = sipp(dataclasses.replace(problem, unsafe_departures=per_traversal(odd)))
    assert narrow.solved == wide.solved == doubtful.solved == base.solved
    if base.solved:
        assert narrow.arrival == pytest.approx(base.arrival, abs=1e-9)
        assert wide.arrival == pytest.approx(base.arrival, abs=1e-9)
        assert doubtful.arrival == pytest.approx(base.arrival, abs=1e-9)
        check_path(problem, (edges, times, ivs, unsafe), narrow)
    assert all(a <= b for _, _, a, b in asked)


def test_graph_times_match_scipy_dijkstra_both_ways():
    """The compiled Dijkstra gives scipy's distances, from and to a node, parallel entries and zero weights included."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    from swarmplan_cli.search.driver import _graph_times

    rng = np.random.default_rng(5)
    for _ in range(300):
        n, m = int(rng.integers(1, 40)), int(rng.integers(0, 120))
        src, dst = rng.integers(0, n, m), rng.integers(0, n, m)
        w = np.round(rng.uniform(0, 3, m), int(rng.integers(0, 3)))
        order = np.lexsort((dst, src))
        src, dst, w = src[order], dst[order], w[order]
        indptr = np.searchsorted(src, np.arange(n + 1))
        node, to_node = int(rng.integers(0, n)), bool(rng.random() < 0.5)
        key = src * n + dst
        first = np.lexsort((w, key))
        key, ww = key[first], w[first]
        keep = np.ones(len(key), dtype=bool)
        keep[1:] = key[1:] != key[:-1]
        graph = csr_matrix((ww[keep], (key[keep] // n, key[keep] % n)), shape=(n, n))
        want = dijkstra(graph.T.tocsr() if to_node else graph, directed=True, indices=node)
        assert np.array_equal(_graph_times(indptr, dst, w, node, to_node), want)


@pytest.mark.parametrize("seed", range(6))
def test_bounded_shortest_times_are_exact_within_their_bound(seed):
    """``lower_bounds(within=)`` and ``until=`` settle every node within the bound exactly as the full search
    does; every other node is left above the bound (inf or a tentative time)."""
    from swarmplan_cli.search import lower_bounds

    rng = np.random.default_rng(seed)
    n = 60
    pairs = {(k, k + 1) for k in range(n - 1)} | {tuple(sorted(rng.choice(n, 2, replace=False).tolist())) for _ in range(80)}
    e = np.array(sorted(pairs))
    src, dst = np.concatenate([e[:, 0], e[:, 1]]), np.concatenate([e[:, 1], e[:, 0]])
    w = np.tile(rng.uniform(0.1, 2.0, len(e)), 2)
    order = np.lexsort((dst, src))
    indptr = np.searchsorted(src[order], np.arange(n + 1))
    indices, weights = dst[order], w[order]
    full = lower_bounds(indptr, indices, weights, 0, reversed_graph=True)
    for bound in (0.0, float(np.median(full)), float(full.max()) + 1.0):
        part = lower_bounds(indptr, indices, weights, 0, reversed_graph=True, within=bound)
        inside = full <= bound
        assert np.array_equal(part[inside], full[inside])
        assert np.all(part[~inside] > bound)
    target = int(rng.integers(1, n))
    part = lower_bounds(indptr, indices, weights, 0, reversed_graph=True, until=(target, 0.1, 1.0))
    t = full[target]
    inside = full <= t + min(0.1 * t, 1.0) + 1e-9 * max(1.0, t)
    assert np.array_equal(part[inside], full[inside])


def test_moves_only_into_closed_states_are_not_asked_for():
    """A move that can only reach states already expanded changes nothing: its forbidden departures are not asked.

    Chain 0 - 1 - 2, the goal 2 free only from t = 10: waiting at 1, the search never asks for the move
    back to the start, whose only state is closed, nor for the moves out of the goal.
    """
    edges = np.array([[0, 1], [1, 2]])
    times = np.array([1.0, 1.0])
    indptr = np.array([0, 1, 3, 4])
    indices = np.array([1, 0, 2, 1])
    edge_of = np.array([0, 0, 1, 1])
    ptr, ilo, ihi = np.array([0, 1, 2, 3]), np.array([0.0, 0.0, 10.0]), np.array([INF, INF, INF])
    asked = []

    def answer(es, fs, t_los, t_his):
        asked.extend(zip(es, fs))
        return [(np.zeros(0), np.zeros(0))] * len(es)

    p = SearchProblem(indptr, indices, edge_of, times, edges[:, 0], ptr, ilo, ihi, per_traversal(answer),
                      np.array([2.0, 1.0, 0.0]), 0, 2, horizon=30.0)
    result = sipp(p)
    assert result.solved and result.arrival == pytest.approx(10.0)
    assert set(asked) == {(0, True), (1, True)}  # 0 -> 1 and 1 -> 2 only


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10**6))
def test_skipped_moves_keep_the_optimum_with_long_waits(seed):
    """Long node blockings (long waits, most neighbours closed by the time a state is expanded) with the
    moves into closed states not asked for: still brute force's arrival, and a valid path."""
    import dataclasses

    problem, data = random_problem(seed, n=9, horizon=40.0)
    ivs = data[2]
    rng = np.random.default_rng(seed + 1)
    goal = problem.goal
    wait_until = float(rng.uniform(5.0, 20.0))  # the goal is free from then on only
    ivs = list(ivs)
    ivs[goal] = [(max(wait_until, ivs[goal][-1][0]), INF)]
    ptr = np.cumsum([0] + [len(s) for s in ivs])
    problem = dataclasses.replace(problem, iv_ptr=ptr, iv_lo=np.array([a for s in ivs for a, _ in s]),
                                  iv_hi=np.array([b for s in ivs for _, b in s]))
    data = (data[0], data[1], ivs, data[3])
    expected = brute_force(problem, data)
    result = sipp(problem)
    assert result.solved == (expected is not None)
    if result.solved:
        assert result.arrival == pytest.approx(expected, abs=1e-6)
        check_path(problem, data, result)
