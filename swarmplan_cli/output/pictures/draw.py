"""What every picture draws the same way: the figure, the floor and its obstacles, goals, patches, legends.

Figures are :class:`matplotlib.figure.Figure` objects with the Agg canvas
attached directly (:func:`_new_figure`), so nothing here touches pyplot's
global state or needs a display (see docs/design/output.md, "Headless figures").
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon, Rectangle

from ...geometry import place

from .scene import _Robot, _Scene
from .style import DILATION_EDGE, FLOOR_EDGE, MOVING_EDGE, MOVING_FACE, ROBOT_ALPHA, STATIC_FACE


def _new_figure(width_in: float, height_in: float, dpi: int, layout: str | None = "constrained") -> Figure:
    fig = Figure(figsize=(width_in, height_in), dpi=dpi, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def _panel_size(scene: _Scene, base: float = 3.4) -> tuple[float, float]:
    aspect = scene.height / scene.width
    if aspect >= 1:
        return base / min(aspect, 3.0), base
    return base, base * max(aspect, 1 / 3.0)


def _grid(n: int) -> tuple[int, int]:
    """Rows and columns of a grid of ``n`` panels."""
    if n <= 3:
        return 1, n
    if n == 4:
        return 2, 2
    cols = 3 if n <= 6 else 4
    return math.ceil(n / cols), cols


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
