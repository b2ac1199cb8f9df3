"""Every command against broken or hostile input: exit 2, one located message, no traceback, nothing written."""

import copy
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from helpers import BASE
from swarmplan_cli.cli import app

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]
GOOD_PLAN = None


def variant(**changes):
    data = copy.deepcopy(BASE)
    for path, value in changes.items():
        node = data
        keys = path.split("__")
        for k in keys[:-1]:
            node = node[int(k)] if k.isdigit() else node[k]
        last = keys[-1]
        node[int(last) if last.isdigit() else last] = value
    return yaml.safe_dump(data, sort_keys=False).encode()


BAD_SCENARIOS = {
    "invalid-yaml": (b"version: 1\nname: [unclosed\n", "line"),
    "top-level-list": (b"- 1\n- 2\n", "mapping"),
    "unknown-key": (variant(robots__0__speeed=1.0), "robots[0]"),
    "wrong-type": (variant(floor__width="wide"), "floor.width"),
    "nan": (variant(robots__0__speed=float("nan")), "robots[0].speed"),
    "inf": (variant(time__horizon=float("inf")), "time.horizon"),
    "negative-size": (variant(floor__height=-3.0), "floor.height"),
    "zero-size": (variant(robots__0__shape={"circle": {"radius": 0.0}}), "robots[0].shape"),
    "huge": (variant(floor__width=10000.0, floor__height=10000.0, planner__samples=10**9), "planner.samples"),
    "huge-steps": (variant(time__horizon=1e7, time__step=0.001), "time"),
    "self-crossing": (variant(static_obstacles__0__shape={"polygon": [[0, 0], [1, 1], [1, 0], [0, 1]]}), "static_obstacles[0].shape"),
    "alias-bomb": (b"a: &a [x,x,x,x,x,x,x,x,x,x]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a,*a]\nc: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b,*b]\n"
                   b"d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c,*c]\ne: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d,*d]\nf: [*e,*e,*e,*e,*e,*e,*e,*e,*e,*e]\n", "alias"),
    "non-utf8": (b"version: 1\nname: \xff\xfe\n", "UTF-8"),
    "bad-name": (variant(name="../../etc"), "name"),
    "start-in-obstacle": (variant(robots__0__start=[5.0, 5.0, 0]), "robots[0].start"),
}


def scenario_commands(path, tmp_path):
    out = tmp_path / "out"
    return [
        ["run", str(path), "--out", str(out), "--cache-dir", str(tmp_path / "cache")],
        ["build-roadmap", str(path), "--cache-dir", str(tmp_path / "cache")],
        ["validate", str(path), str(ROOT / "tests" / "helpers.py")],
        ["render", str(path), str(ROOT / "tests" / "helpers.py"), "--out", str(out)],
    ]


def assert_refused(res, where, tmp_path):
    assert res.exit_code == 2, res.output
    text = res.output.strip()
    assert len(text.splitlines()) == 1, text
    assert text.startswith("error: ") and "Traceback" not in text
    assert where.lower() in text.lower(), text
    assert not (tmp_path / "out").exists() and not (tmp_path / "cache").exists()


@pytest.mark.parametrize("case", sorted(BAD_SCENARIOS))
def test_bad_scenario_refused_by_every_command(tmp_path, case):
    content, where = BAD_SCENARIOS[case]
    path = tmp_path / "bad.yaml"
    path.write_bytes(content)
    for args in scenario_commands(path, tmp_path):
        assert_refused(runner.invoke(app, args), where, tmp_path)


def test_directory_and_missing_file(tmp_path):
    (tmp_path / "dir.yaml").mkdir()
    for target in ("dir.yaml", "missing.yaml"):
        for args in scenario_commands(tmp_path / target, tmp_path):
            assert_refused(runner.invoke(app, args), target, tmp_path)


@pytest.mark.parametrize("plan_text, where", [
    ("not json", "plan"),
    ('{"format": "someone-else/2", "robots": []}', "format"),
    ("[1, 2, 3]", "plan"),
    (b"\xff\xfe{}", "UTF-8"),
])
def test_foreign_plan_refused(tmp_path, plan_text, where):
    sc = tmp_path / "s.yaml"
    sc.write_bytes(variant())
    plan = tmp_path / "plan.json"
    plan.write_bytes(plan_text if isinstance(plan_text, bytes) else plan_text.encode())
    for args in (["validate", str(sc), str(plan)], ["render", str(sc), str(plan), "--out", str(tmp_path / "out")]):
        res = runner.invoke(app, args)
        assert res.exit_code == 2 and "Traceback" not in res.output
        assert len(res.output.strip().splitlines()) == 1
        assert not (tmp_path / "out").exists()


def test_plan_directory_refused(tmp_path):
    sc = tmp_path / "s.yaml"
    sc.write_bytes(variant())
    res = runner.invoke(app, ["validate", str(sc), str(tmp_path)])
    assert res.exit_code == 2 and "Traceback" not in res.output


def test_check_on_missing_folder_and_bad_file(tmp_path):
    res = runner.invoke(app, ["check", str(tmp_path / "nope")])
    assert res.exit_code == 2
    (tmp_path / "bad.yaml").write_bytes(BAD_SCENARIOS["nan"][0])
    res = runner.invoke(app, ["check", str(tmp_path), "--jobs", "1", "--cache-dir", str(tmp_path / "c")])
    assert res.exit_code == 2 and "robots[0].speed" in res.output and res.output.strip().endswith("0 passed, 1 failed")
