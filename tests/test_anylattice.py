"""The any-angle lattice (``planner.moves: any-angle`` on a lattice): straight moves in the lattice's own
neighbourhood, shared by every robot on it."""

import copy

import numpy as np
import pytest
import shapely

from helpers import BASE, validated_plan
from swarmplan_cli.geometry import StaticWorld
from swarmplan_cli.roadmap import OFFSETS, any_angle_offsets, attach_lattice, build_lattice, roadmap_specs
from swarmplan_cli.scenario import Scenario
from test_maps import SMALL, _Planner as _LatticePlanner

class _Planner(_LatticePlanner):
    dilation = 0.05


def test_any_angle_offsets_are_the_primitive_steps_within_reach():
    steps = any_angle_offsets(4.0, 8)
    assert len(steps) == 12  # 32 directions of at most 4 cells, less the 8 of the lattice, halved
    for dx, dy in steps:
        assert (dx > 0 or dy > 0) and np.gcd(dx, dy) == 1 and np.hypot(dx, dy) <= 4.0
        assert (dx, dy) not in OFFSETS[8] and (-dx, -dy) not in OFFSETS[8]
    assert (2, 2) not in steps and (3, 0) not in steps  # whole multiples of (1, 1) and (1, 0)
    assert (3, 2) in steps and (0, 3) not in steps and (4, 1) not in steps  # hypot(4, 1) > 4
    assert any_angle_offsets(2.3, 16) == ()  # the knight moves are all there is within 2.3 cells
    lengths = [np.hypot(*s) for s in steps]
    assert lengths == sorted(lengths)


def test_any_angle_lattice_on_an_empty_floor_has_every_step():
    world = StaticWorld(6.0, 5.0, [], 0.0)
    rm = build_lattice(world, SMALL, _Planner, rotation=False, heading=0.0, key="k", cell=1.0, origin=(0, 0),
                       connect=8, reach=3.0, corners=True)
    assert len(rm.nodes) == 30  # no obstacle: no corner poses
    steps = OFFSETS[8] + any_angle_offsets(3.0, 8)
    assert len(rm.edges) == sum((6 - abs(dx)) * (5 - abs(dy)) for dx, dy in steps)
    assert np.all(rm.edges[:, 0] < rm.edges[:, 1])


@pytest.mark.parametrize("corners", [False, True])
def test_any_angle_lattice_holds_the_lattice_and_only_valid_straight_moves(corners):
    world = StaticWorld(8.0, 6.0, [shapely.box(3, 2, 5, 3), shapely.box(1, 4, 2, 6)], 0.05)
    plain = build_lattice(world, SMALL, _Planner, rotation=False, heading=0.0, key="p", cell=1.0, origin=(0, 0),
                          connect=8)
    dense = build_lattice(world, SMALL, _Planner, rotation=False, heading=0.0, key="d", cell=1.0, origin=(0, 0),
                          connect=8, reach=4.0, corners=corners)
    n = len(plain.nodes)
    assert np.array_equal(dense.nodes[:n], plain.nodes)  # the cells first, numbered as on the lattice
    assert (len(dense.nodes) > n) == corners and world.poses_valid(SMALL, dense.nodes[n:]).all()
    old = set(map(tuple, plain.edges.tolist()))
    assert old <= set(map(tuple, dense.edges.tolist()))  # the lattice's own moves stay
    new = np.array([e for e in dense.edges.tolist() if tuple(e) not in old])
    a, b = dense.nodes[new[:, 0]], dense.nodes[new[:, 1]]
    assert np.all(np.hypot(*(b[:, :2] - a[:, :2]).T) <= 4.0 + 1e-9)
    assert world.translations_valid(SMALL, a, b).all()
    assert world.motions_valid(SMALL, a, b, 0.01, 5.0).all()  # a finer pose-by-pose check agrees
    if corners:
        assert (new.max(axis=1) >= n).any()  # corner poses are reached by straight moves
    # a move through the block is not there: (2.5, 1.5) -> (5.5, 3.5) would cross it at (4, 2.5)
    at = {tuple(p[:2]): i for i, p in enumerate(dense.nodes[:n])}
    assert (at[(2.5, 1.5)], at[(5.5, 3.5)]) not in set(map(tuple, dense.edges.tolist()))
    assert (at[(2.5, 0.5)], at[(5.5, 1.5)]) in set(map(tuple, dense.edges.tolist()))  # one that passes below


def test_robots_on_an_any_angle_lattice_share_its_graph():
    world = StaticWorld(6.0, 6.0, [shapely.box(2, 2, 4, 3)], 0.05)
    rm = build_lattice(world, SMALL, _Planner, rotation=False, heading=0.0, key="aa-shared", cell=1.0,
                       origin=(0, 0), connect=8, reach=4.0, corners=True)
    a = attach_lattice(rm, world, SMALL, _Planner, [[0.5, 0.5, 0.0], [5.5, 5.5, 0.0]], cell=1.0, connect=8)
    b = attach_lattice(rm, world, SMALL, _Planner, [[1.5, 0.5, 0.0], [0.5, 5.5, 0.0]], cell=1.0, connect=8)
    assert a.shared and b.shared and a.edges is b.edges and len(a.edges) == len(rm.edges)


def _lattice_fleet(moves: str, **lattice) -> dict:
    data = copy.deepcopy(BASE)
    data["planner"] = {"dilation": 0.05, "roadmap": {"lattice": {"connect": 8, "cell": 0.5, **lattice}},
                       "moves": moves}
    shape = {"regular": {"sides": 8, "radius": 0.2}}
    pairs = [([0.75, 0.75], [9.25, 9.25]), ([9.25, 0.75], [0.75, 9.25]), ([0.75, 4.75], [9.25, 5.25]),
             ([4.75, 0.75], [5.25, 9.25]), ([9.25, 2.25], [0.75, 2.75])]
    data["robots"] = [{"name": f"r{k}", "shape": shape, "start": [*s, 0.0], "goal": [*g, 0.0]}
                      for k, (s, g) in enumerate(pairs)]
    return data


def _planned(data, tmp_path):
    sc = Scenario.model_validate(data)
    fleet, _, report = validated_plan(sc, tmp_path)
    assert report.ok, [str(v) for v in report.violations]
    return sc, fleet


@pytest.mark.parametrize("corners", [False, True])
def test_a_fleet_on_an_any_angle_lattice_is_valid_and_drives_shorter(corners, tmp_path):
    _, plain = _planned(_lattice_fleet("roadmap"), tmp_path)
    sc, fleet = _planned(_lattice_fleet("any-angle", corners=corners), tmp_path)
    assert fleet.solved and plain.solved
    assert sum(r.path_length for r in fleet.robots) < 0.97 * sum(r.path_length for r in plain.robots)
    alone = [r for r in fleet.robots]
    assert min(r.arrival for r in alone) <= min(r.arrival for r in plain.robots) + 1e-9


def test_any_angle_lattice_keys_follow_reach_and_corners():
    def spec(moves, **lattice):
        return roadmap_specs(Scenario.model_validate(_lattice_fleet(moves, **lattice)))[0]

    plain = spec("roadmap")
    assert plain.reach is None
    keys = {plain.key, spec("any-angle").key, spec("any-angle", reach=6.0).key, spec("any-angle", corners=False).key}
    assert len(keys) == 4
    assert spec("roadmap", reach=5.0).key == plain.key  # reach means nothing with roadmap moves


def test_mission_heuristic_without_dwell_is_the_one_over_the_graph_with_its_parking_node():
    from swarmplan_cli.fleet.graph import mission, mission_graph
    from swarmplan_cli.roadmap import get_roadmap, static_world
    from swarmplan_cli.search import lower_bounds

    sc = Scenario.model_validate(_lattice_fleet("any-angle"))
    world = static_world(sc)
    rm = get_roadmap(roadmap_specs(sc)[0], world, sc.planner, None)[0]
    robot = sc.robots[1]
    graph = mission_graph(robot, mission(robot, lambda shape: rm), world, sc)
    layer = graph.layers[0]
    assert layer.shared and graph.times_all[-1] == 0.0
    # the parking node appended to the layer's graph, reached (backwards) from the stop by the dwell move (0 s)
    ip, ix, eo = layer.csr
    full = lower_bounds(np.append(ip, ip[-1] + 1), np.append(ix, layer.exit),
                        np.append(graph.times_all[eo], 0.0), graph.park, reversed_graph=True)
    assert np.array_equal(graph.heuristic, full) and np.isfinite(graph.static_time)


def test_a_lattice_robots_static_pack_is_its_mission_graph_packed():
    """``mission_static`` of a robot on a shared lattice graph: the static time and packed form of its mission graph,
    which unpacks to the graph built, array for array."""
    from test_multi import _same_arrays
    from swarmplan_cli.fleet.graph import PackedGraph, mission, mission_graph, mission_static, packed_graph, unpacked_graph
    from swarmplan_cli.fleet.prioritized import _roadmaps
    from swarmplan_cli.roadmap import static_world

    sc = Scenario.model_validate(_lattice_fleet("any-angle"))
    world = static_world(sc)
    maps = _roadmaps(sc, world, None, lambda _m: None)
    for robot in sc.robots:
        legs = mission(robot, lambda shape: maps.of(robot, shape))
        built = mission_graph(robot, legs, world, sc)
        static = mission_static(robot, legs, world, sc)
        assert isinstance(static, PackedGraph) and static.static_time == built.static_time
        _same_arrays(packed_graph(built, legs), static)
        _same_arrays(built, unpacked_graph(static, robot, legs, world, sc))


def test_searches_reusing_per_key_arrays_plan_as_fresh_ones(tmp_path):
    """Searches take the per-key arrays an earlier search of the same size gave back (reset): a fleet planned
    again, with them, plans the same as with none kept."""
    from swarmplan_cli.search import driver

    sc = Scenario.model_validate(_lattice_fleet("any-angle"))
    plans = []
    for keep in (True, True, False):
        if not keep:
            driver._FREE_KEY_ARRAYS.clear()
        fleet, _, report = validated_plan(sc, tmp_path)
        assert report.ok, [str(v) for v in report.violations]
        plans.append([np.asarray(r.trajectory, dtype=float).tobytes() for r in fleet.robots])
        assert driver._FREE_KEY_ARRAYS  # given back by the searches, reset
        for free in driver._FREE_KEY_ARRAYS.values():
            for w_lo, w_hi, e_start, e_len in free:
                assert np.all(w_lo == np.inf) and np.all(w_hi == -np.inf) and not e_start.any() and not e_len.any()
    assert plans[0] == plans[1] == plans[2]
