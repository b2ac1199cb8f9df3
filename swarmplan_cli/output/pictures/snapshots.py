"""Snapshots of a plan: the scene at a few chosen instants, one panel each (``snapshots.png``)."""

from __future__ import annotations

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from .draw import (
    _draw_goals, _draw_static, _figure_legend, _fixed_grid, _fmt_time, _frame_axes, _grid, _label_paths,
    _legend_handles,
    _moving_patch, _new_figure, _panel_size, _robot_bodies,
)
from .scene import _Scene
from .style import ALERT, NAMES_UP_TO

__all__ = ["snapshot_times", "snapshot_figure"]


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
        ``"marked"`` (drawn in red).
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
    # a robot standing still through a loading dwell "dwells" (the table counts no wait there)
    waits = sorted(
        ((w[1], w[0], r.name + (" dwells" if any(a <= w[0] <= b for a, b in r.dwells) else " waits"))
         for r in scene.robots if (w := r.longest_wait()) is not None), reverse=True
    )
    # the two longest waits: moved onto a nearby panel, else added while there is room, else
    # replacing the nearest even time between the first and the last
    close = 0.06 * scene.end
    for _, mid, note in waits[:2]:
        free = [i for i in range(len(times)) if not times[i][1]]
        near = min(free, key=lambda i: abs(times[i][0] - mid)) if free else None
        inner = [i for i in free if 0 < i < len(times) - 1]
        if near is not None and abs(times[near][0] - mid) <= close and 0 < near < len(times) - 1:
            times[near] = (mid, note)
        elif len(times) < 6:
            times.append((mid, note))
        elif inner:
            times[min(inner, key=lambda i: abs(times[i][0] - mid))] = (mid, note)
        times.sort()
    times.sort()
    if at is not None:
        times.append((float(at), "marked"))
        times.sort()
    return times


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
    _panel(ax, scene, t, "marked" if at else "")
    _figure_legend(fig, handles, h)
    fig.canvas.draw()
    return fig, ax


def _draw_instant(ax, scene: _Scene, t: float, *, alert: bool = False) -> None:
    """Moving obstacles, trails and robots at one instant on an axes that has the static scene."""
    hit_r, hit_s, hit_m = scene.colliding(t) if alert else (set(), set(), set())
    moving = [placed[0] for placed in scene.dynamic_at([t])]
    for (name, _, _), verts in zip(scene.dynamic, moving):
        p = _moving_patch(verts)
        if name in hit_m:
            p.set_edgecolor(ALERT)
            p.set_linewidth(2.2)
        ax.add_patch(p)
    for name, verts, _ in scene.static:
        if name in hit_s:
            ax.add_patch(Polygon(verts, closed=True, fill=False, edgecolor=ALERT, lw=2.2, zorder=5))
    _draw_robots(ax, scene, t, hit_r, moving)


def _draw_robots(ax, scene: _Scene, t: float, hit_r: set, moving=()) -> None:
    """Trails up to ``t`` (one collection), bodies (outlined red when in ``hit_r``), centres and labels."""
    big = len(scene.robots) > NAMES_UP_TO
    trails = [(r.trail(0.0, t)[1], r.color) for r in scene.robots]
    trails = [(tr, c) for tr, c in trails if len(tr) > 1]
    if trails:
        ax.add_collection(LineCollection([tr for tr, _ in trails],
                                         colors=[(*c, 0.7 if big else 1.0) for _, c in trails],
                                         linewidths=0.9 if big else 1.3, zorder=5, capstyle="round"), autolim=False)
    poses = [r.poses([t])[0] for r in scene.robots]
    feet = [r.footprints([t])[0] for r in scene.robots]
    if scene.robots:
        ax.add_collection(_robot_bodies(scene.robots, feet), autolim=False)
        _label_paths(ax, scene.robots, [p[:2] for p in poses], feet, moving)
    for r, verts in zip(scene.robots, feet):
        if r.name in hit_r:  # outlined in red over its body
            ax.add_patch(Polygon(verts, closed=True, fill=False, edgecolor=ALERT, lw=2.4, zorder=6.5))
    size = scene.centre_size ** 2
    for marker in dict.fromkeys(r.marker for r in scene.robots):
        sel = [i for i, r in enumerate(scene.robots) if r.marker == marker]
        ax.scatter([poses[i][0] for i in sel], [poses[i][1] for i in sel], s=size, marker=marker,
                   c=[scene.robots[i].color for i in sel], edgecolors="k", linewidths=0.4, zorder=7)


def _panel(ax, scene: _Scene, t: float, note: str, *, xlabel=True, ylabel=True) -> None:
    """The whole scene at ``t`` on one axes, titled with the time and ``note`` (red when it is the instant `--at` marks)."""
    _frame_axes(ax, scene, xlabel=xlabel, ylabel=ylabel)
    _draw_static(ax, scene)
    _draw_goals(ax, scene)
    alert = note == "marked"
    _draw_instant(ax, scene, t, alert=alert)
    title = _fmt_time(t) + (f" ({note})" if note else "")
    ax.set_title(title, fontsize=10, color=ALERT if alert else "black")


def _snapshots(scene: _Scene, dpi: int, at) -> Figure:
    """The figure of ``snapshots.png``: a grid of panels at :func:`_snapshot_times`, one legend."""
    times = _snapshot_times(scene, at=at)
    rows, cols = _grid(len(times))
    w, h = _panel_size(scene)
    handles = _legend_handles(scene)
    fig = _new_figure(1.0, 1.0, dpi, layout=None)
    axes = _fixed_grid(fig, rows, cols, w, h, handles)
    for k, ax in enumerate(axes.flat):
        if k >= len(times):
            ax.set_visible(False)
            continue
        r, c = divmod(k, cols)
        last_in_col = k + cols >= len(times)
        _panel(ax, scene, times[k][0], times[k][1], xlabel=last_in_col, ylabel=c == 0)
        ax.tick_params(labelbottom=last_in_col, labelleft=c == 0)
    name = scene.scenario.name
    fig.suptitle(f"{name}: snapshots", fontsize=11, y=1.0 - 0.08 / fig.get_size_inches()[1], va="top")
    return fig
