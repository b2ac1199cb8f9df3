"""Arcs of headings per position (geometry.headings) and the turn check built on them (StaticWorld.turns_valid)."""

import numpy as np
import pytest
import shapely
from shapely import affinity

from swarmplan_cli.geometry import StaticWorld
from swarmplan_cli.geometry.headings import heading_sets


def random_world(rng, holes=False):
    obstacles = []
    for _ in range(rng.integers(1, 8)):
        cx, cy = rng.uniform(0, 6, 2)
        w, h = rng.uniform(0.1, 1.5, 2)
        p = shapely.box(cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
        if rng.random() < 0.4:
            p = affinity.rotate(p, rng.uniform(0, 90))
        if rng.random() < 0.3:
            p = shapely.convex_hull(shapely.multipoints(rng.uniform(-0.6, 0.6, (7, 2)) + [cx, cy]))
        if holes and rng.random() < 0.3:
            p = shapely.Polygon(p.exterior, [affinity.scale(p, 0.5, 0.5).exterior])
        obstacles.append(p)
    return StaticWorld(6.0, 6.0, obstacles, float(rng.choice([0.0, 0.02, 0.05])))


def random_footprint(rng):
    if rng.random() < 0.5:  # star-shaped about a point near the origin, often not convex
        ang = np.sort(rng.uniform(0, 2 * np.pi, rng.integers(3, 9)))
        r = rng.uniform(0.2, 0.9, len(ang))
        return np.column_stack([r * np.cos(ang), r * np.sin(ang)]) + rng.uniform(-0.1, 0.1, 2)
    w, h = rng.uniform(0.2, 1.8, 2)
    return np.array([[-w / 2, -h / 2], [w / 2, -h / 2], [w / 2, h / 2], [-w / 2, h / 2]]) + rng.uniform(-0.2, 0.2, 2)


@pytest.mark.parametrize("seed", range(4))
def test_arcs_agree_with_pose_by_pose(seed):
    rng = np.random.default_rng(seed)
    checked = met = 0
    for _ in range(8):
        world, verts = random_world(rng, holes=True), random_footprint(rng)
        centres = rng.uniform(0, 6, (40, 2))
        sets = heading_sets(world, verts, centres)
        pos, head = rng.integers(0, 40, 5000), rng.uniform(-720, 720, 5000)
        meets, unsure = sets.blocked(pos, head)
        want = world.meets_obstacles(verts, np.column_stack([centres[pos], head]))
        assert np.array_equal(meets[~unsure], want[~unsure])
        checked, met = checked + int((~unsure).sum()), met + int(want.sum())
    assert checked > 0.99 * 8 * 5000 and met > 1000  # nearly all answered by the arcs, many of them blocked


def test_arcs_at_contact_angles_are_unsure():
    # a 1 m square turning 0.6 m from a wall's face: its corners (sqrt(0.5) m out) touch the face at exact
    # headings, where the arcs must answer unsure, not guess; 2.6 m away it never meets the wall
    world = StaticWorld(10.0, 10.0, [shapely.box(5.6, 0.0, 7.0, 10.0)], 0.0)
    verts = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    sets = heading_sets(world, verts, np.array([[5.0, 5.0], [3.0, 5.0]]))
    assert sets.ptr[2] == sets.ptr[1] and not sets.constant[1]  # far: no contact angles, free
    cuts = np.degrees(sets.cuts[sets.ptr[0]:sets.ptr[1]])
    # the corner at radius sqrt(0.5) meets x = 0.6 at 45 deg -+ acos(0.6 / sqrt(0.5)), every quarter turn
    first = 45.0 - np.degrees(np.arccos(0.6 / np.sqrt(0.5)))
    off = (cuts[:, None] - (first + 90.0 * np.arange(4))[None, :] + 180) % 360 - 180
    assert np.min(np.abs(off), axis=0).max() < 1e-9
    meets, unsure = sets.blocked(np.zeros(len(cuts), dtype=int), cuts)
    assert unsure.all()
    meets, unsure = sets.blocked(np.zeros(2, dtype=int), np.array([0.0, 45.0]))
    assert not unsure.any() and list(meets) == [False, True]


def test_inside_an_obstacle_meets_at_every_heading():
    world = StaticWorld(10.0, 10.0, [shapely.box(2.0, 2.0, 8.0, 8.0)], 0.05)
    sets = heading_sets(world, np.array([[-0.3, -0.2], [0.3, -0.2], [0.0, 0.4]]), np.array([[5.0, 5.0]]))
    assert sets.constant[0] and sets.ptr[1] == 0


@pytest.mark.parametrize("seed", range(3))
def test_turns_valid_is_motions_valid(seed):
    rng = np.random.default_rng(100 + seed)
    for _ in range(10):
        world, verts = random_world(rng), random_footprint(rng)
        m = 400
        centres = rng.uniform(0, 6, (40, 2))[rng.integers(0, 40, m)]
        h0, dh = rng.uniform(-400, 400, m), rng.uniform(-180, 180, m)
        a, b = np.column_stack([centres, h0]), np.column_stack([centres, h0 + dh])
        b[:20, :2] += rng.uniform(-0.3, 0.3, (20, 2))  # some that translate too: left to motions_valid
        res = float(rng.choice([1.0, 3.0, 10.0]))
        want = world.motions_valid(verts, a, b, 0.05, res)
        assert np.array_equal(world.turns_valid(verts, a, b, 0.05, res), want)
        assert np.array_equal(world.turns_valid(verts, a[::-1], b[::-1], 0.05, res), want[::-1])  # kept arcs


@pytest.mark.parametrize("seed", range(2))
def test_spot_poses_valid_is_poses_valid(seed):
    rng = np.random.default_rng(200 + seed)
    for _ in range(10):
        world, verts = random_world(rng), random_footprint(rng)
        poses = np.column_stack([rng.uniform(0, 6, (30, 2))[rng.integers(0, 30, 2000)], rng.uniform(-360, 360, 2000)])
        pad = rng.choice([0.0, 0.01], 2000)
        assert np.array_equal(world.spot_poses_valid(verts, poses, pad), world.poses_valid(verts, poses, pad))


def test_differential_moves_checked_as_turns_then_drive():
    from swarmplan_cli.geometry import Kinematics, differential_valid, move_segments

    rng = np.random.default_rng(7)
    for reverse in (False, True):
        world, verts = random_world(rng), random_footprint(rng)
        nodes = np.column_stack([rng.uniform(0, 6, (40, 2)), rng.choice([0.0, 45.0, 90.0, 180.0, -90.0], 40)])
        ij = rng.integers(0, 40, (600, 2))
        a, b = nodes[ij[:, 0]], nodes[ij[:, 1]]
        kin = Kinematics(1.0, 90.0, differential=True, reverse=reverse, radius=float(np.hypot(*verts.T).max()))
        p0, p1, rate, _ = move_segments(a, b, kin)
        want = np.ones(len(a), dtype=bool)  # pose by pose: each turn as a roadmap motion, the drive exactly
        for k in (0, 2):
            todo = np.flatnonzero(want & np.isfinite(rate[:, k]))
            want[todo] = world.motions_valid(verts, p0[todo, k], p1[todo, k], 0.05, 3.0)
        todo = np.flatnonzero(want & np.isfinite(rate[:, 1]))
        want[todo] = world.translations_valid(verts, p0[todo, 1], p1[todo, 1])
        assert 0 < want.sum() < len(want)
        assert np.array_equal(differential_valid(world, verts, a, b, kin, 0.05, 3.0), want)


def test_many_vertices_and_a_footprint_off_its_origin():
    rng = np.random.default_rng(11)
    t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    for verts in (np.column_stack([0.8 * np.cos(t), 0.3 * np.sin(t)]),  # a long 40-gon
                  np.array([[0.2, -0.2], [0.9, -0.2], [0.9, 0.3], [0.2, 0.3]])):  # the origin outside it
        world = random_world(rng)
        centres = rng.uniform(0, 6, (50, 2))
        sets = heading_sets(world, verts, centres)
        pos, head = rng.integers(0, 50, 4000), rng.uniform(0, 360, 4000)
        meets, unsure = sets.blocked(pos, head)
        want = world.meets_obstacles(verts, np.column_stack([centres[pos], head]))
        assert np.array_equal(meets[~unsure], want[~unsure]) and want.any() and not want.all()


def test_kept_arcs_are_bounded_and_answer_the_same(monkeypatch):
    """Past HEADING_POSITIONS_KEPT positions a world's arcs start afresh; the answers stay the same."""
    import swarmplan_cli.geometry.static as static

    rng = np.random.default_rng(7)
    world, verts = random_world(rng), random_footprint(rng)
    monkeypatch.setattr(static, "HEADING_POSITIONS_KEPT", 25)
    for _ in range(4):
        centres = rng.uniform(0, 6, (30, 2))[rng.integers(0, 30, 300)]
        a = np.column_stack([centres, rng.uniform(-400, 400, 300)])
        b = a + np.column_stack([np.zeros((300, 2)), rng.uniform(-180, 180, 300)])
        assert np.array_equal(world.turns_valid(verts, a, b, 0.05, 3.0), world.motions_valid(verts, a, b, 0.05, 3.0))
        assert all(len(known) <= 25 + 30 for known, _ in world._headings.values())
