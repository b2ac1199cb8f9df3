"""Interrupted runs leave earlier files intact and no partial file; concurrent runs share the cache."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "paper-case-3.yaml"
SLOW = ROOT / "scenarios" / "pickup-and-deliver.yaml"  # two roadmaps, two robots, pictures


def slow_copy(tmp_path) -> Path:
    """The pickup scenario with ten times the samples: its roadmaps alone take seconds however fast the search."""
    import yaml

    data = yaml.safe_load(SLOW.read_text())
    data["planner"]["samples"] = 10 * data["planner"]["samples"]
    path = tmp_path / "slow.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _wait_for_cpu(pid: int, seconds: float, limit: float = 60.0) -> None:
    """Wait until process ``pid`` has run ``seconds`` of CPU time (or is gone), however busy the machine:
    a fixed sleep reached a loaded machine's run still importing, before its signal handlers were set."""
    tick = os.sysconf("SC_CLK_TCK")
    end = time.monotonic() + limit
    while time.monotonic() < end:
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            return
        if (int(fields[11]) + int(fields[12])) / tick >= seconds:
            return
        time.sleep(0.05)


def swarmplan(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "swarmplan_cli", *map(str, args)], cwd=kw.pop("cwd", ROOT),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_keeps_previous_files(tmp_path, sig, code):
    out = tmp_path / "out"
    out.mkdir()
    (out / "plan.json").write_text('{"previous": true}')
    (out / "snapshots.png").write_bytes(b"previous")
    proc = swarmplan("run", slow_copy(tmp_path), "--out", out, "--cache-dir", tmp_path / "cache", "--quiet")
    _wait_for_cpu(proc.pid, 1.5)  # mid-way: imports done, roadmap or search or pictures under way
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    if proc.returncode in (0, 1):
        pytest.skip("the run finished before the signal arrived")
    assert proc.returncode == code
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    plan = (out / "plan.json").read_text()
    assert plan == '{"previous": true}' or json.loads(plan)["format"] == "swarmplan-plan/1"
    leftovers = [p.name for p in out.iterdir() if ".tmp-" in p.name]
    leftovers += [p.name for p in (tmp_path / "cache").glob("*") if ".tmp-" in p.name] if (tmp_path / "cache").exists() else []
    assert not leftovers


def test_two_runs_share_the_cache(tmp_path):
    cache = tmp_path / "cache"
    procs = [swarmplan("run", SCENARIO, "--out", tmp_path / f"o{k}", "--cache-dir", cache, "--no-gif", "--no-pictures")
             for k in range(2)]
    for p in procs:
        p.communicate(timeout=120)
        assert p.returncode == 0
    plans = [json.loads((tmp_path / f"o{k}" / "plan.json").read_text()) for k in range(2)]
    assert plans[0]["robots"] == plans[1]["robots"]
    files = list(cache.iterdir())
    assert len(files) == 1 and files[0].suffix == ".npz"
    again = swarmplan("run", SCENARIO, "--out", tmp_path / "o3", "--cache-dir", cache, "--no-gif", "--no-pictures")
    again.communicate(timeout=120)
    assert json.loads((tmp_path / "o3" / "plan.json").read_text())["roadmaps"][0]["cached"] is True


def test_ctrl_c_while_drawing_keeps_the_plan(tmp_path):
    """The table and plan.json come before the pictures; a SIGINT while drawing exits 130 with plan.json whole."""
    from swarmplan_cli.check import validate_plan
    from swarmplan_cli.scenario import load_scenario

    hall = ROOT / "bench" / "hall-50.yaml"  # 50 robots: a long GIF at this size and frame count
    out = tmp_path / "out"
    out.mkdir()
    (out / "roadmap.png").write_bytes(b"an earlier run's picture")
    proc = swarmplan("run", hall, "--out", out, "--cache-dir", tmp_path / "cache", "--frames", "300", "--dpi", "150")
    lines = []
    for line in proc.stdout:  # the results table, "wrote .../plan.json", "roadmap cache: ...", then drawing starts
        lines.append(line)
        if line.startswith("roadmap cache: "):
            break
    assert len(lines) > 1 and lines[-2].strip() == f"wrote {out / 'plan.json'}", lines[-3:]
    assert any(line.startswith("makespan ") for line in lines) and any(line.startswith("w00 ") for line in lines)
    plan = json.loads((out / "plan.json").read_text())  # complete before the first picture is drawn
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    rest, err = proc.communicate(timeout=120)
    if proc.returncode in (0, 1):
        pytest.skip("the pictures were drawn before the signal arrived")
    assert proc.returncode == 130 and rest == ""
    assert len(err.strip().splitlines()) == 1 and "while drawing" in err and "Traceback" not in err
    assert json.loads((out / "plan.json").read_text()) == plan
    assert len(plan["robots"]) == 50 and plan["solved"]
    assert validate_plan(load_scenario(hall), plan).ok
    assert not (out / "animation.gif").exists() or (out / "animation.gif").stat().st_size > 0
    assert not (out / "roadmap.png").exists()  # not redrawn: it would show another plan
    assert not [p.name for p in out.iterdir() if ".tmp-" in p.name]
