"""Accelerated robots as moving bodies for the robots after them: pieces cut by travel, still conservative."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from swarmplan_cli.check import validate_plan
from swarmplan_cli.geometry import Kinematics, move_rows, place
from swarmplan_cli.scenario import Motion, PathMotion, Scenario
from swarmplan_cli.scenario import motion as motion_module

from helpers import validated_plan

CART = {"rectangle": {"width": 0.8, "height": 0.4}}


def _accelerated_rows(kin: Kinematics, poses: list, wait: float = 1.0) -> np.ndarray:
    """Rows of moves through ``poses`` with ``kin``'s profile, waiting ``wait`` s at each pose reached."""
    rows = [[0.0, *poses[0]]]
    for p in poses[1:]:
        _, t, q = move_rows(np.array([rows[-1][1:]]), np.array([p]), kin)
        t0 = rows[-1][0]
        rows += [[t0 + tk, *qk] for tk, qk in zip(t[1:].tolist(), q[1:].tolist())]
        rows.append([rows[-1][0] + wait, *rows[-1][1:]])
    return np.asarray(rows)


@pytest.mark.parametrize("differential, span", [(False, float("inf")), (True, float("inf")), (True, 2.0)])
def test_pieces_by_travel_hold_the_body_at_every_instant(differential, span, monkeypatch):
    """Every instant of every piece: each footprint vertex is within the piece's pad of the placed body."""
    monkeypatch.setattr(motion_module, "TRAVEL_SPAN", span)
    kin = Kinematics(1.0, 90.0, differential, False, 0.7, 150.0, 0.45)
    rows = _accelerated_rows(kin, [[1.0, 1.0, 0.0], [3.0, 1.5, 40.0], [3.0, 1.5, -30.0], [0.5, 2.5, 170.0]])
    verts = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])
    radius = float(np.max(np.hypot(*verts.T)))
    horizon, step = rows[-1, 0] + 5.0, 0.05
    by_time = Motion(PathMotion(rows[:, 0], rows[:, 1:4]))
    by_travel = Motion(PathMotion(rows[:, 0], rows[:, 1:4]), by_travel=True)
    t0, t1, pose, scale, pad, _ = by_travel.pieces(horizon, step, radius)
    old = by_time.pieces(horizon, step, radius)
    assert len(t0) < (0.6 if span == float("inf") else 1.0) * len(old[0])  # fewer pieces than one per step and per row
    assert pad.max() <= old[4].max() + 1e-12  # none looser than a step at the top rate
    assert t0[0] == 0.0 and t1[-1] == horizon and np.all(t0[1:] == t1[:-1])  # they tile the horizon
    for k in range(len(t0)):
        ts = np.union1d(np.linspace(t0[k], min(t1[k], rows[-1, 0] + 1.0), 200), rows[:, 0])
        ts = ts[(ts >= t0[k]) & (ts <= t1[k])]
        at = by_travel.pose(ts)
        placed = place(verts, at, np.ones((len(ts), 2)))  # (T, V, 2)
        centre = place(verts, pose[k:k + 1], scale[k:k + 1])[0]
        assert np.max(np.hypot(*(placed - centre[None]).transpose(2, 0, 1))) <= pad[k] + 1e-9


def _scenario(robots: list, horizon: float = 60.0) -> dict:
    return {"version": 1, "name": "accel-bodies", "floor": {"width": 8.0, "height": 6.0},
            "time": {"horizon": horizon, "step": 0.05},
            "planner": {"samples": 300, "min_edges": 6, "dilation": 0.05, "seed": 2, "moves": "any-angle"},
            "static_obstacles": [], "robots": robots}


def _crossing_pair(later: dict) -> dict:
    """An accelerated differential cart drives south across the floor first; ``later`` crosses its way east."""
    first = {"name": "first", "shape": CART, "start": [4.0, 5.4, -90], "goal": [4.0, 0.6, -90], "rotation": True,
             "kinematics": "differential", "acceleration": 0.6, "angular_acceleration": 120.0, "speed": 1.0}
    return _scenario([first, later])


@pytest.mark.parametrize("later", [
    {"name": "later", "shape": {"regular": {"sides": 8, "radius": 0.3}}, "start": [0.6, 3.0, 0],
     "goal": [7.4, 3.0, 0], "speed": 1.0},
    {"name": "later", "shape": {"regular": {"sides": 8, "radius": 0.3}}, "start": [0.6, 3.0, 0],
     "goal": [7.4, 3.0, 0], "speed": 1.0, "rotation": True, "kinematics": "differential", "acceleration": 2.0},
])
def test_a_later_robot_still_avoids_an_accelerated_body(later, tmp_path):
    """The later robot's straight run at full speed would meet the accelerated cart mid-floor: its plan does
    not (the dense validator checks robot against robot), and it is later than that run would be."""
    sc = Scenario.model_validate(_crossing_pair(later))
    fleet, doc, report = validated_plan(sc, tmp_path)
    assert report.ok, [str(v) for v in report.violations]
    assert fleet.order == ["first", "later"] and all(r.solved for r in fleet.robots)
    # the same robot driven straight through, as if the cart were not there, collides with it
    naive = copy.deepcopy(doc)
    me = next(r for r in naive["robots"] if r["name"] == "later")
    if later.get("acceleration"):
        kin = Kinematics(1.0, 90.0, True, False, 2.0, None, 0.3)
        _, t, p = move_rows(np.array([[0.6, 3.0, 0.0]]), np.array([[7.4, 3.0, 0.0]]), kin)
        me["trajectory"] = [[float(tk), *map(float, pk)] for tk, pk in zip(t, p)]
    else:
        me["trajectory"] = [[0.0, 0.6, 3.0, 0.0], [6.8, 7.4, 3.0, 0.0]]
    me["arrival_time"] = me["trajectory"][-1][0]
    bad = validate_plan(sc, naive)
    assert any(v.kind == "robot" for v in bad.violations), [str(v) for v in bad.violations]
    assert fleet.robots[1].arrival > me["arrival_time"]
