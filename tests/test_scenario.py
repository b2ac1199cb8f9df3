"""Scenario loading: round trip of every key, one-line errors with their place, hostile input."""

from __future__ import annotations

import json
import os
import textwrap
import threading

import pytest

from swarmplan_cli.scenario import MAX_FILE_BYTES, Scenario, ScenarioError, load_scenario, parse_scenario, scenario_json_schema

FULL = """\
version: 1
name: full-case_1
description: Every key of the format.
floor: {width: 12.0, height: 10.0}
time:
  horizon: 40.0
  step: 0.1
planner:
  samples: 500
  min_edges: 8
  max_edge: 3.5
  dilation: 0.1
  margin: 0.02
  resolution: {translation: 0.04, rotation: 4.0}
  seed: 7
  reorder_attempts: 3
static_obstacles:
  - name: press
    shape: {rectangle: {width: 2.0, height: 1.0}}
    pose: [3.0, 6.0, 90]
  - name: post
    shape: {polygon: [[0, 0], [0.4, 0], [0.4, 0.4], [0, 0.4]]}
    pose: [8, 2]
dynamic_obstacles:
  - name: cart
    shape: {ellipse: {width: 1.5, height: 0.4, points: 12}}
    motion:
      circle: {center: [6, 5], radius: 1.8, period: 12.0, phase: 45, clockwise: true,
               heading: fixed, theta: 30}
  - name: printed-part
    shape: {circle: {radius: 0.3, points: 8}}
    motion:
      waypoints:
        - {t: 0, pose: [6, 2]}
        - {t: 5, pose: [7, 2, 180]}
        - {t: 10, pose: [6, 2, 360]}
      repeat: true
    scale:
      - {t: 0, value: 1.0}
      - {t: 20, value: [1.0, 3.0]}
robots:
  - name: amr1
    shape: {regular: {sides: 8, radius: 0.3}}
    start: [1.0, 1.0, 0]
    goal: [10.0, 9.0, 0]
    speed: 1.5
    rotation: false
    turn_rate: 45.0
    priority: 2
    release: 1.5
  - name: carrier
    shape: {regular: {sides: 8, radius: 0.3}}
    start: [1.0, 8.0]
    rotation: true
    legs:
      - goal: [5.0, 8.5, 90]
        dwell: 3.0
        shape: {rectangle: {width: 1.6, height: 0.6}}
      - goal: [10.0, 5.0]
expect:
  solved: true
  arrival: {amr1: 11.67, carrier: 20}
  tolerance: 0.1
"""

MINIMAL = """\
version: 1
name: tiny
floor: {width: 10, height: 10}
robots:
  - name: r
    shape: {circle: {radius: 0.2}}
    start: [1, 1]
    goal: [9, 9]
"""


def write(tmp_path, text, name="s.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def error_of(tmp_path, text) -> ScenarioError:
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: ")
    return info.value


def edit(base: str, old: str, new: str) -> str:
    assert old in base, old
    return base.replace(old, new, 1)


# --------------------------------------------------------------------------
# Valid files
# --------------------------------------------------------------------------


def test_full_scenario_round_trips(tmp_path):
    sc = load_scenario(write(tmp_path, FULL))
    assert isinstance(sc, Scenario)
    assert (sc.version, sc.name, sc.description) == (1, "full-case_1", "Every key of the format.")
    assert (sc.floor.width, sc.floor.height) == (12.0, 10.0)
    assert (sc.time.horizon, sc.time.step) == (40.0, 0.1)
    p = sc.planner
    assert (p.samples, p.min_edges, p.max_edge, p.dilation, p.margin) == (500, 8, 3.5, 0.1, 0.02)
    assert (p.resolution.translation, p.resolution.rotation, p.seed, p.reorder_attempts) == (0.04, 4.0, 7, 3)

    press, post = sc.static_obstacles
    assert press.shape.rectangle.width == 2.0 and press.pose == (3.0, 6.0, 90.0)
    assert post.shape.polygon[1] == (0.4, 0.0) and post.pose == (8.0, 2.0, 0.0)

    cart, part = sc.dynamic_obstacles
    assert cart.shape.ellipse.points == 12
    c = cart.motion.circle
    assert (c.center, c.radius, c.period, c.phase, c.clockwise, c.heading, c.theta) == (
        (6.0, 5.0), 1.8, 12.0, 45.0, True, "fixed", 30.0)
    assert cart.motion.waypoints is None and cart.scale is None
    assert part.shape.circle.points == 8
    assert [w.t for w in part.motion.waypoints] == [0.0, 5.0, 10.0]
    assert part.motion.waypoints[0].pose == (6.0, 2.0, 0.0)
    assert part.motion.repeat is True
    assert [(k.t, k.value) for k in part.scale] == [(0.0, 1.0), (20.0, (1.0, 3.0))]

    amr, carrier = sc.robots
    assert amr.shape.regular.sides == 8 and amr.goal == (10.0, 9.0, 0.0) and amr.legs is None
    assert (amr.speed, amr.rotation, amr.turn_rate, amr.priority, amr.release) == (1.5, False, 45.0, 2, 1.5)
    assert carrier.goal is None and carrier.start == (1.0, 8.0, 0.0)
    first, second = carrier.legs
    assert (first.goal, first.dwell, first.shape.rectangle.height) == ((5.0, 8.5, 90.0), 3.0, 0.6)
    assert (second.goal, second.dwell, second.shape) == ((10.0, 5.0, 0.0), 0.0, None)

    assert sc.expect.solved is True
    assert sc.expect.arrival == {"amr1": 11.67, "carrier": 20.0}
    assert sc.expect.tolerance == 0.1


def test_defaults(tmp_path):
    sc = load_scenario(write(tmp_path, MINIMAL))
    assert sc.description == "" and sc.expect is None
    assert (sc.time.horizon, sc.time.step) == (60.0, 0.05)
    p = sc.planner
    assert (p.samples, p.min_edges, p.max_edge, p.dilation, p.margin, p.seed, p.reorder_attempts) == (
        1000, 6, None, 0.05, 0.0, 1, 10)
    assert (p.resolution.translation, p.resolution.rotation) == (0.05, 5.0)
    assert sc.static_obstacles == [] and sc.dynamic_obstacles == []
    r = sc.robots[0]
    assert r.shape.circle.points == 16
    assert r.start == (1.0, 1.0, 0.0)
    assert (r.speed, r.rotation, r.turn_rate, r.priority, r.release) == (1.0, False, 90.0, 0, 0.0)


def test_frozen(tmp_path):
    sc = load_scenario(write(tmp_path, MINIMAL))
    with pytest.raises(Exception):
        sc.name = "other"


def test_parse_scenario_uses_source_name():
    assert parse_scenario(MINIMAL, "inline.yaml").name == "tiny"
    with pytest.raises(ScenarioError, match=r"^inline\.yaml: robots\[0\]\.speed: "):
        parse_scenario(MINIMAL + "    speed: 0\n", "inline.yaml")


def test_yaml12_exponent_is_a_number(tmp_path):
    sc = load_scenario(write(tmp_path, edit(MINIMAL, "goal: [9, 9]", "goal: [9, 9]\n    turn_rate: 1e2")))
    assert sc.robots[0].turn_rate == 100.0


def test_utf8_bom_and_comments_accepted(tmp_path):
    path = tmp_path / "bom.yaml"
    path.write_bytes(b"\xef\xbb\xbf# a comment \xc3\xa9\n" + MINIMAL.encode())
    assert load_scenario(path).name == "tiny"


def test_merge_keys_work(tmp_path):
    text = edit(MINIMAL, "robots:\n  - name: r\n    shape: {circle: {radius: 0.2}}\n",
                "robots:\n  - &base\n    name: r\n    shape: {circle: {radius: 0.2}}\n")
    text += "  - <<: *base\n    name: s\n    start: [2, 1]\n    goal: [8, 9]\n"  # robots park apart
    sc = load_scenario(write(tmp_path, text))
    assert [r.name for r in sc.robots] == ["r", "s"]
    assert sc.robots[1].shape == sc.robots[0].shape and sc.robots[1].speed == sc.robots[0].speed
    assert sc.robots[1].goal == (8.0, 9.0, 0.0) and sc.robots[1].start == (2.0, 1.0, 0.0)


# --------------------------------------------------------------------------
# Schema and type errors
# --------------------------------------------------------------------------


@pytest.mark.parametrize(
    "old, new, place, words",
    [
        ("goal: [9, 9]", "goal: [9, 9]\n    speed: -1", "robots[0].speed", "must be greater than 0 (got -1)"),
        ("goal: [9, 9]", "goal: [9, 9]\n    speeed: 1", "robots[0]", "unknown key 'speeed'"),
        ("    goal: [9, 9]\n", "", "robots[0]", "needs a goal or legs"),
        ("    start: [1, 1]\n", "", "robots[0].start", "missing required key"),
        ("version: 1", "version: 2", "version", "unsupported format version 2"),
        ("name: tiny", "name: Tiny", "name", "lowercase letters"),
        ("width: 10,", "width: '10',", "floor.width", "not text"),
        ("width: 10,", "width: yes,", "floor.width", "must be a number, not true or false (got true)"),
        ("goal: [9, 9]", "goal: [9, 9]\n    priority: false", "robots[0].priority", "not true or false (got false)"),
        ("width: 10,", "width: .nan,", "floor.width", "NaN and infinity are not allowed"),
        ("width: 10,", "width: -.inf,", "floor.width", "NaN and infinity are not allowed"),
        ("width: 10,", "width: [1],", "floor.width", "must be a number (got a list)"),
        ("start: [1, 1]", "start: [1, .inf]", "robots[0].start[1]", "NaN and infinity are not allowed"),
        ("start: [1, 1]", "start: [1, 1, 0, 4]", "robots[0].start", "must be [x, y] or [x, y, theta]"),
        ("start: [1, 1]", "start: 1", "robots[0].start", "must be [x, y] or [x, y, theta]"),
        ("{circle: {radius: 0.2}}", "{hexagon: {radius: 0.2}}", "robots[0].shape", "unknown shape kind 'hexagon'"),
        ("{circle: {radius: 0.2}}", "{}", "robots[0].shape", "exactly one of polygon"),
        ("{circle: {radius: 0.2}}", "{circle: {radius: 0.2}, regular: {sides: 3, radius: 1}}",
         "robots[0].shape", "exactly one of"),
        ("{circle: {radius: 0.2}}", "{polygon: [[0, 0], [1, 0]]}", "robots[0].shape.polygon",
         "at least 3 items"),
        ("{circle: {radius: 0.2}}", "{regular: {sides: 2.5, radius: 1}}", "robots[0].shape.regular.sides",
         "whole number"),
        ("goal: [9, 9]", "goal: [9, 9]\n    rotation: 'yes'", "robots[0].rotation", "true or false"),
        ("floor: {width: 10, height: 10}", "floor: [10, 10]", "floor", "must be a mapping with width, height (got a list)"),
        # a mapping written as a list: the keys it needs are named
        ("{circle: {radius: 0.2}}", "[[0, 0], [1, 0], [1, 1]]", "robots[0].shape",
         "must be a mapping with one kind of shape: polygon, rectangle, regular, circle, ellipse (got a list)"),
        ("goal: [9, 9]", "legs: [[9, 9, 0]]", "robots[0].legs[0]",
         "must be a mapping with goal (and optionally dwell, shape) (got a list)"),
        # the robot list that follows becomes the description's text: one problem only
        ("robots:", "robots: []\ndescription: |", "robots", "at least 1 item"),
    ],
)
def test_schema_errors_name_the_place(tmp_path, old, new, place, words):
    exc = error_of(tmp_path, edit(MINIMAL, old, new))
    assert exc.place == place
    assert f": {place}: " in str(exc)
    assert words in str(exc)


def test_planner_order_takes_file_or_shortest_first(tmp_path):
    assert load_scenario(write(tmp_path, MINIMAL)).planner.order == "file"
    ok = MINIMAL.replace("robots:", "planner: {order: shortest-first}\nrobots:")
    assert load_scenario(write(tmp_path, ok)).planner.order == "shortest-first"
    exc = error_of(tmp_path, MINIMAL.replace("robots:", "planner: {order: longest}\nrobots:"))
    assert exc.place == "planner.order" and "'file'" in str(exc) and "'shortest-first'" in str(exc)


def test_unknown_key_suggests_and_lists(tmp_path):
    exc = error_of(tmp_path, edit(MINIMAL, "goal: [9, 9]", "goal: [9, 9]\n    speeed: 1"))
    assert "did you mean 'speed'?" in str(exc)
    assert "allowed: name, shape, start, goal, legs" in str(exc)


def test_typo_reported_before_the_missing_key_it_causes(tmp_path):
    exc = error_of(tmp_path, edit(MINIMAL, "start: [1, 1]", "strat: [1, 1]"))
    assert exc.place == "robots[0]" and "unknown key 'strat'" in str(exc)


def test_top_level_unknown_key(tmp_path):
    exc = error_of(tmp_path, MINIMAL + "robot: []\n")
    assert exc.place == "top level" and "unknown key 'robot'" in str(exc)


def test_scale_pair_error_points_into_the_pair(tmp_path):
    text = MINIMAL + textwrap.dedent("""\
        dynamic_obstacles:
          - name: grow
            shape: {circle: {radius: 0.2}}
            motion: {waypoints: [{t: 0, pose: [5, 5]}]}
            scale: [{t: 0, value: [1, -2]}]
        """)
    exc = error_of(tmp_path, text)
    assert exc.place == "dynamic_obstacles[0].scale[0].value[1]"


def test_limits_are_enforced(tmp_path):
    exc = error_of(tmp_path, MINIMAL + "planner: {samples: 200001}\n")
    assert exc.place == "planner.samples" and "at most 200000" in str(exc)
    exc = error_of(tmp_path, edit(MINIMAL, "width: 10,", "width: 10001,"))
    assert exc.place == "floor.width" and "at most 10000" in str(exc)
    exc = error_of(tmp_path, MINIMAL + "time: {horizon: 1000, step: 0.0001}\n")
    assert exc.place == "time.step" and "at most 2000000" in str(exc)
    robots = "".join(f"  - {{name: r{i}, shape: {{circle: {{radius: 0.1}}}}, start: [1, 1], goal: [1, 1]}}\n"
                     for i in range(1001))
    exc = error_of(tmp_path, MINIMAL.split("robots:")[0] + "robots:\n" + robots)
    assert exc.place == "robots" and "at most 1000" in str(exc)
    exc = error_of(tmp_path, MINIMAL + "planner: {resolution: {translation: 0.000001}}\n")
    assert exc.place == "planner.resolution.translation"


def errors_of(tmp_path, text) -> ScenarioError:
    """The error of a file with several problems: one line each, every line naming the file."""
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    return info.value


def test_every_schema_error_in_one_run(tmp_path):
    # a typo and a negative speed: both, one line each, the first line as for the typo alone
    text = edit(MINIMAL, "goal: [9, 9]", "goal: [9, 9]\n    speed: -1\n    priorty: 2")
    exc = errors_of(tmp_path, text)
    path = tmp_path / "s.yaml"
    lines = str(exc).split("\n")
    assert len(lines) == 2 and len(exc.problems) == 2
    # each line as the message of a file with that error alone (pydantic's order: the speed first)
    speed = error_of(tmp_path, edit(MINIMAL, "goal: [9, 9]", "goal: [9, 9]\n    speed: -1"))
    typo = error_of(tmp_path, edit(MINIMAL, "goal: [9, 9]", "goal: [9, 9]\n    priorty: 2"))
    assert lines == [str(speed), str(typo)]
    assert lines[0] == f"{path}: robots[0].speed: must be greater than 0 (got -1)"
    assert lines[1].startswith(f"{path}: robots[0]: unknown key 'priorty' (did you mean 'priority'?")
    assert (exc.place, exc.message, exc.line) == ("robots[0].speed", "must be greater than 0 (got -1)", None)
    assert exc.problems[1][0] == "robots[0]" and exc.problems[1][1].startswith("unknown key 'priorty'")


def test_errors_in_several_places_are_all_listed(tmp_path):
    text = edit(MINIMAL, "width: 10,", "width: -1,")
    text = edit(text, "{circle: {radius: 0.2}}", "{circle: {radius: 0}}")
    text += "time: {step: 0}\nplaner: {}\n"
    places = [p for p, _, _ in errors_of(tmp_path, text).problems]
    assert sorted(places) == sorted(["floor.width", "time.step", "robots[0].shape.circle.radius", "top level"])


def test_a_misspelt_key_is_not_also_reported_missing(tmp_path):
    exc = errors_of(tmp_path, edit(MINIMAL, "start: [1, 1]", "strat: [1, 1]\n    speed: 0"))
    assert [p for p, _, _ in exc.problems] == ["robots[0]", "robots[0].speed"]
    # an unknown key that is no misspelling of it: the missing key is listed too, after it
    exc = errors_of(tmp_path, edit(MINIMAL, "start: [1, 1]", "origin: [1, 1]"))
    assert [m.split(" (")[0] for _, m, _ in exc.problems] == ["unknown key 'origin'", "missing required key"]


def test_at_most_twenty_errors_then_a_count(tmp_path):
    robots = "".join(f"  - {{name: r{i}, shape: {{circle: {{radius: 0.1}}}}, start: [1, 1], goal: [1, 1], speed: -1}}\n"
                     for i in range(25))
    exc = errors_of(tmp_path, MINIMAL.split("robots:")[0] + "robots:\n" + robots)
    lines = str(exc).split("\n")
    assert len(exc.problems) == 25 and len(lines) == 21
    assert [line.split(": ")[1] for line in lines[:20]] == [f"robots[{i}].speed" for i in range(20)]
    assert lines[-1] == "... and 5 more"
    exactly = "".join(robots.splitlines(keepends=True)[:20])
    assert "more" not in str(errors_of(tmp_path, MINIMAL.split("robots:")[0] + "robots:\n" + exactly))


def test_several_errors_survive_pickling(tmp_path):
    import pickle

    exc = errors_of(tmp_path, edit(MINIMAL, "goal: [9, 9]", "goal: [9, 9]\n    speed: -1\n    priorty: 2"))
    back = pickle.loads(pickle.dumps(exc))
    assert str(back) == str(exc) and back.problems == exc.problems


# --------------------------------------------------------------------------
# Semantic errors
# --------------------------------------------------------------------------


def with_static(shape: str, pose: str = "[5, 5, 0]", name: str = "box") -> str:
    return MINIMAL + f"static_obstacles:\n  - name: {name}\n    shape: {shape}\n    pose: {pose}\n"


@pytest.mark.parametrize(
    "polygon, problem",
    [
        ("[[0, 0], [1, 1], [1, 0], [0, 1]]", "crosses itself"),
        ("[[0, 0], [1, 0], [1, 0], [0, 1]]", "repeats a point"),
        ("[[0, 0], [1, 0], [2, 0]]", "zero area"),
    ],
)
def test_bad_polygons(tmp_path, polygon, problem):
    exc = error_of(tmp_path, with_static(f"{{polygon: {polygon}}}"))
    assert exc.place == "static_obstacles[0].shape"
    assert problem in str(exc) and "'box'" in str(exc)


def test_bad_polygon_in_a_leg_shape(tmp_path):
    text = edit(MINIMAL, "    goal: [9, 9]\n",
                "    legs:\n      - goal: [9, 9]\n        shape: {polygon: [[0, 0], [1, 1], [1, 0], [0, 1]]}\n")
    assert error_of(tmp_path, text).place == "robots[0].legs[0].shape"


def test_duplicate_names_across_kinds(tmp_path):
    text = with_static("{rectangle: {width: 1, height: 1}}", name="r")
    exc = error_of(tmp_path, text)
    assert exc.place == "robots[0].name"
    assert "duplicate name 'r'" in str(exc) and "static_obstacles[0]" in str(exc)


def dynamic(motion: str, scale: str = "") -> str:
    text = MINIMAL + "dynamic_obstacles:\n  - name: cart\n    shape: {circle: {radius: 0.2}}\n"
    text += f"    motion: {motion}\n"
    return text + (f"    scale: {scale}\n" if scale else "")


def test_waypoint_times_must_increase(tmp_path):
    exc = error_of(tmp_path, dynamic("{waypoints: [{t: 0, pose: [1, 1]}, {t: 2, pose: [2, 1]}, {t: 2, pose: [3, 1]}]}"))
    assert exc.place == "dynamic_obstacles[0].motion.waypoints[2].t"


def test_repeat_must_end_where_it_starts(tmp_path):
    exc = error_of(tmp_path, dynamic("{waypoints: [{t: 0, pose: [1, 1]}, {t: 2, pose: [2, 1]}], repeat: true}"))
    assert exc.place == "dynamic_obstacles[0].motion.waypoints[1].pose"
    exc = error_of(tmp_path, dynamic("{waypoints: [{t: 0, pose: [1, 1]}], repeat: true}"))
    assert exc.place == "dynamic_obstacles[0].motion.repeat"


def test_motion_needs_one_kind(tmp_path):
    exc = error_of(tmp_path, dynamic("{}"))
    assert exc.place == "dynamic_obstacles[0].motion" and "exactly one of waypoints, circle" in str(exc)


def test_scale_times_must_increase(tmp_path):
    exc = error_of(tmp_path, dynamic("{circle: {center: [5, 5], radius: 1, period: 4}}",
                                     "[{t: 3, value: 1}, {t: 1, value: 2}]"))
    assert exc.place == "dynamic_obstacles[0].scale[1].t"


def test_goal_and_legs_both_or_empty(tmp_path):
    exc = error_of(tmp_path, edit(MINIMAL, "goal: [9, 9]", "goal: [9, 9]\n    legs: [{goal: [5, 5]}]"))
    assert exc.place == "robots[0]" and "both goal and legs" in str(exc)
    exc = error_of(tmp_path, edit(MINIMAL, "goal: [9, 9]", "legs: []"))
    assert exc.place == "robots[0].legs" and "at least one stop" in str(exc)


@pytest.mark.parametrize(
    "old, new, place, words",
    [
        ("start: [1, 1]", "start: [0.1, 1]", "robots[0].start", "leaves the floor"),
        ("goal: [9, 9]", "goal: [9, 9.9]", "robots[0].goal", "leaves the floor"),
        ("goal: [9, 9]", "goal: [5, 5]", "robots[0].goal", "overlaps static obstacle 'box'"),
        # 0.5 m half-width + 0.05 dilation + ~0.21 circle: clear only without dilation.
        ("goal: [9, 9]", "goal: [5.74, 5]", "robots[0].goal", "grown by dilation 0.05 m"),
        ("goal: [9, 9]", "legs: [{goal: [8, 8]}, {goal: [5, 5]}]", "robots[0].legs[1].goal", "overlaps"),
    ],
)
def test_footprint_must_fit(tmp_path, old, new, place, words):
    exc = error_of(tmp_path, edit(with_static("{rectangle: {width: 1, height: 1}}"), old, new))
    assert exc.place == place and words in str(exc)


def test_footprint_just_clear_of_dilated_obstacle_is_fine(tmp_path):
    text = edit(with_static("{rectangle: {width: 1, height: 1}}"), "goal: [9, 9]", "goal: [5.8, 5]")
    assert load_scenario(write(tmp_path, text)).robots[0].goal[0] == 5.8


def test_leg_goal_uses_shape_in_force_and_new_shape_must_fit(tmp_path):
    base = with_static("{rectangle: {width: 1, height: 1}}")
    # The long shape picked up at the first stop does not fit at the second stop.
    legs = ("legs:\n      - goal: [2, 8]\n        shape: {rectangle: {width: 3, height: 0.2}}\n"
            "      - goal: [6.9, 5]")
    exc = error_of(tmp_path, edit(base, "goal: [9, 9]", legs))
    assert exc.place == "robots[0].legs[1].goal"
    # The small robot fits at the stop, its new long shape does not.
    legs = "legs:\n      - goal: [7, 5]\n        shape: {rectangle: {width: 3, height: 0.2}}"
    exc = error_of(tmp_path, edit(base, "goal: [9, 9]", legs))
    assert exc.place == "robots[0].legs[0].shape" and "new footprint" in str(exc)


def test_fixed_heading_goal_must_match_start(tmp_path):
    exc = error_of(tmp_path, edit(MINIMAL, "goal: [9, 9]", "goal: [9, 9, 90]"))
    assert exc.place == "robots[0].goal" and "rotation: false" in str(exc)
    exc = error_of(tmp_path, edit(MINIMAL, "goal: [9, 9]", "legs: [{goal: [5, 5]}, {goal: [9, 9, 10]}]"))
    assert exc.place == "robots[0].legs[1].goal"
    ok = edit(MINIMAL, "goal: [9, 9]", "goal: [9, 9, 90]\n    rotation: true")
    assert load_scenario(write(tmp_path, ok)).robots[0].goal[2] == 90.0
    same = edit(MINIMAL, "goal: [9, 9]", "goal: [9, 9, 360]")
    assert load_scenario(write(tmp_path, same)).robots[0].goal[2] == 360.0


def test_expect_arrival_names_a_robot(tmp_path):
    exc = error_of(tmp_path, MINIMAL + "expect: {arrival: {ghost: 3}}\n")
    assert exc.place == "expect.arrival.ghost" and "robots: r" in str(exc)


def test_release_before_horizon(tmp_path):
    exc = error_of(tmp_path, edit(MINIMAL, "goal: [9, 9]", "goal: [9, 9]\n    release: 60"))
    assert exc.place == "robots[0].release" and "time.horizon" in str(exc)


# --------------------------------------------------------------------------
# YAML problems and hostile files
# --------------------------------------------------------------------------


def test_yaml_syntax_error_gives_line_and_column(tmp_path):
    exc = error_of(tmp_path, "version: 1\nname: x\nfloor: {width: 1, height: 2\nrobots: []\n")
    assert exc.place.startswith("line ") and ", column " in exc.place
    assert str(exc).startswith(f"{tmp_path / 's.yaml'}: line ")


def test_duplicate_key_is_an_error(tmp_path):
    exc = error_of(tmp_path, edit(MINIMAL, "goal: [9, 9]", "goal: [9, 9]\n    goal: [8, 8]"))
    assert exc.place == "line 9, column 5" and "duplicate key 'goal'" in str(exc)


def test_billion_laughs_is_refused(tmp_path):
    lines = ["a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for i in range(1, 10):
        refs = ", ".join([f"*a{i - 1}"] * 10)
        lines.append(f"a{i}: &a{i} [{refs}]")
    exc = error_of(tmp_path, "\n".join(lines) + "\n")
    assert "aliases expand" in str(exc)


def test_recursive_alias_is_refused(tmp_path):
    exc = error_of(tmp_path, "version: 1\nname: &n [*n]\n")
    assert "contains it" in str(exc)


def test_few_aliases_are_fine(tmp_path):
    text = edit(MINIMAL, "shape: {circle: {radius: 0.2}}", "shape: &s {circle: {radius: 0.2}}")
    text += "static_obstacles: [{name: o, shape: *s, pose: [5, 5]}]\n"
    assert load_scenario(write(tmp_path, text)).static_obstacles[0].shape.circle.radius == 0.2


def test_oversized_file_is_refused_before_reading(tmp_path, monkeypatch):
    from swarmplan_cli.scenario import yaml_reader as scenario

    path = tmp_path / "big.yaml"
    with open(path, "wb") as handle:
        handle.truncate(MAX_FILE_BYTES + 1)

    def no_read(*args, **kwargs):
        raise AssertionError("the file was opened")

    monkeypatch.setattr(scenario, "open", no_read, raising=False)
    with pytest.raises(ScenarioError, match="over the 4 MiB limit"):
        load_scenario(path)


def test_oversized_stream_is_refused(tmp_path):
    path = tmp_path / "pipe"
    os.mkfifo(path)

    def feed():
        try:
            with open(path, "wb") as handle:
                handle.write(b"#" * (MAX_FILE_BYTES + 10))
        except BrokenPipeError:
            pass  # the reader stopped at the limit

    writer = threading.Thread(target=feed, daemon=True)
    writer.start()
    with pytest.raises(ScenarioError, match="larger than the 4 MiB limit"):
        load_scenario(path)
    writer.join(timeout=10)


def test_oversized_text_is_refused():
    with pytest.raises(ScenarioError, match="4 MiB"):
        parse_scenario("#" * (MAX_FILE_BYTES + 1), "big")


@pytest.mark.parametrize("text, kind", [("- 1\n- 2\n", "a list"), ("just text\n", "text 'just text'"),
                                        ("42\n", "42")])
def test_top_level_must_be_a_mapping(tmp_path, text, kind):
    exc = error_of(tmp_path, text)
    assert exc.place == "top level" and f"must be a mapping with version, name, floor, robots (got {kind})" in str(exc)


def test_empty_file(tmp_path):
    assert "empty" in str(error_of(tmp_path, "# nothing\n"))


def test_non_utf8_names_the_byte_offset(tmp_path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes(b"version: 1\nname: caf\xe9\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert "not UTF-8" in str(info.value) and "offset 20" in str(info.value) and "0xe9" in str(info.value)


def test_control_character_refused(tmp_path):
    exc = error_of(tmp_path, "version: 1\nname: a\x00b\n")
    assert exc.place == "line 2, column 8" and "U+0000" in str(exc)


def test_directory_and_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="is a directory"):
        load_scenario(tmp_path)
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario(tmp_path / "nope.yaml")


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads any file")
def test_unreadable_file(tmp_path):
    path = write(tmp_path, MINIMAL)
    path.chmod(0)
    try:
        with pytest.raises(ScenarioError, match="permission denied"):
            load_scenario(path)
    finally:
        path.chmod(0o644)


def test_unsafe_tags_are_refused(tmp_path):
    exc = error_of(tmp_path, "version: !!python/object/apply:os.system ['true']\n")
    assert exc.place.startswith("line 1,")


def test_multiple_documents_refused(tmp_path):
    exc = error_of(tmp_path, MINIMAL + "---\n" + MINIMAL)
    assert exc.place.startswith("line ")


# --------------------------------------------------------------------------
# JSON Schema
# --------------------------------------------------------------------------


def test_json_schema():
    schema = scenario_json_schema()
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert "swarmplan" in schema["title"]
    assert set(schema["required"]) == {"version", "name", "floor", "robots"}
    assert schema["additionalProperties"] is False
    robot = schema["$defs"]["Robot"]
    assert "description" in robot["properties"]["speed"]
    assert robot["properties"]["start"]["minItems"] == 2 and robot["properties"]["start"]["maxItems"] == 3
    assert schema["$defs"]["Planner"]["properties"]["samples"]["maximum"] == 200000
    json.dumps(schema)  # serialisable as is


def test_json_schema_accepts_the_full_example():
    jsonschema = pytest.importorskip("jsonschema")
    import yaml

    jsonschema.Draft202012Validator(scenario_json_schema()).validate(yaml.safe_load(FULL))


def test_node_count_is_bounded(tmp_path, monkeypatch):
    from swarmplan_cli.scenario import yaml_reader as scenario

    monkeypatch.setattr(scenario, "MAX_NODES", 1000)
    exc = error_of(tmp_path, "description: [" + ", ".join(["0"] * 1200) + "]\n")
    assert exc.place.startswith("line 1, column ") and "more than 1000 values" in str(exc)


def test_permission_error_is_reported(tmp_path, monkeypatch):
    from swarmplan_cli.scenario import yaml_reader as scenario

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    path = write(tmp_path, MINIMAL)
    monkeypatch.setattr(scenario, "open", refuse, raising=False)
    with pytest.raises(ScenarioError, match=r": cannot read the file \(permission denied\)$"):
        load_scenario(path)


def test_deep_nesting_is_refused(tmp_path):
    exc = error_of(tmp_path, "description: " + "[" * 2000 + "]" * 2000 + "\n")
    assert "nest" in str(exc)


# --------------------------------------------------------------------------
# Lines of the input checks' errors, and the radians hint
# --------------------------------------------------------------------------


def test_input_check_error_names_its_line(tmp_path):
    exc = error_of(tmp_path, edit(with_static("{rectangle: {width: 1, height: 1}}"), "goal: [9, 9]", "goal: [5, 5]"))
    assert (exc.place, exc.line) == ("robots[0].goal", 8)
    path = tmp_path / "s.yaml"
    assert str(exc) == (f"{path}: line 8: robots[0].goal: the footprint of 'r' overlaps static obstacle 'box'"
                        " grown by dilation 0.05 m")
    # from text, not a file: the same message without the line
    with pytest.raises(ScenarioError) as info:
        parse_scenario(edit(with_static("{rectangle: {width: 1, height: 1}}"), "goal: [9, 9]", "goal: [5, 5]"))
    assert info.value.line is None and str(info.value).startswith("<string>: robots[0].goal: the footprint")


def test_lines_of_loops_headings_and_names(tmp_path):
    text = dynamic("\n      waypoints:\n        - {t: 0, pose: [1, 1]}\n        - {t: 2, pose: [2, 1]}\n"
                   "      repeat: true")
    exc = error_of(tmp_path, text)
    assert (exc.place, exc.line) == ("dynamic_obstacles[0].motion.waypoints[1].pose", 15)
    assert ": line 15: dynamic_obstacles[0].motion.waypoints[1].pose: with repeat: true" in str(exc)
    exc = error_of(tmp_path, edit(MINIMAL, "goal: [9, 9]", "legs:\n      - goal: [5, 5]\n      - goal: [9, 9, 10]"))
    assert (exc.place, exc.line) == ("robots[0].legs[1].goal", 10)
    exc = error_of(tmp_path, with_static("{rectangle: {width: 1, height: 1}}", name="r"))
    assert (exc.place, exc.line) == ("robots[0].name", 5)


def test_line_of_a_default_is_its_enclosing_key_and_merge_keys_are_followed(tmp_path):
    # time.step is left at its default: the line of time
    exc = error_of(tmp_path, MINIMAL + "time:\n  horizon: 200000\n")
    assert (exc.place, exc.line) == ("time.step", 9)
    # the robot's goal comes from a merged mapping: the line where it is written
    text = MINIMAL.replace("robots:", "static_obstacles: [{name: box, shape: {circle: {radius: 1}}, pose: [5, 5]}]\n"
                           "robots:")
    text += "  - <<: &at\n      goal: [5, 5]\n    name: s\n    shape: {circle: {radius: 0.2}}\n    start: [2, 1]\n"
    exc = error_of(tmp_path, text)
    assert (exc.place, exc.line) == ("robots[1].goal", 11)


RADIANS = edit(MINIMAL, "start: [1, 1]\n    goal: [9, 9]",
               "start: [1, 1, 1.5708]\n    goal: [9, 9, -3.1416]\n    rotation: true\n    turn_rate: 1.5")


def test_radians_hint(tmp_path):
    with pytest.warns(UserWarning) as caught:
        load_scenario(write(tmp_path, RADIANS))
    assert [str(w.message) for w in caught] == [
        "robot 'r': angles are in degrees; did you mean start heading 90, goal heading -180 and turn_rate 85.9"
        " (deg/s)?"
    ]
    legs = edit(RADIANS, "goal: [9, 9, -3.1416]", "legs: [{goal: [5, 5, 0]}, {goal: [9, 9, 6.28]}]")
    with pytest.warns(UserWarning, match=r"start heading 90, legs\[0\]\.goal heading 0, legs\[1\]\.goal heading 359\.8 "):
        parse_scenario(legs)


@pytest.mark.parametrize("old, new", [
    ("turn_rate: 1.5", "turn_rate: 90"),                    # a turn rate in degrees
    ("turn_rate: 1.5", "turn_rate: 7"),                     # above 2π
    ("start: [1, 1, 1.5708]", "start: [1, 1, 90]"),         # a heading beyond 2π
    ("start: [1, 1, 1.5708]", "start: [1, 1, -6.2832]"),    # just beyond -2π
    ("1.5708]\n    goal: [9, 9, -3.1416]", "0]\n    goal: [9, 9, 0]"),  # every heading 0
])
def test_no_radians_hint_for_a_normal_robot(tmp_path, old, new):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_scenario(write(tmp_path, edit(RADIANS, old, new)))
        load_scenario(write(tmp_path, MINIMAL))
        load_scenario(write(tmp_path, FULL))
