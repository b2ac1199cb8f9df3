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
    _draw_goals, _draw_static, _figure_legend, _fmt_time, _frame_axes, _legend_handles, _moving_patch,
    _new_figure, _panel_size, _robot_patch,
)
from .scene import _Scene
from .style import ALERT

__all__ = ["animation_frame_count", "FPS", "MAX_FRAMES", "HOLD_SECONDS", "TRAIL_SECONDS"]

#: GIF frames per simulated second (the default frame rate).
FPS = 10
#: Most GIF frames drawn by default (``frames`` overrides it).
MAX_FRAMES = 300
#: Seconds the last GIF frame is held before the animation loops.
HOLD_SECONDS = 1.0
#: Seconds of trail shown behind each robot in the animation.
TRAIL_SECONDS = 3.0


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
    w, h = _panel_size(scene, 5.0)
    handles = _legend_handles(scene)
    fig = _new_figure(w + 0.6, h + 0.5, dpi)
    ax = fig.add_subplot()
    _frame_axes(ax, scene)
    _draw_static(ax, scene)
    _draw_goals(ax, scene)
    _figure_legend(fig, handles, h)
    title = ax.set_title(_fmt_time(scene.end), fontsize=11)
    return fig, ax, title


def _set_trail(trail: LineCollection, r, t: float) -> None:
    """The last ``TRAIL_SECONDS`` of robot ``r``'s track at ``t``: newer segments darker, older faded out."""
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


class _Movers:
    """The artists that move in the animation (moving obstacles, robots, their trails and centres).

    Footprints and positions are placed for the whole time grid ``times`` at
    once; :meth:`move` puts every artist where it is at frame ``k``.
    """

    def __init__(self, ax, scene: _Scene, times: np.ndarray):
        self.robots = scene.robots
        self.moving = scene.dynamic_at(times)
        self.moving_patches = [ax.add_patch(_moving_patch(m[0])) for m in self.moving]
        self.robot_feet = [r.footprints(times) for r in scene.robots]
        self.robot_xy = [r.poses(times)[:, :2] for r in scene.robots]
        self.robot_patches = [ax.add_patch(_robot_patch(r, feet[0])) for r, feet in zip(scene.robots, self.robot_feet)]
        self.trails = [
            ax.add_collection(LineCollection([], linewidths=2.0, zorder=5, capstyle="butt", joinstyle="round"))
            for _ in scene.robots
        ]
        self.centres = [
            ax.plot([], [], marker=r.marker, ms=scene.centre_size, color=r.color, mec="k", mew=0.4, ls="none",
                    zorder=7)[0]
            for r in scene.robots
        ]

    @property
    def artists(self) -> list:
        """Every moving artist, in the order they are drawn over the background."""
        return [*self.moving_patches, *self.trails, *self.robot_patches, *self.centres]

    def move(self, k: int, t: float) -> None:
        for patch, m in zip(self.moving_patches, self.moving):
            patch.set_xy(m[k])
        for r, patch, feet, xy, trail, centre in zip(self.robots, self.robot_patches, self.robot_feet, self.robot_xy,
                                                     self.trails, self.centres):
            patch.set_xy(feet[k])
            centre.set_data([xy[k, 0]], [xy[k, 1]])
            _set_trail(trail, r, t)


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
    n = animation_frame_count(scene.end, frames)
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
