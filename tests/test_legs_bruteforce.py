"""Whole-mission optimality: planned missions against a brute-force time-expanded search of the same roadmaps."""

import heapq
import math

import numpy as np
import pytest

from swarmplan_cli.geometry import shape_vertices
from swarmplan_cli.safety import INF, Body, EdgeSafety, ObstacleSet, node_intervals
from swarmplan_cli.scenario import from_spec
from swarmplan_cli.fleet import mission, plan_scenario
from swarmplan_cli.roadmap import attach, edge_times
from swarmplan_cli.scenario import Scenario
from swarmplan_cli.roadmap import get_roadmap, roadmap_specs, static_world


def random_mission(seed):
    rng = np.random.default_rng(seed)
    return Scenario.model_validate({
        "version": 1, "name": "m", "floor": {"width": 6.0, "height": 6.0},
        "time": {"horizon": 24.0, "step": 0.1},
        "planner": {"samples": 50, "min_edges": 5, "seed": int(seed % 97)},
        "static_obstacles": [{"name": "post", "shape": {"rectangle": {"width": 0.8, "height": 0.8}}, "pose": [3.0, 3.0, 0]}],
        "dynamic_obstacles": [{
            "name": "cart", "shape": {"rectangle": {"width": 0.8, "height": 0.3}},
            "motion": {"circle": {"center": [4.6, 1.6], "radius": float(rng.uniform(0.8, 1.3)),
                                  "period": float(rng.uniform(6.0, 14.0)), "phase": float(rng.uniform(0, 360))}},
        }],
        "robots": [{
            "name": "r", "shape": {"regular": {"sides": 8, "radius": 0.2}}, "start": [0.6, 0.6, 0],
            "legs": [
                {"goal": [5.4, 0.6, 0], "dwell": float(rng.uniform(0.5, 3.0)),
                 "shape": {"rectangle": {"width": float(rng.uniform(0.5, 0.9)), "height": 0.4}}},
                {"goal": [5.4, 5.4, 0], "dwell": float(rng.uniform(0.0, 1.0)), "shape": {"regular": {"sides": 8, "radius": 0.2}}},
            ],
        }],
    })


def brute_force(sc, dt=0.05):
    """Dijkstra over (leg, node, time step); waits of dt, moves and dwells end on the grid (never earlier)."""
    world = static_world(sc)
    specs = roadmap_specs(sc)
    robot = sc.robots[0]
    by_key = {s.key: get_roadmap(s, world, sc.planner, None)[0] for s in specs}
    legs = mission(robot, lambda shape: by_key[next(s.key for s in specs if np.array_equal(s.verts, shape_vertices(shape)))])
    obstacles = ObstacleSet(sc.time.horizon, sc.time.step)
    for ob in sc.dynamic_obstacles:
        obstacles.add(Body(ob.name, shape_vertices(ob.shape), from_spec(ob.motion, ob.scale)))
    layers, here = [], np.asarray(robot.start, float)
    for leg in legs:
        goal = np.asarray(leg.goal, float)
        qg = attach(leg.roadmap, world, leg.verts, sc.planner, np.stack([here, goal]))
        dur = edge_times(qg.nodes, qg.edges, robot.speed, robot.turn_rate)
        ivs = node_intervals(obstacles, leg.verts, qg.nodes, 0.0)
        es = EdgeSafety(obstacles, leg.verts, qg.nodes, qg.edges, dur, 0.0, sc.time.step)
        layers.append((qg, dur, ivs, es))
        here = goal
    park = node_intervals(obstacles, legs[-1].next_verts, np.asarray([legs[-1].goal], float), 0.0).of(0)

    def interval(ivs, v, t):
        for a, b in ivs.of(v):
            if a - 1e-9 <= t <= b + 1e-9:
                return a, b
        return None

    steps = int(sc.time.horizon / dt)
    start_iv = interval(layers[0][2], int(layers[0][0].query_nodes[0]), 0.0)
    if start_iv is None:
        return None
    heap = [(0.0, 0, 0, int(layers[0][0].query_nodes[0]))]
    seen = set()
    while heap:
        t, k, li, u = heapq.heappop(heap)
        if (li, u, k) in seen:
            continue
        seen.add((li, u, k))
        qg, dur, ivs, es = layers[li]
        iv = interval(ivs, u, t)
        if iv is None:
            continue
        # wait one step
        if (k + 1) * dt <= iv[1] and k + 1 <= steps:
            heapq.heappush(heap, ((k + 1) * dt, k + 1, li, u))
        # dwell at this leg's stop: hold with the old footprint, then the new one must be safe
        if u == int(qg.query_nodes[1]):
            d = legs[li].dwell
            if t + d <= iv[1]:
                end = t + d
                if li + 1 < len(layers):
                    nq, _, nivs, _ = layers[li + 1]
                    entry = int(nq.query_nodes[0])
                    niv = interval(nivs, entry, end)
                    kk = int(math.ceil(end / dt - 1e-9))
                    if niv is not None and kk * dt <= niv[1] and kk <= steps:
                        heapq.heappush(heap, (kk * dt, kk, li + 1, entry))
                else:
                    for a, b in park:
                        if a - 1e-9 <= end and b == INF:
                            return end
        for j in range(qg.indptr[u], qg.indptr[u + 1]):
            v, e = int(qg.indices[j]), int(qg.edge_of[j])
            fwd = bool(qg.edges[e, 0] == u)
            lo, hi = es.unsafe(e, fwd, 0.0, sc.time.horizon)
            if np.any((lo <= t) & (t < hi)):
                continue
            arr = t + dur[e]
            viv = interval(ivs, v, arr)
            kk = int(math.ceil(arr / dt - 1e-9))
            if viv is None or kk * dt > viv[1] or kk > steps:
                continue
            heapq.heappush(heap, (kk * dt, kk, li, v))
    return None


@pytest.mark.parametrize("seed", [2, 5, 6, 8])  # 5, 6 and 8 wait for the cart
def test_mission_matches_brute_force(seed):
    sc = random_mission(seed)
    fleet = plan_scenario(sc, None)
    r = fleet.robots[0]
    best = brute_force(sc)
    if best is None:
        assert not r.solved
        return
    assert r.solved
    done = r.stops[-1]["arrival_time"] + sc.robots[0].legs[-1].dwell
    assert done <= best + 1e-6  # never later than the time-expanded search
    assert best - done <= 0.05 * (len(r.trajectory) + 3)  # and equal up to its grid
