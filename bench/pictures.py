"""Time the pictures of a 50-robot plan against its planning time (issue #25).

Plans ``bench/hall50.py``'s hall (written to a temporary folder), then draws its pictures
with ``render_run``: the PNGs alone (snapshots, roadmap, intervals), then the GIF alone,
and prints the seconds of each beside the planning time.

Usage: python bench/pictures.py [--robots N] [--profile]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from hall50 import hall_yaml  # noqa: E402
from swarmplan_cli.fleet import plan_scenario  # noqa: E402
from swarmplan_cli.output import plan_document, render_run  # noqa: E402
from swarmplan_cli.roadmap import RoadmapCache  # noqa: E402
from swarmplan_cli.scenario import load_scenario  # noqa: E402


def _timed(fn):
    """``fn()``'s result, wall seconds and CPU seconds of this process (the machine may be shared)."""
    t0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - t0, time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=50)
    ap.add_argument("--prm", type=int, default=None, metavar="SAMPLES", help="The hall on a PRM of this many samples.")
    ap.add_argument("--profile", action="store_true", help="Print the top of a cProfile of the PNGs.")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "hall.yaml"
        path.write_text(hall_yaml(args.robots, prm=args.prm))
        sc = load_scenario(path)
        cache = RoadmapCache(Path(tmp) / "cache")
        _, first_s, first_c = _timed(lambda: plan_scenario(sc, cache))  # as one `swarmplan run`: loads compiled code
        fleet, plan_s, plan_c = _timed(lambda: plan_scenario(sc, cache))  # again in the same process, roadmap cached
        doc = plan_document(sc, path, fleet)
        out = Path(tmp) / "out"
        kw = dict(roadmaps=fleet.roadmap_data, path_intervals=fleet.path_intervals())
        _, warm_s, _ = _timed(lambda: render_run(sc, doc, out, gif=False, pictures=True, **kw))  # + matplotlib, fonts
        if args.profile:
            import cProfile
            import pstats

            pr = cProfile.Profile()
            pr.enable()
        written, png_s, png_c = _timed(lambda: render_run(sc, doc, out, gif=False, pictures=True, **kw))
        if args.profile:
            pr.disable()
            pstats.Stats(pr).sort_stats("cumulative").print_stats(25)
        _, gif_s, gif_c = _timed(lambda: render_run(sc, doc, out, gif=True, pictures=False, **kw))
        names = ", ".join(p.name for p in written)
        print(f"{args.robots} robots{f', PRM {args.prm}' if args.prm else ', lattice'}: seconds wall / CPU")
        print(f"  planning      {first_s:6.2f} / {first_c:6.2f} (first in the process), "
              f"{plan_s:6.2f} / {plan_c:6.2f} (again)")
        print(f"  PNGs          {png_s:6.2f} / {png_c:6.2f} ({names}; {warm_s:.2f} s wall the first time)")
        print(f"  GIF           {gif_s:6.2f} / {gif_c:6.2f}")
        print(f"  all pictures  {png_s + gif_s:6.2f} / {png_c + gif_c:6.2f}")


if __name__ == "__main__":
    main()
