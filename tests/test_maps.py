"""Map files (MovingAI, ROS map_server), merged rectangles, grid obstacles in scenarios, lattice roadmaps."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import shapely
import yaml

from swarmplan_cli.geometry import StaticWorld
from swarmplan_cli.roadmap import OFFSETS, attach_lattice, build_lattice, lattice_cells
from swarmplan_cli.scenario import MapError, cell_boxes, expand_maps, lattice_frame, load_grid, load_occupancy, merge_cells, read_movingai, read_occupancy
from swarmplan_cli.fleet import plan_scenario
from swarmplan_cli.roadmap import Roadmap
from swarmplan_cli.scenario import ScenarioError, load_scenario, scenario_json_schema
from swarmplan_cli.check import validate_plan
from swarmplan_cli.roadmap import roadmap_specs, static_world

DATA = Path(__file__).parent / "data"
TINY = DATA / "tiny.map"
TINY_ROS = DATA / "tiny-ros.yaml"
BENCH_MAPS = Path(__file__).resolve().parents[2] / "shared" / "bench" / "maps"

TINY_BLOCKED = np.array([
    [1, 1, 1, 1, 1, 1, 1],
    [1, 0, 0, 1, 0, 0, 1],
    [1, 0, 1, 1, 0, 0, 1],
    [1, 0, 0, 0, 0, 0, 1],
    [1, 1, 1, 1, 1, 1, 1],
], dtype=bool)


def covers_exactly(blocked: np.ndarray, boxes: np.ndarray, cell: float, origin) -> None:
    """Area of the boxes equals the blocked area, boxes do not overlap, and each cell centre is in a box iff blocked."""
    h, w = blocked.shape
    area = np.sum((boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1]))
    assert area == pytest.approx(blocked.sum() * cell * cell)
    union = shapely.union_all(shapely.box(boxes[:, 0], boxes[:, 1], boxes[:, 2], boxes[:, 3]))
    assert union.area == pytest.approx(area)  # no overlaps
    i, j = np.nonzero(np.ones_like(blocked))
    cx = origin[0] + (j + 0.5) * cell
    cy = origin[1] + (h - 1 - i + 0.5) * cell
    inside = ((cx[:, None] > boxes[None, :, 0]) & (cx[:, None] < boxes[None, :, 2])
              & (cy[:, None] > boxes[None, :, 1]) & (cy[:, None] < boxes[None, :, 3]))
    assert np.array_equal(inside.any(axis=1), blocked[i, j])
    assert inside.sum(axis=1).max(initial=0) <= 1


# --------------------------------------------------------------------------
# MovingAI maps
# --------------------------------------------------------------------------


def test_movingai_parses():
    assert np.array_equal(read_movingai(TINY), TINY_BLOCKED)


def test_merged_rectangles_cover_exactly_the_blocked_cells():
    boxes = cell_boxes(TINY_BLOCKED, 1.0, (0.0, 0.0))
    covers_exactly(TINY_BLOCKED, boxes, 1.0, (0.0, 0.0))
    assert len(boxes) == 6  # top and bottom rows, the two side walls, the 'T' cell, the pair below it
    rng = np.random.default_rng(3)
    for density in (0.0, 0.1, 0.5, 0.9, 1.0):
        grid = rng.random((23, 31)) < density
        covers_exactly(grid, cell_boxes(grid, 0.25, (-1.0, 2.0)), 0.25, (-1.0, 2.0))


def test_merge_rows_then_columns():
    grid = np.array([[1, 1, 0, 1], [1, 1, 0, 1], [0, 1, 1, 1]], dtype=bool)
    assert merge_cells(grid).tolist() == [[0, 2, 0, 2], [0, 2, 3, 4], [2, 3, 1, 4]]
    assert merge_cells(np.zeros((3, 3), dtype=bool)).shape == (0, 4)


def test_cell_placement_in_the_scenario_frame():
    cells = load_grid(TINY, cell=0.5, origin=(10.0, 20.0))
    # the 'T' at row 1, column 3: x in [10 + 1.5, 10 + 2], y in [20 + (5 - 1 - 1) * 0.5, 20 + (5 - 1) * 0.5]
    x, y = 10.0 + 3.25, 20.0 + 3.5 * 0.5
    b = cells.boxes
    hit = (b[:, 0] < x) & (x < b[:, 2]) & (b[:, 1] < y) & (y < b[:, 3])
    assert hit.sum() == 1
    assert cells.size == (3.5, 2.5)


@pytest.mark.skipif(not BENCH_MAPS.is_dir(), reason="shared benchmark maps not present")
def test_benchmark_maps_merge_to_few_rectangles():
    for name, blocked_count, most in (("room-64-64-8", 864, 200), ("warehouse-10-20-10-2-2", 4504, 204)):
        grid = read_movingai(BENCH_MAPS / f"{name}.map")
        assert grid.sum() == blocked_count
        boxes = cell_boxes(grid)
        assert len(boxes) <= most
        covers_exactly(grid, boxes, 1.0, (0.0, 0.0))


@pytest.mark.parametrize(
    "text, line, words",
    [
        ("type octile\nheight x\nwidth 2\nmap\n..\n", 2, "height must be a positive whole number"),
        ("type octile\nheight 2\nwidth 2\nlength 3\nmap\n..\n..\n", 4, "unexpected header line"),
        ("type octile\nheight 2\nheight 2\nwidth 2\nmap\n..\n..\n", 3, "given twice"),
        ("type octile\nwidth 2\nmap\n..\n", 3, "height missing"),
        ("type octile\nheight 2\nwidth 2\n..\n..\n", 4, "unexpected header line '..'"),
        ("type octile\nheight 2\nwidth 2\n", None, "no 'map' line"),
        ("type octile\nheight 2\nwidth 3\nmap\n...\n..\n", 6, "row 1 has 2 characters, but the header says width 3"),
        ("type octile\nheight 3\nwidth 2\nmap\n..\n..\n", 2, "height is 3, but the file has 2 map rows"),
        ("type octile\nheight 1\nwidth 2\nmap\n..\n..\n", 6, "more than 1 map rows"),
        ("type octile\nheight 2\nwidth 2\nmap\n..\n.x\n", 6, "unknown character 'x' at column 2"),
    ],
)
def test_movingai_errors_name_file_and_line(tmp_path, text, line, words):
    path = tmp_path / "bad.map"
    path.write_text(text)
    with pytest.raises(MapError) as info:
        read_movingai(path)
    message = str(info.value)
    assert "\n" not in message and str(path) in message and words in message
    assert info.value.line == line
    if line is not None:
        assert f": line {line}: " in message


def test_missing_map_file(tmp_path):
    with pytest.raises(MapError, match="no such file"):
        read_movingai(tmp_path / "nope.map")


def test_cache_sees_a_changed_file(tmp_path):
    path = tmp_path / "m.map"
    path.write_text("type octile\nheight 1\nwidth 2\nmap\n..\n")
    assert len(load_grid(path).boxes) == 0
    path.write_text("type octile\nheight 1\nwidth 3\nmap\n.@.\n")
    assert len(load_grid(path).boxes) == 1


# --------------------------------------------------------------------------
# ROS map_server maps
# --------------------------------------------------------------------------


def test_ros_map_parses():
    occ = read_occupancy(TINY_ROS)
    assert occ.resolution == 0.5 and occ.origin == (1.0, 2.0)
    expect = np.array([[1, 1, 1, 1, 1, 1], [1, 0, 0, 1, 0, 1], [1, 0, 1, 1, 0, 1], [1, 1, 1, 1, 1, 1]], dtype=bool)
    assert np.array_equal(occ.blocked, expect)  # the unknown pixel (205) is blocked by default
    free_unknown = read_occupancy(TINY_ROS, unknown="free").blocked
    assert not free_unknown[1, 3] and free_unknown.sum() == expect.sum() - 1
    cells = load_occupancy(TINY_ROS)
    covers_exactly(cells.blocked, cells.boxes, 0.5, (1.0, 2.0))
    moved = load_occupancy(TINY_ROS, origin=(0.0, 0.0))
    assert moved.boxes.min(axis=0)[:2].tolist() == [0.0, 0.0]


def test_ros_png_negate_and_colour(tmp_path):
    from PIL import Image

    grey = np.array([[255, 0], [0, 0]], dtype=np.uint8)  # negate: white is occupied
    Image.fromarray(np.stack([grey] * 3, axis=-1), "RGB").save(tmp_path / "m.png")
    (tmp_path / "m.yaml").write_text("image: m.png\nresolution: 1\norigin: [0, 0, 0]\nnegate: 1\n")
    assert read_occupancy(tmp_path / "m.yaml").blocked.tolist() == [[True, False], [False, False]]


@pytest.mark.parametrize(
    "text, line, words",
    [
        ("image: tiny-ros.pgm\norigin: [0, 0, 0]\n", None, "missing key 'resolution'"),
        ("image: tiny-ros.pgm\nresolution: -1\norigin: [0, 0, 0]\n", 2, "resolution must be greater than 0"),
        ("image: tiny-ros.pgm\nresolution: 1\norigin: [0, 0, 0.5]\n", 3, "yaw must be 0"),
        ("image: tiny-ros.pgm\nresolution: 1\norigin: [0, 0, 0]\nmode: raw\n", 4, "mode must be trinary or scale"),
        ("image: none.pgm\nresolution: 1\norigin: [0, 0, 0]\n", None, "no such file"),
        ("image: [\n", 2, "invalid YAML"),
    ],
)
def test_ros_errors(tmp_path, text, line, words):
    shutil.copy(DATA / "tiny-ros.pgm", tmp_path)
    path = tmp_path / "m.yaml"
    path.write_text(text)
    with pytest.raises(MapError) as info:
        read_occupancy(path)
    assert words in str(info.value) and info.value.line == line


def test_ros_bad_image(tmp_path):
    (tmp_path / "m.pgm").write_bytes(b"not an image")
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 1\norigin: [0, 0, 0]\n")
    with pytest.raises(MapError, match="cannot read the image") as info:
        read_occupancy(tmp_path / "m.yaml")
    assert "m.pgm" in str(info.value)


# --------------------------------------------------------------------------
# Scenarios with map obstacles
# --------------------------------------------------------------------------


def grid_scenario(tmp_path, robots, *, planner=None, obstacle=None, floor=(7.0, 5.0)) -> Path:
    """A scenario next to a copy of tiny.map (referenced by a relative path)."""
    (tmp_path / "maps").mkdir(exist_ok=True)
    shutil.copy(TINY, tmp_path / "maps" / "tiny.map")
    data = {
        "version": 1, "name": "grid", "floor": {"width": floor[0], "height": floor[1]},
        "time": {"horizon": 60.0, "step": 0.1},
        "planner": {"dilation": 0.05, **(planner or {})},
        "static_obstacles": [obstacle or {"name": "walls", "grid": {"file": "maps/tiny.map"}}],
        "robots": robots,
    }
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


DISC = {"circle": {"radius": 0.3, "points": 16}}


def test_grid_obstacle_loads_relative_to_the_scenario(tmp_path, monkeypatch):
    path = grid_scenario(tmp_path, [{"name": "r", "shape": DISC, "start": [1.5, 1.5], "goal": [4.5, 3.5]}])
    monkeypatch.chdir(DATA)  # relative paths must not depend on the working directory
    sc = load_scenario(path)
    assert sc.static_obstacles[0].grid.path() == tmp_path / "maps" / "tiny.map"
    assert sc.static_obstacles[0].shape is None
    assert lattice_frame(sc) == (1.0, (0.0, 0.0))
    world = static_world(sc)
    assert len(world.dilated) == 6
    assert not world.poses_valid(np.array([[0.1, 0.0], [0.0, 0.1], [-0.1, 0.0]]), np.array([[3.5, 3.5, 0.0]]))[0]


@pytest.mark.parametrize(
    "start, place, words",
    [
        ([3.5, 3.5], "robots[0].start", "overlaps static obstacle 'walls' (its blocked cells x 3..4, y 3..4)"),
        ([1.5, 1.2], "robots[0].start", "overlaps static obstacle 'walls'"),
    ],
)
def test_start_in_map_cells_is_an_error(tmp_path, start, place, words):
    path = grid_scenario(tmp_path, [{"name": "r", "shape": DISC, "start": start, "goal": [4.5, 3.5]}])
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.place == place and words in str(info.value)


@pytest.mark.parametrize(
    "obstacle, place, words",
    [
        ({"name": "w", "grid": {"file": "maps/none.map"}}, "static_obstacles[0].grid.file", "none.map: no such file"),
        ({"name": "w", "occupancy": {"file": "none.yaml"}}, "static_obstacles[0].occupancy.file", "no such file"),
        ({"name": "w", "grid": {"file": "maps/tiny.map"}, "shape": {"rectangle": {"width": 1, "height": 1}}},
         "static_obstacles[0]", "exactly one of shape, grid, occupancy (got shape, grid)"),
        ({"name": "w"}, "static_obstacles[0]", "exactly one of shape, grid, occupancy"),
        ({"name": "w", "grid": {"file": "maps/tiny.map"}, "pose": [1, 1]}, "static_obstacles[0]", "remove pose"),
        ({"name": "w", "grid": {"fiel": "maps/tiny.map"}}, "static_obstacles[0].grid", "did you mean 'file'?"),
        ({"name": "w", "grid": {"file": "maps/tiny.map", "cell": 0}}, "static_obstacles[0].grid.cell",
         "must be greater than 0"),
    ],
)
def test_map_obstacle_errors(tmp_path, obstacle, place, words):
    path = grid_scenario(tmp_path, [{"name": "r", "shape": DISC, "start": [1.5, 1.5], "goal": [4.5, 3.5]}],
                         obstacle=obstacle)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.place == place and words in str(info.value)
    assert str(path) in str(info.value)


def test_malformed_map_is_a_scenario_error_with_the_line(tmp_path):
    path = grid_scenario(tmp_path, [{"name": "r", "shape": DISC, "start": [1.5, 1.5], "goal": [4.5, 3.5]}])
    (tmp_path / "maps" / "tiny.map").write_text(TINY.read_text().replace("@..T..@", "@.."))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.place == "static_obstacles[0].grid.file"
    assert "tiny.map: line 6: row 1 has 3 characters" in str(info.value)


def test_lattice_option_errors(tmp_path):
    robots = [{"name": "r", "shape": DISC, "start": [1.5, 1.5], "goal": [4.5, 3.5]}]
    path = grid_scenario(tmp_path, robots, planner={"roadmap": {"lattice": {"connect": 6}}})
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.place == "planner.roadmap.lattice.connect" and "4, 8 or 16" in str(info.value)
    path = grid_scenario(tmp_path, robots, planner={"roadmap": {"grid": {}}})
    with pytest.raises(ScenarioError, match="unknown key 'grid'"):
        load_scenario(path)
    path = grid_scenario(tmp_path, robots, planner={"roadmap": {"lattice": {"cell": 0.001}}})
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.place == "planner.roadmap.lattice.cell"


def test_schema_shows_the_map_and_lattice_keys():
    defs = scenario_json_schema()["$defs"]
    assert {"shape", "grid", "occupancy"} <= set(defs["StaticObstacle"]["properties"])
    assert set(defs["GridMap"]["properties"]) == {"file", "cell", "origin"}
    assert {"file", "origin", "unknown"} == set(defs["OccupancyMap"]["properties"])
    assert "roadmap" in defs["Planner"]["properties"]
    assert defs["Lattice"]["properties"]["connect"]["enum"] == [4, 8, 16]


def plan_and_validate(sc, path):
    from swarmplan_cli.output import plan_document

    fleet = plan_scenario(sc, None)
    report = validate_plan(expand_maps(sc), plan_document(sc, path, fleet), dt=0.02)
    assert report.ok, report.violations[:3]
    return fleet


def test_grid_scenario_plans_on_prm_and_lattice(tmp_path):
    # a goes right along the bottom corridor and up; b, planned after it, must let it pass
    robots = [
        {"name": "a", "shape": DISC, "start": [1.5, 1.5], "goal": [4.5, 3.5]},
        {"name": "b", "shape": DISC, "start": [5.5, 1.5], "goal": [1.5, 3.5]},
    ]
    lattice = {"roadmap": {"lattice": {"connect": 8}}, "max_edge": 1.5, "min_edges": 8, "moves": "roadmap"}
    for planner in ({"samples": 300, "min_edges": 10, "dilation": 0.025}, lattice):
        path = grid_scenario(tmp_path, robots, planner=planner)
        sc = load_scenario(path)
        fleet = plan_and_validate(sc, path)
        assert fleet.solved, [r.reason for r in fleet.robots]
    # on the lattice: 3 steps right, 2 up; the diagonal past the blocked cells' corner is refused
    arrival = {r.name: r.arrival for r in fleet.robots}
    assert arrival["a"] == pytest.approx(5.0, abs=1e-9)
    assert arrival["b"] >= 6.0 - 1e-9
    # with straight moves (the default) a drives the line from its start to the corner's far side: sooner
    path = grid_scenario(tmp_path, robots, planner={**lattice, "moves": "any-angle"})
    straight = {r.name: r.arrival for r in plan_and_validate(load_scenario(path), path).robots}
    assert straight["a"] < arrival["a"] - 0.1


def test_four_connected_lattice_on_an_empty_grid_is_manhattan_optimal(tmp_path):
    robots = [
        {"name": "a", "shape": DISC, "start": [0.5, 0.5], "goal": [6.5, 3.5]},
        {"name": "b", "shape": DISC, "start": [11.5, 11.5], "goal": [8.5, 6.5], "speed": 2.0},
        {"name": "c", "shape": DISC, "start": [0.5, 11.5], "goal": [3.5, 8.5]},
    ]
    data = {
        "version": 1, "name": "empty", "floor": {"width": 12.0, "height": 12.0}, "time": {"horizon": 60.0, "step": 0.1},
        # max_edge = one cell: start and goal join only their side neighbours, as on the lattice
        "planner": {"dilation": 0.0, "roadmap": {"lattice": {"connect": 4}}, "max_edge": 1.0, "min_edges": 4},
        "robots": robots,
    }
    path = tmp_path / "empty.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    sc = load_scenario(path)
    fleet = plan_and_validate(sc, path)
    arrival = {r.name: r.arrival for r in fleet.robots}
    for r in robots:
        manhattan = abs(r["goal"][0] - r["start"][0]) + abs(r["goal"][1] - r["start"][1])
        assert arrival[r["name"]] == pytest.approx(manhattan / r.get("speed", 1.0), abs=1e-9)


# --------------------------------------------------------------------------
# Lattice roadmaps
# --------------------------------------------------------------------------

SMALL = np.array([[0.2, 0.0], [0.0, 0.2], [-0.2, 0.0], [0.0, -0.2]])


class _Planner:
    class resolution:
        translation = 0.05
        rotation = 5.0

    max_edge = None


@pytest.mark.parametrize("connect", [4, 8, 16])
def test_lattice_edges_on_an_empty_floor(connect):
    world = StaticWorld(6.0, 4.0, [], 0.0)
    rm = build_lattice(world, SMALL, _Planner, rotation=False, heading=0.0, key="k", cell=1.0, origin=(0, 0),
                       connect=connect)
    assert len(rm.nodes) == 24
    expect = sum((6 - dx) * (4 - abs(dy)) for dx, dy in OFFSETS[connect])
    assert len(rm.edges) == expect
    assert np.all(rm.edges[:, 0] < rm.edges[:, 1])


def test_lattice_refuses_a_diagonal_past_a_blocked_corner():
    world = StaticWorld(3.0, 3.0, [shapely.box(1, 0, 2, 1)], 0.0)
    rm = build_lattice(world, SMALL, _Planner, rotation=False, heading=0.0, key="k", cell=1.0, origin=(0, 0),
                       connect=8)
    pts = {tuple(p[:2]): i for i, p in enumerate(rm.nodes)}
    assert (1.5, 0.5) not in pts
    pairs = {tuple(e) for e in rm.edges.tolist()}
    a, b = pts[(0.5, 0.5)], pts[(1.5, 1.5)]
    assert (min(a, b), max(a, b)) not in pairs  # the corner of the blocked cell touches the segment
    a, b = pts[(0.5, 1.5)], pts[(1.5, 2.5)]
    assert (min(a, b), max(a, b)) in pairs


def test_lattice_with_rotation_and_origin():
    world = StaticWorld(4.0, 2.0, [], 0.0)
    xs, ys = lattice_cells(4.0, 2.0, 1.0, (0.5, 0.0))
    assert xs.tolist() == [0.0, 1.0, 2.0, 3.0, 4.0] and ys.tolist() == [0.5, 1.5]
    rect = np.array([[-0.3, -0.1], [0.3, -0.1], [0.3, 0.1], [-0.3, 0.1]])
    rm = build_lattice(world, rect, _Planner, rotation=True, heading=0.0, key="k", cell=1.0, origin=(0.5, 0.0),
                       connect=4)
    assert set(np.unique(rm.nodes[:, 2]).tolist()) == {0.0, 90.0, 180.0, 270.0}
    assert rm.nodes[:, 0].min() >= 0.3 - 1e-12  # footprints leaving the floor are dropped
    turns = np.isclose(rm.nodes[rm.edges[:, 0], :2], rm.nodes[rm.edges[:, 1], :2]).all(axis=1)
    assert turns.sum() > 0


def test_attach_lattice_reuses_nodes():
    world = StaticWorld(4.0, 4.0, [], 0.0)
    rm = build_lattice(world, SMALL, _Planner, rotation=False, heading=0.0, key="k", cell=1.0, origin=(0, 0),
                       connect=8)
    qg = attach_lattice(rm, world, SMALL, _Planner, [[0.5, 0.5, 0.0], [2.5, 3.5, 0.0], [1.0, 1.0, 0.0]],
                        cell=1.0, connect=8)
    assert qg.query_nodes[0] < len(rm.nodes) and qg.query_nodes[1] < len(rm.nodes)
    assert qg.query_nodes[2] == len(rm.nodes) and len(qg.nodes) == len(rm.nodes) + 1
    assert not qg.shared  # a graph of its own: nothing derived from it is kept
    deg = np.diff(qg.indptr)
    assert len(qg.edges) == len(rm.edges) + deg[qg.query_nodes[2]]  # only the off-lattice pose adds edges
    assert deg[qg.query_nodes[2]] >= 4  # at least the four cells around (1, 1)
    assert deg[qg.query_nodes[0]] == 3 + 1  # a corner cell: its 3 lattice neighbours and the new node


def test_robots_on_lattice_nodes_share_the_lattice_graph():
    world = StaticWorld(4.0, 4.0, [], 0.0)
    rm = build_lattice(world, SMALL, _Planner, rotation=False, heading=0.0, key="shared", cell=1.0, origin=(0, 0),
                       connect=8)
    a = attach_lattice(rm, world, SMALL, _Planner, [[0.5, 0.5, 0.0], [3.5, 3.5, 0.0]], cell=1.0, connect=8)
    b = attach_lattice(rm, world, SMALL, _Planner, [[1.5, 0.5, 0.0], [2.5, 3.5, 0.0]], cell=1.0, connect=8)
    assert a.indptr is b.indptr and a.edges is b.edges and not a.indices.flags.writeable
    assert a.shared and b.shared  # what robots derive from it (boxes, edge times) is kept for the next
    assert a.query_nodes.tolist() != b.query_nodes.tolist()
    assert np.array_equal(a.edges, rm.edges) and np.array_equal(a.nodes, rm.nodes)
    assert rm.nodes.flags.writeable  # the roadmap's own arrays are left alone
    # every lattice edge appears in both directions
    assert len(a.indices) == 2 * len(rm.edges)
    # the same lattice loaded again (new arrays, same content) finds the same shared graph; another lattice does not
    again = Roadmap(rm.nodes.copy(), rm.edges.copy(), rm.key, rm.rotation, rm.radius)
    c = attach_lattice(again, world, SMALL, _Planner, [[0.5, 0.5, 0.0], [3.5, 3.5, 0.0]], cell=1.0, connect=8)
    assert c.edges is a.edges and c.indptr is a.indptr
    fewer = Roadmap(rm.nodes.copy(), rm.edges[:-1].copy(), rm.key, rm.rotation, rm.radius)
    d = attach_lattice(fewer, world, SMALL, _Planner, [[0.5, 0.5, 0.0], [3.5, 3.5, 0.0]], cell=1.0, connect=8)
    assert d.edges is not a.edges and len(d.edges) == len(rm.edges) - 1


def test_imprints_on_one_roadmap_share_its_sorted_edges_times_and_boxes():
    from swarmplan_cli.fleet.bodies import _imprint_frame

    world = StaticWorld(4.0, 4.0, [], 0.0)
    rm = build_lattice(world, SMALL, _Planner, rotation=False, heading=0.0, key="frame", cell=1.0, origin=(0, 0),
                       connect=8)
    edges, times, boxes = _imprint_frame(rm, SMALL, 1.0, 1.0, 0.05)
    assert np.all(edges[:, 0] < edges[:, 1]) and not edges.flags.writeable
    assert np.allclose(times, np.hypot(*(rm.nodes[edges[:, 1], :2] - rm.nodes[edges[:, 0], :2]).T))
    again = Roadmap(rm.nodes.copy(), rm.edges.copy(), rm.key, rm.rotation, rm.radius)  # loaded again: same content
    assert _imprint_frame(again, SMALL, 1.0, 1.0, 0.05)[2] is boxes
    assert _imprint_frame(rm, SMALL, 2.0, 1.0, 0.05)[2] is not boxes  # another speed
    rm.nodes[0, 0] += 0.25  # its builder changed it: not the one kept
    moved = _imprint_frame(rm, SMALL, 1.0, 1.0, 0.05)
    assert moved[2] is not boxes and not np.allclose(moved[1], times)


def test_cache_key_follows_roadmap_kind_and_map_content(tmp_path):
    robots = [{"name": "r", "shape": DISC, "start": [1.5, 1.5], "goal": [4.5, 3.5]}]
    prm = roadmap_specs(load_scenario(grid_scenario(tmp_path, robots)))[0]
    lat = roadmap_specs(load_scenario(grid_scenario(tmp_path, robots, planner={"roadmap": {"lattice": {}}})))[0]
    assert prm.key != lat.key and prm.lattice is None and lat.lattice == (1.0, (0.0, 0.0), 8)
    path = grid_scenario(tmp_path, robots)
    text = (tmp_path / "maps" / "tiny.map").read_text()
    (tmp_path / "maps" / "tiny.map").write_text(text.replace("@..T..@", "@.....@"))
    assert roadmap_specs(load_scenario(path))[0].key != prm.key


def test_ros_yaml_alias_bomb_is_refused_quickly(tmp_path):
    lines = ["a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    lines += [f"a{k}: &a{k} [*a{k - 1}, *a{k - 1}, *a{k - 1}, *a{k - 1}, *a{k - 1}, *a{k - 1}]" for k in range(1, 30)]
    lines += ["image: tiny-ros.pgm", "resolution: *a29", "origin: *a29"]
    path = tmp_path / "bomb.yaml"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(MapError, match="resolution must be a number \\(got a list\\)"):
        read_occupancy(path)
