"""What every picture draws the same way: the figure, the floor and its obstacles, goals, patches, legends.

Figures are :class:`matplotlib.figure.Figure` objects with the Agg canvas
attached directly (:func:`_new_figure`), so nothing here touches pyplot's
global state or needs a display (see docs/design/output.md, "Headless figures").
"""

from __future__ import annotations

import functools
import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection, PathCollection, PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon, Rectangle
from matplotlib.textpath import TextPath
from matplotlib.transforms import Affine2D

from ...geometry import place

from .scene import _Robot, _Scene
from .style import (
    DILATION_EDGE, FLOOR_EDGE, MOVING_EDGE, MOVING_FACE, NAMES_UP_TO, ROBOT_ALPHA, STATIC_FACE, label_color,
)


def _new_figure(width_in: float, height_in: float, dpi: int, layout: str | None = "constrained") -> Figure:
    fig = Figure(figsize=(width_in, height_in), dpi=dpi, layout=layout)
    FigureCanvasAgg(fig)
    return fig


def _panel_size(scene: _Scene, base: float = 3.4, grow: float = 1.4) -> tuple[float, float]:
    """Width and height (in) of a drawing of the floor, ``base`` on its longer side (``grow`` times that for a
    large fleet: room for the robots' numbers)."""
    if len(scene.robots) > NAMES_UP_TO:
        base *= grow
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
    if scene.static:
        # one collection: a drawing's cost grows with its artists, not their vertices
        ax.add_collection(PolyCollection([v for _, v, _ in scene.static], facecolors=STATIC_FACE,
                                         edgecolors=STATIC_FACE, linewidths=0.5, zorder=2), autolim=False)


def _draw_goals(ax, scene: _Scene) -> None:
    """Every goal footprint dashed in its robot's colour, intermediate stops as crosses (one artist each)."""
    goals = [r for r in scene.robots if r.goal is not None]
    if goals:
        verts = [place(r.goal_verts, np.asarray(r.goal, dtype=float))[0] for r in goals]
        ax.add_collection(PolyCollection(verts, facecolors="none", edgecolors=[r.color for r in goals],
                                         linewidths=1.0, linestyles=[(0, (3, 2))], zorder=3), autolim=False)
    stops = [(s[0], s[1], r.color) for r in scene.robots for s in r.stops]
    if stops:
        ax.scatter([s[0] for s in stops], [s[1] for s in stops], marker="x", s=25, c=[s[2] for s in stops],
                   linewidths=1.2, zorder=3)


#: The corners a label may take beside its body, in the order preferred: up-right first.
LABEL_SIDES = np.array([[1.0, 1.0], [-1.0, 1.0], [1.0, -1.0], [-1.0, -1.0]])
LABEL_GAP_PT = 1.5  # between the body and its label


def _label_size(r: _Robot) -> float:
    return 6.5 if r.numbered else 7.5


def _label_paths(ax, robots: list, xy, feet, moving=()) -> PathCollection:
    """Each robot's name (its number in a large fleet) beside its body; one artist.

    The labels are glyph outlines (``TextPath``) in points, placed at offsets in metres, so
    a frame moves them all with ``set_offsets`` and draws them at the cost of one
    collection (a text artist costs a layout and a rendering each time it is drawn). Where each goes:
    :func:`_label_layout` (``xy`` the robots' centres, ``feet`` their footprints placed, ``moving`` the moving
    obstacles placed, at that instant).
    """
    paths = [_glyphs(r.tag, _label_size(r)) for r in robots]
    offsets, _ = _label_layout(ax, robots, xy, feet, moving)
    col = PathCollection(paths, offsets=offsets, offset_transform=ax.transData,
                         facecolors=[label_color(r.color) for r in robots], edgecolors="none", zorder=8)
    col.set_transform(Affine2D().scale(1 / 72) + ax.figure.dpi_scale_trans)
    col.set_clip_on(False)  # a label that fits nowhere inside the frame is still drawn whole
    return ax.add_collection(col, autolim=False)


@functools.lru_cache(maxsize=4096)
def _glyphs(text: str, size: float) -> TextPath:
    """The outline of ``text`` at ``size`` points (made once: every panel and frame reuses it)."""
    return TextPath((0, 0), text, size=size)


def _label_layout(ax, robots: list, xy, feet, moving=(), previous: np.ndarray | None = None):
    """Where each label goes (m): beside its body at a corner that keeps it inside the frame, off other bodies.

    Each label is tried at the four corners of its body (:data:`LABEL_SIDES`), starting at the footprint's vertex
    farthest that way (plus a small gap), so that it touches its own body whatever its shape and heading. A
    corner whose label would leave the axes (past the floor's right edge into the next panel or off the figure,
    above the top into the panel's title) is taken only when none fits; among the others, the one whose label box
    meets fewest other bodies, robots and moving obstacles (:func:`_crowding`), then the label's ``previous``
    corner (frames of a GIF: no label jumps about on a tie), then up-right.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Its limits and its scale at this figure's layout say how large a label is in metres.
    robots : list of _Robot
    xy : array_like
        ``(R, 2)`` centres.
    feet : list of numpy.ndarray
        Each robot's footprint placed, ``(N_i, 2)``.
    moving : list of numpy.ndarray, optional
        Each moving obstacle placed, ``(N_j, 2)``.
    previous : numpy.ndarray, optional
        ``(R,)`` corner of each label in the frame before.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``(R, 2)`` offsets of the glyph outlines (their origin, in metres) and ``(R,)`` the corner taken.
    """
    n = len(robots)
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    if n == 0:
        return np.zeros((0, 2)), np.zeros(0, dtype=int)
    ax.apply_aspect()  # the scale of the laid-out axes (an equal aspect shrinks the box at drawing time)
    corners = ax.transData.transform([[0.0, 0.0], [1.0, 1.0]])
    per_pt = ax.figure.dpi / 72.0 / np.abs(corners[1] - corners[0])  # m per point (pixels per point / per m)
    ext = np.array([_glyph_extents(r.tag, _label_size(r)) for r in robots])  # (R, 4) in points
    size = (ext[:, 2:] - ext[:, :2]) * per_pt  # (R, 2) in metres
    gap = LABEL_GAP_PT * per_pt
    # the footprint's vertex farthest towards each corner
    anchor = np.stack([f[np.argmax(f @ LABEL_SIDES.T, axis=0)] for f in feet]) + LABEL_SIDES * gap  # (R, 4, 2)
    lo = np.where(LABEL_SIDES > 0, anchor, anchor - size[:, None, :])  # (R, 4, 2) box corners
    hi = lo + size[:, None, :]
    (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    inside = (lo[..., 0] >= x0) & (hi[..., 0] <= x1) & (lo[..., 1] >= y0) & (hi[..., 1] <= y1)
    score = np.where(inside, 0.0, 1e6)
    if n + len(moving) > 1:
        score += _crowding(xy, feet, moving, lo, hi, 2.0 * float(np.max(gap)))
    score += 1e-3 * np.arange(len(LABEL_SIDES))  # up-right first on a tie
    if previous is not None:
        score[np.arange(n), previous] -= 0.5  # then the corner it had
    side = np.argmin(score, axis=1)
    box = lo[np.arange(n), side]
    return box - ext[:, :2] * per_pt, side


def _crowding(xy: np.ndarray, feet: list, moving, lo: np.ndarray, hi: np.ndarray, spare: float) -> np.ndarray:
    """``(R, 4)``: how many other bodies (robots, then moving obstacles) each label box ``lo``-``hi`` meets.

    A body is its disc about its centre through its farthest vertex, grown by ``spare``; only pairs of bodies
    near enough for that to happen are tested (a k-d tree's pairs), so a frame costs about the fleet's size.
    """
    from scipy.spatial import cKDTree

    n = len(xy)
    centres = np.concatenate([xy, np.array([m.mean(axis=0) for m in moving]).reshape(-1, 2)])
    radius = np.array([np.max(np.hypot(*(f - c).T)) for f, c in zip([*feet, *moving], centres)]) + spare
    far = np.max(np.hypot(*(np.maximum(np.abs(lo - xy[:, None]), np.abs(hi - xy[:, None]))).reshape(-1, 2).T))
    pairs = cKDTree(centres).query_pairs(far + float(radius.max()), output_type="ndarray")
    i = np.concatenate([pairs[:, 0], pairs[:, 1]])  # both ways round; only robots have labels
    j = np.concatenate([pairs[:, 1], pairs[:, 0]])
    i, j = i[i < n], j[i < n]
    near = np.clip(centres[j][:, None, :], lo[i], hi[i])  # (P, 4, 2): each box's point nearest the other centre
    meets = np.sum((near - centres[j][:, None, :]) ** 2, axis=-1) < radius[j][:, None] ** 2
    return np.stack([np.bincount(i, weights=meets[:, c], minlength=n) for c in range(lo.shape[1])], axis=1)


@functools.lru_cache(maxsize=4096)
def _glyph_extents(text: str, size: float) -> tuple:
    """``(x0, y0, x1, y1)`` of :func:`_glyphs`' outline (points, about its origin on the baseline)."""
    b = _glyphs(text, size).get_extents()
    return (b.x0, b.y0, b.x1, b.y1)


def _moving_patch(verts) -> Polygon:
    return Polygon(verts, closed=True, facecolor=MOVING_FACE, edgecolor=MOVING_EDGE, hatch="////", lw=0.9, zorder=4)


def _robot_bodies(robots: list, feet: list) -> PolyCollection:
    """The robots' bodies, placed footprints ``feet``, filled in their colours: one artist for a whole fleet."""
    return PolyCollection(feet, facecolors=[(*r.color, ROBOT_ALPHA) for r in robots],
                          edgecolors=[r.color for r in robots], linewidths=1.3, zorder=6)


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
    fig.set_size_inches(w + width + 0.3, h)  # the measure can be short by a few pixels at a low dpi


def _fixed_grid(fig: Figure, rows: int, cols: int, w: float, h: float, handles: list, *, left=0.6, bottom=0.5,
                top=0.6, wgap=0.2, hgap=0.4) -> np.ndarray:
    """A ``rows`` x ``cols`` grid of ``w`` x ``h`` in axes sharing x and y, laid out by hand, and the legend on
    the right; the figure (made with ``layout=None``) is sized to hold them.

    The layout is arithmetic in inches: a layout engine would measure every tick label at
    each draw, which is most of the cost of a figure of many panels (docs/design/output.md).
    Axes are returned in a ``(rows, cols)`` array; ``left`` holds the y tick labels,
    ``bottom`` the x ones, ``top`` the figure title and the first row's titles, ``hgap`` a
    row's titles.
    """
    grid_w = left + cols * w + (cols - 1) * wgap
    height = bottom + rows * h + (rows - 1) * hgap + top
    fig.set_size_inches(grid_w + 0.15, height)
    legend = fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(grid_w + 0.1, height - top + 0.3),
                        bbox_transform=fig.dpi_scale_trans, fontsize=8, frameon=False, handlelength=1.8,
                        ncols=_legend_columns(handles, rows * h), borderaxespad=0.0)
    width = legend.get_window_extent(renderer=fig.canvas.get_renderer()).width / fig.dpi
    total_w = grid_w + 0.1 + width + 0.3  # the measure can be short by a few pixels at a low dpi
    fig.set_size_inches(total_w, height)
    axes = np.empty((rows, cols), dtype=object)
    first = None
    for r in range(rows):
        for c in range(cols):
            x0 = left + c * (w + wgap)
            y0 = bottom + (rows - 1 - r) * (h + hgap)
            ax = fig.add_axes((x0 / total_w, y0 / height, w / total_w, h / height), sharex=first, sharey=first)
            first = first or ax
            axes[r, c] = ax
    return axes


def _fmt_time(t: float) -> str:
    return f"t = {t:.2f} s"
