"""One robot's plan: a search's timed path over the mission graph made into trajectory rows, stops and switches."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..geometry import move_rows, turn_between
from ..util import Kept

__all__ = ["RobotPlan", "trajectory_rows", "solved_plan", "unsolved_plan"]


@dataclass
class RobotPlan:
    """Result of planning one robot."""

    name: str
    solved: bool
    arrival: float | None
    trajectory: list  # rows [t, x, y, theta_deg]
    reason: str | None = None
    path_length: float = 0.0
    wait_time: float = 0.0
    stats: dict = field(default_factory=dict)
    # (steps, poses, counts, lo, hi): the nodes visited and their safe intervals, as arrays (not compared)
    visits: tuple = field(default=(), compare=False)
    stops: list = field(default_factory=list)  # [{"goal", "arrival_time", "depart_time"}]
    switches: list = field(default_factory=list)  # [(time, leg index)]: end of each stop's dwell
    footprints: list = field(default_factory=list)  # [(from, scenario shape)], filled in by the fleet planner
    planned: str = "priority"  # or "group": by conflict-based search with other robots (planner.fleet)

    @property
    def path_nodes(self) -> list:
        """``(pose, arrival, departure, safe intervals)`` of each node visited (made when asked)."""
        if not self.visits:
            return []
        steps, poses, counts, lo, hi = self.visits
        ends, lo, hi = np.cumsum(counts).tolist(), lo.tolist(), hi.tolist()
        return [(pose, a, d, list(zip(lo[end - n:end], hi[end - n:end])))
                for (_, a, d), pose, end, n in zip(steps, poses.tolist(), ends, counts.tolist())]


POSE_TIE = 1e-9  # m and degrees: consecutive visits this close are one pose held
_MOVES = Kept(limit=4096)  # (from pose, to pose, kinematics) -> a move's inner rows (times, poses), its time, end heading


def _move_inner(row: list, pose: tuple, arrive: float, kin) -> tuple:
    """``(heading at the end, rows strictly inside)`` of the move from ``row`` (its departure) to ``pose`` at ``arrive``.

    The rows are :func:`geometry.move_rows`'s, their times fitted to the search's arrival (equal up to rounding).
    """
    a = np.asarray(row[1:], dtype=float)
    b = np.asarray(pose, dtype=float)
    if np.hypot(*(b[:2] - a[:2])) <= POSE_TIE and abs(turn_between(a[2], b[2])) <= POSE_TIE:
        return a[2] + turn_between(a[2], b[2]), []  # a stop's copy in the next layer, or a wait
    key = (a.tobytes(), b.tobytes(), kin)
    got = _MOVES.get(key)
    if got is None:  # conflict-based search plans one robot's same moves again and again
        _, t, p = move_rows(a[None, :], b[None, :], kin)
        got = (t[1:-1].tolist(), p[1:-1].tolist(), float(t[-1]), float(p[-1, 2]))
        _MOVES.put(key, got)
    t_in, p_in, total, theta = got
    depart = row[0]
    scale = (arrive - depart) / total if total > 0 else 0.0
    inner = [[float(depart + tk * scale), *pk] for tk, pk in zip(t_in, p_in)]
    return theta, inner


def trajectory_rows(poses: np.ndarray, steps: list, start_time: float = 0.0, arrival: float | None = None,
                    kin=None) -> list:
    """Rows ``[t, x, y, theta]`` for a visit list ``(pose index, arrival, departure)``.

    One row per vertex visited plus one at the end of each wait; the heading is
    unwrapped so consecutive rows turn the short way. Holding the last pose
    after ``arrival`` needs no row; the last row is at ``arrival`` (by default
    the last visit's).

    Parameters
    ----------
    poses : ndarray
        ``(n, 3)`` poses ``(x, y, theta_deg)`` of the graph's nodes.
    steps : list
        ``(node, arrival, departure)`` of each visit; the last departure is None.
    start_time : float
        Time of the first row.
    arrival : float, optional
        When the robot is done (the last visit's arrival by default).
    kin : geometry.Kinematics, optional
        A robot's kinematics other than today's: each move's own rows (:func:`geometry.move_rows`) come between
        the rows of the vertices it joins.

    Returns
    -------
    list
        Rows ``[t, x, y, theta_deg]``, times ascending.
    """
    rows = []
    theta = None
    for k, ((node, arrive, depart), (x, y, th)) in enumerate(zip(steps, poses[[s[0] for s in steps]].tolist())):
        if kin is not None and rows:
            theta, inner = _move_inner(rows[-1], (x, y, th), arrive, kin)
            rows.extend(inner)
        else:
            theta = th if theta is None else theta + turn_between(theta, th)  # unwrapped: the short way round
        if rows and all(abs(u - v) <= POSE_TIE for u, v in zip(rows[-1][1:], (x, y, theta))):
            x, y, theta = rows[-1][1:]  # the same pose up to rounding (a stop's copy in the next layer): held exactly
        t_in = start_time if k == 0 else arrive
        if not rows or rows[-1] != [float(t_in), x, y, theta]:
            rows.append([float(t_in), x, y, theta])
        if depart is not None and depart > t_in + 1e-12:
            rows.append([float(depart), x, y, theta])
    # the robot stays at its last pose anyway: a final hold (the last dwell) needs no row, but a wait
    # before the arrival (a release, a wait for the dwell to begin) ends in one
    until = rows[-1][0] if arrival is None else float(arrival)
    while len(rows) > 1 and rows[-1][1:] == rows[-2][1:] and rows[-2][0] >= until - 1e-12:
        rows.pop()
    if rows[-1][0] > until + 1e-12 and rows[-1][1:] == rows[-2][1:]:
        rows[-1][0] = until
    return rows


def solved_plan(name: str, legs: list, layers: list, offsets: np.ndarray, poses: np.ndarray, result,
                stats: dict, kin=None) -> RobotPlan:
    """The plan of a solved search over a mission graph: its rows, stops, footprint switches, length and waits.

    ``layers`` and ``offsets`` are the mission graph's (its layers, their first
    nodes and the parking node's), ``poses`` the poses of all its nodes, ``kin`` the robot's kinematics (None:
    today's model).
    """
    steps = result.steps
    on_path = [u for u, _, _ in steps]
    layer_of = dict(zip(on_path, (np.searchsorted(offsets, on_path, side="right") - 1).tolist()))
    stops, switches, moving = _stops(steps, layer_of, legs, layers)
    visits = (steps, poses[on_path], *result.intervals)
    arrival = stops[-1]["arrival_time"] if stops else float(result.arrival)
    rows = trajectory_rows(poses, steps, arrival=arrival, kin=kin)
    arr = np.asarray(rows)
    length = float(np.sum(np.hypot(np.diff(arr[:, 1]), np.diff(arr[:, 2])))) if len(arr) > 1 else 0.0
    waits = max(0.0, float(result.arrival) - moving - sum(leg.dwell for leg in legs))
    return RobotPlan(name, True, arrival, rows, None, length, waits, stats, visits, stops, switches)


def _stops(steps: list, layer_of: dict, legs: list, layers: list):
    """``(stops, switches, time moving)`` of a path: a step from one layer to the next is a dwell move at a stop.

    The parking node repeats the last stop: its arrival is the end of the last dwell.
    """
    stops, switches, moving = [], [], 0.0
    for (u, a_u, d_u), (v, a_v, _) in zip(steps[:-1], steps[1:]):
        lu, lv = layer_of[u], layer_of[v]
        if lu != lv:  # a dwell move from stop lu
            stops.append({"goal": [float(x) for x in legs[lu].goal], "arrival_time": float(d_u), "depart_time": None})
            switches.append((float(a_v), lu))
        else:
            moving += float(a_v - d_u)
    for k, st in enumerate(stops):
        # it leaves the stop when it departs from the next layer's entry (or never, for the last)
        nxt = [d for (u, a, d) in steps if layer_of[u] == k + 1 and u == layers[k + 1].offset + layers[k + 1].entry] if k + 1 < len(layers) else []
        st["depart_time"] = float(nxt[0]) if nxt and nxt[0] is not None else None
    return stops, switches, moving


def unsolved_plan(name: str, start, legs: list, degrees: list, reason: str, stats: dict) -> RobotPlan:
    """The plan of a robot the search found no path for: it stays at ``start``.

    The reason is the search's, unless a start, stop or goal has no edge to
    the roadmap (``degrees``: the mission graph's ``(start, goal)`` degree of
    each leg), which says more.
    """
    for k, (ds, dg) in enumerate(degrees):
        what = "the goal" if len(legs) == 1 else f"stop {k}"
        if ds == 0:
            reason = "the start cannot be connected to the roadmap" if k == 0 else f"stop {k - 1} cannot be left on the roadmap"
            break
        if dg == 0:
            reason = f"{what} cannot be connected to the roadmap"
            break
    row = [0.0, *(float(v) for v in start)]
    return RobotPlan(name, False, None, [row], reason, stats=stats)
