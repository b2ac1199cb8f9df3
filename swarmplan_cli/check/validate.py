"""An independent checker of ``plan.json`` files against their scenario.

``swarmplan validate SCENARIO PLAN`` reads a plan written by swarmplan or by
any other tool and checks it at densely sampled instants (every ``dt`` on
``[0, horizon]`` plus every trajectory row time): floor bounds, static and
moving obstacles, other robots, speed and turn-rate limits, start, goal,
release, horizon, stops and footprints.

It deliberately shares no collision code with the planner: footprints are
placed here with numpy (rotation and translation of the body vertices) and
tested with plain shapely 2 predicates on the placed polygons, so a mistake in
the planner's own geometry cannot hide itself. Work is vectorized over time:
every robot's footprints at all sampled instants form one shapely array, moving
obstacles one array each. Before exact shapely tests, pairs are sorted out in
numpy: centres farther apart than the sum of the circumradii surely miss,
centres closer than the sum of the inner radii (largest discs about the body
origins inside the polygons) surely touch; samples at which a robot stands
still share one polygon and are tested once.

Between two checked instants, bodies could still meet for less than ``dt``.
Each pair (and each robot with the floor and the static obstacles) is cleared
for an interval when its distances at both ends add up to more than the most
its points can move in it (from the trajectory rows, and the obstacles'
motions); the intervals that are not cleared so are walked by conservative
advancement (steps no longer than the distance over that speed bound), so a
contact between the instants is found and reported too.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely
from pydantic import ValidationError

from ..geometry import shape_vertices
from ..scenario import expand_maps
from ..scenario import from_spec
from ..scenario import Shape

__all__ = [
    "PLAN_FORMAT",
    "MAX_PLAN_BYTES",
    "PlanFormatError",
    "Violation",
    "Note",
    "ValidationReport",
    "load_plan",
    "check_plan_format",
    "validate_plan",
    "format_report",
]

PLAN_FORMAT = "swarmplan-plan/1"
MAX_PLAN_BYTES = 64 * 1024 * 1024

#: positions closer than this (m) count as equal (plans round their numbers)
POSE_TOL = 1e-6
#: headings closer than this (deg) count as equal
ANGLE_TOL = 1e-6
#: times closer than this (s) count as equal
TIME_TOL = 1e-6
#: slack on containment in the floor rectangle (m)
FLOOR_TOL = 1e-9
#: relative and absolute slack on speed and turn-rate limits
RATE_REL_TOL = 1e-6
RATE_ABS_TOL = 1e-9
#: intervals reported per (robot, other, kind) before the rest is summarised
MAX_RUNS = 3
#: refuse to build more placed footprints than this (memory guard)
MAX_FOOTPRINTS = 20_000_000


class PlanFormatError(Exception):
    """The plan is not a readable swarmplan plan.

    ``str()`` is a one-line message naming the place in the plan, e.g.
    ``robots[1].trajectory[3]: t decreases``.
    """


@dataclass(frozen=True)
class Violation:
    """A broken rule: contact, leaving the floor, a speed limit, a wrong pose.

    Parameters
    ----------
    time : float
        First instant (s) of the reported interval.
    robot : str
        The robot at fault (for robot pairs: the one planned later, unless
        only the earlier one was solved); ``"plan"`` for the plan's summary.
    other : str or None
        The other entity involved (obstacle or robot name), if any.
    kind : str
        One of ``floor``, ``static``, ``dynamic``, ``robot``, ``speed``,
        ``start``, ``goal``, ``release``, ``horizon``, ``stop``,
        ``footprint``, ``summary``.
    detail : str
        Human-readable description.
    """

    time: float
    robot: str
    other: str | None
    kind: str
    detail: str


@dataclass(frozen=True)
class Note:
    """Something worth knowing that is not a violation.

    Same fields as :class:`Violation`; ``kind`` is ``dilation`` (entering the
    dilation margin of a static obstacle), ``margin`` (coming within the
    ``margin`` clearance of a moving obstacle or robot) or ``scenario``.
    """

    time: float
    robot: str
    other: str | None
    kind: str
    detail: str


@dataclass
class ValidationReport:
    """Outcome of :func:`validate_plan`.

    Parameters
    ----------
    violations : list of Violation
        Broken rules, sorted by time.
    notes : list of Note
        Observations that do not fail the plan, sorted by time.
    checked_times : int
        Number of distinct instants at which footprints were tested.
    """

    violations: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    checked_times: int = 0

    @property
    def ok(self) -> bool:
        """True when there is no violation (notes do not count)."""
        return not self.violations


# --------------------------------------------------------------------------- reading


def _reject_constant(name):
    raise PlanFormatError(f"{name} is not a JSON number")


def _no_duplicate_keys(pairs):
    out = {}
    for key, value in pairs:
        if key in out:
            raise PlanFormatError(f"duplicate key {key!r}")
        out[key] = value
    return out


def load_plan(path) -> dict:
    """Read a plan file.

    Parameters
    ----------
    path : str or os.PathLike
        A ``plan.json`` file.

    Returns
    -------
    dict
        The parsed JSON object (not yet checked against a scenario; see
        :func:`check_plan_format`).

    Raises
    ------
    PlanFormatError
        The file cannot be read, is larger than 64 MiB, is not UTF-8, is not
        JSON (``NaN``/``Infinity`` and duplicate keys included) or its top
        level is not an object. The message starts with the path.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            size = os.fstat(fh.fileno()).st_size
            if size > MAX_PLAN_BYTES:
                raise PlanFormatError(f"{path}: file is {size} bytes, larger than the 64 MiB limit")
            raw = fh.read(MAX_PLAN_BYTES + 1)
    except PlanFormatError:
        raise
    except OSError as exc:
        raise PlanFormatError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if len(raw) > MAX_PLAN_BYTES:
        raise PlanFormatError(f"{path}: file is larger than the 64 MiB limit")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise PlanFormatError(f"{path}: not UTF-8 (byte {exc.start})") from None
    try:
        data = json.loads(text, parse_constant=_reject_constant, object_pairs_hook=_no_duplicate_keys)
    except PlanFormatError as exc:
        raise PlanFormatError(f"{path}: {exc}") from None
    except json.JSONDecodeError as exc:
        raise PlanFormatError(f"{path}: line {exc.lineno} column {exc.colno}: {exc.msg}") from None
    except RecursionError:
        raise PlanFormatError(f"{path}: nested too deeply") from None
    if not isinstance(data, dict):
        raise PlanFormatError(f"{path}: the top level must be a JSON object, not {_type_name(data)}")
    return data


def _type_name(value) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


def _number(value, where: str, *, nullable: bool = False) -> float | None:
    if value is None and nullable:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        want = "a number or null" if nullable else "a number"
        raise PlanFormatError(f"{where}: must be {want}, not {_type_name(value)}")
    try:
        out = float(value)
    except OverflowError:
        out = math.inf
    if not math.isfinite(out):
        raise PlanFormatError(f"{where}: must be a finite number")
    return out


def _get(obj: dict, key: str, where: str):
    if key not in obj:
        raise PlanFormatError(f"{where}: missing key {key!r}")
    return obj[key]


@dataclass
class _RobotPlan:
    """One robot's entry, parsed and type-checked."""

    index: int  # position in the plan (planning order)
    spec: object  # scenario Robot
    solved: bool
    arrival: float | None
    rows: np.ndarray  # (K, 4)
    footprints: list  # [(from, Shape)]
    stops: list | None  # [(arrival_time or None)] or None


def _parse_shape(value, where: str) -> Shape:
    if not isinstance(value, dict):
        raise PlanFormatError(f"{where}: must be a shape object, not {_type_name(value)}")
    try:
        shape = Shape.model_validate(value)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in err.get("loc", ()))
        raise PlanFormatError(f"{where}{loc}: {err.get('msg', 'invalid shape')}") from None
    verts = shape_vertices(shape)
    if len(np.unique(verts, axis=0)) != len(verts):
        raise PlanFormatError(f"{where}: polygon repeats a point")
    poly = shapely.polygons(verts)
    if not shapely.is_valid(poly):
        raise PlanFormatError(f"{where}: polygon crosses itself")
    if shapely.area(poly) <= 1e-12:
        raise PlanFormatError(f"{where}: polygon has zero area")
    return shape


def _parse_trajectory(value, where: str) -> np.ndarray:
    if not isinstance(value, list):
        raise PlanFormatError(f"{where}: must be a list of [t, x, y, theta] rows, not {_type_name(value)}")
    if not value:
        raise PlanFormatError(f"{where}: must have at least one row")
    rows = np.empty((len(value), 4), dtype=float)
    for k, row in enumerate(value):
        rw = f"{where}[{k}]"
        if not isinstance(row, list) or len(row) != 4:
            raise PlanFormatError(f"{rw}: must be a row [t, x, y, theta] of 4 numbers")
        for c, name in enumerate(("t", "x", "y", "theta")):
            rows[k, c] = _number(row[c], f"{rw}: {name}")
        if k and rows[k, 0] < rows[k - 1, 0]:
            raise PlanFormatError(f"{rw}: t decreases ({rows[k, 0]:g} after {rows[k - 1, 0]:g})")
    return rows


def _parse_plan(plan, scenario) -> list[_RobotPlan]:
    if not isinstance(plan, dict):
        raise PlanFormatError(f"plan: must be a JSON object, not {_type_name(plan)}")
    fmt = _get(plan, "format", "plan")
    if fmt != PLAN_FORMAT:
        raise PlanFormatError(f"format: expected {PLAN_FORMAT!r}, got {fmt!r}")
    if "solved" in plan and not isinstance(plan["solved"], bool):
        raise PlanFormatError(f"solved: must be true or false, not {_type_name(plan['solved'])}")
    for key in ("makespan", "sum_of_arrival_times"):
        if key in plan:
            _number(plan[key], key, nullable=True)
    robots = _get(plan, "robots", "plan")
    if not isinstance(robots, list):
        raise PlanFormatError(f"robots: must be a list, not {_type_name(robots)}")
    by_name = {r.name: r for r in scenario.robots}
    seen: dict[str, int] = {}
    out = []
    for i, entry in enumerate(robots):
        where = f"robots[{i}]"
        if not isinstance(entry, dict):
            raise PlanFormatError(f"{where}: must be an object, not {_type_name(entry)}")
        name = _get(entry, "name", where)
        if not isinstance(name, str):
            raise PlanFormatError(f"{where}.name: must be a string, not {_type_name(name)}")
        if name not in by_name:
            raise PlanFormatError(f"{where}.name: robot {name!r} is not in the scenario")
        if name in seen:
            raise PlanFormatError(f"{where}.name: robot {name!r} already appears at robots[{seen[name]}]")
        seen[name] = i
        spec = by_name[name]
        solved = _get(entry, "solved", where)
        if not isinstance(solved, bool):
            raise PlanFormatError(f"{where}.solved: must be true or false, not {_type_name(solved)}")
        arrival = _number(_get(entry, "arrival_time", where), f"{where}.arrival_time", nullable=True)
        if solved and arrival is None:
            raise PlanFormatError(f"{where}.arrival_time: a solved robot needs a number")
        rows = _parse_trajectory(_get(entry, "trajectory", where), f"{where}.trajectory")

        footprints = []
        if entry.get("footprints") is not None:
            fps = entry["footprints"]
            if not isinstance(fps, list):
                raise PlanFormatError(f"{where}.footprints: must be a list, not {_type_name(fps)}")
            for k, fp in enumerate(fps):
                fw = f"{where}.footprints[{k}]"
                if not isinstance(fp, dict):
                    raise PlanFormatError(f"{fw}: must be an object with from and shape")
                start = _number(_get(fp, "from", fw), f"{fw}.from")
                if footprints and start < footprints[-1][0]:
                    raise PlanFormatError(f"{fw}.from: decreases ({start:g} after {footprints[-1][0]:g})")
                footprints.append((start, _parse_shape(_get(fp, "shape", fw), f"{fw}.shape")))

        stops = None
        if entry.get("stops") is not None:
            raw = entry["stops"]
            if not isinstance(raw, list):
                raise PlanFormatError(f"{where}.stops: must be a list, not {_type_name(raw)}")
            stops = []
            for k, st in enumerate(raw):
                sw = f"{where}.stops[{k}]"
                if not isinstance(st, dict):
                    raise PlanFormatError(f"{sw}: must be an object")
                stops.append(_number(st.get("arrival_time"), f"{sw}.arrival_time", nullable=True))
                if "depart_time" in st:
                    _number(st["depart_time"], f"{sw}.depart_time", nullable=True)
        out.append(_RobotPlan(i, spec, solved, arrival, rows, footprints, stops))
    missing = [r.name for r in scenario.robots if r.name not in seen]
    if missing:
        raise PlanFormatError(f"robots: scenario robot {missing[0]!r} is missing from the plan")
    return out


def check_plan_format(plan: dict, scenario) -> None:
    """Check that a parsed plan is a readable swarmplan plan for ``scenario``.

    Parameters
    ----------
    plan : dict
        Parsed ``plan.json`` (e.g. from :func:`load_plan`).
    scenario : swarmplan_cli.scenario.Scenario
        The scenario the plan claims to solve.

    Raises
    ------
    PlanFormatError
        Wrong ``format``, missing keys, wrong types, non-finite numbers,
        decreasing ``t`` in a trajectory or ``from`` in ``footprints``, bad
        footprint shapes, robot names that are unknown, repeated or missing.
        Semantic problems (collisions, poses, speeds) are not format errors;
        :func:`validate_plan` reports them.
    """
    _parse_plan(plan, scenario)


# --------------------------------------------------------------------------- geometry helpers


def _place(verts: np.ndarray, poses: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
    """``(T, N, 2)`` vertices of a body polygon at ``(T, 3)`` poses (degrees), scaled first."""
    th = np.radians(poses[:, 2])[:, None]
    c, s = np.cos(th), np.sin(th)
    bx = np.broadcast_to(verts[None, :, 0], (len(poses), len(verts)))
    by = np.broadcast_to(verts[None, :, 1], (len(poses), len(verts)))
    if scale is not None:
        bx = bx * scale[:, 0:1]
        by = by * scale[:, 1:2]
    x = poses[:, 0:1] + c * bx - s * by
    y = poses[:, 1:2] + s * bx + c * by
    return np.stack([x, y], axis=-1)


def _angle_diff(a, b):
    """Smallest absolute difference between headings, degrees (poses equal modulo 360)."""
    d = np.mod(np.asarray(a, dtype=float) - np.asarray(b, dtype=float), 360.0)
    return np.minimum(d, 360.0 - d)


def _same_pose(p, q) -> bool:
    return bool(math.hypot(p[0] - q[0], p[1] - q[1]) <= POSE_TOL and _angle_diff(p[2], q[2]) <= ANGLE_TOL)


def _fmt_pose(p) -> str:
    return f"({p[0]:.3f}, {p[1]:.3f}, {p[2]:.1f}°)"


def _interp_rows(rows: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Piecewise-linear pose at ``times`` from trajectory rows, held outside them."""
    return np.stack([np.interp(times, rows[:, 0], rows[:, c]) for c in (1, 2, 3)], axis=-1)


def _inner_radius(verts: np.ndarray) -> float:
    """Radius of the largest disc about the body origin inside the polygon (0 if the origin is outside).

    Two bodies whose such discs overlap surely collide: a cheap sure-hit test in numpy.
    """
    poly = shapely.polygons(verts)
    if not shapely.contains_xy(poly, 0.0, 0.0):
        return 0.0
    return float(shapely.distance(shapely.points(0.0, 0.0), shapely.get_exterior_ring(poly)))


def _same_shape(a, b) -> bool:
    if a.area == 0 or b.area == 0:
        return False
    return float(shapely.area(shapely.symmetric_difference(a, b))) <= 1e-9 * max(a.area, b.area, 1.0)


# --------------------------------------------------------------------------- collecting findings


def _first_per_sample(parts):
    """Concatenate ``(sample indices, values)`` parts; sorted indices, the first value found for each."""
    idx = np.concatenate([p[0] for p in parts])
    val = np.concatenate([p[1] for p in parts])
    order = np.argsort(idx, kind="stable")
    idx, first = np.unique(idx[order], return_index=True)
    return idx, val[order][first]


class _Findings:
    """Hits keyed by (kind, robot, other, label), collapsed into intervals at the end."""

    def __init__(self, times: np.ndarray):
        self.times = times
        self.collisions: dict = {}  # key -> list of (idx, geoms_a, index_a, geoms_b, index_b)
        self.valued: dict = {}  # key -> list of (idx, value), value to maximise
        self.closeness: dict = {}  # key -> (limit, [(idx, distance)])
        self.violations: list[Violation] = []
        self.notes: list[Note] = []

    def collision(self, kind, robot, other, idx, a, ia, b, ib):
        """Contact at samples ``idx``; the polygons are ``a[ia]`` and ``b[ib]`` (gathered lazily)."""
        if len(idx):
            self.collisions.setdefault((kind, robot, other), []).append((idx, a, ia, b, ib))

    def valued_hit(self, kind, robot, other, idx, value, what):
        if len(idx):
            self.valued.setdefault((kind, robot, other, what), []).append((idx, value))

    def close(self, kind, robot, other, idx, dist, limit):
        if len(idx):
            self.closeness.setdefault((kind, robot, other, limit), []).append((idx, dist))

    # ---- collapsing

    @staticmethod
    def _runs(idx: np.ndarray):
        breaks = np.flatnonzero(np.diff(idx) > 1)
        starts = np.concatenate([[0], breaks + 1])
        ends = np.concatenate([breaks, [len(idx) - 1]])
        return list(zip(starts.tolist(), ends.tolist()))

    def _span(self, idx, lo, hi) -> str:
        t0, t1 = self.times[idx[lo]], self.times[idx[hi]]
        n = hi - lo + 1
        if n == 1:
            return f"at t={t0:.3f}"
        return f"from t={t0:.3f} to {t1:.3f}, {n} samples"

    def _emit_runs(self, kind, robot, other, idx, describe):
        runs = self._runs(idx)
        for r, (lo, hi) in enumerate(runs[:MAX_RUNS]):
            detail = describe(lo, hi) + " " + self._span(idx, lo, hi)
            if r == MAX_RUNS - 1 and len(runs) > MAX_RUNS:
                rest = runs[MAX_RUNS:]
                n_rest = sum(h - l + 1 for l, h in rest)
                detail += (
                    f"; {len(rest)} more interval(s), {n_rest} samples,"
                    f" until t={self.times[idx[rest[-1][1]]]:.3f}"
                )
            self.violations.append(Violation(float(self.times[idx[lo]]), robot, other, kind, detail))

    def finish(self):
        for (kind, robot, other), parts in self.collisions.items():
            idx = np.concatenate([p[0] for p in parts])
            a = np.concatenate([p[1][p[2]] if len(parts) > 1 else p[2] for p in parts])
            b = np.concatenate([p[3][p[4]] if len(parts) > 1 else p[4] for p in parts])
            src_a, src_b = (parts[0][1], parts[0][3]) if len(parts) == 1 else (None, None)
            idx, first = np.unique(idx, return_index=True)
            a, b = a[first], b[first]

            def describe(lo, hi, a=a, b=b, src_a=src_a, src_b=src_b):
                # overlap area at up to 16 spread instants of the run, each distinct pair once
                sel = np.unique(np.linspace(lo, hi, min(hi - lo + 1, 16)).round().astype(int))
                ga = a[sel] if src_a is None else src_a[a[sel]]
                gb = b[sel] if src_b is None else src_b[b[sel]]
                ids = np.array([(id(x), id(y)) for x, y in zip(ga, gb)])
                keep = np.unique(ids, axis=0, return_index=True)[1]
                area = float(np.max(shapely.area(shapely.intersection(ga[keep], gb[keep]))))
                if area > 1e-12:
                    return f"overlaps (sampled overlap area up to {area:.4g} m²)"
                return "touches"

            self._emit_runs(kind, robot, other, idx, describe)

        for (kind, robot, other, what), parts in self.valued.items():
            idx, val = _first_per_sample(parts)

            def describe(lo, hi, val=val, what=what):
                return what.format(float(np.max(val[lo : hi + 1])))

            self._emit_runs(kind, robot, other, idx, describe)

        for (kind, robot, other, limit), parts in self.closeness.items():
            idx, dist = _first_per_sample(parts)
            k = int(np.argmin(dist))
            runs = self._runs(idx)
            lo, hi = runs[0]
            t_deep = float(self.times[idx[k]])
            what = "dilation margin" if kind == "dilation" else "margin"
            where = (
                self._span(idx, lo, hi)
                if len(runs) == 1
                else f"{len(runs)} intervals, {len(idx)} samples, first {self._span(idx, lo, hi)}"
            )
            detail = (
                f"enters the {limit:.3f} m {what}: deepest intrusion {limit - dist[k]:.4f} m"
                f" at t={t_deep:.3f} (clearance {dist[k]:.4f} m); {where}"
            )
            self.notes.append(Note(t_deep, robot, other, kind, detail))

        self.violations.sort(key=lambda v: (v.time, v.robot, v.kind, v.other or ""))
        self.notes.sort(key=lambda v: (v.time, v.robot, v.kind, v.other or ""))


# --------------------------------------------------------------------------- per-robot rules on rows


def _final_goal(spec):
    return spec.legs[-1].goal if spec.legs else spec.goal


def _check_rows(rp: _RobotPlan, scenario, out: _Findings) -> None:
    """Start, goal, release, horizon and speed rules, from the trajectory rows alone."""
    spec, rows, name = rp.spec, rp.rows, rp.spec.name
    add = out.violations.append

    if abs(rows[0, 0]) > TIME_TOL:
        add(Violation(float(rows[0, 0]), name, None, "start", f"first trajectory row is at t={rows[0, 0]:.6g}, not 0"))
    if not _same_pose(rows[0, 1:], spec.start):
        add(
            Violation(
                float(rows[0, 0]), name, None, "start",
                f"first row is at {_fmt_pose(rows[0, 1:])}, the start is {_fmt_pose(spec.start)}",
            )
        )

    if not rp.solved:
        far = [k for k in range(len(rows)) if not _same_pose(rows[k, 1:], spec.start)]
        if far:
            k = far[0]
            add(
                Violation(
                    float(rows[k, 0]), name, None, "start",
                    f"unsolved robot's trajectory leaves its start (row {k} at {_fmt_pose(rows[k, 1:])});"
                    " it is checked at its start",
                )
            )
        return

    goal = _final_goal(spec)
    if not _same_pose(rows[-1, 1:], goal):
        add(
            Violation(
                float(rows[-1, 0]), name, None, "goal",
                f"last row is at {_fmt_pose(rows[-1, 1:])}, the goal is {_fmt_pose(goal)}",
            )
        )
    if abs(rows[-1, 0] - rp.arrival) > TIME_TOL:
        add(
            Violation(
                float(rows[-1, 0]), name, None, "goal",
                f"last row is at t={rows[-1, 0]:.6g} but arrival_time is {rp.arrival:.6g}",
            )
        )
    end = max(rp.arrival, float(rows[-1, 0]))
    if end > scenario.time.horizon + TIME_TOL:
        detail = f"arrives at t={end:.3f}, after the horizon {scenario.time.horizon:g}"
        add(Violation(end, name, None, "horizon", detail))

    # release: the pose must stay at the first row's until the release time
    moved = np.flatnonzero(
        (np.hypot(rows[:, 1] - rows[0, 1], rows[:, 2] - rows[0, 2]) > POSE_TOL)
        | (np.abs(rows[:, 3] - rows[0, 3]) > ANGLE_TOL)
    )
    if len(moved):
        depart = float(rows[moved[0] - 1, 0])
        if depart < spec.release - TIME_TOL:
            add(
                Violation(
                    depart, name, None, "release",
                    f"starts moving at t={depart:.3f}, before its release at t={spec.release:g}",
                )
            )

    if len(rows) < 2:
        return
    seg_dt = np.diff(rows[:, 0])
    dist = np.hypot(np.diff(rows[:, 1]), np.diff(rows[:, 2]))
    turn = np.abs(np.diff(rows[:, 3]))
    seg_t = rows[:-1, 0]

    def report(mask, label, values, unit):
        idx = np.flatnonzero(mask)
        if not len(idx):
            return
        for lo, hi in _Findings._runs(idx)[:MAX_RUNS]:
            a, b = idx[lo], idx[hi] + 1
            vmax = float(np.max(values[idx[lo : hi + 1]]))
            rng = f"row {a}->{b}" if hi == lo else f"rows {a}->{b}"
            add(
                Violation(
                    float(seg_t[a]), name, None, "speed",
                    f"{label} {vmax:.6g}{unit} ({rng}, t={seg_t[a]:.3f} to {rows[b, 0]:.3f})",
                )
            )
        n_runs = len(_Findings._runs(idx))
        if n_runs > MAX_RUNS:
            detail = f"{label}: {n_runs - MAX_RUNS} more stretch(es) not listed"
            add(Violation(float(seg_t[idx[-1]]), name, None, "speed", detail))

    jump = (seg_dt <= 0) & ((dist > POSE_TOL) | (turn > ANGLE_TOL))
    report(jump, "moves in zero time (rows with equal t), by up to", np.maximum(dist, turn), " m or °")
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.where(seg_dt > 0, dist / np.where(seg_dt > 0, seg_dt, 1.0), 0.0)
        w = np.where(seg_dt > 0, turn / np.where(seg_dt > 0, seg_dt, 1.0), 0.0)
    vlim = spec.speed * (1 + RATE_REL_TOL) + RATE_ABS_TOL
    report(v > vlim, f"speed above the limit {spec.speed:g} m/s: up to", v, " m/s")
    if spec.rotation:
        wlim = spec.turn_rate * (1 + RATE_REL_TOL) + RATE_ABS_TOL
        report(w > wlim, f"turn rate above the limit {spec.turn_rate:g} deg/s: up to", w, " deg/s")
    else:
        report(turn > ANGLE_TOL, "heading changes with rotation false, by up to", turn, "°")


def _visit_stops(rp: _RobotPlan):
    """For each leg: (arrival, honoured, problem). Stops after a missed one are not searched."""
    spec, rows = rp.spec, rp.rows
    out = []
    if not spec.legs or not rp.solved:
        return out
    earliest = float(rows[0, 0])
    use_plan = rp.stops is not None and len(rp.stops) == len(spec.legs)
    for k, leg in enumerate(spec.legs):
        arrival = None
        if use_plan and rp.stops[k] is not None:
            arrival = rp.stops[k]
            here = _interp_rows(rows, np.array([arrival]))[0]
            if arrival < earliest - TIME_TOL or not _same_pose(here, leg.goal):
                out.append((arrival, False, f"is at {_fmt_pose(here)} at the stop's arrival_time t={arrival:.3f},"
                            f" not at stop {k} {_fmt_pose(leg.goal)}"))
                return out
        else:
            at = [
                j for j in range(len(rows))
                if rows[j, 0] >= earliest - TIME_TOL and _same_pose(rows[j, 1:], leg.goal)
            ]
            if not at:
                out.append((earliest, False, f"never reaches stop {k} {_fmt_pose(leg.goal)}"))
                return out
            arrival = float(rows[at[0], 0])
        end = arrival + leg.dwell
        window = rows[(rows[:, 0] > arrival) & (rows[:, 0] < end)]
        poses = np.vstack([window[:, 1:], _interp_rows(rows, np.array([end]))])
        left = [p for p in poses if not _same_pose(p, leg.goal)]
        if left:
            out.append((arrival, False, f"leaves stop {k} {_fmt_pose(leg.goal)} before its {leg.dwell:g} s dwell ends"
                        f" (arrived t={arrival:.3f})"))
            return out
        out.append((arrival, True, None))
        earliest = end
    return out


def _check_stops(rp: _RobotPlan, out: _Findings) -> list[float]:
    """Report missed stops and return the footprint switch times (end of each honoured dwell)."""
    switches = []
    for k, (arrival, ok, problem) in enumerate(_visit_stops(rp)):
        if not ok:
            out.violations.append(Violation(float(arrival), rp.spec.name, None, "stop", problem))
            break
        switches.append(arrival + rp.spec.legs[k].dwell)
    return switches


def _expected_footprints(spec, switches: list) -> list:
    """``[(from, shape)]`` the scenario prescribes, given the end times of the honoured dwells."""
    out, shape = [], spec.shape
    for leg, t in zip(spec.legs or [], switches):
        shape = leg.shape if leg.shape is not None else shape
        out.append((t, shape))
    return out


def _check_footprints(rp: _RobotPlan, shapes: list, which: np.ndarray, switches: list, times, out: _Findings):
    """The declared footprint must be the scenario's: the robot shape, then each stop's from the end of its dwell."""
    spec = rp.spec
    expected = [spec.shape]
    for leg in spec.legs or []:
        expected.append(leg.shape if leg.shape is not None else expected[-1])
    body = lambda sh: shapely.polygons(shape_vertices(sh))  # noqa: E731
    have = [body(s) for s in shapes]
    want = [body(s) for s in expected]
    match = np.array([[_same_shape(h, w) for w in want] for h in have], dtype=bool)
    if match.all():
        return
    sw = np.asarray(switches, dtype=float)
    e_lo = np.searchsorted(sw, times - TIME_TOL, side="right")
    e_hi = np.searchsorted(sw, times + TIME_TOL, side="right")
    bad = np.flatnonzero(~(match[which, e_lo] | match[which, e_hi]))
    what = "declared footprint is not the one the scenario gives (robot shape, then each stop's after its dwell)"
    out.valued_hit("footprint", spec.name, None, bad, np.zeros(len(bad)), what)


def _check_summary(plan: dict, plans: list[_RobotPlan], out: _Findings) -> None:
    """Top-level ``solved``, ``makespan`` and ``sum_of_arrival_times`` against the robots' entries."""
    all_solved = all(rp.solved for rp in plans)
    add = out.violations.append
    if "solved" in plan and plan["solved"] != all_solved:
        add(Violation(0.0, "plan", None, "summary",
                      f"solved is {str(plan['solved']).lower()} but"
                      f" {'every' if all_solved else 'not every'} robot is solved"))
    arrivals = [rp.arrival for rp in plans]
    for key, value in (("makespan", max(arrivals) if all_solved else None),
                       ("sum_of_arrival_times", math.fsum(arrivals) if all_solved else None)):
        if key not in plan:
            continue
        got = plan[key]
        if value is None:
            if got is not None:
                detail = f"{key} is {got:g} but should be null (a robot is unsolved)"
                add(Violation(0.0, "plan", None, "summary", detail))
        elif got is None or abs(got - value) > 1e-6 * (1.0 + abs(value)):
            add(Violation(0.0, "plan", None, "summary",
                          f"{key} is {'null' if got is None else f'{got:g}'},"
                          f" the robots' arrival times give {value:g}"))


# --------------------------------------------------------------------------- the checker


def _sample_times(scenario, plans: list[_RobotPlan], dt: float) -> np.ndarray:
    """Every ``dt`` on ``[0, horizon]`` (on to the last row if it is later and affordable), plus event times."""
    rows_t = np.concatenate([rp.rows[:, 0] for rp in plans])
    horizon = float(scenario.time.horizon)
    budget = MAX_FOOTPRINTS // max(len(plans), 1) - len(rows_t)
    t_end = max(horizon, float(rows_t.max()))
    n = max(int(math.ceil(t_end / dt - 1e-9)), 1)
    if n >= budget:
        t_end = horizon
        n = max(int(math.ceil(t_end / dt - 1e-9)), 1)
        if n >= budget:
            raise ValueError(f"{n} instants x {len(plans)} robots is too many footprints to check; use a larger dt")
    parts = [np.linspace(0.0, t_end, n + 1), rows_t]
    parts += [np.array([fp[0] for fp in rp.footprints]) for rp in plans if rp.footprints]
    parts.append(np.array([rp.spec.release for rp in plans]))
    for ob in scenario.dynamic_obstacles:
        parts.append(from_spec(ob.motion, ob.scale).knots(0.0, t_end))
    t = np.unique(np.concatenate(parts))
    return t[t >= 0.0]


def validate_plan(scenario, plan: dict, *, dt: float = 0.01) -> ValidationReport:
    """Check a plan against its scenario at densely sampled instants.

    Parameters
    ----------
    scenario : swarmplan_cli.scenario.Scenario
        The scenario.
    plan : dict
        Parsed ``plan.json``; its format is checked first.
    dt : float, optional
        Sampling step (s) on ``[0, horizon]``; every trajectory row time,
        footprint change, release time and obstacle knot is sampled as well.

    Returns
    -------
    ValidationReport
        Violations (kinds ``floor``, ``static``, ``dynamic``, ``robot``,
        ``speed``, ``start``, ``goal``, ``release``, ``horizon``, ``stop``,
        ``footprint``, ``summary``) and notes (``dilation``, ``margin``,
        ``scenario``). Contact counts: touching an obstacle or another robot is
        a violation; touching the floor's boundary from inside is not.

    Raises
    ------
    PlanFormatError
        The plan is not a readable plan for this scenario.
    ValueError
        ``dt`` is not a positive number, or the sampling would need too many
        footprints.
    """
    scenario = expand_maps(scenario)  # map cells become plain rectangle obstacles
    plans = _parse_plan(plan, scenario)
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive number, got {dt!r}")
    times = _sample_times(scenario, plans, float(dt))
    T, R = len(times), len(plans)
    out = _Findings(times)
    margin = float(scenario.planner.margin)
    dilation = float(scenario.planner.dilation)
    names = [rp.spec.name for rp in plans]

    _check_summary(plan, plans, out)
    sc_name = plan.get("scenario", {}).get("name") if isinstance(plan.get("scenario"), dict) else None
    if isinstance(sc_name, str) and sc_name != scenario.name:
        detail = f"plan is for scenario {sc_name!r}, validating against {scenario.name!r}"
        out.notes.append(Note(0.0, "plan", None, "scenario", detail))

    # ---- robots at every instant: poses, footprints, circumradii
    # Consecutive samples at which a robot keeps its pose and footprint share one polygon
    # object; ``rep`` maps every flat index (robot * T + sample) to the first sample of its
    # run, so exact tests of parked robots are done once per run and not once per sample.
    pos = np.empty((R, T, 2))
    movers: list[_Mover] = []  # each robot's footprints at any instant, for the check between the instants
    rad = np.empty((R, T))  # circumradius about the body origin (sure-miss filter)
    inr = np.empty((R, T))  # inner radius about the body origin (sure-hit filter)
    flat = np.empty(R * T, dtype=object)
    rep = np.empty(R * T, dtype=np.int64)
    W, H = float(scenario.floor.width), float(scenario.floor.height)
    for r, rp in enumerate(plans):
        _check_rows(rp, scenario, out)
        switches = _check_stops(rp, out)
        if rp.solved:
            poses = _interp_rows(rp.rows, times)
        else:
            poses = np.broadcast_to(np.asarray(rp.spec.start, dtype=float), (T, 3))
        pos[r] = poses[:, :2]

        # footprint in force: the plan's declaration (scenario shape before its first entry);
        # a robot with legs whose plan declares none gets the scenario's sequence, and a violation
        declared = rp.footprints
        if not declared and rp.spec.legs and switches:
            out.violations.append(
                Violation(0.0, rp.spec.name, None, "footprint",
                          "the plan lists no footprints for a robot with legs; checked with the scenario's")
            )
            declared = _expected_footprints(rp.spec, switches)
        shapes = [rp.spec.shape] + [s for _, s in declared]
        froms = np.array([fp[0] for fp in declared])
        which = np.searchsorted(froms, times, side="right") if len(froms) else np.zeros(T, dtype=int)
        same = np.all(poses[1:] == poses[:-1], axis=1) & (which[1:] == which[:-1])
        run_id = np.concatenate([[0], np.cumsum(~same)])
        starts = np.concatenate([[0], np.flatnonzero(~same) + 1])
        rep[r * T : (r + 1) * T] = r * T + starts[run_id]
        polys = np.empty(len(starts), dtype=object)
        excess_u = np.empty(len(starts))
        for k in np.unique(which):
            sel = np.flatnonzero(which[starts] == k)
            verts = shape_vertices(shapes[k])
            placed = _place(verts, poses[starts[sel]])
            polys[sel] = shapely.polygons(placed)
            excess_u[sel] = -_floor_room(placed, W, H)
            rad[r, which == k] = float(np.max(np.hypot(verts[:, 0], verts[:, 1])))
            inr[r, which == k] = _inner_radius(verts)
        flat[r * T : (r + 1) * T] = polys[run_id]
        excess = excess_u[run_id]
        movers.append(_robot_mover(rp, shapes, froms, which, times, pos[r], rad[r], flat[r * T : (r + 1) * T], -excess,
                                   W, H))
        bad = np.flatnonzero(excess > FLOOR_TOL)
        out.valued_hit("floor", rp.spec.name, None, bad, excess[bad], "leaves the floor by up to {:.4g} m")

        _check_footprints(rp, shapes, which, switches, times, out)

    # ---- static obstacles (un-dilated): contact is a violation, the dilation band a note
    statics, s_names = None, []
    if scenario.static_obstacles:
        statics = np.empty(len(scenario.static_obstacles), dtype=object)
        statics[:] = [
            shapely.polygons(_place(shape_vertices(s.shape), np.asarray([s.pose], dtype=float))[0])
            for s in scenario.static_obstacles
        ]
        s_names = [s.name for s in scenario.static_obstacles]
        tree = shapely.STRtree(statics)
        uniq = np.flatnonzero(rep == np.arange(R * T))  # run starts; each robot's sample 0 is one
        run_len = np.diff(np.append(uniq, R * T))

        def expand(u, *values):
            """Per-run hits to per-sample flat indices (and repeated values)."""
            n = run_len[u]
            offset = np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)
            return (np.repeat(uniq[u], n) + offset, *(np.repeat(v, n) for v in values))

        ui, si = tree.query(flat[uniq], predicate="intersects")
        fi, si = expand(ui, si)
        for r, s, p in _groups(fi, si, T):
            out.collision("static", names[r], s_names[s], fi[p] % T, flat, fi[p], statics, si[p])
        if dilation > 0:
            ui, si = tree.query(flat[uniq], predicate="dwithin", distance=dilation)
            d = shapely.distance(flat[uniq[ui]], statics[si])
            keep = (d > 0) & (d < dilation - 1e-12)
            fi, si, d = expand(ui[keep], si[keep], d[keep])
            for r, s, p in _groups(fi, si, T):
                out.close("dilation", names[r], s_names[s], fi[p] % T, d[p], dilation)

    # ---- moving obstacles, placed with their motion and scale at every instant
    ob_movers = []
    for ob in scenario.dynamic_obstacles:
        motion = from_spec(ob.motion, ob.scale)
        opose = motion.pose(times)
        oscale = motion.scales(times)
        verts = shape_vertices(ob.shape)
        opolys = shapely.polygons(_place(verts, opose, oscale))
        orad = np.max(np.hypot(verts[None, :, 0] * oscale[:, 0:1], verts[None, :, 1] * oscale[:, 1:2]), axis=1)
        oinr = _inner_radius(verts) * np.min(oscale, axis=1)
        ob_movers.append(_obstacle_mover(ob.name, verts, motion, times, opose, orad, opolys))
        for r in range(R):
            centre = np.hypot(pos[r, :, 0] - opose[:, 0], pos[r, :, 1] - opose[:, 1])
            cand = np.flatnonzero(centre <= rad[r] + orad + margin + 1e-9)
            if not len(cand):
                continue
            fps = flat[r * T + cand]
            # sure to touch when the inner discs overlap (each a disc inside its body: an origin outside the
            # polygon has none)
            inter = (centre[cand] < (inr[r, cand] + oinr[cand]) * (1 - 1e-9)) & (inr[r, cand] > 0) & (oinr[cand] > 0)
            inter[~inter] = shapely.intersects(fps[~inter], opolys[cand][~inter])
            out.collision("dynamic", names[r], ob.name, cand[inter], flat, r * T + cand[inter], opolys, cand[inter])
            if margin > 0:
                rest = cand[~inter]
                dd = shapely.distance(flat[r * T + rest], opolys[rest])
                close = dd < margin - 1e-12
                out.close("margin", names[r], ob.name, rest[close], dd[close], margin)

    # ---- robot pairs: circumradius pre-filter in numpy, exact tests on candidates
    for i in range(R - 1):
        d = np.hypot(pos[i + 1 :, :, 0] - pos[i, None, :, 0], pos[i + 1 :, :, 1] - pos[i, None, :, 1])
        cand_j, cand_t = np.nonzero(d <= rad[i, None, :] + rad[i + 1 :] + margin + 1e-9)
        if not len(cand_t):
            continue
        d = d[cand_j, cand_t]
        cand_j = cand_j + i + 1
        fa = i * T + cand_t  # flat indices of both footprints
        fb = cand_j * T + cand_t
        # one exact test per distinct pair of polygons (parked robots repeat theirs), none
        # where the inner discs already overlap
        key = rep[fa] * (R * T) + rep[fb]
        ukey, first, inv = np.unique(key, return_index=True, return_inverse=True)
        ra, rb = inr[i, cand_t[first]], inr[cand_j[first], cand_t[first]]
        sure = (d[first] < (ra + rb) * (1 - 1e-9)) & (ra > 0) & (rb > 0)
        u_inter = sure.copy()
        test = first[~sure]
        u_inter[~sure] = shapely.intersects(flat[fa[test]], flat[fb[test]])
        inter = u_inter[inv]
        dist = None
        if margin > 0:
            u_dist = np.full(len(ukey), np.inf)
            test = first[~u_inter]
            u_dist[~u_inter] = shapely.distance(flat[fa[test]], flat[fb[test]])
            dist = u_dist[inv]
        cuts = np.flatnonzero(np.diff(cand_j)) + 1  # np.nonzero gives candidates grouped by j
        for seg in np.split(np.arange(len(cand_j)), cuts):
            j = int(cand_j[seg[0]])
            culprit, victim = _blamed(plans, i, j)
            hit = seg[inter[seg]]
            out.collision("robot", names[culprit], names[victim], cand_t[hit], flat, fa[hit], flat, fb[hit])
            if dist is not None:
                close = seg[~inter[seg] & (dist[seg] < margin - 1e-12)]
                out.close("margin", names[culprit], names[victim], cand_t[close], dist[close], margin)

    _check_between(times, movers, ob_movers, plans, statics, s_names, W, H, out)
    out.finish()
    return ValidationReport(out.violations, out.notes, T)


CONTACT_TOL = 1e-9  # m: bodies this close between the checked instants count as touching
ADVANCE_STEPS = 200  # conservative-advancement steps per interval before the rest of it is sampled finely
FINE_SAMPLES = 256  # instants over the rest of an interval not cleared by advancing


@dataclass
class _Mover:
    """A body for the check between the checked instants: where it is at them, and where at any other."""

    name: str
    pos: np.ndarray  # (T, 2) body origin at the checked instants
    rad: np.ndarray  # (T - 1,) circumradius over each interval between two of them
    disp: np.ndarray  # (T - 1,) how far any point of the body moves at most within each interval
    samples: np.ndarray  # (T,) its polygons at the checked instants
    switch: np.ndarray  # (T - 1,) whether its footprint changes at the end of the interval (not at the instant)
    polys: object  # (times) -> shapely polygons there
    room: object = None  # (times) -> room from the floor's walls (robots), and
    room_at: np.ndarray | None = None  # (T,) that at the checked instants


def _blamed(plans, i: int, j: int) -> tuple[int, int]:
    """``(culprit, victim)`` of robots ``i`` and ``j > i`` that touch: the later-planned robot (it had to avoid
    the earlier one), unless only the earlier one was solved (an unsolved robot just sits at its start)."""
    return (j, i) if plans[j].solved or not plans[i].solved else (i, j)


def _floor_room(placed: np.ndarray, width: float, height: float) -> np.ndarray:
    """How far each placed footprint ``(P, V, 2)`` keeps from the floor's walls (negative: out by that much);
    its vertices are its extremes."""
    return np.minimum(np.minimum(placed[..., 0], width - placed[..., 0]),
                      np.minimum(placed[..., 1], height - placed[..., 1])).min(axis=1)


def _robot_mover(rp, shapes, froms, which, times, pos, rad, samples, room_at, width, height) -> _Mover:
    """A robot along its trajectory rows (at its start when it was not planned), with its footprints in force."""
    rows = rp.rows if rp.solved else np.asarray([[0.0, *rp.spec.start]], dtype=float)
    verts = [shape_vertices(sh) for sh in shapes]

    def placed(ts, make):
        ts = np.asarray(ts, dtype=float)
        poses = _interp_rows(rows, ts)
        which = np.searchsorted(froms, ts, side="right") if len(froms) else np.zeros(len(ts), dtype=int)
        out = np.empty(len(ts), dtype=object if make is None else float)
        for k in np.unique(which):
            sel = which == k
            at = _place(verts[k], poses[sel])
            out[sel] = shapely.polygons(at) if make is None else make(at)
        return out

    def room(ts):
        return placed(ts, lambda at: _floor_room(at, width, height))

    # along a row segment the origin moves its travel and a point at radius R its travel plus R times the turn
    travel = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(rows[:, 1]), np.diff(rows[:, 2])))])
    turn = np.concatenate([[0.0], np.cumsum(np.radians(np.abs(np.diff(rows[:, 3]))))])
    r_int = np.maximum(rad[:-1], rad[1:])
    disp = np.diff(np.interp(times, rows[:, 0], travel)) + r_int * np.diff(np.interp(times, rows[:, 0], turn))
    return _Mover(rp.spec.name, pos, r_int, np.maximum(disp, 0.0), samples,
                  which[1:] != which[:-1], lambda ts: placed(ts, None), room, room_at)


def _obstacle_mover(name, verts, motion, times, opose, orad, samples) -> _Mover:
    """A moving obstacle with its motion and scale."""
    def polys(ts):
        ts = np.asarray(ts, dtype=float)
        return shapely.polygons(_place(verts, motion.pose(ts), motion.scales(ts)))

    radius = float(np.max(np.hypot(verts[:, 0], verts[:, 1])))
    disp = motion.max_displacement(times[:-1], times[1:], radius)
    return _Mover(name, opose[:, :2], np.maximum(orad[:-1], orad[1:]), np.maximum(np.asarray(disp, float), 0.0),
                  samples, np.zeros(len(times) - 1, dtype=bool), polys)


def _advance(t0, t1, speed, distance):
    """Conservative advancement over intervals ``[t0[k], t1[k]]``: from ``t0`` on, step by the distance between
    the bodies over ``speed[k]`` (a bound on how fast it can shrink), so no contact is stepped over.

    ``distance(k, t)`` gives the distances of intervals ``k`` at times ``t``. Returns ``(k, t, d)`` of the
    intervals where the bodies come within CONTACT_TOL (first time), and of those neither cleared nor found
    to touch after ADVANCE_STEPS steps and FINE_SAMPLES instants over the rest (``d`` their closest distance).
    """
    t = np.asarray(t0, dtype=float).copy()
    closest = np.full(len(t), np.inf)
    active = np.arange(len(t))
    hits = []
    for _ in range(ADVANCE_STEPS):
        if not len(active):
            break
        d = distance(active, t[active])
        closest[active] = np.minimum(closest[active], d)
        hit = d <= CONTACT_TOL
        hits.extend(zip(active[hit].tolist(), t[active[hit]].tolist(), d[hit].tolist()))
        # a floor on the step (1e-7 m of approach) keeps near misses from crawling
        t[active] += np.maximum(d, 1e-7) / np.maximum(speed[active], 1e-300)
        active = active[~hit & (t[active] < t1[active])]
    # left crawling (a bound far above the bodies' real approach, or a near miss): the rest of each interval
    # at FINE_SAMPLES instants
    unresolved = []
    if len(active):
        frac = np.linspace(0.0, 1.0, FINE_SAMPLES)
        ks = np.repeat(active, FINE_SAMPLES)
        ts = (t[active, None] + frac[None, :] * np.maximum(t1[active] - t[active], 0.0)[:, None]).ravel()
        d = distance(ks, ts).reshape(len(active), FINE_SAMPLES)
        first = np.argmax(d <= CONTACT_TOL, axis=1)
        hit = d[np.arange(len(active)), first] <= CONTACT_TOL
        hits.extend((int(k), float(ts.reshape(d.shape)[i, first[i]]), float(d[i, first[i]]))
                    for i, k in enumerate(active.tolist()) if hit[i])
        unresolved = [(int(k), float(t[k]), float(min(closest[k], d[i].min())))
                      for i, k in enumerate(active.tolist()) if not hit[i]]
    return hits, unresolved


def _check_between(times, robots, obstacles, plans, statics, static_names, width, height, out) -> None:
    """Contacts that fall between two checked instants, found by conservative advancement.

    Between two instants ``dt`` apart, bodies at distances ``d0`` and ``d1`` that move any of their points at
    most ``D`` (together) cannot meet when ``d0 + d1 > D``; the intervals where that does not hold are walked
    with steps no longer than the distance allows. Contacts found are violations of the same kinds as at the
    instants; an interval left unresolved (bodies within 1e-7 m for long) is a note.
    """
    if len(times) < 2:
        return
    t0, t1 = times[:-1], times[1:]
    span = np.maximum(t1 - t0, 1e-300)
    found: dict = {}  # (kind, robot, other) -> [first time, intervals]
    unsure: dict = {}  # (kind, robot, other) -> [first time, closest distance, intervals]

    def check(kind, robot, other, ks, speed, distance, d0, d1, budget, switch):
        """Intervals ``ks`` (with end distances d0, d1 and the bodies' joint displacement ``budget``); one whose
        end shows a new footprint (``switch``) says nothing of the old one until then, and is walked."""
        # touching ends are reported already
        risky = (d0 > CONTACT_TOL) & (d1 > CONTACT_TOL) & ((d0 + d1 <= budget) | switch)
        ks = ks[risky]
        if not len(ks):
            return
        hits, left = _advance(t0[ks], t1[ks], speed[risky], lambda i, t: distance(ks[i], t))
        if hits:
            entry = found.setdefault((kind, robot, other), [np.inf, 0])
            entry[0] = min(entry[0], min(h[1] for h in hits))
            entry[1] += len(hits)
        if left:
            entry = unsure.setdefault((kind, robot, other), [np.inf, np.inf, 0])
            entry[0] = min(entry[0], min(x[1] for x in left))
            entry[1] = min(entry[1], min(x[2] for x in left))
            entry[2] += len(left)

    tree = shapely.STRtree(statics) if statics is not None and len(statics) else None
    for r, a in enumerate(robots):
        # the floor: the footprint's room from the walls, less the tolerance the instants allow, so that
        # only leaving the floor by more is a contact
        def wall(ks, t, a=a):
            return a.room(t) + FLOOR_TOL + CONTACT_TOL
        room = a.room_at + FLOOR_TOL + CONTACT_TOL
        ks = np.arange(len(t0))
        check("floor", a.name, None, ks, a.disp / span, wall, room[:-1], room[1:], a.disp, a.switch)
        # static obstacles near the footprint at an instant
        if tree is not None:
            # only where it moves: standing still, it cannot come to touch what it did not touch at an instant
            moving = np.flatnonzero((a.disp > 0.0) | a.switch)
            here = a.samples
            near = np.union1d(moving, moving + 1)
            qi, si = tree.query(here[near], predicate="dwithin", distance=float(np.max(a.disp, initial=0.0)) + 1e-9)
            qi = near[qi]
            for s in np.unique(si).tolist():
                at = np.unique(qi[si == s])
                ks = np.intersect1d(np.concatenate([at, at - 1]), moving)
                ends = np.union1d(ks, ks + 1)
                d = np.full(len(times), np.inf)
                d[ends] = shapely.distance(here[ends], statics[s])

                def to_static(k, t, a=a, s=s):
                    return shapely.distance(a.polys(t), statics[s])
                check("static", a.name, static_names[s], ks, a.disp[ks] / span[ks], to_static, d[ks], d[ks + 1],
                      a.disp[ks], a.switch[ks])
        # moving obstacles, then the robots planned after this one
        others = [(ob, "dynamic", None) for ob in obstacles] + [(b, "robot", j) for j, b in enumerate(robots) if j > r]
        for b, kind, j in others:
            centre = np.hypot(a.pos[:, 0] - b.pos[:, 0], a.pos[:, 1] - b.pos[:, 1])
            gap = np.minimum(centre[:-1], centre[1:]) - a.rad - b.rad  # lower bounds of the distance
            budget = a.disp + b.disp
            ks = np.flatnonzero((2.0 * gap <= budget) | ((a.switch | b.switch) & (gap <= 0.0)))
            if not len(ks):
                continue
            ends = np.union1d(ks, ks + 1)
            d = np.full(len(times), np.inf)
            d[ends] = shapely.distance(a.samples[ends], b.samples[ends])

            def apart(k, t, a=a, b=b):
                return shapely.distance(a.polys(t), b.polys(t))
            robot, other = (robots[k].name for k in _blamed(plans, r, j)) if kind == "robot" else (a.name, b.name)
            check(kind, robot, other, ks, budget[ks] / span[ks], apart, d[ks], d[ks + 1], budget[ks],
                  (a.switch | b.switch)[ks])
    for (kind, robot, other), (t, n) in found.items():
        what = {"floor": "leaves the floor", "static": "touches", "dynamic": "touches", "robot": "touches"}[kind]
        out.violations.append(Violation(float(t), robot, other, kind,
                                        f"{what} between the checked instants, first at t={t:.6f}"
                                        f" ({n} interval{'s' if n != 1 else ''}; found by conservative advancement)"))
    for (kind, robot, other), (t, d, n) in unsure.items():
        out.notes.append(Note(float(t), robot, other, kind,
                              f"stays within {d:.2g} m between the checked instants near t={t:.6f} and could not"
                              f" be cleared ({n} interval{'s' if n != 1 else ''})"))


def _groups(flat_idx: np.ndarray, other_idx: np.ndarray, T: int):
    """Yield ``(robot, other, positions)`` for each (robot, other) pair among query hits.

    ``flat_idx`` indexes the flat robot-footprint array (``robot * T + sample``),
    ``other_idx`` the obstacle array; ``positions`` index both, sorted by sample.
    """
    if not len(flat_idx):
        return
    robot = flat_idx // T
    order = np.lexsort((flat_idx, other_idx, robot))
    key = robot[order] * (int(other_idx.max()) + 1) + other_idx[order]
    for seg in np.split(order, np.flatnonzero(np.diff(key)) + 1):
        yield int(robot[seg[0]]), int(other_idx[seg[0]]), seg


def format_report(report: ValidationReport) -> str:
    """Render a report for the terminal.

    Parameters
    ----------
    report : ValidationReport
        From :func:`validate_plan`.

    Returns
    -------
    str
        One line per violation (``t=3.200 amr1 x cart: dynamic: ...``), then
        one per note (prefixed ``note:``), then a summary line starting with
        ``OK`` or ``FAIL``. No trailing newline.
    """

    def line(item) -> str:
        who = item.robot if item.other is None else f"{item.robot} x {item.other}"
        return f"t={item.time:.3f} {who}: {item.kind}: {item.detail}"

    lines = [line(v) for v in report.violations]
    lines += ["note: " + line(n) for n in report.notes]
    nv, nn = len(report.violations), len(report.notes)
    counts = f"{nn} note{'s' if nn != 1 else ''}, {report.checked_times} instants checked"
    if report.ok:
        lines.append(f"OK: no violations, {counts}")
    else:
        lines.append(f"FAIL: {nv} violation{'s' if nv != 1 else ''}, {counts}")
    return "\n".join(lines)
