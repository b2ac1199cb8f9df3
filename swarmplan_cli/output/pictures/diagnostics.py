"""The diagnostic figures: the roadmaps with the planned paths (``roadmap.png``), and the safe
intervals along each path (``intervals.png``)."""

from __future__ import annotations

import math
import textwrap

import numpy as np
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon

from ...geometry import describe_shape, place, shape_vertices

from .draw import _draw_static, _fixed_grid, _frame_axes, _grid, _legend_handles, _new_figure, _panel_size
from .scene import _Robot, _Scene

# --------------------------------------------------------------------------- roadmaps


def _roadmap_handles(scene: _Scene, roadmaps: list[dict], by_name: dict) -> list:
    """Legend of ``roadmap.png``: the scene, the robots shown on some roadmap, then the roadmap marks."""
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
        Patch(fill=False, edgecolor="0.3", lw=1.3, label="footprint of the roadmap"),
    ]
    return handles


def _draw_roadmap(ax, nodes: np.ndarray, edges: np.ndarray, rotation: bool, tick: float) -> None:
    """Edges, nodes, and with rotation a short tick along each node's heading."""
    if len(edges):
        segs = nodes[edges][:, :, :2]
        ax.add_collection(LineCollection(segs, colors="#7da7c9", linewidths=0.35, alpha=0.55, zorder=2.5))
    ax.scatter(nodes[:, 0], nodes[:, 1], s=3, color="#1f3f5f", linewidths=0, zorder=3)
    if rotation:
        th = np.radians(nodes[:, 2])
        ends = nodes[:, :2] + tick * np.column_stack([np.cos(th), np.sin(th)])
        ax.add_collection(LineCollection(np.stack([nodes[:, :2], ends], axis=1), colors="#1f3f5f",
                                         linewidths=0.5, zorder=3))


def _draw_planned_paths(ax, names: list, by_name: dict, spans: dict) -> None:
    """The planned path of each named robot where it drives on this roadmap, with its start and goal.

    ``spans[name]``: the ``(from, to)`` times of its footprint on this roadmap (``(0, inf)``: all of it); the
    start is marked when a span begins at 0, the goal when one lasts to the end, and the footprint is drawn
    where the first span begins.
    """
    for name in names:
        r = by_name.get(name)
        if r is None:
            continue
        for k, (t0, t1) in enumerate(spans.get(name) or [(0.0, math.inf)]):
            xy = _track_within(r.rows, t0, t1)
            ax.plot(xy[:, 0], xy[:, 1], color="white", lw=3.6, zorder=6, solid_capstyle="round")
            ax.plot(xy[:, 0], xy[:, 1], color=r.color, lw=2.0, zorder=6.5, marker=r.marker, ms=2.5,
                    solid_capstyle="round")
            if k == 0:
                pose = r.poses([t0])[0]
                foot = place(r.shapes[int(r.which([t0])[0])], pose[None])[0]
                ax.add_patch(Polygon(foot, closed=True, fill=False, edgecolor=r.color, lw=1.3, zorder=7.5))
            if t0 <= 0.0:
                ax.plot([xy[0, 0]], [xy[0, 1]], marker="o", ms=6, color=r.color, mec="k", mew=0.6, zorder=7)
            if r.goal is not None and not math.isfinite(t1):
                ax.plot([r.goal[0]], [r.goal[1]], marker="*", ms=10, color=r.color, mec="k", mew=0.6, zorder=7)


def _track_within(rows: np.ndarray, t0: float, t1: float) -> np.ndarray:
    """``(k, 2)`` positions of trajectory ``rows`` from ``t0`` to ``t1``, ends interpolated."""
    t = rows[:, 0]
    inside = rows[(t > t0) & (t < t1), 1:3]
    ends = [np.interp(x, t, rows[:, c]) for x in (t0, min(t1, t[-1])) for c in (1, 2)]
    return np.vstack([[ends[:2]], inside, [ends[2:]]])


NBSP = "\u00a0"


def footprint_label(shape) -> str:
    """A scenario shape in words (``geometry.describe_shape``), the spaces inside its sizes no-break spaces (a
    wrapped title never breaks ``1.2 x 0.4 m`` over two lines)."""
    text = describe_shape(shape)
    return text.replace(" x ", NBSP + "x" + NBSP).replace(" m", NBSP + "m").replace("r ", "r" + NBSP)


def _footprints(robot) -> list:
    """``(shape, where)`` of each footprint of a scenario robot, in mission order: ``where`` names the stops it is
    in force between (stops counted from 0, as in plan.json; ``""`` for a robot of one footprint)."""
    legs = robot.legs or []
    if all(leg.shape is None for leg in legs):
        return [(robot.shape, "")]
    out, shape, since = [], robot.shape, None
    for k, leg in enumerate(legs):
        if leg.shape is None:
            continue
        out.append((shape, f"to stop {k}" if since is None else f"stop {since} to {k}"))
        shape, since = leg.shape, k
    last = len(legs) - 1
    out.append((shape, f"parked at stop {since}" if since == last else f"from stop {since}"))
    return out


def _roadmap_users(scene: _Scene, rm: dict) -> tuple[str | None, list, dict]:
    """The footprint of a roadmap in words (None when not known), its users in words, and their time spans on it.

    The footprint is the roadmap's ``verts`` when given, else that of its robots when each has one footprint.
    """
    verts = rm.get("verts")
    specs = {r.name: r for r in scene.scenario.robots}
    by_name = {r.name: r for r in scene.robots}
    label, users, spans = None, [], {}
    for name in rm.get("robots", []):
        spec = specs.get(name)
        if spec is None:
            users.append(str(name))
            continue
        feet = _footprints(spec)
        if verts is None and len(feet) > 1:
            users.append(name)
            continue
        mine = [(shape, where) for shape, where in feet if verts is None or _same(shape_vertices(shape), verts)]
        if not mine:
            users.append(name)
            continue
        label = label or footprint_label(mine[0][0])
        wheres = [w for _, w in mine if w]
        users.append(f"{name} ({', '.join(wheres)})" if wheres and len(mine) < len(feet) else name)
        r = by_name.get(name)
        if r is not None and len(r.shapes) > 1:
            spans[name] = _spans(r, verts if verts is not None else shape_vertices(mine[0][0]))
    return label, users, spans


def _same(a: np.ndarray, b) -> bool:
    b = np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.allclose(a, b, atol=1e-9))


def _spans(r: _Robot, verts) -> list:
    """The ``(from, to)`` times the scene robot's footprint is ``verts``."""
    ends = list(r.starts[1:]) + [math.inf]
    out = []
    for t0, t1, shape in zip(r.starts, ends, r.shapes):
        if _same(shape, verts):
            if out and out[-1][1] == t0:
                out[-1] = (out[-1][0], t1)
            else:
                out.append((max(float(t0), 0.0), float(t1)))
    return out or [(0.0, math.inf)]


def _title_lines(label: str | None, users: list, n_nodes: int, n_edges: int, rotation: bool, width_in: float) -> list:
    """The panel title, in lines that fit ``width_in`` at the title's font size: footprint and mode, then users
    (shortened to ``+N more`` past what fits), then the roadmap's size."""
    chars = max(int(width_in * 72 / (0.6 * TITLE_SIZE)), 20)  # a character is about 0.6 em wide
    mode = "turns" if rotation else "fixed heading"
    head = f"footprint {label}, {mode}" if label else f"footprint not known, {mode}"
    lines = textwrap.wrap(head, chars)
    shown = list(users)
    while len(shown) > 1:
        more = len(users) - len(shown)
        text = ", ".join(shown) + (f" +{more} more" if more else "")
        if len(textwrap.wrap(text, chars)) <= 2:
            break
        shown.pop()
    more = len(users) - len(shown)
    lines += textwrap.wrap(", ".join(shown) + (f" +{more} more" if more else ""), chars)[:2]
    lines += textwrap.wrap(f"{n_nodes} nodes, {n_edges} edges", chars)
    return lines


TITLE_SIZE = 8.5  # pt: the panels' titles
LINE_IN = TITLE_SIZE * 1.25 / 72  # in: one line of title


def _roadmap_panel(ax, scene: _Scene, rm: dict, title: list, spans: dict, by_name: dict, tick: float, *,
                   xlabel: bool, ylabel: bool) -> None:
    """One roadmap over the static scene, the paths driven on it, titled with its footprint, users and size."""
    nodes = np.asarray(rm["nodes"], dtype=float).reshape(-1, 3)
    edges = np.asarray(rm["edges"], dtype=int).reshape(-1, 2)
    _frame_axes(ax, scene, xlabel=xlabel, ylabel=ylabel)
    _draw_static(ax, scene)
    _draw_roadmap(ax, nodes, edges, rm.get("rotation"), tick)
    _draw_planned_paths(ax, list(rm.get("robots", [])), by_name, spans)
    ax.set_title("\n".join(title), fontsize=TITLE_SIZE, linespacing=1.1)


def _roadmaps(scene: _Scene, roadmaps: list[dict], dpi: int) -> Figure:
    """The figure of ``roadmap.png``: one panel per roadmap, one legend."""
    n = len(roadmaps)
    rows, cols = _grid(n) if n != 4 else (2, 2)
    w, h = _panel_size(scene, 4.2)
    by_name = {r.name: r for r in scene.robots}
    handles = _roadmap_handles(scene, roadmaps, by_name)
    titles, spans = [], []
    for rm in roadmaps:
        label, users, span = _roadmap_users(scene, rm)
        nodes = np.asarray(rm["nodes"]).reshape(-1, 3)
        edges = np.asarray(rm["edges"]).reshape(-1, 2)
        titles.append(_title_lines(label, users, len(nodes), len(edges), bool(rm.get("rotation")), w + 0.3))
        spans.append(span)
    lines = max(len(t) for t in titles)
    fig = _new_figure(1.0, 1.0, dpi, layout=None)
    # every panel keeps its tick labels: room for them and the titles between panels
    axes = _fixed_grid(fig, rows, cols, w, h, handles, top=0.45 + lines * LINE_IN, wgap=0.45,
                       hgap=0.45 + lines * LINE_IN)
    tick = 0.015 * max(scene.width, scene.height)
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.set_visible(False)
            continue
        _roadmap_panel(ax, scene, roadmaps[k], titles[k], spans[k], by_name, tick, xlabel=k + cols >= n,
                       ylabel=k % cols == 0)
    fig.suptitle(f"{scene.scenario.name}: roadmaps and planned paths", fontsize=11,
                 y=1.0 - 0.08 / fig.get_size_inches()[1], va="top")
    return fig


# --------------------------------------------------------------------------- safe intervals


#: Robots per page of the safe-interval chart (and shown by default: the longest waits).
INTERVALS_PAGE = 12


def _interval_names(scene: _Scene, path_intervals: dict, by_name: dict, limit: int | None) -> list:
    """The robots to chart, longest wait first (ties in scenario order), at most ``limit`` (None: all).

    Only robots with a path count; all robots when none has one.
    """
    order = {r.name: i for i, r in enumerate(scene.robots)}
    names = [n for n in path_intervals if path_intervals[n]] or list(path_intervals)
    names.sort(key=lambda n: (-(by_name[n].wait if n in by_name else 0.0), order.get(n, len(order))))
    return names if limit is None else names[:max(int(limit), 1)]


def _time_limit(scene: _Scene, path_intervals: dict, names: list) -> float:
    """Right end of the time axis: a little past the last finite arrival or departure, within the horizon."""
    finite = [0.0]
    for n in names:
        for node in path_intervals[n]:
            for key in ("arrival", "departure"):
                v = node.get(key)
                if v is not None and math.isfinite(v):
                    finite.append(float(v))
    last = max(finite)
    return min(scene.horizon, last * 1.15 + 0.5) if last > 0 else scene.horizon


def _draw_path_intervals(ax, nodes: list, color, xmax: float, row_h: float = 0.24) -> None:
    """Each path node's safe intervals as bars, the time spent there, the moves, arrivals and departures.

    One collection per kind of mark: a chart of a long path would otherwise be thousands of artists.
    """
    far = xmax * 2
    bars = []
    for i, node in enumerate(nodes):
        for lo, hi in node.get("intervals", []):
            if lo < far:
                hi = min(hi, far) if math.isfinite(hi) else far
                bars.append([(lo, i - 0.35), (hi, i - 0.35), (hi, i + 0.35), (lo, i + 0.35)])
    if bars:
        ax.add_collection(PolyCollection(bars, facecolors=(*color, 0.28), edgecolors=(*color, 0.9),
                                         linewidths=0.6 if row_h >= 0.1 else 0.0,
                                         zorder=2), autolim=False)
    arr = np.array([float(nd["arrival"]) if nd.get("arrival") is not None else np.nan for nd in nodes])
    dep = np.array([float(nd["departure"]) if nd.get("departure") is not None else np.nan for nd in nodes])
    ys = np.arange(len(nodes))
    # time spent at each node (arrival to departure), then the moves between nodes
    stay = [[(a, i), (d if not math.isnan(d) else far, i)] for i, (a, d) in enumerate(zip(arr, dep))
            if not math.isnan(a)]
    moves = [[(dep[i], i), (arr[i + 1], i + 1)] for i in range(len(nodes) - 1)
             if not math.isnan(dep[i]) and not math.isnan(arr[i + 1])]
    if stay:
        ax.add_collection(LineCollection(stay, colors=[color], linewidths=2.6, zorder=4, capstyle="butt"),
                          autolim=False)
    if moves:
        ax.add_collection(LineCollection(moves, colors="0.25", linewidths=0.8, linestyles=[(0, (2, 1.5))], zorder=3),
                          autolim=False)
    ax.plot(arr, ys, ls="none", marker="o", ms=4.5, mfc="white", mec="k", mew=0.9, zorder=5)
    ax.plot(dep, ys, ls="none", marker="|", ms=9, color="k", mew=1.4, zorder=5)


def _label_path_axes(ax, name: str, nodes: list, color, row_h: float) -> None:
    """Path nodes top to bottom, as many pose labels as fit, the robot's name as title."""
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


def _interval_legend(fig: Figure) -> None:
    handles = [
        Patch(facecolor=(0.5, 0.5, 0.5, 0.28), edgecolor="0.4", label="safe interval"),
        Line2D([], [], color="0.4", lw=2.6, label="at the node"),
        Line2D([], [], ls="none", marker="o", ms=4.5, mfc="white", mec="k", label="arrival"),
        Line2D([], [], ls="none", marker="|", ms=9, color="k", mew=1.4, label="departure"),
        Line2D([], [], color="0.25", lw=0.8, ls=(0, (2, 1.5)), label="move to next node"),
    ]
    fig.legend(handles=handles, loc="lower center", ncols=5, fontsize=8, frameon=False,
               bbox_to_anchor=(fig.get_size_inches()[0] / 2, 0.05), bbox_transform=fig.dpi_scale_trans)


def _interval_page(scene: _Scene, path_intervals: dict, names: list, xmax: float, dpi: int, title: str) -> Figure:
    """One page of the safe-interval chart: one axes per robot, its path nodes against time."""
    by_name = {r.name: r for r in scene.robots}
    counts = [max(len(path_intervals[n]), 1) for n in names]
    total = sum(counts)
    # rows shrink with the page's path nodes, so a page stays within about 16 in
    row_h = min(0.24, max(0.02, min(22.0, 16.0 - 0.75 * len(names)) / max(total, 1)))
    axes = _stacked_axes([c * row_h + 0.4 for c in counts], dpi, top=0.75 if "\n" in title else 0.55)
    fig = axes[0].figure
    for ax, name in zip(axes, names):
        nodes = path_intervals[name]
        r = by_name.get(name)
        color = r.color if r is not None else (0.3, 0.3, 0.3)
        _draw_path_intervals(ax, nodes, color, xmax, row_h)
        label = f"{r.label}: waits {r.wait:.2f} s" if r is not None else name
        _label_path_axes(ax, label, nodes, color, row_h)
    for ax in axes[:-1]:
        ax.tick_params(labelbottom=False)
    axes[-1].set_xlim(0.0, xmax)
    axes[-1].set_xlabel("time (s)")
    _interval_legend(fig)
    fig.suptitle(title, fontsize=11, y=1.0 - 0.08 / fig.get_size_inches()[1], va="top")
    return fig


def _stacked_axes(heights: list, dpi: int, *, top: float, left=1.45, right=0.25, bottom=0.85, gap=0.35) -> list:
    """Axes of the given heights (in) stacked top to bottom, sharing x, in a 9 in wide figure laid out by hand.

    A layout engine would measure every tick label at each draw (docs/design/output.md); ``left``
    holds the pose labels, ``gap`` each axes' title, ``bottom`` the time axis and the legend.
    """
    height = max(bottom + sum(heights) + gap * (len(heights) - 1) + top, 2.4)
    fig = _new_figure(9.0, height, dpi, layout=None)
    axes, y = [], height - top
    for hgt in heights:
        y -= hgt
        axes.append(fig.add_axes((left / 9.0, y / height, (9.0 - left - right) / 9.0, hgt / height),
                                 sharex=axes[0] if axes else None))
        y -= gap
    return axes


def _intervals(scene: _Scene, path_intervals: dict, dpi: int, limit: int | None = INTERVALS_PAGE) -> list:
    """The pages of the safe-interval chart: ``[(file name, Figure)]``.

    The ``limit`` robots with the longest waits (None: every robot), longest first,
    :data:`INTERVALS_PAGE` per page: ``intervals.png`` when one page holds them,
    else ``intervals-1.png``, ``intervals-2.png``, ...
    """
    by_name = {r.name: r for r in scene.robots}
    every = _interval_names(scene, path_intervals, by_name, None)
    names = _interval_names(scene, path_intervals, by_name, limit)
    xmax = _time_limit(scene, path_intervals, names)
    title = f"{scene.scenario.name}: safe intervals along the paths"
    if len(names) < len(every):
        title += f"\n(the {len(names)} of {len(every)} robots with the longest waits; --intervals all for every robot)"
    pages = [names[k:k + INTERVALS_PAGE] for k in range(0, len(names), INTERVALS_PAGE)]
    if len(pages) == 1:
        return [("intervals.png", _interval_page(scene, path_intervals, pages[0], xmax, dpi, title))]
    return [(f"intervals-{k + 1}.png",
             _interval_page(scene, path_intervals, page, xmax, dpi, f"{title} (page {k + 1} of {len(pages)})"))
            for k, page in enumerate(pages)]
