"""The scene of a plan: everything of a scenario and its plan that pictures need, computed once.

Robot poses follow the plan's ``trajectory`` rows ``[t, x, y, theta_deg]``
linearly and are held before the first and after the last row; a robot that
is not solved (or missing from the plan) stays at its scenario start. Its
footprint is the plan's ``footprints`` schedule when given, else the scenario
shape (changed at the departures of the stops whose leg names a new shape).
Footprints are placed for a whole time grid at once (vectorized placement; see
docs/design/output.md, "Scene computed once").
"""

from __future__ import annotations

import math

from dataclasses import dataclass, field

import numpy as np
import shapely

from ...geometry import place, shape_vertices
from ...scenario import Shape, expand_maps, from_spec

from .style import robot_colors


def _interp_rows(rows: np.ndarray, times: np.ndarray) -> np.ndarray:
    """``(T, 3)`` poses from trajectory rows, linear between them, held outside."""
    if len(rows) == 1:
        return np.repeat(rows[:, 1:4], len(times), axis=0)
    return np.stack([np.interp(times, rows[:, 0], rows[:, c]) for c in (1, 2, 3)], axis=-1)


@dataclass
class _Robot:
    """One robot's drawing data: track, footprint schedule, goal, colour."""

    name: str
    color: tuple
    marker: str
    solved: bool
    rows: np.ndarray  # (K, 4) [t, x, y, theta]
    starts: np.ndarray  # (F,) time each footprint comes into force
    shapes: list  # (N_f, 2) body vertices per footprint
    goal: tuple | None
    goal_verts: np.ndarray
    stops: list = field(default_factory=list)  # intermediate stop poses
    dwells: list = field(default_factory=list)  # (from, to) of each dwell at a stop, from the plan's stops

    @property
    def label(self) -> str:
        return self.name if self.solved else f"{self.name} (unsolved)"

    def poses(self, times) -> np.ndarray:
        return _interp_rows(self.rows, np.atleast_1d(np.asarray(times, dtype=float)))

    def which(self, times) -> np.ndarray:
        """Index of the footprint in force at each time."""
        idx = np.searchsorted(self.starts, np.atleast_1d(times), side="right") - 1
        return np.clip(idx, 0, len(self.shapes) - 1)

    def footprints(self, times) -> list[np.ndarray]:
        """Placed footprint (N, 2) at each time (N may change with the footprint)."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        poses = self.poses(times)
        which = self.which(times)
        out: list = [None] * len(times)
        for f in np.unique(which):
            sel = np.flatnonzero(which == f)
            placed = place(self.shapes[f], poses[sel])
            for k, i in enumerate(sel):
                out[i] = placed[k]
        return out

    def trail(self, t0: float, t1: float, samples: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Times ``(K,)`` and positions ``(K, 2)`` along the track from ``t0`` to ``t1``, with its corners."""
        t0 = max(t0, 0.0)
        if t1 <= t0:
            return np.array([t1]), self.poses([t1])[:, :2]
        knots = self.rows[:, 0]
        inner = knots[(knots > t0) & (knots < t1)]
        ts = np.concatenate([[t0], inner, [t1]])
        if samples:
            ts = np.union1d(ts, np.linspace(t0, t1, samples))
        return ts, self.poses(ts)[:, :2]

    def longest_wait(self) -> tuple[float, float] | None:
        """``(mid time, duration)`` of the robot's longest wait in place, or None."""
        r = self.rows
        if len(r) < 2 or not self.solved:
            return None
        dt = np.diff(r[:, 0])
        still = np.all(np.abs(np.diff(r[:, 1:4], axis=0)) <= 1e-9, axis=1) & (dt > 1e-3)
        if not still.any():
            return None
        # merge consecutive still rows into one wait
        best, best_mid = 0.0, 0.0
        k = 0
        while k < len(still):
            if still[k]:
                j = k
                while j + 1 < len(still) and still[j + 1]:
                    j += 1
                dur = r[j + 1, 0] - r[k, 0]
                if dur > best:
                    best, best_mid = dur, 0.5 * (r[k, 0] + r[j + 1, 0])
                k = j + 1
            else:
                k += 1
        return best_mid, best


def _shape_model(value):
    if isinstance(value, Shape):
        return value
    return Shape.model_validate(value)


def _track_rows(spec, entry: dict | None) -> tuple[bool, np.ndarray]:
    """Whether the plan solved the robot, and its ``(K, 4)`` trajectory rows (its start alone when not)."""
    solved = bool(entry and entry.get("solved") and entry.get("trajectory"))
    if solved:
        rows = np.asarray(entry["trajectory"], dtype=float).reshape(-1, 4)
    else:
        rows = np.array([[0.0, *map(float, spec.start)]])
    return solved, rows


def _footprint_schedule(spec, entry: dict | None, solved: bool) -> tuple[list, list, bool]:
    """Start times and body vertices of the robot's footprints, and whether they are the plan's own.

    The plan's own schedule when it gives one, else the scenario shapes at the
    stops' departures. The lists are in the order found, not yet sorted.
    """
    starts, shapes = [0.0], [shape_vertices(spec.shape)]
    plan_fp = (entry or {}).get("footprints") if solved else None
    if plan_fp:
        pairs = sorted(((float(f["from"]), shape_vertices(_shape_model(f["shape"]))) for f in plan_fp),
                       key=lambda p: p[0])
        starts, shapes = [p[0] for p in pairs], [p[1] for p in pairs]
        starts[0] = min(starts[0], 0.0)
    elif spec.legs:
        stops_plan = (entry or {}).get("stops") if solved else None
        for k, leg in enumerate(spec.legs):
            if leg.shape is None:
                continue
            when = math.inf
            if stops_plan and k < len(stops_plan) and stops_plan[k].get("depart_time") is not None:
                when = float(stops_plan[k]["depart_time"])
            if math.isfinite(when):
                starts.append(when)
                shapes.append(shape_vertices(leg.shape))
    return starts, shapes, bool(plan_fp)


def _goal_of(spec, shapes: list, from_plan: bool) -> tuple[tuple | None, list, np.ndarray]:
    """The robot's final goal, its intermediate stops, and the body drawn at the goal.

    ``shapes`` is the footprint list of :func:`_footprint_schedule`, in its order.
    """
    if spec.legs:
        goal = tuple(spec.legs[-1].goal)
        stops = [tuple(leg.goal) for leg in spec.legs[:-1]]
        final = spec.shape
        for leg in spec.legs:
            final = leg.shape if leg.shape is not None else final
        goal_verts = shapes[-1] if from_plan else shape_vertices(final)
    else:
        goal = tuple(spec.goal) if spec.goal is not None else None
        stops = []
        goal_verts = shapes[-1]
    return goal, stops, goal_verts


def _robot_track(spec, entry: dict | None, color, marker) -> _Robot:
    solved, rows = _track_rows(spec, entry)
    starts, shapes, from_plan = _footprint_schedule(spec, entry, solved)
    goal, stops, goal_verts = _goal_of(spec, shapes, from_plan)
    order = np.argsort(np.asarray(starts), kind="stable")
    return _Robot(
        name=spec.name, color=color, marker=marker, solved=solved, rows=rows,
        starts=np.asarray(starts, dtype=float)[order], shapes=[shapes[i] for i in order],
        goal=goal, goal_verts=goal_verts, stops=stops,
        dwells=[(s.get("arrival_time"), s.get("depart_time")) for s in (entry or {}).get("stops") or []
                if isinstance(s, dict) and isinstance(s.get("arrival_time"), (int, float))
                and isinstance(s.get("depart_time"), (int, float))] if solved else [],
    )


def _static_obstacles(scenario, dil: float) -> list:
    """``(name, placed verts, [rings of the dilation margin])`` per static obstacle."""
    static = []
    for o in scenario.static_obstacles:
        verts = place(shape_vertices(o.shape), np.asarray(o.pose, dtype=float))[0]
        rings = []
        if dil > 0:
            grown = shapely.buffer(shapely.Polygon(verts), dil, quad_segs=8)
            for poly in getattr(grown, "geoms", [grown]):
                rings.append(np.asarray(poly.exterior.coords))
                rings.extend(np.asarray(r.coords) for r in poly.interiors)
        static.append((o.name, verts, rings))
    return static


class _Scene:
    """Everything of a scenario and a plan that pictures need, computed once."""

    def __init__(self, scenario, plan: dict):
        scenario = expand_maps(scenario)  # map cells become plain rectangle obstacles
        self.scenario = scenario
        self.width = float(scenario.floor.width)
        self.height = float(scenario.floor.height)
        self.horizon = float(scenario.time.horizon)
        dil = float(scenario.planner.dilation)
        self.static = _static_obstacles(scenario, dil)  # (name, placed verts, [dilated rings])
        self.dynamic = [
            (o.name, shape_vertices(o.shape), from_spec(o.motion, o.scale)) for o in scenario.dynamic_obstacles
        ]
        entries = {r.get("name"): r for r in plan.get("robots", []) if isinstance(r, dict)}
        styles = robot_colors(len(scenario.robots))
        self.robots = [
            _robot_track(spec, entries.get(spec.name), *styles[i]) for i, spec in enumerate(scenario.robots)
        ]
        # beyond 20 robots colours repeat: make the centre markers big enough to tell apart
        self.centre_size = 3.5 if len(self.robots) <= 20 else 5.0
        ends = [float(r.rows[-1, 0]) for r in self.robots if r.solved]
        self.end = max(ends) if ends and max(ends) > 0 else self.horizon

    def dynamic_at(self, times) -> list[np.ndarray]:
        """Per moving obstacle, ``(T, N, 2)`` placed (and scaled) footprints at ``times``."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        return [place(v, m.pose(times), m.scales(times)) for _, v, m in self.dynamic]

    def colliding(self, t: float) -> tuple[set, set, set]:
        """Names of robots, static and moving obstacles that touch something at ``t``.

        Robots also count when they leave the floor.
        """
        robots = [shapely.Polygon(r.footprints([t])[0]) for r in self.robots]
        static = [shapely.Polygon(v) for _, v, _ in self.static]
        moving = [shapely.Polygon(p[0]) for p in self.dynamic_at([t])]
        floor = shapely.box(0.0, 0.0, self.width, self.height)
        hit_r, hit_s, hit_m = set(), set(), set()
        for i, rp in enumerate(robots):
            name = self.robots[i].name
            if not floor.contains(rp):
                hit_r.add(name)
            for j, sp in enumerate(static):
                if rp.intersects(sp):
                    hit_r.add(name)
                    hit_s.add(self.static[j][0])
            for j, mp in enumerate(moving):
                if rp.intersects(mp):
                    hit_r.add(name)
                    hit_m.add(self.dynamic[j][0])
            for k in range(i + 1, len(robots)):
                if rp.intersects(robots[k]):
                    hit_r.update((name, self.robots[k].name))
        return hit_r, hit_s, hit_m
