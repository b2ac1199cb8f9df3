"""Turns on the spot cut on a shared heading grid, their still pieces swept once (safety/turns.py)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from swarmplan_cli.geometry import Kinematics, move_rows, place
from swarmplan_cli.safety import Body, EdgeSafety, ObstacleSet
from swarmplan_cli.safety import edge_safety as edge_module
from swarmplan_cli.safety.turns import grid_cell, turn_cells
from swarmplan_cli.scenario import Motion, PathMotion

from test_kinematics import cart, cell, planned

VERTS = np.array([[-0.4, -0.2], [0.4, -0.2], [0.4, 0.2], [-0.4, 0.2]])


def test_grid_cell_divides_the_circle_and_keeps_the_sweep():
    for radius, sweep in [(0.45, 0.025), (0.3, 0.05), (1.2, 0.01), (0.05, 1.0)]:
        c = grid_cell(radius, sweep)
        n = 360.0 / c
        assert abs(n - round(n)) < 1e-9
        assert radius * np.radians(c) <= sweep * (1 + 1e-9)
        assert round(n) == 1 or radius * np.radians(360.0 / (round(n) - 1)) > sweep  # the largest such cell
    assert grid_cell(0.0, 0.05) == 360.0


@pytest.mark.parametrize("cell_deg", [3.0, 360.0 / 77, 45.0])
def test_turn_cells_cover_each_turn_within_cells(cell_deg):
    rng = np.random.default_rng(5)
    h0 = np.concatenate([rng.uniform(-400, 400, 200), [0.0, 90.0, 3 * cell_deg, -cell_deg]])
    turn = np.concatenate([rng.uniform(-180, 180, 200), [cell_deg, -90.0, 1e-3, 2.5 * cell_deg]])
    h1 = h0 + turn
    owner, lo, hi, frac0, frac1, cell_of, side = turn_cells(h0, h1, cell_deg)
    assert np.all(hi > lo) and np.all(frac1 > frac0)
    for i in range(len(h0)):
        mine = np.flatnonzero(owner == i)
        a, b = sorted((h0[i], h1[i]))
        assert lo[mine[0]] == a and hi[mine[-1]] == b
        assert np.all(lo[mine[1:]] == hi[mine[:-1]])  # contiguous, in increasing heading
        assert np.all(hi[mine] - lo[mine] <= cell_deg * (1 + 1e-9))
        f = np.sort(np.concatenate([frac0[mine], frac1[mine]]))
        assert f[0] == 0.0 and f[-1] == 1.0
        full = mine[cell_of[mine] >= 0]
        np.testing.assert_allclose(np.mod(lo[full], 360.0), np.mod(cell_of[full] * cell_deg, 360.0), atol=1e-7)
        assert np.all(side[full] == 0) and np.all(side[mine[cell_of[mine] < 0]] > 0)
        start = mine[0] if h1[i] > h0[i] else mine[-1]  # the piece holding h0
        assert side[start] in (1, 3)


def test_grid_pieces_are_no_larger_than_the_even_split():
    """Each grid piece turns at most what the even split's parts of the same turn did (its pad is no larger)."""
    radius, step = 0.45, 0.05
    c = grid_cell(radius, edge_module.TURN_CELL * step)
    rng = np.random.default_rng(8)
    h0, turn = rng.uniform(-180, 180, 500), rng.uniform(-180, 180, 500)
    owner, lo, hi, *_ = turn_cells(h0, h0 + turn, c)
    sweep = radius * np.radians(np.abs(turn))
    parts = np.maximum(1, np.ceil(sweep / step))
    assert np.all(hi - lo <= (np.abs(turn) / parts)[owner] * (1 + 1e-9))


def _world(crossing: bool = True) -> ObstacleSet:
    obstacles = ObstacleSet(40.0, 0.05)
    if crossing:
        rows = np.array([[0.0, 2.0, -1.0, 0.0], [4.0, 2.0, 5.0, 0.0], [8.0, 2.0, -1.0, 0.0]])
        obstacles.add(Body("sweeper", np.array([[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]]),
                           Motion(PathMotion(rows[:, 0], rows[:, 1:4]))))
    return obstacles


def _star():
    """Nodes around a hub at (2, 2): every edge turns at the hub, through cells other edges share."""
    hub = [[2.0, 2.0, 10.0]]
    rim = [[2.0 + 1.2 * np.cos(a), 2.0 + 1.2 * np.sin(a), np.degrees(a) + 70.0] for a in np.linspace(0, 6, 7)]
    nodes = np.array(hub + rim)
    edges = np.array([[0, k] for k in range(1, len(nodes))])
    return nodes, edges


@pytest.mark.parametrize("kin", [Kinematics(1.0, 60.0, True, False, None, None, 0.45),
                                 Kinematics(1.0, 60.0, True, True, 0.8, 120.0, 0.45)])
def test_kept_still_pieces_answer_as_sweeping_each(kin, monkeypatch):
    """The same unsafe departures whether the named pieces are kept or each swept (up to their 2e-9 deg pad)."""
    nodes, edges = _star()
    times = np.ones(len(edges))
    kept = EdgeSafety(_world(), VERTS, nodes, edges, times, 0.05, 0.05, whole=True, kinematics=kin)
    each = EdgeSafety(_world(), VERTS, nodes, edges, times, 0.05, 0.05, whole=True, kinematics=kin)
    ask = each._still.contacts
    monkeypatch.setattr(each._still, "contacts", lambda names, *rest: ask(np.full(len(names), -1), *rest))
    fwd = np.tile([True, False], len(edges))
    es = np.repeat(np.arange(len(edges)), 2)
    windows = [(np.full(len(es), 1.0), np.full(len(es), 3.0)), (np.full(len(es), 0.5), np.full(len(es), 5.0)),
               (np.full(len(es), -np.inf), np.full(len(es), np.inf))]
    for t_lo, t_hi in windows:
        a = kept.unsafe_many(es, fwd, t_lo, t_hi)
        b = each.unsafe_many(es, fwd, t_lo, t_hi)
        for (la, ha), (lb, hb), lo, hi in zip(a, b, t_lo, t_hi):
            clip = lambda x: np.clip(x, lo, hi)  # noqa: E731
            assert len(la) == len(lb)
            np.testing.assert_allclose(clip(la), clip(lb), atol=1e-9)
            np.testing.assert_allclose(clip(ha), clip(hb), atol=1e-9)
    whole = EdgeSafety(_world(), VERTS, nodes, edges, times, 0.05, 0.05, whole=True, kinematics=kin)
    whole.unsafe_many(es, fwd, np.full(len(es), -np.inf), np.full(len(es), np.inf))
    assert whole._still.swept < whole._still.asked  # the hub's cells are swept once for all its edges


@pytest.mark.parametrize("accel", [None, 0.8])
def test_turn_grid_departures_hold_every_meeting(accel):
    """Densely in time: a departure at which the turning robot touches the body is always forbidden."""
    kin = Kinematics(1.0, 45.0, True, False, accel, None if accel is None else 90.0, 0.45)
    nodes, edges = _star()
    es = EdgeSafety(_world(), VERTS, nodes, edges, np.ones(len(edges)), 0.0, 0.05, whole=True, kinematics=kin)
    rows = np.array([[0.0, 2.0, -1.0, 0.0], [4.0, 2.0, 5.0, 0.0], [8.0, 2.0, -1.0, 0.0]])
    sweeper = np.array([[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]])
    met = 0
    for e in range(len(edges)):
        for forward in (True, False):
            i, j = edges[e] if forward else edges[e][::-1]
            ptr, t, poses = move_rows(nodes[[i]], nodes[[j]], kin)
            lo, hi = es.unsafe(e, forward)
            s = np.union1d(np.arange(0.0, t[-1], 0.01), t)
            robot_at = np.column_stack([np.interp(s, t, poses[:, k]) for k in range(3)])
            for dep in np.arange(0.0, 8.0, 0.1):
                at = dep + s
                body_at = np.column_stack([np.interp(at, rows[:, 0], rows[:, k]) for k in (1, 2, 3)])
                a = shapely.polygons(place(VERTS, robot_at))
                b = shapely.polygons(place(sweeper, body_at))
                if np.any(shapely.intersects(a, b)):
                    met += 1
                    assert np.any((lo <= dep + 1e-9) & (dep - 1e-9 <= hi)), (e, forward, dep)
    assert met > 0


def test_differential_plan_through_a_crossing_validates(tmp_path):
    crossing = {"name": "crosser", "shape": {"rectangle": {"width": 0.4, "height": 0.4}}, "motion": {"waypoints": [
        {"t": 0.0, "pose": [4.2, 5.6, 0]}, {"t": 6.0, "pose": [4.2, 0.4, 0]}, {"t": 12.0, "pose": [4.2, 5.6, 0]}]}}
    robot = cart(kinematics="differential", acceleration=1.0, angular_acceleration=180.0)
    _, fleet, _ = planned(cell(robot, dynamic=[crossing]), tmp_path)
    assert fleet.robots[0].solved


def test_a_name_two_kinds_of_piece_share_sweeps_each_on_its_own():
    from swarmplan_cli.safety.turns import StillContacts

    obstacles = _world()
    still = StillContacts(obstacles, VERTS)
    pos = np.array([[2.0, 1.0], [2.0, 1.0], [2.0, 1.0]])
    heading, grow = np.array([0.0, 90.0, 360.0]), np.array([0.05, 0.05, 0.05])
    lo, hi = np.full(3, -np.inf), np.full(3, np.inf)
    got = still.contacts(np.array([7, 7, 7]), pos, heading, grow, lo, hi)
    q, p, _, _ = obstacles.sweeps(VERTS, pos, pos, heading, grow, cache=False)
    t0, _ = obstacles.spans(p)
    for i in range(3):
        np.testing.assert_allclose(np.sort(got[1][got[0] == i]), np.sort(t0[q == i]))
    assert still.swept == 2  # 0 and 360 deg are one piece; 90 deg is swept apart
    again = still.contacts(np.array([7]), pos[:1], np.array([90.0]), grow[:1], lo[:1], hi[:1])
    np.testing.assert_allclose(np.sort(again[1]), np.sort(t0[q == 1]))


def test_still_pieces_asked_over_growing_windows_meet_what_a_sweep_of_each_window_meets():
    from swarmplan_cli.safety.turns import StillContacts

    obstacles = _world()
    still = StillContacts(obstacles, VERTS)
    pos = np.array([[2.0, 1.0], [2.0, 3.0]])
    heading, grow = np.array([10.0, 80.0]), np.array([0.05, 0.05])
    for lo, hi in [(1.0, 2.0), (0.5, 5.0), (3.0, 7.5), (0.0, 8.0)]:
        w_lo, w_hi = np.full(2, lo), np.full(2, hi)
        got = still.contacts(np.array([3, 4]), pos, heading, grow, w_lo, w_hi)
        q, p, _, _ = obstacles.sweeps(VERTS, pos, pos, heading, grow, w_lo, w_hi, cache=False)
        t0, t1 = obstacles.spans(p)
        for i in range(2):
            want = set(zip(t0[q == i].tolist(), t1[q == i].tolist()))
            have = set(zip(got[1][got[0] == i].tolist(), got[2][got[0] == i].tolist()))
            assert want <= have  # every body piece the window's sweep meets (and perhaps a repeat)
            assert all(b >= lo and a <= hi for a, b in have)
