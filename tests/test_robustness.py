"""Interrupted runs leave earlier files intact and no partial file; concurrent runs share the cache."""

import json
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
    time.sleep(1.5)  # mid-way: imports done, roadmap or search or pictures under way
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
