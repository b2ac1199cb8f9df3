"""Exports of a plan that other tools load: CSV samples, and ROS ``nav_msgs/Path`` YAML files.

A plan's trajectory rows ``[t, x, y, theta_deg]`` are resampled at a fixed rate with the plan
format's own semantics (``docs/spec/plan-format.md``): every component moves linearly between
rows (theta numerically, no wrap), the first pose is held before the first row and the last
after the last row. Each robot is sampled at ``0, 1/rate, 2/rate, ...`` up to its last row,
and at its last row's time too when that is off the grid, so the final pose is exact.
"""

from __future__ import annotations

import csv
import io
import math
import re
from pathlib import Path

import numpy as np

from ..util import write_bytes_atomic

__all__ = ["EXPORT_FORMATS", "Samples", "resample_trajectory", "plan_samples", "planned_before", "write_csv",
           "ros_path_yaml", "write_ros_paths"]

#: The formats of ``swarmplan export``: CSV rows, ROS 2 ``nav_msgs/msg/Path`` YAML, ROS 1 ``nav_msgs/Path`` YAML.
EXPORT_FORMATS = ("csv", "ros", "ros1")


class Samples:
    """One robot's resampled trajectory: ``t`` (T,), ``x``, ``y``, ``theta`` (degrees, as in the plan), ``v`` (m/s).

    ``v`` is the planar speed of the plan's segment that starts at or before each
    sample (the row segment the robot is on from that instant), 0 after the last row.
    """

    def __init__(self, name: str, t, x, y, theta, v):
        self.name, self.t, self.x, self.y, self.theta, self.v = name, t, x, y, theta, v


def _rows(trajectory) -> np.ndarray:
    """The ``(K, 4)`` rows of a trajectory, checked: finite numbers, ``t`` non-decreasing, at least one row."""
    try:
        rows = np.asarray(trajectory, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("trajectory rows must be [t, x, y, theta] numbers") from None
    if rows.ndim != 2 or rows.shape[1] != 4 or len(rows) == 0:
        raise ValueError("trajectory must be a non-empty list of [t, x, y, theta] rows")
    if not np.all(np.isfinite(rows)):
        raise ValueError("trajectory has a number that is not finite")
    if np.any(np.diff(rows[:, 0]) < 0):
        raise ValueError("trajectory times decrease")
    return rows


def resample_trajectory(trajectory, rate: float, name: str = "", with_rows: bool = False) -> Samples:
    """Resample trajectory rows at ``rate`` Hz with the plan format's interpolation.

    Parameters
    ----------
    trajectory : sequence of [t, x, y, theta_deg]
        A plan's rows (``t`` non-decreasing).
    rate : float
        Samples per second (> 0).
    name : str
        The robot's name, kept in the result.
    with_rows : bool
        Also sample at every row's time, so that linear interpolation between the
        samples is the plan's motion (a differential robot's corners kept).

    Returns
    -------
    Samples
        Poses at ``k / rate`` for ``k = 0, 1, ...`` up to the last row's time, plus
        that time when it is off the grid (and with ``with_rows`` every row's time);
        linear between rows, held outside them.

    Raises
    ------
    ValueError
        For a rate that is not positive, or rows that are not a trajectory.
    """
    if not (rate > 0 and math.isfinite(rate)):
        raise ValueError(f"rate {rate}: must be a positive number of samples per second")
    rows = _rows(trajectory)
    end = max(float(rows[-1, 0]), 0.0)
    t = np.arange(int(math.floor(end * rate + 1e-9)) + 1) / rate
    if end - t[-1] > 1e-9:
        t = np.append(t, end)
    if with_rows:
        t = np.union1d(t, np.clip(rows[:, 0], 0.0, None))
    x, y, theta = (np.interp(t, rows[:, 0], rows[:, c]) for c in (1, 2, 3))
    v = np.zeros(len(t))
    if len(rows) > 1:
        dt = np.diff(rows[:, 0])
        dist = np.hypot(np.diff(rows[:, 1]), np.diff(rows[:, 2]))
        speed = np.divide(dist, dt, out=np.zeros_like(dist), where=dt > 0)
        seg = np.searchsorted(rows[:, 0], t, side="right") - 1  # the segment each sample starts on
        inside = (seg >= 0) & (seg < len(rows) - 1)
        v[inside] = speed[seg[inside]]
    return Samples(name, t, x, y, theta, v)


def plan_samples(plan: dict, rate: float, with_rows: bool = False) -> tuple[list[Samples], list[str]]:
    """Every solved robot of a plan document resampled at ``rate`` Hz (see :func:`resample_trajectory`), and the
    names of those left out.

    Raises
    ------
    ValueError
        When the document has no ``robots`` list, or a robot has no name or a trajectory that is not one.
    """
    robots = plan.get("robots") if isinstance(plan, dict) else None
    if not isinstance(robots, list):
        raise ValueError("the plan has no 'robots' list")
    out, skipped = [], []
    for k, r in enumerate(robots):
        name = r.get("name") if isinstance(r, dict) else None
        if not isinstance(name, str) or not name:
            raise ValueError(f"robots[{k}] has no name")
        if r.get("solved") is False or not r.get("trajectory"):
            skipped.append(name)
            continue
        try:
            out.append(resample_trajectory(r["trajectory"], rate, name, with_rows))
        except ValueError as exc:
            raise ValueError(f"robot {name}: {exc}") from None
    return out, skipped


def planned_before(plan: dict, name: str) -> list[str] | None:
    """The solved robots planned before ``name`` in the plan's final order (``order.planned``): those that did
    not avoid its start, as only robots planned after a robot see it there. None when the plan gives no order.
    """
    order = plan.get("order") if isinstance(plan, dict) else None
    planned = order.get("planned") if isinstance(order, dict) else None
    if not isinstance(planned, list) or name not in planned:
        return None
    solved = {r.get("name") for r in plan.get("robots", []) if isinstance(r, dict) and r.get("solved")}
    return [n for n in planned[:planned.index(name)] if n in solved]


def write_csv(samples: list[Samples], path) -> Path:
    """One CSV file, header ``robot,t,x,y,theta_deg,v``, one row per robot per sample, robots in plan order.

    Times to the microsecond, positions to the micrometre, headings to 1e-6 degree, speeds to the micrometre per second.
    """
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["robot", "t", "x", "y", "theta_deg", "v"])
    for s in samples:
        for row in zip(s.t, s.x, s.y, s.theta, s.v):
            w.writerow([s.name, *(f"{val:.6f}" for val in row)])
    return write_bytes_atomic(Path(path), buf.getvalue().encode("utf-8"))


def _stamp(t: float, ros1: bool) -> str:
    sec = int(math.floor(t))
    nsec = int(round((t - sec) * 1e9))
    if nsec >= 1_000_000_000:
        sec, nsec = sec + 1, nsec - 1_000_000_000
    return f"{{secs: {sec}, nsecs: {nsec}}}" if ros1 else f"{{sec: {sec}, nanosec: {nsec}}}"


def _header_lines(t: float, seq: int, ros1: bool) -> list[str]:
    """A ``std_msgs/Header``'s fields (frame ``map``), unindented."""
    return ([f"seq: {seq}"] if ros1 else []) + [f"stamp: {_stamp(t, ros1)}", "frame_id: map"]


def ros_path_yaml(s: Samples, ros1: bool = False) -> str:
    """The YAML text of one ``nav_msgs/Path`` (frame ``map``): a ``geometry_msgs/PoseStamped`` per sample.

    Stamps are plan time from 0 (ROS 2 ``sec``/``nanosec``; ROS 1 ``secs``/``nsecs`` and ``seq``);
    orientation is the quaternion of a turn about z by the heading (taken within ±180°, so ``w >= 0``).
    """
    lines = ["header:", *("  " + h for h in _header_lines(0.0, 0, ros1)), "poses:"]
    yaw = np.radians(np.mod(np.asarray(s.theta, dtype=float) + 180.0, 360.0) - 180.0)
    qz, qw = np.sin(yaw / 2), np.cos(yaw / 2)
    for k in range(len(s.t)):
        lines.append("  - header:")
        lines += ["      " + h for h in _header_lines(float(s.t[k]), k, ros1)]
        lines.append("    pose:")
        lines.append(f"      position: {{x: {s.x[k]:.6f}, y: {s.y[k]:.6f}, z: 0.0}}")
        lines.append(f"      orientation: {{x: 0.0, y: 0.0, z: {qz[k]:.9f}, w: {qw[k]:.9f}}}")
    return "\n".join(lines) + "\n"


def _file_name(name: str) -> str:
    """A robot name as a file name: characters other than letters, digits, ``.``, ``_`` and ``-`` become ``_``."""
    safe = re.sub(r"[^A-Za-z0-9._-]", "_", name)
    return safe if safe not in ("", ".", "..") else f"_{safe}"


def write_ros_paths(samples: list[Samples], out_dir, ros1: bool = False) -> list[Path]:
    """One ``<robot>.yaml`` per robot in ``out_dir`` (created when missing): its ``nav_msgs/Path``.

    Raises
    ------
    ValueError
        When two robot names give the same file name.
    """
    out = Path(out_dir)
    names = [_file_name(s.name) for s in samples]
    if len(set(names)) < len(names):
        raise ValueError("two robots' names give the same file name: " + ", ".join(sorted(
            {s.name for s, n in zip(samples, names) if names.count(n) > 1})))
    out.mkdir(parents=True, exist_ok=True)
    return [write_bytes_atomic(out / f"{n}.yaml", ros_path_yaml(s, ros1).encode("utf-8"))
            for s, n in zip(samples, names)]
