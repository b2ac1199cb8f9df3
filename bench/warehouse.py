"""Fleet-scale warehouse scenarios (issue #21): N robots on the 170 x 84 m MovingAI warehouse map.

Writes a swarmplan scenario YAML: the map as a ``grid`` static obstacle (as ``bench/peers.py`` builds its
scenarios, whose ``scenario_data`` this reuses), N robots with start and goal at random distinct free cell
centres (``numpy.random.default_rng(seed)``), ``planner.order: shortest-first``, a 4000 s horizon, and either
the 8-connected lattice over cell centres (32-gon discs fitting a cell) or a PRM of 20,000 samples with
``min_edges: 8`` (octagons of radius 0.3).

    python bench/warehouse.py --robots 1000 --roadmap lattice --out /tmp/wh1000.yaml

With ``--run`` (or ``--validate``) each N (``--robots 100,200,500,1000``) is planned with ``swarmplan run`` and
checked with ``swarmplan validate`` (``--no-validate``: not), each in a fresh process, and a table gives planning time (plan.json's
``timing.total_s``), run wall time, validate wall time, the peak RSS of each process, the solved count and the
planning time per robot.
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

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from bench.peers import FOOTPRINTS, bench_dir, scenario_data  # noqa: E402
from swarmplan_cli.scenario import read_movingai  # noqa: E402

MAP = "warehouse-10-20-10-2-2"
HORIZON = 4000.0
PRM_SAMPLES = 20_000
PRM_MIN_EDGES = 8
PRM_SHAPE = {"regular": {"sides": 8, "radius": 0.3}}
LATTICE_SHAPE = FOOTPRINTS["inscribed"]  # a 32-gon just inside the disc of radius sqrt(2)/4: fits a cell


def free_cells(blocked: np.ndarray) -> np.ndarray:
    """``(F, 2)`` centres ``(x, y)`` of the free cells of a MovingAI grid (row 0 at the top, 1 m cells)."""
    height = blocked.shape[0]
    i, j = np.nonzero(~blocked)
    return np.stack([j + 0.5, height - i - 0.5], axis=1)


def warehouse_data(robots: int, roadmap: str, seed: int = 1, map_path: Path | None = None,
                   moves: str | None = None, corners: bool = True, reach: float | None = None) -> dict:
    """The scenario mapping: ``robots`` robots on the warehouse map, on a ``lattice`` or ``prm`` roadmap.

    Parameters
    ----------
    robots : int
        Number of robots; starts are distinct free cells, goals too.
    roadmap : {"lattice", "prm"}
        The 8-connected lattice over cell centres, or a PRM of 20,000 samples (``min_edges: 8``).
    seed : int, optional
        Seed of ``numpy.random.default_rng`` drawing the cells.
    map_path : pathlib.Path, optional
        The map file (default: the shared bench folder's warehouse map).
    moves : {"roadmap", "any-angle"}, optional
        ``planner.moves`` (default: roadmap on the lattice, the scenario default on the PRM). On the lattice,
        any-angle is its any-angle neighbourhood (no ``max_edge``).
    corners : bool, optional
        ``planner.roadmap.lattice.corners`` of an any-angle lattice.
    reach : float, optional
        ``planner.roadmap.lattice.reach`` of an any-angle lattice (default: the scenario default).

    Returns
    -------
    dict
        What the YAML file holds.
    """
    map_path = Path(map_path or bench_dir() / "maps" / f"{MAP}.map").resolve()
    blocked = read_movingai(map_path)
    height, width = blocked.shape
    cells = free_cells(blocked)
    if robots > len(cells):
        raise ValueError(f"{robots} robots but only {len(cells)} free cells")
    rng = np.random.default_rng(seed)
    starts = cells[rng.choice(len(cells), robots, replace=False)]
    goals = cells[rng.choice(len(cells), robots, replace=False)]
    agents = [{"start": [float(x), float(y)], "goal": [float(u), float(v)]} for (x, y), (u, v) in zip(starts, goals)]
    variant = "lattice" if roadmap == "lattice" else "prm"
    data = scenario_data(MAP, map_path, width, height, PRM_SAMPLES, agents, variant, "inscribed", 1000)
    data["name"] = f"warehouse-{robots}-{roadmap}-s{seed}"
    data["description"] = f"{MAP}, {robots} random robots, {roadmap} roadmap, seed {seed} (bench/warehouse.py)"
    data["time"] = {"horizon": HORIZON}
    planner = data["planner"]
    planner.pop("reorder_attempts", None)  # the default, as a new user would have it
    if roadmap == "prm":
        planner.update(min_edges=PRM_MIN_EDGES, samples=PRM_SAMPLES)
    if moves is not None:
        planner["moves"] = moves
        if roadmap == "lattice" and moves == "any-angle":
            planner.pop("max_edge", None)  # the lattice's straight moves are longer than a diagonal
            planner["roadmap"]["lattice"]["corners"] = bool(corners)
            if reach is not None:
                planner["roadmap"]["lattice"]["reach"] = float(reach)
    shape = LATTICE_SHAPE if roadmap == "lattice" else PRM_SHAPE
    for r in data["robots"]:
        r["shape"] = shape
        r["start"], r["goal"] = r["start"] + [0.0], r["goal"] + [0.0]
    return data


class _Dumper(yaml.SafeDumper):
    """YAML without anchors: every robot spells its shape out."""

    def ignore_aliases(self, data):
        return True


def write_scenario(path: Path, robots: int, roadmap: str, seed: int = 1, moves: str | None = None,
                   corners: bool = True, reach: float | None = None) -> Path:
    """Write the scenario of :func:`warehouse_data` to ``path``."""
    data = warehouse_data(robots, roadmap, seed, moves=moves, corners=corners, reach=reach)
    path.write_text(yaml.dump(data, Dumper=_Dumper, sort_keys=False))
    return path


# The CLI run in the child, which then writes its own peak resident set (VmHWM, kB) to the file named in
# SWARMPLAN_HWM. getrusage's ru_maxrss would not do: Linux carries the high-water mark of the process image
# before exec over, so every child would show at least this process's own peak.
_CHILD = """
import os, runpy, sys
sys.argv = ["swarmplan", *sys.argv[1:]]
try:
    runpy.run_module("swarmplan_cli", run_name="__main__")
finally:
    with open("/proc/self/status") as fh:
        hwm = next(line.split()[1] for line in fh if line.startswith("VmHWM:"))
    with open(os.environ["SWARMPLAN_HWM"], "w") as fh:
        fh.write(hwm)
"""


def _timed(args: list[str]) -> tuple[int, float, float, str]:
    """Run ``swarmplan ARGS`` in a fresh process; ``(exit code, wall s, its peak RSS GB, output)``."""
    with tempfile.TemporaryDirectory() as tmp, tempfile.TemporaryFile() as fh:
        hwm = Path(tmp) / "hwm"
        env = {**os.environ, "SWARMPLAN_HWM": str(hwm),
               "PYTHONPATH": os.pathsep.join(filter(None, [str(REPO), os.environ.get("PYTHONPATH")]))}
        t0 = time.perf_counter()
        code = subprocess.call([sys.executable, "-c", _CHILD, *args], stdout=fh, stderr=subprocess.STDOUT, env=env)
        wall = time.perf_counter() - t0
        fh.seek(0)
        text = fh.read().decode(errors="replace")
        rss = int(hwm.read_text()) / 1e6 if hwm.is_file() else float("nan")  # kB to GB
    return code, wall, rss, text


def run_case(n: int, roadmap: str, seed: int, work: Path, validate: bool, moves: str | None = None,
             corners: bool = True, reach: float | None = None) -> dict:
    """Write, plan (``swarmplan run``) and validate (``swarmplan validate``) one case, each in its own process."""
    tag = f"{roadmap}-{moves or 'default'}{'' if corners else '-nocorners'}{'' if reach is None else f'-r{reach:g}'}"
    path = work / f"wh{n}-{tag}.yaml"
    write_scenario(path, n, roadmap, seed, moves, corners, reach)
    out = work / f"wh{n}-{tag}"
    code, wall, rss, text = _timed(["run", str(path), "--out", str(out), "--cache-dir", str(work / "cache"),
                                          "--no-pictures", "--quiet"])
    row = {"robots": n, "moves": moves or "default", "run_exit": code, "run_wall_s": wall, "run_rss_gb": rss}
    plan_path = out / "plan.json"
    if not plan_path.is_file():
        row["problem"] = text.strip().splitlines()[-1:] or ["no plan"]
        return row
    doc = json.loads(plan_path.read_text())
    row["planning_s"] = doc["timing"]["total_s"]
    row["solved"] = sum(r["solved"] for r in doc["robots"])
    if validate:
        code, wall, rss, text = _timed(["validate", str(path), str(plan_path)])
        last = text.strip().splitlines()[-1] if text.strip() else ""
        row.update(validate_exit=code, validate_s=wall, validate_rss_gb=rss, validate_says=last)
    return row


def _table(rows: list[dict]) -> str:
    """The cases as a Markdown table."""
    head = ("| robots | moves | planning s | run wall s | run peak RSS GB | solved | planning per robot |"
            " validate s | validate peak RSS GB | validate says |")
    lines = [head, "|---" * 10 + "|"]
    for r in rows:
        def f(key, spec=".2f"):
            return format(r[key], spec) if key in r else "-"
        per = f"{1000 * r['planning_s'] / r['robots']:.1f} ms" if "planning_s" in r else "-"
        said = r.get("validate_says") or " ".join(r.get("problem", ["-"]))
        moves = r.get("moves", "-") + ("" if r.get("reach") is None else f" (reach {r['reach']:g})")
        lines.append(f"| {r['robots']} | {moves} | {f('planning_s')} | {f('run_wall_s')} | {f('run_rss_gb')} | "
                     f"{r.get('solved', '-')} | {per} | {f('validate_s')} | {f('validate_rss_gb')} | {said[:70]} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", default="100", help="N, or a comma-separated list of N with --run")
    ap.add_argument("--roadmap", choices=("lattice", "prm"), default="lattice")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, help="the scenario YAML to write (one N)")
    ap.add_argument("--run", action="store_true",
                    help="plan each N with swarmplan run, validate it with swarmplan validate, print a table")
    ap.add_argument("--validate", action="store_true", help="the same as --run")
    ap.add_argument("--no-validate", action="store_true", help="with --run: plan only")
    ap.add_argument("--work", type=Path, help="with --run: folder for scenarios, plans and the roadmap cache")
    ap.add_argument("--moves", default=None,
                    help="planner.moves, or a comma-separated list run in turn for each N (default: the variant's)")
    ap.add_argument("--no-corners", action="store_true", help="an any-angle lattice without corner poses")
    ap.add_argument("--reach", default=None,
                    help="planner.roadmap.lattice.reach of an any-angle lattice, or a comma-separated list run in turn")
    args = ap.parse_args(argv)
    ns = [int(x) for x in args.robots.split(",") if x.strip()]
    moves = [m.strip() for m in args.moves.split(",") if m.strip()] if args.moves else [None]
    reaches = [float(r) for r in args.reach.split(",") if r.strip()] if args.reach else [None]
    args.run = args.run or args.validate
    if not args.run:
        if len(ns) != 1 or args.out is None:
            ap.error("write one scenario: --robots N --out FILE (or --run)")
        write_scenario(args.out, ns[0], args.roadmap, args.seed, moves[0], not args.no_corners, reaches[0])
        print(f"wrote {args.out}")
        return 0
    work = args.work or Path(tempfile.mkdtemp(prefix="swarmplan-warehouse-"))
    work.mkdir(parents=True, exist_ok=True)
    rows = []
    for n in ns:
        for m in moves:  # interleaved: each N with every moves (and any-angle reach) in turn
            for r in (reaches if m == "any-angle" else [None]):
                rows.append(run_case(n, args.roadmap, args.seed, work, not args.no_validate, m, not args.no_corners, r))
                rows[-1]["reach"] = r
                print(json.dumps(rows[-1]), flush=True)
    print(f"\nwarehouse {args.roadmap}, seed {args.seed} (files in {work})\n")
    print(_table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
