"""Every picture of a run, drawn into a folder.

Each file is written atomically (a temporary file in the output folder, then a
rename), so a crash never leaves a half-written picture.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure
from PIL import Image

from ...util import atomic_write

from .animation import _animation, animation_frame_count
from .diagnostics import INTERVALS_PAGE, _intervals, _roadmaps
from .scene import _Scene
from .snapshots import _snapshots

__all__ = ["render_run", "INTERVALS_PAGE"]


def _png(fig: Figure, tmp: str) -> None:
    """The figure drawn once on its canvas, and that canvas written as a PNG.

    ``savefig`` would lay out and draw the figure twice; the canvas is already at ``fig.dpi``.
    """
    fig.canvas.draw()
    w, h = fig.canvas.get_width_height()
    Image.frombuffer("RGBA", (w, h), fig.canvas.buffer_rgba(), "raw", "RGBA", 0, 1).save(tmp, format="png")


def _save_png(fig: Figure, path: Path) -> Path:
    return atomic_write(path, lambda tmp: _png(fig, tmp))


def render_run(scenario, plan: dict, out_dir, *, roadmaps=None, path_intervals=None, gif=True, pictures=True,
               frames=None, dpi=100, at=None, intervals=INTERVALS_PAGE, progress=None) -> list[Path]:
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
    intervals : int or None
        How many robots ``intervals.png`` shows, those with the longest
        waits first (default ``INTERVALS_PAGE``, 12); None shows every robot.
        More than a page (12 robots) is written as ``intervals-1.png``,
        ``intervals-2.png``, ... instead.
    progress : callable, optional
        Called with a short message (``"snapshots.png"``, ``"animation.gif
        (120 frames)"``, ...) before each picture is drawn.
    gif : bool
        Draw ``animation.gif``.
    pictures : bool
        Draw the PNG pictures (``snapshots.png`` and, when their data is
        given, ``roadmap.png`` and ``intervals.png``).
    frames : int, optional
        Number of GIF frames. Default: ``FPS`` (10) per simulated second up
        to the makespan, at most ``MAX_FRAMES`` (300), and fewer for a large
        fleet (``animation_frame_count``). The GIF plays in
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
    say = progress or (lambda _msg: None)
    scene = _Scene(scenario, plan)
    written: list[Path] = []
    if pictures:
        say("snapshots.png")
        written.append(_save_png(_snapshots(scene, dpi, at), out / "snapshots.png"))
    if gif:
        n = animation_frame_count(scene.end, frames, len(scene.robots))
        say(f"animation.gif ({n} frames)")
        written.append(atomic_write(out / "animation.gif", lambda tmp: _animation(scene, dpi, n, tmp, at)))
    if pictures and roadmaps:
        say("roadmap.png")
        written.append(_save_png(_roadmaps(scene, list(roadmaps), dpi), out / "roadmap.png"))
    if pictures and path_intervals:
        say("intervals")
        for name, fig in _intervals(scene, dict(path_intervals), dpi, intervals):
            written.append(_save_png(fig, out / name))
    return written
