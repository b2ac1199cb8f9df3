import warnings

import numpy as np
import pytest
import shapely
from shapely import affinity

from helpers import scenario
from swarmplan_cli.geometry import angle_delta
from swarmplan_cli.geometry import shape_vertices
from swarmplan_cli.roadmap import RoadmapCache, attach
from swarmplan_cli.roadmap import get_roadmap, roadmap_specs, static_world


def plain_valid(sc, verts, pose) -> bool:
    """Reference check with plain shapely: inside the floor, clear of the dilated obstacles."""
    body = affinity.translate(affinity.rotate(shapely.Polygon(verts), pose[2], origin=(0, 0)), pose[0], pose[1])
    floor = shapely.box(0, 0, sc.floor.width, sc.floor.height)
    if not floor.buffer(1e-9).contains(body):
        return False
    for o in sc.static_obstacles:
        ob = affinity.translate(affinity.rotate(shapely.Polygon(shape_vertices(o.shape)), o.pose[2], origin=(0, 0)), o.pose[0], o.pose[1])
        if body.intersects(ob.buffer(sc.planner.dilation - 1e-6)):
            return False
    return True


def build(sc):
    spec = roadmap_specs(sc)[0]
    rm, _, _ = get_roadmap(spec, static_world(sc), sc.planner, None)
    return spec, rm


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("robot", [
    {"shape": {"regular": {"sides": 8, "radius": 0.3}}, "rotation": False},
    {"shape": {"rectangle": {"width": 0.9, "height": 0.3}}, "rotation": True},
])
def test_roadmap_invariants(seed, robot):
    sc = scenario(
        planner={"samples": 200, "min_edges": 5, "dilation": 0.05, "seed": seed},
        robots=[{"name": "r", "start": [1, 1, 0], "goal": [9, 9, 0], **robot}],
    )
    spec, rm = build(sc)
    assert len(rm.nodes) == 200
    assert all(plain_valid(sc, spec.verts, p) for p in rm.nodes)
    deg = np.bincount(rm.edges.ravel(), minlength=len(rm.nodes))
    assert np.mean(deg >= 5) > 0.97  # min_edges met where candidates allow
    assert np.all(rm.edges[:, 0] < rm.edges[:, 1])
    # every edge valid when checked 4x finer with plain shapely (a sample of them, to stay quick)
    rng = np.random.default_rng(seed)
    for e in rng.choice(len(rm.edges), 40, replace=False):
        a, b = rm.nodes[rm.edges[e]]
        d = np.array([b[0] - a[0], b[1] - a[1], angle_delta(a[2], b[2])])
        n = int(max(np.hypot(d[0], d[1]) / 0.0125, abs(d[2]) / 1.25)) + 2
        for f in np.linspace(0, 1, n):
            # the dilation covers the gap between the planner's checked poses
            assert plain_valid(sc.model_copy(update={"planner": sc.planner.model_copy(update={"dilation": 0.0})}), spec.verts, a + f * d)


def test_same_seed_same_roadmap_and_other_seed_differs():
    sc = scenario()
    _, a = build(sc)
    _, b = build(sc)
    assert np.array_equal(a.nodes, b.nodes) and np.array_equal(a.edges, b.edges)
    _, c = build(scenario(planner={"samples": 300, "min_edges": 6, "seed": 7}))
    assert not np.array_equal(a.nodes, c.nodes)


def test_max_edge_respected():
    _, rm = build(scenario(planner={"samples": 300, "min_edges": 6, "max_edge": 0.8}))
    a, b = rm.nodes[rm.edges[:, 0]], rm.nodes[rm.edges[:, 1]]
    assert np.hypot(*(a[:, :2] - b[:, :2]).T).max() <= 0.8 + 1e-12


def test_no_rotation_keeps_start_heading():
    sc = scenario(robots=[{"name": "r", "shape": {"rectangle": {"width": 0.6, "height": 0.3}}, "start": [1, 1, 30], "goal": [9, 9, 30]}])
    _, rm = build(sc)
    assert np.all(rm.nodes[:, 2] == 30.0)


def test_attach_does_not_touch_the_roadmap():
    sc = scenario()
    spec, rm = build(sc)
    before = rm.nodes.copy(), rm.edges.copy()
    qg = attach(rm, static_world(sc), spec.verts, sc.planner, np.array([[1.0, 1.0, 0], [9.0, 9.0, 0]]))
    assert np.array_equal(rm.nodes, before[0]) and np.array_equal(rm.edges, before[1])
    s, g = qg.query_nodes
    assert qg.indptr[s + 1] - qg.indptr[s] >= 6 and qg.indptr[g + 1] - qg.indptr[g] >= 6


def test_gaussian_share_puts_nodes_near_obstacles():
    sc = scenario(planner={"samples": 400, "min_edges": 6, "seed": 1})
    _, rm = build(sc)
    world = static_world(sc)
    spec = roadmap_specs(sc)[0]
    rng = np.random.default_rng(0)
    uniform = np.column_stack([rng.uniform(0, 10, 4000), rng.uniform(0, 10, 4000), np.zeros(4000)])
    uniform = uniform[world.poses_valid(spec.verts, uniform)]
    near = lambda p: np.mean(world.clearance(p[:, :2]) < 0.5)  # noqa: E731
    assert near(rm.nodes) > 1.3 * near(uniform)


class TestCache:
    def test_hit_and_miss(self, tmp_path):
        sc = scenario()
        cache = RoadmapCache(tmp_path)
        spec = roadmap_specs(sc)[0]
        world = static_world(sc)
        rm1, cached1, _ = get_roadmap(spec, world, sc.planner, cache)
        rm2, cached2, _ = get_roadmap(spec, world, sc.planner, cache)
        assert (cached1, cached2) == (False, True)
        assert np.array_equal(rm1.nodes, rm2.nodes) and np.array_equal(rm1.edges, rm2.edges)
        assert list(tmp_path.glob("*.npz")) == [cache.path(spec.key)]
        assert not list(tmp_path.glob("*.tmp"))

    def test_a_saved_roadmap_is_not_handed_out_again(self, tmp_path):
        sc = scenario()
        spec = roadmap_specs(sc)[0]
        cache = RoadmapCache(tmp_path)
        built, cached, _ = get_roadmap(spec, static_world(sc), sc.planner, cache)
        assert not cached and built.nodes.flags.writeable
        x = float(built.nodes[0, 0])
        built.nodes[0, 0] += 100.0  # what its builder does with it afterwards is not the cache's
        loaded = cache.load(spec.key)
        assert loaded is not built and float(loaded.nodes[0, 0]) == x

    def test_an_unchanged_file_is_not_read_again(self, tmp_path):
        sc = scenario()
        spec = roadmap_specs(sc)[0]
        world = static_world(sc)
        get_roadmap(spec, world, sc.planner, RoadmapCache(tmp_path))  # built and saved by another cache
        cache = RoadmapCache(tmp_path)
        first = cache.load(spec.key)
        assert cache.load(spec.key) is first and not first.nodes.flags.writeable  # held, handed out read-only
        robot = sc.robots[0]
        qg = attach(first, world, shape_vertices(robot.shape), sc.planner, np.array([robot.start, robot.goal], float))
        assert not qg.shared  # a PRM query graph is each robot's own, even on a read-only roadmap
        path = cache.path(spec.key)
        data = path.read_bytes()
        path.unlink()
        path.write_bytes(data)  # the same content in a new file: read (and checked) again
        again = cache.load(spec.key)
        assert again is not first and np.array_equal(again.nodes, first.nodes)
        path.write_bytes(b"not a roadmap")
        with pytest.warns(RuntimeWarning):
            assert cache.load(spec.key) is None

    @pytest.mark.parametrize("change", [
        {"planner": {"samples": 301}},
        {"planner": {"seed": 2}},
        {"planner": {"dilation": 0.06}},
        {"planner": {"min_edges": 7}},
        {"floor": {"width": 11.0, "height": 10.0}},
        {"static_obstacles": []},
        {"robots": [{"name": "r1", "shape": {"regular": {"sides": 8, "radius": 0.31}}, "start": [1, 1, 0], "goal": [9, 9, 0]}]},
        {"robots": [{"name": "r1", "shape": {"regular": {"sides": 8, "radius": 0.3}}, "start": [1, 1, 0], "goal": [9, 9, 0], "rotation": True}]},
    ])
    def test_key_changes_with_every_input(self, change):
        base = scenario()
        data = {}
        for k, v in change.items():
            if k == "planner":
                data[k] = {**base.planner.model_dump(), **v}
            else:
                data[k] = v
        assert roadmap_specs(scenario(**data))[0].key != roadmap_specs(base)[0].key

    def test_key_ignores_what_the_roadmap_does_not_depend_on(self):
        base = scenario()
        other = scenario(
            time={"horizon": 20.0, "step": 0.1},
            robots=[{"name": "zz", "shape": {"regular": {"sides": 8, "radius": 0.3}}, "start": [2, 1, 0], "goal": [8, 9, 0], "speed": 2.0}],
        )
        assert roadmap_specs(other)[0].key == roadmap_specs(base)[0].key

    @pytest.mark.parametrize("damage", ["truncate", "garbage", "checksum", "rename", "version"])
    def test_rebuild_on_corrupt_file(self, tmp_path, damage):
        sc = scenario()
        cache = RoadmapCache(tmp_path)
        spec = roadmap_specs(sc)[0]
        world = static_world(sc)
        rm, _, _ = get_roadmap(spec, world, sc.planner, cache)
        path = cache.path(spec.key)
        if damage == "truncate":
            path.write_bytes(path.read_bytes()[:200])
        elif damage == "garbage":
            path.write_bytes(b"not a roadmap")
        elif damage == "checksum":
            with np.load(path) as d:
                nodes, edges, meta = d["nodes"].copy(), d["edges"], d["meta"]
            nodes[0, 0] += 0.5
            np.savez(path, nodes=nodes, edges=edges, meta=meta)
        elif damage == "version":
            import json

            with np.load(path) as d:
                nodes, edges, meta = d["nodes"], d["edges"], json.loads(str(d["meta"]))
            meta["format"] = "swarmplan-roadmap/0"
            np.savez(path, nodes=nodes, edges=edges, meta=np.array(json.dumps(meta)))
        elif damage == "rename":
            other = scenario(planner={**sc.planner.model_dump(), "seed": 9})
            ospec = roadmap_specs(other)[0]
            get_roadmap(ospec, world, other.planner, cache)
            cache.path(ospec.key).replace(path)
        with pytest.warns(RuntimeWarning, match="rebuilding"):
            again, cached, _ = get_roadmap(spec, world, sc.planner, cache)
        assert not cached
        assert np.array_equal(again.nodes, rm.nodes)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            _, cached, _ = get_roadmap(spec, world, sc.planner, cache)
        assert cached


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_bridge_test_finds_a_door(seed, monkeypatch):
    """A door 0.2 m wider than the robot in a wall across the floor: the bridge test puts nodes in it."""
    import swarmplan_cli.roadmap.prm as roadmap
    from swarmplan_cli.search import lower_bounds
    from swarmplan_cli.roadmap import edge_times

    walls = [
        {"name": "south", "shape": {"rectangle": {"width": 0.4, "height": 4.6}}, "pose": [5.0, 2.3, 0]},
        {"name": "north", "shape": {"rectangle": {"width": 0.4, "height": 4.6}}, "pose": [5.0, 7.7, 0]},
    ]  # the door: y in [4.6, 5.4], 0.8 m; the robot is 0.6 m across, plus 2 x 0.05 m dilation
    sc = scenario(static_obstacles=walls, planner={"samples": 300, "min_edges": 6, "dilation": 0.05, "seed": seed})
    spec, rm = build(sc)
    in_door = (np.abs(rm.nodes[:, 0] - 5.0) < 0.2)
    assert in_door.any()
    world = static_world(sc)
    qg = attach(rm, world, spec.verts, sc.planner, np.array([[1.0, 1.0, 0.0], [9.0, 9.0, 0.0]]))
    s, g = map(int, qg.query_nodes)
    times = edge_times(qg.nodes, qg.edges, 1.0, 90.0)
    assert np.isfinite(lower_bounds(qg.indptr, qg.indices, times[qg.edge_of], g)[s])  # through the door
    # without it, uniform and Gaussian samples rarely land in the 0.1 m band the robot's centre has
    monkeypatch.setattr(roadmap, "BRIDGE_SHARE", 0.0)
    _, plain = build(sc)
    assert in_door.sum() > (np.abs(plain.nodes[:, 0] - 5.0) < 0.2).sum()


def test_query_graph_csr_matches_a_plain_build():
    """Duplicates both ways dropped, pairs sorted, each CSR row by neighbour with its edge: as unique + lexsort give."""
    from swarmplan_cli.roadmap import query_graph

    rng = np.random.default_rng(5)
    for trial in range(60):
        n = int(rng.integers(1, 60))
        e = rng.integers(0, n, (int(rng.integers(0, 4 * n)), 2))
        if trial % 3 == 0 and len(e) > 2:
            e[: len(e) // 2] = e[len(e) // 2: 2 * (len(e) // 2)][:, ::-1]  # the same edges the other way
        g = query_graph(np.zeros((n, 3)), e, np.arange(1))
        want = np.unique(np.sort(e, axis=1), axis=0) if len(e) else np.zeros((0, 2), dtype=int)
        assert g.edges.tolist() == want.tolist()
        src = np.concatenate([want[:, 0], want[:, 1]])
        dst = np.concatenate([want[:, 1], want[:, 0]])
        order = np.lexsort((dst, src))
        assert g.indptr.tolist() == np.searchsorted(src[order], np.arange(n + 1)).tolist()
        assert g.indices.tolist() == dst[order].tolist()
        assert np.array_equal(np.sort(g.edges[g.edge_of], axis=1), np.sort(np.column_stack([src, dst])[order], axis=1))


def _dense_valid(world0, verts, a, b, n=1500) -> bool:
    """The motion checked at n poses against the undilated world (a far finer check than the planner's)."""
    from swarmplan_cli.geometry import interpolate_motions

    return bool(world0.poses_valid(verts, interpolate_motions(a[None], b[None], np.array([n]))).all())


def test_a_long_footprint_turning_keeps_clear_between_checked_headings():
    """A 4 m bar turning in place past a post's corner, and a needle turning next to a wall: the turn is refused
    (or the motions kept are clear at every instant), with the default dilation and steps."""
    from swarmplan_cli.geometry import StaticWorld

    bar = np.array([[-2.0, -0.01], [2.0, -0.01], [2.0, 0.01], [-2.0, 0.01]])
    post = affinity.rotate(shapely.box(-0.15, -0.15, 0.15, 0.15), 2.5, origin=(0, 0))
    post = affinity.translate(post, 5.453959, 5.586718)  # its corner between two 5-degree headings of the bar
    world, world0 = StaticWorld(8.0, 8.0, [post], 0.05), StaticWorld(8.0, 8.0, [post], 0.0)
    a, b = np.array([4.0, 4.0, 0.0]), np.array([4.0, 4.0, 90.0])
    assert not _dense_valid(world0, bar, a, b)
    assert not world.motions_valid(bar, a[None], b[None], 0.05, 5.0)[0]
    needle = np.array([[-1.5, 0.0], [0.0, -0.05], [1.5, 0.0], [0.0, 0.05]])
    a, b = np.array([6.501328, 3.0, -42.5]), np.array([6.501328, 3.0, 42.5])  # its tip bows out past x = 8
    free = StaticWorld(8.0, 6.0, [], 0.05)
    assert not _dense_valid(free, needle, a, b)
    assert not free.motions_valid(needle, a[None], b[None], 0.05, 5.0)[0]


def test_motions_kept_are_clear_at_every_instant():
    """Random long and odd footprints moving and turning among random posts: every motion the planner's check
    keeps is clear of the undilated obstacles and inside the floor at 1500 poses along it."""
    from swarmplan_cli.geometry import StaticWorld

    rng = np.random.default_rng(12)
    kept = 0
    for trial in range(30):
        posts = [affinity.rotate(shapely.box(x - w, y - w, x + w, y + w), float(rng.uniform(0, 90)))
                 for x, y, w in zip(rng.uniform(1, 9, 6), rng.uniform(1, 9, 6), rng.uniform(0.05, 0.4, 6))]
        dilation = float(rng.choice([0.01, 0.05, 0.1]))
        world, world0 = StaticWorld(10.0, 10.0, posts, dilation), StaticWorld(10.0, 10.0, posts, 0.0)
        length = float(rng.uniform(0.5, 3.0))
        verts = np.array([[-length / 2, -0.03], [length / 2, -0.05], [length / 3, 0.08], [-length / 2, 0.03]])
        a = np.column_stack([rng.uniform(0, 10, (40, 2)), rng.uniform(-180, 180, 40)])
        b = a + np.column_stack([rng.uniform(-1, 1, (40, 2)) * (rng.random((40, 1)) < 0.6), rng.uniform(-120, 120, 40)])
        ok = world.motions_valid(verts, a, b, 0.05, 5.0)
        for k in np.flatnonzero(ok):
            assert _dense_valid(world0, verts, a[k], b[k]), (trial, k)
        kept += int(ok.sum())
    assert kept > 100  # the check is not vacuous


def test_scenarios_with_the_same_static_content_share_one_world():
    from helpers import BASE

    a, b = scenario(), scenario(robots=[{**BASE["robots"][0], "goal": [9.0, 8.0, 0]}])
    assert static_world(a) is static_world(b)
    grown = scenario(planner={**BASE["planner"], "dilation": 0.1})
    moved = scenario(static_obstacles=[{**BASE["static_obstacles"][0], "pose": [5.0, 4.0, 0]}])
    assert static_world(grown) is not static_world(a) and static_world(grown).dilation == 0.1
    assert static_world(moved) is not static_world(a) and len(static_world(moved).dilated) == 1


def test_a_rotating_footprint_whose_origin_is_off_the_floor_builds_its_roadmap():
    """Issue #21 (found by the fuzzer, tests/fuzz/, seed 5): a rotating robot whose polygon lies well off its
    origin has valid nodes with the origin outside the floor (x < 0); the periodic nearest-neighbour tree
    refused them (``ValueError: Negative input data are outside of the periodic box`` from cKDTree, a
    traceback from ``swarmplan run``)."""
    sc = scenario(
        floor={"width": 3.0, "height": 3.0},
        planner={"samples": 30, "min_edges": 3, "seed": 1},
        static_obstacles=[{"name": "post", "shape": {"circle": {"radius": 0.3}}, "pose": [1.5, 1.5, 0]}],
        robots=[{"name": "r", "shape": {"polygon": [[1.0, -0.1], [1.4, -0.1], [1.4, 0.1], [1.0, 0.1]]},
                 "start": [1, 0.5, 0], "goal": [1.5, 2.5, 0], "rotation": True}],
    )
    spec, rm = build(sc)
    assert (rm.nodes[:, 0] < 0).any()  # the case that crashed
    assert all(plain_valid(sc, spec.verts, p) for p in rm.nodes)
    deg = np.bincount(rm.edges.ravel(), minlength=len(rm.nodes))
    assert np.mean(deg >= 3) > 0.9


def test_the_rotation_tree_finds_the_nearest_nodes_off_the_floor_and_at_a_whole_turn():
    """The neighbour tree of a rotating footprint against brute force (x, y, and the heading's arc at the
    circumradius, the short way round), with origins at x, y < 0 and headings that round to a whole turn."""
    from swarmplan_cli.roadmap.prm import _metric_coords, _tree

    rng = np.random.default_rng(3)
    radius = 0.7
    poses = np.column_stack([rng.uniform(-1.5, 4, 200), rng.uniform(-1.5, 4, 200), rng.uniform(-180, 180, 200)])
    poses[:3, 2] = [-1e-15, 360.0 - 1e-13, -360.0]
    tree = _tree(poses, radius, True)
    queries = np.column_stack([rng.uniform(-1, 4, 30), rng.uniform(-1, 4, 30), rng.uniform(-180, 180, 30)])
    dist, idx = tree.query(_metric_coords(queries, radius, True), k=5)
    for q, d, i in zip(queries, dist, idx):
        turn = np.radians(np.abs(angle_delta(q[2], poses[:, 2]))) * radius
        brute = np.sqrt((poses[:, 0] - q[0]) ** 2 + (poses[:, 1] - q[1]) ** 2 + turn ** 2)
        assert np.allclose(d, np.sort(brute)[:5])
