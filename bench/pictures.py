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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=50)
    ap.add_argument("--profile", action="store_true", help="Print the top of a cProfile of the PNGs.")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "hall.yaml"
        path.write_text(hall_yaml(args.robots))
        sc = load_scenario(path)
        t0 = time.perf_counter()
        plan_scenario(sc, RoadmapCache(Path(tmp) / "cache"))  # as in one `swarmplan run` (loads the compiled code)
        first_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        fleet = plan_scenario(sc, RoadmapCache(Path(tmp) / "cache"))  # again in the same process
        plan_s = time.perf_counter() - t0
        doc = plan_document(sc, path, fleet)
        out = Path(tmp) / "out"
        kw = dict(roadmaps=fleet.roadmap_data, path_intervals=fleet.path_intervals())
        render_run(sc, doc, out, gif=False, pictures=True, **kw)  # imports matplotlib, fonts
        if args.profile:
            import cProfile
            import pstats

            pr = cProfile.Profile()
            pr.enable()
        t0 = time.perf_counter()
        written = render_run(sc, doc, out, gif=False, pictures=True, **kw)
        png_s = time.perf_counter() - t0
        if args.profile:
            pr.disable()
            pstats.Stats(pr).sort_stats("cumulative").print_stats(25)
        t0 = time.perf_counter()
        render_run(sc, doc, out, gif=True, pictures=False, **kw)
        gif_s = time.perf_counter() - t0
        names = ", ".join(p.name for p in written)
        print(f"{args.robots} robots: planning {first_s:.2f} s (first in the process), {plan_s:.2f} s (again); "
              f"PNGs {png_s:.2f} s ({names}); GIF {gif_s:.2f} s")


if __name__ == "__main__":
    main()
