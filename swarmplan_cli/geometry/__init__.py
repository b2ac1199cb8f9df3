"""Shapes to polygons, placed at many poses at once, and the contact tests between them.

Takes footprint shapes (the scenario's shape models, or vertex arrays) and poses ``(x, y, theta)``.
Gives vertex arrays, shapely polygons, the static world (dilated static obstacles, pose and move checks)
and configuration-space contact of convex parts (half-planes, clipping of a translating part).
Promises: a pose or move it calls valid keeps the footprint clear of every dilated static obstacle.
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "contact": ["TOUCH", "chains", "clip", "clip_one", "clip_segments", "convex_parts", "gentle", "halfplanes", "sum_clip"],
    "shapes": ["circumradius", "inradius", "place", "polygon_problem", "polygons", "shape_to_dict", "shape_vertices"],
    "static": ["StaticWorld", "angle_delta", "interpolate_motions", "turn_between"],
})
