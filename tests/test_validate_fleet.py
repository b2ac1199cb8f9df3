"""The validator at fleet scale: a planned fleet with a planted contact, sampling that ends when everything is at
rest, parked robots still checked against obstacles that keep moving, and plans the old sampling refused."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from helpers import plan_entry, plan_of
from swarmplan_cli.check import format_report, validate_plan
from swarmplan_cli.cli import app
from swarmplan_cli.scenario import Scenario, load_scenario

runner = CliRunner()
DISC = {"regular": {"sides": 32, "radius": 0.3535}}


def _floor_map(path, width: int, height: int) -> np.ndarray:
    """A MovingAI map: a border and shelves of 4 x 1 cells with aisles between; returns the blocked cells."""
    blocked = np.zeros((height, width), dtype=bool)
    blocked[[0, -1], :] = blocked[:, [0, -1]] = True
    for i in range(3, height - 3, 3):
        for j in range(3, width - 6, 6):
            blocked[i, j : j + 4] = True
    rows = ["".join("@" if b else "." for b in row) for row in blocked]
    path.write_text(f"type octile\nheight {height}\nwidth {width}\nmap\n" + "\n".join(rows) + "\n")
    return blocked


def _fleet_scenario(tmp_path, n: int = 40, seed: int = 3):
    """``n`` random robots on a small shelved floor, on the 8-connected lattice, planned shortest-first."""
    blocked = _floor_map(tmp_path / "floor.map", 26, 17)
    i, j = np.nonzero(~blocked)
    cells = np.stack([j + 0.5, blocked.shape[0] - i - 0.5], axis=1)
    rng = np.random.default_rng(seed)
    starts, goals = (cells[rng.choice(len(cells), n, replace=False)] for _ in range(2))
    data = {
        "version": 1, "name": "fleet", "floor": {"width": 26.0, "height": 17.0}, "time": {"horizon": 400.0},
        "planner": {"dilation": 0.05, "margin": 0.0, "order": "shortest-first", "min_edges": 8,
                    "max_edge": 1.4143, "roadmap": {"lattice": {"connect": 8}}},
        "static_obstacles": [{"name": "map", "grid": {"file": "floor.map", "cell": 1.0}}],
        "robots": [{"name": f"r{k:02d}", "shape": DISC, "start": [*map(float, s), 0.0], "goal": [*map(float, g), 0.0]}
                   for k, (s, g) in enumerate(zip(starts, goals))],
    }
    path = tmp_path / "fleet.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _meeting(plan: dict, a: int, b: int):
    """``(when, where, how long robot a takes to get there)``: robot ``b`` half-way through its trajectory."""
    rows_b = np.asarray(plan["robots"][b]["trajectory"])
    tm = 0.5 * rows_b[-1, 0]
    here = np.array([np.interp(tm, rows_b[:, 0], rows_b[:, c]) for c in (1, 2)])
    return tm, here, float(np.hypot(*(here - np.asarray(plan["robots"][a]["trajectory"][0][1:3]))))


def _plant(plan: dict, a: int, b: int) -> float:
    """Robot ``a`` drives straight to where robot ``b`` is half-way through its trajectory, waits there while
    ``b`` passes, then drives to its own goal; returns when ``b`` is there."""
    ra = plan["robots"][a]
    tm, here, there = _meeting(plan, a, b)
    start, goal = np.asarray(ra["trajectory"][0][1:3]), np.asarray(ra["trajectory"][-1][1:3])
    leave = tm + 0.5
    end = leave + float(np.hypot(*(goal - here)))
    ra["trajectory"] = [[0.0, *start, 0.0], [there, *here, 0.0], [leave, *here, 0.0], [end, *goal, 0.0]]
    ra["arrival_time"] = end
    arrivals = [r["arrival_time"] for r in plan["robots"]]
    plan["makespan"], plan["sum_of_arrival_times"] = max(arrivals), sum(arrivals)
    return tm


def test_planned_fleet_with_a_planted_contact_far_apart_in_the_file(tmp_path):
    path = _fleet_scenario(tmp_path)
    out = tmp_path / "out"
    res = runner.invoke(app, ["run", str(path), "--out", str(out), "--cache-dir", str(tmp_path / "c"),
                              "--no-pictures", "--quiet"])
    assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["validate", str(path), str(out / "plan.json")])
    assert res.exit_code == 0, res.output

    plan = json.loads((out / "plan.json").read_text())
    names = [r["name"] for r in plan["robots"]]
    # the second robot of the file, and the last one after it that it can reach half-way through its trip
    a = 1
    b = next(k for k in range(len(names) - 1, 20, -1) if _meeting(plan, a, k)[2] < _meeting(plan, a, k)[0] - 0.5)
    tm = _plant(plan, a, b)
    planted = tmp_path / "planted.json"
    planted.write_text(json.dumps(plan))
    res = runner.invoke(app, ["validate", str(path), str(planted)])
    assert res.exit_code == 1, res.output
    report = validate_plan(load_scenario(path), plan)
    hits = [v for v in report.violations if v.kind == "robot" and {v.robot, v.other} == {names[a], names[b]}]
    assert hits, format_report(report)
    assert min(v.time for v in hits) <= tm <= max(v.time for v in hits) + 1.0


def _parked(dynamic, horizon: float = 60.0, **extra) -> Scenario:
    return Scenario.model_validate({
        "version": 1, "name": "parked", "floor": {"width": 10.0, "height": 10.0},
        "time": {"horizon": horizon, "step": 0.05}, "planner": {"dilation": 0.05, "margin": 0.0},
        "dynamic_obstacles": dynamic,
        "robots": [{"name": "amr1", "shape": DISC, "start": [1.0, 1.0, 0], "goal": [5.0, 5.0, 0]},
                   {"name": "amr2", "shape": DISC, "start": [1.0, 9.0, 0], "goal": [2.0, 9.0, 0]}],
        **extra,
    })


def _early_plan():
    d = 4.0 * 2 ** 0.5
    return plan_of(plan_entry("amr1", [[0, 1, 1, 0], [d, 5, 5, 0]]), plan_entry("amr2", [[0, 1, 9, 0], [1, 2, 9, 0]]))


def test_a_cart_that_reaches_a_parked_robot_long_after_everything_parked_is_found():
    cart = {"name": "cart", "shape": {"rectangle": {"width": 1.0, "height": 0.4}},
            "motion": {"waypoints": [{"t": 0, "pose": [9, 9, 0]}, {"t": 40, "pose": [9, 9, 0]},
                                     {"t": 50, "pose": [5, 5, 0]}, {"t": 55, "pose": [5, 1, 0]}]}}
    report = validate_plan(_parked([cart]), _early_plan())
    (v,) = [v for v in report.violations if v.kind == "dynamic"]
    assert (v.robot, v.other) == ("amr1", "cart") and 48.0 < v.time < 50.0
    # the cart settles at t = 55: sampling ends there, not at the horizon (60)
    assert report.checked_times == 5502  # and amr1's last row


def test_a_circling_cart_is_checked_against_parked_robots_until_the_horizon():
    # amr1 parks at (5, 5) at 5.7 s; the cart circles (5, 7) with radius 2 and passes over it every 20 s
    cart = {"name": "cart", "shape": {"rectangle": {"width": 0.6, "height": 0.4}},
            "motion": {"circle": {"center": [5, 7], "radius": 2.0, "period": 20.0, "phase": 90}}}
    report = validate_plan(_parked([cart], horizon=100.0), _early_plan())
    hits = [v for v in report.violations if v.kind == "dynamic"]
    assert {(v.robot, v.other) for v in hits} == {("amr1", "cart")}
    assert len(hits) == 3 and "more interval(s)" in hits[-1].detail and "until t=9" in hits[-1].detail
    assert report.checked_times == 10002  # every 0.01 s to the horizon, and amr1's last row


def test_sampling_ends_when_everything_is_at_rest_and_the_rest_state_stands_for_later():
    plan = _early_plan()
    plan["robots"][1]["trajectory"] = [[0, 1, 9, 0], [4.0, 5, 5.5, 0]]  # parks overlapping amr1's goal
    plan["robots"][1]["arrival_time"] = 4.0
    plan["makespan"] = max(r["arrival_time"] for r in plan["robots"])
    plan["sum_of_arrival_times"] = sum(r["arrival_time"] for r in plan["robots"])
    report = validate_plan(_parked([]), plan)
    (v,) = [v for v in report.violations if v.kind == "robot"]
    assert report.checked_times == 567  # every 0.01 s to 5.657 s (amr1's last row), and that row
    assert "everything is at rest from t=5.657" in v.detail


def test_a_fleet_the_old_sampling_refused_is_checked():
    # 300 robots and a 4000 s horizon: 400,001 instants x 300 robots was refused ("use a larger dt")
    robots, entries = [], []
    for k in range(300):
        row, col = divmod(k, 20)
        x, y = 1.0 + 2.0 * col, 1.0 + 2.0 * row
        robots.append({"name": f"r{k}", "shape": DISC, "start": [x, y, 0], "goal": [x + 1.0, y, 0]})
        entries.append(plan_entry(f"r{k}", [[0, x, y, 0], [1.0 + 0.01 * k, x + 1.0, y, 0]]))
    # r299 drives into r0's lane instead: a contact between the first and the last in the file
    entries[-1]["trajectory"] = [[0, 39.0, 29.0, 0], [10.0, 39.0, 29.0, 0], [60.0, 1.5, 1.0, 0]]
    entries[-1]["arrival_time"] = 60.0
    robots[-1]["goal"] = [1.5, 1.0, 0]
    sc = Scenario.model_validate({
        "version": 1, "name": "grid", "floor": {"width": 42.0, "height": 32.0}, "time": {"horizon": 4000.0},
        "planner": {"dilation": 0.05, "margin": 0.0}, "robots": robots})
    report = validate_plan(sc, plan_of(*entries))
    assert {(v.robot, v.other) for v in report.violations if v.kind == "robot"} >= {("r299", "r0")}
    assert report.checked_times < 7000  # every 0.01 s to r299's arrival at 60 s, and the rows


WAREHOUSE = Path(__file__).resolve().parents[2] / "shared" / "bench" / "maps" / "warehouse-10-20-10-2-2.map"


@pytest.mark.skipif(not WAREHOUSE.is_file(), reason="shared benchmark maps not present")
def test_warehouse_generator_writes_scenarios_that_run_and_validate(tmp_path):
    from bench.warehouse import write_scenario

    prm = load_scenario(write_scenario(tmp_path / "prm.yaml", 50, "prm", seed=2))
    assert prm.planner.samples == 20000 and prm.planner.min_edges == 8 and prm.planner.roadmap is None
    assert prm.robots[0].shape.regular.sides == 8 and prm.time.horizon == 4000.0
    path = write_scenario(tmp_path / "wh.yaml", 12, "lattice", seed=2)
    sc = load_scenario(path)
    assert sc.planner.order == "shortest-first" and sc.robots[0].shape.regular.sides == 32
    for ends in ([r.start for r in sc.robots], [r.goal for r in sc.robots]):
        assert len({tuple(p[:2]) for p in ends}) == 12  # distinct cells, at cell centres
        assert all((x % 1.0, y % 1.0) == (0.5, 0.5) for x, y, _ in ends)
    out = tmp_path / "out"
    res = runner.invoke(app, ["run", str(path), "--out", str(out), "--cache-dir", str(tmp_path / "c"),
                              "--no-pictures", "--quiet"])
    assert res.exit_code == 0, res.output
    res = runner.invoke(app, ["validate", str(path), str(out / "plan.json")])
    assert res.exit_code == 0 and res.output.startswith("OK"), res.output
