"""The pictures of a plan: snapshots, the animation, the roadmaps and the safe intervals.

Takes a scenario and a plan document (``plan.json``, ours or another tool's: only read), and for
the diagnostic figures the roadmaps and the path intervals the planner kept.
Gives PNG snapshots (``snapshots.png``), a GIF animation (``animation.gif``), ``roadmap.png`` and
``intervals.png`` (the robots with the longest waits; more in pages ``intervals-1.png``, ...), every
robot labelled (name, or number paired with the legend in a large fleet), drawn headless (a Figure
with the Agg canvas, never pyplot) and written atomically.
Promises: the same inputs give the same bytes (same matplotlib and Pillow); the plan is not
changed; matplotlib is imported only when a picture is asked for.

Modules, in the order a picture is made: ``style`` (colours, markers), ``scene`` (robot tracks
and footprints, obstacles, collisions at an instant), ``draw`` (figure, floor, obstacles, goals,
legend), then one per picture: ``snapshots``, ``animation``, ``diagnostics`` (roadmaps, safe
intervals), and ``run`` (``render_run``, which writes them all).
"""

from ...util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "animation": ["animation_frame_count"],
    "run": ["render_run"],
    "snapshots": ["snapshot_figure", "snapshot_times"],
    "style": ["robot_colors"],
})
