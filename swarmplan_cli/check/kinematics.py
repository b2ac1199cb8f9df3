"""A robot's kinematic rules from its rows: the heading of travel of a differential robot, and accelerations.

The rows are interpolated straight in ``(x, y, theta)`` and time, so each
row segment moves at one velocity; the rules below hold at every instant of
that motion exactly when they hold segment by segment.

* ``kinematics: differential``: a segment that translates does not turn, and
  moves along the heading (``reverse: true``: or against it), sideways by no
  more than ``POSE_TOL``.
* ``acceleration`` (``angular_acceleration`` likewise, for the turn rate):
  consecutive segments' velocities (vectors) may differ by at most
  ``a * (dt_i + dt_j) / 2``, the change a profile of acceleration ``a`` makes
  between the middles of the two segments. A segment at rest counts as an
  instant (``dt = 0``), and so do the times before the first row and after
  the last: a robot starts from and comes to rest within the limit.
"""

from __future__ import annotations

import numpy as np

from .findings import _Findings
from .plan_format import _RobotPlan
from .report import Violation
from .tolerances import ANGLE_TOL, POSE_TOL, RATE_ABS_TOL, RATE_REL_TOL

ACCEL_TOL = 1e-6  # relative slack on acceleration limits (rows' rounding over short steps)


def _check_kinematics(rp: _RobotPlan, out: _Findings) -> None:
    """The heading of travel of a differential robot and the acceleration limits, from the rows alone."""
    spec, rows = rp.spec, rp.rows
    if not rp.solved or len(rows) < 2:
        return
    add = out.violations.append
    if getattr(spec, "kinematics", "holonomic") == "differential":
        _check_heading_of_travel(spec, rows, add)
    dt = np.diff(rows[:, 0])
    pos = dt > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        vel = np.where(pos[:, None], np.diff(rows[:, 1:3], axis=0) / np.where(pos, dt, 1.0)[:, None], 0.0)
        turn = np.where(pos, np.diff(rows[:, 3]) / np.where(pos, dt, 1.0), 0.0)
    for limit, v, still, unit, what in (
        (getattr(spec, "acceleration", None), vel, POSE_TOL, "m/s^2", "acceleration"),
        (getattr(spec, "angular_acceleration", None), turn[:, None], ANGLE_TOL, "deg/s^2", "angular acceleration"),
    ):
        if limit is not None:
            _check_changes(spec.name, rows, dt, v, still, float(limit), unit, what, add)


def _check_heading_of_travel(spec, rows: np.ndarray, add) -> None:
    """Each translating segment keeps its heading and moves along it (or against it with ``reverse``)."""
    d = np.diff(rows[:, 1:3], axis=0)
    dist = np.hypot(d[:, 0], d[:, 1])
    moving = dist > POSE_TOL
    h = np.radians(rows[:-1, 3])
    along = d[:, 0] * np.cos(h) + d[:, 1] * np.sin(h)
    side = np.abs(-d[:, 0] * np.sin(h) + d[:, 1] * np.cos(h))
    turns = np.abs(np.diff(rows[:, 3])) > ANGLE_TOL
    backward = along < -POSE_TOL
    bad = moving & (turns | (side > POSE_TOL) | (backward & (not spec.reverse)))
    for k in np.flatnonzero(bad)[:3].tolist():
        why = ("turns while it translates" if turns[k] else f"moves {side[k]:.3g} m sideways" if side[k] > POSE_TOL
               else "drives backward with reverse: false")
        add(Violation(float(rows[k, 0]), spec.name, None, "heading",
                      f"kinematics differential: row {k}->{k + 1} {why} (heading {rows[k, 3]:.6g} deg, direction"
                      f" {np.degrees(np.arctan2(d[k, 1], d[k, 0])):.6g} deg)"))
    if np.count_nonzero(bad) > 3:
        add(Violation(float(rows[np.flatnonzero(bad)[3], 0]), spec.name, None, "heading",
                      f"kinematics differential: {np.count_nonzero(bad) - 3} more row segment(s) not along the heading"))


def _check_changes(name: str, rows: np.ndarray, dt: np.ndarray, v: np.ndarray, still: float, limit: float,
                   unit: str, what: str, add) -> None:
    """Velocity changes between consecutive segments (and rest before and after) within ``limit``."""
    rest = np.linalg.norm(v, axis=1) * dt <= still  # a segment that does not move (a wait, a turn on the spot)
    vv = np.where(rest[:, None], 0.0, v)
    span = np.where(rest, 0.0, dt)
    vv = np.concatenate([np.zeros((1, v.shape[1])), vv, np.zeros((1, v.shape[1]))])
    span = np.concatenate([[0.0], span, [0.0]])
    change = np.linalg.norm(np.diff(vv, axis=0), axis=1)
    room = limit * 0.5 * (span[:-1] + span[1:])
    bad = change > room * (1 + ACCEL_TOL + RATE_REL_TOL) + RATE_ABS_TOL
    idx = np.flatnonzero(bad)
    for k in idx[:3].tolist():
        t = float(rows[min(k, len(rows) - 1), 0])
        need = change[k] / max(0.5 * (span[k] + span[k + 1]), 1e-12)
        add(Violation(t, name, None, "acceleration",
                      f"{what} above the limit {limit:g} {unit}: changes by {change[k]:.6g} at row {k}"
                      f" (about {need:.6g} {unit}{', from or to rest at once' if room[k] == 0 else ''})"))
    if len(idx) > 3:
        add(Violation(float(rows[min(idx[3], len(rows) - 1), 0]), name, None, "acceleration",
                      f"{what} above the limit {limit:g} {unit}: {len(idx) - 3} more change(s) not listed"))
