"""swarmplan beside published grid MAPF planners (Continuous-CBS and AA-SIPP-m) on their own instances.

For every map and task of the shared benchmark slice (``../shared/bench`` from
the repository root, or ``$SWARMPLAN_BENCH_DIR``) and every agent count k
found in its ``peer-results.csv``, this builds a scenario (the MovingAI map as
a ``grid`` static obstacle, the first k agents as 32-gon discs), plans it with
``plan_scenario`` under a time limit, checks every plan with ``validate_plan``,
and prints a table beside the peers' numbers. Four variants are run: the
8-connected lattice over cell centres (the peers' graph, ``planner.moves:
roadmap``); the same with ``planner.improve_attempts`` (``--improve``, default
10: orders tried for a lower sum of arrival times; past 80 % of the time limit
none is planned further, and one cut there is dropped); ``any-angle``, the
any-angle lattice (the default ``planner.moves``: straight moves to the cell
centres up to ``lattice.reach`` cells away and corner poses, ``--reach``,
``--corners``), beside AA-SIPP-m's any-angle mode; and our sampled
PRM with as many nodes as the map has free cells and 12 neighbours per node.
A fifth, ``cbs``, is the plain lattice planned by conflict-based search over all
robots (``planner.fleet: conflict-based``, ``planner.time_limit`` the time limit),
for k <= 20; an instance counts as solved only when the search solved it (not
the priority plan made after a search that ran out of time), and a table of it
against CCBS follows the main one. All plan with
``planner.order: shortest-first``.

Run ``.venv/bin/python bench/peers.py`` (``make bench-peers``); ``--quick``,
``--maps``, ``--tasks``, ``--max-agents`` and ``--variants`` run a part of it.
"""

from __future__ import annotations

import argparse
import cProfile
import csv
import gc
import io
import json
import math
import os
import pstats
import signal
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

from swarmplan_cli.output import plan_document  # noqa: E402
from swarmplan_cli.scenario import expand_maps, read_movingai  # noqa: E402
from swarmplan_cli.fleet import plan_scenario  # noqa: E402
from swarmplan_cli.roadmap import RoadmapCache  # noqa: E402
from swarmplan_cli.scenario import load_scenario  # noqa: E402
from swarmplan_cli.check import validate_plan  # noqa: E402
from swarmplan_cli.roadmap import get_roadmap, roadmap_specs, static_world  # noqa: E402

#: The peers' disc radius (m) and speed (m/s).
RADIUS = 0.353553
SPEED = 1.0
VARIANTS = ("lattice", "lattice-improve", "any-angle", "prm", "cbs")
CBS_MAX_K = 20  # the cbs variant (planner.fleet: conflict-based on the lattice) runs fleets up to this size
IMPROVE = 10  # planner.improve_attempts of the lattice-improve variant
# planner.order of every variant (--order): on these instances shortest-first's sum of arrival times is up to
# 4.2 % lower than file order's (AA-SIPP-m's fifo) and at most 0.2 % higher (means per map and k, plain lattice)
ORDER = "shortest-first"
# time.step of the scenarios (--step): moving bodies are checked in pieces this long, each grown by its motion
# (up to 0.1 m at 0.2 s and 1 m/s). On the room map the plain lattice's flowtime is within 1 % of CCBS at every k
# for 0.15-0.25 s (0.1 s: 1.0102 at k = 20; 0.3 s: 1.0105 at k = 15), and 0.2 s plans ~12 % quicker than 0.1 s
STEP = 0.2
PRM_DILATION = 0.025  # half of the default translation resolution (0.05 m): it covers the gap between checked poses
# the default: the agents keep >= 0.146 m from blocked cells at cell centres and on the moves between them, so
# it changes no node or edge of the lattice (with none, swarmplan warns that a move could graze a cell)
LATTICE_DILATION = 0.05
# neighbours per PRM node: with the default 6, this map's PRM is so sparse that paths run 30-60 % longer
# than the lattice's (room task 1, k = 5: flowtime 351 against 219 with 12); 12 costs a longer build only
PRM_MIN_EDGES = 12
FOOTPRINTS = {
    # the default: a 32-point circle of the peers' radius, circumscribing it (slightly larger)
    "circumscribed": {"circle": {"radius": RADIUS, "points": 32}},
    # the bench README's suggestion: a 32-gon just inside the peers' open disc
    "inscribed": {"regular": {"sides": 32, "radius": 0.3535}},
}


class _Timeout(Exception):
    pass


def bench_dir() -> Path:
    """The shared benchmark folder: ``$SWARMPLAN_BENCH_DIR`` or ``../shared/bench`` beside the repository."""
    env = os.environ.get("SWARMPLAN_BENCH_DIR")
    return Path(env) if env else REPO.parent / "shared" / "bench"


def read_peers(path: Path) -> dict:
    """Peer results keyed by ``(map, task, agents, solver)``."""
    out = {}
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            num = lambda v: float(v) if v not in ("", None) else None  # noqa: E731
            out[(row["map"], int(row["task"]), int(row["agents"]), row["solver"])] = {
                "solved": row["solved"].strip().lower() == "true",
                "flowtime": num(row["flowtime"]), "makespan": num(row["makespan"]),
                "runtime_s": num(row["runtime_s"]), "wall_s": num(row["wall_s"]),
            }
    return out


def scenario_data(map_name, map_path, width, height, free, agents, variant, footprint, reorder,
                  improve=IMPROVE, order=ORDER, step=STEP, reach=None, corners=None) -> dict:
    """The scenario of one instance, as the mapping a YAML file would hold."""
    planner = {"dilation": LATTICE_DILATION, "margin": 0.0, "reorder_attempts": reorder, "seed": 1, "order": order}
    if variant == "lattice-improve":
        planner["improve_attempts"] = improve
    if variant == "cbs":  # the plain lattice planned by conflict-based search over all robots (no fallback counted)
        planner.update(fleet="conflict-based", time_limit=CBS_LIMIT[0])
    if variant.startswith("lattice") or variant == "cbs":
        # start and goal are lattice nodes; joining them only within one diagonal step and moving on
        # roadmap edges only keeps the searched graph the 8-connected lattice
        planner.update(roadmap={"lattice": {"connect": 8}}, min_edges=8, max_edge=math.sqrt(2.0) + 1e-6,
                       moves="roadmap")
    elif variant == "any-angle":
        # the same lattice with straight moves between cell centres that see each other (AA-SIPP-m's any-angle mode)
        lattice = {"connect": 8} if reach is None else {"connect": 8, "reach": reach}
        if corners is not None:
            lattice["corners"] = bool(corners)
        planner.update(roadmap={"lattice": lattice}, min_edges=8, moves="any-angle")
    else:
        # PRM edges run at any angle and pass blocked cells at any distance: the dilation keeps them off
        planner.update(samples=free, dilation=PRM_DILATION, min_edges=PRM_MIN_EDGES)
    return {
        "version": 1,
        "name": f"{map_name}-k{len(agents)}-{variant}",
        "description": f"{map_name}, {len(agents)} agents, {variant} roadmap (bench/peers.py)",
        "floor": {"width": float(width), "height": float(height)},
        "time": {"horizon": 4.0 * (width + height), "step": step},
        "planner": planner,
        "static_obstacles": [{"name": "map", "grid": {"file": str(map_path), "cell": 1.0, "origin": [0.0, 0.0]}}],
        "robots": [
            {"name": f"a{i:02d}", "shape": FOOTPRINTS[footprint], "start": list(a["start"]), "goal": list(a["goal"]),
             "speed": SPEED, "rotation": False}
            for i, a in enumerate(agents)
        ],
    }


CBS_LIMIT = [30.0]  # planner.time_limit of the cbs variant (main sets it to --budget)


def _plan_with_limit(sc, cache, budget: float, profile: bool):
    """``plan_scenario`` stopped after ``budget`` seconds (None then); also the profile when asked."""
    def alarm(_sig, _frame):
        raise _Timeout()

    old = signal.signal(signal.SIGALRM, alarm)
    prof = cProfile.Profile() if profile else None
    signal.setitimer(signal.ITIMER_REAL, budget)
    t0 = time.perf_counter()
    try:
        if prof:
            prof.enable()
        fleet = plan_scenario(sc, cache, improve_until=t0 + 0.8 * budget)
    except _Timeout:
        fleet = None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        if prof:
            prof.disable()
        signal.signal(signal.SIGALRM, old)
    return fleet, time.perf_counter() - t0, prof


# Host speed (see speed_check): on a quiet moment of the 2-core machine these notes were written on (2026-12-17)
# the reference instance planned in 18-20 ms; under load, minutes apart, the same code took up to 40 % longer.
REFERENCE = ("room-64-64-8", 1, 5)
QUIET_MS = 19.0


def speed_check(root: Path, tmp: Path, cache, runs: int = 5):
    """Median ms of ``runs`` plans of the reference instance (plain lattice), or None without its files.

    Timed before and after the benchmark, it tells how fast the host was: single-run wall times, and so wall/aa,
    move with it (the peers' times are fixed, from another machine).
    """
    m, task, k = REFERENCE
    map_path, tasks = (root / "maps" / f"{m}.map").resolve(), root / "tasks" / f"{m}-{task}.json"
    if not (map_path.is_file() and tasks.is_file()):
        return None
    blocked = read_movingai(map_path)
    height, width = blocked.shape
    data = scenario_data(m, map_path, width, height, int((~blocked).sum()), json.loads(tasks.read_text())[:k],
                         "lattice", "circumscribed", 1000)
    path = tmp / "speed-check.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    sc = load_scenario(path)
    plan_scenario(sc, cache)  # its roadmap, built once
    times = []
    for _ in range(runs):
        gc.collect()
        t0 = time.perf_counter()
        plan_scenario(sc, cache)
        times.append(time.perf_counter() - t0)
    return 1000 * sorted(times)[runs // 2]


def run_instance(path: Path, cache, budget: float, dt: float, profile: bool, plans: Path | None = None) -> dict:
    """Plan and validate one scenario file; with ``plans``, write its plan.json there (timing and file aside)."""
    sc = load_scenario(path)
    gc.collect()  # the garbage of earlier instances is not collected on this one's time
    fleet, wall, prof = _plan_with_limit(sc, cache, budget, profile)
    out = {"wall_s": wall, "timeout": fleet is None, "prof": prof, "robots": len(sc.robots)}
    if fleet is None:
        out.update(solved=False, n_solved=0, flowtime=None, makespan=None, valid=None, problem="time limit")
        return out
    arrivals = [r.arrival for r in fleet.robots]
    out["n_solved"] = sum(r.solved for r in fleet.robots)
    out["solved"] = fleet.solved
    if sc.planner.fleet == "conflict-based":  # solved by the search itself, not by the priority plan after it
        out["solved"] = fleet.solved and bool(fleet.groups) and fleet.groups[0]["solved"]
        out["expansions"] = fleet.groups[0]["expansions"] if fleet.groups else None
    out["flowtime"] = sum(arrivals) if fleet.solved else None
    out["makespan"] = max(arrivals) if fleet.solved else None
    out["attempts"] = fleet.attempts
    doc = plan_document(sc, path, fleet)
    if plans is not None:
        kept = {k: v for k, v in doc.items() if k != "timing"}
        kept["scenario"] = {k: v for k, v in doc["scenario"].items() if k != "file"}
        plans.mkdir(parents=True, exist_ok=True)
        (plans / f"{path.stem}.json").write_text(json.dumps(kept, indent=1) + "\n")
    # Nothing moves after the last arrival, so checking up to just past it covers the whole horizon.
    last = max(row[0] for r in fleet.robots for row in r.trajectory)
    check = expand_maps(sc).model_copy(update={"time": sc.time.model_copy(update={"horizon": min(sc.time.horizon, last + 1.0)})})
    report = validate_plan(check, doc, dt=dt)
    out["valid"] = report.ok
    out["problem"] = None if report.ok else f"{len(report.violations)} violations, first: {report.violations[0]}"
    return out


def _fmt(v, spec=".3f", none="-"):
    return none if v is None else format(v, spec)


def _mean(xs):
    return sum(xs) / len(xs) if xs else None


def summarise(results, peers, variants, maps, ks) -> str:
    """The side-by-side table: one line per (map, k)."""
    short = {"lattice": "lat", "lattice-improve": "lat+i", "any-angle": "any", "prm": "prm", "cbs": "cbs"}
    solvers = ["ccbs", "aa", "aa-any", *[short[v] for v in variants]]
    groups = [("solved", solvers, 6), ("flowtime / ccbs (pairs)", solvers[1:], 13),
              ("mean wall s", solvers[1:], 8), ("wall / aa (any: / aa-any)", solvers[3:], 7)]
    if "any-angle" in variants:
        groups.append(("any / aa-any flowtime", ["mean", "max"], 8))
    top = f"{'':<24}{'':>3}{'':>3}"
    sub = f"{'map':<24}{'k':>3}{'n':>3}"
    for title, cols, w in groups:
        top += " | " + title.ljust(len(cols) * w)
        sub += " | " + "".join(f"{c:>{w}}" for c in cols)
    lines = [top, sub, "-" * len(sub)]
    for m in maps:
        for k in ks[m]:
            rows = [r for r in results if r["map"] == m and r["k"] == k]
            tasks = sorted({r["task"] for r in rows})
            if not tasks:
                continue
            cc = {t: peers.get((m, t, k, "ccbs")) for t in tasks}
            aa = {t: peers.get((m, t, k, "aa-sipp-m")) for t in tasks}
            aa_any = {t: peers.get((m, t, k, "aa-sipp-m-anyangle")) for t in tasks}
            ours = [{r["task"]: r for r in rows if r["variant"] == v} for v in variants]
            everyone = [aa, aa_any, *ours]

            def ok(src, t):
                return bool(src.get(t) and src[t]["solved"])

            line = f"{m:<24}{k:>3}{len(tasks):>3} | "
            line += "".join(f"{sum(ok(src, t) for t in tasks):>6}" for src in [cc, *everyone])
            line += " | "
            for src in everyone:
                pairs = [src[t]["flowtime"] / cc[t]["flowtime"] for t in tasks if ok(cc, t) and ok(src, t)]
                line += f"{_mean(pairs):>9.4f} ({len(pairs)})" if pairs else f"{'-':>13}"
            line += " | "
            for src in everyone:
                w = _mean([src[t]["wall_s"] for t in tasks if ok(src, t)])
                line += f"{_fmt(w, '.3f'):>8}"
            line += " | "
            for v, src in zip(variants, ours):
                ref = aa_any if v == "any-angle" else aa
                both = [(src[t]["wall_s"], ref[t]["wall_s"]) for t in tasks if ok(src, t) and ok(ref, t)]
                line += f"{sum(a for a, _ in both) / sum(b for _, b in both):>6.1f}x" if both else f"{'-':>7}"
            if "any-angle" in variants:
                src = ours[variants.index("any-angle")]
                pairs = [src[t]["flowtime"] / aa_any[t]["flowtime"] for t in tasks if ok(src, t) and ok(aa_any, t)]
                line += " | " + (f"{_mean(pairs):>8.4f}{max(pairs):>8.4f}" if pairs else f"{'-':>16}")
            lines.append(line)
    return "\n".join(lines)


def cbs_table(results, peers, maps, ks) -> str:
    """The cbs variant against CCBS per (map, k): solved, mean flowtime ratio and wall ratio where both solved."""
    lines = [f"{'cbs vs ccbs':<24}{'k':>3} {'solved cbs/ccbs':>16} {'flowtime ratio (pairs)':>24} {'wall ratio':>11}"
             f" {'mean expansions':>16}"]
    for m in maps:
        for k in ks[m]:
            rows = {r["task"]: r for r in results if r["map"] == m and r["k"] == k and r["variant"] == "cbs"}
            if not rows:
                continue
            cc = {t: peers.get((m, t, k, "ccbs")) for t in rows}
            both = [t for t in rows if rows[t]["solved"] and cc[t] and cc[t]["solved"]]
            ratio = [rows[t]["flowtime"] / cc[t]["flowtime"] for t in both]
            wall = sum(rows[t]["wall_s"] for t in both) / sum(cc[t]["wall_s"] for t in both) if both else None
            exp = [rows[t]["expansions"] for t in rows if rows[t]["solved"]]
            solved = f"{sum(r['solved'] for r in rows.values())}/{sum(bool(c and c['solved']) for c in cc.values())}"
            lines.append(f"{m:<24}{k:>3} {solved:>16} {_fmt(_mean(ratio), '.4f'):>17} ({len(ratio)})"
                         f"     {_fmt(wall, '.2f'):>10}x {_fmt(_mean(exp), '.0f'):>16}")
    return "\n".join(lines)


HEADER = """\
swarmplan vs Continuous-CBS (optimal) and AA-SIPP-m (prioritised SIPP): peers' numbers from peer-results.csv.
Model differences, read before comparing:
  * peers: open discs r = 0.353553, touching allowed (centres exactly 1/sqrt(2) apart is legal).
    swarmplan: footprint {footprint} ({fdesc}); touching counts as a collision, and moving
    bodies are checked conservatively in {step:g} s pieces (time.step, --step), each grown by how far it moves in
    it. So exact-touch moves the peers use may be refused here.
  * n = instances (tasks) in the row; solved = all k agents planned within the {budget:g} s limit (in-process;
    timeouts count as unsolved).
  * flow/ccbs = mean of per-instance flowtime ratios where both CCBS and that solver solved (pairs in brackets);
    flowtime = sum of arrival times. The PRM is not grid-restricted, so it may legally beat CCBS.
  * wall s = mean wall time of solved instances. Ours: plan_scenario in this process with the roadmap cached
    (its one-off build time is listed below), excluding validation, after a gc.collect(). Theirs: whole process (startup, XML I/O).
    wall/aa = our total wall / AA-SIPP-m's total wall over instances both solved. Each instance is planned once,
    so a busy host shows in it: the host speed line below times one reference instance before and after the runs.
  * every variant plans with planner.order {order} (--order; shortest-first: robots by their static shortest
    travel time, shortest first; AA-SIPP-m starts from file order).
  * any: the lattice with straight moves (planner.moves any-angle), set beside aa-any, AA-SIPP-m's any-angle mode:
    its wall ratio is against aa-any, and the last columns give the mean and max per-instance flowtime ratio any / aa-any.
  * lat+i: the lattice with planner.improve_attempts = {improve} (orders tried for a lower sum of arrival times; past
    80 % of the time limit none is planned further and one cut there is dropped, so it depends on the machine's speed).
  * lattice: dilation {lat_dil} m (the default; its moves keep >= 0.14 m from blocked cells, so it drops none);
    PRM: dilation {prm_dil} m, which covers the gap between the poses checked along an any-angle edge. The PRM
    has as many nodes as the map has free cells and min_edges {prm_edges} (the default 6 leaves it so sparse that
    paths run 30-60 % longer).
  * every plan is checked with validate_plan (every {dt:g} s up to just past the last arrival, and between those
    instants by conservative advancement).
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bench-dir", type=Path, default=None, help="benchmark folder (default $SWARMPLAN_BENCH_DIR or ../shared/bench)")
    ap.add_argument("--maps", default="", help="comma-separated map names or parts of them (default: all)")
    ap.add_argument("--tasks", default="", help="comma-separated task numbers (default: all)")
    ap.add_argument("--max-agents", type=int, default=None, help="largest k to run")
    ap.add_argument("--variants", default=None, help="lattice, lattice-improve, any-angle, prm, cbs, comma-separated (default all; --quick: lattice)")
    ap.add_argument("--footprint", choices=sorted(FOOTPRINTS), default="circumscribed", help="agent polygon (default circumscribed)")
    ap.add_argument("--quick", action="store_true", help="task 1 only, k <= 10, lattice only (unless --variants/--tasks/--max-agents say otherwise)")
    ap.add_argument("--budget", type=float, default=30.0, help="time limit per instance, s (default 30)")
    ap.add_argument("--improve", type=int, default=IMPROVE, help=f"planner.improve_attempts of lattice-improve (default {IMPROVE})")
    ap.add_argument("--step", type=float, default=STEP, help=f"time.step of the scenarios, s (default {STEP:g})")
    ap.add_argument("--reach", type=float, default=None,
                    help="planner.roadmap.lattice.reach of the any-angle variant, cells (default: the scenario default)")
    ap.add_argument("--corners", choices=["on", "off"], default=None,
                    help="planner.roadmap.lattice.corners of the any-angle variant (default: the scenario default)")
    ap.add_argument("--order", choices=["file", "shortest-first"], default=ORDER,
                    help=f"planner.order of every variant (default {ORDER})")
    ap.add_argument("--reorder", type=int, default=1000, help="planner.reorder_attempts (the time limit bounds it; default 1000)")
    ap.add_argument("--dt", type=float, default=0.01, help="validation sampling step, s (default 0.01)")
    ap.add_argument("--csv", type=Path, default=None, help="write one row per instance to this CSV file")
    ap.add_argument("--profile", action="store_true", help="profile every run; print the slowest one's top functions")
    ap.add_argument("--plans", type=Path, default=None,
                    help="write every plan.json here, timing and scenario file aside (to compare two versions' plans)")
    ap.add_argument("-v", "--verbose", action="store_true", help="print every instance as it finishes")
    args = ap.parse_args(argv)

    root = args.bench_dir or bench_dir()
    if not (root / "peer-results.csv").is_file():
        print(f"error: no peer-results.csv in {root} (set SWARMPLAN_BENCH_DIR or --bench-dir)", file=sys.stderr)
        return 2
    peers = read_peers(root / "peer-results.csv")
    if args.variants is None:
        variants = ["lattice"] if args.quick else list(VARIANTS)
    else:
        variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    if any(v not in VARIANTS for v in variants):
        print(f"error: --variants takes {', '.join(VARIANTS)}", file=sys.stderr)
        return 2
    want_maps = [m.strip() for m in args.maps.split(",") if m.strip()]
    maps = sorted({m for m, *_ in peers})
    maps = [m for m in maps if not want_maps or any(w in m for w in want_maps)]
    want_tasks = {int(t) for t in args.tasks.split(",") if t.strip()} or ({1} if args.quick else None)
    max_k = args.max_agents if args.max_agents is not None else (10 if args.quick else None)
    ks = {m: sorted({k for mm, _, k, _ in peers if mm == m and (max_k is None or k <= max_k)}) for m in maps}
    tasks = {m: sorted({t for mm, t, _, _ in peers if mm == m and (want_tasks is None or t in want_tasks)}) for m in maps}
    fdesc = {"circumscribed": f"32-gon circumscribing r = {RADIUS}", "inscribed": "32-gon inscribed in r = 0.3535"}
    print(HEADER.format(footprint=args.footprint, fdesc=fdesc[args.footprint], step=args.step, budget=args.budget,
                        dt=args.dt, prm_dil=PRM_DILATION, lat_dil=LATTICE_DILATION, improve=args.improve,
                        prm_edges=PRM_MIN_EDGES, order=args.order))

    from run import load_compiled  # bench/run.py, beside this file

    print(f"compiled loops loaded in {load_compiled():.2f} s (once per process, before any timing)\n")
    CBS_LIMIT[0] = args.budget
    results, builds, slowest = [], [], None
    with tempfile.TemporaryDirectory(prefix="swarmplan-peers-") as tmp:
        tmp = Path(tmp)
        cache = RoadmapCache(tmp / "roadmaps")
        speed_before = speed_check(root, tmp, cache)
        for m in maps:
            map_path = (root / "maps" / f"{m}.map").resolve()
            blocked = read_movingai(map_path)
            height, width = blocked.shape
            free = int((~blocked).sum())
            for v in variants:
                built = False
                for task in tasks[m]:
                    agents = json.loads((root / "tasks" / f"{m}-{task}.json").read_text())
                    for k in ks[m]:
                        if k > len(agents) or (v == "cbs" and k > CBS_MAX_K):
                            continue
                        data = scenario_data(m, map_path, width, height, free, agents[:k], v, args.footprint, args.reorder,
                                             args.improve, args.order, args.step, args.reach,
                                             None if args.corners is None else args.corners == "on")
                        path = tmp / f"{m}-{task}-{k}-{v}.yaml"
                        path.write_text(yaml.safe_dump(data, sort_keys=False))
                        if not built:  # the roadmap is the same for every instance of a map: build it once, untimed
                            sc = load_scenario(path)
                            t0 = time.perf_counter()
                            world = static_world(sc)
                            spec = roadmap_specs(sc)[0]
                            rm, _, _ = get_roadmap(spec, world, sc.planner, cache)
                            builds.append((m, v, len(rm.nodes), len(rm.edges), time.perf_counter() - t0))
                            built = True
                        r = run_instance(path, cache, args.budget, args.dt, args.profile, args.plans)
                        r.update(map=m, task=task, k=k, variant=v)
                        prof = r.pop("prof")
                        if prof is not None and (slowest is None or r["wall_s"] > slowest[0]):
                            slowest = (r["wall_s"], f"{m} task {task} k {k} {v}", prof)
                        results.append(r)
                        if args.verbose:
                            cc = peers.get((m, task, k, "ccbs")) or {}
                            aa = peers.get((m, task, k, "aa-sipp-m")) or {}
                            print(f"  {m} task {task} k {k:>2} {v:<15}: solved {r['n_solved']}/{k}"
                                  f"{' (time limit)' if r['timeout'] else ''}, flowtime {_fmt(r['flowtime'])}"
                                  f" (ccbs {_fmt(cc.get('flowtime'))}, aa {_fmt(aa.get('flowtime'))}),"
                                  f" wall {r['wall_s']:.2f} s (aa {_fmt(aa.get('wall_s'))}), valid {r['valid']}",
                                  flush=True)

        speed_after = speed_check(root, tmp, cache)

    for m, v, n, e, s in builds:
        print(f"roadmap {m} {v}: {n} nodes, {e} edges, built in {s:.2f} s (once per map, not in the wall times)")
    if speed_before is not None:
        m, task, k = REFERENCE
        print(f"host speed: {m} task {task}, k = {k} (plain lattice) planned in {speed_before:.1f} ms before the runs and"
              f" {speed_after:.1f} ms after (median of 5; about {QUIET_MS:g} ms at a quiet moment of the machine these"
              " figures were tuned on). Our wall times, and wall/aa, move with it.")
    print()
    print(summarise(results, peers, variants, maps, ks))
    print()
    if "cbs" in variants:
        print(cbs_table(results, peers, maps, ks))
        print()
    checked = [r for r in results if r["valid"] is not None]
    bad = [r for r in checked if not r["valid"]]
    full = [r for r in checked if r["solved"]]
    print(f"validation: {len(checked) - len(bad)}/{len(checked)} plans valid; of the fully solved ones"
          f" {sum(r['valid'] for r in full)}/{len(full)} ({sum(r['timeout'] for r in results)} runs hit the"
          " time limit and have no plan)")
    if any(not r["solved"] for r in bad):
        print("  (a partial plan parks its unsolved robots at their starts, which robots planned before them"
              " did not avoid)")
    for r in bad:
        print(f"  INVALID {r['map']} task {r['task']} k {r['k']} {r['variant']}"
              f" ({r['n_solved']}/{r['k']} solved): {r['problem']}")
    if args.csv:
        cols = ["map", "task", "k", "variant", "solved", "n_solved", "flowtime", "makespan", "wall_s", "timeout", "valid", "problem"]
        with open(args.csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
            w.writeheader()
            w.writerows(results)
        print(f"wrote {args.csv}")
    if slowest is not None:
        buf = io.StringIO()
        pstats.Stats(slowest[2], stream=buf).sort_stats("cumulative").print_stats(25)
        print(f"\nprofile of the slowest run ({slowest[1]}, {slowest[0]:.2f} s with profiling):")
        print(buf.getvalue())
    return 1 if any(r["solved"] for r in bad) else 0


if __name__ == "__main__":
    sys.exit(main())
