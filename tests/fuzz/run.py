"""``make fuzz``: many random scenarios through the CLI (see :mod:`driver` for the properties).

Usage, from the repository root::

    .venv/bin/python tests/fuzz/run.py [--cases 3000] [--start 0] [--pictures-every 10] [--twice-every 5] [--render-every 3]

Prints progress and a summary (cases, exit codes of ``run``, refused, failures with their seeds),
writes each failing scenario to ``outputs/fuzz/fuzz-<seed>.yaml`` (``swarmplan run`` it again) and
exits 1 on any broken property.
"""

from __future__ import annotations

import argparse
import collections
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from driver import fresh, run_case  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=3000)
    ap.add_argument("--start", type=int, default=0, help="First seed; the cases are start, start+1, ...")
    ap.add_argument("--pictures-every", type=int, default=10, help="Every n-th case also draws run's pictures.")
    ap.add_argument("--twice-every", type=int, default=5, help="Every n-th case is run twice and the plans compared.")
    ap.add_argument("--render-every", type=int, default=3, help="Every n-th case is drawn again by render.")
    ap.add_argument("--out", type=Path, default=Path("outputs/fuzz"), help="Where failing scenarios are written.")
    args = ap.parse_args(argv)

    codes = collections.Counter()
    failed = []
    began = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="swarmplan-fuzz-") as tmp:
        for n, seed in enumerate(range(args.start, args.start + args.cases)):
            case = run_case(seed, fresh(Path(tmp) / "case"), pictures=n % args.pictures_every == 0,
                            twice=n % args.twice_every == 0, render=n % args.render_every == 0)
            codes[case.exit_code] += 1
            if case.failures:
                failed.append(case)
                args.out.mkdir(parents=True, exist_ok=True)
                (args.out / f"fuzz-{seed}.yaml").write_text(case.scenario_text)
                print(f"seed {seed}: FAILED: " + "; ".join(case.failures), flush=True)
            if (n + 1) % 50 == 0 or n + 1 == args.cases:
                print(f"{n + 1}/{args.cases} cases, {time.monotonic() - began:.0f} s, exit codes "
                      f"{dict(sorted(codes.items()))}, {len(failed)} failed", flush=True)
    print(f"\n{args.cases} cases (seeds {args.start}..{args.start + args.cases - 1}) in {time.monotonic() - began:.0f} s")
    print(f"exit codes of run: " + ", ".join(f"{k}: {v}" for k, v in sorted(codes.items(), key=lambda kv: str(kv[0]))))
    print(f"planned (0): {codes[0]}, some robot unplanned (1): {codes[1]}, refused (2): {codes[2]}")
    if failed:
        print(f"{len(failed)} failed; scenarios in {args.out}/:")
        for case in failed:
            print(f"  seed {case.seed}: " + "; ".join(case.failures))
        return 1
    print("no property broken")
    return 0


if __name__ == "__main__":
    sys.exit(main())
