"""Pictures of a plan: snapshot panels, an animation, the roadmaps and the safe intervals.

Everything is drawn on :class:`matplotlib.figure.Figure` objects with the Agg
canvas attached directly, so nothing here touches pyplot's global state or
needs a display. Files are written atomically (a temporary file in the output
folder, then a rename), so a crash never leaves a half-written picture.

The scene (floor, static obstacles with their dilation margin, moving
obstacles, robots) is computed once per time grid with vectorized footprint
placement; the animation then only moves the artists (``set_xy`` on the
polygon patches, new segments on the trail collections) and draws them over
a background rendered once, through a subclass of matplotlib's Pillow writer.

Robot poses follow the plan's ``trajectory`` rows ``[t, x, y, theta_deg]``
linearly and are held before the first and after the last row; a robot that
is not solved (or missing from the plan) stays at its scenario start. Its
footprint is the plan's ``footprints`` schedule when given, else the scenario
shape.
"""

from __future__ import annotations

import math

from dataclasses import dataclass, field
from pathlib import Path

import matplotlib
import numpy as np
import shapely
from matplotlib.animation import PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon, Rectangle
from PIL import Image

from ..util import atomic_write
from ..geometry import place, shape_vertices
from ..scenario import expand_maps
from ..scenario import from_spec
from ..scenario import Shape

__all__ = [
    "render_run",
    "snapshot_figure",
    "snapshot_times",
    "robot_colors",
    "animation_frame_count",
    "FPS",
    "MAX_FRAMES",
]

#: GIF frames per simulated second (the default frame rate).
FPS = 10
#: Most GIF frames drawn by default (``frames`` overrides it).
MAX_FRAMES = 300
#: Seconds the last GIF frame is held before the animation loops.
HOLD_SECONDS = 1.0
#: Seconds of trail shown behind each robot in the animation.
TRAIL_SECONDS = 3.0

STATIC_FACE = "#6e6e6e"
DILATION_EDGE = "#b8b8b8"
MOVING_FACE = "#ececec"
MOVING_EDGE = "#303030"
FLOOR_EDGE = "#202020"
ALERT = "#e00000"
ROBOT_ALPHA = 0.6
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "<", ">")


# --------------------------------------------------------------------------- colours


def robot_colors(n: int) -> list[tuple[tuple[float, float, float], str]]:
    """Distinct colour and centre marker of each of ``n`` robots.

    Parameters
    ----------
    n : int
        Number of robots.

    Returns
    -------
    list of (tuple, str)
        ``(rgb, marker)`` per robot: ``tab10`` colours up to 10 robots, else
        ``tab20``; beyond 20 the colours repeat and the marker changes with
        every round of 20, so no two robots look the same.
    """
    cmap = matplotlib.colormaps["tab10" if n <= 10 else "tab20"]
    size = 10 if n <= 10 else 20
    out = []
    for i in range(n):
        rgb = tuple(float(c) for c in cmap(i % size)[:3])
        out.append((rgb, MARKERS[(i // size) % len(MARKERS)]))
    return out


# --------------------------------------------------------------------------- the scene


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


def _robot_track(spec, entry: dict | None, color, marker) -> _Robot:
    solved = bool(entry and entry.get("solved") and entry.get("trajectory"))
    if solved:
        rows = np.asarray(entry["trajectory"], dtype=float).reshape(-1, 4)
    else:
        rows = np.array([[0.0, *map(float, spec.start)]])
    # footprint schedule: the plan's own, else the scenario shapes at the stops' departures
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
    if spec.legs:
        goal = tuple(spec.legs[-1].goal)
        stops = [tuple(leg.goal) for leg in spec.legs[:-1]]
        final = spec.shape
        for leg in spec.legs:
            final = leg.shape if leg.shape is not None else final
        goal_verts = shapes[-1] if plan_fp else shape_vertices(final)
    else:
        goal = tuple(spec.goal) if spec.goal is not None else None
        stops = []
        goal_verts = shapes[-1]
    order = np.argsort(np.asarray(starts), kind="stable")
    return _Robot(
        name=spec.name, color=color, marker=marker, solved=solved, rows=rows,
        starts=np.asarray(starts, dtype=float)[order], shapes=[shapes[i] for i in order],
        goal=goal, goal_verts=goal_verts, stops=stops,
    )


class _Scene:
    """Everything of a scenario and a plan that pictures need, computed once."""

    def __init__(self, scenario, plan: dict):
        scenario = expand_maps(scenario)  # map cells become plain rectangle obstacles
        self.scenario = scenario
        self.width = float(scenario.floor.width)
        self.height = float(scenario.floor.height)
        self.horizon = float(scenario.time.horizon)
        dil = float(scenario.planner.dilation)
        self.static = []  # (name, placed verts, [dilated rings])
        for o in scenario.static_obstacles:
            verts = place(shape_vertices(o.shape), np.asarray(o.pose, dtype=float))[0]
            rings = []
            if dil > 0:
                grown = shapely.buffer(shapely.Polygon(verts), dil, quad_segs=8)
                for poly in getattr(grown, "geoms", [grown]):
                    rings.append(np.asarray(poly.exterior.coords))
                    rings.extend(np.asarray(r.coords) for r in poly.interiors)
            self.static.append((o.name, verts, rings))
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


# --------------------------------------------------------------------------- drawing helpers


def _new_figure(width_in: float, height_in: float, dpi: int, layout: str | None = "constrained") -> Figure:
    fig = Figure(figsize=(width_in, height_in), dpi=dpi, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def _panel_size(scene: _Scene, base: float = 3.4) -> tuple[float, float]:
    aspect = scene.height / scene.width
    if aspect >= 1:
        return base / min(aspect, 3.0), base
    return base, base * max(aspect, 1 / 3.0)


def _frame_axes(ax, scene: _Scene, *, xlabel=True, ylabel=True) -> None:
    pad = 0.02 * max(scene.width, scene.height)
    ax.set_xlim(-pad, scene.width + pad)
    ax.set_ylim(-pad, scene.height + pad)
    ax.set_aspect("equal", adjustable="box")
    if xlabel:
        ax.set_xlabel("x (m)")
    if ylabel:
        ax.set_ylabel("y (m)")
    ax.tick_params(labelsize=8)


def _draw_static(ax, scene: _Scene) -> None:
    """Floor outline, static obstacles filled, dilation margins as light outlines."""
    ax.add_patch(Rectangle((0, 0), scene.width, scene.height, fill=False, edgecolor=FLOOR_EDGE, lw=1.2, zorder=1))
    rings = [r for _, _, rs in scene.static for r in rs]
    if rings:
        ax.add_collection(LineCollection(rings, colors=DILATION_EDGE, linewidths=0.9, zorder=1.5))
    for _, verts, _ in scene.static:
        ax.add_patch(Polygon(verts, closed=True, facecolor=STATIC_FACE, edgecolor=STATIC_FACE, lw=0.5, zorder=2))


def _draw_goals(ax, scene: _Scene) -> None:
    for r in scene.robots:
        if r.goal is None:
            continue
        gv = place(r.goal_verts, np.asarray(r.goal, dtype=float))[0]
        ax.add_patch(Polygon(gv, closed=True, fill=False, edgecolor=r.color, lw=1.0, ls=(0, (3, 2)), zorder=3))
        for s in r.stops:
            ax.plot([s[0]], [s[1]], marker="x", color=r.color, ms=5, mew=1.2, zorder=3)


def _moving_patch(verts) -> Polygon:
    return Polygon(verts, closed=True, facecolor=MOVING_FACE, edgecolor=MOVING_EDGE, hatch="////", lw=0.9, zorder=4)


def _robot_patch(r: _Robot, verts) -> Polygon:
    return Polygon(verts, closed=True, facecolor=(*r.color, ROBOT_ALPHA), edgecolor=r.color, lw=1.3, zorder=6)


def _legend_handles(scene: _Scene, robots: list[_Robot] | None = None, *, goals=True, moving=True) -> list:
    handles = []
    if scene.static:
        handles.append(Patch(facecolor=STATIC_FACE, edgecolor=STATIC_FACE, label="static obstacle"))
    if scene.scenario.planner.dilation > 0 and scene.static:
        handles.append(Line2D([], [], color=DILATION_EDGE, lw=1.2, label="dilation margin"))
    if moving and scene.dynamic:
        handles.append(Patch(facecolor=MOVING_FACE, edgecolor=MOVING_EDGE, hatch="////", label="moving obstacle"))
    if goals and any(r.goal is not None for r in scene.robots):
        handles.append(Patch(fill=False, edgecolor="0.3", ls=(0, (3, 2)), label="goal footprint"))
    for r in scene.robots if robots is None else robots:
        handles.append(Line2D([], [], color=r.color, lw=1.5, marker=r.marker, ms=6, mfc=(*r.color, ROBOT_ALPHA),
                              mec=r.color, label=r.label))
    return handles


def _legend_columns(handles: list, height_in: float) -> int:
    per_col = max(int(height_in / 0.2), 8)
    return max(1, math.ceil(len(handles) / per_col))


def _figure_legend(fig: Figure, handles: list, height_in: float) -> None:
    """One legend for the whole figure, outside the drawings, on the right; the figure grows to fit it.

    The figure should be made as wide as its drawings (plus margins); the
    legend's width is measured (text layout only, no drawing) and added.
    """
    legend = fig.legend(handles=handles, loc="outside right upper", fontsize=8,
                        ncols=_legend_columns(handles, height_in), frameon=False, handlelength=1.8)
    width = legend.get_window_extent(renderer=fig.canvas.get_renderer()).width / fig.dpi
    w, h = fig.get_size_inches()
    fig.set_size_inches(w + width + 0.15, h)


def _fmt_time(t: float) -> str:
    return f"t = {t:.2f} s"


def _draw_instant(ax, scene: _Scene, t: float, *, alert: bool = False) -> None:
    """Moving obstacles, trails and robots at one instant on an axes that has the static scene."""
    hit_r, hit_s, hit_m = scene.colliding(t) if alert else (set(), set(), set())
    for (name, _, _), placed in zip(scene.dynamic, scene.dynamic_at([t])):
        p = _moving_patch(placed[0])
        if name in hit_m:
            p.set_edgecolor(ALERT)
            p.set_linewidth(2.2)
        ax.add_patch(p)
    for name, verts, _ in scene.static:
        if name in hit_s:
            ax.add_patch(Polygon(verts, closed=True, fill=False, edgecolor=ALERT, lw=2.2, zorder=5))
    for r in scene.robots:
        _, tr = r.trail(0.0, t)
        if len(tr) > 1:
            ax.plot(tr[:, 0], tr[:, 1], color=r.color, lw=1.3, zorder=5, solid_capstyle="round")
        p = _robot_patch(r, r.footprints([t])[0])
        if r.name in hit_r:
            p.set_edgecolor(ALERT)
            p.set_linewidth(2.4)
        ax.add_patch(p)
        pose = r.poses([t])[0]
        ax.plot([pose[0]], [pose[1]], marker=r.marker, ms=scene.centre_size, color=r.color, mec="k", mew=0.4, zorder=7)


# --------------------------------------------------------------------------- snapshots


def snapshot_times(scenario, plan: dict, *, at: float | None = None, panels: int = 5) -> list[tuple[float, str]]:
    """The instants drawn in ``snapshots.png`` and their panel notes.

    Parameters
    ----------
    scenario : Scenario
        The scenario the plan is for.
    plan : dict
        A plan document (``plan.json``).
    at : float, optional
        An instant to add (a validator's collision time); its note is
        ``"collision"``.
    panels : int
        Evenly spread panels from 0 to the makespan (4 to 6).

    Returns
    -------
    list of (float, str)
        Sorted ``(time, note)`` pairs: evenly spread times from 0 to the
        makespan (the last robot arrival; the horizon when nothing moves),
        with the moment of the longest waits replacing the nearest even
        time, at most 6 panels before ``at`` is added.
    """
    return _snapshot_times(_Scene(scenario, plan), at=at, panels=panels)


def _snapshot_times(scene: _Scene, *, at=None, panels: int = 5) -> list[tuple[float, str]]:
    panels = int(min(max(panels, 4), 6))
    times = [(float(t), "") for t in np.linspace(0.0, scene.end, panels)]
    waits = sorted(
        ((w[1], w[0], r.name) for r in scene.robots if (w := r.longest_wait()) is not None), reverse=True
    )
    # the two longest waits: moved onto a nearby panel, else added while there is room, else
    # replacing the nearest even time between the first and the last
    close = 0.06 * scene.end
    for _, mid, name in waits[:2]:
        free = [i for i in range(len(times)) if not times[i][1]]
        near = min(free, key=lambda i: abs(times[i][0] - mid)) if free else None
        inner = [i for i in free if 0 < i < len(times) - 1]
        if near is not None and abs(times[near][0] - mid) <= close and 0 < near < len(times) - 1:
            times[near] = (mid, f"{name} waits")
        elif len(times) < 6:
            times.append((mid, f"{name} waits"))
        elif inner:
            times[min(inner, key=lambda i: abs(times[i][0] - mid))] = (mid, f"{name} waits")
        times.sort()
    times.sort()
    if at is not None:
        times.append((float(at), "collision"))
        times.sort()
    return times


def _grid(n: int) -> tuple[int, int]:
    if n <= 3:
        return 1, n
    if n == 4:
        return 2, 2
    cols = 3 if n <= 6 else 4
    return math.ceil(n / cols), cols


def snapshot_figure(scenario, plan: dict, t: float, dpi: int = 100, *, at: bool = False):
    """One snapshot panel of a plan at time ``t``.

    Parameters
    ----------
    scenario : Scenario
        The scenario the plan is for.
    plan : dict
        A plan document.
    t : float
        The instant drawn (s).
    dpi : int
        Resolution of the figure.
    at : bool
        Outline colliding footprints in red and write the time in red.

    Returns
    -------
    (matplotlib.figure.Figure, matplotlib.axes.Axes)
        The figure (Agg canvas attached, already drawn, so ``ax.transData``
        maps metres to the pixels of ``fig.canvas.buffer_rgba()``, origin
        bottom-left) and its one axes.
    """
    scene = _Scene(scenario, plan)
    w, h = _panel_size(scene, 4.0)
    handles = _legend_handles(scene)
    fig = _new_figure(w + 0.6, h + 0.6, dpi)
    ax = fig.add_subplot()
    _panel(ax, scene, t, "collision" if at else "")
    _figure_legend(fig, handles, h)
    fig.canvas.draw()
    return fig, ax


def _panel(ax, scene: _Scene, t: float, note: str, *, xlabel=True, ylabel=True) -> None:
    _frame_axes(ax, scene, xlabel=xlabel, ylabel=ylabel)
    _draw_static(ax, scene)
    _draw_goals(ax, scene)
    alert = note == "collision"
    _draw_instant(ax, scene, t, alert=alert)
    title = _fmt_time(t) + (f" ({note})" if note else "")
    ax.set_title(title, fontsize=10, color=ALERT if alert else "black")


def _snapshots(scene: _Scene, dpi: int, at) -> Figure:
    times = _snapshot_times(scene, at=at)
    rows, cols = _grid(len(times))
    w, h = _panel_size(scene)
    handles = _legend_handles(scene)
    fig = _new_figure(cols * w + 0.5, rows * (h + 0.35) + 0.3, dpi)
    axes = fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False)
    for k, ax in enumerate(axes.flat):
        if k >= len(times):
            ax.set_visible(False)
            continue
        r, c = divmod(k, cols)
        last_in_col = k + cols >= len(times)
        _panel(ax, scene, times[k][0], times[k][1], xlabel=last_in_col, ylabel=c == 0)
        ax.tick_params(labelbottom=last_in_col)
    _figure_legend(fig, handles, rows * h)
    name = scene.scenario.name
    fig.suptitle(f"{name}: snapshots", fontsize=11)
    return fig


# --------------------------------------------------------------------------- animation


def animation_frame_count(end: float, frames: int | None = None) -> int:
    """Number of GIF frames for a plan that ends at ``end`` seconds.

    Parameters
    ----------
    end : float
        Makespan (s).
    frames : int, optional
        An explicit count; returned as given (at least 2).

    Returns
    -------
    int
        ``FPS`` frames per simulated second from 0 to ``end`` inclusive,
        capped at ``MAX_FRAMES``, unless ``frames`` is given.
    """
    if frames is not None:
        return max(int(frames), 2)
    return int(min(max(math.ceil(end * FPS - 1e-9) + 1, 2), MAX_FRAMES))


class _GifWriter(PillowWriter):
    """Matplotlib's Pillow writer, made fast for a scene of few moving artists.

    The figure is drawn in full once, without its ``animated`` artists; that
    background is kept, and each frame restores it and draws only the
    animated artists on top (blitting), instead of re-rendering axes, ticks
    and legend. Frames are mapped to the palette of the first frame as they
    come (the scene's colours do not change), which is fast and keeps only
    8-bit frames in memory; the last frame is held ``hold_ms`` longer.
    """

    def __init__(self, *args, artists=(), background=None, tints=(), hold_ms: int = 0, **kwargs):
        super().__init__(*args, **kwargs)
        self.artists = list(artists)
        self.tints = list(tints)
        self.hold_ms = int(hold_ms)
        self._background = background
        self._palette = None

    def grab_frame(self, **savefig_kwargs):
        canvas = self.fig.canvas
        if self._background is None:
            for a in self.artists:
                a.set_animated(True)
            canvas.draw()
            self._background = canvas.copy_from_bbox(self.fig.bbox)
        canvas.restore_region(self._background)
        for a in self.artists:
            self.fig.draw_artist(a)
        w, h = canvas.get_width_height()
        rgb = Image.frombuffer("RGBA", (w, h), canvas.buffer_rgba(), "raw", "RGBA", 0, 1).convert("RGB")
        if self._palette is None:
            self._palette = self._make_palette(rgb)
        self._frames.append(rgb.quantize(palette=self._palette, dither=Image.Dither.NONE))

    def _make_palette(self, first: Image.Image) -> Image.Image:
        """A palette from the first frame plus every tint of the given colours over white.

        Faded trails are such tints; without them in the palette they would
        snap to white or to the full colour and look dashed.
        """
        levels = np.linspace(0.05, 1.0, 12)
        tints = [(1.0 - a) + a * np.asarray(c, dtype=float) for c in self.tints for a in levels]
        if not tints:
            return first.quantize(colors=255, method=Image.Quantize.FASTOCTREE)
        strip = np.repeat(np.round(np.asarray(tints) * 255).astype(np.uint8)[None, :, :], 4, axis=0)
        w, h = first.size
        sample = Image.new("RGB", (max(w, strip.shape[1]), h + 4 * 8), "white")
        sample.paste(first, (0, 0))
        strip_img = Image.fromarray(np.repeat(strip, 8, axis=0), "RGB")
        sample.paste(strip_img, (0, h))
        # the tints are a small share of the pixels: repeat them so the quantizer keeps them
        return sample.quantize(colors=255, method=Image.Quantize.FASTOCTREE)

    def finish(self):
        step = int(round(1000 / self.fps))
        durations = [step] * len(self._frames)
        durations[-1] += self.hold_ms
        self._frames[0].save(self.outfile, save_all=True, append_images=self._frames[1:], duration=durations,
                             loop=0, disposal=1)


def _animation(scene: _Scene, dpi: int, frames: int | None, path: str, at: float | None = None) -> int:
    """Write the GIF to ``path``; returns the number of frames.

    With ``at``, the frame nearest that instant has its title in red.
    """
    n = animation_frame_count(scene.end, frames)
    times = np.linspace(0.0, scene.end, n)
    w, h = _panel_size(scene, 5.0)
    handles = _legend_handles(scene)
    fig = _new_figure(w + 0.6, h + 0.5, dpi)
    ax = fig.add_subplot()
    _frame_axes(ax, scene)
    _draw_static(ax, scene)
    _draw_goals(ax, scene)
    _figure_legend(fig, handles, h)
    title = ax.set_title(_fmt_time(scene.end), fontsize=11)

    moving = scene.dynamic_at(times)
    moving_patches = [ax.add_patch(_moving_patch(m[0])) for m in moving]
    robot_feet = [r.footprints(times) for r in scene.robots]
    robot_xy = [r.poses(times)[:, :2] for r in scene.robots]
    robot_patches = [ax.add_patch(_robot_patch(r, feet[0])) for r, feet in zip(scene.robots, robot_feet)]
    trails = [ax.add_collection(LineCollection([], linewidths=2.0, zorder=5, capstyle="butt", joinstyle="round"))
              for _ in scene.robots]
    centres = [
        ax.plot([], [], marker=r.marker, ms=scene.centre_size, color=r.color, mec="k", mew=0.4, ls="none",
                zorder=7)[0]
        for r in scene.robots
    ]
    animated = [title, *moving_patches, *trails, *robot_patches, *centres]
    for a in animated:
        a.set_animated(True)
    # lay out and draw the still background once, then freeze the layout: frames only move the artists
    fig.canvas.draw()
    fig.set_layout_engine("none")
    background = fig.canvas.copy_from_bbox(fig.bbox)

    alert = int(np.argmin(np.abs(times - at))) if at is not None else -1

    def update(k: int) -> None:
        t = times[k]
        title.set_text(_fmt_time(t) + (f" (collision at {at:.2f} s)" if k == alert else ""))
        title.set_color(ALERT if k == alert else "black")
        for patch, m in zip(moving_patches, moving):
            patch.set_xy(m[k])
        for r, patch, feet, xy, trail, centre in zip(scene.robots, robot_patches, robot_feet, robot_xy, trails,
                                                     centres):
            patch.set_xy(feet[k])
            centre.set_data([xy[k, 0]], [xy[k, 1]])
            ts, pts = r.trail(t - TRAIL_SECONDS, t, samples=16)
            if len(pts) > 1:
                segs = np.stack([pts[:-1], pts[1:]], axis=1)
                # newer segments are darker; one TRAIL_SECONDS old has faded out
                age = t - 0.5 * (ts[:-1] + ts[1:])
                rgba = np.empty((len(segs), 4))
                rgba[:, :3] = r.color
                rgba[:, 3] = 0.95 * np.clip(1.0 - age / TRAIL_SECONDS, 0.0, 1.0) ** 0.8
                trail.set_segments(segs)
                trail.set_color(rgba)
            else:
                trail.set_segments([])

    fps = max(1.0, min(50.0, (n - 1) / scene.end)) if scene.end > 0 else FPS
    writer = _GifWriter(fps=fps, artists=animated, background=background, tints=[r.color for r in scene.robots] + [to_rgb(ALERT)],
                        hold_ms=int(HOLD_SECONDS * 1000))
    with writer.saving(fig, path, dpi):
        for k in range(n):
            update(k)
            writer.grab_frame()
    return n


# --------------------------------------------------------------------------- roadmap


def _roadmaps(scene: _Scene, roadmaps: list[dict], dpi: int) -> Figure:
    n = len(roadmaps)
    rows, cols = _grid(n) if n != 4 else (2, 2)
    w, h = _panel_size(scene, 4.2)
    by_name = {r.name: r for r in scene.robots}
    shown: list[_Robot] = []
    for rm in roadmaps:
        for name in rm.get("robots", []):
            if name in by_name and by_name[name] not in shown:
                shown.append(by_name[name])
    handles = _legend_handles(scene, shown, goals=False, moving=False)
    handles += [
        Line2D([], [], color="#7da7c9", lw=1, label="roadmap edge"),
        Line2D([], [], color="#1f3f5f", marker="o", ms=3, ls="none", label="roadmap node"),
        Line2D([], [], color="0.3", marker="o", ms=6, ls="none", mec="k", label="start"),
        Line2D([], [], color="0.3", marker="*", ms=10, ls="none", mec="k", label="goal"),
    ]
    fig = _new_figure(cols * w + 0.5, rows * (h + 0.45) + 0.3, dpi)
    axes = fig.subplots(rows, cols, squeeze=False)
    tick = 0.015 * max(scene.width, scene.height)
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.set_visible(False)
            continue
        rm = roadmaps[k]
        nodes = np.asarray(rm["nodes"], dtype=float).reshape(-1, 3)
        edges = np.asarray(rm["edges"], dtype=int).reshape(-1, 2)
        _frame_axes(ax, scene, xlabel=k + cols >= n, ylabel=k % cols == 0)
        _draw_static(ax, scene)
        if len(edges):
            segs = nodes[edges][:, :, :2]
            ax.add_collection(LineCollection(segs, colors="#7da7c9", linewidths=0.35, alpha=0.55, zorder=2.5))
        ax.scatter(nodes[:, 0], nodes[:, 1], s=3, color="#1f3f5f", linewidths=0, zorder=3)
        if rm.get("rotation"):
            th = np.radians(nodes[:, 2])
            ends = nodes[:, :2] + tick * np.column_stack([np.cos(th), np.sin(th)])
            ax.add_collection(LineCollection(np.stack([nodes[:, :2], ends], axis=1), colors="#1f3f5f",
                                             linewidths=0.5, zorder=3))
        names = list(rm.get("robots", []))
        for name in names:
            r = by_name.get(name)
            if r is None:
                continue
            xy = r.rows[:, 1:3]
            ax.plot(xy[:, 0], xy[:, 1], color="white", lw=3.6, zorder=6, solid_capstyle="round")
            ax.plot(xy[:, 0], xy[:, 1], color=r.color, lw=2.0, zorder=6.5, marker=r.marker, ms=2.5,
                    solid_capstyle="round")
            ax.plot([xy[0, 0]], [xy[0, 1]], marker="o", ms=6, color=r.color, mec="k", mew=0.6, zorder=7)
            if r.goal is not None:
                ax.plot([r.goal[0]], [r.goal[1]], marker="*", ms=10, color=r.color, mec="k", mew=0.6, zorder=7)
        who = ", ".join(names[:3]) + (f" +{len(names) - 3}" if len(names) > 3 else "")
        mode = "with rotation" if rm.get("rotation") else "translation only"
        ax.set_title(f"{who}: {len(nodes)} nodes, {len(edges)} edges\n({mode})", fontsize=9)
    _figure_legend(fig, handles, rows * h)
    fig.suptitle(f"{scene.scenario.name}: roadmaps and planned paths", fontsize=11)
    return fig


# --------------------------------------------------------------------------- safe intervals


def _intervals(scene: _Scene, path_intervals: dict, dpi: int) -> Figure:
    by_name = {r.name: r for r in scene.robots}
    names = [n for n in path_intervals if path_intervals[n]]
    names.sort(key=lambda n: [r.name for r in scene.robots].index(n) if n in by_name else len(scene.robots))
    if not names:
        names = list(path_intervals)
    counts = [max(len(path_intervals[n]), 1) for n in names]
    total = sum(counts)
    row_h = min(0.24, max(0.05, 22.0 / max(total, 1)))
    finite = [0.0]
    for n in names:
        for node in path_intervals[n]:
            for key in ("arrival", "departure"):
                v = node.get(key)
                if v is not None and math.isfinite(v):
                    finite.append(float(v))
    last = max(finite)
    xmax = min(scene.horizon, last * 1.15 + 0.5) if last > 0 else scene.horizon
    height = max(sum(c * row_h + 0.75 for c in counts) + 0.6, 2.4)
    fig = _new_figure(9.0, height, dpi)
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False, height_ratios=[c * row_h + 0.4 for c in counts])
    for ax, name in zip(axes[:, 0], names):
        nodes = path_intervals[name]
        r = by_name.get(name)
        color = r.color if r is not None else (0.3, 0.3, 0.3)
        for i, node in enumerate(nodes):
            bars = [(lo, (min(hi, xmax * 2) if math.isfinite(hi) else xmax * 2) - lo)
                    for lo, hi in node.get("intervals", []) if lo < xmax * 2]
            if bars:
                ax.broken_barh(bars, (i - 0.35, 0.7), facecolors=(*color, 0.28), edgecolors=(*color, 0.9),
                               linewidths=0.6, zorder=2)
        arr = [float(nd["arrival"]) if nd.get("arrival") is not None else np.nan for nd in nodes]
        dep = [float(nd["departure"]) if nd.get("departure") is not None else np.nan for nd in nodes]
        ys = np.arange(len(nodes))
        # time spent at each node (arrival to departure), then the moves between nodes
        for i in range(len(nodes)):
            d = dep[i] if not math.isnan(dep[i]) else xmax * 2
            if not math.isnan(arr[i]):
                ax.plot([arr[i], d], [i, i], color=color, lw=2.6, zorder=4, solid_capstyle="butt")
            if i + 1 < len(nodes) and not math.isnan(dep[i]) and not math.isnan(arr[i + 1]):
                ax.plot([dep[i], arr[i + 1]], [i, i + 1], color="0.25", lw=0.8, ls=(0, (2, 1.5)), zorder=3)
        ax.plot(arr, ys, ls="none", marker="o", ms=4.5, mfc="white", mec="k", mew=0.9, zorder=5)
        ax.plot(dep, ys, ls="none", marker="|", ms=9, color="k", mew=1.4, zorder=5)
        ax.set_ylim(len(nodes) - 0.5, -0.5)
        step = max(1, math.ceil(len(nodes) / max(int(len(nodes) * row_h / 0.14), 1)))
        ticks = list(range(0, len(nodes), step))
        ax.set_yticks(ticks)
        labels = []
        for i in ticks:
            p = nodes[i].get("pose", [np.nan, np.nan, 0.0])
            labels.append(f"{i}: ({p[0]:.1f}, {p[1]:.1f})")
        ax.set_yticklabels(labels, fontsize=7 if row_h >= 0.14 else 6)
        ax.set_ylabel("path node", fontsize=8)
        ax.set_title(name, fontsize=10, loc="left", color=color)
        ax.grid(axis="x", color="0.9", lw=0.6, zorder=0)
        ax.tick_params(axis="x", labelsize=8)
    axes[-1, 0].set_xlim(0.0, xmax)
    axes[-1, 0].set_xlabel("time (s)")
    handles = [
        Patch(facecolor=(0.5, 0.5, 0.5, 0.28), edgecolor="0.4", label="safe interval"),
        Line2D([], [], color="0.4", lw=2.6, label="at the node"),
        Line2D([], [], ls="none", marker="o", ms=4.5, mfc="white", mec="k", label="arrival"),
        Line2D([], [], ls="none", marker="|", ms=9, color="k", mew=1.4, label="departure"),
        Line2D([], [], color="0.25", lw=0.8, ls=(0, (2, 1.5)), label="move to next node"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=5, fontsize=8, frameon=False)
    fig.suptitle(f"{scene.scenario.name}: safe intervals along the paths", fontsize=11)
    return fig


# --------------------------------------------------------------------------- files


def _save_png(fig: Figure, path: Path) -> Path:
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=fig.dpi))


def render_run(scenario, plan: dict, out_dir, *, roadmaps=None, path_intervals=None, gif=True, pictures=True,
               frames=None, dpi=100, at=None) -> list[Path]:
    """Draw the pictures of a plan into a folder.

    Parameters
    ----------
    scenario : Scenario
        The scenario the plan is for.
    plan : dict
        A plan document (``plan.json``, ours or another tool's). Only read.
    out_dir : str or os.PathLike
        Output folder (created when missing).
    roadmaps : list of dict, optional
        ``{"robots": [names], "nodes": (n, 3) [x, y, theta_deg], "edges":
        (m, 2) int, "rotation": bool}`` per roadmap; ``roadmap.png`` is drawn
        only when given.
    path_intervals : dict, optional
        Robot name to a list of ``{"pose": [x, y, th], "arrival": float,
        "departure": float or None, "intervals": [(lo, hi), ...]}`` for the
        nodes along its path (``hi`` may be infinite); ``intervals.png`` is
        drawn only when given.
    gif : bool
        Draw ``animation.gif``.
    pictures : bool
        Draw the PNG pictures (``snapshots.png`` and, when their data is
        given, ``roadmap.png`` and ``intervals.png``).
    frames : int, optional
        Number of GIF frames. Default: ``FPS`` (10) per simulated second up
        to the makespan, at most ``MAX_FRAMES`` (300). The GIF plays in
        real time (its frame rate follows the frame spacing, at most 50 per
        second) and holds its last frame for ``HOLD_SECONDS``.
    dpi : int
        Resolution of every picture.
    at : float, optional
        An instant to mark (a validator's collision time): ``snapshots.png``
        gets a panel at that time with the colliding footprints outlined in
        red and its time in red; the GIF frame nearest it has a red title.

    Returns
    -------
    list of pathlib.Path
        The files written, in the order above.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scene = _Scene(scenario, plan)
    written: list[Path] = []
    if pictures:
        written.append(_save_png(_snapshots(scene, dpi, at), out / "snapshots.png"))
    if gif:
        written.append(atomic_write(out / "animation.gif", lambda tmp: _animation(scene, dpi, frames, tmp, at)))
    if pictures and roadmaps:
        written.append(_save_png(_roadmaps(scene, list(roadmaps), dpi), out / "roadmap.png"))
    if pictures and path_intervals:
        written.append(_save_png(_intervals(scene, dict(path_intervals), dpi), out / "intervals.png"))
    return written
