"""Tests of the independent plan checker (``swarmplan validate``)."""

from __future__ import annotations

import copy
import json
import math

import pytest

from helpers import plan_entry, plan_of
from swarmplan_cli.check import findings, plan_format
from swarmplan_cli.scenario import Scenario
from swarmplan_cli.check import PlanFormatError, ValidationReport, Violation, check_plan_format, format_report, load_plan, validate_plan

OCTAGON = {"regular": {"sides": 8, "radius": 0.3}}


def scenario(**over) -> Scenario:
    """A 10 m x 10 m floor with one press at (5, 8) and one robot driving along y = 1."""
    data = {
        "version": 1,
        "name": "validate-test",
        "floor": {"width": 10.0, "height": 10.0},
        "time": {"horizon": 10.0, "step": 0.05},
        "planner": {"dilation": 0.05, "margin": 0.0},
        "static_obstacles": [
            {"name": "press", "shape": {"rectangle": {"width": 2.0, "height": 1.0}}, "pose": [5.0, 8.0, 0]}
        ],
        "dynamic_obstacles": [],
        "robots": [{"name": "amr1", "shape": OCTAGON, "start": [1.0, 1.0, 0], "goal": [9.0, 1.0, 0], "speed": 1.0}],
    }
    for key, value in over.items():
        data[key] = value
    return Scenario.model_validate(data)


def robot(name, *, start=(1.0, 1.0, 0.0), **over) -> dict:
    out = {"name": name, "shape": OCTAGON, "start": list(start), "speed": 1.0}
    out.update(over)
    return out


STRAIGHT = [[0, 1, 1, 0], [8, 9, 1, 0]]


def kinds(report: ValidationReport) -> set[str]:
    return {v.kind for v in report.violations}


def of_kind(report, kind):
    return [v for v in report.violations if v.kind == kind]


# --------------------------------------------------------------------------- clean plans


def test_clean_plan_passes():
    rep = validate_plan(scenario(), plan_of(plan_entry("amr1", STRAIGHT)))
    assert rep.ok, format_report(rep)
    assert rep.violations == [] and rep.notes == []
    assert rep.checked_times == 801  # every 0.01 s on [0, 8]: sampling ends when everything is at rest
    assert format_report(rep).splitlines()[-1].startswith("OK: no violations")


def test_clean_plan_with_wait_and_two_robots():
    sc = scenario(
        robots=[
            robot("amr1", goal=[9.0, 1.0, 0]),
            robot("amr2", start=(5.0, 3.0, 0.0), goal=[5.0, 5.0, 0]),
        ]
    )
    # amr2 first drives up out of the way; amr1 waits 1 s, then passes under its start
    rows1 = [[0, 1, 1, 0], [1, 1, 1, 0], [9, 9, 1, 0]]
    rows2 = [[0, 5, 3, 0], [2, 5, 5, 0]]
    rep = validate_plan(sc, plan_of(plan_entry("amr2", rows2), plan_entry("amr1", rows1)))
    assert rep.ok, format_report(rep)


def test_touching_floor_boundary_is_allowed():
    rect = {"rectangle": {"width": 0.6, "height": 0.4}}
    sc = scenario(robots=[robot("amr1", start=(1.0, 0.2, 0.0), goal=[9.0, 0.2, 0], shape=rect)])
    rep = validate_plan(sc, plan_of(plan_entry("amr1", [[0, 1, 0.2, 0], [8, 9, 0.2, 0]])))
    assert rep.ok, format_report(rep)


# --------------------------------------------------------------------------- obstacles and floor


def test_driving_through_static_obstacle():
    sc = scenario(robots=[robot("amr1", start=(1.0, 8.0, 0.0), goal=[9.0, 8.0, 0])])
    rep = validate_plan(sc, plan_of(plan_entry("amr1", [[0, 1, 8, 0], [8, 9, 8, 0]])))
    hits = of_kind(rep, "static")
    assert hits and all(v.robot == "amr1" and v.other == "press" for v in hits)
    # the press spans x in [4, 6]; the octagon (radius 0.3) first touches it at x = 3.7
    assert hits[0].time == pytest.approx(2.7, abs=0.011)
    assert "overlaps" in hits[0].detail and "samples" in hits[0].detail
    assert len(hits) == 1  # one collapsed interval
    text = format_report(rep)
    assert "amr1 x press: static:" in text
    assert text.splitlines()[-1].startswith("FAIL: 1 violation")


def test_dilation_margin_is_a_note_with_deepest_intrusion():
    # the press's bottom edge is at y = 7.5, the octagon reaches 0.3 above its centre
    y = 7.5 - 0.3 - 0.02
    sc = scenario(robots=[robot("amr1", start=(1.0, y, 0.0), goal=[9.0, y, 0])])
    rep = validate_plan(sc, plan_of(plan_entry("amr1", [[0, 1, y, 0], [8, 9, y, 0]])))
    assert rep.ok, format_report(rep)
    (note,) = rep.notes
    assert note.kind == "dilation" and note.other == "press"
    assert "deepest intrusion 0.0300 m" in note.detail
    assert 2.7 <= note.time <= 5.3


def test_leaving_the_floor():
    rows = [[0, 1, 1, 0], [4.2, 5, 0.1, 0], [8.4, 9, 1, 0]]
    rep = validate_plan(scenario(), plan_of(plan_entry("amr1", rows)))
    (v,) = of_kind(rep, "floor")
    assert v.robot == "amr1" and v.other is None
    assert "leaves the floor by up to 0.2 m" in v.detail
    assert kinds(rep) == {"floor"}


def _crossing_scenario():
    # a thin bar (2 cm wide) sweeps along +x at 20 m/s and passes over (5, 5) at t = 1.025 s:
    # at t = 1.00 and t = 1.05 it is 0.5 m away on either side of the waiting robot
    bar = {
        "name": "bar",
        "shape": {"rectangle": {"width": 0.02, "height": 2.0}},
        "motion": {"waypoints": [{"t": 0.9, "pose": [2.5, 5.0, 0]}, {"t": 1.15, "pose": [7.5, 5.0, 0]}]},
    }
    return scenario(
        dynamic_obstacles=[bar],
        robots=[robot("amr1", start=(5.0, 5.0, 0.0), goal=[6.0, 5.0, 0])],
    )


def test_fast_thin_obstacle_between_coarse_samples_is_caught():
    sc = _crossing_scenario()
    rows = [[0, 5, 5, 0], [4, 5, 5, 0], [5, 6, 5, 0]]  # waits at (5, 5), no row near t = 1
    plan = plan_of(plan_entry("amr1", rows))
    coarse = validate_plan(sc, plan, dt=0.05)
    # at 0.05 s samples the bar is never over the robot: the check between the instants finds it
    (v,) = coarse.violations
    assert (v.kind, v.robot, v.other) == ("dynamic", "amr1", "bar") and 1.0 < v.time < 1.05
    assert "between the checked instants" in v.detail
    fine = validate_plan(sc, plan)
    (v,) = fine.violations
    assert (v.kind, v.robot, v.other) == ("dynamic", "amr1", "bar")
    assert 1.0 < v.time < 1.05
    assert format_report(fine).startswith(f"t={v.time:.3f} amr1 x bar: dynamic: ")


def test_dynamic_obstacle_scale_multiplies_body_before_rotation():
    # a 1 x 0.2 plate turned 90 degrees at (5, 3); its body y (world x) grows from 1x to 15x
    # over 10 s, so its left edge is at x = 5 - 0.1 (1 + 1.4 t) and meets the robot's
    # right vertex (x = 4.3) at t = 6 / 1.4
    plate = {
        "name": "plate",
        "shape": {"rectangle": {"width": 1.0, "height": 0.2}},
        "motion": {"waypoints": [{"t": 0, "pose": [5.0, 3.0, 90]}]},
        "scale": [{"t": 0, "value": 1.0}, {"t": 10, "value": [1.0, 15.0]}],
    }
    sc = scenario(dynamic_obstacles=[plate], robots=[robot("amr1", start=(4.0, 3.0, 0.0), goal=[4.0, 5.0, 0])])
    leaves_early = [[0, 4, 3, 0], [3, 4, 3, 0], [5, 4, 5, 0]]
    assert validate_plan(sc, plan_of(plan_entry("amr1", leaves_early))).ok
    stays = [[0, 4, 3, 0], [6, 4, 3, 0], [8, 4, 5, 0]]
    (v,) = validate_plan(sc, plan_of(plan_entry("amr1", stays))).violations
    assert (v.kind, v.other) == ("dynamic", "plate")
    assert v.time == pytest.approx(6.0 / 1.4, abs=0.011)


# --------------------------------------------------------------------------- robots


def test_collision_with_parked_robot():
    sc = scenario(
        robots=[robot("amr1", goal=[9.0, 1.0, 0]), robot("amr2", start=(5.0, 3.0, 0.0), goal=[5.0, 1.0, 0])]
    )
    # amr2 (planned first) parks on amr1's lane at t = 2; amr1 drives through it at t ~ 4
    plan = plan_of(plan_entry("amr2", [[0, 5, 3, 0], [2, 5, 1, 0]]), plan_entry("amr1", STRAIGHT))
    rep = validate_plan(sc, plan)
    (v,) = rep.violations
    assert (v.kind, v.robot, v.other) == ("robot", "amr1", "amr2")
    assert v.time == pytest.approx(4.0 - 0.6 + 0.01, abs=0.03)


def test_collision_with_unsolved_robot_at_its_start():
    sc = scenario(
        robots=[robot("amr1", goal=[9.0, 1.0, 0]), robot("amr2", start=(5.0, 1.5, 0.0), goal=[5.0, 9.0, 0])]
    )
    plan = plan_of(plan_entry("amr1", STRAIGHT), plan_entry("amr2", [[0, 5, 1.5, 0]], solved=False))
    rep = validate_plan(sc, plan)
    (v,) = rep.violations
    # amr1 is blamed although planned first: the unsolved amr2 could only sit at its start
    assert (v.kind, v.robot, v.other) == ("robot", "amr1", "amr2")
    # even if the unsolved robot's trajectory claims it left, it is checked at its start
    moved = plan_of(plan_entry("amr1", STRAIGHT), plan_entry("amr2", [[0, 5, 1.5, 0], [1, 5, 2.5, 0]], solved=False))
    rep = validate_plan(sc, moved)
    assert kinds(rep) == {"robot", "start"}


def test_robot_margin_is_a_note():
    sc = scenario(
        planner={"dilation": 0.05, "margin": 0.2},
        robots=[robot("amr1", goal=[9.0, 1.0, 0]), robot("amr2", start=(5.0, 1.7, 0.0), goal=[5.0, 9.0, 0])],
    )
    plan = plan_of(plan_entry("amr1", STRAIGHT), plan_entry("amr2", [[0, 5, 1.7, 0]], solved=False))
    rep = validate_plan(sc, plan)
    assert rep.ok, format_report(rep)
    (n,) = rep.notes
    assert n.kind == "margin" and {n.robot, n.other} == {"amr1", "amr2"}
    assert "clearance 0.1000 m" in n.detail  # 0.7 between centres minus 2 x 0.3
    assert n.time == pytest.approx(4.0)


# --------------------------------------------------------------------------- rows: speed, poses, times


def test_speed_breach():
    rep = validate_plan(scenario(), plan_of(plan_entry("amr1", [[0, 1, 1, 0], [4, 9, 1, 0]])))
    (v,) = rep.violations
    assert v.kind == "speed" and v.time == 0.0
    assert "up to 2 m/s" in v.detail


def test_speed_at_the_limit_is_fine_and_jumps_are_not():
    assert validate_plan(scenario(), plan_of(plan_entry("amr1", STRAIGHT))).ok
    rows = [[0, 1, 1, 0], [4, 5, 1, 0], [4, 5.5, 1, 0], [7.5, 9, 1, 0]]
    (v,) = validate_plan(scenario(), plan_of(plan_entry("amr1", rows))).violations
    assert v.kind == "speed" and "zero time" in v.detail and v.time == 4.0


def test_rotation_when_rotation_is_false():
    rows = [[0, 1, 1, 0], [4, 5, 1, 0], [5, 5, 1, 45], [6, 5, 1, 0], [10, 9, 1, 0]]
    rep = validate_plan(scenario(), plan_of(plan_entry("amr1", rows)))
    assert kinds(rep) == {"speed"}
    (v,) = rep.violations  # the two turning rows collapse into one stretch
    assert "rotation false" in v.detail and v.time == 4.0


def test_turn_rate_when_rotation_is_true():
    sc = scenario(robots=[robot("amr1", goal=[9.0, 1.0, 0], rotation=True, turn_rate=90.0)])
    ok = [[0, 1, 1, 0], [4, 5, 1, 0], [5, 5, 1, 90], [6, 5, 1, 0], [10, 9, 1, 0]]
    assert validate_plan(sc, plan_of(plan_entry("amr1", ok))).ok
    fast = [[0, 1, 1, 0], [4, 5, 1, 0], [4.5, 5, 1, 90], [5.5, 5, 1, 0], [9.5, 9, 1, 0]]
    (v,) = validate_plan(sc, plan_of(plan_entry("amr1", fast))).violations
    assert v.kind == "speed" and "turn rate" in v.detail and "180" in v.detail


def test_start_goal_horizon_release():
    late = [[0.5, 1, 1, 0], [8.5, 9, 1, 0]]
    assert kinds(validate_plan(scenario(), plan_of(plan_entry("amr1", late)))) == {"start"}
    off = [[0, 1.2, 1, 0], [8, 9, 1, 0]]
    assert kinds(validate_plan(scenario(), plan_of(plan_entry("amr1", off)))) == {"start"}
    short = [[0, 1, 1, 0], [7, 8, 1, 0]]
    (v,) = validate_plan(scenario(), plan_of(plan_entry("amr1", short))).violations
    assert v.kind == "goal" and "(8.000, 1.000" in v.detail
    wrong_arrival = plan_of(plan_entry("amr1", STRAIGHT, arrival_time=7.5))
    wrong_arrival["makespan"] = wrong_arrival["sum_of_arrival_times"] = 7.5
    (v,) = validate_plan(scenario(), wrong_arrival).violations
    assert v.kind == "goal" and "arrival_time" in v.detail
    slow = [[0, 1, 1, 0], [3, 1, 1, 0], [11, 9, 1, 0]]
    (v,) = validate_plan(scenario(), plan_of(plan_entry("amr1", slow))).violations
    assert v.kind == "horizon" and v.time == 11.0

    sc = scenario(robots=[robot("amr1", goal=[9.0, 1.0, 0], release=2.0)])
    (v,) = validate_plan(sc, plan_of(plan_entry("amr1", STRAIGHT))).violations
    assert v.kind == "release" and v.time == 0.0
    waited = [[0, 1, 1, 0], [2, 1, 1, 0], [10, 9, 1, 0]]
    assert validate_plan(sc, plan_of(plan_entry("amr1", waited))).ok
    early = [[0, 1, 1, 0], [1.5, 1, 1, 0], [9.5, 9, 1, 0]]
    (v,) = validate_plan(sc, plan_of(plan_entry("amr1", early))).violations
    assert v.kind == "release" and v.time == 1.5


def test_goal_heading_modulo_360():
    sc = scenario(robots=[robot("amr1", goal=[9.0, 1.0, 90], rotation=True)])
    rows = [[0, 1, 1, 0], [8, 9, 1, 450]]  # 450 deg in 8 s is within 90 deg/s
    assert validate_plan(sc, plan_of(plan_entry("amr1", rows))).ok


def test_summary_block_is_checked():
    plan = plan_of(plan_entry("amr1", STRAIGHT))
    plan["makespan"] = 9.0
    (v,) = validate_plan(scenario(), plan).violations
    assert v.kind == "summary" and "makespan" in v.detail
    plan = plan_of(plan_entry("amr1", [[0, 1, 1, 0]], solved=False))
    plan["solved"] = True
    assert kinds(validate_plan(scenario(), plan)) == {"summary"}


def test_many_intervals_are_collapsed():
    # dip out of the floor five times: three intervals are listed, the rest summarised
    rows, t, x = [[0, 1, 1, 0]], 0.0, 1.0
    for _ in range(5):
        for y in (0.2, 1.0):
            t, x = t + 0.9, x + 0.3
            rows.append([t, x, y, 0])
    rows.append([t + 9 - x, 9, 1, 0])
    sc = scenario(time={"horizon": 20.0, "step": 0.05})
    rep = validate_plan(sc, plan_of(plan_entry("amr1", rows)))
    floor = of_kind(rep, "floor")
    assert len(floor) == findings.MAX_RUNS
    assert kinds(rep) == {"floor"}
    assert "2 more interval(s)" in floor[-1].detail
    assert all("samples" in v.detail for v in floor)


# --------------------------------------------------------------------------- legs and footprints

RECT = {"rectangle": {"width": 1.6, "height": 0.6}}


def _carrier_scenario(leg_shape=RECT, extra_robots=()):
    carrier = {
        "name": "carrier",
        "shape": OCTAGON,
        "start": [1.0, 1.0, 0],
        "speed": 1.0,
        "legs": [
            {"goal": [4.0, 1.0, 0], "dwell": 1.0, "shape": leg_shape},
            {"goal": [8.0, 1.0, 0], "dwell": 0.0},
        ],
    }
    return scenario(robots=[carrier, *extra_robots])


CARRIER_ROWS = [[0, 1, 1, 0], [3, 4, 1, 0], [4, 4, 1, 0], [8, 8, 1, 0]]


def _carrier_entry(switch=4.0, shapes=(OCTAGON, RECT), rows=CARRIER_ROWS, stops=True):
    extra = {"footprints": [{"from": 0.0, "shape": shapes[0]}, {"from": switch, "shape": shapes[1]}]}
    if stops:
        extra["stops"] = [
            {"goal": [4.0, 1.0, 0], "arrival_time": 3.0, "depart_time": 4.0},
            {"goal": [8.0, 1.0, 0], "arrival_time": 8.0, "depart_time": 8.0},
        ]
    return plan_entry("carrier", rows, **extra)


def test_legs_clean_plan_passes():
    sc = _carrier_scenario()
    assert validate_plan(sc, plan_of(_carrier_entry())).ok
    assert validate_plan(sc, plan_of(_carrier_entry(stops=False))).ok


def test_footprint_switch_before_dwell_ends():
    rep = validate_plan(_carrier_scenario(), plan_of(_carrier_entry(switch=3.0)))
    (v,) = rep.violations
    assert v.kind == "footprint" and v.time == 3.0 and "to 3.990" in v.detail


def test_footprint_smaller_than_scenario():
    rep = validate_plan(_carrier_scenario(), plan_of(_carrier_entry(shapes=(OCTAGON, OCTAGON))))
    (v,) = rep.violations
    assert v.kind == "footprint" and v.time == pytest.approx(4.0, abs=0.011)


def test_dwell_not_honoured_and_stop_missed():
    rows = [[0, 1, 1, 0], [3, 4, 1, 0], [3.5, 4, 1, 0], [7.5, 8, 1, 0]]
    rep = validate_plan(_carrier_scenario(), plan_of(_carrier_entry(rows=rows, switch=3.5, stops=False)))
    assert "stop" in kinds(rep)
    rows = [[0, 1, 1, 0], [3, 4, 1.5, 0], [4, 4, 1.5, 0], [8.1, 8, 1, 0]]
    rep = validate_plan(_carrier_scenario(), plan_of(_carrier_entry(rows=rows, stops=False)))
    (v,) = of_kind(rep, "stop")
    assert "never reaches stop 0" in v.detail


def test_declared_footprint_is_used_for_collisions():
    tall = {"rectangle": {"width": 1.6, "height": 1.2}}  # y in [0.4, 1.6] on the lane
    blocker = robot("amr2", start=(6.0, 1.8, 0.0), goal=[6.0, 9.0, 0])  # octagon bottom at y = 1.5
    sc = _carrier_scenario(leg_shape=tall, extra_robots=[blocker])
    plan = plan_of(_carrier_entry(shapes=(OCTAGON, tall)), plan_entry("amr2", [[0, 6, 1.8, 0]], solved=False))
    rep = validate_plan(sc, plan)
    (v,) = rep.violations
    assert v.kind == "robot" and {v.robot, v.other} == {"carrier", "amr2"}
    assert 4.0 < v.time < 6.0


# --------------------------------------------------------------------------- format errors


def _bad(plan, match, sc=None):
    with pytest.raises(PlanFormatError, match=match):
        check_plan_format(plan, sc or scenario())
    with pytest.raises(PlanFormatError, match=match):
        validate_plan(sc or scenario(), plan)


def test_malformed_plans():
    good = plan_of(plan_entry("amr1", STRAIGHT))
    check_plan_format(good, scenario())

    p = copy.deepcopy(good)
    p["format"] = "swarmplan-plan/2"
    _bad(p, r"^format: expected 'swarmplan-plan/1'")
    p = copy.deepcopy(good)
    del p["robots"]
    _bad(p, r"^plan: missing key 'robots'")
    p = copy.deepcopy(good)
    del p["robots"][0]["trajectory"]
    _bad(p, r"^robots\[0\]: missing key 'trajectory'")
    p = copy.deepcopy(good)
    p["robots"][0]["trajectory"] = [[0, 1, 1, 0], [4, 5, 1, 0], [3, 9, 1, 0]]
    _bad(p, r"^robots\[0\]\.trajectory\[2\]: t decreases")
    p = copy.deepcopy(good)
    p["robots"][0]["trajectory"][1][2] = math.nan
    _bad(p, r"^robots\[0\]\.trajectory\[1\]: y: must be a finite number")
    p = copy.deepcopy(good)
    p["robots"][0]["trajectory"][1][0] = "8"
    _bad(p, r"trajectory\[1\]: t: must be a number, not a string")
    p = copy.deepcopy(good)
    p["robots"][0]["trajectory"][1] = [8, 9, 1]
    _bad(p, r"trajectory\[1\]: must be a row")
    p = copy.deepcopy(good)
    p["robots"][0]["trajectory"] = []
    _bad(p, r"at least one row")
    p = copy.deepcopy(good)
    p["robots"][0]["solved"] = 1
    _bad(p, r"robots\[0\]\.solved: must be true or false")
    p = copy.deepcopy(good)
    p["robots"][0]["arrival_time"] = None
    _bad(p, r"robots\[0\]\.arrival_time: a solved robot needs a number")
    p = copy.deepcopy(good)
    p["robots"][0]["name"] = "ghost"
    _bad(p, r"robots\[0\]\.name: robot 'ghost' is not in the scenario")
    p = copy.deepcopy(good)
    p["robots"].append(copy.deepcopy(p["robots"][0]))
    _bad(p, r"robots\[1\]\.name: robot 'amr1' already appears")
    p = copy.deepcopy(good)
    p["robots"] = []
    _bad(p, r"scenario robot 'amr1' is missing")
    p = copy.deepcopy(good)
    p["robots"][0]["footprints"] = [{"from": 0.0, "shape": {"polygon": [[0, 0], [1, 1], [1, 0], [0, 1]]}}]
    _bad(p, r"robots\[0\]\.footprints\[0\]\.shape: polygon crosses itself")
    p = copy.deepcopy(good)
    p["robots"][0]["footprints"] = [{"from": 0.0, "shape": {"square": 1}}]
    _bad(p, r"robots\[0\]\.footprints\[0\]\.shape")
    _bad([1, 2], r"must be a JSON object")


def test_load_plan(tmp_path, monkeypatch):
    good = plan_of(plan_entry("amr1", STRAIGHT))
    f = tmp_path / "plan.json"
    f.write_text(json.dumps(good), encoding="utf-8")
    assert load_plan(f) == good

    f.write_text('{"format": NaN}', encoding="utf-8")
    with pytest.raises(PlanFormatError, match="NaN is not a JSON number"):
        load_plan(f)
    f.write_text('{"a": 1, "a": 2}', encoding="utf-8")
    with pytest.raises(PlanFormatError, match="duplicate key 'a'"):
        load_plan(f)
    f.write_text("[1, 2]", encoding="utf-8")
    with pytest.raises(PlanFormatError, match="top level must be a JSON object"):
        load_plan(f)
    f.write_text('{"format": ', encoding="utf-8")
    with pytest.raises(PlanFormatError, match=r"line 1 column"):
        load_plan(f)
    f.write_bytes(b'{"name": "\xff"}')
    with pytest.raises(PlanFormatError, match="not UTF-8"):
        load_plan(f)
    with pytest.raises(PlanFormatError, match="cannot read"):
        load_plan(tmp_path / "missing.json")
    monkeypatch.setattr(plan_format, "MAX_PLAN_BYTES", 10)
    f.write_text(json.dumps(good), encoding="utf-8")
    with pytest.raises(PlanFormatError, match="64 MiB"):
        load_plan(f)


def test_bad_dt():
    with pytest.raises(ValueError):
        validate_plan(scenario(), plan_of(plan_entry("amr1", STRAIGHT)), dt=0)


# --------------------------------------------------------------------------- report and speed


def test_format_report_lines():
    rep = ValidationReport(
        [Violation(3.2, "amr1", "cart", "dynamic", "touches at t=3.200"), Violation(0.0, "amr1", None, "start", "x")],
        [],
        10,
    )
    lines = format_report(rep).splitlines()
    assert lines[0] == "t=3.200 amr1 x cart: dynamic: touches at t=3.200"
    assert lines[1] == "t=0.000 amr1: start: x"
    assert lines[-1] == "FAIL: 2 violations, 0 notes, 10 instants checked"


def test_hundred_robots_four_thousand_samples():
    # 100 robots in 10 lanes of 10, all driving +x at 0.2 m/s for 40 s, 0.55 m apart (margin 0.1 m
    # makes every neighbour a candidate), with a circling cart and a static post
    robots, entries = [], []
    for k in range(100):
        lane, col = divmod(k, 10)
        x0, y = 0.5 + 0.7 * col, 0.5 + 0.55 * lane
        robots.append(
            robot(f"r{k}", start=(x0, y, 0.0), goal=[x0 + 8.0, y, 0], shape={"regular": {"sides": 8, "radius": 0.25}})
        )
        entries.append(plan_entry(f"r{k}", [[0, x0, y, 0], [40, x0 + 8.0, y, 0]]))
    sc = scenario(
        floor={"width": 20.0, "height": 20.0},
        time={"horizon": 40.0, "step": 0.05},
        planner={"dilation": 0.05, "margin": 0.1},
        static_obstacles=[{"name": "post", "shape": {"rectangle": {"width": 0.4, "height": 0.4}}, "pose": [18, 18, 0]}],
        dynamic_obstacles=[
            {
                "name": "cart",
                "shape": {"rectangle": {"width": 1.5, "height": 0.4}},
                "motion": {"circle": {"center": [15, 15], "radius": 2.0, "period": 12.0}},
            }
        ],
        robots=robots,
    )
    rep = validate_plan(sc, plan_of(*entries))  # its speed is measured by `make bench`, not asserted here
    assert rep.checked_times == 4001
    assert rep.ok, format_report(rep)[:2000]


def test_legs_robot_without_footprints_is_checked_with_the_scenarios():
    tall = {"rectangle": {"width": 1.6, "height": 1.2}}
    blocker = robot("amr2", start=(6.0, 1.8, 0.0), goal=[6.0, 9.0, 0])
    sc = _carrier_scenario(leg_shape=tall, extra_robots=[blocker])
    carrier = plan_entry("carrier", CARRIER_ROWS)  # no footprints, no stops
    rep = validate_plan(sc, plan_of(carrier, plan_entry("amr2", [[0, 6, 1.8, 0]], solved=False)))
    assert kinds(rep) == {"footprint", "robot"}
    (v,) = of_kind(rep, "robot")
    assert v.robot == "carrier" and 4.0 < v.time < 6.0


def test_unsolved_robot_with_legs_and_other_scenario_name():
    plan = plan_of(plan_entry("carrier", [[0, 1, 1, 0]], solved=False))
    plan["scenario"]["name"] = "something-else"
    rep = validate_plan(_carrier_scenario(), plan)
    assert rep.ok, format_report(rep)
    (n,) = rep.notes
    assert n.kind == "scenario" and "something-else" in n.detail


def test_plan_rows_beyond_the_horizon_are_sampled():
    # arrives late (a horizon violation) and on the way, after the horizon, drives through the press
    sc = scenario(robots=[robot("amr1", start=(1.0, 8.0, 0.0), goal=[9.0, 8.0, 0])])
    rows = [[0, 1, 8, 0], [10, 1, 8, 0], [18, 9, 8, 0]]
    rep = validate_plan(sc, plan_of(plan_entry("amr1", rows)))
    assert kinds(rep) == {"horizon", "static"}


def test_contacts_between_the_sampled_instants_are_found():
    """Bodies that meet for a few milliseconds between two sampled instants (fuzzing found the validator
    blind to them): two thin robots crossing, a bullet crossing a parked robot, a turn past a wall, a robot
    sweeping a post's corner; clear passes at the same places are not flagged."""
    thin = {"rectangle": {"width": 0.02, "height": 1.0}}
    dot = {"rectangle": {"width": 0.02, "height": 0.02}}
    sc = scenario(static_obstacles=[], robots=[
        robot("a", shape=thin, start=(2.0, 2.0, 0.0), goal=[2.0, 2.1, 0], speed=10.0),
        robot("b", shape=dot, start=(1.0, 2.0, 0.0), goal=[3.0, 2.0, 0], speed=10.0)])
    # b crosses a's line x = 2 at t = 0.105, between the 0.01 s instants, in 2 ms
    plan = plan_of(plan_entry("a", [[0, 2, 2, 0], [0.01, 2, 2.1, 0]]),
                   plan_entry("b", [[0, 1, 2, 0], [0.005, 1, 2, 0], [0.205, 3, 2, 0]]))
    (v,) = validate_plan(sc, plan).violations
    assert (v.kind, v.robot, v.other) == ("robot", "b", "a") and 0.103 <= v.time <= 0.107  # b, listed later
    sc = scenario(static_obstacles=[], robots=[
        robot("a", shape=thin, start=(2.0, 2.0, 0.0), goal=[2.0, 2.1, 0], speed=10.0),
        robot("b", shape=dot, start=(1.0, 2.7, 0.0), goal=[3.0, 2.7, 0], speed=10.0)])
    clear = plan_of(plan_entry("a", [[0, 2, 2, 0], [0.01, 2, 2.1, 0]]),
                    plan_entry("b", [[0, 1, 2.7, 0], [0.005, 1, 2.7, 0], [0.205, 3, 2.7, 0]]))
    assert validate_plan(sc, clear).ok  # 0.1 m over its top end

    bullet = {"name": "bullet", "shape": {"rectangle": {"width": 0.1, "height": 0.1}},
              "motion": {"waypoints": [{"t": 5.002, "pose": [0.0, 2.0, 0]}, {"t": 5.008, "pose": [10.0, 2.0, 0]}]}}
    sc = scenario(static_obstacles=[], dynamic_obstacles=[bullet], robots=[robot("a", goal=[3.0, 2.0, 0])])
    arrive = [[0, 1, 1, 0], [math.sqrt(5.0), 3, 2, 0]]
    (v,) = validate_plan(sc, plan_of(plan_entry("a", arrive))).violations
    assert (v.kind, v.robot, v.other) == ("dynamic", "a", "bullet") and 5.003 < v.time < 5.0045
    away = [[0, 1, 1, 0], [2.0, 3, 1, 0]]  # parked a metre below the bullet's line
    sc = scenario(static_obstacles=[], dynamic_obstacles=[bullet], robots=[robot("a", goal=[3.0, 1.0, 0])])
    assert validate_plan(sc, plan_of(plan_entry("a", away))).ok

    # a 4 m bar turning in place by 90 degrees in 0.01 s sweeps a post's corner between the two instants
    bar = {"rectangle": {"width": 4.0, "height": 0.02}}
    post = {"name": "post", "shape": {"rectangle": {"width": 0.3, "height": 0.3}}, "pose": [5.45, 5.59, 2.5]}
    sc = scenario(static_obstacles=[post], planner={"dilation": 0.0, "margin": 0.0},
                  robots=[robot("bar", shape=bar, start=(4.0, 4.0, 0.0), goal=[4.0, 4.0, 90], rotation=True,
                                turn_rate=10000.0)])
    (v,) = validate_plan(sc, plan_of(plan_entry("bar", [[0, 4, 4, 0], [0.01, 4, 4, 90]]))).violations
    assert (v.kind, v.robot, v.other) == ("static", "bar", "post") and 0.0 < v.time < 0.01
    # and a needle turning past the wall at x = 10 (its tip bows out between the instants)
    needle = {"polygon": [[-1.5, 0], [0, -0.05], [1.5, 0], [0, 0.05]]}
    sc = scenario(static_obstacles=[], robots=[robot("n", shape=needle, start=(8.52, 3.0, -45.0), goal=[8.52, 3.0, 45],
                                                      rotation=True, turn_rate=10000.0)])
    (v,) = validate_plan(sc, plan_of(plan_entry("n", [[0, 8.52, 3, -45], [0.01, 8.52, 3, 45]]))).violations
    assert (v.kind, v.robot) == ("floor", "n") and 0.0 < v.time < 0.01


def test_an_origin_outside_its_polygon_is_no_sure_hit_and_an_old_footprint_counts_to_its_end():
    """Two validator bugs a fuzzing helper found: a robot parked 0.2 m inside the notch of a U-shaped obstacle
    (whose origin lies in the notch, outside its polygon) was a 'sure hit' by the inner-disc shortcut; and a
    fast cart meeting a robot's old 1 m footprint in the 3 ms before its 0.2 m one applied was not seen,
    because the instant after showed the new one."""
    from pathlib import Path

    from swarmplan_cli.scenario import load_scenario

    data = Path(__file__).parent / "data"
    sc = load_scenario(data / "validator-origin-outside.yaml")
    assert validate_plan(sc, load_plan(data / "validator-origin-outside.plan.json")).ok
    sc = load_scenario(data / "validator-footprint-switch.yaml")
    (v,) = validate_plan(sc, load_plan(data / "validator-footprint-switch.plan.json")).violations
    assert (v.kind, v.robot, v.other) == ("dynamic", "a", "cart") and 5.0 < v.time < 5.005
