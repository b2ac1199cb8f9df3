"""Safe intervals and edge departures are safe at every instant, checked densely with plain shapely."""

import numpy as np
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmplan_cli.geometry import angle_delta
from swarmplan_cli.geometry import place, polygons
from swarmplan_cli.safety import INF, Body, EdgeSafety, ObstacleSet, node_intervals
from swarmplan_cli.scenario import CircleMotionQ, Motion, PathMotion, ScaleProfile

OCTAGON = np.column_stack([0.3 * np.cos(np.arange(8) * np.pi / 4), 0.3 * np.sin(np.arange(8) * np.pi / 4)])
BAR = np.array([[-0.01, -0.5], [0.01, -0.5], [0.01, 0.5], [-0.01, 0.5]])


def inside(intervals, t):
    return any(lo <= t <= hi for lo, hi in intervals)


def overlaps_at(verts, pose, ob_verts, motion, times, margin=0.0):
    robot = polygons(place(verts, np.asarray(pose)))[0]
    obs = polygons(place(ob_verts, motion.pose(times), motion.scales(times)))
    return shapely.distance(robot, obs) <= margin


def test_fast_thin_obstacle_between_samples_is_not_missed():
    # 40 m/s: crosses the robot (0.6 m wide) in 15 ms, between samples 0.35 s and 0.40 s
    motion = Motion(PathMotion([0.0, 1.0], [[-10.0, 5.0, 0], [30.0, 5.0, 0]]))
    obs = ObstacleSet(horizon=10.0, step=0.05)
    obs.add(Body("bar", BAR, motion))
    pose = np.array([[5.0, 5.0, 0.0]])
    ivs = node_intervals(obs, OCTAGON, pose, 0.0).of(0)
    assert not inside(ivs, 0.375)
    # the sampled instants alone would have missed it
    assert not overlaps_at(OCTAGON, pose[0], BAR, motion, np.array([0.35, 0.40])).any()
    assert overlaps_at(OCTAGON, pose[0], BAR, motion, np.array([0.375])).all()


def test_untouched_node_has_one_interval_for_ever():
    obs = ObstacleSet(horizon=10.0, step=0.05)
    obs.add(Body("cart", BAR, Motion(CircleMotionQ([0, 0], 1.0, 5.0))))
    ivs = node_intervals(obs, OCTAGON, np.array([[8.0, 8.0, 0.0]]), 0.0)
    assert ivs.of(0) == [(0.0, INF)]


def test_node_covered_at_start_has_no_interval_at_zero():
    obs = ObstacleSet(horizon=10.0, step=0.05)
    obs.add(Body("box", BAR, Motion(PathMotion([0.0, 2.0], [[5.0, 5.0, 0], [9.0, 5.0, 0]]))))
    ivs = node_intervals(obs, OCTAGON, np.array([[5.0, 5.0, 0.0]]), 0.0).of(0)
    assert ivs and ivs[0][0] > 0.0 and ivs[-1][1] == INF


def random_motion(rng):
    if rng.random() < 0.5:
        m = Motion(CircleMotionQ(rng.uniform(2, 8, 2), rng.uniform(0.5, 3), rng.uniform(2, 10),
                                 phase=rng.uniform(0, 360), clockwise=bool(rng.random() < 0.5)))
    else:
        k = rng.integers(2, 5)
        times = np.cumsum(rng.uniform(0.2, 3.0, k))
        poses = np.column_stack([rng.uniform(0, 10, (k, 2)), rng.uniform(-400, 400, k)])
        m = Motion(PathMotion(times, poses), ScaleProfile([0.0, 8.0], [[1, 1], rng.uniform(0.5, 2.5, 2)]))
    return m


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10**6))
def test_safe_intervals_are_safe_at_every_instant(seed):
    rng = np.random.default_rng(seed)
    obs_verts = np.array([[-0.6, -0.15], [0.6, -0.15], [0.6, 0.15], [0.0, 0.4], [-0.6, 0.15]])
    motion = random_motion(rng)
    margin = float(rng.choice([0.0, 0.1]))
    obs = ObstacleSet(horizon=12.0, step=0.1)
    obs.add(Body("x", obs_verts, motion))
    poses = np.column_stack([rng.uniform(0, 10, (40, 2)), rng.uniform(-180, 180, 40)])
    ivs = node_intervals(obs, OCTAGON, poses, margin)
    times = np.linspace(0, 12.0, 2401)
    for i in range(len(poses)):
        hit = overlaps_at(OCTAGON, poses[i], obs_verts, motion, times, margin)
        safe = np.array([inside(ivs.of(i), t) for t in times])
        assert not np.any(hit & safe), f"pose {i} declared safe at a time it touches the obstacle"


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10**6))
def test_safe_departures_are_safe_along_the_whole_edge(seed):
    rng = np.random.default_rng(seed)
    rect = np.array([[-0.4, -0.15], [0.4, -0.15], [0.4, 0.15], [-0.4, 0.15]])
    motion = random_motion(rng)
    obs = ObstacleSet(horizon=12.0, step=0.1)
    ob_verts = np.array([[-0.5, -0.2], [0.5, -0.2], [0.5, 0.2], [-0.5, 0.2]])
    obs.add(Body("x", ob_verts, motion))
    nodes = np.column_stack([rng.uniform(2, 8, (6, 2)), rng.uniform(-180, 180, 6)])
    edges = np.array([[0, 1], [2, 3], [4, 5]])
    a, b = nodes[edges[:, 0]], nodes[edges[:, 1]]
    dur = np.maximum(np.hypot(*(b[:, :2] - a[:, :2]).T) / 1.0, np.abs(angle_delta(a[:, 2], b[:, 2])) / 90.0)
    es = EdgeSafety(obs, rect, nodes, edges, dur, margin=0.0, step=0.1)
    for e in range(len(edges)):
        for fwd in (True, False):
            lo, hi = es.unsafe(e, fwd)
            u, v = (edges[e] if fwd else edges[e][::-1])
            delta = np.array([*(nodes[v, :2] - nodes[u, :2]), angle_delta(nodes[u, 2], nodes[v, 2])])
            for dep in rng.uniform(0, 12.0 - dur[e], 15) if dur[e] < 12.0 else []:
                if any(l <= dep < h for l, h in zip(lo, hi)):
                    continue
                frac = np.linspace(0, 1, 200)
                poses = nodes[u] + frac[:, None] * delta
                times = dep + frac * dur[e]
                robot = polygons(place(rect, poses))
                ob = polygons(place(ob_verts, motion.pose(times), motion.scales(times)))
                assert not np.any(shapely.intersects(robot, ob)), "a departure declared safe collides"


def test_repeating_bodies_share_one_lap_of_pieces(monkeypatch):
    """A circling cart and a looping shuttle are cut into laps of identical pieces; the safe sets are the same as without sharing."""
    from swarmplan_cli.scenario import Motion as M

    cart = Motion(CircleMotionQ([5.0, 5.0], 1.5, 6.0, phase=30.0))
    loop = Motion(PathMotion([1.0, 3.0, 5.0], [[2.0, 2.0, 0.0], [8.0, 2.0, 90.0], [2.0, 2.0, 0.0]], repeat=True))
    for motion, period in ((cart, 6.0), (loop, 4.0)):
        t0, t1, pose, _, pad, base = motion.pieces(20.0, 0.1, 0.6)
        assert np.all(t1 > t0) and np.all(base <= np.arange(len(base)))
        copies = base != np.arange(len(base))
        assert copies.sum() > len(base) / 2
        # a copy starts a whole number of periods after the piece it repeats
        laps = (t0[copies] - t0[base[copies]]) / period
        assert np.allclose(laps, np.round(laps)) and np.all(np.round(laps) >= 1)
        assert np.allclose(pad[copies], pad[base[copies]])

    rng = np.random.default_rng(4)
    poses = np.column_stack([rng.uniform(0, 10, (300, 2)), np.zeros(300)])
    nodes = np.column_stack([rng.uniform(1, 9, (40, 2)), np.zeros(40)])
    edges = np.column_stack([np.arange(0, 40, 2), np.arange(1, 40, 2)])
    dur = np.hypot(*(nodes[edges[:, 1], :2] - nodes[edges[:, 0], :2]).T)

    def project():
        obs = ObstacleSet(horizon=20.0, step=0.1)
        obs.add(Body("cart", BAR, cart))
        obs.add(Body("loop", BAR, loop))
        ivs = node_intervals(obs, OCTAGON, poses, 0.05)
        es = EdgeSafety(obs, OCTAGON, nodes, edges, dur, margin=0.05, step=0.1)
        return ivs, [es.unsafe(e, fwd, 2.0, lo) for e in range(len(edges)) for fwd in (True, False) for lo in (4.0, 19.0)]

    shared = project()
    monkeypatch.setattr(M, "period", lambda self: None)
    alone = project()
    assert shared[0].ptr.tolist() == alone[0].ptr.tolist()
    assert np.allclose(shared[0].lo, alone[0].lo, atol=1e-9) and np.allclose(shared[0].hi, alone[0].hi, atol=1e-9)
    for (alo, ahi), (blo, bhi) in zip(shared[1], alone[1]):
        assert len(alo) == len(blo) and np.allclose(alo, blo, atol=1e-9) and np.allclose(ahi, bhi, atol=1e-9)


def _plain_meet(lo, hi, b_lo, b_hi):
    return (lo[:, 0:1] <= b_hi[:, 0]) & (hi[:, 0:1] >= b_lo[:, 0]) & (lo[:, 1:2] <= b_hi[:, 1]) & (hi[:, 1:2] >= b_lo[:, 1])


def test_binned_boxes_keep_boxes_that_touch_exactly():
    """The grid of boxes misses no box that touches a query box only at its edge, either way round."""
    from swarmplan_cli.safety.broad_phase import _ByCell

    rng = np.random.default_rng(3)
    for trial in range(40):
        obs = _standing_boxes(rng, 6, 3.0)
        obs._arrays()
        kb = obs._boxes
        # queries whose left edge is exactly some box's right edge (and so on), with the plain test as reference
        j = rng.integers(0, kb.shape[1], 200)
        lo = np.column_stack([kb[2, j], rng.uniform(-4, 4, 200)])
        hi = lo + rng.uniform(0, 0.5, (200, 2))
        lo[::2, 1], hi[::2, 1] = kb[1, j[::2]] - 0.1, kb[3, j[::2]] + 0.1
        if trial % 3 == 0:
            hi[:5] += 6.0  # a few large query boxes
        meet = _plain_meet(lo, hi, kb[:2].T, kb[2:].T)
        grid = _ByCell(kb[:2].T, kb[2:].T)
        assert np.array_equal(grid.meeting(lo, hi, mark_binned=False), meet.any(axis=1))
        assert np.array_equal(grid.meeting(lo, hi, mark_binned=True), meet.any(axis=0))
        flipped = _ByCell(lo, hi)  # the queries binned, a few of them larger than a cell
        assert np.array_equal(flipped.meeting(kb[:2].T, kb[2:].T, mark_binned=True), meet.any(axis=1))
        # a segment along a box's right edge is near it
        seg = obs.near_segments(lo, np.column_stack([lo[:, 0], hi[:, 1]]), 0.0)
        assert seg[::2].all()


def test_segment_boxes_find_the_segments_near_segments_finds():
    """Binned segment boxes and near_segments both give the segments whose grown box meets a chunk box,
    exact touches and long segments included."""
    from swarmplan_cli.safety import ObstacleSet, SegmentBoxes

    rng = np.random.default_rng(11)
    for trial in range(60):
        obs = _standing_boxes(rng, 8, 4.0, digits=1)
        n = int(rng.integers(1, 300))
        a = np.round(rng.uniform(-6, 6, (n, 2)), 1)
        b = a + np.round(rng.uniform(-1.5, 1.5, (n, 2)), 1) * (rng.random((n, 1)) < 0.8)
        b[:3] = a[:3] + [8.0, -5.0]  # a few long ones widen the bins
        grow = float(rng.choice([0.0, 0.35, 0.5]))
        obs._arrays()
        c_lo, c_hi, _ = obs._chunks
        want = np.flatnonzero(_plain_meet(np.minimum(a, b) - grow, np.maximum(a, b) + grow, c_lo, c_hi).any(axis=1))
        assert np.array_equal(np.flatnonzero(obs.near_segments(a, b, grow)), want)
        assert np.array_equal(SegmentBoxes(a, b, grow).near(obs), want)
    empty = ObstacleSet(10.0, 0.5)
    assert len(SegmentBoxes(a, b, 0.1).near(empty)) == 0
    assert not empty.near_segments(a, b, 0.1).any()


def _segment_gap(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Distance from each point ``c[i]`` to the segment ``a[i] -> b[i]``."""
    dx, dy = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    wx, wy = c[:, 0] - a[:, 0], c[:, 1] - a[:, 1]
    s = np.clip((wx * dx + wy * dy) / np.maximum(dx * dx + dy * dy, 1e-300), 0.0, 1.0)
    return np.hypot(wx - s * dx, wy - s * dy)


def test_grid_broad_phase_finds_every_near_piece():
    """The compiled grid pass finds exactly the (query, piece) pairs of a plain box, time and reach test, touching boxes included."""
    from swarmplan_cli.safety import Body
    from swarmplan_cli.safety.broad_phase import _ByCell, _near_pieces
    from swarmplan_cli.scenario import stationary

    rng = np.random.default_rng(8)
    for trial in range(40):
        obs = _standing_boxes(rng, 9, 5.0, digits=1, largest=2.0)
        if trial % 4 == 0:  # a long bar among them: larger than a cell, looked at by every query
            obs.add(Body("bar", _rect(30.0, 0.2), stationary([0.0, float(rng.uniform(-3, 3)), 0.0])))
        t0, t1, _pad, _owner, pc, reach = obs._arrays()[:6]
        kb = obs._boxes
        n = 300
        a = np.round(rng.uniform(-7, 7, (n, 2)), 1)
        b = a + np.round(rng.uniform(-2, 2, (n, 2)), 1) * (rng.random((n, 1)) < 0.7)
        j = rng.integers(0, kb.shape[1], n)
        a[::3, 0] = b[::3, 0] = kb[2, j[::3]] + 0.3  # boxes that exactly touch a piece's box (grow 0.3 below)
        r = np.full(n, 0.3)
        lo, hi = np.minimum(a, b) - r[:, None], np.maximum(a, b) + r[:, None]
        t_lo, t_hi = rng.uniform(-1, 5, n), rng.uniform(5, 12, n)
        g = _ByCell(kb[:2].T, kb[2:].T)
        for win in (False, True):
            q, p = _near_pieces(lo, hi, a, b, r, t_lo, t_hi, win, g.origin, g.cell, g.shape, g.ptr, g.order, g.big, g.lo, g.hi,
                                t0, t1, pc, reach)
            meet = (lo[:, 0:1] <= kb[2]) & (hi[:, 0:1] >= kb[0]) & (lo[:, 1:2] <= kb[3]) & (hi[:, 1:2] >= kb[1])
            if win:
                meet &= (t1[None, :] >= t_lo[:, None]) & (t0[None, :] <= t_hi[:, None])
            wq, wp = np.nonzero(meet)
            keep = _segment_gap(a[wq], b[wq], pc[wp]) <= r[wq] + reach[wp]  # the plain reference
            assert set(zip(q.tolist(), p.tolist())) == set(zip(wq[keep].tolist(), wp[keep].tolist()))
            assert len(q) == keep.sum()


def test_the_last_bodies_of_a_set_keep_their_names():
    from swarmplan_cli.safety import Body, ObstacleSet
    from swarmplan_cli.scenario import stationary

    obs = ObstacleSet(10.0, 0.5)
    for k, x in enumerate([0.0, 3.0, 6.0]):
        obs.add(Body(f"b{k}", _rect(1.0, 1.0), stationary([x, 0.0, 0.0])))
    tail = obs.last(2)
    verts = _rect(0.2, 0.2)
    assert tail.owners(verts, [[3.0, 0.0, 0.0], [6.0, 0.0, 0.0]]) == {"b1", "b2"}
    assert tail.owners(verts, [[0.0, 0.0, 0.0]]) == set()


def _standing_boxes(rng, most: int, spread: float, digits=None, largest=1.5):
    """A set of 1 to ``most - 1`` rectangles standing still within ``spread`` of the origin (rounded to ``digits``)."""
    from swarmplan_cli.safety import Body, ObstacleSet
    from swarmplan_cli.scenario import stationary

    obs = ObstacleSet(10.0, 0.5)
    for k in range(int(rng.integers(1, most))):
        w, h = rng.uniform(0.1, largest, 2)
        xy = rng.uniform(-spread, spread, 2)
        if digits is not None:
            w, h = np.round([w, h], digits)
            xy = np.round(xy, digits)
        obs.add(Body(f"b{k}", _rect(w, h), stationary([*xy, 0.0])))
    return obs


def _rect(w, h):
    return np.array([[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]])


def _lattice_with_robots(rng, n_robots: int):
    """A 6 x 6 lattice (8-connected) and an obstacle set of robots driving straight between random cells."""
    from swarmplan_cli.scenario import Motion, PathMotion

    xy = np.array([(x + 0.5, y + 0.5) for x in range(6) for y in range(6)], dtype=float)
    nodes = np.column_stack([xy, np.zeros(len(xy))])
    d = xy[:, None, :] - xy[None, :, :]
    i, j = np.nonzero(np.triu(np.hypot(d[..., 0], d[..., 1]) < 1.5, 1))
    edges = np.column_stack([i, j]).astype(np.int64)
    dur = np.hypot(*(xy[edges[:, 1]] - xy[edges[:, 0]]).T)
    obs = ObstacleSet(horizon=40.0, step=0.1)
    for k in range(n_robots):
        a, b = xy[rng.integers(0, len(xy), 2)]
        t0 = float(rng.uniform(0, 4))
        t1 = t0 + max(float(np.hypot(*(b - a))), 0.5)
        obs.add(Body(f"r{k}", OCTAGON, Motion(PathMotion([t0, t1], [[*a, 0.0], [*b, 0.0]]))))
    return nodes, edges, dur, obs


def test_batched_departures_with_imprints_give_the_plain_answers():
    """With imprints on part of a lattice's edges (listed the other way round for some), batched edge checks
    read imprinted edges from the imprints and compute the others along: every traversal handed out, asked for
    or not, is the plain answer for all times."""
    from swarmplan_cli.geometry import circumradius
    from swarmplan_cli.safety import Imprints, SegmentBoxes
    from swarmplan_cli.fleet import roadmap_edge_ids

    rng = np.random.default_rng(5)
    for trial in range(10):
        nodes, edges, dur, obs = _lattice_with_robots(rng, int(rng.integers(1, 5)))
        flip = rng.random(len(edges)) < 0.5
        edges = np.where(flip[:, None], edges[:, ::-1], edges)  # the query graph lists some edges reversed
        imprinted = rng.random(len(edges)) < 0.6
        rm_edges = np.sort(edges[imprinted], axis=1)
        rm_dur = np.hypot(*(nodes[rm_edges[:, 1], :2] - nodes[rm_edges[:, 0], :2]).T)
        imp = Imprints(40.0, 0.1, OCTAGON, nodes, rm_edges, rm_dur, 0.05)
        imp.add(obs)
        ids, rev = roadmap_edge_ids(edges, rm_edges, len(nodes))
        assert np.array_equal(ids >= 0, imprinted)
        boxes = SegmentBoxes(nodes[edges[:, 0], :2], nodes[edges[:, 1], :2], circumradius(OCTAGON) + 0.05)
        fast = EdgeSafety(obs, OCTAGON, nodes, edges, dur, 0.05, 0.1, imp, ids, rev, boxes, whole=True)
        plain = EdgeSafety(obs, OCTAGON, nodes, edges, dur, 0.05, 0.1)
        assert fast.batched
        for _ in range(4):
            keys = np.unique(rng.integers(0, 2 * len(edges), 6))
            t_lo = rng.uniform(0, 10, len(keys))
            got, ptr, lo, hi, k_lo, k_hi = fast.departures(keys, t_lo, t_lo + 3)
            assert set(keys.tolist()) <= set(got.tolist()) and np.all(np.diff(got) > 0)
            assert np.all(k_lo == -INF) and np.all(k_hi == INF)
            for j, key in enumerate(got.tolist()):
                want = plain.unsafe(key // 2, key % 2 == 1, -INF, INF)
                assert ptr[j + 1] - ptr[j] == len(want[0])
                assert np.allclose(lo[ptr[j]:ptr[j + 1]], want[0], atol=1e-9)
                assert np.allclose(hi[ptr[j]:ptr[j + 1]], want[1], atol=1e-9)


def test_shared_graph_batches_give_the_plain_answers():
    """Edge checks in whole-time spatial batches through edge boxes, and node intervals through node boxes,
    are those of the plain windowed and per-node computations."""
    from swarmplan_cli.geometry import circumradius
    from swarmplan_cli.safety import LazyNodeIntervals, SegmentBoxes

    rng = np.random.default_rng(21)
    for trial in range(12):
        nodes, edges, dur, obs = _lattice_with_robots(rng, int(rng.integers(1, 5)))
        grow = circumradius(OCTAGON) + 0.05
        a, b = nodes[edges[:, 0], :2], nodes[edges[:, 1], :2]
        fast = EdgeSafety(obs, OCTAGON, nodes, edges, dur, 0.05, 0.1, edge_boxes=SegmentBoxes(a, b, grow), whole=True)
        plain = EdgeSafety(obs, OCTAGON, nodes, edges, dur, 0.05, 0.1)
        ask = rng.permutation(len(edges))[:20]
        fwd = rng.random(len(ask)) < 0.5
        t_lo = rng.uniform(0, 10, len(ask))
        got = fast.unsafe_many(ask.tolist(), fwd.tolist(), t_lo.tolist(), (t_lo + 3).tolist(), windows=True)
        for k, (e, f) in enumerate(zip(ask.tolist(), fwd.tolist())):
            w_lo, w_hi = got[k][2], got[k][3]
            assert w_lo <= t_lo[k] and t_lo[k] + 3 <= w_hi
            want = plain.unsafe(e, f, -INF, INF)  # every departure
            assert len(got[k][0]) == len(want[0])
            assert np.allclose(got[k][0], want[0], atol=1e-9) and np.allclose(got[k][1], want[1], atol=1e-9)
        # the edges the batch took along are right too, for all times, and handed out in the array form
        keys = 2 * ask[:3] + fwd[:3]
        got, ptr, lo, hi, k_lo, k_hi = fast.departures(keys, t_lo[:3], t_lo[:3] + 3)
        assert set(keys.tolist()) <= set(got.tolist()) and np.all(np.diff(got) > 0)
        assert np.all(k_lo == -INF) and np.all(k_hi == INF)
        taken = np.flatnonzero(fast._done)
        assert len(taken) >= len(np.unique(ask[fast.near[ask] == 1]))
        for j, key in enumerate(got.tolist()):
            want = plain.unsafe(key // 2, key % 2 == 1, -INF, INF)
            assert ptr[j + 1] - ptr[j] == len(want[0])
            assert np.allclose(lo[ptr[j]:ptr[j + 1]], want[0], atol=1e-9)
            assert np.allclose(hi[ptr[j]:ptr[j + 1]], want[1], atol=1e-9)
        for e in taken.tolist():
            for f in (True, False):
                res = fast._store.get(2 * e + f)
                want = plain.unsafe(e, f, -INF, INF)
                assert np.allclose(res[0], want[0], atol=1e-9) and np.allclose(res[1], want[1], atol=1e-9)
        boxed = LazyNodeIntervals(obs, OCTAGON, nodes, 0.05, node_boxes=SegmentBoxes(nodes[:, :2], nodes[:, :2], grow))
        every = node_intervals(obs, OCTAGON, nodes, 0.05)
        pick = rng.permutation(len(nodes))[:18]
        counts, lo, hi = boxed.csr(pick)
        assert counts.tolist() == np.diff(every.ptr)[pick].tolist()
        want = np.concatenate([every.lo[every.ptr[v]:every.ptr[v + 1]] for v in pick])
        assert np.array_equal(lo, want)


def test_fused_contacts_match_the_general_path():
    """The compiled candidates-and-clip pass gives the contacts of the general broad phase and clip."""
    rng = np.random.default_rng(22)
    for trial in range(12):
        nodes, edges, dur, obs = _lattice_with_robots(rng, int(rng.integers(1, 6)))
        a, b = nodes[edges[:, 0], :2], nodes[edges[:, 1], :2]
        heading = np.zeros(len(a))
        grow = np.full(len(a), 0.05)
        t_lo, t_hi = np.full(len(a), -INF), np.full(len(a), INF)
        for still in (False, True):
            bb = a if still else b
            fused = obs.sweeps(OCTAGON, a, bb, heading, grow, t_lo, t_hi, cache=True)
            general = obs.sweeps(OCTAGON, a, bb, heading, grow, t_lo, t_hi, cache=False)
            key = lambda r: sorted(zip(r[0].tolist(), r[1].tolist()))  # noqa: E731
            assert key(fused) == key(general)
            of = {(q, p): (lo, hi) for q, p, lo, hi in zip(*(x.tolist() for x in general))}
            for q, p, lo, hi in zip(*(x.tolist() for x in fused)):
                assert abs(of[(q, p)][0] - lo) <= 1e-12 and abs(of[(q, p)][1] - hi) <= 1e-12


def test_an_edge_swept_once_answers_both_ways_as_two_sweeps():
    """Whole-horizon checks of one-heading edges sweep each edge once for both of its traversals: every answer,
    whichever way and in whatever order asked, is the answer of a set that sweeps that traversal afresh."""
    rng = np.random.default_rng(11)
    for trial in range(6):
        nodes, edges, dur, obs = _lattice_with_robots(rng, int(rng.integers(1, 5)))
        once = EdgeSafety(obs, OCTAGON, nodes, edges, dur, 0.05, 0.1, whole=True)
        for _ in range(5):
            ks = rng.integers(0, len(edges), 8)
            fw = rng.random(8) < 0.5
            got = once.unsafe_many(ks.tolist(), fw.tolist(), [0.0] * 8, [5.0] * 8)
            for e, f, (lo, hi) in zip(ks.tolist(), fw.tolist(), got):
                fresh = EdgeSafety(obs.copy(), OCTAGON, nodes, edges, dur, 0.05, 0.1, whole=True)
                want = fresh.unsafe(e, f, -INF, INF)
                assert len(lo) == len(want[0])
                assert np.allclose(lo, want[0], atol=1e-9) and np.allclose(hi, want[1], atol=1e-9)
        assert len(once._contacts) <= len(edges)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10**6))
def test_widened_windows_give_what_one_window_gives(seed):
    """A traversal asked again over a wider window is computed over the new part only and joined to what was
    known: the very departures one computation over the whole window gives, for a turning robot near a
    looping body and one that comes once."""
    rng = np.random.default_rng(seed)
    rect = np.array([[-0.5, -0.2], [0.5, -0.2], [0.5, 0.2], [-0.5, 0.2]])
    loop = Motion(PathMotion([0.0, 3.0, 6.0], [[1.0, 5.0, 0.0], [9.0, 5.0, 90.0], [1.0, 5.0, 0.0]], repeat=True))
    nodes = np.column_stack([rng.uniform(2, 8, (8, 2)), rng.uniform(-180, 180, 8)])
    edges = np.column_stack([np.arange(0, 8, 2), np.arange(1, 8, 2)])
    a, b = nodes[edges[:, 0]], nodes[edges[:, 1]]
    dur = np.maximum(np.hypot(*(b[:, :2] - a[:, :2]).T) / 1.0, np.abs(angle_delta(a[:, 2], b[:, 2])) / 90.0)
    once = random_motion(rng)

    def made():
        obs = ObstacleSet(horizon=20.0, step=0.1)
        obs.add(Body("loop", BAR, loop))
        obs.add(Body("once", BAR, once))
        return EdgeSafety(obs, rect, nodes, edges, dur, margin=0.05, step=0.1)

    grown = made()
    windows = np.sort(rng.uniform(0.0, 20.0, (4, 2)), axis=1)
    keys = [(e, fwd) for e in range(len(edges)) for fwd in (True, False)]
    lo_all, hi_all = {}, {}
    for w_lo, w_hi in windows:  # asked again and again, the windows growing (and jumping) each time
        got = grown.unsafe_many([e for e, _ in keys], [f for _, f in keys], [w_lo] * len(keys), [w_hi] * len(keys),
                                windows=True)
        for key, (_, _, k_lo, k_hi) in zip(keys, got):
            lo_all[key], hi_all[key] = k_lo, k_hi
            assert k_lo <= w_lo and w_hi <= k_hi
    fresh = made()
    for e, fwd in keys:
        lo, hi = grown.unsafe(e, fwd, lo_all[(e, fwd)], hi_all[(e, fwd)])  # what it has kept
        f_lo, f_hi = fresh.unsafe(e, fwd, lo_all[(e, fwd)], hi_all[(e, fwd)])
        assert np.array_equal(lo, f_lo) and np.array_equal(hi, f_hi)
    assert sum(len(lo) for lo, _ in (fresh.unsafe(e, f) for e, f in keys)) > 0  # some edge meets a body


def test_compiled_laps_in_windows_are_those_of_the_lap_arithmetic():
    """The laps a window meets, found in one compiled pass, are the very laps (and order) that the lap
    arithmetic of ``_repeats`` and the exact test of the spans give, open windows included."""
    from swarmplan_cli.safety.broad_phase import _laps_meeting

    obs = ObstacleSet(horizon=40.0, step=0.05)
    obs.add(Body("loop", BAR, Motion(PathMotion([0.0, 3.0, 6.0], [[1.0, 5.0, 0.0], [9.0, 5.0, 90.0],
                                                                  [1.0, 5.0, 0.0]], repeat=True))))
    obs.add(Body("circle", BAR, Motion(CircleMotionQ([5.0, 5.0], 1.5, 6.0, phase=30.0))))
    obs.add(Body("once", BAR, Motion(PathMotion([0.0, 5.0], [[0.0, 0.0, 0.0], [5.0, 5.0, 0.0]]))))
    t0, t1 = obs._arrays()[:2]
    rng = np.random.default_rng(0)
    for _ in range(50):
        kind = rng.integers(0, len(obs._kinds), 300)
        lo = rng.uniform(-5.0, 45.0, 300)
        hi = lo + rng.uniform(0.0, 20.0, 300)
        lo[rng.random(300) < 0.1], hi[rng.random(300) < 0.1] = -INF, INF
        src, piece = obs._repeats(kind, lo, hi)
        keep = (t1[piece] >= lo[src]) & (t0[piece] <= hi[src])
        got = _laps_meeting(kind, lo, hi, *obs._laps, t0, t1)
        assert np.array_equal(got[0], src[keep]) and np.array_equal(got[1], piece[keep])

