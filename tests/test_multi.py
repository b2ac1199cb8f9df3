"""Fleets: prioritized planning, parked and unplanned robots as obstacles, re-ordering."""

import copy

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmplan_cli.output import plan_document
from swarmplan_cli.fleet import plan_scenario
from swarmplan_cli.fleet.ordering import _next_order
from swarmplan_cli.scenario import Scenario
from swarmplan_cli.check import validate_plan

OCT = {"regular": {"sides": 8, "radius": 0.3}}

CORRIDOR = {
    "version": 1,
    "name": "corridor",
    "floor": {"width": 14.0, "height": 3.0},
    "time": {"horizon": 60.0, "step": 0.05},
    # priority planning's re-ordering and failures are the subject (fleet auto would plan a and b jointly)
    "planner": {"samples": 500, "min_edges": 8, "dilation": 0.05, "seed": 3, "fleet": "prioritized"},
    "static_obstacles": [
        {"name": "south", "shape": {"rectangle": {"width": 11.0, "height": 1.1}}, "pose": [5.5, 0.55, 0]},
        {"name": "north-west", "shape": {"rectangle": {"width": 7.5, "height": 1.1}}, "pose": [3.75, 2.45, 0]},
        {"name": "north-east", "shape": {"rectangle": {"width": 2.1, "height": 1.1}}, "pose": [9.95, 2.45, 0]},
        {"name": "bay-back", "shape": {"rectangle": {"width": 1.4, "height": 0.3}}, "pose": [8.2, 2.85, 0]},
    ],
    "robots": [
        {"name": "b", "shape": OCT, "start": [10.3, 1.5, 0], "goal": [0.5, 1.5, 0]},
        {"name": "a", "shape": OCT, "start": [0.5, 1.5, 0], "goal": [13.0, 1.5, 0]},
    ],
}


def plan(data, tmp_path=None):
    sc = Scenario.model_validate(data)
    fleet = plan_scenario(sc, None)
    path = (tmp_path or __import__("pathlib").Path("/tmp")) / "s.yaml"
    path.write_text("x")
    doc = plan_document(sc, path, fleet)
    report = validate_plan(sc, doc)
    # robots planned earlier do not avoid the starts of robots planned later, so the only
    # contacts a plan may have are with a robot that could not be planned, standing at its start
    failed = {r.name for r in fleet.robots if not r.solved}
    bad = [v for v in report.violations if not (v.kind == "robot" and {v.robot, v.other} & failed)]
    assert not bad, [str(v) for v in bad]
    if fleet.solved:
        assert report.ok
    return fleet, doc


def test_corridor_swap_is_solved_by_reordering(tmp_path):
    fleet, doc = plan(CORRIDOR, tmp_path)
    assert fleet.solved
    assert fleet.order == ["a", "b"] and fleet.attempts == 2
    assert [r["name"] for r in doc["robots"]] == ["a", "b"]
    b = next(r for r in fleet.robots if r.name == "b")
    assert b.wait_time > 0.5
    # b waits in the bay (its y leaves the lane) while a passes
    rows = np.asarray(b.trajectory)
    assert rows[:, 2].max() > 1.9


def test_right_order_needs_one_attempt(tmp_path):
    data = copy.deepcopy(CORRIDOR)
    data["robots"] = data["robots"][::-1]
    fleet, _ = plan(data, tmp_path)
    assert fleet.solved and fleet.attempts == 1


def test_explicit_priorities_are_kept_and_failure_reported(tmp_path):
    data = copy.deepcopy(CORRIDOR)
    data["robots"][0]["priority"] = 0
    data["robots"][1]["priority"] = 1
    fleet, doc = plan(data, tmp_path)
    assert not fleet.solved and fleet.order == ["b", "a"]
    a = doc["robots"][1]
    assert a["name"] == "a" and not a["solved"] and a["reason"]
    assert doc["makespan"] is None and doc["solved"] is False


def test_unplanned_robot_is_an_obstacle_at_its_start(tmp_path):
    data = copy.deepcopy(CORRIDOR)
    data["planner"]["reorder_attempts"] = 0
    data["robots"].append({"name": "c", "shape": OCT, "start": [12.0, 2.4, 0], "goal": [13.0, 0.6, 0]})
    fleet, doc = plan(data, tmp_path)  # validation covers c against the robot stuck at its start
    assert [r.solved for r in fleet.robots] == [True, False, True]


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10**6))
def test_random_fleets_are_valid(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 5))
    obstacles = []
    for k in range(int(rng.integers(0, 4))):
        obstacles.append({"name": f"o{k}", "shape": {"rectangle": {"width": float(rng.uniform(0.5, 2)), "height": float(rng.uniform(0.5, 2))}},
                          "pose": [float(rng.uniform(2, 6)), float(rng.uniform(2, 6)), float(rng.uniform(0, 90))]})
    data = {
        "version": 1, "name": "r", "floor": {"width": 8.0, "height": 8.0},
        "time": {"horizon": 30.0, "step": 0.1},
        "planner": {"samples": 150, "min_edges": 6, "seed": int(seed % 1000), "improve_attempts": int(rng.integers(0, 3))},
        "static_obstacles": obstacles,
        "dynamic_obstacles": [{"name": "cart", "shape": {"rectangle": {"width": 0.8, "height": 0.3}},
                               "motion": {"circle": {"center": [4, 4], "radius": float(rng.uniform(1, 3)), "period": float(rng.uniform(5, 15))}}}],
        "robots": [],
    }
    from swarmplan_cli.scenario import ScenarioError, parse_scenario
    import yaml

    corners = [(0.6, 0.6), (7.4, 7.4), (0.6, 7.4), (7.4, 0.6), (4.0, 0.6), (0.6, 4.0)]
    for i in range(n):
        s, g = corners[i], corners[(i + 3) % len(corners)]
        data["robots"].append({"name": f"r{i}", "shape": {"regular": {"sides": 6, "radius": 0.25}},
                               "start": [*s, 0], "goal": [*g, 0], "speed": float(rng.uniform(0.5, 1.5)),
                               "release": float(rng.choice([0.0, 1.5]))})
    try:
        parse_scenario(yaml.safe_dump(data), "random.yaml")
    except ScenarioError:
        return  # an obstacle landed on a start or goal: not a fleet case
    fleet, doc = plan(data)
    for r in doc["robots"]:
        if r["solved"]:
            assert r["arrival_time"] <= 30.0
            assert r["trajectory"][-1][1:3] == pytest.approx(next(x["goal"][:2] for x in data["robots"] if x["name"] == r["name"]))


@pytest.mark.parametrize("seed,imprint_from", [(1, 1), (2, 1), (3, 1), (4, 3), (5, 3), (6, 3)])
def test_imprinted_bodies_give_the_same_plans(seed, imprint_from, monkeypatch):
    """Projecting each planned robot onto the whole roadmap ahead (a fleet) or asking per search gives one plan."""
    from swarmplan_cli.safety import projections
    from swarmplan_cli.fleet import bodies

    rng = np.random.default_rng(seed)
    loop = [[0.0, 1.5, 1.5, 0.0], [4.0, 6.5, 1.5, 0.0], [8.0, 6.5, 6.5, 90.0], [12.0, 1.5, 1.5, 0.0]]
    data = {
        "version": 1, "name": "r", "floor": {"width": 8.0, "height": 8.0},
        "time": {"horizon": 30.0, "step": 0.1},
        "planner": {"samples": 160, "min_edges": 6, "seed": int(seed % 1000)},
        "dynamic_obstacles": [
            {"name": "cart", "shape": {"rectangle": {"width": 0.8, "height": 0.3}},
             "motion": {"circle": {"center": [4, 4], "radius": float(rng.uniform(1, 2.5)), "period": float(rng.uniform(5, 15))}}},
            {"name": "shuttle", "shape": {"rectangle": {"width": 0.5, "height": 0.3}},
             "motion": {"waypoints": [{"t": t, "pose": [x, y, th]} for t, x, y, th in loop], "repeat": True}},
        ],
        "robots": [],
    }
    corners = [(0.6, 0.6), (7.4, 7.4), (0.6, 7.4), (7.4, 0.6), (4.0, 0.6), (0.6, 4.0)]
    shape = {"regular": {"sides": 6, "radius": 0.25}} if seed % 2 else {"rectangle": {"width": 0.6, "height": 0.3}}
    for i in range(5):
        s, g = corners[i], corners[(i + 2) % len(corners)]
        data["robots"].append({"name": f"r{i}", "shape": shape, "start": [*s, 0], "goal": [*g, 0.0]})
    monkeypatch.setattr(bodies, "IMPRINT_FROM", 10**9)
    asked, _ = plan(data)
    monkeypatch.setattr(bodies, "IMPRINT_FROM", imprint_from)
    reads = []
    edge = projections.Imprints.edge
    monkeypatch.setattr(projections.Imprints, "edge", lambda self, *a: reads.append(1) or edge(self, *a))
    from swarmplan_cli.fleet import robot as planner
    sipp = planner.sipp
    # the search reads imprinted edges itself (known_edges), or asks for them
    monkeypatch.setattr(planner, "sipp", lambda p, *a: reads.append(p.known_edges is not None) or sipp(p, *a))
    imprinted, _ = plan(data)
    assert any(reads)  # the imprints were used
    assert [r.name for r in asked.robots] == [r.name for r in imprinted.robots]
    for a, b in zip(asked.robots, imprinted.robots):
        assert a.solved == b.solved
        assert np.allclose(np.asarray(a.trajectory), np.asarray(b.trajectory), atol=1e-9) if a.solved else True


def test_query_edges_are_matched_to_roadmap_edges_either_way():
    from swarmplan_cli.fleet import roadmap_edge_ids

    roadmap = np.array([[0, 1], [2, 1], [3, 0]])
    query = np.array([[0, 1], [1, 2], [0, 3], [1, 4], [2, 3]])
    ids, flip = roadmap_edge_ids(query, roadmap, 5)
    assert ids.tolist() == [0, 1, 2, -1, -1]
    assert flip.tolist() == [False, True, True, False, False]


@pytest.mark.parametrize("name,imprint_from", [("paper-case-4", 1), ("pickup-and-deliver", 1), ("pickup-and-deliver", 2),
                                               ("loaded-detour", 1), ("paper-case-1", 1)])
def test_shipped_scenarios_plan_the_same_with_imprints(name, imprint_from, monkeypatch):
    """Legs with footprint changes, a growing obstacle, a circling cart: imprints change nothing."""
    from pathlib import Path

    from swarmplan_cli.fleet import bodies
    from swarmplan_cli.scenario import load_scenario

    sc = load_scenario(Path(__file__).parent.parent / "scenarios" / f"{name}.yaml")
    monkeypatch.setattr(bodies, "IMPRINT_FROM", 10**9)
    asked = plan_scenario(sc, None)
    monkeypatch.setattr(bodies, "IMPRINT_FROM", imprint_from)
    imprinted = plan_scenario(sc, None)
    for a, b in zip(asked.robots, imprinted.robots):
        assert (a.name, a.solved) == (b.name, b.solved)
        assert np.allclose(np.asarray(a.trajectory), np.asarray(b.trajectory), atol=1e-9)


def test_a_fleet_on_a_roadmap_without_edges_is_planned():
    """Imprints of a roadmap with no edges: the robots drive straight from start to goal."""
    robots = [{"name": f"r{i}", "shape": {"regular": {"sides": 6, "radius": 0.25}}, "start": [1.0 + 2 * i, 1.0, 0],
               "goal": [1.0 + 2 * i, 7.0, 0]} for i in range(5)]
    data = {"version": 1, "name": "tiny", "floor": {"width": 10.0, "height": 8.0}, "time": {"horizon": 30.0, "step": 0.1},
            "planner": {"samples": 1, "min_edges": 1, "seed": 1}, "robots": robots}
    fleet, _ = plan(data)
    assert all(r.solved and r.arrival == pytest.approx(6.0) for r in fleet.robots)


OPEN = {
    "version": 1,
    "name": "open",
    "floor": {"width": 10.0, "height": 4.0},
    "time": {"horizon": 40.0, "step": 0.05},
    "planner": {"samples": 400, "min_edges": 8, "dilation": 0.05, "seed": 3},
    "robots": [
        {"name": "a", "shape": OCT, "start": [0.5, 2.0, 0], "goal": [9.5, 2.0, 0]},
        {"name": "b", "shape": OCT, "start": [6.0, 3.5, 0], "goal": [6.0, 2.0, 0]},
    ],
}


def test_improvement_moves_a_waiting_robot_before_the_one_it_waits_for(tmp_path):
    # b's goal lies on a's way: planned after a, b waits until a has passed it
    fleet, doc = plan(OPEN, tmp_path)
    assert fleet.order == ["a", "b"] and fleet.improve == {"tried": 0, "kept": 0}
    before = {r.name: r for r in fleet.robots}
    assert before["b"].wait_time > 1.0
    data = copy.deepcopy(OPEN)
    data["planner"]["improve_attempts"] = 3
    fleet, doc = plan(data, tmp_path)
    assert fleet.order == ["b", "a"] and fleet.improve == {"tried": 1, "kept": 1}
    assert doc["order"] == {"planned": ["b", "a"], "attempts": 1, "improve": {"tried": 1, "kept": 1}}
    after = {r.name: r for r in fleet.robots}
    assert after["b"].wait_time == 0.0
    assert doc["sum_of_arrival_times"] < sum(r.arrival for r in before.values()) - 1.0


def test_shortest_first_plans_the_shorter_mission_first(tmp_path):
    # b's 1.5 m beats a's 9 m: planned first, b does not wait for a, and the sum drops with no other order tried
    by_file, _ = plan(OPEN, tmp_path)
    data = copy.deepcopy(OPEN)
    data["planner"]["order"] = "shortest-first"
    fleet, doc = plan(data, tmp_path)
    assert fleet.solved and fleet.order == ["b", "a"] and fleet.attempts == 1 and fleet.searches == 2
    assert doc["settings"]["order"] == "shortest-first" and [r["name"] for r in doc["robots"]] == ["b", "a"]
    assert {r.name: r.wait_time for r in fleet.robots}["b"] == 0.0
    assert doc["sum_of_arrival_times"] < sum(r.arrival for r in by_file.robots) - 1.0


def test_shortest_first_keeps_priorities_and_breaks_ties_in_file_order(tmp_path):
    from swarmplan_cli.fleet import initial_order

    sc = Scenario.model_validate(copy.deepcopy(OPEN) | {"planner": {"order": "shortest-first"}})
    assert initial_order(sc, [9.0, 1.5]) == [1, 0]
    assert initial_order(sc, [2.0, 2.0]) == [0, 1]
    # a path and its reverse can differ in the last bit: still a tie, in file order
    assert initial_order(sc, [13.048560162630462, 13.04856016263046]) == [0, 1]
    assert initial_order(sc, [13.1, 13.0]) == [1, 0]
    assert initial_order(sc, [float("inf"), 1.5]) == [1, 0]  # a robot with no path at all goes last
    data = copy.deepcopy(OPEN)
    data["planner"]["order"] = "shortest-first"
    data["robots"][1]["priority"] = 1  # b is shorter but plans after a
    fleet, _ = plan(data, tmp_path)
    assert fleet.order == ["a", "b"]


def test_kept_graphs_and_imprints_change_no_plan(tmp_path, monkeypatch):
    # with nothing kept, every re-plan builds its mission graph and projects its imprint again (or, with packed
    # graphs kept, makes its graph again from that)
    import swarmplan_cli.fleet.attempts as attempts

    data = copy.deepcopy(OPEN)
    data["floor"]["height"] = 6.0
    data["planner"].update(order="shortest-first", improve_attempts=4)
    # eight robots crossing the floor both ways (enough of them for imprints)
    data["robots"] = [{"name": f"r{i}", "shape": OCT, "start": [0.6 + (i % 2) * 8.8, 0.8 + 0.6 * i, 0],
                       "goal": [9.4 - (i % 2) * 8.8, 5.2 - 0.6 * i, 0]} for i in range(8)]
    kept, _ = plan(data, tmp_path)
    assert kept.solved and kept.improve["tried"] == 4 and kept.searches > 2 * len(kept.robots)
    monkeypatch.setattr(attempts, "GRAPH_BUDGET", 0)
    unpacked, _ = plan(data, tmp_path)  # every graph made again from its packed form
    monkeypatch.setattr(attempts, "PACKED_BUDGET", 0)
    monkeypatch.setattr(attempts, "PROJECTED_BUDGET", 0)
    fresh, _ = plan(data, tmp_path)
    for other in (unpacked, fresh):
        assert other.order == kept.order and other.searches == kept.searches
        assert [r.trajectory for r in other.robots] == [r.trajectory for r in kept.robots]


def test_improvement_that_strands_a_robot_is_not_kept(tmp_path):
    # b waits in the bay for a; planned first, b would park in the lane that a must pass
    data = copy.deepcopy(CORRIDOR)
    data["robots"] = [{"name": "a", "shape": OCT, "start": [0.5, 1.5, 0], "goal": [13.0, 1.5, 0]},
                      {"name": "b", "shape": OCT, "start": [8.2, 2.35, 0], "goal": [4.0, 1.5, 0]}]
    plain, _ = plan(data, tmp_path)
    data["planner"]["improve_attempts"] = 3
    fleet, doc = plan(data, tmp_path)
    assert fleet.solved and fleet.order == ["a", "b"] and fleet.improve == {"tried": 1, "kept": 0}
    assert [r.trajectory for r in fleet.robots] == [r.trajectory for r in plain.robots]


class _Robot:
    def __init__(self, name, priority=0):
        self.name, self.priority = name, priority


def test_failed_robot_moves_before_its_last_blocker_then_to_the_front():
    robots = [_Robot(n) for n in "abcde"]
    order = [0, 1, 2, 3, 4]
    # e fails; b and c pass over its start: it goes just before c, so a and b keep their plans
    assert _next_order(order, 4, robots, {"b", "c"}) == [0, 1, 4, 2, 3]
    # failing again after a move, or with no blocker known, it goes to the front of its priority group
    assert _next_order(order, 4, robots, {"b", "c"}, moved={4}) == [4, 0, 1, 2, 3]
    assert _next_order(order, 4, robots, set()) == [4, 0, 1, 2, 3]
    robots[0].priority = -1  # a higher priority is never overtaken
    assert _next_order(order, 4, robots, {"a"}) == [0, 4, 1, 2, 3]
    assert _next_order([0, 4, 1, 2, 3], 1, robots, {"a"}) is None


def test_last_robot_failing_moves_before_its_blocker_not_to_the_front(tmp_path):
    # c is planned first and has nothing to do with the corridor; a fails behind b, the last robot
    data = copy.deepcopy(CORRIDOR)
    data["floor"]["width"] = 20.0
    data["planner"]["samples"] = 800
    data["robots"] = [{"name": "c", "shape": OCT, "start": [18.0, 0.5, 0], "goal": [18.0, 2.5, 0]}] + data["robots"]
    fleet, _ = plan(data, tmp_path)
    assert fleet.solved and fleet.order == ["c", "a", "b"]
    assert fleet.attempts == 2 and fleet.searches == 5  # c's plan is kept


def test_waits_that_no_order_shortens_are_not_counted():
    from swarmplan_cli.fleet.ordering import _longest_wait
    from swarmplan_cli.fleet import RobotPlan

    rows = [[0.0, 0, 0, 0], [2.0, 0, 0, 0], [3.0, 1, 0, 0], [4.0, 1, 0, 0], [7.0, 1, 0, 0], [8.0, 2, 0, 0]]
    p = RobotPlan("r", True, 8.0, rows, stops=[{"goal": [1, 0, 0], "arrival_time": 3.0, "depart_time": 7.0}],
                  switches=[(5.0, 0)])
    # 2 s before a release at 2 s, and a stop reached at 3 s whose dwell ends at 5 s: 2 s of waiting remain
    assert _longest_wait(p, 2.0) == (2.0, [7.0, 1, 0, 0], [8.0, 2, 0, 0])
    assert _longest_wait(p, 0.0) == (2.0, [2.0, 0, 0, 0], [3.0, 1, 0, 0])  # the first wait, found first
    assert _longest_wait(RobotPlan("r", True, 1.0, [[0.0, 0, 0, 0], [1.0, 1, 0, 0]]), 0.0) is None


def test_a_robot_no_order_can_help_is_not_reordered(tmp_path):
    # c's goal is in a walled pocket: it fails whatever the order, so no other order is tried for it,
    # and the others are still improved
    data = copy.deepcopy(OPEN)
    data["floor"]["height"] = 6.0
    data["planner"]["improve_attempts"] = 3
    data["static_obstacles"] = [
        {"name": "pocket-s", "shape": {"rectangle": {"width": 1.6, "height": 0.2}}, "pose": [2.0, 4.1, 0]},
        {"name": "pocket-n", "shape": {"rectangle": {"width": 1.6, "height": 0.2}}, "pose": [2.0, 5.5, 0]},
        {"name": "pocket-w", "shape": {"rectangle": {"width": 0.2, "height": 1.6}}, "pose": [1.3, 4.8, 0]},
        {"name": "pocket-e", "shape": {"rectangle": {"width": 0.2, "height": 1.6}}, "pose": [2.7, 4.8, 0]},
    ]
    data["robots"].append({"name": "c", "shape": OCT, "start": [9.0, 5.0, 0], "goal": [2.0, 4.8, 0]})
    fleet, doc = plan(data, tmp_path)
    c = next(r for r in fleet.robots if r.name == "c")
    assert not c.solved and "not connected" in c.reason and c.stats["static"]
    assert fleet.attempts == 1
    assert fleet.order == ["b", "a", "c"] and fleet.improve == {"tried": 1, "kept": 1}
    assert doc["settings"]["improve_attempts"] == 3 and doc["settings"]["reorder_attempts"] == 10


def test_attempts_started_from_kept_states_plan_as_from_scratch(tmp_path, monkeypatch):
    """Orders tried for a lower sum of arrival times start from the obstacles and imprints kept after their
    shared prefix; the plans are those of adding every body again."""
    import swarmplan_cli.fleet.attempts as attempts

    rng = np.random.default_rng(4)
    cells = rng.permutation(100)[:24]
    robots = [{"name": f"r{k}", "shape": {"circle": {"radius": 0.35, "points": 16}},
               "start": [float(cells[k] % 10) + 0.5, float(cells[k] // 10) + 0.5, 0.0],
               "goal": [float(cells[12 + k] % 10) + 0.5, float(cells[12 + k] // 10) + 0.5, 0.0]} for k in range(12)]
    data = {"version": 1, "name": "crossing", "floor": {"width": 10.0, "height": 10.0},
            "time": {"horizon": 80.0, "step": 0.1},
            "planner": {"roadmap": {"lattice": {"connect": 8}}, "dilation": 0.0, "min_edges": 8,
                        "max_edge": 1.4143, "improve_attempts": 6},
            "robots": robots}
    results = []
    for keep in (True, False):
        monkeypatch.setattr(attempts, "KEEP_STATES", keep)
        fleet, doc = plan(data, tmp_path)
        results.append((fleet.order, fleet.improve, [r.trajectory for r in fleet.robots]))
    assert results[0] == results[1]
    assert results[0][1]["kept"] >= 1  # some order was kept, so later attempts started from kept states


def test_a_long_search_reports_progress(monkeypatch):
    """Every TICK_S seconds a search tells the progress callback how many states it expanded."""
    from helpers import scenario as base_scenario
    from swarmplan_cli.search import driver as search

    monkeypatch.setattr(search, "TICK_S", 0.0)
    heard = []
    fleet = plan_scenario(base_scenario(), None, progress=heard.append)
    assert fleet.solved
    ticks = [m for m in heard if "states expanded in" in m]
    assert ticks and all(m.startswith("planning ") for m in ticks)


def _same_arrays(a, b, path="graph"):
    """Every field of two mission graphs (build time aside) equal, arrays bit for bit."""
    import dataclasses

    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), path
    elif dataclasses.is_dataclass(a):
        for f in dataclasses.fields(a):
            if f.name != "build_s":
                _same_arrays(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for k, (x, y) in enumerate(zip(a, b)):
            _same_arrays(x, y, f"{path}[{k}]")
    else:
        assert a == b, (path, a, b)


@pytest.mark.parametrize("moves", ["roadmap", "any-angle"])
def test_a_packed_mission_graph_unpacks_to_the_graph_built(moves):
    """A mission graph made again from its packed form is the one built: legs, rotation and both moves."""
    from swarmplan_cli.fleet.graph import mission, mission_graph, packed_graph, unpacked_graph
    from swarmplan_cli.fleet.prioritized import _roadmaps
    from swarmplan_cli.roadmap import static_world

    data = copy.deepcopy(CORRIDOR)
    data["planner"]["moves"] = moves
    data["robots"] = [
        {"name": "a", "shape": OCT, "start": [0.5, 1.5, 0], "goal": [13.0, 1.5, 0]},
        {"name": "b", "shape": OCT, "start": [10.3, 1.5, 0], "goal": [0.5, 1.5, 0],
         "legs": [{"goal": [8.2, 2.35, 0], "dwell": 2.0}, {"goal": [0.5, 1.5, 0]}]},
        {"name": "c", "shape": {"rectangle": {"width": 0.6, "height": 0.4}}, "rotation": True,
         "start": [1.0, 1.5, 0], "goal": [12.5, 1.5, 90]},
    ]
    sc = Scenario.model_validate(data)
    world = static_world(sc)
    maps = _roadmaps(sc, world, None, lambda _m: None)
    for robot in sc.robots:
        legs = mission(robot, lambda shape: maps.of(robot, shape))
        built = mission_graph(robot, legs, world, sc)
        packed = packed_graph(built, legs)
        assert packed is not None and packed.nbytes < built.nbytes
        _same_arrays(built, unpacked_graph(packed, robot, legs, world, sc))
