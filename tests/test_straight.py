"""Straight moves (``planner.moves: any-angle``): never later than roadmap moves, close to the exact optimum, valid."""

import copy

import numpy as np
import pytest

from helpers import BASE
from swarmplan_cli.check import exact_shortest_path, validate_plan
from swarmplan_cli.fleet import plan_scenario
from swarmplan_cli.output import plan_document
from swarmplan_cli.roadmap import attach, build_roadmap, static_world, straighten
from swarmplan_cli.scenario import Scenario
from swarmplan_cli.geometry import corner_poses, shape_vertices

OCT = {"regular": {"sides": 8, "radius": 0.3}}


def _planned(data, tmp_path):
    sc = Scenario.model_validate(data)
    fleet = plan_scenario(sc, None)
    path = tmp_path / "s.yaml"
    path.write_text("x")
    doc = plan_document(sc, path, fleet)
    report = validate_plan(sc, doc)
    assert report.ok, [str(v) for v in report.violations]
    return sc, fleet


def _random_scenario(seed: int, lattice: bool = False) -> dict:
    """One robot across a 10 x 10 m floor with random boxes and one or two circling carts."""
    rng = np.random.default_rng(seed)
    data = copy.deepcopy(BASE)
    data["name"] = f"straight-{seed}"
    data["planner"] = {"samples": 250, "min_edges": 6, "dilation": 0.05, "seed": int(seed)}
    if lattice:
        data["planner"]["roadmap"] = {"lattice": {"connect": int(rng.choice([4, 8, 16])), "cell": 0.5}}
    data["static_obstacles"] = [
        {"name": f"box{k}", "shape": {"rectangle": {"width": float(rng.uniform(0.5, 2.5)),
                                                    "height": float(rng.uniform(0.5, 2.5))}},
         "pose": [float(rng.uniform(2.5, 7.5)), float(rng.uniform(2.5, 7.5)), float(rng.uniform(0, 90))]}
        for k in range(int(rng.integers(1, 5)))
    ]
    data["dynamic_obstacles"] = [
        {"name": f"cart{k}", "shape": {"circle": {"radius": 0.35}},
         "motion": {"circle": {"center": [float(rng.uniform(3, 7)), float(rng.uniform(3, 7))],
                               "radius": float(rng.uniform(1.0, 3.0)), "period": float(rng.uniform(8, 20)),
                               "phase": float(rng.uniform(0, 360))}}}
        for k in range(int(rng.integers(1, 3)))
    ]
    start = [0.75, 0.75, 0.0] if lattice else [0.6, float(rng.uniform(0.6, 9.4)), 0.0]
    goal = [9.25, 9.25, 0.0] if lattice else [9.4, float(rng.uniform(0.6, 9.4)), 0.0]
    data["robots"] = [{"name": "r", "shape": OCT, "start": start, "goal": goal}]
    return data


@pytest.mark.parametrize("lattice", [False, True], ids=["prm", "lattice"])
@pytest.mark.parametrize("seed", range(8))
def test_straight_moves_never_arrive_later_than_roadmap_moves(seed, lattice, tmp_path):
    data = _random_scenario(seed, lattice)
    plain = copy.deepcopy(data)
    plain["planner"]["moves"] = "roadmap"
    _, fleet_plain = _planned(plain, tmp_path)
    _, fleet = _planned(data, tmp_path)
    a, b = fleet_plain.robots[0], fleet.robots[0]
    assert b.solved >= a.solved  # solvable on the roadmap: solvable with straight moves
    if a.solved:
        assert b.arrival <= a.arrival + 1e-9


def test_a_static_path_is_within_one_percent_of_the_exact_optimum(tmp_path):
    data = copy.deepcopy(BASE)
    data["robots"] = [{"name": "r", "shape": OCT, "start": [1.0, 1.0, 0], "goal": [9.0, 9.0, 0]}]
    sc, fleet = _planned(data, tmp_path)
    exact = exact_shortest_path(sc, "r").length
    robot = fleet.robots[0]
    assert exact <= robot.path_length <= 1.01 * exact
    plain = copy.deepcopy(data)
    plain["planner"]["moves"] = "roadmap"
    _, fleet_plain = _planned(plain, tmp_path)
    assert fleet_plain.robots[0].path_length > 1.02 * exact  # the roadmap alone zig-zags


def test_straight_moves_and_corners_are_valid_static_motions():
    sc = Scenario.model_validate(BASE)
    world = static_world(sc)
    verts = shape_vertices(sc.robots[0].shape)
    roadmap = build_roadmap(world, verts, sc.planner, rotation=False, heading=0.0, key="t")
    qg = attach(roadmap, world, verts, sc.planner, np.array([[1.0, 1.0, 0.0], [9.0, 9.0, 0.0]]))
    corners = corner_poses(world, verts, 0.0, 0.005)
    assert len(corners) and world.poses_valid(verts, corners).all()
    dense = straighten(qg, world, verts, sc.planner, qg.nodes[:, :2], corners=corners)
    assert len(dense.edges) > len(qg.edges)
    assert np.array_equal(dense.nodes[:len(qg.nodes)], qg.nodes)
    old = set(map(tuple, qg.edges.tolist()))
    assert old <= set(map(tuple, dense.edges.tolist()))  # the roadmap's moves stay
    new = np.array([e for e in dense.edges.tolist() if tuple(e) not in old])
    res = sc.planner.resolution
    assert world.motions_valid(verts, dense.nodes[new[:, 0]], dense.nodes[new[:, 1]], res.translation,
                               res.rotation).all()


def test_corner_poses_hug_the_grown_obstacle():
    data = copy.deepcopy(BASE)
    data["static_obstacles"] = [{"name": "b", "shape": {"rectangle": {"width": 2.0, "height": 2.0}}, "pose": [5, 5, 0]}]
    sc = Scenario.model_validate(data)
    world = static_world(sc)
    square = np.array([[-0.25, -0.25], [0.25, -0.25], [0.25, 0.25], [-0.25, 0.25]])
    poses = corner_poses(world, square, 0.0, 0.01)
    # the C-obstacle of a square among a rounded square: corners at 1 + 0.25 from the centre along each axis,
    # the dilation's arcs around them; every pose lies just outside it
    d = np.maximum(np.abs(poses[:, 0] - 5.0), np.abs(poses[:, 1] - 5.0))
    assert np.all(d >= 1.25 - 1e-9) and np.all(d <= 1.25 + 0.05 + 0.02)


def test_moves_default_to_straight_on_a_prm_and_on_a_lattice():
    prm = Scenario.model_validate(BASE).planner
    lattice = Scenario.model_validate({**BASE, "planner": {**BASE["planner"], "roadmap": {"lattice": {}}}}).planner
    assert prm.moves is None and prm.straight_moves and prm.lattice_reach is None
    assert lattice.moves is None and lattice.straight_moves and lattice.lattice_reach == 5.1 and lattice.lattice_corners
    plain = lattice.model_copy(update={"moves": "roadmap"})
    assert not plain.straight_moves and plain.lattice_reach is None and not plain.lattice_corners
    assert not prm.model_copy(update={"moves": "roadmap"}).straight_moves


def test_moves_checked_once_per_fleet_give_the_same_graphs():
    """Straight moves are checked once for every robot of a world and footprint (by the poses they join): a
    corridor straightened with what another robot checked is the one straightened from nothing."""
    from swarmplan_cli.roadmap import straight

    data = _random_scenario(3)
    sc = Scenario.model_validate(data)
    world = static_world(sc)
    verts = shape_vertices(sc.robots[0].shape)
    rm = build_roadmap(world, verts, sc.planner, rotation=False, heading=0.0, key="t")
    starts = [([0.6, 1.0, 0.0], [9.4, 9.0, 0.0]), ([0.6, 2.0, 0.0], [9.4, 8.0, 0.0]), ([0.6, 1.0, 0.0], [9.4, 8.0, 0.0])]
    graphs = []
    for share in (True, False):
        straight._CHECKED = straight.Kept(limit=straight.CHECKED_KEPT)
        out = []
        for s, g in starts:
            if not share:
                straight._CHECKED = straight.Kept(limit=straight.CHECKED_KEPT)
            qg = attach(rm, world, verts, sc.planner, np.array([s, g]))
            corners = corner_poses(world, verts, 0.0, 0.005, 0.05)
            along = np.linspace(qg.nodes[qg.query_nodes[0], :2], qg.nodes[qg.query_nodes[1], :2], 20)
            dense = straighten(qg, world, verts, sc.planner, along, corners=corners)
            out.append((dense.nodes.tobytes(), dense.edges.tobytes()))
        graphs.append(out)
    assert graphs[0] == graphs[1]


def test_imprinted_corner_moves_plan_as_the_searches_check_them(tmp_path, monkeypatch):
    """``IMPRINT_CORNERS``: a PRM fleet's imprints hold the moves to its corner poses; the plans are the ones the
    searches make checking those moves themselves, up to rounding, and valid."""
    from swarmplan_cli.fleet import bodies

    data = _random_scenario(5)
    data["planner"]["samples"] = 300
    data["robots"] = [{"name": f"r{i}", "shape": {"regular": {"sides": 8, "radius": 0.2}},
                       "start": [0.5 + 0.3 * (i % 2), 0.6 + 1.1 * i, 0.0], "goal": [9.5 - 0.3 * (i % 2), 9.4 - 1.1 * i, 0.0]}
                      for i in range(bodies.IMPRINT_FROM)]
    monkeypatch.setattr(bodies, "IMPRINT_CORNERS", False)
    _, asked = _planned(data, tmp_path)
    monkeypatch.setattr(bodies, "IMPRINT_CORNERS", True)
    _, imprinted = _planned(data, tmp_path)
    assert sum(r.stats["edges_checked"] for r in imprinted.robots) < sum(r.stats["edges_checked"] for r in asked.robots)
    for a, b in zip(asked.robots, imprinted.robots):
        assert (a.name, a.solved) == (b.name, b.solved)
        if a.solved:
            assert np.allclose(np.asarray(a.trajectory), np.asarray(b.trajectory), atol=1e-9)
