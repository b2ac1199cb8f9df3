"""Reasons that say why a robot is not planned (issue #25): each cause named, through ``swarmplan run``."""

import copy
import json
import re

from typer.testing import CliRunner

from helpers import write
from swarmplan_cli.check import validate_plan
from swarmplan_cli.cli import app
from swarmplan_cli.scenario import load_scenario

runner = CliRunner()
OCTAGON = {"regular": {"sides": 8, "radius": 0.3}}
# the reasons of priority planning (planner.fleet auto would plan some of these robots jointly: tests/test_cbs.py)
LATTICE = {"roadmap": {"lattice": {"connect": 8}}, "dilation": 0.05, "min_edges": 8, "max_edge": 1.4143,
           "reorder_attempts": 0, "fleet": "prioritized"}
BASE = {
    "version": 1, "name": "why", "floor": {"width": 10.0, "height": 10.0},
    "time": {"horizon": 40.0, "step": 0.05}, "planner": LATTICE,
    "static_obstacles": [], "dynamic_obstacles": [],
    "robots": [{"name": "r", "shape": OCTAGON, "start": [5.5, 0.5, 0], "goal": [5.5, 8.5, 0]}],
}


def reasons_of(tmp_path, data, hit_by=None):
    """Plan ``data`` through the CLI (exit 1 expected), validate the plan, and give each robot's reason.

    With ``hit_by``, the unplanned robot ``r`` staying at its start is hit by that body (and nothing else is).
    """
    path = write(tmp_path, data)
    out = tmp_path / "out"
    res = runner.invoke(app, ["run", str(path), "--out", str(out), "--cache-dir", str(tmp_path / "c"), "--no-pictures"])
    assert res.exit_code == 1, res.output
    plan = json.loads((out / "plan.json").read_text())
    report = validate_plan(load_scenario(path), plan)
    if hit_by is None:
        assert report.ok, [str(v) for v in report.violations]
    else:
        assert report.violations and all((v.robot, v.other, v.kind) == ("r", hit_by, "dynamic")
                                          for v in report.violations), [str(v) for v in report.violations]
    for r in plan["robots"]:
        if r["reason"]:
            assert f"reason: {r['reason']}" in res.output
    return {r["name"]: r["reason"] for r in plan["robots"]}


def scenario(**changes):
    data = copy.deepcopy(BASE)
    data.update(copy.deepcopy(changes))
    return data


def test_horizon_shorter_than_the_shortest_travel_time(tmp_path):
    data = scenario(time={"horizon": 6.0, "step": 0.05})
    data["robots"][0]["release"] = 2.0
    why = reasons_of(tmp_path, data)["r"]
    # 8 m straight up the lattice at 1 m/s, after a release at 2 s
    assert why == "the horizon is shorter than the shortest travel time: needs at least 10 s (release 2 s + travel 8 s), horizon 6 s"


def test_a_horizon_too_short_with_a_looping_cart_ends_at_once_and_is_not_reordered(tmp_path):
    # a new user's lattice case searched every state before its horizon (126 s) and then again in a second order;
    # the heuristic's bound cuts every state whose goal lies beyond the horizon, so nothing is expanded past the start
    cart = {"name": "cart", "shape": {"rectangle": {"width": 0.8, "height": 0.5}},
            "motion": {"waypoints": [{"t": 0, "pose": [2.0, 2.0, 0]}, {"t": 5, "pose": [8.0, 2.0, 0]},
                                     {"t": 10, "pose": [2.0, 2.0, 0]}], "repeat": True}}
    planner = dict(LATTICE, reorder_attempts=5)
    other = {"name": "s", "shape": OCTAGON, "start": [0.5, 5.5, 0], "goal": [6.5, 5.5, 0]}  # planned first, across r
    data = scenario(time={"horizon": 7.0, "step": 0.05}, dynamic_obstacles=[cart], planner=planner)
    data["robots"].insert(0, other)
    why = reasons_of(tmp_path, data)
    assert why["r"] == "the horizon is shorter than the shortest travel time: needs at least 8 s, horizon 7 s"
    plan = json.loads((tmp_path / "out" / "plan.json").read_text())
    assert plan["order"]["attempts"] == 1, plan["order"]


def test_start_not_free_at_0_names_the_body_and_until_when(tmp_path):
    forklift = {"name": "forklift", "shape": {"rectangle": {"width": 1.0, "height": 1.0}},
                "motion": {"waypoints": [{"t": 0, "pose": [5.5, 0.5, 0]}, {"t": 3, "pose": [5.5, 0.5, 0]},
                                         {"t": 5, "pose": [1.5, 4.5, 0]}]}}
    why = reasons_of(tmp_path, scenario(dynamic_obstacles=[forklift]), "forklift")["r"]
    m = re.fullmatch(r"the start is not free of moving bodies at t=0: forklift is there until ([0-9.]+) s", why)
    assert m and 3.0 < float(m.group(1)) < 5.0, why


def test_start_reached_before_the_release_names_the_body(tmp_path):
    forklift = {"name": "forklift", "shape": {"rectangle": {"width": 1.0, "height": 1.0}},
                "motion": {"waypoints": [{"t": 0, "pose": [1.5, 4.5, 0]}, {"t": 2, "pose": [5.5, 0.5, 0]}]}}
    data = scenario(dynamic_obstacles=[forklift])
    data["robots"][0]["release"] = 5.0
    why = reasons_of(tmp_path, data, "forklift")["r"]
    m = re.fullmatch(r"the start is reached by forklift at ([0-9.]+) s, before the release at 5 s", why)
    assert m and 1.0 < float(m.group(1)) < 2.0, why


def test_goal_not_free_for_good_names_the_body_and_from_when(tmp_path):
    part = {"name": "printed-part", "shape": {"rectangle": {"width": 1.0, "height": 1.0}},
            "motion": {"waypoints": [{"t": 0, "pose": [1.5, 8.5, 0]}, {"t": 20, "pose": [1.5, 8.5, 0]},
                                     {"t": 24, "pose": [5.5, 8.5, 0]}]}}
    why = reasons_of(tmp_path, scenario(dynamic_obstacles=[part]))["r"]
    m = re.fullmatch(r"the goal is not free for good before the horizon: printed-part is there from ([0-9.]+) s on", why)
    assert m and 20.0 < float(m.group(1)) < 24.0, why


def test_start_hit_before_the_robot_can_get_away(tmp_path):
    # a bar across the whole floor comes down on the bottom row at once: no way past it
    bar = {"name": "gantry", "shape": {"rectangle": {"width": 12.0, "height": 0.5}},
           "motion": {"waypoints": [{"t": 0, "pose": [5.0, 3.0, 0]}, {"t": 1, "pose": [5.0, 0.5, 0]},
                                    {"t": 2, "pose": [5.0, 3.0, 0]}]}}
    why = reasons_of(tmp_path, scenario(dynamic_obstacles=[bar]), "gantry")["r"]
    m = re.fullmatch(r"the start is hit by gantry at ([0-9.]+) s, before the robot can get away", why)
    assert m and 0.0 < float(m.group(1)) < 1.0, why


def test_goal_that_never_stays_free_in_time_names_the_body_and_when_it_comes_back(tmp_path):
    # a cart sweeps the top band, the goal's row, end to end every 2 s until 38 s; the horizon is 38.5 s
    poses = [{"t": 2.0 * k, "pose": [0.75 if k % 2 == 0 else 9.25, 8.5, 0]} for k in range(20)]
    cart = {"name": "cart", "shape": {"rectangle": {"width": 1.5, "height": 2.0}}, "motion": {"waypoints": poses}}
    why = reasons_of(tmp_path, scenario(time={"horizon": 38.5, "step": 0.05}, dynamic_obstacles=[cart]))["r"]
    m = re.fullmatch(r"the goal never stays free in time: cart comes back to it until ([0-9.]+) s \(last at ([0-9.]+) s\),"
                     r" and no path waits that out before the horizon \(the robot could be there at 8 s\)", why)
    assert m and 36.0 < float(m.group(2)) < float(m.group(1)) < 38.5, why


def test_blocked_by_robots_planned_earlier_names_them(tmp_path):
    # a wall with a one-cell door; robot 'a' (planned first) parks in the doorway's cell
    wall = [{"name": "wall-low", "shape": {"rectangle": {"width": 0.2, "height": 5.0}}, "pose": [5.0, 2.5, 0]},
            {"name": "wall-high", "shape": {"rectangle": {"width": 0.2, "height": 4.0}}, "pose": [5.0, 8.0, 0]}]
    robots = [{"name": "a", "shape": OCTAGON, "start": [8.5, 5.5, 0], "goal": [5.5, 5.5, 0], "priority": 0},
              {"name": "b", "shape": OCTAGON, "start": [1.5, 5.5, 0], "goal": [8.5, 2.5, 0], "priority": 1}]
    why = reasons_of(tmp_path, scenario(static_obstacles=wall, robots=robots))
    assert why["a"] is None
    m = re.fullmatch(r"blocked by robots planned earlier: a \(without them it would arrive at ([0-9.]+) s\)", why["b"])
    assert m, why["b"]


def test_a_robot_parked_on_a_looping_carts_track_is_warned_of_its_next_pass(tmp_path):
    # the cart passes the goal at about 2 s and again at about 18 s; the robot parks there at 8 s; the horizon is 15 s
    cart = {"name": "cart", "shape": {"rectangle": {"width": 0.6, "height": 0.6}},
            "motion": {"waypoints": [{"t": 0, "pose": [1.5, 8.5, 0]}, {"t": 2, "pose": [5.5, 8.5, 0]},
                                     {"t": 4, "pose": [9.5, 8.5, 0]}, {"t": 16, "pose": [9.5, 8.5, 0]},
                                     {"t": 20, "pose": [1.5, 8.5, 0]}], "repeat": True}}
    path = write(tmp_path, scenario(time={"horizon": 15.0, "step": 0.05}, dynamic_obstacles=[cart]))
    out = tmp_path / "out"
    res = runner.invoke(app, ["run", str(path), "--out", str(out), "--cache-dir", str(tmp_path / "c"), "--no-pictures"])
    assert res.exit_code == 0, res.output
    m = re.search(r"warning: r parks at \(5\.50, 8\.50\) where cart comes at ([0-9.]+) s, after the horizon \(15 s\)",
                  res.output)
    assert m and 15.0 <= float(m.group(1)) < 18.5, res.output
    assert validate_plan(load_scenario(path), json.loads((out / "plan.json").read_text())).ok
    # a goal beside the track: nothing is said
    data = scenario(time={"horizon": 15.0, "step": 0.05}, dynamic_obstacles=[cart])
    data["robots"][0]["goal"] = [5.5, 6.5, 0]
    res = runner.invoke(app, ["run", str(write(tmp_path, data)), "--out", str(out), "--cache-dir", str(tmp_path / "c"),
                              "--no-pictures"])
    assert res.exit_code == 0 and "parks at" not in res.output, res.output


def test_an_obstacle_circling_for_ever_is_looked_at_up_to_twice_the_horizon(tmp_path):
    # regression (fuzzer's fast slice): a circling body that also grows does not repeat and never settles, and
    # the parking check swept it to infinity
    spinner = {"name": "spinner", "shape": {"rectangle": {"width": 0.4, "height": 0.4}},
               "motion": {"circle": {"center": [5.5, 7.5], "radius": 1.0, "period": 30.0}},
               "scale": [{"t": 5.0, "value": 1.0}, {"t": 10.0, "value": 1.3}]}
    path = write(tmp_path, scenario(time={"horizon": 20.0, "step": 0.05}, dynamic_obstacles=[spinner]))
    res = runner.invoke(app, ["run", str(path), "--out", str(tmp_path / "o"), "--cache-dir", str(tmp_path / "c"),
                              "--no-pictures"])
    assert res.exit_code in (0, 1) and isinstance(res.exception, (SystemExit, type(None))), res.exception


# A wall across the floor at x = 5 with a 1 m gap at 2.5 < y < 3.5 (0.9 m once the walls are grown by the
# dilation); start and goal low on either side, so that no straight move passes the gap
GAP = {
    "version": 1, "name": "gap", "floor": {"width": 10.0, "height": 6.0}, "time": {"horizon": 60.0, "step": 0.05},
    "planner": {"samples": 400, "dilation": 0.05, "seed": 1},
    "static_obstacles": [
        {"name": "wall-s", "shape": {"rectangle": {"width": 0.4, "height": 2.5}}, "pose": [5.0, 1.25, 0]},
        {"name": "wall-n", "shape": {"rectangle": {"width": 0.4, "height": 2.5}}, "pose": [5.0, 4.75, 0]},
    ],
    "robots": [{"name": "r", "shape": OCTAGON, "start": [1.5, 0.8, 0], "goal": [8.5, 0.8, 0]}],
}
NOT_CONNECTED = "start and goal are not connected on the roadmap (no path even without moving obstacles): "
FITS = "the footprint fits through the free space between start and goal with at least 1 cm to spare, so the roadmap is too sparse there: "


def sub(tmp_path, name):
    (tmp_path / name).mkdir()
    return tmp_path / name


def gap(shape=OCTAGON, planner=None, **robot):
    data = copy.deepcopy(GAP)
    data["planner"].update(planner or {})
    data["robots"][0].update(shape=shape, **robot)
    return data


def test_not_connected_footprint_too_big_for_the_gap(tmp_path):
    big = {"regular": {"sides": 8, "radius": 0.6}}  # 1.1 m across its flats
    assert reasons_of(sub(tmp_path, "a"), gap(big))["r"] == NOT_CONNECTED + (
        "the footprint does not fit through the free space between start and goal (static obstacles grown by"
        " planner.dilation = 0.05 m, floor edges): no roadmap can join them")
    # turning does not help: even the disc inside it at every heading is wider than the gap
    assert reasons_of(sub(tmp_path, "b"), gap(big, rotation=True))["r"] == NOT_CONNECTED + (
        "the footprint does not fit through the free space between start and goal, not even turning on the way"
        " (static obstacles grown by planner.dilation = 0.05 m, floor edges): no roadmap can join them")


def test_not_connected_footprint_fits_with_less_than_a_centimetre(tmp_path):
    tight = {"rectangle": {"width": 0.6, "height": 0.895}}  # 2.5 mm either side in the 0.9 m gap
    assert reasons_of(tmp_path, gap(tight))["r"] == NOT_CONNECTED + (
        "the footprint fits between start and goal only with less than 1 cm to spare somewhere on the way (static"
        " obstacles grown by planner.dilation = 0.05 m), too tight for the roadmap: widen the gap or lower"
        " planner.dilation")


def test_not_connected_roadmap_too_sparse_and_a_denser_one_plans_it(tmp_path):
    # lattice centres 1 m (and 0.5 m) apart miss the 0.35 m band of centres the octagon passes the gap at
    coarse = {"roadmap": {"lattice": {"connect": 8, "cell": 1.0}}, "moves": "roadmap"}
    assert reasons_of(sub(tmp_path, "a"), gap(planner=coarse))["r"] == NOT_CONNECTED + FITS + (
        "use a finer lattice (planner.roadmap.lattice.cell, 1 m now)")
    # the hint is true: a finer lattice plans it
    fine = copy.deepcopy(coarse)
    fine["roadmap"]["lattice"]["cell"] = 0.25
    path = write(tmp_path, gap(planner=fine), "fine.yaml")
    res = runner.invoke(app, ["run", str(path), "--out", str(tmp_path / "fine"), "--cache-dir", str(tmp_path / "c"),
                              "--no-pictures"])
    assert res.exit_code == 0, res.output
    report = validate_plan(load_scenario(path), json.loads((tmp_path / "fine" / "plan.json").read_text()))
    assert report.ok, [str(v) for v in report.violations]
    # a PRM of one sample: the start has no edge to it, and the same hint follows
    assert reasons_of(sub(tmp_path, "b"), gap(planner={"samples": 1}))["r"] == (
        "the start cannot be connected to the roadmap: " + FITS + "raise planner.samples (1 now)")


def test_not_connected_turning_footprint_that_cannot_be_told(tmp_path):
    # a 1.4 x 0.4 m bar passes the gap lengthwise, but must also turn a quarter on the way, which is not worked out
    bar = {"rectangle": {"width": 1.4, "height": 0.4}}
    why = reasons_of(tmp_path, gap(bar, planner={"samples": 1}, rotation=True, goal=[8.5, 0.8, 90]))["r"]
    assert why.endswith(
        ": could not tell whether the turning footprint fits through the free space between start and goal (a disc"
        " around it at every heading does not with 1 cm to spare, a disc inside it at every heading does); if it"
        " does, the roadmap is too sparse: raise planner.samples (1 now)")


def test_not_connected_names_the_leg_whose_footprint_does_not_fit(tmp_path):
    # small to a stop west of the wall, then loaded (1.2 m wide) on the way east
    data = gap(goal=None)
    del data["robots"][0]["goal"]
    data["robots"][0]["legs"] = [
        {"goal": [2.5, 3.0, 0], "dwell": 1.0, "shape": {"rectangle": {"width": 1.2, "height": 1.2}}},
        {"goal": [8.0, 3.0, 0], "dwell": 1.0},
    ]
    assert reasons_of(tmp_path, data)["r"] == NOT_CONNECTED + (
        "the footprint does not fit through the free space between stop 0 and stop 1 (static obstacles grown by"
        " planner.dilation = 0.05 m, floor edges): no roadmap can join them")


# a cart loops round the top band every 6 s: right along the goal's row (over the goal at about 1 s, 7 s, 13 s,
# 19 s, ...), then back along the top edge, clear of it
LOOP = {"name": "loop-cart", "shape": {"rectangle": {"width": 0.6, "height": 0.6}},
        "motion": {"waypoints": [{"t": 0, "pose": [1.5, 8.5, 0]}, {"t": 2, "pose": [9.5, 8.5, 0]},
                                 {"t": 3, "pose": [9.5, 9.5, 0]}, {"t": 5, "pose": [1.5, 9.5, 0]},
                                 {"t": 6, "pose": [1.5, 8.5, 0]}], "repeat": True}}


def test_a_goal_swept_again_and_again_by_a_looping_cart_is_warned_of_with_its_period(tmp_path):
    # the goal must stay free from the arrival to the horizon, so the robot (there at 8 s at the earliest) waits
    # out every pass and arrives after the last one before the horizon (20 s): its arrival follows the horizon
    path = write(tmp_path, scenario(time={"horizon": 20.0, "step": 0.05}, dynamic_obstacles=[LOOP]))
    out = tmp_path / "out"
    res = runner.invoke(app, ["run", str(path), "--out", str(out), "--cache-dir", str(tmp_path / "c"), "--no-pictures"])
    assert res.exit_code == 0, res.output
    plan = json.loads((out / "plan.json").read_text())
    assert validate_plan(load_scenario(path), plan).ok
    arrival = plan["robots"][0]["arrival_time"]
    assert 19.0 < arrival < 20.0, arrival
    m = re.search(r"warning: r's goal \(5\.50, 8\.50\) is swept by loop-cart again and again \(every 6\.0 s, a repeating"
                  r" motion\); the goal must stay free from the arrival to the horizon \(20 s\), so r can arrive only"
                  r" after loop-cart's last pass before it: at ([0-9.]+) s, after waiting ([0-9.]+) s; loop-cart comes"
                  r" again at ([0-9.]+) s, after the horizon, where the plan no longer holds", res.output)
    assert m, res.output
    assert float(m.group(1)) == round(arrival, 2) and float(m.group(2)) > 10.0 and 24.0 < float(m.group(3)) < 25.5
    assert "parks at" not in res.output, res.output  # the one warning says it all


def test_a_goal_a_looping_cart_is_on_at_the_horizon_names_its_period_in_the_reason(tmp_path):
    # the horizon (19 s) falls in a pass over the goal: no wait there lasts to the horizon
    path = write(tmp_path, scenario(time={"horizon": 19.0, "step": 0.05}, dynamic_obstacles=[LOOP]))
    why = reasons_of(tmp_path, scenario(time={"horizon": 19.0, "step": 0.05}, dynamic_obstacles=[LOOP]))["r"]
    m = re.fullmatch(r"the goal is not free for good before the horizon: loop-cart comes back every 6\.0 s \(a"
                     r" repeating motion\) and is there from ([0-9.]+) s to past the horizon \(19 s\), so no wait at"
                     r" the goal lasts to the horizon", why)
    assert m and 18.5 < float(m.group(1)) < 19.0, why
    res = runner.invoke(app, ["run", str(path), "--out", str(tmp_path / "o2"), "--cache-dir", str(tmp_path / "c"),
                              "--no-pictures"])
    assert ("warning: r's goal (5.50, 8.50) is swept by loop-cart again and again (every 6.0 s, a repeating motion);"
            " the goal must stay free from the arrival to the horizon (19 s), so r can arrive only after loop-cart's"
            " last pass before it; r is not planned (its reason says why)") in res.output, res.output
