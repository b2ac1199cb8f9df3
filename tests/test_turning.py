"""No needless turning (issue #24): least turning among equally fast paths, and heading layers on the PRM."""

import copy
import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from helpers import BASE, validated_plan
from test_search import INF, brute_force, check_path, random_problem
from swarmplan_cli.geometry import angle_delta
from swarmplan_cli.scenario import Scenario
from swarmplan_cli.search import SearchProblem, per_traversal, sipp

CART = {"rectangle": {"width": 1.0, "height": 0.6}}


def _turned(steps, turns, edges) -> float:
    """Total turning of a search path, from the turning of each edge it takes."""
    at = {frozenset(e): k for k, e in enumerate(edges.tolist())}
    return sum(turns[at[frozenset((u, v))]] for (u, _, _), (v, _, _) in zip(steps[:-1], steps[1:]))


def _diamond(turns, crossings=None):
    edges = np.array([[0, 1], [0, 2], [1, 3], [2, 3]])
    src, dst = np.concatenate([edges[:, 0], edges[:, 1]]), np.concatenate([edges[:, 1], edges[:, 0]])
    eid = np.concatenate([np.arange(4)] * 2)
    order = np.lexsort((dst, src))
    indptr = np.searchsorted(src[order], np.arange(5))
    return SearchProblem(indptr, dst[order], eid[order], np.ones(4), edges[:, 0], np.arange(5), np.zeros(4),
                         np.full(4, INF), per_traversal(lambda es, fs, a, b: [(np.zeros(0), np.zeros(0))] * len(es)),
                         np.array([2.0, 1.0, 1.0, 0.0]), 0, 3, crossings=crossings, edge_turn=np.asarray(turns, float))


@pytest.mark.parametrize("low", [1, 2])
def test_of_equally_fast_paths_the_one_turning_least_is_taken(low):
    turns = np.full(4, 40.0)
    turns[[0, 2] if low == 1 else [1, 3]] = 5.0
    result = sipp(_diamond(turns))
    assert result.arrival == pytest.approx(2.0)
    assert [s[0] for s in result.steps] == [0, low, 3]


def test_crossings_of_later_goals_come_before_turning():
    crossings = np.array([0, 1, 0, 0])
    result = sipp(_diamond([0.0, 90.0, 0.0, 90.0], crossings))  # node 1 turns less but touches a later goal
    assert [s[0] for s in result.steps] == [0, 2, 3]


def _tied_problem(seed: int):
    """A random problem whose travel times are whole half seconds (so that many paths tie), with random turns."""
    problem, (edges, times, ivs, unsafe) = random_problem(seed, n=9)
    rng = np.random.default_rng(seed + 1)
    times = np.maximum(0.5, np.round(times * 2.0) / 2.0)
    from test_search import dijkstra_static

    heur = np.minimum(problem.heuristic, dijkstra_static(len(ivs), edges, times, problem.goal))
    turns = rng.choice([0.0, 15.0, 45.0, 90.0, 180.0], len(edges))
    problem = dataclasses.replace(problem, edge_time=times, heuristic=heur, edge_turn=turns)
    return problem, (edges, times, ivs, unsafe), turns


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10**6))
def test_turning_ties_keep_the_search_time_optimal(seed):
    """With turning as the tie-break the arrival is still the brute force's, and no path SIPP finds without it
    turns less."""
    problem, data, turns = _tied_problem(seed)
    result = sipp(problem)
    plain = sipp(dataclasses.replace(problem, edge_turn=None))
    best = brute_force(problem, data)
    assert result.solved == plain.solved == (best is not None)
    if best is None:
        return
    assert result.arrival == pytest.approx(best, abs=1e-9)
    assert plain.arrival == pytest.approx(best, abs=1e-9)
    check_path(problem, data, result)
    assert _turned(result.steps, turns, data[0]) <= _turned(plain.steps, turns, data[0]) + 1e-9


def _cell(seed: int) -> dict:
    """One rotating 1.0 x 0.6 m cart across a 10 x 10 m floor with random boxes and a circling cart."""
    rng = np.random.default_rng(seed)
    data = copy.deepcopy(BASE)
    data["name"] = f"turning-{seed}"
    data["planner"] = {"samples": 300, "min_edges": 6, "dilation": 0.05, "seed": int(seed)}
    data["static_obstacles"] = [
        {"name": f"box{k}", "shape": {"rectangle": {"width": float(rng.uniform(0.5, 2.0)),
                                                    "height": float(rng.uniform(0.5, 2.0))}},
         "pose": [float(rng.uniform(3.0, 7.0)), float(rng.uniform(2.5, 7.5)), float(rng.uniform(0, 90))]}
        for k in range(int(rng.integers(1, 4)))
    ]
    data["dynamic_obstacles"] = [
        {"name": "trolley", "shape": {"circle": {"radius": 0.35}},
         "motion": {"circle": {"center": [5.0, 5.0], "radius": float(rng.uniform(1.5, 3.5)),
                               "period": float(rng.uniform(10, 20)), "phase": float(rng.uniform(0, 360))}}}
    ]
    hs = float(rng.choice([0, 45, 90, 180, -90]))
    hg = hs if seed % 2 == 0 else float(rng.choice([0, 90, 135, 180, -90]))
    start = [0.8, float(rng.uniform(0.8, 9.2)), hs]
    goal = [9.2, float(rng.uniform(0.8, 9.2)), hg]
    data["robots"] = [{"name": "cart", "shape": CART, "start": start, "goal": goal, "speed": 1.0,
                       "rotation": True, "turn_rate": 60.0}]
    return data


def _planned(data, tmp_path):
    sc = Scenario.model_validate(data)
    fleet, _, report = validated_plan(sc, tmp_path)
    assert report.ok, [str(v) for v in report.violations]
    return fleet.robots[0]


def _turning(plan):
    th = np.asarray(plan.trajectory, dtype=float)[:, 3]
    return float(np.sum(np.abs(np.diff(th)))), float(th[-1] - th[0])


@pytest.mark.parametrize("seed", range(8))
def test_heading_layers_never_arrive_later_and_never_wind(seed, tmp_path, monkeypatch):
    """On the same roadmap a rotating cart with heading layers arrives no later than without them (its graph
    holds the one without), its plan is valid, and its heading turns by what start and goal need, not a whole
    turn more."""
    import swarmplan_cli.fleet.graph as graph

    data = _cell(seed)
    data["planner"]["turning_slack"] = 0.0  # the fastest plans on both graphs
    layered = _planned(data, tmp_path)
    monkeypatch.setattr(graph, "HEADING_LAYERS", False)
    plain = _planned(data, tmp_path)
    assert layered.solved >= plain.solved
    if not plain.solved:
        return
    assert layered.arrival <= plain.arrival + 1e-9
    _, net = _turning(layered)
    robot = data["robots"][0]
    need = float(angle_delta(robot["start"][2], robot["goal"][2]))
    assert abs(abs(net) - abs(need)) <= 1e-6  # the short way (a half turn either way round)


def test_a_slow_turner_whose_headings_agree_is_as_fast_as_a_fast_one(tmp_path):
    data = _cell(2)
    fast = _planned(data, tmp_path)
    data["robots"][0]["turn_rate"] = 10.0
    slow = _planned(data, tmp_path)
    assert fast.solved and slow.solved
    assert slow.arrival <= 1.10 * fast.arrival
    assert _turning(slow)[0] <= 1e-6 and _turning(fast)[0] <= 1e-6


def _bars(count: int = 3) -> dict:
    """Long bars through one door past a shuttle (bench/turning.py's bars cell, fewer bars)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
    import turning

    data = turning.bars(count, samples=500)
    data["time"]["horizon"] = 60.0
    return data


def _winds(plan, robot) -> int:
    _, net = _turning(plan)
    return int(round(abs(net - float(angle_delta(robot["start"][2], robot["goal"][2]))) / 360.0))


def test_turning_slack_keeps_bars_from_turning_for_nothing(tmp_path):
    """The fastest plans of bars whose headings agree turn, some a whole turn; with the default slack none
    turns, and each arrives within the slack of its travel time when planned in the same order as the
    fastest plans (the first bar plans against the same bodies either way)."""
    data = _bars()
    fast = copy.deepcopy(data)
    fast["planner"]["turning_slack"] = 0.0
    sc_fast, sc = Scenario.model_validate(fast), Scenario.model_validate(data)
    (tmp_path / "fast").mkdir()
    (tmp_path / "slack").mkdir()
    fastest, _, report = validated_plan(sc_fast, tmp_path / "fast")
    assert report.ok, [str(v) for v in report.violations]
    slack, _, report = validated_plan(sc, tmp_path / "slack")
    assert report.ok, [str(v) for v in report.violations]
    assert sum(_turning(r)[0] for r in fastest.robots if r.solved) > 360.0  # what the slack is for
    assert all(r.solved for r in slack.robots)
    for r in slack.robots:
        assert _turning(r)[0] <= 1e-6
    first_fast, first = fastest.robots[0], slack.robots[0]
    assert first.arrival <= first_fast.arrival + sc.planner.turning_slack * first_fast.arrival + 1e-9


@pytest.mark.parametrize("seed", range(8))  # seed 6: the fastest plan turns 403 deg, the slack's 0 (0.017 s later)
def test_turning_slack_never_costs_more_than_the_slack_and_never_winds(seed, tmp_path):
    """One rotating cart: with slack its arrival is within the slack of the fastest, it turns no more than the
    fastest plan, and it never winds a whole turn past the short way."""
    data = _cell(seed)
    fast = copy.deepcopy(data)
    fast["planner"]["turning_slack"] = 0.0
    data["planner"]["turning_slack"] = 0.2
    quick, easy = _planned(fast, tmp_path), _planned(data, tmp_path)
    assert easy.solved == quick.solved
    if not quick.solved:
        return
    assert easy.arrival <= quick.arrival * 1.2 + 1e-9
    assert _turning(easy)[0] <= _turning(quick)[0] + 1e-6
    need = abs(float(angle_delta(data["robots"][0]["start"][2], data["robots"][0]["goal"][2])))
    if easy.arrival > quick.arrival + 1e-9:  # it gave up time: then it turns within its arc
        assert _turning(easy)[0] <= need + 1.0 + 1e-6
    assert _winds(easy, data["robots"][0]) == 0


def test_turning_slack_is_a_planner_setting_with_a_clear_error():
    from pydantic import ValidationError

    data = _cell(0)
    assert Scenario.model_validate(data).planner.turning_slack == 0.05
    data["planner"]["turning_slack"] = -0.1
    with pytest.raises(ValidationError, match="turning_slack"):
        Scenario.model_validate(data)


def test_turning_slack_never_takes_a_plan_that_turns_more(tmp_path):
    """A new user's bar through a door (the door-passing heading between its start and goal headings): the plan
    on its arc zig-zagged within it, 255.8 deg against the fastest plan's 252.1; such a plan is not taken."""
    bar = {"rectangle": {"width": 1.8, "height": 0.3}}
    data = {"version": 1, "name": "door-arc", "floor": {"width": 12.0, "height": 6.0},
            "time": {"horizon": 60.0, "step": 0.05}, "planner": {"samples": 600, "min_edges": 6, "dilation": 0.05,
                                                                 "seed": 3},
            "static_obstacles": [{"name": "wall-s", "shape": {"rectangle": {"width": 0.3, "height": 2.6}},
                                  "pose": [6.0, 1.3, 0]},
                                 {"name": "wall-n", "shape": {"rectangle": {"width": 0.3, "height": 2.6}},
                                  "pose": [6.0, 4.7, 0]}],
            "robots": [{"name": "bar-a", "shape": bar, "start": [1.5, 1.0, 0], "goal": [10.5, 4.5, 90],
                        "rotation": True, "turn_rate": 45}]}
    fast = copy.deepcopy(data)
    fast["planner"]["turning_slack"] = 0.0
    quick, easy = _planned(fast, tmp_path), _planned(data, tmp_path)
    assert easy.solved and quick.solved
    assert _turning(easy)[0] <= _turning(quick)[0] + 1e-6
    assert easy.arrival <= quick.arrival * 1.05 + 1e-9
