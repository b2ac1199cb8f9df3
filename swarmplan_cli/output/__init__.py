"""plan.json and the pictures of a plan.

Takes a scenario and its fleet plan.
Gives the plan document of ``spec/plan-format.md`` and PNG snapshots and a GIF animation.
Promises: files are written atomically; a crash leaves no half-written file.
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "plan_json": ["plan_document", "write_json"],
    "render": ["animation_frame_count", "render_run", "robot_colors", "snapshot_figure", "snapshot_times"],
})
