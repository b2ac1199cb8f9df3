"""Do two versions of the validator report the same? Plans from the fuzzer's scenarios, and mutations of them.

    python bench/validate_same.py cases DIR [--seeds 0:120]        # plan the scenarios, write plans + mutations
    python bench/validate_same.py report DIR OUT.json [--code ROOT]  # validate every plan with ROOT's validator
    python bench/validate_same.py compare A.json B.json

``cases`` plans ``tests/fuzz/scenarios.py``'s scenarios of the seeds and the shipped ``scenarios/`` with this
checkout, and writes each plan and three mutations of it (one robot's rows jittered by 0.4 m, one robot driving
another's path, one robot's rows sped up). ``report`` runs in a fresh process with ``ROOT`` (a checkout, e.g. a
``git worktree`` of main) first on the path. ``compare`` says whether violations and notes (time, robot, other,
kind) are the same, and in how many plans the details differ.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]


def make_cases(folder: Path, seeds: range) -> int:
    """Plan the scenarios and write ``NAME.plan.json``, ``NAME.mK.plan.json`` and ``NAME.src`` into ``folder``."""
    sys.path[:0] = [str(REPO), str(REPO / "tests")]
    from fuzz.scenarios import random_scenario
    from swarmplan_cli.fleet import plan_scenario
    from swarmplan_cli.output import plan_document
    from swarmplan_cli.roadmap import RoadmapCache
    from swarmplan_cli.scenario import load_scenario

    folder.mkdir(parents=True, exist_ok=True)
    cache = RoadmapCache(folder / "cache")
    files = [(f"fz{s}", None, s) for s in seeds] + [(p.stem, p, None) for p in sorted((REPO / "scenarios").glob("*.yaml"))]
    n = 0
    for name, path, seed in files:
        if path is None:
            path = folder / f"{name}.yaml"
            path.write_text(yaml.safe_dump(random_scenario(seed), sort_keys=False))
        try:
            sc = load_scenario(path)
            doc = plan_document(sc, path, plan_scenario(sc, cache))
        except Exception as exc:  # a scenario the planner refuses is no case
            print(f"{name}: skipped ({type(exc).__name__})")
            continue
        (folder / f"{name}.src").write_text(str(path.resolve()))
        (folder / f"{name}.plan.json").write_text(json.dumps(doc))
        for m, mutated in enumerate(_mutations(doc, np.random.default_rng(n))):
            (folder / f"{name}.m{m}.plan.json").write_text(json.dumps(mutated))
        n += 1
    return n


def _mutations(doc: dict, rng) -> list[dict]:
    """Three mutated copies: jittered rows, another robot's path, rows sped up (one robot each)."""
    solved = [i for i, r in enumerate(doc["robots"]) if r["solved"] and len(r["trajectory"]) > 2]
    out = []
    for m in range(3 if solved else 0):
        d = copy.deepcopy(doc)
        i = int(rng.choice(solved))
        rows = np.array(d["robots"][i]["trajectory"])
        if m == 0:
            rows[1:-1, 1:3] += rng.normal(0, 0.4, size=(len(rows) - 2, 2))
        elif m == 1 and len(solved) > 1:
            j = int(rng.choice([k for k in solved if k != i]))
            first, last = rows[0].copy(), rows[-1].copy()
            rows = np.array(d["robots"][j]["trajectory"])
            rows[1:-1, 1:3] += rng.normal(0, 0.05, size=(len(rows) - 2, 2))
            rows[0, 1:], rows[-1, 1:] = first[1:], last[1:]
        else:
            rows[1:-1, 0] *= 0.7
        d["robots"][i]["trajectory"] = rows.tolist()
        out.append(d)
    return out


def report(folder: Path, out: Path) -> None:
    """Validate every plan of ``folder`` with the ``swarmplan_cli`` first on the path; write the reports."""
    from swarmplan_cli.check import validate_plan
    from swarmplan_cli.scenario import load_scenario

    res = {}
    for plan in sorted(folder.glob("*.plan.json")):
        sc = load_scenario(Path((folder / f"{plan.name.split('.')[0]}.src").read_text()))
        t0 = time.perf_counter()
        r = validate_plan(sc, json.loads(plan.read_text()))
        res[plan.name] = {"violations": [[v.time, v.robot, v.other, v.kind, v.detail] for v in r.violations],
                          "notes": [[v.time, v.robot, v.other, v.kind, v.detail] for v in r.notes],
                          "seconds": time.perf_counter() - t0}
    out.write_text(json.dumps(res))


def compare(a: dict, b: dict) -> int:
    """Print the plans whose findings differ; 0 when none does."""
    key = lambda v: (round(v[0], 6), v[1], v[2] or "", v[3])  # noqa: E731
    differ = details = 0
    for name in sorted(a):
        x, y = a[name], b[name]
        if any(sorted(map(key, x[k])) != sorted(map(key, y[k])) for k in ("violations", "notes")):
            differ += 1
            print(f"{name}: findings differ")
        elif sorted(map(str, x["violations"])) != sorted(map(str, y["violations"])):
            details += 1
    ta, tb = (sum(r["seconds"] for r in d.values()) for d in (a, b))
    print(f"{len(a)} plans: {differ} with other findings, {details} with the same findings in other words;"
          f" validation {ta:.1f} s against {tb:.1f} s")
    return 1 if differ else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("cases")
    c.add_argument("folder", type=Path)
    c.add_argument("--seeds", default="0:120")
    r = sub.add_parser("report")
    r.add_argument("folder", type=Path)
    r.add_argument("out", type=Path)
    r.add_argument("--code", type=Path, help="the checkout whose validator reports (default: this one)")
    r.add_argument("--here", action="store_true", help=argparse.SUPPRESS)
    m = sub.add_parser("compare")
    m.add_argument("a", type=Path)
    m.add_argument("b", type=Path)
    args = ap.parse_args(argv)
    if args.cmd == "cases":
        lo, hi = (int(x) for x in args.seeds.split(":"))
        print(f"{make_cases(args.folder, range(lo, hi))} scenarios planned")
        return 0
    if args.cmd == "report":
        if args.here:
            report(args.folder, args.out)
            return 0
        root = str((args.code or REPO).resolve())
        env = {**os.environ, "PYTHONPATH": root}
        return subprocess.call([sys.executable, __file__, "report", str(args.folder), str(args.out), "--here"], env=env)
    return compare(json.loads(args.a.read_text()), json.loads(args.b.read_text()))


if __name__ == "__main__":
    sys.exit(main())
