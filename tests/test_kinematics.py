"""Kinematics per robot: differential drive (turn, drive, turn), acceleration profiles, and their checks."""

from __future__ import annotations

import copy
import heapq
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from swarmplan_cli.check import validate_plan
from swarmplan_cli.cli import app
from swarmplan_cli.fleet import plan_scenario
from swarmplan_cli.fleet.kinematic import directed_times, kinematics_of
from swarmplan_cli.geometry import Kinematics, ROW_TOL, move_rows, move_times, shape_vertices
from swarmplan_cli.output import plan_document
from swarmplan_cli.roadmap import attach, get_roadmap, roadmap_specs, static_world
from swarmplan_cli.safety import Body, EdgeSafety, ObstacleSet, node_intervals
from swarmplan_cli.scenario import Scenario, from_spec

from helpers import write

CART = {"rectangle": {"width": 0.6, "height": 0.4}}


def cell(robot: dict, planner: dict | None = None, dynamic=(), horizon=60.0, floor=(8.0, 6.0)) -> dict:
    """A small cell with two posts and one robot."""
    return {
        "version": 1, "name": "kin", "floor": {"width": floor[0], "height": floor[1]},
        "time": {"horizon": horizon, "step": 0.05},
        "planner": {"samples": 250, "min_edges": 6, "dilation": 0.05, "seed": 3, **(planner or {})},
        "static_obstacles": [
            {"name": "post-a", "shape": {"rectangle": {"width": 0.8, "height": 2.0}}, "pose": [3.0, 2.0, 0]},
            {"name": "post-b", "shape": {"rectangle": {"width": 0.8, "height": 2.0}}, "pose": [5.5, 4.2, 0]},
        ],
        "dynamic_obstacles": list(dynamic),
        "robots": [robot],
    }


def cart(**extra) -> dict:
    return {"name": "c", "shape": CART, "start": [1.0, 1.0, 0], "goal": [7.0, 5.0, 90], "rotation": True,
            "turn_rate": 90.0, **extra}


def planned(data: dict, tmp_path):
    """Plan, write plan.json's document and validate it: every plan a test makes is checked."""
    sc = Scenario.model_validate(data)
    fleet = plan_scenario(sc, None)
    (tmp_path / "s.yaml").write_text("x")
    doc = plan_document(sc, tmp_path / "s.yaml", fleet)
    report = validate_plan(sc, doc)
    assert report.ok, [str(v) for v in report.violations]
    return sc, fleet, doc


def dense(rows, dt=1e-3):
    """The rows interpolated every ``dt`` seconds (and at every row)."""
    rows = np.asarray(rows, dtype=float)
    t = np.union1d(np.arange(rows[0, 0], rows[-1, 0], dt), rows[:, 0])
    return np.column_stack([t] + [np.interp(t, rows[:, 0], rows[:, k]) for k in (1, 2, 3)])


def assert_never_sideways(rows, reverse=False):
    """Densely sampled, every step that translates keeps the heading and moves along it."""
    s = dense(rows)
    d = np.diff(s[:, 1:3], axis=0)
    moving = np.hypot(d[:, 0], d[:, 1]) > 1e-9
    h = np.radians(s[:-1, 3])
    side = -d[:, 0] * np.sin(h) + d[:, 1] * np.cos(h)
    along = d[:, 0] * np.cos(h) + d[:, 1] * np.sin(h)
    assert np.all(np.abs(side[moving]) <= 1e-9 + 1e-9 * np.abs(along[moving]))
    assert np.all(np.abs(np.diff(s[:, 3])[moving]) <= 1e-9)
    if not reverse:
        assert np.all(along[moving] > 0)
    assert np.count_nonzero(moving) > 0


# --- the profile ---------------------------------------------------------------------------------------------

def test_trapezoid_and_triangle_times():
    kin = Kinematics(1.0, 90.0, acceleration=0.5, angular_acceleration=180.0)
    a = np.zeros((3, 3))
    b = np.array([[3.0, 0, 0], [0.5, 0, 0], [0, 0, 90.0]])
    # 3 m: 2 s up to 1 m/s (1 m), 1 m cruising, 2 s down; 0.5 m: triangle, 2 * sqrt(0.5 / 0.5) s; 90 deg: 0.5 + 1 s
    np.testing.assert_allclose(move_times(a, b, kin), [5.0, 2.0, 1.5])
    np.testing.assert_allclose(move_times(a, b, Kinematics(1.0, 90.0)), [3.0, 0.5, 1.0])


def test_differential_turns_drives_turns():
    kin = Kinematics(1.0, 90.0, differential=True)
    ptr, t, p = move_rows(np.array([[0.0, 0, 0]]), np.array([[0.0, 2, 0]]), kin)
    np.testing.assert_allclose(t, [0, 1, 3, 4])
    np.testing.assert_allclose(p, [[0, 0, 0], [0, 0, 90], [0, 2, 90], [0, 2, 0]], atol=1e-12)
    back = Kinematics(1.0, 90.0, differential=True, reverse=True)
    # backward along the heading: 1 s turn of 90 deg either way, but reverse on a straight line needs no turn
    assert move_times(np.array([[0.0, 0, 0]]), np.array([[-2.0, 0, 0]]), back)[0] == pytest.approx(2.0)
    assert move_times(np.array([[0.0, 0, 0]]), np.array([[-2.0, 0, 0]]), kin)[0] == pytest.approx(6.0)


@pytest.mark.parametrize("kin", [
    Kinematics(1.2, 60.0, acceleration=0.4, angular_acceleration=50.0, radius=0.9),
    Kinematics(0.8, 120.0, differential=True, acceleration=2.0, angular_acceleration=400.0, radius=0.5),
    Kinematics(1.0, 90.0, acceleration=0.3, radius=0.6),
])
def test_rows_are_within_tolerance_of_the_profile(kin, monkeypatch):
    """Straight interpolation between a move's rows is within ROW_TOL of the profile at every instant, for every
    point of the footprint (heading errors count at the footprint's radius); speeds and rates stay within limits."""
    from swarmplan_cli.geometry import moves

    rng = np.random.default_rng(4)
    a = np.column_stack([rng.uniform(0, 5, 20), rng.uniform(0, 5, 20), rng.uniform(-180, 180, 20)])
    b = np.column_stack([rng.uniform(0, 5, 20), rng.uniform(0, 5, 20), rng.uniform(-180, 180, 20)])
    ptr, t, p = move_rows(a, b, kin)
    monkeypatch.setattr(moves, "SAMPLE_TOL", 1e-7)  # rows this close stand for the exact profile
    fptr, ft, fp = move_rows(a, b, kin)
    for i in range(len(a)):
        rows = np.column_stack([t[ptr[i]:ptr[i + 1]], p[ptr[i]:ptr[i + 1]]])
        fine = np.column_stack([ft[fptr[i]:fptr[i + 1]], fp[fptr[i]:fptr[i + 1]]])
        assert rows[-1, 0] == pytest.approx(fine[-1, 0]) and rows[-1, 0] == pytest.approx(
            move_times(a[i:i + 1], b[i:i + 1], kin)[0])
        ts = np.linspace(0, rows[-1, 0], 4001)
        at = lambda r, k: np.interp(ts, r[:, 0], r[:, k])  # noqa: E731
        err = np.hypot(at(rows, 1) - at(fine, 1), at(rows, 2) - at(fine, 2))
        err += kin.radius * np.radians(np.abs(at(rows, 3) - at(fine, 3)))
        assert np.max(err) <= ROW_TOL + 1e-6
        vel = np.diff(rows[:, 1:3], axis=0) / np.diff(rows[:, 0])[:, None]
        assert np.all(np.hypot(vel[:, 0], vel[:, 1]) <= kin.speed * (1 + 1e-9))
        assert np.all(np.abs(np.diff(rows[:, 3]) / np.diff(rows[:, 0])) <= kin.turn_rate * (1 + 1e-9))


def test_rows_follow_the_analytic_profile():
    """Against the closed form of a trapezoid: 6 m at 1 m/s, 0.5 m/s^2."""
    kin = Kinematics(1.0, 90.0, acceleration=0.5, radius=0.5)
    ptr, t, p = move_rows(np.array([[0.0, 0, 0]]), np.array([[6.0, 0, 0]]), kin)
    ts = np.linspace(0, 8.0, 8001)
    exact = np.where(ts < 2, 0.25 * ts ** 2, np.where(ts > 6, 6 - 0.25 * (8 - ts) ** 2, 1 + (ts - 2)))
    assert t[-1] == pytest.approx(8.0)
    assert np.max(np.abs(np.interp(ts, t, p[:, 0]) - exact)) <= ROW_TOL


# --- plans ---------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("planner", [
    {},  # PRM with any-angle straight moves
    {"moves": "roadmap"},  # PRM edges only
    {"roadmap": {"lattice": {"connect": 8}}, "resolution": {"translation": 0.05, "rotation": 5.0}},
    {"roadmap": {"lattice": {"connect": 16, "cell": 0.5}}, "moves": "any-angle"},
])
def test_differential_never_moves_sideways(planner, tmp_path):
    sc, fleet, doc = planned(cell(cart(kinematics="differential"), planner), tmp_path)
    r = fleet.robots[0]
    assert r.solved
    assert_never_sideways(r.trajectory)


def test_differential_with_reverse_may_back_up(tmp_path):
    robot = cart(kinematics="differential", reverse=True, start=[7.0, 1.0, 0], goal=[1.2, 1.0, 0])
    sc, fleet, doc = planned(cell(robot, {"moves": "any-angle"}), tmp_path)
    assert_never_sideways(fleet.robots[0].trajectory, reverse=True)
    forward_only = cell(cart(kinematics="differential", start=[7.0, 1.0, 0], goal=[1.2, 1.0, 0]))
    _, fleet2, _ = planned(forward_only, tmp_path)
    # backing straight up the aisle beats turning round twice
    assert fleet.robots[0].arrival < fleet2.robots[0].arrival - 1.0


@pytest.mark.parametrize("kinematics", ["holonomic", "differential"])
def test_accelerated_plans_keep_their_limits(kinematics, tmp_path):
    robot = cart(kinematics=kinematics, acceleration=0.8, angular_acceleration=120.0)
    sc, fleet, doc = planned(cell(robot), tmp_path)
    rows = np.asarray(fleet.robots[0].trajectory)
    dt = np.diff(rows[:, 0])
    v = np.hypot(*np.diff(rows[:, 1:3], axis=0).T) / np.where(dt > 0, dt, 1)
    assert np.all(v <= 1.0 * (1 + 1e-9))
    assert fleet.robots[0].solved
    # the validator's acceleration rule is what holds them: a plan with instant speed breaks it
    instant = planned(cell(cart(kinematics=kinematics)), tmp_path)[2]
    report = validate_plan(sc, instant)
    assert any(v.kind == "acceleration" for v in report.violations)


def test_validator_finds_sideways_motion(tmp_path):
    """A holonomic plan (it drives sideways) checked against the differential robot's scenario."""
    holo = planned(cell(cart()), tmp_path)[2]
    sc = Scenario.model_validate(cell(cart(kinematics="differential")))
    report = validate_plan(sc, holo)
    assert any(v.kind == "heading" for v in report.violations)


def _retimed(rows, kin):
    """The instant-speed rows driven with ``kin``'s profile, one move after another, without waiting."""
    out = [list(rows[0])]
    for prev, row in zip(rows[:-1], rows[1:]):
        if np.allclose(prev[1:], row[1:]):
            continue
        _, t, p = move_rows(np.array([out[-1][1:]]), np.array([row[1:]]), kin)
        out += [[out[-1][0] + tk, *pk] for tk, pk in zip(t[1:], p[1:].tolist())]
    return out


def test_acceleration_changes_which_crossing_is_safe(tmp_path):
    """Instant speed clears a crossing cart; the same path with acceleration would meet it: the planner avoids it."""
    crossing = {"name": "crosser", "shape": {"rectangle": {"width": 0.4, "height": 0.4}}, "motion": {"waypoints": [
        {"t": 0.0, "pose": [4.5, 5.6, 0]}, {"t": 3.6, "pose": [4.5, 5.6, 0]}, {"t": 5.6, "pose": [4.5, -0.6, 0]}]}}
    base = {"name": "c", "shape": {"regular": {"sides": 8, "radius": 0.3}}, "start": [0.5, 0.6, 0],
            "goal": [7.5, 0.6, 0]}
    open_floor = lambda robot: {**cell(robot, {"moves": "any-angle"}, [crossing]), "static_obstacles": []}  # noqa: E731
    sc_i, fleet_i, doc_i = planned(open_floor(base), tmp_path)
    assert fleet_i.robots[0].wait_time == 0.0  # straight through, ahead of the cart
    fast = dict(base, acceleration=0.5)
    sc_a, fleet_a, doc_a = planned(open_floor(fast), tmp_path)
    naive = copy.deepcopy(doc_i)
    naive["robots"][0]["trajectory"] = _retimed(fleet_i.robots[0].trajectory, kinematics_of(sc_a.robots[0]))
    naive["robots"][0]["arrival_time"] = naive["robots"][0]["trajectory"][-1][0]
    naive["makespan"] = naive["sum_of_arrival_times"] = naive["robots"][0]["arrival_time"]
    report = validate_plan(sc_a, naive)
    assert any(v.kind == "dynamic" for v in report.violations), [str(v) for v in report.violations]
    assert fleet_a.robots[0].solved and fleet_a.robots[0].wait_time > 0.0  # it lets the cart pass first


# --- optimality ----------------------------------------------------------------------------------------------

def brute_force(sc, dt=0.05):
    """Dijkstra over (node, time step) with the robot's own move times both ways; waits of dt."""
    world = static_world(sc)
    spec = roadmap_specs(sc)[0]
    robot = sc.robots[0]
    rm = get_roadmap(spec, world, sc.planner, None)[0]
    verts = shape_vertices(robot.shape)
    kin = kinematics_of(robot)
    obstacles = ObstacleSet(sc.time.horizon, sc.time.step)
    for ob in sc.dynamic_obstacles:
        obstacles.add(Body(ob.name, shape_vertices(ob.shape), from_spec(ob.motion, ob.scale)))
    qg = attach(rm, world, verts, sc.planner, np.stack([np.asarray(robot.start, float), np.asarray(robot.goal, float)]))
    fwd, back = directed_times(qg.nodes, qg.edges, kin, world, verts, sc.planner, rm)
    ivs = node_intervals(obstacles, verts, qg.nodes, 0.0)
    es = EdgeSafety(obstacles, verts, qg.nodes, qg.edges, fwd, 0.0, sc.time.step, kinematics=kin)
    s, g = int(qg.query_nodes[0]), int(qg.query_nodes[1])
    steps = int(sc.time.horizon / dt)

    def interval(v, t):
        return next(((a, b) for a, b in ivs.of(v) if a - 1e-9 <= t <= b + 1e-9), None)

    heap, seen = [(0.0, 0, s)], set()
    while heap:
        t, k, u = heapq.heappop(heap)
        if (u, k) in seen:
            continue
        seen.add((u, k))
        iv = interval(u, t)
        if iv is None:
            continue
        if u == g and iv[1] == math.inf:
            return t
        if (k + 1) * dt <= iv[1] and k + 1 <= steps:
            heapq.heappush(heap, ((k + 1) * dt, k + 1, u))
        for j in range(qg.indptr[u], qg.indptr[u + 1]):
            v, e = int(qg.indices[j]), int(qg.edge_of[j])
            forward = bool(qg.edges[e, 0] == u)
            tau = fwd[e] if forward else back[e]
            if not np.isfinite(tau):
                continue
            lo, hi = es.unsafe(e, forward, 0.0, sc.time.horizon)
            if np.any((lo <= t) & (t < hi)):
                continue
            kk = int(math.ceil((t + tau) / dt - 1e-9))
            viv = interval(v, t + tau)
            if viv is None or kk * dt > viv[1] or kk > steps:
                continue
            heapq.heappush(heap, (kk * dt, kk, v))
    return None


@pytest.mark.parametrize("seed", [1, 2])
@pytest.mark.parametrize("extra", [{"kinematics": "differential"},
                                   {"kinematics": "differential", "acceleration": 1.0, "angular_acceleration": 180.0},
                                   {"acceleration": 0.7}])
def test_search_matches_brute_force(seed, extra, tmp_path):
    rng = np.random.default_rng(seed)
    cart_ob = {"name": "cart", "shape": {"rectangle": {"width": 0.8, "height": 0.3}},
               "motion": {"circle": {"center": [4.0, 3.0], "radius": float(rng.uniform(0.8, 1.4)),
                                     "period": float(rng.uniform(6.0, 12.0)), "phase": float(rng.uniform(0, 360))}}}
    robot = {"name": "r", "shape": {"regular": {"sides": 8, "radius": 0.25}}, "start": [0.6, 0.6, 0],
             "goal": [7.4, 5.4, 90], "rotation": True, "turn_rate": 120.0, **extra}
    data = cell(robot, {"samples": 60, "min_edges": 5, "moves": "roadmap", "seed": seed}, [cart_ob], horizon=60.0)
    data["static_obstacles"] = data["static_obstacles"][:1]
    sc, fleet, _ = planned(data, tmp_path)
    best = brute_force(sc)
    r = fleet.robots[0]
    if best is None:
        assert not r.solved
        return
    assert r.solved
    assert r.arrival <= best + 1e-6
    assert best - r.arrival <= 0.05 * (len(r.trajectory) + 3)


@pytest.mark.parametrize("extra", [{"kinematics": "differential", "acceleration": 0.4, "angular_acceleration": 90.0},
                                   {"acceleration": 0.5, "rotation": False}], ids=["differential", "holonomic"])
def test_a_robot_that_stops_at_every_vertex_gets_long_straight_moves(extra, tmp_path, monkeypatch):
    """An accelerated robot pays a ramp at every vertex: round a column, with the straight moves between all
    nodes of its static paths it needs few (a new user's case: 39.35 s without them, 17.16 s with), and the plan
    is valid."""
    import swarmplan_cli.fleet.graph as graph

    robot = {"name": "dd", "shape": {"rectangle": {"width": 0.9, "height": 0.6}}, "start": [1.0, 3.0, 0],
             "goal": [9.0, 3.0, 0], "rotation": True, "turn_rate": 90.0, **extra}
    data = cell(robot, {"samples": 700, "seed": 2}, floor=(10.0, 6.0))
    data["static_obstacles"] = [{"name": "column", "shape": {"regular": {"sides": 6, "radius": 0.8}},
                                 "pose": [5.0, 3.0, 0]}]
    (tmp_path / "long").mkdir()
    _, fleet, _ = planned(data, tmp_path / "long")
    monkeypatch.setattr(graph, "CHAIN_MOVES", False)
    _, short, _ = planned(data, tmp_path)
    fast, slow = fleet.robots[0], short.robots[0]
    assert fast.solved and slow.solved
    assert fast.arrival < 0.8 * slow.arrival
    # a move of length L from rest to rest takes at least L / speed + speed / acceleration when L is long, or
    # 2 sqrt(L / acceleration): the plan's moves are few and long
    speed, acc = 1.0, extra["acceleration"]
    assert fast.arrival < 8.0 / speed + 4 * speed / acc  # at most a few moves' ramps


# --- input ---------------------------------------------------------------------------------------------------

def test_differential_without_rotation_is_an_input_error(tmp_path):
    data = cell(cart(kinematics="differential", rotation=False, goal=[7.0, 5.0, 0]))
    result = CliRunner().invoke(app, ["run", str(write(tmp_path, data)), "--out", str(tmp_path / "o"), "--no-pictures"])
    assert result.exit_code == 2
    assert "robots[0].kinematics" in result.output and "rotation: true" in result.output


def test_reverse_needs_differential(tmp_path):
    data = cell(cart(reverse=True))
    result = CliRunner().invoke(app, ["run", str(write(tmp_path, data)), "--out", str(tmp_path / "o"), "--no-pictures"])
    assert result.exit_code == 2
    assert "robots[0].reverse" in result.output
