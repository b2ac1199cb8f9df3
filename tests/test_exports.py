"""``swarmplan export``: CSV samples and ROS nav_msgs/Path YAML, read back and checked against the plan
at the sample times.

The reference poses come from the validator's interpolation of the plan's rows (``check.poses``), which
shares no code with the exporter.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from helpers import plan_entry, plan_of
from swarmplan_cli.check import validate_plan
from swarmplan_cli.check.poses import _interp_rows as reference_poses
from swarmplan_cli.cli import app
from swarmplan_cli.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "pickup-and-deliver.yaml"  # legs, a footprint change, rotation
runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("export")
    res = invoke("run", SCENARIO, "--out", tmp / "out", "--cache-dir", tmp / "cache", "--no-pictures")
    assert res.exit_code == 0, res.output
    plan_path = tmp / "out" / "plan.json"
    plan = json.loads(plan_path.read_text())
    assert validate_plan(load_scenario(SCENARIO), plan).ok
    return plan_path, plan


def expected_times(end: float, rate: float) -> np.ndarray:
    ts = [k / rate for k in range(int(math.floor(end * rate + 1e-9)) + 1)]
    if end - ts[-1] > 1e-9:
        ts.append(end)
    return np.array(ts)


def right_speed(rows: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Planar speed just after each time, from the reference poses (0 from the last row on)."""
    h = 1e-6
    a, b = reference_poses(rows, t), reference_poses(rows, t + h)
    v = np.hypot(*(b[:, :2] - a[:, :2]).T) / h
    v[t >= rows[-1, 0] - 1e-12] = 0.0
    return v


@pytest.mark.parametrize("rate", [10.0, 3.0])
def test_csv_matches_the_plan_at_every_sample(planned, tmp_path, rate):
    plan_path, plan = planned
    res = invoke("export", plan_path, "--format", "csv", "--rate", rate, "--out", tmp_path)
    assert res.exit_code == 0, res.output
    with open(tmp_path / "trajectories.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["robot", "t", "x", "y", "theta_deg", "v"]
    names = [r["name"] for r in plan["robots"]]
    assert list(dict.fromkeys(r[0] for r in rows[1:])) == names  # plan order
    for robot in plan["robots"]:
        traj = np.asarray(robot["trajectory"], dtype=float)
        got = np.array([[float(v) for v in r[1:]] for r in rows[1:] if r[0] == robot["name"]])
        want_t = expected_times(traj[-1, 0], rate)
        assert np.allclose(got[:, 0], want_t, atol=1e-6)
        assert np.allclose(got[:, 1:4], reference_poses(traj, want_t), atol=2e-6)
        assert np.allclose(got[:, 4], right_speed(traj, want_t), atol=1e-3)
        assert np.allclose(got[-1, 1:4], traj[-1, 1:4], atol=2e-6)  # the goal pose, exactly at arrival


@pytest.mark.parametrize("fmt", ["ros", "ros1"])
def test_ros_paths_match_the_plan_at_every_sample(planned, tmp_path, fmt):
    plan_path, plan = planned
    res = invoke("export", plan_path, "--format", fmt, "--rate", 4, "--out", tmp_path)
    assert res.exit_code == 0, res.output
    ros1 = fmt == "ros1"
    sec, nsec = ("secs", "nsecs") if ros1 else ("sec", "nanosec")
    for robot in plan["robots"]:
        msg = yaml.safe_load((tmp_path / f"{robot['name']}.yaml").read_text())
        assert msg["header"]["frame_id"] == "map" and set(msg) == {"header", "poses"}
        traj = np.asarray(robot["trajectory"], dtype=float)
        want_t = expected_times(traj[-1, 0], 4.0)
        assert len(msg["poses"]) == len(want_t)
        ref = reference_poses(traj, want_t)
        for k, ps in enumerate(msg["poses"]):
            head = ps["header"]
            assert head["frame_id"] == "map" and (head.get("seq") == k if ros1 else "seq" not in head)
            assert head["stamp"][sec] + head["stamp"][nsec] * 1e-9 == pytest.approx(want_t[k], abs=1e-9)
            assert 0 <= head["stamp"][nsec] < 1_000_000_000
            pos, q = ps["pose"]["position"], ps["pose"]["orientation"]
            assert [pos["x"], pos["y"], pos["z"]] == pytest.approx([ref[k, 0], ref[k, 1], 0.0], abs=2e-6)
            assert q["x"] == 0.0 and q["y"] == 0.0
            assert q["z"] ** 2 + q["w"] ** 2 == pytest.approx(1.0, abs=1e-8) and q["w"] >= 0
            yaw = math.degrees(2 * math.atan2(q["z"], q["w"]))
            assert (yaw - ref[k, 2] + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-6)


def test_unplanned_robots_are_left_out_and_bad_input_exits_2(tmp_path):
    doc = plan_of(plan_entry("a b/c", [[0, 1, 1, 0], [1, 2, 1, 450]]),
                  plan_entry("stuck", [[0, 5, 5, 0]], solved=False))
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(doc))
    res = runner.invoke(app, ["export", str(path), "--format", "ros", "--rate", "2"])
    assert res.exit_code == 0 and "warning: stuck is not planned: left out" in res.output
    assert "robots planned before it did not avoid it standing at its start and may drive through it" in res.output
    (f,) = (tmp_path / "ros").iterdir()
    assert f.name == "a_b_c.yaml"
    msg = yaml.safe_load(f.read_text())
    # headings turn past 360 in the plan: 450 at t = 1 is a quarter turn, interpolated numerically on the way
    q = msg["poses"][-1]["pose"]["orientation"]
    assert math.degrees(2 * math.atan2(q["z"], q["w"])) == pytest.approx(90.0)
    q = msg["poses"][1]["pose"]["orientation"]  # t = 0.5: 225 degrees, i.e. -135
    assert math.degrees(2 * math.atan2(q["z"], q["w"])) == pytest.approx(-135.0)
    res = runner.invoke(app, ["export", str(path), "--format", "kml"])
    assert res.exit_code == 2 and "--format kml" in res.output
    doc["robots"][0]["trajectory"] = [[1, 0, 0, 0], [0, 1, 1, 0]]
    path.write_text(json.dumps(doc))
    res = runner.invoke(app, ["export", str(path)])
    assert res.exit_code == 2 and "a b/c" in res.output and "decrease" in res.output
    path.write_text("{not json")
    assert runner.invoke(app, ["export", str(path)]).exit_code == 2


def test_with_rows_keeps_every_corner_of_the_plan(tmp_path):
    # a differential robot's turn on the spot then its drive: at 1 Hz the corner at t = 0.5 would be cut
    rows = [[0, 0, 0, 0], [0.5, 0, 0, 90], [2.25, 0, 1.75, 90]]
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(plan_of(plan_entry("d", rows))))
    res = runner.invoke(app, ["export", str(path), "--rate", "1", "--with-rows"])
    assert res.exit_code == 0, res.output
    got = [[float(v) for v in r[1:5]] for r in csv.reader((tmp_path / "trajectories.csv").open()) if r[0] == "d"]
    assert [g[0] for g in got] == [0.0, 0.5, 1.0, 2.0, 2.25]
    for want in rows:
        assert want in got
    plain = runner.invoke(app, ["export", str(path), "--rate", "1", "--out", str(tmp_path / "plain")])
    assert plain.exit_code == 0
    assert sum(1 for r in csv.reader((tmp_path / "plain" / "trajectories.csv").open()) if r[0] == "d") == 4


def test_the_left_out_warning_names_the_robots_planned_before_the_unplanned_one(tmp_path):
    doc = plan_of(plan_entry("first", [[0, 1, 1, 0], [1, 2, 1, 0]]), plan_entry("stuck", [[0, 5, 5, 0]], solved=False),
                  plan_entry("last", [[0, 3, 3, 0], [1, 3, 4, 0]]))
    doc["order"] = {"planned": ["first", "stuck", "last"], "attempts": 1}
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(doc))
    res = runner.invoke(app, ["export", str(path), "--format", "csv"])
    assert res.exit_code == 0
    assert "warning: stuck is not planned: left out; first did not avoid it standing at its start" in res.output
    assert "last" not in res.output.split("warning:")[1].split("\n")[0]  # planned after it, so it kept clear
    doc["order"]["planned"] = ["stuck", "first", "last"]
    path.write_text(json.dumps(doc))
    res = runner.invoke(app, ["export", str(path), "--format", "csv"])
    assert res.exit_code == 0 and "warning: stuck is not planned: left out\n" in res.output
