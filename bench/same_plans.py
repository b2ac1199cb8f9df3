"""Record every plan that swarmplan makes on a fixed set of inputs, to compare two versions byte for byte.

A change that should keep behaviour must keep every plan.json (timing aside). This records, into a folder:

* ``scenarios/``: ``swarmplan run`` on every scenario in ``scenarios/`` and ``tests/data/``;
* ``tests/``: every fleet plan the test suite makes through ``plan_scenario`` (a pytest plugin in this file
  records them, keyed by test and call number);
* ``peers/``: the plain-lattice plans of ``bench/peers.py`` on the shared benchmark instances (``--peers``).

Usage, from the repository root::

    .venv/bin/python bench/same_plans.py record /tmp/before [--peers]
    # ... change the code ...
    .venv/bin/python bench/same_plans.py record /tmp/after [--peers]
    .venv/bin/python bench/same_plans.py compare /tmp/before /tmp/after

``compare`` exits 1 and lists the files that differ, or are only on one side.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
#: Where plan_scenario is defined, newest layout first.
FLEET_MODULES = ("swarmplan_cli.fleet.prioritized", "swarmplan_cli.fleet", "swarmplan_cli.multi")


def _strip(doc: dict) -> dict:
    out = {k: v for k, v in doc.items() if k != "timing"}
    if isinstance(doc.get("scenario"), dict):
        out["scenario"] = {k: v for k, v in doc["scenario"].items() if k != "file"}
    if isinstance(doc.get("groups"), list):  # a group's seconds are a timing
        out["groups"] = [{k: v for k, v in g.items() if k != "seconds"} for g in doc["groups"]]
    return out


def _fleet_record(fleet) -> dict:
    """The plan.json content of a fleet plan, without the scenario file it needs for the header."""
    robots = [{k: getattr(r, k, None) for k in ("name", "solved", "arrival", "path_length", "wait_time", "trajectory",
                                                   "reason", "stops", "footprints")} for r in fleet.robots]
    return {"solved": fleet.solved, "robots": robots, "order": fleet.order, "attempts": fleet.attempts,
            "improve": dict(fleet.improve), "roadmaps": fleet.roadmaps}


def record_scenarios(out: Path) -> None:
    files = sorted((REPO / "scenarios").glob("*.yaml")) + sorted((REPO / "tests" / "data").glob("*.yaml"))
    for f in files:
        dest = out / "scenarios" / f"{f.parent.name}-{f.stem}"
        # python -m from the repository root, so this checkout's package is the one imported
        r = subprocess.run([str(BIN / "python"), "-m", "swarmplan_cli", "run", str(f), "--out", str(dest), "--no-pictures", "--quiet",
                            "--cache-dir", str(out / "roadmaps")], capture_output=True, text=True, cwd=REPO)
        (dest).mkdir(parents=True, exist_ok=True)
        last = r.stderr.splitlines()[-1].replace(str(REPO), "<checkout>") if r.stderr else ""
        (dest / "exit.txt").write_text(f"{r.returncode}\n{last}\n")
        plan = dest / "plan.json"
        if plan.is_file():
            plan.write_text(json.dumps(_strip(json.loads(plan.read_text())), indent=1) + "\n")
        print(f"  {f.relative_to(REPO)}: exit {r.returncode}")


def record_tests(out: Path) -> None:
    env = dict(os.environ, SWARMPLAN_RECORD_PLANS=str(out / "tests"), PYTHONPATH=os.pathsep.join([str(REPO), str(REPO / "bench")]))
    r = subprocess.run([str(BIN / "python"), "-m", "pytest", "-q", "-p", "same_plans", "-x", "-p", "no:cacheprovider"],
                       cwd=REPO, env=env)
    if r.returncode:
        sys.exit(f"the test suite failed (exit {r.returncode}); its plans are incomplete")


def record_peers(out: Path) -> None:
    r = subprocess.run([str(BIN / "python"), str(REPO / "bench" / "peers.py"), "--variants", "lattice", "--dt", "0.05",
                        "--plans", str(out / "peers")], cwd=REPO)
    if r.returncode:
        sys.exit(f"bench/peers.py failed (exit {r.returncode})")


def _normal(path: Path) -> bytes:
    """A file's bytes; in JSON, a path under a temporary folder or of a roadmap cache file counts by its name only."""
    data = path.read_bytes()
    if path.suffix != ".json":
        return data

    def walk(v):
        if isinstance(v, dict):
            return {k: walk(x) for k, x in v.items()}
        if isinstance(v, list):
            return [walk(x) for x in v]
        if isinstance(v, str) and (v.startswith(tempfile.gettempdir() + os.sep) or v.endswith(".npz")):
            return Path(v).name  # a cache file's folder is the recording's own
        return v

    return json.dumps(walk(json.loads(data)), indent=1).encode()


def compare(a: Path, b: Path) -> int:
    def files(root):
        return {p.relative_to(root) for p in root.rglob("*") if p.is_file() and "roadmaps" not in p.parts}

    fa, fb = files(a), files(b)
    random = {p for p in fa ^ fb if p.parts[0] == "tests"}  # inputs one run drew and the other did not
    bad = sorted(str(p) + " (only in " + (str(a) if p in fa else str(b)) + ")" for p in (fa ^ fb) - random)
    bad += sorted(str(p) for p in fa & fb if _normal(a / p) != _normal(b / p))
    for line in bad:
        print("DIFFERS", line)
    print(f"{len(fa & fb) - sum(1 for x in bad if '(only' not in x)} of {len(fa & fb)} files on both sides the same;"
          f" {len(random)} test inputs recorded on one side only (drawn at random), {len(bad)} differences")
    return 1 if bad else 0


# --- the pytest plugin (-p same_plans) -------------------------------------------------------------------------


def pytest_configure(config):
    folder = os.environ.get("SWARMPLAN_RECORD_PLANS")
    if not folder:
        return
    for name in FLEET_MODULES:
        try:
            mod = importlib.import_module(name)
        except ImportError:
            continue
        if hasattr(mod, "plan_scenario"):
            break
    else:
        raise RuntimeError("no plan_scenario found")
    original = mod.plan_scenario

    def recorded(scenario, *args, **kwargs):
        fleet = original(scenario, *args, **kwargs)
        test = os.environ.get("PYTEST_CURRENT_TEST", "outside").rsplit(" (", 1)[0]
        inputs = json.dumps({"test": test, "scenario": scenario.model_dump(mode="json")}, default=repr)
        # keyed by the test and its input: a test that draws random scenarios (hypothesis) records others each run
        key = hashlib.sha256(inputs.encode()).hexdigest()[:20]
        body = json.dumps({"test": test, "scenario": scenario.model_dump(mode="json"), "plan": _fleet_record(fleet)},
                          indent=1, default=repr) + "\n"
        Path(folder).mkdir(parents=True, exist_ok=True)
        for n in range(1, 1000):  # the same input planned again is kept once per distinct plan
            path = Path(folder) / f"{key}-{n:03d}.json"
            try:
                with open(path, "x") as fh:
                    fh.write(body)
                break
            except FileExistsError:
                if path.read_text() == body:
                    break
        return fleet

    mod.plan_scenario = recorded


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    rec = sub.add_parser("record")
    rec.add_argument("out", type=Path)
    rec.add_argument("--peers", action="store_true", help="also the 60 bench-peers lattice instances")
    rec.add_argument("--no-tests", action="store_true")
    cmp_ = sub.add_parser("compare")
    cmp_.add_argument("a", type=Path)
    cmp_.add_argument("b", type=Path)
    args = ap.parse_args(argv)
    if args.cmd == "compare":
        return compare(args.a, args.b)
    if args.out.exists():
        shutil.rmtree(args.out)  # a roadmap cache left from an earlier run would change plan.json's "cached"
    args.out.mkdir(parents=True)
    record_scenarios(args.out)
    if not args.no_tests:
        record_tests(args.out)
    if args.peers:
        record_peers(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
