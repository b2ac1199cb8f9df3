"""Tests of the regression run over a scenario folder (``swarmplan check``)."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import pytest
import yaml

from swarmplan_cli.check.regress import running  # plan_scenario and validate_plan are read from here
from swarmplan_cli.check import check_folder, check_scenario, find_scenarios, rewrite_expect
from swarmplan_cli.scenario import load_scenario
from swarmplan_cli.check import ValidationReport, Violation

FINAL = re.compile(r"^(\d+) passed, (\d+) failed$")

# A 6 m x 6 m floor, one robot driving diagonally: solved in a few milliseconds.
TINY = """\
version: 1
name: {name}   # the output folder
# a comment on its own line
floor: {{width: 6.0, height: 6.0}}
time: {{horizon: 20.0, step: 0.05}}
planner: {{samples: 80, seed: 1}}
robots:
  - name: r1          # the only robot
    shape: {{regular: {{sides: 8, radius: 0.3}}}}
    start: [1.0, 1.0, 0]
    goal: [5.0, 5.0, 0]
"""

# The goal is walled in: a well-formed scenario without a plan.
WALLED = TINY.replace("robots:", """\
static_obstacles:
  - {name: w-s, shape: {rectangle: {width: 2.0, height: 0.2}}, pose: [5.0, 4.2, 0]}
  - {name: w-n, shape: {rectangle: {width: 2.0, height: 0.2}}, pose: [5.0, 5.8, 0]}
  - {name: w-w, shape: {rectangle: {width: 0.2, height: 2.0}}, pose: [4.2, 5.0, 0]}
  - {name: w-e, shape: {rectangle: {width: 0.2, height: 2.0}}, pose: [5.8, 5.0, 0]}
robots:""".replace("{", "{{").replace("}", "}}"))


def arrival_of(tmp_path) -> float:
    """The arrival time of the tiny scenario, as planned now."""
    path = tmp_path / "probe" / "probe.yaml"
    path.parent.mkdir()
    path.write_text(TINY.format(name="probe"))
    result = check_scenario(path, cache_dir=None)
    assert result.passed and result.solved
    path.unlink()
    path.parent.rmdir()
    return result.arrival["r1"]


def scenario_file(folder, rel, *, name=None, expect=None, template=TINY):
    path = folder / rel
    path.parent.mkdir(parents=True, exist_ok=True)
    text = template.format(name=name or path.stem)
    if expect is not None:
        text += expect
    path.write_text(text)
    return path


def run(folder, **kw):
    lines = []
    kw.setdefault("jobs", 1)
    kw.setdefault("cache_dir", None)
    code = check_folder(folder, echo=lines.append, **kw)
    return code, lines


def final_counts(lines):
    m = FINAL.match(lines[-1])
    assert m, lines[-1]
    return int(m.group(1)), int(m.group(2))


def row(lines, file):
    found = [line for line in lines if line.startswith(file + " ")]
    assert len(found) == 1, (file, lines)
    return found[0]


# ---------------------------------------------------------------- pass / fail


def test_no_expect_passes_when_plan_validates(tmp_path):
    scenario_file(tmp_path, "a.yaml")
    code, lines = run(tmp_path)
    assert code == 0
    assert lines[-1] == "1 passed, 0 failed"
    assert "no expect" in row(lines, "a.yaml")
    assert " OK " in row(lines, "a.yaml")


def test_unsolved_without_expect_fails_unless_allowed(tmp_path):
    scenario_file(tmp_path, "a.yaml")
    scenario_file(tmp_path, "walled.yaml", template=WALLED)
    code, lines = run(tmp_path)
    assert code == 1 and final_counts(lines) == (1, 1)
    assert "unsolved (no expectation)" in row(lines, "walled.yaml")
    assert any(line.strip().startswith("FAIL unsolved (no expectation)") for line in lines)
    said = [line.strip() for line in lines if line.strip().startswith("not planned: ")]
    assert len(said) == 1 and said[0].startswith("not planned: r1: ") and len(said[0]) > len("not planned: r1: ") + 10
    code, lines = run(tmp_path, allow_unsolved=True)
    assert code == 0 and final_counts(lines) == (2, 0)
    assert "unsolved (no expectation)" in row(lines, "walled.yaml")
    assert not any("FAIL" in line or "not planned" in line for line in lines)  # a pass quotes no reasons


def test_check_allow_unsolved_through_the_cli(tmp_path):
    from typer.testing import CliRunner
    from swarmplan_cli.cli import app

    scenario_file(tmp_path / "s", "walled.yaml", template=WALLED)
    args = ["check", str(tmp_path / "s"), "--jobs", "1", "--cache-dir", str(tmp_path / "c")]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 1 and "unsolved (no expectation)" in res.output and res.output.splitlines()[-1] == "0 passed, 1 failed"
    res = CliRunner().invoke(app, args + ["--allow-unsolved"])
    assert res.exit_code == 0 and res.output.splitlines()[-1] == "1 passed, 0 failed"


def test_solved_mismatch_fails(tmp_path):
    scenario_file(tmp_path, "good.yaml", expect="expect:\n  solved: true\n")
    scenario_file(tmp_path, "wrong.yaml", expect="expect:\n  solved: false\n")
    code, lines = run(tmp_path)
    assert code == 1
    assert final_counts(lines) == (1, 1)
    assert any("FAIL solved: expected no, got yes" in line for line in lines)


def test_unsolvable_scenario_expected_unsolvable_passes(tmp_path):
    scenario_file(tmp_path, "walled.yaml", template=WALLED, expect="expect:\n  solved: false\n")
    code, lines = run(tmp_path)
    assert code == 0, lines
    assert row(lines, "walled.yaml").split()[1] == "no"


def test_arrival_within_and_outside_tolerance(tmp_path):
    t = arrival_of(tmp_path)
    scenario_file(tmp_path, "near.yaml", expect=f"expect:\n  arrival: {{r1: {t * 1.04:.4f}}}\n  tolerance: 0.05\n")
    scenario_file(tmp_path, "far.yaml", expect=f"expect:\n  arrival: {{r1: {t * 1.10:.4f}}}\n  tolerance: 0.05\n")
    scenario_file(tmp_path, "tight.yaml", expect=f"expect:\n  arrival: {{r1: {t * 1.04:.4f}}}\n  tolerance: 0.01\n")
    code, lines = run(tmp_path)
    assert code == 1
    assert final_counts(lines) == (1, 2)
    failures = [line for line in lines if "FAIL arrival r1" in line]
    assert len(failures) == 2


def test_arrival_of_unsolved_robot_fails(tmp_path):
    scenario_file(tmp_path, "walled.yaml", template=WALLED, expect="expect:\n  arrival: {r1: 5.0}\n")
    code, lines = run(tmp_path)
    assert code == 1
    assert any("got not solved" in line for line in lines)


def test_validator_violation_fails_whatever_expect_says(tmp_path, monkeypatch):
    scenario_file(tmp_path, "a.yaml", expect="expect:\n  solved: true\n")

    def contact(scenario, plan, **kw):
        return ValidationReport(violations=[Violation(1.5, "r1", "cart", "dynamic", "overlap 0.01 m")])

    monkeypatch.setattr(running, "validate_plan", contact)
    code, lines = run(tmp_path)
    assert code == 1
    assert " FAIL " in row(lines, "a.yaml")
    assert any("validator: 1 violation: t=1.500 r1 x cart: dynamic" in line for line in lines)


# ---------------------------------------------------------------- bad input


def test_malformed_file_is_its_own_failure_and_others_run(tmp_path):
    scenario_file(tmp_path, "a.yaml")
    (tmp_path / "b.yaml").write_text("version: 1\nname: [unclosed\n")
    scenario_file(tmp_path, "c.yaml")
    (tmp_path / "d.yaml").write_text(TINY.format(name="d").replace("speed", "x") + "bogus: 1\n")
    code, lines = run(tmp_path)
    assert code == 2  # unreadable input, yet the good files were checked and counted
    assert final_counts(lines) == (2, 2)
    assert any(line.strip().startswith("FAIL") and "b.yaml: line" in line for line in lines)
    assert any("bogus" in line for line in lines if "FAIL" in line)
    assert "Traceback" not in "\n".join(lines)


def test_exception_while_planning_is_a_failure_row(tmp_path, monkeypatch):
    scenario_file(tmp_path, "a.yaml")
    scenario_file(tmp_path, "b.yaml")
    real = running.plan_scenario

    def flaky(scenario, cache, progress=None):
        if scenario.name == "a":
            raise RuntimeError("boom\nsecond line")
        return real(scenario, cache, progress)

    monkeypatch.setattr(running, "plan_scenario", flaky)
    code, lines = run(tmp_path)
    assert code == 1
    assert final_counts(lines) == (1, 1)
    assert any("RuntimeError while checking: boom second line" in line for line in lines)


@pytest.mark.parametrize("kind", ["missing", "file", "empty", "only-other-files"])
def test_unusable_folder_exits_2(tmp_path, kind):
    folder = tmp_path / "scen"
    if kind == "file":
        folder.write_text("x")
    elif kind != "missing":
        folder.mkdir()
        if kind == "only-other-files":
            (folder / "notes.txt").write_text("x")
            (folder / "a.yml").write_text(TINY.format(name="a"))
    code, lines = run(folder)
    assert code == 2
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert not FINAL.match(lines[-1])


def test_one_scenario_file_is_checked_and_updated_through_the_cli(tmp_path):
    from typer.testing import CliRunner
    from swarmplan_cli.cli import app

    path = scenario_file(tmp_path / "s", "a.yaml", expect="expect:\n  solved: true\n  arrival: {r1: 99.0}\n")
    scenario_file(tmp_path / "s", "other.yaml", template=WALLED)  # beside it, not checked
    args = ["check", str(path), "--jobs", "1", "--cache-dir", str(tmp_path / "c")]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 1 and res.output.splitlines()[-1] == "0 passed, 1 failed"
    assert row(res.output.splitlines(), "a.yaml") and "other.yaml" not in res.output
    res = CliRunner().invoke(app, args + ["--update"])
    assert "99.0" not in path.read_text()
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0 and res.output.splitlines()[-1] == "1 passed, 0 failed"
    notes = tmp_path / "notes.txt"
    notes.write_text("x")
    res = CliRunner().invoke(app, ["check", str(notes), "--jobs", "1", "--cache-dir", str(tmp_path / "c")])
    assert res.exit_code == 2 and "not a folder or a *.yaml scenario file" in res.output


def test_jobs_must_be_positive(tmp_path):
    with pytest.raises(ValueError):
        check_folder(tmp_path, jobs=0)


# ---------------------------------------------------------------- order, output


def test_files_found_recursively_in_sorted_order(tmp_path):
    for rel in ["z.yaml", "b/y.yaml", "a.yaml", "b/a/x.yaml", ".hidden.yaml", ".git/h.yaml", "b/n.txt"]:
        scenario_file(tmp_path, rel, name=re.sub(r"[^a-z]", "", rel))
    # a ROS map_server map beside the scenarios that use it is not a scenario
    (tmp_path / "b" / "lab.yaml").write_text("image: lab.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
                                            "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    files, problems = find_scenarios(tmp_path)
    assert [f.relative_to(tmp_path).as_posix() for f in files] == ["a.yaml", "b/a/x.yaml", "b/y.yaml", "z.yaml"]
    assert problems == []


def test_parallel_run_keeps_order_and_results(tmp_path):
    names = ["d.yaml", "a.yaml", "sub/c.yaml", "b.yaml"]
    for rel in names:
        scenario_file(tmp_path, rel, name=rel.replace("/", "-").removesuffix(".yaml"))
    (tmp_path / "bad.yaml").write_text("version: [\n")
    code1, serial = run(tmp_path, jobs=1)
    code2, parallel = run(tmp_path, jobs=2)
    assert code1 == code2 == 2
    order = ["a.yaml", "b.yaml", "bad.yaml", "d.yaml", "sub/c.yaml"]

    def rows(lines):
        return [line.split()[0] for line in lines[1:-1] if not line.startswith(" ")]

    def strip_seconds(lines):
        return [line.rsplit(None, 1)[0] if not line.startswith(" ") else line for line in lines]

    assert rows(serial) == rows(parallel) == order
    assert strip_seconds(serial) == strip_seconds(parallel)
    assert parallel[-1] == "4 passed, 1 failed"


def test_header_and_final_line(tmp_path):
    scenario_file(tmp_path, "a.yaml")
    _, lines = run(tmp_path)
    assert lines[0].split() == ["file", "solved", "makespan", "expected", "vs", "actual", "validator", "seconds"]
    assert re.fullmatch(r"\d+ passed, \d+ failed", lines[-1])


def test_out_dir_gets_one_plan_per_scenario(tmp_path):
    folder = tmp_path / "scen"
    scenario_file(folder, "a.yaml", name="alpha")
    scenario_file(folder, "sub/b.yaml", name="beta")
    out = tmp_path / "out"
    code, _ = run(folder, out_dir=out)
    assert code == 0
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()) == [
        "alpha/plan.json", "beta/plan.json"]


# ---------------------------------------------------------------- --update


def test_update_rewrites_only_the_expect_block(tmp_path):
    before = TINY.format(name="a")
    expect = ("expect:   # what check expects\n  solved: false   # wrong on purpose\n"
              "  arrival: {r1: 99.0}\n  tolerance: 0.02\n")
    after = "# a trailing comment\ndescription: kept\n"
    path = tmp_path / "a.yaml"
    path.write_bytes((before + expect + "\n" + after).encode())
    appended = scenario_file(tmp_path, "b.yaml")
    original_b = appended.read_bytes()
    broken = tmp_path / "c.yaml"
    broken.write_bytes(b"version: 1\n# keep\nname: [\n")

    code, lines = run(tmp_path, update=True)
    assert code == 2  # c.yaml is unreadable; the others were checked against the old expectations
    assert any(line.startswith("--- a/a.yaml") for line in lines)
    assert any(line.startswith("+++ b/b.yaml") for line in lines)
    assert FINAL.match(lines[-1])

    data = path.read_bytes().decode()
    assert data.startswith(before)
    assert data.endswith("\n" + after)
    block = data[len(before): len(data) - len(after) - 1]
    t = round(arrival_of(tmp_path), 2)
    assert block == (f"expect:   # what check expects\n  solved: true   # wrong on purpose\n"
                     f"  arrival: {{r1: {t}}}\n  tolerance: 0.02\n")
    new_b = appended.read_bytes()
    assert new_b.startswith(original_b)
    assert new_b[len(original_b):] == f"expect:\n  solved: true\n  arrival: {{r1: {t}}}\n  tolerance: 0.05\n".encode()
    assert broken.read_bytes() == b"version: 1\n# keep\nname: [\n"
    assert load_scenario(path).expect.tolerance == 0.02

    broken.unlink()
    code, lines = run(tmp_path)
    assert code == 0, lines
    assert lines[-1] == "2 passed, 0 failed"
    code, lines = run(tmp_path, update=True)
    assert not any(line.startswith("---") for line in lines)
    assert "update: 0 rewritten, 2 unchanged, 0 not updated" in lines


def test_update_skips_plans_that_fail_validation(tmp_path, monkeypatch):
    path = scenario_file(tmp_path, "a.yaml", expect="expect:\n  solved: false\n")
    before = path.read_bytes()
    monkeypatch.setattr(running, "validate_plan", lambda sc, plan, **kw: ValidationReport(
        violations=[Violation(0.0, "r1", None, "floor", "outside")]))
    code, _ = run(tmp_path, update=True)
    assert code == 1
    assert path.read_bytes() == before


def test_update_unsolvable_writes_solved_false(tmp_path):
    path = scenario_file(tmp_path, "walled.yaml", template=WALLED)
    run(tmp_path, update=True)
    expect = load_scenario(path).expect
    assert expect.solved is False and expect.arrival == {} and expect.tolerance == 0.05
    assert run(tmp_path)[0] == 0


def test_rewrite_expect_keeps_line_endings_and_missing_final_newline():
    text = "version: 1\r\nname: a  # n\r\nexpect:\r\n    solved: true\r\n    arrival: {r1: 1.0}"
    out = rewrite_expect(text, False, {"r1": 2.5, "true": 3.0, "7": 1.25}, 1e-5)
    assert out == ("version: 1\r\nname: a  # n\r\nexpect:\r\n    solved: false\r\n"
                   '    arrival: {r1: 2.5, "true": 3.0, "7": 1.25}\r\n    tolerance: 0.00001')


def test_rewrite_expect_stops_at_next_top_level_line():
    text = ("a: 1\nexpect:\n  solved: true\n  arrival:\n    r1: 1.0\n    r2: 2.0\n\n"
            "# about b\nb: 2\n")
    out = rewrite_expect(text, True, {"r1": 1.5}, 0.05)
    assert out == "a: 1\nexpect:\n  solved: true\n  arrival: {r1: 1.5}\n  tolerance: 0.05\n\n# about b\nb: 2\n"


def test_rewrite_expect_long_arrival_list_is_block_style():
    arrival = {f"robot-number-{i}": float(i) for i in range(10)}
    out = rewrite_expect("a: 1\n", True, arrival, 0.05)
    assert "  arrival:\n    robot-number-0: 0.0\n" in out
    import yaml

    assert yaml.safe_load(out)["expect"]["arrival"] == arrival


def test_rewrite_expect_refuses_flow_top_level():
    with pytest.raises(ValueError):
        rewrite_expect("{a: 1, expect: {solved: true}}\n", True, {}, 0.05)


# ---------------------------------------------------------------- JUnit


def test_junit_report(tmp_path):
    folder = tmp_path / "scen"
    scenario_file(folder, "a.yaml")
    scenario_file(folder, "sub/b.yaml", expect="expect:\n  solved: false\n")
    (folder / "c.yaml").write_text("version: 1\nname: [\n")
    report = tmp_path / "reports" / "junit.xml"
    code, _ = run(folder, junit=report)
    assert code == 2
    root = ET.parse(report).getroot()
    cases = root.findall(".//testcase")
    assert [c.get("name") for c in cases] == ["a.yaml", "c.yaml", "sub/b.yaml"]
    assert all(c.get("classname") == "swarmplan.check" and float(c.get("time")) >= 0 for c in cases)
    failures = root.findall(".//testcase/failure")
    assert len(failures) == 2
    assert root.find("testsuite").get("tests") == "3" and root.find("testsuite").get("failures") == "2"
    by_name = {c.get("name"): c.find("failure") for c in cases}
    assert by_name["a.yaml"] is None
    assert "solved: expected no, got yes" in by_name["sub/b.yaml"].get("message")
    assert by_name["c.yaml"].get("type") == "scenario"
    assert not list(report.parent.glob(".*"))  # no temporary file left


def test_a_failing_unsolved_file_quotes_why_each_robot_was_not_planned(tmp_path):
    folder = tmp_path / "scen"
    scenario_file(folder, "walled.yaml", template=WALLED, expect="expect:\n  solved: true\n")
    report = tmp_path / "junit.xml"
    code, lines = run(folder, junit=report)
    assert code == 1
    result = check_scenario(folder / "walled.yaml", cache_dir=None)
    assert list(result.unplanned) == ["r1"] and result.unplanned["r1"]
    assert f"not planned: r1: {result.unplanned['r1']}" in [line.strip() for line in lines]
    text = ET.parse(report).getroot().find(".//testcase/failure").text
    assert f"not planned: r1: {result.unplanned['r1']}" in text.splitlines()


def test_junit_unwritable_exits_2(tmp_path):
    scenario_file(tmp_path / "scen", "a.yaml")
    (tmp_path / "dir.xml").mkdir()
    code, lines = run(tmp_path / "scen", junit=tmp_path / "dir.xml")
    assert code == 2
    assert any(line.startswith("error: ") and "JUnit" in line for line in lines)
    assert lines[-1] == "1 passed, 0 failed"


# ---------------------------------------------------------------- interruption

DRIVER = """
import multiprocessing, sys, time
from swarmplan_cli.check import regress
from swarmplan_cli.check.regress import running
from swarmplan_cli.util.files import atomic_write

def slow(scenario, cache, progress=None):
    def write(tmp):
        with open(tmp, "wb") as fh:
            fh.write(b"partial")
        time.sleep(60)
    atomic_write(cache.folder / (scenario.name + ".npz"), write)

multiprocessing.set_start_method("fork")  # the workers inherit the stand-in above
import signal
# a process started in the background by a shell inherits SIGINT ignored; swarmplan's main sets its
# own handler, this driver stands in for it
signal.signal(signal.SIGINT, signal.default_int_handler)
running.plan_scenario = slow
try:
    sys.exit(regress.check_folder(sys.argv[1], jobs=2, cache_dir=sys.argv[2]))
except KeyboardInterrupt:
    import os
    print("interrupted", file=sys.stderr, flush=True)
    os._exit(130)  # as swarmplan's main does: no exit handlers joining the stopped pool
"""


@pytest.mark.skipif(not hasattr(__import__("os"), "fork"), reason="needs fork")
def test_ctrl_c_stops_workers_and_leaves_no_partial_file(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    folder, cache = tmp_path / "scen", tmp_path / "cache"
    for rel in ["a.yaml", "b.yaml", "c.yaml", "d.yaml"]:
        scenario_file(folder, rel)
    driver = tmp_path / "driver.py"
    driver.write_text(DRIVER)
    proc = subprocess.Popen([sys.executable, str(driver), str(folder), str(cache)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 90  # generous: only a loaded machine needs it
        while len(list(cache.glob(".*"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert len(list(cache.glob(".*"))) == 2, "the workers did not start writing"
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)  # stops promptly; the bound only keeps CI from hanging
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130
    assert "Traceback" not in err
    assert list(cache.iterdir()) == []


def test_update_reads_a_map_beside_the_folder_from_anywhere(tmp_path, monkeypatch):
    """A scenario whose grid map is ``../maps/tiny.map`` is rewritten by --update from another working folder."""
    import shutil

    from test_maps import DISC, TINY as TINY_MAP

    (tmp_path / "maps").mkdir()
    shutil.copy(TINY_MAP, tmp_path / "maps" / "tiny.map")
    (tmp_path / "scen").mkdir()
    path = tmp_path / "scen" / "s.yaml"
    path.write_text(yaml.safe_dump({
        "version": 1, "name": "up", "floor": {"width": 7.0, "height": 5.0}, "time": {"horizon": 60.0, "step": 0.1},
        "static_obstacles": [{"name": "walls", "grid": {"file": "../maps/tiny.map"}}],
        "robots": [{"name": "r", "shape": DISC, "start": [1.5, 1.5], "goal": [4.5, 3.5]}],
    }, sort_keys=False))
    elsewhere = tmp_path / "else" / "where"  # no ../maps/ from here
    elsewhere.mkdir(parents=True)
    monkeypatch.chdir(elsewhere)
    code, lines = run(tmp_path / "scen", update=True)
    assert code == 0, lines
    assert "expect:" in path.read_text() and not any("would not load" in line for line in lines)


# Two robots with long names: the "expected vs actual" summary is longer than its column.
LONG_NAMES = TINY.replace("""  - name: r1          # the only robot
    shape: {{regular: {{sides: 8, radius: 0.3}}}}
    start: [1.0, 1.0, 0]
    goal: [5.0, 5.0, 0]
""", """  - name: south-shuttle-number-one
    shape: {{regular: {{sides: 8, radius: 0.3}}}}
    start: [1.0, 1.0, 0]
    goal: [5.0, 1.0, 0]
  - name: north-shuttle-number-two
    shape: {{regular: {{sides: 8, radius: 0.3}}}}
    start: [1.0, 5.0, 0]
    goal: [5.0, 5.0, 0]
""")


def test_check_table_wraps_a_long_summary_without_cutting_it(tmp_path):
    from typer.testing import CliRunner
    from swarmplan_cli.cli import app
    from swarmplan_cli.check.regress.reports import SUMMARY_WIDTH

    probe = scenario_file(tmp_path / "probe", "p.yaml", template=LONG_NAMES)
    got = check_scenario(probe, cache_dir=None)
    assert got.passed and got.solved
    arrivals = ", ".join(f"{k}: {v:.4f}" for k, v in got.arrival.items())
    scenario_file(tmp_path / "s", "long.yaml", template=LONG_NAMES,
                  expect=f"expect:\n  solved: true\n  arrival: {{{arrivals}}}\n  tolerance: 0.05\n")
    junit = tmp_path / "junit.xml"
    res = CliRunner().invoke(app, ["check", str(tmp_path / "s"), "--jobs", "1", "--cache-dir", str(tmp_path / "c"),
                                   "--junit", str(junit)])
    assert res.exit_code == 0, res.output
    lines = res.output.splitlines()
    assert lines[-1] == "1 passed, 0 failed"
    first = next(k for k, line in enumerate(lines) if line.startswith("long.yaml "))
    summary = lines[first].split()  # the row: file, solved, makespan, summary..., validator, seconds
    assert summary[-2] == "OK"
    column = lines[0].index("expected vs actual")
    # the summary goes on in its own column on the lines below the row, up to the final line, nothing cut
    rest = [line for line in lines[first + 1:-1]]
    assert rest and all(line[:column].strip() == "" and len(line) <= column + SUMMARY_WIDTH for line in rest)
    text = " ".join([lines[first][column:column + SUMMARY_WIDTH].strip()] + [line.strip() for line in rest])
    want = "solved yes vs yes, " + ", ".join(f"{k} {v:.2f} vs {v:.2f}" for k, v in got.arrival.items())
    assert text == want and "..." not in res.output
    # the JUnit report is as before: one passing test case, no failure
    case = ET.parse(junit).getroot().find(".//testcase")
    assert case.get("name") == "long.yaml" and case.find("failure") is None
