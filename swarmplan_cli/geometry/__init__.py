"""Shapes to polygons, placed at many poses at once, and the contact tests between them.

Takes footprint shapes (the scenario's shape models, or vertex arrays), poses ``(x, y, theta)`` (theta in
degrees) and static obstacles as polygons.
Gives vertex arrays and shapely polygons of placed footprints (``shapes``), heading and motion arithmetic
(``poses``), the static world of dilated static obstacles with its pose and motion checks (``static``), and
configuration-space contact of convex parts: Minkowski-sum half-planes and the clipping of a translating part
against them (``contact``), and poses just outside the convex corners of the configuration-space obstacles,
where a translating robot's shortest paths bend (``corners``), and whether two positions are joined in the free
space of a translating footprint or a disc (``free``, for the reasons of robots not planned).
Promises: a pose or move it calls valid keeps the footprint clear of every dilated static obstacle and inside the
floor; the contact tests are conservative (they never miss a contact, and over-report by at most a fraction of the
distance asked for, near corners).
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "corners": ["corner_poses"],
    "free": ["APART", "JOINED", "NARROW", "disc_free_space", "footprint_free_space", "joined_in"],
    "moves": ["Kinematics", "ROW_TOL", "differential_valid", "move_pieces", "move_rows", "move_segments", "move_times", "profile_times"],
    "contact": ["TOUCH", "chains", "clip", "clip_one", "clip_segments", "convex_parts", "gentle", "halfplanes", "sum_clip"],
    "poses": ["angle_delta", "interpolate_motions", "turn_between"],
    "shapes": ["circumradius", "describe_shape", "inradius", "place", "polygon_problem", "polygons", "shape_to_dict", "shape_vertices"],
    "static": ["StaticWorld"],
})
