"""The exact shortest path of a translating robot (check.shortest): by hand, against brute force, and as a bound."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import shapely
import yaml
from shapely.geometry.polygon import orient

from swarmplan_cli.check import configuration_obstacles, exact_shortest_path, free_space, visibility_path
from swarmplan_cli.geometry import place, polygons, shape_vertices
from swarmplan_cli.scenario import parse_scenario

from helpers import scenario

ROOT = Path(__file__).resolve().parents[1]
SQUARE = np.array([[-0.2, -0.2], [0.2, -0.2], [0.2, 0.2], [-0.2, 0.2]])
ELL = np.array([[-0.3, -0.2], [0.3, -0.2], [0.3, 0.0], [0.0, 0.0], [0.0, 0.3], [-0.3, 0.3]])  # not convex


def regular(n, r, phase=0.0):
    a = np.radians(phase) + 2 * np.pi * np.arange(n) / n
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)


def test_an_empty_floor_is_a_straight_line():
    free = free_space(10.0, 10.0, [], SQUARE)
    length, pts = visibility_path(free, (1.0, 2.0), (8.0, 7.0))
    assert length == pytest.approx(math.hypot(7.0, 5.0), abs=1e-12)
    assert np.allclose(pts, [[1.0, 2.0], [8.0, 7.0]])


def test_the_floor_shrinks_by_the_footprint_at_its_heading():
    # a 1 x 0.4 bar along x: its origin keeps 0.5 m from the side walls, 0.2 m from the others
    bar = np.array([[-0.5, -0.2], [0.5, -0.2], [0.5, 0.2], [-0.5, 0.2]])
    assert free_space(4.0, 3.0, [], bar).equals(shapely.box(0.5, 0.2, 3.5, 2.8))
    sc = scenario(floor={"width": 4.0, "height": 3.0}, static_obstacles=[], robots=[
        {"name": "r", "shape": {"rectangle": {"width": 1.0, "height": 0.4}}, "start": [1, 1, 90], "goal": [3, 2, 90]}])
    exact = exact_shortest_path(sc, "r")
    assert exact.heading == 90.0
    assert shapely.hausdorff_distance(exact.free, shapely.box(0.2, 0.5, 3.8, 2.5)) < 1e-12  # cos 90° rounds
    assert exact.length == pytest.approx(math.hypot(2.0, 1.0))


def test_a_square_around_a_square_by_hand():
    # C-obstacle of the 2 m block and the 0.4 m square robot: [3.8, 6.2]^2; over its top corners
    free = free_space(10.0, 10.0, [shapely.box(4, 4, 6, 6)], SQUARE)
    length, pts = visibility_path(free, (1.0, 5.0), (9.0, 5.0))
    assert length == pytest.approx(2 * math.hypot(2.8, 1.2) + 2.4, abs=1e-12)
    assert np.allclose(np.abs(pts[1:3, 1] - 5.0), 1.2)


def test_the_dilation_grows_the_block_first():
    # a 0.1 m dilation: by hand, with round corners, the path runs from the start tangent to the circle of radius
    # 0.1 about the C-obstacle's corner (3.8, 6.2), along its arc, over the top at 6.3 and back down alike; the
    # planner's polygon of the round corners has its vertices on the circle, so it is a little shorter
    r, D = 0.1, math.hypot(2.8, 1.2)
    by_hand = 2 * (math.sqrt(D * D - r * r) + r * (math.atan2(1.2, 2.8) + math.asin(r / D))) + 2.4
    free = free_space(10.0, 10.0, [shapely.box(4, 4, 6, 6)], SQUARE, dilation=r)
    length, pts = visibility_path(free, (1.0, 5.0), (9.0, 5.0))
    assert by_hand - 1e-3 < length <= by_hand
    assert np.isclose(pts[:, 1].max(), 6.3)


def test_a_disc_like_footprint_follows_the_hull_of_the_sum():
    # one convex obstacle between start and goal: the shortest path is the shorter chain of the convex hull of
    # start, goal and the Minkowski sum's vertices (every square corner plus every reflected octagon vertex)
    octagon = regular(8, 0.3, 22.5)
    block = np.array([[4.0, 3.5], [6.0, 4.5], [5.5, 6.5], [4.2, 6.0]])
    sums = (block[:, None, :] - octagon[None, :, :]).reshape(-1, 2)
    start, goal = np.array([1.0, 5.2]), np.array([9.0, 4.6])
    hull = shapely.convex_hull(shapely.multipoints(np.vstack([sums, start, goal])))
    ring = np.asarray(orient(hull, 1.0).exterior.coords)[:-1]
    i = int(np.flatnonzero(np.all(ring == start, axis=1))[0])
    j = int(np.flatnonzero(np.all(ring == goal, axis=1))[0])
    steps = np.hypot(*(np.roll(ring, -1, axis=0) - ring).T)
    one = steps[i:j].sum() if i < j else steps[i:].sum() + steps[:j].sum()
    by_hand = min(one, steps.sum() - one)
    free = free_space(10.0, 10.0, [shapely.Polygon(block)], octagon)
    length, _ = visibility_path(free, start, goal)
    assert length == pytest.approx(by_hand, abs=1e-9)


def test_a_wall_across_the_floor_leaves_no_path():
    free = free_space(10.0, 10.0, [shapely.box(4.9, 0.0, 5.1, 10.0)], SQUARE)
    length, pts = visibility_path(free, (1.0, 5.0), (9.0, 5.0))
    assert length == math.inf and len(pts) == 0
    sc = parse_scenario((ROOT / "scenarios" / "paper-case-3-no-rotation.yaml").read_text())
    assert exact_shortest_path(sc, "amr1").length == math.inf  # the paper: unsolvable without rotation


def test_legs_and_turns_are_refused():
    sc = scenario(robots=[{"name": "r", "shape": {"regular": {"sides": 8, "radius": 0.3}}, "start": [1, 1, 0],
                           "goal": [9, 9, 90], "rotation": True}])
    with pytest.raises(ValueError, match="turns"):
        exact_shortest_path(sc, "r")


def _clear(footprint, obstacles, dilation, width, height, points, room):
    """Footprint placed at each point: inside the floor and at least ``room`` beyond the dilation from every obstacle."""
    placed = place(footprint, np.column_stack([points, np.zeros(len(points))]))
    ok = ((placed[..., 0].min(1) >= -1e-9) & (placed[..., 0].max(1) <= width + 1e-9)
          & (placed[..., 1].min(1) >= -1e-9) & (placed[..., 1].max(1) <= height + 1e-9))
    union = shapely.union_all(obstacles)
    shapely.prepare(union)
    ok &= shapely.distance(polygons(placed), union) >= dilation + room
    return ok


def _layout(seed):
    rng = np.random.default_rng(seed)
    obstacles = []
    for _ in range(3):
        c = rng.uniform(1.5, 4.5, 2)
        verts = place(regular(int(rng.integers(3, 6)), rng.uniform(0.3, 0.8)), np.array([*c, rng.uniform(0, 360)]))
        obstacles.append(shapely.Polygon(verts[0]))
    return obstacles


@pytest.mark.parametrize("seed,footprint", [(1, SQUARE), (2, ELL), (3, regular(6, 0.25)), (4, ELL)])
def test_a_dense_sampled_graph_never_beats_the_exact_path(seed, footprint):
    w = h = 6.0
    d = 0.05
    obstacles = _layout(seed)
    free = free_space(w, h, obstacles, footprint, d)
    start, goal = np.array([0.5, 0.5]), np.array([5.5, 5.5])
    length, pts = visibility_path(free, start, goal)
    assert math.isfinite(length)

    # the exact path is clear: the footprint at 400 points along each segment stays inside the floor, does not
    # overlap the grown obstacles (area of the intersection), and keeps the dilation from every obstacle up to
    # the rounded corners' chords (GEOS rounds an arc's segment count, so a chord spans up to 1.5 x 90°/8)
    seg = np.diff(pts, axis=0)
    t = np.linspace(0.0, 1.0, 400)
    along = (pts[:-1, None, :] + t[None, :, None] * seg[:, None, :]).reshape(-1, 2)
    assert _clear(footprint, obstacles, d * math.cos(0.75 * math.pi / 16), w, h, along, -1e-9).all()
    placed = polygons(place(footprint, np.column_stack([along, np.zeros(len(along))])))
    grown = shapely.union_all(shapely.buffer(obstacles, d, quad_segs=8))
    assert shapely.area(shapely.intersection(placed, grown)).max() < 1e-9
    assert length == pytest.approx(np.hypot(*seg.T).sum())

    # brute force: random free points, joined within 1.2 m when the footprint every 4 cm along the segment keeps
    # 2 cm more than the dilation (so it is clear between samples too); its shortest path is a real one
    rng = np.random.default_rng(100 + seed)
    cand = rng.uniform(0.0, w, (1500, 2))
    cand = cand[_clear(footprint, obstacles, d, w, h, cand, 0.02)][:350]
    nodes = np.vstack([start, goal, cand])
    i, j = np.triu_indices(len(nodes), k=1)
    dist = np.hypot(*(nodes[i] - nodes[j]).T)
    near = dist <= 1.2
    i, j, dist = i[near], j[near], dist[near]
    k = np.maximum(np.ceil(dist / 0.04).astype(int), 1) + 1
    owner = np.repeat(np.arange(len(i)), k)
    s = (np.arange(k.sum()) - np.repeat(np.cumsum(k) - k, k)) / np.repeat(k - 1, k)
    samples = nodes[i][owner] + s[:, None] * (nodes[j] - nodes[i])[owner]
    bad = np.zeros(len(i), dtype=bool)
    bad[owner[~_clear(footprint, obstacles, d, w, h, samples, 0.02)]] = True
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra
    graph = coo_matrix((dist[~bad], (i[~bad], j[~bad])), shape=(len(nodes),) * 2).tocsr()
    brute = dijkstra(graph, directed=False, indices=0)[1]
    assert math.isfinite(brute)
    assert brute >= length - 1e-9
    assert brute <= 1.05 * length  # and the sampled graph comes close (0.3-1.9 % here): no vacuous bound


def test_configuration_obstacles_are_the_overlapping_origins():
    # a point strictly inside a C-obstacle puts the footprint into the obstacle; one outside all keeps it clear
    rng = np.random.default_rng(7)
    obstacle = shapely.Polygon([[2, 2], [4, 2], [4, 2.5], [2.5, 2.5], [2.5, 4], [2, 4]])  # an L, split in parts
    cobs = configuration_obstacles([obstacle], ELL)
    union = shapely.union_all(cobs)
    pts = rng.uniform(0.5, 5.5, (3000, 2))
    placed = polygons(place(ELL, np.column_stack([pts, np.zeros(len(pts))])))
    overlap = shapely.area(shapely.intersection(placed, obstacle)) > 1e-9
    inside = shapely.contains_properly(union, shapely.points(pts))
    outside = ~shapely.intersects(union, shapely.points(pts))
    assert np.array_equal(overlap[inside | outside], inside[inside | outside])


def _static(name):
    data = yaml.safe_load((ROOT / "scenarios" / f"{name}.yaml").read_text())
    data.pop("dynamic_obstacles", None)
    data.pop("expect", None)
    return parse_scenario(yaml.safe_dump(data), name)


@pytest.mark.parametrize("name", ["paper-case-1", "paper-case-2"])
def test_the_roadmap_path_is_never_shorter_than_the_exact_one(name):
    from swarmplan_cli.fleet import plan_scenario

    sc = _static(name)
    exact = exact_shortest_path(sc, sc.robots[0])
    plan = plan_scenario(sc, None).robots[0]
    assert plan.solved and math.isfinite(exact.length)
    assert plan.path_length >= exact.length - 1e-9
