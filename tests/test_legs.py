"""Missions with stops: dwell, footprint changes, whole-mission optimality."""

import copy
from pathlib import Path

import numpy as np
import pytest

from swarmplan_cli.output import plan_document
from swarmplan_cli.safety import INF
from swarmplan_cli.fleet import plan_scenario
from swarmplan_cli.fleet.robot import _unsafe_to_hold
from swarmplan_cli.scenario import Scenario, load_scenario
from swarmplan_cli.check import validate_plan

ROOT = Path(__file__).resolve().parents[1]


def planned(sc, path):
    fleet = plan_scenario(sc, None)
    doc = plan_document(sc, path, fleet)
    return fleet, doc


def test_pickup_and_deliver(tmp_path):
    path = ROOT / "scenarios" / "pickup-and-deliver.yaml"
    sc = load_scenario(path)
    fleet, doc = planned(sc, path)
    assert fleet.solved
    assert validate_plan(sc, doc).ok
    carrier = next(r for r in doc["robots"] if r["name"] == "carrier")
    stops, fps = carrier["stops"], carrier["footprints"]
    assert len(stops) == 2 and len(fps) == 3
    legs = sc.robots[0].legs
    for k, st in enumerate(stops):
        assert fps[k + 1]["from"] == pytest.approx(st["arrival_time"] + legs[k].dwell)
    assert fps[1]["shape"] == {"rectangle": {"width": 1.6, "height": 0.45}}
    assert carrier["arrival_time"] == stops[-1]["arrival_time"] == carrier["trajectory"][-1][0]
    # it passes the door lengthwise: heading within 25 degrees of 0 or 180 while crossing the wall
    rows = np.asarray(carrier["trajectory"])
    t = np.linspace(stops[0]["depart_time"], stops[1]["arrival_time"], 2000)
    x = np.interp(t, rows[:, 0], rows[:, 1])
    th = np.interp(t, rows[:, 0], rows[:, 3])
    at_door = np.abs(x - 5.0) < 0.2
    assert at_door.any()
    off = np.abs((th[at_door] + 90.0) % 180.0 - 90.0)
    # it picks the part up at heading 90 (sideways to the door, 1.6 m wide there) and turns to pass:
    # within 0.2 m of the wall's centre line no pose beyond 37 degrees fits the 0.9 m dilated door
    assert off.max() <= 37.5
    assert abs(th[0] % 180.0 - 90.0) < 1.0


def test_loaded_robot_takes_the_long_way(tmp_path):
    path = ROOT / "scenarios" / "loaded-detour.yaml"
    sc = load_scenario(path)
    fleet, doc = planned(sc, path)
    assert fleet.solved and validate_plan(sc, doc).ok
    r = doc["robots"][0]
    rows = np.asarray(r["trajectory"])
    pick = r["stops"][0]
    before = rows[rows[:, 0] <= pick["arrival_time"]]
    after = rows[rows[:, 0] >= pick["depart_time"]]
    assert before[:, 2].max() < 1.6  # empty: straight through the gap
    assert after[:, 2].max() > 4.0  # loaded: round through the wide opening


STATION = {
    "version": 1, "name": "station", "floor": {"width": 8.0, "height": 4.0},
    "time": {"horizon": 40.0, "step": 0.05},
    "planner": {"samples": 400, "min_edges": 8, "seed": 2},
    "dynamic_obstacles": [{
        "name": "cart", "shape": {"rectangle": {"width": 0.6, "height": 0.6}},
        # sweeps over the station between t = 3.5 and 5.5
        "motion": {"waypoints": [{"t": 0, "pose": [4.0, -1.0, 0]}, {"t": 3.0, "pose": [4.0, -1.0, 0]},
                                 {"t": 6.0, "pose": [4.0, 5.5, 0]}]},
    }],
    "robots": [{
        "name": "carrier", "shape": {"regular": {"sides": 8, "radius": 0.25}}, "start": [1.0, 2.0, 0],
        "legs": [{"goal": [4.0, 2.0, 0], "dwell": 2.0, "shape": {"rectangle": {"width": 1.0, "height": 0.5}}},
                 {"goal": [7.0, 2.0, 0]}],
    }],
}


def test_dwell_waits_until_the_stop_stays_free(tmp_path):
    sc = Scenario.model_validate(STATION)
    path = tmp_path / "s.yaml"
    path.write_text("station")
    fleet, doc = planned(sc, path)
    assert fleet.solved and validate_plan(sc, doc).ok
    r = doc["robots"][0]
    start_dwell = r["stops"][0]["arrival_time"]
    assert start_dwell > 4.5  # the earliest arrival (about 3 s) leaves no 2 s free for the dwell
    # leg-by-leg greedy: dwell right at the earliest arrival at the stop; it collides with the cart
    greedy = copy.deepcopy(doc)
    g = greedy["robots"][0]
    shift = start_dwell - 3.0
    g["trajectory"] = [[max(0.0, row[0] - shift) if row[0] >= start_dwell else min(row[0], 3.0), *row[1:]] for row in r["trajectory"]]
    g["trajectory"] = [row for k, row in enumerate(g["trajectory"]) if k == 0 or row[0] >= g["trajectory"][k - 1][0]]
    report = validate_plan(sc, greedy)
    assert any(v.kind == "dynamic" for v in report.violations)


def test_footprint_switch_timing_matters(tmp_path):
    sc = Scenario.model_validate(STATION)
    path = tmp_path / "s.yaml"
    path.write_text("station")
    _, doc = planned(sc, path)
    for delta in (-0.5, 0.5):
        moved = copy.deepcopy(doc)
        moved["robots"][0]["footprints"][1]["from"] += delta
        assert any(v.kind == "footprint" for v in validate_plan(sc, moved).violations)
    # with the part attached while the robot still waits for the cart beside the station, it collides
    early = copy.deepcopy(doc)
    early["robots"][0]["footprints"][1]["from"] = 4.0
    assert any(v.kind == "dynamic" for v in validate_plan(sc, early).violations)


@pytest.mark.parametrize("safe, dwell", [
    ([(0.0, INF)], 2.0),
    ([(0.0, 3.0), (5.0, INF)], 2.0),
    ([(1.0, 2.0), (4.0, 9.0), (9.5, INF)], 1.0),
    ([(0.0, 1.0), (1.5, 2.2)], 0.5),
    ([(0.0, 4.0)], 0.0),
])
def test_unsafe_to_hold_matches_brute_force(safe, dwell):
    lo, hi = _unsafe_to_hold(([a for a, _ in safe], [b for _, b in safe]), dwell)
    edges = [x for a, b in safe for x in (a, b - dwell) if np.isfinite(x)]
    for t in np.linspace(-1, 12, 2601):
        if any(abs(t - e) < 1e-6 for e in edges):
            continue  # end points: either answer is safe
        can = any(a <= t and t + dwell <= b for a, b in safe)
        forbidden = any(l <= t < h for l, h in zip(lo, hi))
        assert can != forbidden, t


def test_a_wait_before_the_arrival_ends_in_a_row(tmp_path):
    """The last row is at arrival_time when the robot waits at its goal first: for its release (goal = start),
    or for the dwell at its last stop to begin (a case a fuzzer found)."""
    data = copy.deepcopy(STATION)
    data["robots"] = [{"name": "r", "shape": {"regular": {"sides": 8, "radius": 0.2}}, "start": [1.0, 1.0, 0],
                       "goal": [1.0, 1.0, 0], "release": 3.0}]
    data["dynamic_obstacles"] = []
    cases = [Scenario.model_validate(data), load_scenario(ROOT / "tests" / "data" / "last-stop-wait.yaml")]
    for sc in cases:
        path = tmp_path / "s.yaml"
        path.write_text("x")
        fleet, doc = planned(sc, path)
        assert fleet.solved
        report = validate_plan(sc, doc)
        assert report.ok, report.violations[:3]
        for r in doc["robots"]:
            assert r["trajectory"][-1][0] == pytest.approx(r["arrival_time"])
    assert doc["robots"][0]["arrival_time"] > doc["robots"][0]["trajectory"][-2][0]  # it waited there


def test_a_stop_reached_at_a_heading_off_by_rounding_is_held_without_a_row():
    """A leg's stop copy has the goal heading exactly while the path arrives a few ulps off (a case a fuzzer
    found): the visits are one pose held, so no row follows arrival_time."""
    sc = load_scenario(ROOT / "tests" / "data" / "goal-heading-rounding.yaml")
    fleet, doc = planned(sc, ROOT / "tests" / "data" / "goal-heading-rounding.yaml")
    assert fleet.solved
    assert validate_plan(sc, doc).ok
    rows = doc["robots"][0]["trajectory"]
    assert rows[-1][0] == pytest.approx(doc["robots"][0]["arrival_time"])
