"""Conflict-based search: joint plans against a brute-force joint search over (nodes, time), and planner.fleet."""

import heapq
import itertools

import numpy as np
import pytest

from swarmplan_cli.fleet import plan_scenario
from swarmplan_cli.fleet.attempts import Attempts
from swarmplan_cli.fleet.prioritized import _roadmaps
from swarmplan_cli.geometry import shape_vertices
from swarmplan_cli.roadmap import static_world
from swarmplan_cli.safety import INF, Body, EdgeSafety, ObstacleSet, node_intervals
from swarmplan_cli.scenario import Motion, PathMotion, Scenario, stationary

from helpers import validated_plan

DT = 0.25  # s: the brute force's grid; every lattice move takes 1 s, four steps


def lattice_instance(seed: int, n: int, fleet: str = "conflict-based") -> Scenario:
    """``n`` octagons of 0.4 m on a 5 x 3 lattice of 1 m cells with a few cells blocked, starts and goals drawn."""
    rng = np.random.default_rng(seed)
    while True:
        cells = [(x, y) for x in range(5) for y in range(3)]
        blocked = [cells[k] for k in rng.choice(len(cells), size=int(rng.integers(3, 6)), replace=False)]
        free = [c for c in cells if c not in blocked]
        pick = rng.choice(len(free), size=2 * n, replace=False)
        ends = [free[k] for k in pick]
        if _connected(free, ends):
            break
    return Scenario.model_validate({
        "version": 1, "name": f"cbs-{seed}", "floor": {"width": 5.0, "height": 3.0},
        "time": {"horizon": 30.0, "step": 0.05},
        "planner": {"roadmap": {"lattice": {"connect": 4, "cell": 1.0}}, "moves": "roadmap", "fleet": fleet,
                    "reorder_attempts": 10},  # the brute force takes the lattice's own 1 s moves
        "static_obstacles": [{"name": f"b{k}", "shape": {"rectangle": {"width": 1.0, "height": 1.0}},
                              "pose": [x + 0.5, y + 0.5, 0]} for k, (x, y) in enumerate(blocked)],
        "robots": [{"name": f"r{k}", "shape": {"regular": {"sides": 8, "radius": 0.4}},
                    "start": [ends[2 * k][0] + 0.5, ends[2 * k][1] + 0.5, 0],
                    "goal": [ends[2 * k + 1][0] + 0.5, ends[2 * k + 1][1] + 0.5, 0]} for k in range(n)],
    })


def corridor_instance(fleet: str = "conflict-based", third: bool = False, **planner) -> Scenario:
    """Two robots trading ends of a 6-cell corridor with one bay above its middle (no priority order solves it);
    with ``third``, a robot that starts in the bay and must leave it to come back."""
    robots = [{"name": "a", "start": [0.5, 0.5, 0], "goal": [5.5, 0.5, 0]},
              {"name": "b", "start": [5.5, 0.5, 0], "goal": [0.5, 0.5, 0]}]
    if third:
        robots.append({"name": "c", "start": [2.5, 1.5, 0], "goal": [2.5, 1.5, 0]})
    return Scenario.model_validate({
        "version": 1, "name": "corridor", "floor": {"width": 6.0, "height": 2.0},
        "time": {"horizon": 30.0, "step": 0.05},
        "planner": {"roadmap": {"lattice": {"connect": 4, "cell": 1.0}}, "moves": "roadmap", "fleet": fleet, **planner},
        "static_obstacles": [{"name": "left", "shape": {"rectangle": {"width": 2.0, "height": 1.0}}, "pose": [1.0, 1.5, 0]},
                             {"name": "right", "shape": {"rectangle": {"width": 3.0, "height": 1.0}},
                              "pose": [4.5, 1.5, 0]}],
        "robots": [dict(r, shape={"regular": {"sides": 8, "radius": 0.4}}) for r in robots],
    })


def _connected(free, ends) -> bool:
    """Whether all of ``ends`` lie in one 4-connected component of ``free`` cells."""
    seen, todo = {ends[0]}, [ends[0]]
    while todo:
        x, y = todo.pop()
        for c in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
            if c in free and c not in seen:
                seen.add(c)
                todo.append(c)
    return all(e in seen for e in ends)


class _Relations:
    """Whether two robots' actions collide, by the safety layer's sweep, both ways (as the conflicts are found).

    An action is ``("stay", node, steps)`` (``steps`` None: for ever) or ``("move", u, v)``, on the lattice's
    nodes; every robot has the same footprint, so the answer depends on the actions and their offset only.
    """

    T0 = 100.0

    def __init__(self, sc, nodes, edges):
        self.sc, self.nodes = sc, nodes
        self.verts = shape_vertices(sc.robots[0].shape)
        self.edge = {(int(a), int(b)): k for k, (a, b) in enumerate(edges)}
        self.edges = edges
        self.cache = {}

    def _body(self, act) -> ObstacleSet:
        obs = ObstacleSet(400.0, self.sc.time.step)
        t0 = self.T0
        if act[0] == "stay":
            t1 = INF if act[2] is None else t0 + act[2] * DT
            obs.add(Body("b", self.verts, stationary(self.nodes[act[1]]), t0, t1))
        else:
            rows = np.stack([self.nodes[act[1]], self.nodes[act[2]]])
            obs.add(Body("b", self.verts, Motion(PathMotion(np.array([t0, t0 + 1.0]), rows)), t0, t0 + 1.0))
        return obs

    def _hits(self, act, obs, t: float) -> bool:
        """Whether ``act`` starting at ``t`` meets the body in ``obs``."""
        if act[0] == "stay":
            end = INF if act[2] is None else t + act[2] * DT
            safe = node_intervals(obs, self.verts, self.nodes[act[1]][None, :], 0.0).of(0)
            return not any(a <= t + 1e-9 and end <= b + 1e-9 for a, b in safe)
        u, v = act[1], act[2]
        k = self.edge.get((u, v), self.edge.get((v, u)))
        fwd = (u, v) in self.edge
        es = EdgeSafety(obs, self.verts, self.nodes, self.edges[k:k + 1], np.array([1.0]), 0.0, self.sc.time.step)
        lo, hi = es.unsafe(0, fwd)
        return bool(np.any((lo <= t + 1e-9) & (t < hi - 1e-9)))

    def collide(self, a, ka: int, b, kb: int) -> bool:
        key = (a, b, ka - kb)
        if key not in self.cache:
            t = self.T0 + (ka - kb) * DT
            back = self.T0 - (ka - kb) * DT
            self.cache[key] = self._hits(a, self._body(b), t) and self._hits(b, self._body(a), back)
        return self.cache[key]


def brute_force(sc):
    """Least sum of arrival times over joint plans on the lattice whose waits and departures lie on the DT grid.

    A* over ``(step, each robot's state)``: ``("at", node)``, ``("move", u, v, start step)`` or
    ``("done", goal, step)`` (parked for good, its arrival fixed). Each action is checked against every
    other robot's action it overlaps when the later of the two starts.
    """
    world = static_world(sc)
    maps = _roadmaps(sc, world, None, lambda _m: None)
    fleet = Attempts(sc, world, maps.of, lambda _m: None, None)
    layer = fleet.graph_of(sc.robots[0]).layers[0]
    nodes, edges = layer.nodes, layer.edges
    index = {(round(x, 6), round(y, 6)): k for k, (x, y, _) in enumerate(nodes.tolist())}
    start = [index[(r.start[0], r.start[1])] for r in sc.robots]
    goal = [index[(r.goal[0], r.goal[1])] for r in sc.robots]
    nbr = {k: [] for k in range(len(nodes))}
    for a, b in edges.tolist():
        nbr[a].append(b)
        nbr[b].append(a)
    dist = [_hops(nbr, g) for g in goal]
    rel = _Relations(sc, nodes, edges)
    limit = int(sc.time.horizon / DT)
    first = tuple(("at", s) for s in start)
    heap = [(0.0, 0.0, 0, first)]
    seen = set()
    while heap:
        _, g, k, state = heapq.heappop(heap)
        if all(s[0] == "done" for s in state):
            return g
        if (k, state) in seen or k >= limit:
            continue
        seen.add((k, state))
        for nxt, acts in _successors(state, k, nbr, goal):
            if _clash(rel, state, acts, k):
                continue
            cost = g + DT * sum(s[0] != "done" for s in nxt)
            h = sum(_to_go(s, k + 1, d) for s, d in zip(nxt, dist))
            heapq.heappush(heap, (cost + h, cost, k + 1, nxt))
    return None


def _to_go(s, k, dist) -> float:
    """A lower bound on a robot's time to its goal from state ``s`` at step ``k``."""
    if s[0] == "at":
        return dist[s[1]]
    if s[0] == "move":
        return (s[3] + 4 - k) * DT + dist[s[2]]
    return 0.0


def _hops(nbr, g):
    """Travel time (1 s a move) from every node to ``g``."""
    d, todo = {g: 0.0}, [g]
    while todo:
        u = todo.pop(0)
        for v in nbr[u]:
            if v not in d:
                d[v] = d[u] + 1.0
                todo.append(v)
    return d


def _successors(state, k, nbr, goal):
    """Every joint next state one step on, with the action each robot starts (None: it goes on)."""
    options = []
    for i, s in enumerate(state):
        if s[0] == "done":
            options.append([(s, None)])
        elif s[0] == "move":
            options.append([(("at", s[2]) if k + 1 == s[3] + 4 else s, None)])
        else:
            u = s[1]
            here = [(("at", u), ("stay", u, 1))] + [(("move", u, v, k), ("move", u, v)) for v in nbr[u]]
            if u == goal[i]:
                here.append((("done", u, k), ("stay", u, None)))
            options.append(here)
    for combo in itertools.product(*options):
        yield tuple(c[0] for c in combo), [c[1] for c in combo]


def _clash(rel, state, acts, k) -> bool:
    """Whether an action started at step ``k`` meets another robot's: one going on then, or one started then."""
    n = len(state)
    for i in range(n):
        if acts[i] is None:
            continue
        for j in range(n):
            if j == i:
                continue
            if acts[j] is not None:
                if j < i and rel.collide(acts[i], k, acts[j], k):
                    return True
            elif state[j][0] == "move" and rel.collide(acts[i], k, ("move", state[j][1], state[j][2]), state[j][3]):
                return True
            elif state[j][0] == "done" and rel.collide(acts[i], k, ("stay", state[j][1], None), state[j][2]):
                return True
    return False


def _sum(fleet) -> float:
    return sum(r.arrival for r in fleet.robots)


@pytest.mark.parametrize("seed,n", [(1, 2), (3, 3), (4, 2), (10, 2)])  # 3 and 10: lower than priority planning
def test_cbs_matches_brute_force(seed, n, tmp_path):
    _matches(lattice_instance(seed, n), n, tmp_path)


def test_cbs_matches_brute_force_where_no_order_works(tmp_path):
    sc = corridor_instance()
    prioritized, _, report = validated_plan(corridor_instance("prioritized"), tmp_path)
    assert not prioritized.solved  # every order tried leaves one robot unplanned
    stuck = {r.name for r in prioritized.robots if not r.solved}
    assert all({v.robot, v.other} & stuck for v in report.violations)  # contacts only with the one left at its start
    _matches(sc, 2, tmp_path)


def _matches(sc, n, tmp_path):
    best = brute_force(sc)
    fleet, doc, report = validated_plan(sc, tmp_path)
    assert report.ok, report.violations
    if best is None:
        assert not fleet.solved
        return
    assert fleet.solved
    got = _sum(fleet)
    assert got <= best + 1e-6  # no joint plan on the grid does better
    assert best - got <= DT * n  # and it is that optimum up to the grid (each robot's waits end on it)
    assert doc["groups"][0]["solved"] and all(r["planned"] == "group" for r in doc["robots"])


def test_auto_plans_the_blocked_robot_with_its_blocker(tmp_path):
    fleet, doc, report = validated_plan(corridor_instance("auto"), tmp_path)
    assert fleet.solved and report.ok
    assert [sorted(g["robots"]) for g in doc["groups"]] == [["a", "b"]] and doc["groups"][0]["solved"]
    assert {r["name"]: r["planned"] for r in doc["robots"]} == {"a": "group", "b": "group"}
    assert doc["settings"]["fleet"] == "auto"


def test_auto_leaves_plans_alone_where_priority_planning_succeeds(tmp_path):
    sc = lattice_instance(1, 2, "auto")
    fleet, doc, report = validated_plan(sc, tmp_path)
    _, plain, plain_report = validated_plan(lattice_instance(1, 2, "prioritized"), tmp_path)
    assert fleet.solved and report.ok and plain_report.ok and not fleet.groups
    assert "groups" not in doc and doc["robots"] == plain["robots"]


def test_time_limit_keeps_the_priority_plan_and_says_so(tmp_path):
    sc = corridor_instance(third=True, time_limit=0.5)
    fleet, doc, report = validated_plan(sc, tmp_path)
    assert doc["groups"][0]["solved"] is False
    unplanned = [r for r in fleet.robots if not r.solved]
    assert unplanned and all("ran out of planner.time_limit (0.5 s)" in r.reason for r in unplanned)
    # the priority plan is kept: its only contacts are with a robot left standing at its start
    assert all({v.robot, v.other} & {r.name for r in unplanned} for v in report.violations)


def test_run_time_limit_overrides_the_scenarios(tmp_path):
    import json

    from typer.testing import CliRunner

    from helpers import write
    from swarmplan_cli.check import validate_plan
    from swarmplan_cli.cli import app
    from swarmplan_cli.scenario import load_scenario

    # the file gives 600 s; --time-limit 0.5 is what the search runs out of, and what plan.json records
    path = write(tmp_path, corridor_instance(third=True, time_limit=600.0).model_dump(mode="json", exclude_none=True))
    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["run", str(path), "--out", str(out), "--no-pictures", "--time-limit", "0.5"])
    assert res.exit_code == 1, res.output
    doc = json.loads((out / "plan.json").read_text())
    assert doc["settings"]["time_limit"] == 0.5 and doc["groups"][0]["solved"] is False
    unplanned = {r["name"] for r in doc["robots"] if not r["solved"]}
    assert unplanned and all("ran out of planner.time_limit (0.5 s)" in r["reason"] for r in doc["robots"]
                             if not r["solved"])
    report = validate_plan(load_scenario(path), doc)
    assert all({v.robot, v.other} & unplanned for v in report.violations)
    for bad in ("0", "-2", "nan", "inf"):
        res = CliRunner().invoke(app, ["run", str(path), "--out", str(tmp_path / "bad"), "--time-limit", bad])
        assert res.exit_code == 2 and (f"error: --time-limit {bad}: must be a number of seconds above 0 (it"
                                       " overrides planner.time_limit)") in res.output, res.output
        assert not (tmp_path / "bad").exists()  # refused before anything is planned or written


def test_legs_footprints_and_release_inside_a_group(tmp_path):
    sc = corridor_instance()
    data = sc.model_dump(mode="json", exclude_none=True)
    a, b = data["robots"]
    a.pop("goal")
    a["legs"] = [{"goal": [2.5, 1.5, 0], "dwell": 1.0, "shape": {"rectangle": {"width": 0.6, "height": 0.6}}},
                 {"goal": [5.5, 0.5, 0], "dwell": 0.5, "shape": {"regular": {"sides": 8, "radius": 0.4}}}]
    b["release"] = 1.5
    sc = Scenario.model_validate(data)
    fleet, doc, report = validated_plan(sc, tmp_path)
    assert fleet.solved and report.ok, report.violations
    assert doc["groups"][0]["solved"]
    a_doc = next(r for r in doc["robots"] if r["name"] == "a")
    assert len(a_doc["stops"]) == 2 and len(a_doc["footprints"]) == 3
    assert next(r for r in doc["robots"] if r["name"] == "b")["trajectory"][1][0] >= 1.5 - 1e-9


def test_differential_robots_inside_a_group(tmp_path):
    # regression: a group's constraints swept a differential robot's move as a translation (and crashed on its
    # directed edge times); found by bench/kinematics.py on trade-places
    data = corridor_instance(time_limit=600.0).model_dump(mode="json", exclude_none=True)  # never the limit
    data["time"]["horizon"] = 60.0
    for r in data["robots"]:
        r.update(rotation=True, kinematics="differential", turn_rate=180.0)
    fleet, doc, report = validated_plan(Scenario.model_validate(data), tmp_path)
    assert fleet.solved and report.ok, report.violations
    assert doc["groups"][0]["solved"] and {r["planned"] for r in doc["robots"]} == {"group"}


def test_run_prints_the_groups_and_validate_passes(tmp_path):
    import json

    from typer.testing import CliRunner

    from helpers import write
    from swarmplan_cli.cli import app

    path = write(tmp_path, corridor_instance("auto").model_dump(mode="json", exclude_none=True))
    runner = CliRunner()
    res = runner.invoke(app, ["run", str(path), "--out", str(tmp_path / "out"), "--no-pictures"],
                        catch_exceptions=False)
    assert res.exit_code == 0
    assert "planned jointly (conflict-based): " in res.output and "solved, " in res.output
    plan = json.loads((tmp_path / "out" / "plan.json").read_text())
    assert plan["groups"][0]["solved"] and plan["settings"]["fleet"] == "auto"
    checked = runner.invoke(app, ["validate", str(path), str(tmp_path / "out" / "plan.json")], catch_exceptions=False)
    assert checked.exit_code == 0
