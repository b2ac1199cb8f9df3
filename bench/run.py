"""Speed benchmarks (`make bench`). Timings are reported, never asserted; each is set beside a baseline
measured in the same run.

1. roadmap: PRM build for a 10 m x 10 m floor with eight obstacles against a plain reference checker
   (per-pose shapely.affinity + intersects against a prepared union, in a Python loop).
2. sipp: intervals + search on a paper-size case, and SIPP against a space-time A* on the same roadmap.
3. fleet: N octagon robots crossing a 20 m x 20 m hall with racks and two circling carts.
4. spread: N robots spread over a yard, each in its own cell: the per-robot cost should stay flat.

Usage: python bench/run.py [--only roadmap,sipp,fleet,spread] [--fleet-sizes 10,25,50,100] [--repeat K]

The fleet benches plan each size with roadmap moves and with straight moves, interleaved, ``--repeat`` times
(A, B, A, B, ...), and set the fastest of each beside the other, by wall time and by CPU time (``cpu s/robot``:
the process's CPU seconds less those of building the roadmap, per robot; steadier on a shared machine).
"""

from __future__ import annotations

import argparse
import contextlib
import heapq
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import shapely
from shapely import affinity
from shapely.prepared import prep

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from swarmplan_cli.geometry import StaticWorld, interpolate_motions, angle_delta  # noqa: E402
from swarmplan_cli.geometry import place, polygons, shape_vertices  # noqa: E402
from swarmplan_cli.safety import INF, Body, EdgeSafety, LazyNodeIntervals, ObstacleSet, node_intervals  # noqa: E402
from swarmplan_cli.scenario import from_spec  # noqa: E402
from swarmplan_cli.fleet import plan_scenario  # noqa: E402
from swarmplan_cli.roadmap import RoadmapCache, attach, build_roadmap, edge_times  # noqa: E402
from swarmplan_cli.scenario import Scenario, parse_scenario  # noqa: E402
from swarmplan_cli.search import SearchProblem, lower_bounds, per_traversal, sipp  # noqa: E402
from swarmplan_cli.roadmap import static_world  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


class ReferenceWorld(StaticWorld):
    """The same floor and obstacles, checked one pose at a time with plain shapely."""

    def __init__(self, width, height, obstacles, dilation):
        super().__init__(width, height, obstacles, dilation)
        self._prepared = prep(shapely.union_all(self.dilated))
        self._floor = prep(shapely.box(0, 0, width, height))

    def poses_valid(self, verts, poses):
        body = shapely.Polygon(verts)
        out = np.zeros(len(poses), dtype=bool)
        for k, (x, y, th) in enumerate(np.atleast_2d(poses)):
            placed = affinity.translate(affinity.rotate(body, th, origin=(0, 0)), x, y)
            out[k] = self._floor.contains(placed) and not self._prepared.intersects(placed)
        return out

    def motions_valid(self, verts, a, b, res_translation, res_rotation_deg):
        a, b = np.atleast_2d(a), np.atleast_2d(b)
        out = np.zeros(len(a), dtype=bool)
        for k in range(len(a)):
            length = math.hypot(b[k, 0] - a[k, 0], b[k, 1] - a[k, 1])
            turn = abs(float(angle_delta(a[k, 2], b[k, 2])))
            n = int(max(math.ceil(length / res_translation), math.ceil(turn / res_rotation_deg))) + 1
            poses = interpolate_motions(a[k:k + 1], b[k:k + 1], np.array([n]))
            out[k] = bool(np.all(self.poses_valid(verts, poses)))
        return out


EIGHT_OBSTACLES = """
static_obstacles:
  - {name: a, shape: {rectangle: {width: 0.8, height: 3.5}}, pose: [5.0, 1.75, 0]}
  - {name: b, shape: {rectangle: {width: 0.8, height: 3.5}}, pose: [5.0, 8.25, 0]}
  - {name: c, shape: {rectangle: {width: 0.6, height: 0.6}}, pose: [5.0, 5.0, 0]}
  - {name: d, shape: {rectangle: {width: 1.6, height: 1.0}}, pose: [2.2, 7.6, 0]}
  - {name: e, shape: {polygon: [[1.5, 2.5], [3.2, 2.5], [3.2, 3.1], [2.1, 3.1], [2.1, 4.4], [1.5, 4.4]]}, pose: [0, 0, 0]}
  - {name: f, shape: {rectangle: {width: 0.6, height: 2.2}}, pose: [7.6, 2.4, 20]}
  - {name: g, shape: {rectangle: {width: 1.4, height: 0.8}}, pose: [7.8, 7.6, -15]}
  - {name: h, shape: {regular: {sides: 6, radius: 0.5}}, pose: [8.5, 5.0, 0]}
"""


def paper_floor(robot: str, moves: str = "any-angle") -> Scenario:
    text = f"""
version: 1
name: bench
floor: {{width: 10.0, height: 10.0}}
time: {{horizon: 40.0, step: 0.05}}
planner: {{samples: 1000, min_edges: 6, dilation: 0.05, seed: 1, moves: {moves}}}
{EIGHT_OBSTACLES}
dynamic_obstacles:
  - name: cart
    shape: {{rectangle: {{width: 0.9, height: 0.3}}}}
    motion: {{circle: {{center: [5.0, 5.0], radius: 1.0, period: 12.0, phase: 120}}}}
robots:
  - {robot}
"""
    return parse_scenario(text, "bench.yaml")


def best_of(fn, repeat=3):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def bench_roadmap():
    print("== roadmap: 10 m x 10 m, eight obstacles (one non-convex), 1000 samples, min_edges 6")
    print(f"{'robot':<34} {'ours s':>8} {'reference s':>12} {'ratio':>7} {'target':>7} {'nodes':>6} {'edges':>6}")
    cases = [
        ("octagon 0.3 m, no rotation", "{name: r, shape: {regular: {sides: 8, radius: 0.3}}, start: [1, 1, 0], goal: [9, 9, 0]}"),
        ("rectangle 0.8 x 0.3 m, rotation", "{name: r, shape: {rectangle: {width: 0.8, height: 0.3}}, start: [1, 1, 0], goal: [9, 9, 0], rotation: true}"),
    ]
    for label, robot in cases:
        sc = paper_floor(robot)
        r = sc.robots[0]
        verts = shape_vertices(r.shape)
        world = static_world(sc)
        ref_world = ReferenceWorld(world.width, world.height,
                                   [polygons(place(shape_vertices(o.shape), np.asarray(o.pose)))[0] for o in sc.static_obstacles],
                                   world.dilation)
        ours, rm = best_of(lambda: build_roadmap(world, verts, sc.planner, rotation=r.rotation, heading=0.0, key="b"))
        ref, rm_ref = best_of(lambda: build_roadmap(ref_world, verts, sc.planner, rotation=r.rotation, heading=0.0, key="b"), repeat=1)
        same = np.array_equal(rm.nodes, rm_ref.nodes) and np.array_equal(rm.edges, rm_ref.edges)
        print(f"{label:<34} {ours:8.3f} {ref:12.3f} {ours / ref:7.3f} {'<=0.04':>7} {len(rm.nodes):6d} {len(rm.edges):6d}"
              + ("" if same else "  (roadmaps differ!)"))


def spacetime_astar(qg, durations, ivs, edges: EdgeSafety, heuristic, start, goal, dt, horizon):
    """A* over (node, time step) on a grid of dt: the baseline SIPP is compared with."""
    n_steps = int(horizon / dt)
    ptr, lo, hi = ivs.ptr, ivs.lo, ivs.hi

    def safe_at(v, t):
        a, b = ptr[v], ptr[v + 1]
        return bool(np.any((lo[a:b] <= t) & (t <= hi[a:b])))

    def wait_ok(v, t0, t1):
        a, b = ptr[v], ptr[v + 1]
        return bool(np.any((lo[a:b] <= t0) & (t1 <= hi[a:b])))

    seen = set()
    heap = [(heuristic[start], 0, start)]
    expansions = 0
    while heap:
        f, k, u = heapq.heappop(heap)
        if (u, k) in seen:
            continue
        seen.add((u, k))
        expansions += 1
        t = k * dt
        if u == goal and hi[ptr[u + 1] - 1] == INF and lo[ptr[u + 1] - 1] <= t:
            return t, expansions
        if k + 1 <= n_steps and wait_ok(u, t, t + dt):
            heapq.heappush(heap, ((k + 1) * dt + heuristic[u], k + 1, u))
        for j in range(qg.indptr[u], qg.indptr[u + 1]):
            v, e = int(qg.indices[j]), int(qg.edge_of[j])
            tau = float(durations[e])
            ulo, uhi = edges.unsafe(e, bool(qg.edges[e, 0] == u), t, t)
            if np.any((ulo <= t) & (t < uhi)):
                continue
            kk = int(math.ceil((t + tau) / dt - 1e-9))
            if kk > n_steps or not safe_at(v, t + tau) or not wait_ok(v, t + tau, kk * dt):
                continue
            heapq.heappush(heap, (kk * dt + heuristic[v], kk, v))
    return None, expansions


def bench_sipp():
    print("\n== sipp: paper-size case (1000 nodes, one moving obstacle, horizon 40 s, step 0.05 s)")
    sc = paper_floor("{name: r, shape: {regular: {sides: 8, radius: 0.2}}, start: [1, 1, 0], goal: [9, 9, 0]}")
    r = sc.robots[0]
    verts = shape_vertices(r.shape)
    world = static_world(sc)
    rm = build_roadmap(world, verts, sc.planner, rotation=False, heading=0.0, key="b")
    qg = attach(rm, world, verts, sc.planner, np.array([r.start, r.goal]))
    s, g = map(int, qg.query_nodes)
    durations = edge_times(qg.nodes, qg.edges, r.speed, r.turn_rate)
    heuristic = lower_bounds(qg.indptr, qg.indices, durations[qg.edge_of], g)  # as the planner does
    ob = sc.dynamic_obstacles[0]

    def intervals_and_search():
        obstacles = ObstacleSet(sc.time.horizon, sc.time.step)
        obstacles.add(Body(ob.name, shape_vertices(ob.shape), from_spec(ob.motion, ob.scale)))
        # as the planner does it: node intervals and edge checks on demand, as the search reaches them
        t0 = time.perf_counter()
        h = lower_bounds(qg.indptr, qg.indices, durations[qg.edge_of], g)
        lazy = LazyNodeIntervals(obstacles, verts, qg.nodes, sc.planner.margin)
        es = EdgeSafety(obstacles, verts, qg.nodes, qg.edges, durations, sc.planner.margin, sc.time.step)
        t1 = time.perf_counter()
        res = sipp(SearchProblem(qg.indptr, qg.indices, qg.edge_of, durations, qg.edges[:, 0], None, None, None,
                                 per_traversal(es.unsafe_many), h, s, g, horizon=sc.time.horizon, intervals=lazy.csr,
                                 known_edges=es.known_for_all_times(2 * len(qg.edges))))
        t2 = time.perf_counter()
        return t1 - t0, t2 - t1, res, obstacles, es

    runs = [intervals_and_search() for _ in range(3)]
    iv_s = min(x[0] for x in runs)
    se_s = min(x[1] for x in runs)
    res = runs[0][2]
    print(f"heuristic + set-up {iv_s * 1000:.1f} ms + search {se_s * 1000:.1f} ms (node intervals and edge checks on demand) = "
          f"{(iv_s + se_s) * 1000:.1f} ms (target <= 20 ms); arrival {res.arrival:.3f} s, {res.expansions} expansions")
    _, _, _, obstacles, es = runs[-1]
    ivs = node_intervals(obstacles, verts, qg.nodes, sc.planner.margin)  # every node, for both baselines
    t = time.perf_counter()
    sipp_res = sipp(SearchProblem(qg.indptr, qg.indices, qg.edge_of, durations, qg.edges[:, 0], ivs.ptr, ivs.lo,
                                  ivs.hi, per_traversal(es.unsafe_many), heuristic, s, g, horizon=sc.time.horizon))
    sipp_s = time.perf_counter() - t
    t = time.perf_counter()
    st_arr, st_exp = spacetime_astar(qg, durations, ivs, es, heuristic, s, g, sc.time.step, sc.time.horizon)
    st_s = time.perf_counter() - t
    print(f"{'search (all intervals known, edge checks cached)':<30} {'arrival s':>10} {'expansions':>11} {'seconds':>9}")
    print(f"{'SIPP':<30} {sipp_res.arrival:10.3f} {sipp_res.expansions:11d} {sipp_s:9.4f}")
    print(f"{'space-time A*, dt = step':<30} {st_arr if st_arr is not None else float('nan'):10.3f} {st_exp:11d} {st_s:9.4f}")
    print(f"ratio SIPP / space-time A*: time {sipp_s / st_s:.3f}, expansions {sipp_res.expansions / st_exp:.4f}")
    _one_robot_moves()


def _one_robot_moves():
    """The same robot through the planner, with roadmap moves and with straight moves (fastest of 5, interleaved)."""
    robot = "{name: r, shape: {regular: {sides: 8, radius: 0.2}}, start: [1, 1, 0], goal: [9, 9, 0]}"
    best = {}
    with tempfile.TemporaryDirectory() as tmp:
        cache = RoadmapCache(Path(tmp))
        for _ in range(5):
            for moves in MOVES:
                r = plan_scenario(paper_floor(robot, moves), cache).robots[0]
                work = (r.stats["intervals_s"] + r.stats["search_s"], r.stats["attach_s"], r.arrival)
                best[moves] = min(best.get(moves, work), work)
    print(f"{'through the planner':<30} {'arrival s':>10} {'attach ms':>10} {'intervals + search ms':>22}")
    for moves in MOVES:
        work, attach_s, arrival = best[moves]
        print(f"{'moves: ' + moves:<30} {arrival:10.3f} {1e3 * attach_s:10.1f} {1e3 * work:22.1f}")
    ratio = best["any-angle"][0] / best["roadmap"][0]
    print(f"ratio any-angle / roadmap: intervals + search {ratio:.2f} (#20's target <= 2)")


MOVES = ("roadmap", "any-angle")  # planner.moves the fleet benches compare, interleaved


@contextlib.contextmanager
def _roadmap_cpu():
    """CPU seconds spent building roadmaps inside the block: ``got[0]`` (the planner times them by the wall)."""
    import swarmplan_cli.roadmap.specs as specs

    got, build = [0.0], specs.build_roadmap

    def timed(*args, **kwargs):
        t = time.process_time()
        try:
            return build(*args, **kwargs)
        finally:
            got[0] += time.process_time() - t

    specs.build_roadmap = timed
    try:
        yield got
    finally:
        specs.build_roadmap = build


def _planned(sc: Scenario):
    """``(fleet plan, wall s, CPU s less the roadmap's)`` of one plan of ``sc`` (no roadmap cache)."""
    with _roadmap_cpu() as roadmap_cpu:
        t, c = time.perf_counter(), time.process_time()
        fleet = plan_scenario(sc, None)
        total, cpu = time.perf_counter() - t, time.process_time() - c
    return fleet, total, cpu - roadmap_cpu[0]


def hall(n: int, samples: int = 2000, moves: str = "any-angle") -> Scenario:
    """N octagon robots crossing a 20 m x 20 m hall with racks and two circling carts."""
    racks = []
    k = 0
    for x in (5.0, 10.0, 15.0):
        for y in (5.0, 10.0, 15.0):
            racks.append(f"  - {{name: rack{k}, shape: {{rectangle: {{width: 2.4, height: 0.8}}}}, pose: [{x}, {y}, 0]}}")
            k += 1
    robots = []
    rows = int(math.ceil(n / 4))  # two columns of starts on each side wall, goals mirrored
    columns = (0.6, 1.3, 19.4, 18.7)
    for i in range(n):
        row, col = divmod(i, 4)
        sx = columns[col]
        y = 0.6 + 18.8 * (row + 0.5) / rows
        gx, gy = 20.0 - sx, 20.0 - y
        robots.append(f"  - {{name: r{i:03d}, shape: {{regular: {{sides: 8, radius: 0.2}}}}, start: [{sx}, {y:.3f}, 0], goal: [{gx}, {gy:.3f}, 0]}}")
    text = f"""
version: 1
name: hall-{n}
floor: {{width: 20.0, height: 20.0}}
time: {{horizon: 90.0, step: 0.1}}
planner: {{samples: {samples}, min_edges: 6, dilation: 0.05, seed: 1, moves: {moves}}}
static_obstacles:
{chr(10).join(racks)}
dynamic_obstacles:
  - name: cart-west
    shape: {{rectangle: {{width: 1.2, height: 0.5}}}}
    motion: {{circle: {{center: [7.5, 10.0], radius: 2.5, period: 20.0}}}}
  - name: cart-east
    shape: {{rectangle: {{width: 1.2, height: 0.5}}}}
    motion: {{circle: {{center: [12.5, 10.0], radius: 2.5, period: 20.0, clockwise: true}}}}
robots:
{chr(10).join(robots)}
"""
    return parse_scenario(text, f"hall-{n}.yaml")


def yard(n: int, moves: str = "any-angle") -> Scenario:
    """N octagon robots spread over a yard, one 4 m x 4 m cell each (10 across), each crossing its own cell.

    No carts: a cart circling through the yard would cross some goals, which then cannot be parked on.
    """
    cols = 10
    rows = max(10, int(math.ceil(n / cols)))  # the same 40 m x 40 m yard for every N up to 100
    width, height = 4.0 * cols, 4.0 * rows
    robots = []
    for i in range(n):
        r, c = divmod(i, cols)
        x0, y0 = 4.0 * c, 4.0 * r
        robots.append(f"  - {{name: r{i:03d}, shape: {{regular: {{sides: 8, radius: 0.2}}}}, start: [{x0 + 0.8}, {y0 + 0.8}, 0], "
                      f"goal: [{x0 + 3.2}, {y0 + 3.2}, 0]}}")
    text = f"""
version: 1
name: yard-{n}
floor: {{width: {width}, height: {height}}}
time: {{horizon: 60.0, step: 0.1}}
planner: {{samples: {int(30 * width * height / 16)}, min_edges: 6, dilation: 0.05, seed: 1, moves: {moves}}}
robots:
{chr(10).join(robots)}
"""
    return parse_scenario(text, f"yard-{n}.yaml")


def bench_spread(sizes, repeat: int = 1):
    print("\n== fleet, spread out: octagon robots each crossing its own 4 m x 4 m cell of a 40 m x 40 m yard, 3000 samples")
    print(f"{'N':>4} {'moves':>9} {'total s':>8} {'s/robot':>8} {'solved':>7} {'first 10% s/robot':>18}"
          f" {'last 10% s/robot':>17} {'flowtime':>9} {'cpu s/robot':>11}")
    for n in sizes:
        per_robot = {}
        for _ in range(repeat):
            for moves in MOVES:  # interleaved: the machine's load touches both alike
                fleet, total, cpu = _planned(yard(n, moves))
                per = [r.stats.get("attach_s", 0) + r.stats.get("intervals_s", 0) + r.stats.get("search_s", 0)
                       for r in fleet.robots]
                k = max(1, n // 10)
                flow = sum(r.arrival for r in fleet.robots if r.solved)
                _keep_fastest(per_robot, moves, (total / n, flow, cpu / n))
                print(f"{n:4d} {moves:>9} {total:8.2f} {total / n:8.3f} {sum(r.solved for r in fleet.robots):4d}/{n:<3d}"
                      f" {sum(per[:k]) / k:18.3f} {sum(per[-k:]) / k:17.3f} {flow:9.1f} {cpu / n:11.4f}", flush=True)
        _ratio_line(per_robot)
    print("planning robot k looks only at what comes near it: s/robot should not grow with N")


def bench_fleet(sizes, repeat: int = 1):
    print("\n== fleet: octagon robots crossing a 20 m x 20 m hall, racks, two circling carts, 2000 samples")
    print(f"{'N':>4} {'moves':>9} {'total s':>8} {'s/robot':>8} {'solved':>7} {'attempts':>8} {'searches':>8}"
          f" {'s/search':>8} {'makespan':>9} {'flowtime':>9} {'exp/robot':>9} {'ms/exp':>7} {'exp last 10%':>12}"
          f" {'roadmap s':>9} {'plan s/robot':>12} {'first 10%':>9} {'last 10%':>8} {'cpu s/robot':>11}")
    for n in sizes:
        per_robot = {}
        for _ in range(repeat):
            for moves in MOVES:  # interleaved: the load touches both alike
                _keep_fastest(per_robot, moves, _fleet_row(n, moves))
        _ratio_line(per_robot)
    print("targets: 50 robots <= 30 s, 100 <= 90 s, all solved, s/robot nearly flat")
    print("plan s/robot: (total - roadmap) / N; first/last 10%: attach + intervals + search s per robot of the first"
          " and the last tenth of the planned order; cpu s/robot: CPU s less the roadmap's, per robot")
    print("searches: robots planned over all attempts (a re-ordering plans again from the robot it moves);"
          " exp/robot: SIPP expansions per robot of the plan kept (later robots wait and detour around earlier ones"
          " in this hall); ms/exp: search time per expansion, edge checks included")


def _fleet_row(n: int, moves: str) -> tuple:
    """Plan the hall of ``n`` robots with ``planner.moves``; print its row; ``(plan s/robot, flowtime, cpu s/robot)``."""
    fleet, total, cpu = _planned(hall(n, moves=moves))
    solved = sum(r.solved for r in fleet.robots)
    arr = [r.arrival for r in fleet.robots if r.solved]
    ms = max(arr) if arr else float("nan")
    exps = [r.stats.get("expansions", 0) for r in fleet.robots]
    search_s = sum(r.stats.get("search_s", 0.0) for r in fleet.robots)
    tail = exps[-max(1, n // 10):]
    per = [r.stats.get("attach_s", 0) + r.stats.get("intervals_s", 0) + r.stats.get("search_s", 0) for r in fleet.robots]
    k = max(1, n // 10)
    roadmap_s = fleet.timing.get("roadmap_s", 0.0)
    print(f"{n:4d} {moves:>9} {total:8.2f} {total / n:8.3f} {solved:4d}/{n:<3d} {fleet.attempts:8d} {fleet.searches:8d}"
          f" {total / max(fleet.searches, 1):8.3f} {ms:9.2f} {sum(arr):9.1f}"
          f" {sum(exps) / n:9.0f} {1e3 * search_s / max(sum(exps), 1):7.2f} {sum(tail) / len(tail):12.0f}"
          f" {roadmap_s:9.2f} {(total - roadmap_s) / n:12.3f} {sum(per[:k]) / k:9.3f} {sum(per[-k:]) / k:8.3f}"
          f" {cpu / n:11.4f}", flush=True)
    return (total - roadmap_s) / n, sum(arr), cpu / n


def _keep_fastest(per_robot: dict, moves: str, row: tuple) -> None:
    """Keep ``(s/robot, flowtime, cpu s/robot)`` of ``moves``, each time the least of the runs so far."""
    old = per_robot.get(moves)
    per_robot[moves] = row if old is None else (min(old[0], row[0]), row[1], min(old[2], row[2]))


def _ratio_line(per_robot: dict) -> None:
    """Straight moves against roadmap moves, measured just before: per-robot cost and flowtime ratios."""
    if set(per_robot) == set(MOVES):
        (c_rm, f_rm, u_rm), (c_aa, f_aa, u_aa) = per_robot["roadmap"], per_robot["any-angle"]
        print(f"{'':4} {'ratio':>9}  any-angle / roadmap: s/robot {c_aa / c_rm:.2f} (#20's target <= 1.5),"
              f" cpu s/robot {u_aa / u_rm:.2f}, flowtime {f_aa / f_rm:.4f}")


def load_compiled() -> float:
    """Plan a tiny scenario once, so that the compiled loops are loaded before anything is timed; its seconds.

    Every planning process pays this once (about 0.5 s; compiling them, which `make install` does with
    bench/warm_up.py, takes about 18 s of CPU once).
    """
    t = time.perf_counter()
    sc = parse_scenario("""
version: 1
name: warm-up
floor: {width: 4.0, height: 4.0}
time: {horizon: 20.0, step: 0.1}
planner: {samples: 60, min_edges: 6, seed: 1}
dynamic_obstacles:
  - {name: cart, shape: {rectangle: {width: 0.4, height: 0.2}}, motion: {circle: {center: [2, 2], radius: 1.0, period: 8.0}}}
robots:
  - {name: r, shape: {regular: {sides: 8, radius: 0.15}}, start: [0.5, 0.5, 0], goal: [3.5, 3.5, 0]}
""", "warm-up.yaml")
    plan_scenario(sc, None)
    # two robots and nothing else moving: the second one's checks take the path without repeating bodies
    sc = parse_scenario("""
version: 1
name: warm-up-2
floor: {width: 4.0, height: 4.0}
time: {horizon: 20.0, step: 0.1}
planner: {samples: 60, min_edges: 6, seed: 1}
robots:
  - {name: a, shape: {regular: {sides: 8, radius: 0.15}}, start: [0.5, 0.5, 0], goal: [3.5, 3.5, 0]}
  - {name: b, shape: {regular: {sides: 8, radius: 0.15}}, start: [3.5, 0.5, 0], goal: [0.5, 3.5, 0]}
""", "warm-up-2.yaml")
    plan_scenario(sc, None)
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", default="roadmap,sipp,fleet,spread")
    ap.add_argument("--fleet-sizes", default="10,25,50,100")
    ap.add_argument("--repeat", type=int, default=1, help="fleet benches: runs of each size and moves, interleaved")
    args = ap.parse_args()
    only = set(args.only.split(","))
    print(f"compiled loops loaded in {load_compiled():.2f} s (once per process, before any timing)")
    if "roadmap" in only:
        bench_roadmap()
    if "sipp" in only:
        bench_sipp()
    if "fleet" in only:
        bench_fleet([int(x) for x in args.fleet_sizes.split(",")], args.repeat)
    if "spread" in only:
        bench_spread([int(x) for x in args.fleet_sizes.split(",")], args.repeat)


if __name__ == "__main__":
    main()
