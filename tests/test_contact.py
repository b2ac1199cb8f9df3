"""The configuration-space clip: never misses a contact, over-reports only near corners, checked densely with shapely."""

import numpy as np
import pytest
import shapely

from swarmplan_cli.geometry import chains, clip_segments, convex_parts
from swarmplan_cli.geometry import place


def regular(n, r, phase=0.0):
    phi = phase + 2 * np.pi * np.arange(n) / n
    return np.column_stack([r * np.cos(phi), r * np.sin(phi)])


def random_convex(rng):
    pts = rng.uniform(-1, 1, (int(rng.integers(3, 12)), 2))
    hull = shapely.convex_hull(shapely.multipoints(pts))
    return np.asarray(hull.exterior.coords)[:-1]


SHAPES = [
    regular(4, 0.5, np.pi / 4),  # axis-aligned square: horizontal edges at equal heights
    regular(6, 0.25),
    regular(8, 0.3),
    regular(32, 0.35),
    np.array([[-0.45, -0.15], [0.45, -0.15], [0.45, 0.15], [-0.45, 0.15]]),
]


def dense_range(robot, obstacle, a, u, d, n=2001):
    s = np.linspace(0.0, 1.0, n)
    placed = shapely.polygons(robot[None] + (a + s[:, None] * u)[:, None, :])
    dist = shapely.distance(placed, shapely.Polygon(obstacle))
    return s, dist


def clip_pair(robot, obstacle, a, u, d):
    """Robot parts x obstacle parts, as the obstacle set does it: the union of the parts' ranges."""
    out = []
    for op in convex_parts(obstacle):
        for rp in convex_parts(robot):
            sa, ea, aa = chains(op[None])
            sb, eb, ab = chains(-rp[None])
            lo, hi = clip_segments(sa, ea, aa, sb, eb, ab, a[None], u[None], np.array([d]))
            if lo[0] <= hi[0]:
                out.append((lo[0], hi[0]))
    return out


def inside(ranges, s, tol=1e-9):
    return np.any([(s >= lo - tol) & (s <= hi + tol) for lo, hi in ranges], axis=0) if ranges else np.zeros_like(s, bool)


@pytest.mark.parametrize("seed", range(6))
def test_clip_never_misses_and_is_tight(seed):
    rng = np.random.default_rng(seed)
    worst = 0.0
    for trial in range(60):
        pick = rng.integers(0, len(SHAPES) + 1, 2)
        shapes = [SHAPES[k] if k < len(SHAPES) else random_convex(rng) for k in pick]
        # headings that keep edges exactly horizontal, and arbitrary ones
        heads = rng.choice([0.0, 90.0, 45.0, float(rng.uniform(-180, 180))], 2)
        robot = place(shapes[0], np.array([0.0, 0.0, heads[0]]))[0]
        obstacle = place(shapes[1], np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), heads[1]]))[0]
        d = float(rng.choice([0.0, 0.05, 0.2]))
        a = rng.uniform(-3, 3, 2)
        u = rng.uniform(-5, 5, 2) if trial % 5 else np.zeros(2)
        s, dist = dense_range(robot, obstacle, a, u, d)
        ranges = clip_pair(robot, obstacle, a, u, d)
        got = inside(ranges, s)
        assert not np.any((dist <= d) & ~got), f"trial {trial}: a contact was missed"
        if got.any() and d > 0:
            worst = max(worst, float(dist[got].max()) - d)
    # corners are cut at their bisectors: the excess stays a small fraction of d
    assert worst <= 0.2 * 0.08 + 1e-3


def test_non_convex_shapes_are_split_and_exact():
    ell = np.array([[0, 0], [2, 0], [2, 0.5], [0.5, 0.5], [0.5, 2], [0, 2]], dtype=float)
    parts = convex_parts(ell)
    assert shapely.union_all(shapely.polygons(parts)).symmetric_difference(shapely.Polygon(ell)).area < 1e-9
    # a small square passing through the L's notch touches nothing; clipped against the hull it would
    square = regular(4, 0.2, np.pi / 4)
    a, u = np.array([1.4, 1.4]), np.array([0.0, 0.0])
    assert clip_pair(square, ell, a, u, 0.0) == []
    s, dist = dense_range(square, ell, np.array([1.4, 3.0]), np.array([0.0, -2.5]), 0.0)
    ranges = clip_pair(square, ell, np.array([1.4, 3.0]), np.array([0.0, -2.5]), 0.0)
    assert not np.any((dist <= 0.0) & ~inside(ranges, s))
    assert not inside(ranges, s)[s < 0.6].any()


def test_gentle_footprints_skip_corner_cuts_and_stay_conservative():
    from swarmplan_cli.geometry import gentle, halfplanes, clip

    octagon, square = regular(8, 0.3), regular(4, 0.5, np.pi / 4)
    assert gentle(convex_parts(octagon)) and gentle(convex_parts(regular(32, 0.35)))
    assert not gentle(convex_parts(square)) and not gentle(convex_parts(regular(6, 0.25)))
    rng = np.random.default_rng(7)
    worst, d = 0.0, 0.2
    for _ in range(80):
        robot = place(octagon, np.array([0.0, 0.0, float(rng.uniform(-180, 180))]))[0]
        obstacle = place(SHAPES[int(rng.integers(0, len(SHAPES)))], np.array([0.0, 0.0, float(rng.uniform(-180, 180))]))[0]
        a, u = rng.uniform(-3, 3, 2), rng.uniform(-5, 5, 2)
        sa, ea, aa = chains(obstacle[None])
        sb, eb, ab = chains(-robot[None])
        planes = halfplanes(sa, ea, aa, sb, eb, ab, corners=False)
        assert planes[0].shape[1] == len(obstacle) + len(robot)
        lo, hi = clip(*planes, a[None], u[None], np.array([d]))
        s, dist = dense_range(robot, obstacle, a, u, d)
        got = inside([(lo[0], hi[0])] if lo[0] <= hi[0] else [], s)
        assert not np.any((dist <= d) & ~got)
        if got.any():
            worst = max(worst, float(dist[got].max()) - d)
    assert worst <= d * (1 / np.cos(np.radians(22.5)) - 1) + 1e-3


@pytest.mark.parametrize("first", range(5))
def test_collinear_vertices_in_any_position_and_heading(first):
    """A square listed with a vertex in the middle of an edge (and that vertex first or anywhere):
    equal-direction edges may sort either way, the sum must still land in the right place."""
    box = np.array([[0, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]], dtype=float)
    box = np.roll(box, -first, axis=0)
    dented = box.copy()
    dented[np.argmin(np.abs(box[:, 0]) + np.abs(box[:, 1] + 1))] += [0.0, 1e-13]  # nearly reflex
    rng = np.random.default_rng(first)
    small = regular(4, 0.07, np.pi / 4)
    for shape in (box, dented):
        for heading in [0.0, 90.0, 180.0, *rng.uniform(-180, 180, 40)]:
            obstacle = place(shape, np.array([5.0, 5.0, heading]))[0]
            for a in ([4.1, 5.0], [5.0, 5.0], [5.9, 5.0], [5.0, 4.1]):
                a = np.asarray(a)
                inside_now = shapely.Polygon(obstacle).buffer(-0.08).contains(shapely.Point(a))
                got = clip_pair(small, obstacle, a, np.zeros(2), 0.0)
                assert got or not inside_now, (heading, a)
            s, dist = dense_range(small, obstacle, np.array([2.0, 5.0]), np.array([6.0, 0.3]), 0.05)
            ranges = clip_pair(small, obstacle, np.array([2.0, 5.0]), np.array([6.0, 0.3]), 0.05)
            assert not np.any((dist <= 0.05) & ~inside(ranges, s)), heading


@pytest.mark.parametrize("shape", SHAPES, ids=["square", "hexagon", "octagon", "32-gon", "rectangle"])
def test_compacted_half_planes_hold_the_same_region(shape):
    """Dropping zero and repeated faces (a robot among bodies of its own orientation) keeps every point inside and adds none beyond rounding."""
    from swarmplan_cli.geometry import halfplanes

    rng = np.random.default_rng(7)
    poses = np.column_stack([rng.uniform(-50, 50, (20, 2)), np.zeros(20)])
    # one row per pose: the body there against the reflected robot at heading 0, plus one turned body
    bodies = place(shape, poses)
    bodies[-1] = place(shape, np.array([[3.0, -2.0, 17.0]]))[0]
    a, b = chains(bodies), chains(np.repeat(-shape[None], len(poses), axis=0))
    for corners in (False, True):
        full = halfplanes(*a, *b, corners=corners)
        small = halfplanes(*a, *b, corners=corners, compact=True)
        if not corners:  # the rows in the robot's orientation keep one face per edge direction
            real = (small[0] != 0) | (small[1] != 0)
            assert np.all(real[:-1].sum(axis=1) == len(shape)) and real[-1].sum() == 2 * len(shape)
        pts = poses[:, None, :2] + rng.uniform(-1.2, 1.2, (len(poses), 400, 2))

        def margin(planes):
            nx, ny, s = planes
            value = nx[:, None, :] * pts[..., 0:1] + ny[:, None, :] * pts[..., 1:2] - s[:, None, :]
            return np.max(np.where(((nx == 0) & (ny == 0))[:, None, :], -np.inf, value), axis=2)  # zero planes bound nothing

        m_full, m_small = margin(full), margin(small)
        assert np.all(m_small <= m_full + 1e-12)  # no point leaves
        assert np.all(m_small >= m_full - 1e-9)  # and the region grows by rounding at most


def test_a_point_moving_along_a_face_is_on_it():
    """A face parallel to the motion with the point exactly on it (0/0) bounds nothing: the point is inside."""
    from swarmplan_cli.geometry import TOUCH, clip

    nx, ny = np.array([[1.0, -1.0, 0.0, 0.0]]), np.array([[0.0, 0.0, 1.0, -1.0]])
    support = np.array([[1.0, 0.0, 1.0, 0.0]])  # the unit square
    s_lo, s_hi = clip(nx, ny, support, np.array([[0.5, 1.0]]), np.array([[0.2, 0.0]]), np.array([-TOUCH]))
    assert (s_lo[0], s_hi[0]) == (0.0, 1.0)


def test_compiled_halfplanes_are_the_numpy_ones():
    """The compiled Minkowski-sum half-planes equal the numpy build: parallel edges, zero-length edges, wide
    polygons, with and without corner cuts."""
    from swarmplan_cli.geometry import halfplanes
    from swarmplan_cli.geometry.contact import _halfplanes_plain

    rng = np.random.default_rng(4)

    def convex(k, v):
        ang = np.sort(rng.uniform(0, 2 * np.pi, (k, v)), axis=1)
        pts = np.stack([np.cos(ang), np.sin(ang)], -1) * rng.uniform(0.2, 1.0, (k, 1, 1)) + rng.uniform(-3, 3, (k, 1, 2))
        if v >= 4:
            pts[::5, 1] = pts[::5, 0]  # a zero-length edge
        if v == 4:
            pts[::3] = [[0, 0], [1, 0], [1, 1], [0, 1]]  # axis-aligned: parallel to the other square's edges
        return pts

    for k, va, vb in [(400, 3, 4), (400, 4, 4), (200, 8, 8), (100, 4, 32), (0, 3, 4)]:
        a, b = chains(convex(k, va)), chains(convex(k, vb))
        for corners in (True, False):
            got = halfplanes(*a, *b, corners=corners)
            want = _halfplanes_plain(*a, *b, corners)[:3]
            for g, w in zip(got, want):
                assert g.shape == w.shape
                assert np.array_equal(g, w) if va + vb <= 16 else np.allclose(g, w, atol=1e-12)


def test_sum_clip_is_clip_of_the_halfplanes():
    """The fused pass (sums made and clipped row by row, from index arrays, boxes first) finds the contacts
    clip(halfplanes(...)) finds on the gathered rows, with the same ranges, moving and standing still, with
    and without corner cuts, near misses included."""
    from swarmplan_cli.geometry import clip, halfplanes, sum_clip

    rng = np.random.default_rng(9)
    for trial in range(20):
        pa = place(np.array([[-0.3, -0.2], [0.4, -0.1], [0.2, 0.3], [-0.2, 0.25]]),
                   np.column_stack([rng.uniform(-2, 2, (30, 2)), rng.uniform(-180, 180, 30)]))
        pb = place(np.array([[-0.5, -0.05], [0.5, -0.05], [0.5, 0.05], [-0.5, 0.05]]),
                   np.column_stack([np.zeros((7, 2)), rng.uniform(-180, 180, 7)]))
        a_chains, b_chains = chains(pa), chains(pb)
        ia, ib = rng.integers(0, 30, 500), rng.integers(0, 7, 500)
        at = rng.uniform(-3, 3, (500, 2))
        u = rng.uniform(-2, 2, (500, 2))
        d = rng.uniform(0, 0.2, 500) * (rng.random(500) < 0.8) + 2.0 * (rng.random(500) < 0.1)  # some wide
        for corners in (True, False):
            for move in (u, None):
                planes = halfplanes(*(x[ia] for x in a_chains), *(x[ib] for x in b_chains), corners=corners)
                want = clip(*planes, at, move, d)
                got = sum_clip(*a_chains, ia, *b_chains, ib, at, move, d, corners=corners)
                hit = want[0] <= want[1]
                assert np.array_equal(got[0] <= got[1], hit) and 0 < hit.sum() < len(hit)
                assert np.array_equal(got[0][hit], want[0][hit]) and np.array_equal(got[1][hit], want[1][hit])
