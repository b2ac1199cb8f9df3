"""Capacity study speed (`make bench`): the same study serially and on a 2-worker Dask LocalCluster.

Each mode runs as its own `swarmplan capacity` process (fresh imports, the roadmap cache warm from a first
unmeasured run), timed end to end; the study's own wall time (capacity.json `wall_s`: trials only, cluster
start-up excluded) is given too. The two must give the same numbers (plan times aside). Timings are
reported, never asserted.

The default study is the shipped hall's own sizes (8 to 32) with 6 trials each (24 trials, about a minute
serially): a study a user runs is of this size or larger, and the cluster's few seconds of start-up weigh less
in it than in a toy one (docs/design/study.md, 'Workers forked').

Usage: python bench/capacity.py [--scenario scenarios/hall-capacity.yaml] [--sizes 8,16,24,32] [--trials 6]
                                [--workers 2] [--rounds 1]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def study(scenario: Path, out: Path, cache: Path, sizes: str, trials: int, mode: list[str]) -> tuple[float, dict]:
    """Run one study as a subprocess; its end-to-end seconds and capacity.json."""
    cmd = [sys.executable, "-m", "swarmplan_cli", "capacity", str(scenario), "--out", str(out), "--cache-dir",
           str(cache), "--sizes", sizes, "--trials", str(trials), "--quiet", "--no-plot", *mode]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=ROOT, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0, json.loads((out / "capacity.json").read_text())


def numbers(doc: dict) -> list:
    return [{k: v for k, v in t.items() if k not in ("plan_s", "plan_cpu_s")} for t in doc["trials"]]


def cpu(doc: dict) -> float:
    """CPU seconds the trials' planning took (the planning thread's), whatever else ran on the machine."""
    return sum(t["plan_cpu_s"] for t in doc["trials"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "hall-capacity.yaml")
    ap.add_argument("--sizes", default="8,16,24,32")
    ap.add_argument("--trials", type=int, default=6)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rounds", type=int, default=1, help="Serial and distributed runs, interleaved.")
    args = ap.parse_args()
    load = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="swarmplan-bench-capacity-") as tmp:
        tmp = Path(tmp)
        cache = tmp / "roadmaps"
        study(args.scenario, tmp / "warm", cache, args.sizes.split(",")[0], 1, ["--serial"])  # builds the roadmaps
        rows = []
        for r in range(args.rounds):
            s_wall, s_doc = study(args.scenario, tmp / f"serial{r}", cache, args.sizes, args.trials, ["--serial"])
            d_wall, d_doc = study(args.scenario, tmp / f"dask{r}", cache, args.sizes, args.trials,
                                  ["--workers", str(args.workers)])
            same = numbers(s_doc) == numbers(d_doc)
            rows.append((s_wall, s_doc["wall_s"], d_wall, d_doc["wall_s"], same, cpu(s_doc), cpu(d_doc)))
        n = len(s_doc["trials"])
        print(f"capacity study of {args.scenario.name}: sizes {args.sizes}, {args.trials} trials each ({n} trials)")
        print(f"{'round':>5} {'serial s':>9} {'(trials)':>9} {f'{args.workers} workers s':>12} {'(trials)':>9}"
              f" {'speed-up':>9} {'(trials)':>9} {'same numbers':>13} {'planning cpu s serial/workers':>30}")
        for r, (sw, st, dw, dt, same, sc, dc) in enumerate(rows):
            print(f"{r:>5} {sw:>9.1f} {st:>9.1f} {dw:>12.1f} {dt:>9.1f} {sw / dw:>8.2f}x {st / dt:>8.2f}x"
                  f" {'yes' if same else 'NO':>13} {f'{sc:.1f} / {dc:.1f}':>30}")
        print(f"load average (1 min) before / after: {load[0]:.1f} / {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"
              " (other work on the machine takes its share of the cores: compare the CPU seconds too)")
        cap = s_doc["summary"]["capacity"]
        print(f"capacity (success >= 0.95): {cap}; per size: "
              + ", ".join(f"{s['size']}: {s['success_rate']:.2f}" for s in s_doc["sizes"]))


if __name__ == "__main__":
    main()
