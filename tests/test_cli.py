"""The command line through Typer's CliRunner: exit codes, messages, files written."""

import copy
import json
import os
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from helpers import BASE, write
from swarmplan_cli.cli import app
from swarmplan_cli.scenario import load_scenario
from swarmplan_cli.check import validate_plan

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args], catch_exceptions=False)


def run_plan(tmp_path, scenario, *extra):
    out = tmp_path / "out"
    res = invoke("run", scenario, "--out", out, "--cache-dir", tmp_path / "cache", "--no-pictures", "--no-gif", *extra)
    plan = json.loads((out / "plan.json").read_text()) if (out / "plan.json").exists() else None
    return res, plan


def assert_valid(scenario_path, plan):
    report = validate_plan(load_scenario(scenario_path), plan)
    assert report.ok, [str(v) for v in report.violations]


def test_run_paper_case_1_writes_a_valid_plan(tmp_path):
    res, plan = run_plan(tmp_path, SCENARIOS / "paper-case-1.yaml")
    assert res.exit_code == 0, res.output
    assert plan["format"] == "swarmplan-plan/1" and plan["solved"]
    r = plan["robots"][0]
    assert r["trajectory"][0][0] == 0.0 and r["trajectory"][-1][0] == r["arrival_time"]
    assert plan["makespan"] == r["arrival_time"] == plan["sum_of_arrival_times"]
    assert "amr1" in res.output and "makespan" in res.output
    assert_valid(SCENARIOS / "paper-case-1.yaml", plan)
    v = invoke("validate", SCENARIOS / "paper-case-1.yaml", tmp_path / "out" / "plan.json")
    assert v.exit_code == 0 and "no violations" in v.output


def test_same_seed_same_plan_with_and_without_cache(tmp_path):
    sc = SCENARIOS / "paper-case-2.yaml"
    _, first = run_plan(tmp_path, sc)
    _, second = run_plan(tmp_path, sc)
    assert first["roadmaps"][0]["cached"] is False and second["roadmaps"][0]["cached"] is True
    for doc in (first, second):
        doc.pop("timing")
        for rm in doc["roadmaps"]:
            rm.pop("cached")
    assert first == second
    assert_valid(sc, first)


def test_seed_option_changes_the_roadmap(tmp_path):
    _, a = run_plan(tmp_path, SCENARIOS / "paper-case-1.yaml")
    _, b = run_plan(tmp_path, SCENARIOS / "paper-case-1.yaml", "--seed", "5")
    assert a["roadmaps"][0]["key"] != b["roadmaps"][0]["key"] and b["settings"]["seed"] == 5
    assert_valid(SCENARIOS / "paper-case-1.yaml", b)


def test_unsolvable_exits_1_with_reason(tmp_path):
    res, plan = run_plan(tmp_path, SCENARIOS / "paper-case-3-no-rotation.yaml")
    assert res.exit_code == 1
    r = plan["robots"][0]
    assert not plan["solved"] and plan["makespan"] is None and r["arrival_time"] is None
    assert len(r["trajectory"]) == 1 and r["reason"]
    assert "reason:" in res.output
    assert_valid(SCENARIOS / "paper-case-3-no-rotation.yaml", plan)


def test_run_with_pictures(tmp_path):
    out = tmp_path / "pics"
    res = invoke("run", SCENARIOS / "paper-case-1.yaml", "--out", out, "--cache-dir", tmp_path / "c",
                 "--frames", "4", "--dpi", "40")
    assert res.exit_code == 0, res.output
    for name in ("plan.json", "snapshots.png", "animation.gif", "roadmap.png", "intervals.png"):
        assert (out / name).stat().st_size > 0
    again = invoke("render", SCENARIOS / "paper-case-1.yaml", out / "plan.json", "--out", tmp_path / "r",
                   "--no-gif", "--dpi", "40", "--at", "3.0")
    assert again.exit_code == 0, again.output
    assert (tmp_path / "r" / "snapshots.png").exists() and (tmp_path / "r" / "intervals.png").exists()


@pytest.mark.parametrize("change, place", [
    ({"robots": [{"name": "r1", "shape": {"regular": {"sides": 8, "radius": 0.3}}, "start": [1, 1, 0], "goal": [9, 9, 0], "speed": -1}]}, "robots[0].speed"),
    ({"floor": {"width": 10.0, "height": "wide"}}, "floor.height"),
    ({"robots": [{"name": "r1", "shape": {"regular": {"sides": 8, "radius": 0.3}}, "start": [5, 5, 0], "goal": [9, 9, 0]}]}, "robots[0].start"),
    ({"static_obstacles": [{"name": "x", "shape": {"polygon": [[0, 0], [1, 1], [1, 0], [0, 1]]}, "pose": [5, 5, 0]}]}, "static_obstacles[0].shape"),
])
def test_bad_input_exits_2_with_place_and_writes_nothing(tmp_path, change, place):
    path = write(tmp_path, {**BASE, **change})
    out = tmp_path / "never"
    res = runner.invoke(app, ["run", str(path), "--out", str(out), "--cache-dir", str(tmp_path / "c")])
    assert res.exit_code == 2
    assert place in res.output and str(path) in res.output
    assert "Traceback" not in res.output
    assert not out.exists() and not (tmp_path / "c").exists()


def test_missing_file_and_directory(tmp_path):
    for target in (tmp_path / "nope.yaml", tmp_path):
        res = runner.invoke(app, ["run", str(target)])
        assert res.exit_code == 2 and "Traceback" not in res.output


def test_schema_is_json_schema():
    res = invoke("schema")
    schema = json.loads(res.output)
    assert res.exit_code == 0 and "robots" in schema["properties"]


def test_build_roadmap_reports_cache(tmp_path):
    sc = write(tmp_path, BASE)
    a = invoke("build-roadmap", sc, "--cache-dir", tmp_path / "c", "--json")
    b = invoke("build-roadmap", sc, "--cache-dir", tmp_path / "c", "--json")
    ra, rb = json.loads(a.output)["roadmaps"][0], json.loads(b.output)["roadmaps"][0]
    assert (ra["cached"], rb["cached"]) == (False, True)
    assert ra["nodes"] == 300 and Path(ra["file"]).exists()
    text = invoke("build-roadmap", sc, "--cache-dir", tmp_path / "c")
    assert "cached" in text.output and "nodes" in text.output
    # the footprint as the scenario gives it (an octagon of radius 0.3), not the extent of its polygon
    assert text.output.startswith("r1 (footprint octagon r 0.3 m, fixed heading): 300 nodes")
    assert ra["footprint"] == "octagon r 0.3 m" and ra["rotation"] is False
    assert len(ra["footprint_size"]) == 2 and min(ra["footprint_size"]) > 0


def test_validate_catches_a_bad_plan_and_refuses_a_foreign_file(tmp_path):
    sc_path = SCENARIOS / "paper-case-1.yaml"
    _, plan = run_plan(tmp_path, sc_path)
    rows = plan["robots"][0]["trajectory"]
    plan["robots"][0]["trajectory"] = [rows[0], [rows[-1][0] / 3, 5.0, 5.0, 0.0], rows[-1]]  # through the pillar
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(plan))
    res = invoke("validate", sc_path, bad)
    assert res.exit_code == 1 and "pillar" in res.output
    foreign = tmp_path / "foreign.json"
    foreign.write_text('{"hello": 1}')
    res = runner.invoke(app, ["validate", str(sc_path), str(foreign)])
    assert res.exit_code == 2 and "Traceback" not in res.output


def test_map_scenario_runs_validates_and_renders(tmp_path):
    import shutil

    shutil.copy(ROOT / "tests" / "data" / "tiny.map", tmp_path / "tiny.map")
    sc = tmp_path / "grid.yaml"
    sc.write_text(
        "version: 1\nname: grid\nfloor: {width: 7.0, height: 5.0}\ntime: {horizon: 30.0, step: 0.1}\n"
        "planner: {dilation: 0.0, min_edges: 8, max_edge: 1.5, roadmap: {lattice: {connect: 8}}}\n"
        "static_obstacles:\n  - {name: walls, grid: {file: tiny.map}}\n"
        "robots:\n  - {name: a, shape: {circle: {radius: 0.3, points: 16}}, start: [1.5, 1.5], goal: [5.5, 3.5]}\n"
    )
    out = tmp_path / "out"
    res = invoke("run", sc, "--out", out, "--cache-dir", tmp_path / "c", "--no-gif", "--dpi", "40")
    assert res.exit_code == 0, res.output
    assert invoke("validate", sc, out / "plan.json").exit_code == 0
    assert (out / "snapshots.png").exists() and (out / "roadmap.png").exists()
    assert invoke("render", sc, out / "plan.json", "--no-gif", "--dpi", "40").exit_code == 0


def test_swapped_scenario_and_plan_are_named_as_such(tmp_path):
    sc = tmp_path / "grid.yaml"
    sc.write_text(
        "version: 1\nname: grid\nfloor: {width: 4.0, height: 2.0}\ntime: {horizon: 30.0, step: 0.1}\n"
        "planner: {roadmap: {lattice: {connect: 8}}}\n"
        "robots:\n  - {name: a, shape: {circle: {radius: 0.3}}, start: [0.5, 0.5], goal: [3.5, 1.5]}\n"
    )
    out = tmp_path / "out"
    assert invoke("run", sc, "--out", out, "--cache-dir", tmp_path / "c", "--no-pictures").exit_code == 0
    for cmd in ("validate", "render"):
        res = invoke(cmd, out / "plan.json", sc)
        assert res.exit_code == 2 and "is a swarmplan-plan/1 file, not a scenario" in res.output, res.output
        assert "SCENARIO then PLAN" in res.output and len(res.output.strip().splitlines()) == 1
    res = invoke("export", sc)
    assert res.exit_code == 2 and "it looks like a scenario (YAML), not a plan.json" in res.output, res.output


def test_version_alone():
    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0 and res.output.startswith("swarmplan ")


def test_stale_pictures_are_removed_and_at_is_checked(tmp_path):
    out = tmp_path / "o"
    res = invoke("run", SCENARIOS / "paper-case-1.yaml", "--out", out, "--cache-dir", tmp_path / "c",
                 "--no-gif", "--dpi", "40")
    assert res.exit_code == 0 and (out / "intervals.png").exists()
    res = invoke("run", SCENARIOS / "paper-case-3-no-rotation.yaml", "--out", out, "--cache-dir", tmp_path / "c",
                 "--no-gif", "--dpi", "40")
    assert res.exit_code == 1 and not (out / "intervals.png").exists() and (out / "snapshots.png").exists()
    invoke("run", SCENARIOS / "paper-case-1.yaml", "--out", out, "--cache-dir", tmp_path / "c", "--no-pictures")
    assert sorted(p.name for p in out.iterdir()) == ["plan.json"]
    res = runner.invoke(app, ["render", str(SCENARIOS / "paper-case-1.yaml"), str(out / "plan.json"), "--at", "99"])
    assert res.exit_code == 2 and "--at" in res.output
    # render into a folder whose pictures are older than the plan: what it does not redraw goes
    (out / "animation.gif").write_bytes(b"GIF89a")
    os.utime(out / "animation.gif", ns=(1, 1))
    res = invoke("render", SCENARIOS / "paper-case-1.yaml", out / "plan.json", "--no-gif", "--dpi", "40")
    assert res.exit_code == 0 and "removed" in res.output and not (out / "animation.gif").exists(), res.output
    assert (out / "snapshots.png").exists()


def test_debug_shows_the_traceback_and_keeps_exit_code_2(tmp_path):
    data = dict(BASE)
    data["static_obstacle"] = []  # a typo: not a key of the format
    path = write(tmp_path, data)
    plain = runner.invoke(app, ["run", str(path), "--out", str(tmp_path / "o")])
    debug = runner.invoke(app, ["--debug", "run", str(path), "--out", str(tmp_path / "o")])
    assert plain.exit_code == debug.exit_code == 2
    assert "Traceback" in debug.output and "Traceback" not in plain.output
    assert "static_obstacle" in plain.output and not (tmp_path / "o").exists()


def test_validate_lists_unplanned_robots_as_info_not_as_uncounted_notes(tmp_path):
    sc = SCENARIOS / "paper-case-3-no-rotation.yaml"
    res, plan = run_plan(tmp_path, sc)
    assert res.exit_code == 1 and plan is not None
    v = invoke("validate", sc, tmp_path / "out" / "plan.json")
    assert "info: amr1 is not planned" in v.output
    assert not any(line.startswith("note:") for line in v.output.splitlines()) and "0 notes" in v.output
    # the summary counts the info lines printed above it
    infos = [line for line in v.output.splitlines() if line.startswith("info:")]
    assert len(infos) == 1 and v.output.splitlines()[-1].startswith("OK: no violations, 0 notes, 1 info line, ")
    assert v.exit_code == 0
    strict = invoke("validate", sc, tmp_path / "out" / "plan.json", "--all-planned")
    assert strict.exit_code == 1 and "FAIL (--all-planned): 1 robot not planned: amr1" in strict.output
    other = invoke("validate", SCENARIOS / "paper-case-1.yaml", tmp_path / "out" / "plan.json")
    # another scenario's plan: said once, as the validator's note
    assert "plan is for scenario 'paper-case-3-no-rotation', validating against 'paper-case-1'" in other.output
    assert "was made for scenario" not in other.output, other.output
    n = sum(line.startswith("info:") for line in other.output.splitlines())
    assert n == 1 and other.output.splitlines()[-1].startswith("FAIL: 2 violations, 1 note, 1 info line, "), other.output
    # a plan with every robot planned, of this scenario: no info line, none counted
    res, plan = run_plan(tmp_path, SCENARIOS / "paper-case-1.yaml")
    assert res.exit_code == 0 and plan["solved"]
    clean = invoke("validate", SCENARIOS / "paper-case-1.yaml", tmp_path / "out" / "plan.json")
    assert clean.exit_code == 0 and "info" not in clean.output, clean.output


def test_run_reports_the_order_found_for_a_lower_sum_of_arrival_times(tmp_path):
    from test_multi import OPEN

    data = json.loads(json.dumps(OPEN))
    data["planner"]["improve_attempts"] = 3
    path = write(tmp_path, data)
    res, plan = run_plan(tmp_path, path)
    assert res.exit_code == 0, res.output
    assert "planned in the order b, a (1 attempt; 1 more tried for a lower sum of arrival times, 1 kept)" in res.output
    assert plan["order"]["improve"] == {"tried": 1, "kept": 1}
    assert_valid(path, plan)


def test_run_warns_when_no_dilation_covers_the_edge_check_gaps(tmp_path):
    """Static obstacles and dilation 0, on any roadmap: planned, with a warning on stderr; a small dilation is
    covered by checking moves more finely, without a warning."""
    from test_maps import DISC, grid_scenario

    data = copy.deepcopy(BASE)
    data["planner"] = {**data["planner"], "dilation": 0.0}
    res, plan = run_plan(tmp_path, write(tmp_path, data))
    assert res.exit_code == 0 and plan is not None
    assert "warning: planner.dilation is 0: nothing covers the gap between the poses checked" in res.stderr
    res, _ = run_plan(tmp_path, write(tmp_path, copy.deepcopy(BASE), "ok.yaml"))
    assert "planner.dilation" not in res.stderr
    small = {**data, "planner": {**data["planner"], "dilation": 0.02}}  # under half the 0.05 m step
    path = write(tmp_path, small, "small.yaml")
    res, plan = run_plan(tmp_path, path)
    assert res.exit_code == 0 and "planner.dilation" not in res.stderr
    assert_valid(path, plan)
    tiny = {**data, "planner": {**data["planner"], "dilation": 0.005}}  # checked 5 times as finely: said so
    res, plan = run_plan(tmp_path, write(tmp_path, tiny, "tiny.yaml"))
    assert res.exit_code == 0 and "checked every 0.01 m, 5 times as many poses" in res.stderr
    lattice = {**data["planner"], "roadmap": {"lattice": {"connect": 8}}}
    res, _ = run_plan(tmp_path, write(tmp_path, {**data, "planner": lattice}, "lattice.yaml"))
    assert "warning: planner.dilation is 0" in res.stderr
    # a lattice over map cells too: a knight move or an odd footprint can graze a blocked cell
    cells = tmp_path / "cells"
    cells.mkdir()
    path = grid_scenario(cells, [{"name": "r", "shape": DISC, "start": [1.5, 1.5], "goal": [4.5, 3.5]}],
                         planner={"roadmap": {"lattice": {"connect": 8}}, "dilation": 0.0})
    res, plan = run_plan(cells, path)
    assert res.exit_code == 0 and plan is not None and "warning: planner.dilation is 0" in res.stderr


def test_unusable_output_and_cache_folders_are_input_errors(tmp_path, monkeypatch):
    """A file given as a folder, a folder under a file, and a negative --seed: exit 2 with a message, before
    any planning, and nothing written."""
    path = write(tmp_path, copy.deepcopy(BASE))
    afile = tmp_path / "afile"
    afile.write_text("x")
    for args, says in [
        (["--cache-dir", str(afile)], "--cache-dir must be a folder, not a file"),
        (["--cache-dir", str(afile / "x")], "cannot create the --cache-dir folder"),
        (["--out", str(afile)], "--out must be a folder, not a file"),
        (["--out", str(afile / "x")], "cannot create the --out folder"),
    ]:
        res = runner.invoke(app, ["run", str(path), "--no-pictures", *args])
        assert res.exit_code == 2 and says in res.stderr and "Traceback" not in res.output, (args, res.output)
    # a bad --cache-dir leaves no empty default output folder (outputs/<name>/) behind
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["run", str(path), "--no-pictures", "--cache-dir", str(afile / "x")])
    assert res.exit_code == 2 and not (tmp_path / "outputs").exists()
    res = runner.invoke(app, ["check", str(tmp_path), "--out", str(tmp_path / "o"), "--cache-dir", str(afile)])
    assert res.exit_code == 2 and not (tmp_path / "o").exists()
    res = runner.invoke(app, ["run", str(path), "--seed", "-5", "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and not (tmp_path / "o" / "plan.json").exists()
    res = runner.invoke(app, ["build-roadmap", str(path), "--cache-dir", str(afile)])
    assert res.exit_code == 2 and "--cache-dir must be a folder" in res.stderr
    res = runner.invoke(app, ["check", str(tmp_path), "--junit", str(afile / "r.xml")])
    assert res.exit_code == 2 and "--junit" in res.stderr


def test_every_input_error_at_once_exits_2(tmp_path):
    robot = {**BASE["robots"][0], "speed": -1, "priorty": 2}  # a negative speed and a typo
    path = write(tmp_path, {**BASE, "robots": [robot]})
    plan = tmp_path / "plan.json"
    plan.write_text("{}")
    for args in (["run", path, "--out", tmp_path / "o", "--cache-dir", tmp_path / "c"], ["validate", path, plan],
                 ["render", path, plan, "--out", tmp_path / "o"], ["build-roadmap", path, "--cache-dir", tmp_path / "c"]):
        res = runner.invoke(app, [str(a) for a in args])
        assert res.exit_code == 2 and "Traceback" not in res.output, (args, res.output)
        lines = res.stderr.splitlines()
        assert lines[0] == f"error: {path}: robots[0].speed: must be greater than 0 (got -1)", args
        assert lines[1].startswith(f"       {path}: robots[0]: unknown key 'priorty' (did you mean 'priority'?")
        assert len(lines) == 2
    assert not (tmp_path / "o").exists() and not (tmp_path / "c").exists()


def test_many_input_errors_end_with_a_count(tmp_path):
    robots = [{**BASE["robots"][0], "name": f"r{i}", "speed": 0} for i in range(25)]
    res = runner.invoke(app, ["build-roadmap", str(write(tmp_path, {**BASE, "robots": robots})),
                              "--cache-dir", str(tmp_path / "c")])
    lines = res.stderr.splitlines()
    assert res.exit_code == 2 and len(lines) == 21 and lines[-1] == "       ... and 5 more"
    assert "robots[19].speed" in lines[19] and "robots[20]" not in res.stderr


def test_input_check_error_names_its_line(tmp_path):
    robot = {**BASE["robots"][0], "goal": [5.0, 5.0, 0]}  # inside 'block'
    path = write(tmp_path, {**BASE, "robots": [robot]})
    res = runner.invoke(app, ["run", str(path), "--out", str(tmp_path / "o")])
    line = next(n for n, text in enumerate(path.read_text().splitlines(), 1) if text.strip().startswith("goal:"))
    assert res.exit_code == 2
    assert res.stderr.startswith(f"error: {path}: line {line}: robots[0].goal: the footprint of 'r1' overlaps")


def test_radians_hint_is_a_warning(tmp_path):
    robot = {**BASE["robots"][0], "start": [1.0, 1.0, 1.5708], "goal": [9.0, 9.0, 1.5708], "turn_rate": 1.0}
    path = write(tmp_path, {**BASE, "robots": [robot]})
    res = runner.invoke(app, ["build-roadmap", str(path), "--cache-dir", str(tmp_path / "c")])
    assert res.exit_code == 0
    assert ("warning: robot 'r1': angles are in degrees; did you mean start heading 90, goal heading 90 and"
            " turn_rate 57.3 (deg/s)?") in res.stderr.splitlines()
    res = runner.invoke(app, ["build-roadmap", str(write(tmp_path, BASE, "plain.yaml")), "--cache-dir", str(tmp_path / "c")])
    assert res.exit_code == 0 and "warning" not in res.stderr


def test_check_lists_every_input_error(tmp_path):
    folder = tmp_path / "s"
    folder.mkdir()
    write(folder, {**BASE, "robots": [{**BASE["robots"][0], "speed": -1, "priorty": 2}]}, "bad.yaml")
    res = runner.invoke(app, ["check", str(folder), "--jobs", "1", "--cache-dir", str(tmp_path / "c")])
    assert res.exit_code == 2, res.output
    fails = [line.strip() for line in res.output.splitlines() if "FAIL" in line]
    assert len(fails) == 2 and "robots[0].speed: must be greater than 0" in fails[0]
    assert "unknown key 'priorty'" in fails[1]


def _line_of(path, prefix, nth=0):
    """The line (from 1) of the ``nth`` line of ``path`` that starts with ``prefix`` once stripped."""
    return [n for n, text in enumerate(path.read_text().splitlines(), 1) if text.strip().startswith(prefix)][nth]


def test_overlapping_starts_are_an_input_error_naming_both_robots(tmp_path):
    # r3 starts 0.5 m from r1 (octagons of radius 0.3 overlap), r2 apart; r3's release does not excuse it:
    # every robot stands at its start from t = 0
    r1 = BASE["robots"][0]
    r2 = {**r1, "name": "r2", "start": [3.0, 1.0, 0], "goal": [9.0, 7.0, 0]}
    r3 = {**r1, "name": "r3", "start": [1.5, 1.0, 0], "goal": [9.0, 3.0, 0], "release": 5.0}
    path = write(tmp_path, {**BASE, "robots": [r1, r2, r3]})
    res = runner.invoke(app, ["run", str(path), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and not (tmp_path / "o").exists()
    assert res.stderr.startswith(
        f"error: {path}: line {_line_of(path, 'start:', 2)}: robots[2].start: the footprint of 'r3' at its start"
        f" overlaps (or touches) that of 'r1' at its start")
    assert f"(robots[0].start, line {_line_of(path, 'start:', 0)})" in res.stderr
    # apart by a hair: it loads
    r3["start"] = [1.0 + 2 * 0.3 + 1e-6, 1.0, 0]
    res = runner.invoke(app, ["build-roadmap", str(write(tmp_path, {**BASE, "robots": [r1, r2, r3]}, "apart.yaml")),
                              "--cache-dir", str(tmp_path / "c")])
    assert res.exit_code == 0, res.output


def test_overlapping_last_stops_are_an_input_error_intermediate_stops_are_not(tmp_path):
    r1 = BASE["robots"][0]
    # r2 passes through r1's goal on its way (a visit), then parks at [9, 7]: loads
    r2 = {**r1, "name": "r2", "start": [3.0, 1.0, 0], "goal": None,
          "legs": [{"goal": [9.0, 9.0, 0], "dwell": 1.0}, {"goal": [9.0, 7.0, 0]}]}
    del r2["goal"]
    ok = write(tmp_path, {**BASE, "robots": [r1, r2]}, "ok.yaml")
    res = runner.invoke(app, ["build-roadmap", str(ok), "--cache-dir", str(tmp_path / "c")])
    assert res.exit_code == 0, res.output
    # r2 parks for good beside r1's goal with a wider footprint that reaches it
    r2["legs"] = [{"goal": [8.0, 7.0, 0], "dwell": 1.0, "shape": {"rectangle": {"width": 1.0, "height": 0.4}}},
                  {"goal": [8.5, 9.0, 0]}]
    path = write(tmp_path, {**BASE, "robots": [r1, r2]})
    res = runner.invoke(app, ["run", str(path), "--no-pictures", "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    line = _line_of(path, "- goal:", 1)
    assert res.stderr.startswith(
        f"error: {path}: line {line}: robots[1].legs[1].goal: the footprint of 'r2' parked at its goal overlaps"
        f" (or touches) that of 'r1' at its goal")
    assert f"(robots[0].goal, line {_line_of(path, 'goal:', 0)})" in res.stderr


def test_roadmap_cache_defaults_beside_the_output_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # nothing may land in the current folder's outputs/
    out = tmp_path / "runs" / "first"
    res = invoke("run", SCENARIOS / "paper-case-1.yaml", "--out", out, "--no-pictures")
    assert res.exit_code == 0, res.output
    assert res.output.splitlines()[-1] == f"roadmap cache: {tmp_path / 'runs' / 'roadmaps'}"
    plan = json.loads((out / "plan.json").read_text())
    cached = Path(plan["roadmaps"][0]["file"])
    assert cached.parent == tmp_path / "runs" / "roadmaps" and cached.is_file()
    assert not (tmp_path / "outputs").exists()
    assert_valid(SCENARIOS / "paper-case-1.yaml", plan)
    # a second run beside it finds the cache
    res = invoke("run", SCENARIOS / "paper-case-1.yaml", "--out", tmp_path / "runs" / "second", "--no-pictures")
    assert json.loads((tmp_path / "runs" / "second" / "plan.json").read_text())["roadmaps"][0]["cached"] is True
    # without --out: outputs/<name>/ and outputs/roadmaps/, as before
    res = invoke("run", SCENARIOS / "paper-case-1.yaml", "--no-pictures")
    assert res.exit_code == 0 and res.output.splitlines()[-1] == f"roadmap cache: {Path('outputs') / 'roadmaps'}"
    assert (tmp_path / "outputs" / "roadmaps").is_dir() and (tmp_path / "outputs" / "paper-case-1" / "plan.json").is_file()


def test_done_time_of_robots_with_legs_in_plan_and_table(tmp_path):
    sc_path = SCENARIOS / "pickup-and-deliver.yaml"
    res, plan = run_plan(tmp_path, sc_path)
    assert res.exit_code == 0, res.output
    sc = load_scenario(sc_path)
    carrier = next(r for r in plan["robots"] if r["name"] == "carrier")
    crosser = next(r for r in plan["robots"] if r["name"] == "crosser")
    last_dwell = next(r for r in sc.robots if r.name == "carrier").legs[-1].dwell
    assert last_dwell > 0 and carrier["done_time"] == carrier["arrival_time"] + last_dwell
    assert "done_time" not in crosser  # no legs: its arrival is when it is done
    # the sum of arrival times stays the sum of arrival_time
    assert plan["sum_of_arrival_times"] == carrier["arrival_time"] + crosser["arrival_time"]
    lines = res.output.splitlines()
    assert lines[0].split() == ["robot", "solved", "arrival", "length", "wait", "done"]
    row = next(line for line in lines if line.startswith("carrier "))
    assert row.split()[-1] == f"{carrier['done_time']:.2f}"
    assert next(line for line in lines if line.startswith("crosser ")).split()[-1] == "-"
    assert_valid(sc_path, plan)
    # validate and render read plans with and without done_time; a done_time that is not a number is refused
    for name, change in (("with.json", None), ("without.json", "drop"), ("bad.json", "text")):
        doc = copy.deepcopy(plan)
        if change == "drop":
            del next(r for r in doc["robots"] if r["name"] == "carrier")["done_time"]
        elif change == "text":
            next(r for r in doc["robots"] if r["name"] == "carrier")["done_time"] = "soon"
        (tmp_path / name).write_text(json.dumps(doc))
        v = invoke("validate", sc_path, tmp_path / name)
        if change == "text":
            assert v.exit_code == 2 and "done_time" in v.stderr
        else:
            assert v.exit_code == 0 and "no violations" in v.output


def test_plan_without_legs_has_no_done_column(tmp_path):
    res, plan = run_plan(tmp_path, SCENARIOS / "paper-case-1.yaml")
    assert res.output.splitlines()[0].split() == ["robot", "solved", "arrival", "length", "wait"]
    assert "done_time" not in plan["robots"][0]
    assert_valid(SCENARIOS / "paper-case-1.yaml", plan)



def test_foreign_plan_with_only_the_required_keys_validates_and_renders(tmp_path):
    # docs/spec/plan-format.md, "What validate and render need": format, robots[].name, solved,
    # arrival_time, trajectory (and footprints for a robot whose footprint changes)
    sc_path = SCENARIOS / "pickup-and-deliver.yaml"
    _, plan = run_plan(tmp_path, sc_path)
    keep = ("name", "solved", "arrival_time", "trajectory", "footprints")
    mini = {"format": plan["format"], "robots": [{k: r[k] for k in keep if k in r} for r in plan["robots"]]}
    path = tmp_path / "foreign" / "plan.json"
    path.parent.mkdir()
    path.write_text(json.dumps(mini))
    v = invoke("validate", sc_path, path)
    assert v.exit_code == 0 and "no violations" in v.output, v.output
    r = invoke("render", sc_path, path, "--no-gif", "--dpi", "40")
    assert r.exit_code == 0 and (tmp_path / "foreign" / "snapshots.png").is_file(), r.output
    del mini["robots"][0]["arrival_time"]
    path.write_text(json.dumps(mini))
    v = invoke("validate", sc_path, path)
    assert v.exit_code == 2 and "arrival_time" in v.stderr


def test_rotate_on_every_shape_kind(tmp_path):
    # a rectangle turned a quarter turn stands where the same rectangle drawn tall stands
    turned = {**BASE, "static_obstacles": [
        {"name": "bar", "shape": {"rectangle": {"width": 4.0, "height": 0.4, "rotate": 90}}, "pose": [5.0, 5.0, 0]}]}
    tall = {**BASE, "static_obstacles": [
        {"name": "bar", "shape": {"rectangle": {"width": 0.4, "height": 4.0}}, "pose": [5.0, 5.0, 0]}]}
    robots = [{**BASE["robots"][0], "shape": {"regular": {"sides": 6, "radius": 0.3, "rotate": 30}}},
              {"name": "r2", "shape": {"polygon": [[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]], "rotate": 45},
               "start": [1.0, 9.0, 0], "goal": [9.0, 1.0, 0]},
              {"name": "r3", "shape": {"ellipse": {"width": 0.8, "height": 0.4, "rotate": -30}},
               "start": [3.0, 1.0, 0], "goal": [7.0, 9.0, 0]},
              {"name": "r4", "shape": {"circle": {"radius": 0.25, "points": 8}, "rotate": 22.5},
               "start": [1.0, 3.0, 0], "goal": [9.0, 3.0, 0]}]
    sc_path = write(tmp_path, {**turned, "robots": robots}, "turned.yaml")
    sc = load_scenario(sc_path)
    tall_sc = load_scenario(write(tmp_path, {**tall, "robots": robots}, "tall.yaml"))
    from swarmplan_cli.geometry import shape_vertices
    a = shape_vertices(sc.static_obstacles[0].shape)
    b = shape_vertices(tall_sc.static_obstacles[0].shape)
    assert sorted(map(tuple, a.round(9).tolist())) == sorted(map(tuple, b.round(9).tolist()))
    # a hexagon turned by 30 degrees has a flat side on body +x
    hexagon = shape_vertices(sc.robots[0].shape)
    assert np.isclose(hexagon[:, 0].max(), 0.3 * np.cos(np.radians(30))) and np.isclose(hexagon[:, 1].max(), 0.3)
    res, plan = run_plan(tmp_path, sc_path)
    assert res.exit_code == 0, res.output
    assert_valid(sc_path, plan)
    # rotate given twice is refused, with its place
    bad = {**BASE, "robots": [{**BASE["robots"][0], "shape": {"regular": {"sides": 6, "radius": 0.3, "rotate": 30},
                                                             "rotate": 10}}]}
    res = invoke("build-roadmap", write(tmp_path, bad, "bad.yaml"), "--cache-dir", tmp_path / "c")
    assert res.exit_code == 2 and "robots[0].shape" in res.stderr and "rotate is given twice" in res.stderr
    schema = json.loads(invoke("schema").output)
    for kind in ("Rectangle", "Regular", "Circle", "Ellipse", "Shape"):
        assert "rotate" in schema["$defs"][kind]["properties"], kind


def test_roadmap_file_in_plan_is_the_same_however_the_folders_are_written(tmp_path, monkeypatch):
    sc = SCENARIOS / "paper-case-1.yaml"
    monkeypatch.chdir(tmp_path)
    docs = []
    for out, cache in (("a", "roadmaps"), ("./b", "./roadmaps"), (tmp_path / "c", tmp_path / "roadmaps"),
                       ("sub/../d", "sub/../roadmaps")):
        (tmp_path / "sub").mkdir(exist_ok=True)
        res = invoke("run", sc, "--out", out, "--cache-dir", cache, "--no-pictures")
        assert res.exit_code == 0, res.output
        doc = json.loads((tmp_path / out / "plan.json").read_text())
        assert_valid(sc, doc)
        docs.append(doc)
    files = {r["file"] for doc in docs for r in doc["roadmaps"]}
    assert len(files) == 1
    file = Path(files.pop())
    assert file.is_absolute() and file == file.resolve() and file.parent == (tmp_path / "roadmaps").resolve()
    assert file.is_file()
    for doc in docs:  # byte for byte, apart from the timing and whether the roadmap came from the cache
        doc.pop("timing")
        for rm in doc["roadmaps"]:
            rm.pop("cached")
    assert all(doc == docs[0] for doc in docs)
    # a reader of the plan finds the roadmap from any folder: render draws roadmap.png from elsewhere
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    res = invoke("render", sc, tmp_path / "a" / "plan.json", "--no-gif")
    assert res.exit_code == 0, res.output
    assert (tmp_path / "a" / "roadmap.png").is_file()
    # build-roadmap names the same file
    res = invoke("build-roadmap", sc, "--cache-dir", Path("..") / "roadmaps", "--json")
    assert res.exit_code == 0 and json.loads(res.output)["roadmaps"][0]["file"] == str(file)


def test_a_mapping_written_as_a_list_is_told_its_keys(tmp_path):
    cart = {"name": "cart", "shape": {"rectangle": {"width": 1.0, "height": 0.6}},
            "motion": {"waypoints": [[1, 7, 0], [9, 7, 0]]}}
    path = write(tmp_path, {**BASE, "dynamic_obstacles": [cart]})
    res = runner.invoke(app, ["run", str(path), "--out", str(tmp_path / "o"), "--cache-dir", str(tmp_path / "c")])
    assert res.exit_code == 2 and not (tmp_path / "o").exists()
    assert res.stderr.splitlines()[0] == (
        f"error: {path}: dynamic_obstacles[0].motion.waypoints[0]: must be a mapping with t, pose (got a list)")


COMMANDS = ["schema", "build-roadmap", "run", "validate", "render", "export", "check", "capacity"]


@pytest.mark.parametrize("command", [None, *COMMANDS])
def test_help_shows_no_type_beside_flags_and_cuts_nothing_at_80_columns(command):
    # Typer showed <bool> beside every flag (--help too), so that '--all-planned true' looked valid; and rich cut
    # a word too long for the help column with an ellipsis ('outputs/<name>-capacit…')
    args = ([command] if command else []) + ["--help"]
    res = runner.invoke(app, args, env={"COLUMNS": "80"})
    assert res.exit_code == 0, res.output
    assert "--help" in res.output and "<bool>" not in res.output and "…" not in res.output, res.output
    assert max(len(line) for line in res.output.splitlines()) <= 80, res.output
    # a docstring's source line breaks are not kept: a paragraph is wrapped to the terminal only
    assert not any(line.rstrip().endswith(("the trials", "and fails,", "is unreadable")) for line in res.output.splitlines())


def test_help_keeps_the_type_of_options_that_take_a_value():
    res = runner.invoke(app, ["validate", "--help"], env={"COLUMNS": "100"})
    assert res.exit_code == 0 and "<float range>" in res.output and "--all-planned" in res.output, res.output
    res = runner.invoke(app, ["run", "--help"], env={"COLUMNS": "100"})
    assert "--time-limit" in res.output and "SECONDS" in res.output, res.output


def test_build_roadmap_and_check_cache_where_run_reads(tmp_path, monkeypatch):
    # a new user's trial: build-roadmap cached in ./outputs/roadmaps/ while run --out runs/x read runs/roadmaps/
    monkeypatch.chdir(tmp_path)
    sc = SCENARIOS / "paper-case-1.yaml"
    res = invoke("build-roadmap", sc, "--out", tmp_path / "runs" / "x", "--json")
    assert res.exit_code == 0, res.output
    built = json.loads(res.output)["roadmaps"][0]
    assert Path(built["file"]).parent == tmp_path / "runs" / "roadmaps" and not built["cached"]
    assert not (tmp_path / "outputs").exists() and not (tmp_path / "runs" / "x").exists()
    res = invoke("run", sc, "--out", tmp_path / "runs" / "x", "--no-pictures")
    plan = json.loads((tmp_path / "runs" / "x" / "plan.json").read_text())
    assert res.exit_code == 0 and plan["roadmaps"][0]["cached"] is True and "note:" not in res.output, res.output
    assert_valid(sc, plan)
    # build-roadmap without --out fills outputs/roadmaps/, which run without --out reads
    assert invoke("build-roadmap", sc).exit_code == 0 and (tmp_path / "outputs" / "roadmaps").is_dir()
    res = invoke("run", sc, "--no-pictures")
    plan = json.loads((tmp_path / "outputs" / "paper-case-1" / "plan.json").read_text())
    assert res.exit_code == 0 and plan["roadmaps"][0]["cached"] is True
    assert_valid(sc, plan)
    # a run --out elsewhere that builds what outputs/roadmaps/ holds says how to use it
    res = runner.invoke(app, ["run", str(sc), "--out", str(tmp_path / "elsewhere" / "y"), "--no-pictures"])
    assert res.exit_code == 0, res.output
    assert (f"note: outputs/roadmaps already held the roadmaps built now (build-roadmap and check without --out cache there);"
            f" --cache-dir outputs/roadmaps reads them, build-roadmap --out {tmp_path / 'elsewhere' / 'y'} fills"
            f" {tmp_path / 'elsewhere' / 'roadmaps'}") in res.stderr, res.stderr
    assert_valid(sc, json.loads((tmp_path / "elsewhere" / "y" / "plan.json").read_text()))
    # check --out OUT writes OUT/<name>/plan.json and caches in OUT/roadmaps/, as run --out OUT/<name> does
    folder = tmp_path / "scen"
    folder.mkdir()
    (folder / "paper-case-1.yaml").write_bytes(sc.read_bytes())
    res = invoke("check", folder, "--serial", "--out", tmp_path / "checked")
    assert res.exit_code == 0, res.output
    assert any((tmp_path / "checked" / "roadmaps").glob("*.npz"))
    plan = json.loads((tmp_path / "checked" / "paper-case-1" / "plan.json").read_text())
    assert Path(plan["roadmaps"][0]["file"]).parent == tmp_path / "checked" / "roadmaps"
    assert_valid(folder / "paper-case-1.yaml", plan)
