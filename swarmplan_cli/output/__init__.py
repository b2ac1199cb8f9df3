"""plan.json and the pictures of a plan.

Takes a scenario and its fleet plan (pictures: any plan document, only read).
Gives the plan document of ``spec/plan-format.md`` (``plan_json``), its exports (``exports``: CSV
samples, ROS ``nav_msgs/Path`` YAML) and, in ``pictures/``, PNG snapshots,
a GIF animation and the diagnostic figures (roadmaps, safe intervals along the paths).
Promises: files are written atomically, a crash leaves no half-written file; pictures only read the
plan; loading this package pulls in no matplotlib until a picture is asked for.
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "plan_json": ["plan_document", "write_json"],
    "exports": ["EXPORT_FORMATS", "Samples", "plan_samples", "planned_before", "resample_trajectory", "ros_path_yaml", "write_csv",
                "write_ros_paths"],
    "pictures": ["animation_frame_count", "render_run", "robot_colors", "snapshot_figure", "snapshot_times"],
})
