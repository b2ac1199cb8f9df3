"""The SIPP expansion loop, compiled with numba.

:func:`driver.sipp` owns the problem: it learns node intervals and edge
checks from the caller's functions and keeps them in flat arrays, and this
loop runs over those arrays only. When an expansion needs something not in
them yet, the loop stops *before changing anything* and says what it needs
(:data:`NEED_NODES`, :data:`NEED_EDGES`, :data:`NEED_ROOM`); the driver
fetches it and calls the loop again, which takes up the same expansion.

Arrays the loop reads and writes, all indexed as :func:`driver.sipp` lays
them out:

* per node: ``first_state`` (-1 while unknown), ``n_states``;
* per state: ``iv_lo``, ``iv_hi``, ``node_of``, ``g``, ``pen``, ``par``,
  ``par_dep``, ``closed``, ``asked`` (the arrival at which its edges were
  last asked for ahead of time);
* the open list, a binary heap of ``(f, pen, -g, state)`` in
  ``heap_f, heap_c, heap_ng, heap_s``, where ``pen`` is a state's tie-break
  cost: the crossings of later robots' goals (per node, ``cross``), then its
  turning (per edge, ``edge_pen``), one int64 ordered lexicographically
  (the driver scales ``cross`` above any turning);
* per traversal key ``2 * edge + forward``: the window ``[w_lo, w_hi]`` of
  departures its forbidden set ``pool_lo/pool_hi[e_start : e_start + e_len]``
  is exact over (empty window while unknown); or, where ``x_map[key] >= 0``,
  the run ``x_map[key]`` of the caller's store ``x_start, x_count, x_lo,
  x_hi``, exact for all times (:data:`CLEAR`: nothing, for all times);
* requests out: ``req_nodes``, and ``req_e, req_f, req_lo, req_hi`` (the
  traversals needed now first, then those of the states next in line);
* ``ints``, ``floats``: counters and settings, see the ``I_`` and ``F_`` indices.
"""

from __future__ import annotations

import numpy as np
from numba import njit

SOLVED, EXHAUSTED, TOO_MANY, NEED_NODES, NEED_EDGES, NEED_ROOM = range(6)
ASK, CLEAR = -1, -2  # x_map: not known (ask), and no moving body comes near (nothing forbidden, ever)

# ints
I_EXPANSIONS, I_GENERATED, I_PRUNED, I_PENDING, I_HEAP_N, I_GOAL_LAST, I_START, I_MAX_EXP = range(8)
I_N_NODES, I_N_REQ, I_CROSS, I_PREFETCH, I_ROOM, I_REQ_CAP, I_TURN = range(8, 15)
N_INTS = 15
# floats
F_DEPART_FLOOR, F_HORIZON, F_LOOK_AHEAD, F_TIE = range(4)
F_TIE_SCALE = 4  # 10 ** TIE_DIGITS: f is rounded to that many decimals so that near-equal times meet
N_FLOATS = 5


@njit
def _less(f1, c1, n1, s1, f2, c2, n2, s2, node_of):
    # the last ties go by node, then by interval (a node's states are consecutive, in time order): never by
    # the order in which the nodes' intervals were fetched
    if f1 != f2:
        return f1 < f2
    if c1 != c2:
        return c1 < c2
    if n1 != n2:
        return n1 < n2
    if node_of[s1] != node_of[s2]:
        return node_of[s1] < node_of[s2]
    return s1 < s2


@njit
def _push(hf, hc, hn, hs, size, f, c, ng, s, node_of):
    k = size
    while k > 0:
        up = (k - 1) // 2
        if not _less(f, c, ng, s, hf[up], hc[up], hn[up], hs[up], node_of):
            break
        hf[k], hc[k], hn[k], hs[k] = hf[up], hc[up], hn[up], hs[up]
        k = up
    hf[k], hc[k], hn[k], hs[k] = f, c, ng, s


@njit
def _pop_into(hf, hc, hn, hs, size, node_of):
    """Remove the top of a heap of ``size`` entries (the caller read it first)."""
    last = size - 1
    f, c, ng, s = hf[last], hc[last], hn[last], hs[last]
    k = 0
    while True:
        child = 2 * k + 1
        if child >= last:
            break
        if child + 1 < last and _less(hf[child + 1], hc[child + 1], hn[child + 1], hs[child + 1],
                                      hf[child], hc[child], hn[child], hs[child], node_of):
            child += 1
        if not _less(hf[child], hc[child], hn[child], hs[child], f, c, ng, s, node_of):
            break
        hf[k], hc[k], hn[k], hs[k] = hf[child], hc[child], hn[child], hs[child]
        k = child
    if last > 0:
        hf[k], hc[k], hn[k], hs[k] = f, c, ng, s


@njit
def _free_from(first, last, lo, hi):
    """Earliest departure >= first outside the closed, sorted intervals ``[lo, hi]`` (> last when none by last)."""
    t = first
    while t <= last:
        k = np.searchsorted(lo, t, side="right") - 1
        if k >= 0 and t < hi[k]:
            t = hi[k]  # each jump lands on an end point, which is allowed
        else:
            break
    return t


@njit
def _into(sj, leave, tau, hi_u, iv_lo, iv_hi, lo_e, hi_e):
    """A move of time ``tau`` out of ``[leave, hi_u]`` into safe interval ``sj``: ``(status, first free departure, last)``.

    Status -1: the interval ends before any arrival (skip it); 1: it, and every
    later one, starts after the last arrival (stop); 0: the departure is the
    earliest outside the forbidden ``[lo_e, hi_e]`` (after ``last`` when there is none).
    """
    if iv_hi[sj] < leave + tau:
        return -1, 0.0, 0.0
    if iv_lo[sj] > hi_u + tau:
        return 1, 0.0, 0.0
    last = min(hi_u, iv_hi[sj] - tau)
    return 0, _free_from(max(leave, iv_lo[sj] - tau), last, lo_e, hi_e), last


@njit
def _move(u, k, indices, edge_of, edge_time, edge_tail, h, leave, horizon):
    """CSR entry ``k`` of node ``u``: ``(within the horizon, edge, travel time, neighbour, forward)``.

    ``edge_time`` is ``(m, 2)``: each edge's travel time forward, then backward. A move is not within the
    horizon when it arrives after it, or when the heuristic ``h`` (a lower bound) says the goal is then
    reached after it: A* pops the goal before any such state, so cutting them changes no plan.
    """
    e = edge_of[k]
    fwd = 1 if edge_tail[e] == u else 0
    tau = edge_time[e, 1 - fwd]
    v = indices[k]
    arrive = leave + tau
    hv = h[v]
    ok = arrive <= horizon and (hv == np.inf or arrive + hv <= horizon + 1e-9 * (1.0 + horizon))
    return ok, e, tau, v, fwd


@njit
def _leave(u, gu, start, depart_floor):
    return max(gu, depart_floor) if u == start else gu


@njit
def _known(key, w_hi, e_start, e_len, pool_lo, pool_hi, x_map, x_start, x_count, x_lo, x_hi):
    """``(to, lo, hi)``: the forbidden departures of a traversal, exact from the departure asked for up to ``to``."""
    xk = x_map[key]
    if xk >= 0:
        a = x_start[xk]
        return np.inf, x_lo[a:a + x_count[xk]], x_hi[a:a + x_count[xk]]
    if xk == CLEAR:
        return np.inf, x_lo[:0], x_hi[:0]
    a = e_start[key]
    return w_hi[key], pool_lo[a:a + e_len[key]], pool_hi[a:a + e_len[key]]


@njit
def _open_into(v, leave, tau, hi_u, h, first_state, n_states, iv_lo, iv_hi, closed):
    """Whether a move of time ``tau`` out of ``[leave, hi_u]`` may reach a state of node ``v`` not closed yet.

    A closed state keeps its arrival (SIPP never reopens one), and a node the
    goal cannot be reached from is never entered: a move that can reach
    neither changes nothing, so its forbidden departures need not be known.
    True when ``v``'s intervals are not known yet (they may).
    """
    if first_state[v] < 0:
        return True
    if h[v] == np.inf:
        return False
    for sj in range(first_state[v], first_state[v] + n_states[v]):
        if iv_hi[sj] < leave + tau:
            continue
        if iv_lo[sj] > hi_u + tau:
            break
        if not closed[sj]:
            return True
    return False


@njit
def _ask(u, leave, hi_u, indptr, indices, edge_of, edge_time, edge_tail, h, horizon, look_ahead,
         w_lo, w_hi, x_map, req_e, req_f, req_lo, req_hi, n, first_state, n_states, iv_lo, iv_hi, closed):
    """Append the near windows of u's moves not known yet (and into a state still open); the new request count."""
    for k in range(indptr[u], indptr[u + 1]):
        ok, e, tau, v, fwd = _move(u, k, indices, edge_of, edge_time, edge_tail, h, leave, horizon)
        if not ok:
            continue
        near = min(min(hi_u, horizon - tau), leave + look_ahead)
        key = 2 * e + fwd
        if x_map[key] != ASK or (w_lo[key] <= leave and near <= w_hi[key]):
            continue
        if not _open_into(v, leave, tau, hi_u, h, first_state, n_states, iv_lo, iv_hi, closed):
            continue
        req_e[n], req_f[n], req_lo[n], req_hi[n] = e, fwd, leave, near
        n += 1
    return n


@njit(cache=True)
def run(indptr, indices, edge_of, edge_time, edge_tail, h, cross, edge_pen,
        first_state, n_states, iv_lo, iv_hi, node_of, g, pen, par, par_dep, closed, asked,
        heap_f, heap_c, heap_ng, heap_s,
        w_lo, w_hi, e_start, e_len, pool_lo, pool_hi, x_map, x_start, x_count, x_lo, x_hi,
        req_nodes, req_e, req_f, req_lo, req_hi, ints, floats):
    """Expand states until the goal, an empty open list, the expansion limit, or a need; returns the status."""
    start, goal_last, max_exp = ints[I_START], ints[I_GOAL_LAST], ints[I_MAX_EXP]
    use_cross = ints[I_CROSS] != 0
    use_turn = ints[I_TURN] != 0
    prefetch = ints[I_PREFETCH]
    depart_floor, horizon, look_ahead, tie, scale = (floats[F_DEPART_FLOOR], floats[F_HORIZON],
                                                      floats[F_LOOK_AHEAD], floats[F_TIE], floats[F_TIE_SCALE])
    heap_cap = len(heap_f)
    while True:
        si = ints[I_PENDING]
        if si < 0:
            size = ints[I_HEAP_N]
            if size == 0:
                return EXHAUSTED
            c, ngu, si = heap_c[0], heap_ng[0], heap_s[0]
            _pop_into(heap_f, heap_c, heap_ng, heap_s, size, node_of)
            ints[I_HEAP_N] = size - 1
            if closed[si] or -ngu != g[si] or c != pen[si]:
                continue  # superseded by a better entry
            closed[si] = True
            ints[I_EXPANSIONS] += 1
            if si == goal_last:
                return SOLVED
            if ints[I_EXPANSIONS] > max_exp:
                return TOO_MANY
            ints[I_PENDING] = si
        u = node_of[si]
        gu = g[si]
        leave = _leave(u, gu, start, depart_floor)
        hi_u = iv_hi[si]

        # 1. every neighbour's intervals known, and room for what this expansion can push
        n_nodes = 0
        room = 0
        moves = 0
        for k in range(indptr[u], indptr[u + 1]):
            ok, _, _, v, _ = _move(u, k, indices, edge_of, edge_time, edge_tail, h, leave, horizon)
            if not ok:
                ints[I_PRUNED] = 1
                continue
            moves += 1
            if first_state[v] < 0:
                req_nodes[n_nodes] = v
                n_nodes += 1
            else:
                room += n_states[v]
        if moves == 0:
            ints[I_PENDING] = -1
            continue
        if n_nodes:
            ints[I_N_NODES] = n_nodes
            return NEED_NODES
        if ints[I_HEAP_N] + room > heap_cap:
            ints[I_ROOM] = ints[I_HEAP_N] + room
            return NEED_ROOM

        # 2. the forbidden departures of every move, exact a short way ahead
        n_main = _ask(u, leave, hi_u, indptr, indices, edge_of, edge_time, edge_tail, h, horizon, look_ahead,
                      w_lo, w_hi, x_map, req_e, req_f, req_lo, req_hi, 0, first_state, n_states, iv_lo, iv_hi,
                      closed)
        # 3. further ahead for the moves whose earliest free departure lies beyond what is known
        if n_main == 0:
            for k in range(indptr[u], indptr[u + 1]):
                ok, e, tau, v, fwd = _move(u, k, indices, edge_of, edge_time, edge_tail, h, leave, horizon)
                if not ok:
                    continue
                full = min(hi_u, horizon - tau)
                known, lo_e, hi_e = _known(2 * e + fwd, w_hi, e_start, e_len, pool_lo, pool_hi,
                                           x_map, x_start, x_count, x_lo, x_hi)
                if known >= full:
                    continue
                if h[v] == np.inf:
                    continue
                for sj in range(first_state[v], first_state[v] + n_states[v]):
                    status, t, last = _into(sj, leave, tau, hi_u, iv_lo, iv_hi, lo_e, hi_e)
                    if status < 0 or closed[sj]:
                        continue
                    if status > 0:
                        break
                    if known < t <= last:
                        req_e[n_main], req_f[n_main], req_lo[n_main], req_hi[n_main] = e, fwd, leave, full
                        n_main += 1
                        break
        if n_main:
            # the states next in line come along, once per arrival
            n = n_main
            for k in range(min(prefetch, ints[I_HEAP_N])):
                if n >= ints[I_REQ_CAP]:
                    break  # enough for one batch (dense graphs: straight moves)
                sw = heap_s[k]
                gw = -heap_ng[k]
                if closed[sw] or gw != g[sw] or sw == goal_last or asked[sw] == gw:
                    continue
                asked[sw] = gw
                w = node_of[sw]
                n = _ask(w, _leave(w, gw, start, depart_floor), iv_hi[sw], indptr, indices, edge_of, edge_time,
                         edge_tail, h, horizon, look_ahead, w_lo, w_hi, x_map, req_e, req_f, req_lo, req_hi, n,
                         first_state, n_states, iv_lo, iv_hi, closed)
            ints[I_N_REQ] = n
            return NEED_EDGES

        # 4. everything is known: successors
        ints[I_PENDING] = -1
        for k in range(indptr[u], indptr[u + 1]):
            ok, e, tau, v, fwd = _move(u, k, indices, edge_of, edge_time, edge_tail, h, leave, horizon)
            if not ok:
                continue
            _, lo_e, hi_e = _known(2 * e + fwd, w_hi, e_start, e_len, pool_lo, pool_hi,
                                   x_map, x_start, x_count, x_lo, x_hi)
            for sj in range(first_state[v], first_state[v] + n_states[v]):
                status, t, last = _into(sj, leave, tau, hi_u, iv_lo, iv_hi, lo_e, hi_e)
                if status < 0 or (status == 0 and t > last):
                    continue
                if status > 0:
                    break
                if closed[sj] or h[v] == np.inf:
                    continue  # nothing to gain (its departures may not be known: see _open_into)
                arrive = max(t + tau, iv_lo[sj])  # no rounding below the interval's start
                if arrive > horizon:
                    ints[I_PRUNED] = 1
                    continue
                c = pen[si] + (cross[v] if use_cross else 0) + (edge_pen[e] if use_turn else 0)
                old = g[sj]
                if arrive < old - tie or (arrive <= old + tie and c < pen[sj]):
                    g[sj] = arrive
                    pen[sj] = c
                    par[sj] = si
                    par_dep[sj] = t
                    ints[I_GENERATED] += 1
                    _push(heap_f, heap_c, heap_ng, heap_s, ints[I_HEAP_N],
                          np.rint((arrive + h[v]) * scale) / scale, c, -arrive, sj, node_of)
                    ints[I_HEAP_N] += 1


@njit(cache=True)
def dijkstra(indptr, indices, weights, source):
    """Static shortest times from ``source`` over a CSR graph (``weights`` per entry, none negative); inf where unreachable.

    Parallel entries are fine (the fastest wins): :func:`dijkstra_within` with no bound.
    """
    return dijkstra_within(indptr, indices, weights, source, -1, 0.0, 0.0, np.inf)


@njit(cache=True)
def dijkstra_within(indptr, indices, weights, source, target, ratio, cap, bound):
    """:func:`dijkstra` that stops once the nodes nearer than a bound are settled: their times are exact, every
    other node's is inf or more than the bound (a tentative time).

    The bound is ``bound``, or with ``target >= 0`` found when the target is settled at time ``t``:
    ``t + min(ratio * t, cap)`` plus a little (``1e-9 * max(1, t)`` and a relative and absolute 1e-9 more), as
    the caller's test of the paths within that of the shortest needs.

    The heap holds each node once, moved up when its time drops (no stale entries: on a dense graph, such as an
    any-angle lattice, a third quicker than pushing every improvement). The times are those of any exact
    Dijkstra: each is the least of ``dist[u] + weight`` over the nodes settled before it, whatever the order of
    ties, and the nodes settled are the same (all those within the bound).
    """
    n = len(indptr) - 1
    dist = np.full(n, np.inf)
    pos = np.full(n, -1, dtype=np.int64)  # a node's place in the heap; -1: not reached, -2: settled
    heap = np.empty(max(n, 1), dtype=np.int64)
    size = 1
    heap[0], pos[source], dist[source] = source, 0, 0.0
    while size:
        u = heap[0]
        d = dist[u]
        if d > bound:
            break
        size -= 1
        pos[u] = -2
        if size:  # the last entry sifted down from the root
            last = heap[size]
            last_d = dist[last]
            k = 0
            while True:
                c = 2 * k + 1
                if c >= size:
                    break
                if c + 1 < size and dist[heap[c + 1]] < dist[heap[c]]:
                    c += 1
                if dist[heap[c]] >= last_d:
                    break
                heap[k] = heap[c]
                pos[heap[k]] = k
                k = c
            heap[k], pos[last] = last, k
        if u == target:
            bound = (d + min(ratio * d, cap) + 1e-9 * max(1.0, d)) * (1.0 + 1e-9) + 1e-9
        for e in range(indptr[u], indptr[u + 1]):
            v = indices[e]
            nd = d + weights[e]
            if nd < dist[v]:  # never a settled node: its time is at most d
                dist[v] = nd
                k = pos[v]
                if k == -1:
                    k = size
                    size += 1
                while k > 0:
                    p = (k - 1) // 2
                    if dist[heap[p]] <= nd:
                        break
                    heap[k] = heap[p]
                    pos[heap[k]] = k
                    k = p
                heap[k], pos[v] = v, k
    return dist
