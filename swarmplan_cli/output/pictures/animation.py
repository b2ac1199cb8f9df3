"""The animation of a plan (``animation.gif``).

The scene is placed once for the whole time grid; the still part (floor,
obstacles, goals, legend) is drawn once as a background, and each frame only
moves the artists (``set_xy`` on the polygon patches, new segments on the
trail collections) and draws them over it, through a subclass of
matplotlib's Pillow writer (docs/design/output.md, "The GIF by blitting").
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.animation import PillowWriter
from matplotlib.collections import LineCollection
from matplotlib.colors import to_rgb
from PIL import Image

from .draw import (
    _draw_goals, _draw_static, _figure_legend, _fmt_time, _frame_axes, _label_layout, _label_paths, _legend_handles,
    _moving_patch, _new_figure, _panel_size, _robot_bodies,
)
from .scene import _Scene
from .style import ALERT

__all__ = [
    "animation_frame_count", "FPS", "MAX_FRAMES", "FULL_FLEET", "MIN_CAP", "HOLD_SECONDS", "TRAIL_SECONDS",
    "TRAIL_BANDS", "BAND_POINTS",
]

#: GIF frames per simulated second (the default frame rate).
FPS = 10
#: Most GIF frames drawn by default (``frames`` overrides it).
MAX_FRAMES = 300
#: Seconds the last GIF frame is held before the animation loops.
HOLD_SECONDS = 1.0
#: Seconds of trail shown behind each robot in the animation.
TRAIL_SECONDS = 3.0


#: Robots up to which a GIF may have ``MAX_FRAMES``; a larger fleet gets fewer (``animation_frame_count``).
FULL_FLEET = 12
#: Fewest frames the size-aware cap goes down to.
MIN_CAP = 120


def animation_frame_count(end: float, frames: int | None = None, robots: int = 0) -> int:
    """Number of GIF frames for a plan that ends at ``end`` seconds.

    Parameters
    ----------
    end : float
        Makespan (s).
    frames : int, optional
        An explicit count; returned as given (at least 2).
    robots : int
        Robots in the scene: a frame's cost grows with them, so beyond
        ``FULL_FLEET`` the cap shrinks in proportion, down to ``MIN_CAP``.

    Returns
    -------
    int
        ``FPS`` frames per simulated second from 0 to ``end`` inclusive,
        capped at ``MAX_FRAMES`` (scaled by ``FULL_FLEET / robots`` for a
        larger fleet, at least ``MIN_CAP``), unless ``frames`` is given.
    """
    if frames is not None:
        return max(int(frames), 2)
    cap = MAX_FRAMES if robots <= FULL_FLEET else max(MIN_CAP, int(MAX_FRAMES * FULL_FLEET / robots))
    return int(min(max(math.ceil(end * FPS - 1e-9) + 1, 2), cap))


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
        snap to white or to the full colour and look dashed (docs/design/output.md, "One palette for every frame").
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


def _still_scene(scene: _Scene, dpi: int):
    """The animation's figure with what does not move (floor, obstacles, goals, legend); its axes and title."""
    w, h = _panel_size(scene, 5.0, grow=1.2)  # a frame's cost grows with its pixels
    handles = _legend_handles(scene)
    fig = _new_figure(w + 0.6, h + 0.5, dpi)
    ax = fig.add_subplot()
    _frame_axes(ax, scene)
    _draw_static(ax, scene)
    _draw_goals(ax, scene)
    _figure_legend(fig, handles, h)
    title = ax.set_title(_fmt_time(scene.end), fontsize=11)
    return fig, ax, title


#: Bands of a robot's trail in a frame, oldest faintest; each a polyline of ``BAND_POINTS`` points.
TRAIL_BANDS = 3
BAND_POINTS = 5


def _trail_points(r, times: np.ndarray) -> np.ndarray:
    """``(T, TRAIL_BANDS, BAND_POINTS, 2)``: the robot's positions over the ``TRAIL_SECONDS`` before each frame
    time, cut into bands (oldest first) that share their ends."""
    n = TRAIL_BANDS * (BAND_POINTS - 1) + 1
    back = TRAIL_SECONDS * np.linspace(1.0, 0.0, n)
    ts = np.maximum(times[:, None] - back[None, :], 0.0)
    pts = r.poses(ts.ravel())[:, :2].reshape(len(times), n, 2)
    idx = np.arange(TRAIL_BANDS)[:, None] * (BAND_POINTS - 1) + np.arange(BAND_POINTS)[None, :]
    return pts[:, idx]


class _Movers:
    """The artists that move in the animation: moving obstacles (patches), and for every robot at once
    one collection of bodies, one of trails, one set of centres per marker, and a label each.

    Footprints, positions and trails are placed for the whole time grid ``times``
    at once; :meth:`move` puts every artist where it is at frame ``k``. Few
    artists whatever the fleet: a frame's cost is mostly per artist.
    """

    def __init__(self, ax, scene: _Scene, times: np.ndarray):
        robots = scene.robots
        self.moving = scene.dynamic_at(times)
        self.moving_patches = [ax.add_patch(_moving_patch(m[0])) for m in self.moving]
        self.feet = [r.footprints(times) for r in robots]
        self.xy = np.stack([r.poses(times)[:, :2] for r in robots], axis=1) if robots else np.zeros((len(times), 0, 2))
        self.bodies = ax.add_collection(_robot_bodies(robots, [f[0] for f in self.feet]), autolim=False)
        # trail bands: (T, R * B, P, 2), a polyline each (few paths per frame), newer darker
        pts = [_trail_points(r, times) for r in robots]
        self.bands = np.concatenate(pts, axis=1) if robots else np.zeros((len(times), 0, BAND_POINTS, 2))
        alpha = 0.95 * ((np.arange(TRAIL_BANDS) + 1.0) / TRAIL_BANDS) ** 0.8
        rgba = [(*r.color, a) for r in robots for a in alpha]
        self.trails = ax.add_collection(LineCollection([], colors=rgba, linewidths=2.0, zorder=5, capstyle="butt",
                                                       joinstyle="round"), autolim=False)
        self.groups = []  # (scatter, robot indices) per centre marker
        for marker in dict.fromkeys(r.marker for r in robots):
            sel = np.array([i for i, r in enumerate(robots) if r.marker == marker])
            sc = ax.scatter(self.xy[0, sel, 0], self.xy[0, sel, 1], s=scene.centre_size ** 2, marker=marker,
                            c=[robots[i].color for i in sel], edgecolors="k", linewidths=0.4, zorder=7)
            self.groups.append((sc, sel))
        self.robots = robots
        self.ax = ax
        self.labels = [_label_paths(ax, robots, self.xy[0], [f[0] for f in self.feet], [m[0] for m in self.moving])
                       ] if robots else []
        self.sides = None  # each label's corner in the frame before (it keeps it on a tie)

    @property
    def artists(self) -> list:
        """Every moving artist, in the order they are drawn over the background."""
        return [*self.moving_patches, self.trails, self.bodies, *(g for g, _ in self.groups), *self.labels]

    def move(self, k: int, t: float) -> None:
        for patch, m in zip(self.moving_patches, self.moving):
            patch.set_xy(m[k])
        self.bodies.set_verts([f[k] for f in self.feet])
        self.trails.set_segments(self.bands[k])
        for sc, sel in self.groups:
            sc.set_offsets(self.xy[k, sel])
        for label in self.labels:
            offsets, self.sides = _label_layout(self.ax, self.robots, self.xy[k], [f[k] for f in self.feet],
                                                [m[k] for m in self.moving], self.sides)
            label.set_offsets(offsets)


def _freeze(fig, animated: list):
    """Draw the figure without its animated artists, once, and fix its layout; returns that background.

    Frames then only move the artists: the layout must not change under them.
    """
    for a in animated:
        a.set_animated(True)
    fig.canvas.draw()
    fig.set_layout_engine("none")
    return fig.canvas.copy_from_bbox(fig.bbox)


def _set_title(title, t: float, at: float | None, alert: bool) -> None:
    title.set_text(_fmt_time(t) + (f" (collision at {at:.2f} s)" if alert else ""))
    title.set_color(ALERT if alert else "black")


def _frame_rate(end: float, n: int) -> float:
    """Frames per second that play ``n`` frames over ``end`` seconds in real time (1 to 50)."""
    return max(1.0, min(50.0, (n - 1) / end)) if end > 0 else FPS


def _animation(scene: _Scene, dpi: int, frames: int | None, path: str, at: float | None = None) -> int:
    """Write the GIF to ``path``; returns the number of frames.

    With ``at``, the frame nearest that instant has its title in red.
    """
    n = animation_frame_count(scene.end, frames, len(scene.robots))
    times = np.linspace(0.0, scene.end, n)
    fig, ax, title = _still_scene(scene, dpi)
    movers = _Movers(ax, scene, times)
    animated = [title, *movers.artists]
    background = _freeze(fig, animated)
    alert = int(np.argmin(np.abs(times - at))) if at is not None else -1
    writer = _GifWriter(fps=_frame_rate(scene.end, n), artists=animated, background=background,
                        tints=[r.color for r in scene.robots] + [to_rgb(ALERT)], hold_ms=int(HOLD_SECONDS * 1000))
    with writer.saving(fig, path, dpi):
        for k in range(n):
            _set_title(title, times[k], at, k == alert)
            movers.move(k, times[k])
            writer.grab_frame()
    return n
