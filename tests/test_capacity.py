"""`swarmplan capacity` and Dask underneath: a real LocalCluster of 2 workers, shared by the module, no mocks.

Every trial's plan is checked by the validator inside the trial (a trial succeeds only when its plan
validates); the failing trials' plans written to disk are validated again here.
"""

from __future__ import annotations

import copy
import csv
import json
import os
import signal
import shutil
import sys
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from swarmplan_cli.check import validate_plan
from swarmplan_cli.cli import app
from swarmplan_cli.scenario import load_scenario, parse_scenario
from swarmplan_cli.study import capacity_answer, draw_robots, run_study, run_trial, study_payload, trial_seed, wilson_interval
from swarmplan_cli.util import Jobs

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()

SMALL = {
    "version": 1, "name": "small-hall",
    "floor": {"width": 10.0, "height": 10.0},
    "time": {"horizon": 12.0, "step": 0.1},
    "planner": {"samples": 300, "min_edges": 6, "dilation": 0.05, "seed": 1},
    "static_obstacles": [
        {"name": "rack-a", "shape": {"rectangle": {"width": 6.0, "height": 1.0}}, "pose": [5.0, 3.5, 0]},
        {"name": "rack-b", "shape": {"rectangle": {"width": 6.0, "height": 1.0}}, "pose": [5.0, 6.5, 0]},
    ],
    "dynamic_obstacles": [{"name": "cart", "shape": {"rectangle": {"width": 0.8, "height": 0.4}},
                           "motion": {"circle": {"center": [5.0, 5.0], "radius": 0.6, "period": 8.0}}}],
    "robots": [
        {"name": "amr", "shape": {"regular": {"sides": 8, "radius": 0.3}}, "start": [1, 1, 0], "goal": [9, 9, 0]},
        {"name": "tug", "shape": {"rectangle": {"width": 0.8, "height": 0.4}}, "start": [9, 1, 0],
         "goal": [1, 9, 0], "speed": 0.8},
    ],
    "capacity": {
        "fleet": [{"robot": "amr", "weight": 2}, {"robot": "tug"}],
        "tasks": {"stations": [{"name": f"s{i}", "pose": p} for i, p in enumerate(
            [[1, 1], [9, 1], [1, 9], [9, 9], [3, 5], [7, 5], [5, 9], [5, 1]])]},
        "sizes": [2, 5, 8], "trials": 3, "seed": 4,
    },
}


def write_scenario(folder: Path, data: dict, name: str = "small.yaml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def same_numbers(doc: dict) -> dict:
    """A study document without what depends on the machine (plan and wall times, where it ran)."""
    trials = [{k: v for k, v in t.items() if k not in ("plan_s", "plan_cpu_s")} for t in doc["trials"]]
    sizes = [{k: v for k, v in s.items() if k != "plan_s_mean"} for s in doc["sizes"]]
    return {"trials": trials, "sizes": sizes, "summary": doc["summary"]}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("capacity")


@pytest.fixture(scope="module")
def small(folder):
    return write_scenario(folder / "scen", SMALL)


@pytest.fixture(scope="module")
def cluster():
    with Jobs(workers=2) as jobs:
        yield jobs


@pytest.fixture(scope="module")
def serial_doc(small, folder):
    with Jobs(serial=True) as jobs:
        return run_study(load_scenario(small), small, jobs, out_dir=folder / "serial", cache_dir=folder / "cache")


def test_wilson_interval_known_values():
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-4)
    assert wilson_interval(10, 10) == pytest.approx((0.72247, 1.0), abs=1e-4)
    assert wilson_interval(5, 10) == pytest.approx((0.23659, 0.76341), abs=1e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_serial_study_writes_its_files_and_failing_plans_validate(serial_doc, folder):
    out = folder / "serial"
    doc = json.loads((out / "capacity.json").read_text())
    assert doc["format"] == "swarmplan-capacity/1" and not doc["interrupted"]
    assert [s["size"] for s in doc["sizes"]] == [2, 5, 8] and len(doc["trials"]) == 9
    rows = list(csv.DictReader((out / "capacity.csv").open()))
    assert [(int(r["size"]), int(r["trial"])) for r in rows] == [(t["size"], t["trial"]) for t in doc["trials"]]
    assert (out / "capacity.png").stat().st_size > 10_000
    for s in doc["sizes"]:
        assert s["wilson_low"] <= s["success_rate"] <= s["wilson_high"]
    ok = [t for t in doc["trials"] if t["success"]]
    assert ok and all(t["mean_delay"] >= 0 and t["makespan"] > 0 for t in ok)
    failed = [t for t in doc["trials"] if not t["success"]]
    assert failed and all(t["reason"] for t in failed)  # this small hall fails some trials (a short horizon)
    for size in {t["size"] for t in failed}:
        trial_dir = out / f"failed-n{size}"
        sc = load_scenario(trial_dir / "scenario.yaml")
        assert len(sc.robots) == size
        plan = json.loads((trial_dir / "plan.json").read_text())
        unplanned = {r["name"] for r in plan["robots"] if not r["solved"]}
        assert unplanned  # these trials fail for want of a path; the robots planned are safe among themselves:
        # the only contacts are with unplanned robots left at their starts, which robots planned earlier ignore
        report = validate_plan(sc, plan)
        assert all({v.robot, v.other} & unplanned for v in report.violations)
    expected = max((s["size"] for s in doc["sizes"] if s["success_rate"] >= 0.95), default=None)
    assert doc["summary"]["capacity"] == expected
    assert doc["summary"]["capacity_is_lower_bound"] == (expected == 8)


def test_a_capacity_at_the_largest_size_tried_is_a_lower_bound():
    sizes = [{"size": n, "trials": 4, "success_rate": 1.0, "delay_mean": 1.0} for n in (4, 8)]
    assert capacity_answer(sizes, 0.95, None)["capacity_is_lower_bound"]
    sizes[1]["success_rate"] = 0.5
    answer = capacity_answer(sizes, 0.95, None)
    assert answer["capacity"] == 4 and not answer["capacity_is_lower_bound"]


def test_the_same_seed_draws_the_same_trials(small):
    sc = load_scenario(small)
    seed = trial_seed(4, 5, 1)
    assert seed == trial_seed(4, 5, 1) != trial_seed(4, 5, 2)
    a, b = draw_robots(sc, 5, seed), draw_robots(sc, 5, seed)
    assert a == b and len(a) == 5
    starts = [tuple(r["start"][:2]) for r in a]
    goals = [tuple(r["goal"][:2]) for r in a]
    assert len(set(starts)) == len(set(goals)) == 5 and all(s != g for s, g in zip(starts, goals))


def test_a_two_worker_cluster_gives_the_serial_numbers(cluster, small, folder, serial_doc):
    doc = run_study(load_scenario(small), small, cluster, out_dir=folder / "dask", cache_dir=folder / "cache")
    assert doc["settings"]["mode"] == "local 2"
    assert same_numbers(doc) == same_numbers(serial_doc)


# asked of a worker through the builtin eval, which imports nothing there (a function of this module would
# import this module, and the planner with it, to run)
PLANNER_LOADED = "all(m in __import__('sys').modules for m in ('swarmplan_cli.fleet', 'swarmplan_cli.study.trial'))"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="workers are forked on Linux only")
def test_workers_start_with_the_planner_this_process_imported():
    assert eval(PLANNER_LOADED)  # this test module imported it
    with Jobs(workers=2) as jobs:
        assert set(jobs.client.run(eval, PLANNER_LOADED).values()) == {True}  # before any job ran there


def test_a_trial_that_raises_is_recorded_and_reasoned(small):
    text = small.read_text().replace("horizon: 12.0", "horizon: -1")  # the worker cannot parse this
    job = {"study": study_payload(text, "broken.yaml", {}), "size": 2, "trial": 0, "seed": 1, "cache_dir": None}
    out = run_trial(job)
    assert out["error"] and not out["success"] and "ScenarioError" in out["reason"] and "time.horizon" in out["reason"]


def test_regions_draw_free_poses_inside_them(folder):
    data = copy.deepcopy(SMALL)
    data["name"] = "regions"
    data["capacity"]["tasks"] = {"regions": [{"name": "west", "polygon": [[0, 0], [2, 0], [2, 10], [0, 10]]},
                                             {"name": "east", "polygon": [[8, 0], [10, 0], [10, 10], [8, 10]]}]}
    data["capacity"]["sizes"] = [3]
    data["capacity"]["trials"] = 2
    path = write_scenario(folder / "regions", data)
    res = runner.invoke(app, ["capacity", str(path), "--serial", "--out", str(folder / "regions" / "out"),
                              "--cache-dir", str(folder / "cache"), "--no-plot"])
    assert res.exit_code == 0, res.output
    doc = json.loads((folder / "regions" / "out" / "capacity.json").read_text())
    assert len(doc["trials"]) == 2
    robots = draw_robots(load_scenario(path), 3, doc["trials"][0]["seed"], world=_world(path))
    for r in robots:
        for pose in (r["start"], r["goal"]):
            assert pose[0] <= 2 or pose[0] >= 8


def _world(path):
    from swarmplan_cli.roadmap import static_world

    return static_world(load_scenario(path))


def test_cli_capacity_serial_prints_the_answer(small, folder):
    out = folder / "cli"
    res = runner.invoke(app, ["capacity", str(small), "--serial", "--out", str(out), "--cache-dir",
                              str(folder / "cache"), "--sizes", "2,5", "--trials", "2", "--seed", "9",
                              "--success", "0.5", "--delay", "0.1"])
    assert res.exit_code == 0, res.output
    assert "capacity: " in res.output and "(success rate >= 0.5" in res.output
    assert "mean delay first exceeds 0.1 s at" in res.output
    doc = json.loads((out / "capacity.json").read_text())
    assert doc["settings"] == {"sizes": [2, 5], "trials": 2, "seed": 9, "success": 0.5, "delay": 0.1, "mode": "serial",
                               "time_limit": 60.0}  # the scenario's planner.time_limit (its default)
    for name in ("capacity.json", "capacity.csv", "capacity.png"):
        assert f"wrote {out / name}" in res.output and (out / name).is_file()
    assert " 1 robots" not in res.output and " 1 trials" not in res.output


def test_capacity_time_limit_goes_to_every_trial_and_the_failed_trials_scenario(small, folder):
    out = folder / "limit"
    res = runner.invoke(app, ["capacity", str(small), "--serial", "--out", str(out), "--cache-dir",
                              str(folder / "cache"), "--sizes", "8", "--time-limit", "7.5", "--no-plot"])
    assert res.exit_code == 0, res.output
    doc = json.loads((out / "capacity.json").read_text())
    assert doc["settings"]["time_limit"] == 7.5
    failed = out / "failed-n8"
    assert failed.is_dir(), res.output  # this small hall fails some trials of 8 robots (a short horizon)
    sc = load_scenario(failed / "scenario.yaml")
    assert sc.planner.time_limit == 7.5  # it plans as the trial did
    plan = json.loads((failed / "plan.json").read_text())
    unplanned = {r["name"] for r in plan["robots"] if not r["solved"]}
    assert unplanned and all({v.robot, v.other} & unplanned for v in validate_plan(sc, plan).violations)
    for bad in ("0", "-1", "nan"):
        res = runner.invoke(app, ["capacity", str(small), "--serial", "--out", str(folder / "bad"), "--time-limit", bad])
        assert res.exit_code == 2 and f"error: --time-limit {bad}: must be a number of seconds above 0" in res.output


def test_sizes_running_downwards_are_refused_with_the_way_round(small, folder):
    res = runner.invoke(app, ["capacity", str(small), "--serial", "--out", str(folder / "down"), "--sizes", "10:4:2"])
    assert res.exit_code == 2
    assert "runs from 10 up to 4, which is smaller; give 4:10:2" in res.output


def test_check_on_a_scheduler_started_here_keeps_table_and_junit(cluster, folder, tmp_path):
    scen = tmp_path / "scen"
    scen.mkdir()
    for name, horizon in (("a.yaml", 20.0), ("b.yaml", 30.0)):
        data = {k: v for k, v in copy.deepcopy(SMALL).items() if k != "capacity"}
        data["name"], data["time"]["horizon"] = name[0], horizon
        write_scenario(scen, data, name)
    (scen / "bad.yaml").write_text("version: [\n")
    address = cluster.client.scheduler.address
    args = ["--cache-dir", str(folder / "cache")]
    on_dask = runner.invoke(app, ["check", str(scen), "--scheduler", address, "--junit", str(tmp_path / "a.xml"), *args])
    local = runner.invoke(app, ["check", str(scen), "--jobs", "1", "--junit", str(tmp_path / "b.xml"), *args])
    assert on_dask.exit_code == local.exit_code == 2  # the unreadable file

    def strip_seconds(text):
        return [line.rsplit(None, 1)[0] if line and not line.startswith(" ") else line for line in text.splitlines()]

    assert strip_seconds(on_dask.output) == strip_seconds(local.output)
    assert on_dask.output.splitlines()[-1] == "2 passed, 1 failed"

    def junit(path):
        import re
        return re.sub(r'time="[^"]*"', "", path.read_text())

    assert junit(tmp_path / "a.xml") == junit(tmp_path / "b.xml")


def test_check_job_elsewhere_carries_the_files(folder, tmp_path):
    """A job checked where its files are not (another machine) writes its bytes out and names the original."""
    from swarmplan_cli.check.regress.running import _job, check_job

    scen = tmp_path / "scen"
    scen.mkdir()
    data = {k: v for k, v in copy.deepcopy(SMALL).items() if k != "capacity"}
    data["time"]["horizon"] = 30.0  # solved: an unsolved file without expectations fails check
    write_scenario(scen, data, "p.yaml")
    job = _job(scen / "p.yaml", scen, folder / "cache", True)
    shutil.rmtree(scen)  # as on a worker that does not see this folder
    result = check_job(job)
    assert result.passed and result.path == str(scen / "p.yaml") and result.document["scenario"]["file"] == str(scen / "p.yaml")


@pytest.mark.parametrize("change, place", [
    (lambda c: c.update(sizes="many"), "capacity.sizes"),
    (lambda c: c.pop("tasks"), "capacity.tasks"),
    (lambda c: c["fleet"].__setitem__(0, {"robot": "ghost"}), "capacity.fleet[0].robot"),
    (lambda c: c.update(sizes=[2, 20]), "capacity.tasks.stations"),
    (lambda c: c.update(tasks={"regions": [{"name": "inside", "polygon": [[3, 3.2], [7, 3.2], [7, 3.8], [3, 3.8]]}]}),
     "capacity.tasks.regions[0]"),
])
def test_bad_capacity_blocks_exit_2_naming_their_place(folder, change, place):
    data = copy.deepcopy(SMALL)
    change(data["capacity"])
    path = write_scenario(folder / "bad", data)
    res = runner.invoke(app, ["capacity", str(path), "--serial", "--out", str(folder / "bad" / "out")])
    assert res.exit_code == 2, res.output
    assert res.output.startswith("error: ") and place in res.output, res.output
    assert not (folder / "bad" / "out" / "capacity.json").exists()


def test_no_capacity_block_and_too_large_sizes_exit_2(folder, small):
    data = copy.deepcopy(SMALL)
    del data["capacity"]
    path = write_scenario(folder / "none", data)
    res = runner.invoke(app, ["capacity", str(path), "--serial"])
    assert res.exit_code == 2 and "no capacity block" in res.output
    res = runner.invoke(app, ["capacity", str(small), "--serial", "--sizes", "9"])
    assert res.exit_code == 2 and "capacity.tasks.stations" in res.output


def test_an_unreachable_scheduler_exits_2_in_one_line(small, folder, monkeypatch):
    monkeypatch.setenv("SWARMPLAN_CONNECT_TIMEOUT", "1.5")
    for command in (["capacity", str(small), "--out", str(folder / "unreachable")], ["check", str(small.parent)]):
        res = runner.invoke(app, [*command, "--scheduler", "tcp://127.0.0.1:1", "--cache-dir", str(folder / "cache")])
        assert res.exit_code == 2
        assert len(res.output.strip().splitlines()) == 1 and "tcp://127.0.0.1:1" in res.output, res.output


@pytest.mark.parametrize("where", ["serial", "cluster"])
def test_an_interruption_keeps_the_finished_trials(where, cluster, small, folder, serial_doc):
    """Ctrl-C arrives as KeyboardInterrupt in the main thread: the queued trials are cancelled, the finished
    ones written (atomically, as every file), and the interruption goes on up."""
    out = folder / f"interrupted-{where}"

    def progress(finished, total):
        if finished == 3:
            raise KeyboardInterrupt

    engine = cluster if where == "cluster" else Jobs(serial=True)
    with pytest.raises(KeyboardInterrupt):
        run_study(load_scenario(small), small, engine, out_dir=out, cache_dir=folder / "cache", progress=progress)
    doc = json.loads((out / "capacity.json").read_text())
    assert doc["interrupted"] and len(doc["trials"]) == 3
    by_key = {(t["size"], t["trial"]): t for t in same_numbers(serial_doc)["trials"]}
    assert all({k: v for k, v in t.items() if k not in ("plan_s", "plan_cpu_s")} == by_key[(t["size"], t["trial"])]
               for t in doc["trials"])
    assert len(list(csv.DictReader((out / "capacity.csv").open()))) == 3
    assert not list(out.glob(".*"))  # no temporary file left


def test_a_worker_killed_mid_study_changes_nothing(cluster, small, folder, serial_doc):
    """Last in the module: one worker process is killed while trials run; Dask reruns its task elsewhere."""
    pids = cluster.worker_pids()
    assert len(pids) == 2
    killed = []

    def progress(finished, total):
        if killed:
            return
        busy = [addr for addr, keys in cluster.client.processing().items() if keys and addr in pids]
        if busy:  # a worker in the middle of a trial
            os.kill(pids[busy[0]], signal.SIGKILL)
            killed.append(pids[busy[0]])

    doc = run_study(load_scenario(small), small, cluster, out_dir=folder / "killed", cache_dir=folder / "cache",
                    progress=progress)
    assert killed and killed[0] not in cluster.worker_pids().values()
    assert same_numbers(doc) == same_numbers(serial_doc)


def test_the_schema_describes_the_capacity_block():
    import jsonschema

    from swarmplan_cli.scenario import scenario_json_schema

    schema = scenario_json_schema()
    assert set(schema["$defs"]["Capacity"]["properties"]) == {"fleet", "tasks", "sizes", "trials", "seed"}
    assert set(schema["$defs"]["SizeRange"]["properties"]) == {"from", "to", "step"}
    shipped = yaml.safe_load((ROOT / "scenarios" / "hall-capacity.yaml").read_text())
    jsonschema.validate(shipped, schema)
    jsonschema.validate(SMALL, schema)
    ranged = copy.deepcopy(SMALL)
    ranged["capacity"]["sizes"] = {"from": 2, "to": 8, "step": 3}
    jsonschema.validate(ranged, schema)
    assert parse_scenario(yaml.safe_dump(ranged)).capacity.size_list() == [2, 5, 8]
