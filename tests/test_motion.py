import numpy as np
import pytest

from swarmplan_cli.geometry import circumradius, place
from swarmplan_cli.scenario import CircleMotionQ, Motion, PathMotion, ScaleProfile, stationary


def test_waypoints_interpolate_hold_and_no_wrap():
    m = Motion(PathMotion([1.0, 3.0], [[0, 0, 0], [2, 4, 270]]))
    p = m.pose([0.0, 1.0, 2.0, 3.0, 10.0])
    assert p[0] == pytest.approx([0, 0, 0])
    assert p[2] == pytest.approx([1, 2, 135])  # 0 -> 270 turns +270, not -90
    assert p[4] == pytest.approx([2, 4, 270])


def test_waypoints_repeat():
    m = Motion(PathMotion([0.0, 1.0, 2.0], [[0, 0, 0], [1, 0, 0], [0, 0, 0]], repeat=True))
    assert m.pose([2.5])[0] == pytest.approx([0.5, 0, 0])
    assert m.pose([3.25])[0] == pytest.approx([0.75, 0, 0])
    assert m.path.travel(np.array([4.0])) == pytest.approx([4.0])


def test_circle_tangent_and_clockwise():
    c = Motion(CircleMotionQ([5, 5], 2.0, 8.0, phase=0.0))
    p = c.pose([0.0, 2.0])
    assert p[0] == pytest.approx([7, 5, 90])
    assert p[1] == pytest.approx([5, 7, 180])
    cw = Motion(CircleMotionQ([0, 0], 1.0, 4.0, phase=90.0, clockwise=True, heading="fixed", theta=30))
    assert cw.pose([1.0])[0] == pytest.approx([1, 0, 30])


def test_scale_keyframes():
    m = Motion(PathMotion([0.0], [[0, 0, 0]]), ScaleProfile([0.0, 10.0], [[1, 1], [1, 3]]))
    assert m.scales([5.0])[0] == pytest.approx([1, 2])
    assert m.scales([20.0])[0] == pytest.approx([1, 3])


@pytest.mark.parametrize("motion", [
    Motion(CircleMotionQ([5, 5], 1.8, 3.0, phase=17.0)),
    Motion(PathMotion([0, 1, 1.5, 4], [[0, 0, 0], [3, 1, 200], [3, 1, 200], [0, 2, -90]], repeat=False),
           ScaleProfile([0.5, 2.0], [[1, 1], [2.5, 0.5]])),
])
def test_pieces_contain_every_instant(motion):
    """The body at any instant of a piece lies within pad of the piece's midpoint body."""
    import shapely

    verts = np.array([[-0.7, -0.2], [0.7, -0.2], [0.7, 0.2], [-0.7, 0.2]])
    t0, t1, pose, scale, pad, _ = motion.pieces(4.0, 0.1, circumradius(verts))
    assert np.all(t1 > t0) and np.all(np.diff(t0) > 0)
    mids = shapely.polygons(place(verts, pose, scale))
    rng = np.random.default_rng(0)
    for k in range(len(t0)):
        ts = rng.uniform(t0[k], t1[k], 20)
        bodies = shapely.polygons(place(verts, motion.pose(ts), motion.scales(ts)))
        grown = shapely.buffer(mids[k], pad[k] + 1e-9, quad_segs=32)
        # the buffer's chords lie inside the true offset curve; allow that sliver
        assert np.all(shapely.area(shapely.difference(bodies, grown)) < 1e-5)


def test_stationary_is_one_piece():
    t0, t1, _, _, pad, _ = stationary([1, 2, 0]).pieces(40.0, 0.05, 1.0)
    assert t0.tolist() == [0.0] and t1.tolist() == [40.0] and pad.tolist() == [0.0]


@pytest.mark.parametrize("period,horizon", [(3.3, 10.0), (0.7, 12.0), (2.3, 40.0), (6.1, 30.0), (12.7, 90.0), (12.0, 40.0)])
def test_laps_leave_no_instant_uncovered(period, horizon):
    """Pieces of a repeating body follow each other without a gap, and the last one reaches the horizon."""
    for motion in (Motion(CircleMotionQ([5.0, 5.0], 2.0, period)),
                   Motion(PathMotion([0.3, 0.3 + period / 2, 0.3 + period], [[2, 2, 0], [6, 2, 0], [2, 2, 0]], repeat=True)),
                   Motion(PathMotion([2.16, 2.16 + period], [[5, 5, 0], [5, 5, 0]], repeat=True))):
        t0, t1, *_, base = motion.pieces(horizon, 0.1, 0.5)
        assert t0[0] == 0.0 and t1[-1] == horizon
        assert np.array_equal(t1[:-1], t0[1:])


def test_pieces_after_a_body_settles_are_one_still_piece():
    """A path that ends before the horizon is cut up to its end only; the pieces are those of the full grid, merged."""
    from swarmplan_cli.scenario import Motion, PathMotion

    m = Motion(PathMotion([0.0, 2.0, 3.05], [[0, 0, 0], [2, 0, 0], [2, 1, 90]]))
    t0, t1, pose, _scale, pad, _base = m.pieces(500.0, 0.1, 0.3)
    assert t1[-1] == 500.0 and t0[-1] == 3.05 and pad[-1] == 0.0  # one still piece from the last waypoint on
    assert np.all(t1[:-1] - t0[:-1] <= 0.1 + 1e-12) and np.all(t0[1:] == t1[:-1])
    grid = np.linspace(0.0, 500.0, 5001)
    assert set(t0[:-1].tolist()) <= set(grid.tolist()) | {2.0}  # cut where the whole grid cuts
    assert np.allclose(pose[-1], [2, 1, 90])
