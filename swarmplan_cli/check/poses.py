"""Bodies at poses, in numpy: placing footprints, interpolating trajectory rows, comparing poses and shapes.

The validator places footprints here itself (rotation and translation of the body vertices) and shares no
collision code with the planner.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from .tolerances import ANGLE_TOL, POSE_TOL

def _place(verts: np.ndarray, poses: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
    """``(T, N, 2)`` vertices of a body polygon at ``(T, 3)`` poses (degrees), scaled first."""
    th = np.radians(poses[:, 2])[:, None]
    c, s = np.cos(th), np.sin(th)
    bx = np.broadcast_to(verts[None, :, 0], (len(poses), len(verts)))
    by = np.broadcast_to(verts[None, :, 1], (len(poses), len(verts)))
    if scale is not None:
        bx = bx * scale[:, 0:1]
        by = by * scale[:, 1:2]
    x = poses[:, 0:1] + c * bx - s * by
    y = poses[:, 1:2] + s * bx + c * by
    return np.stack([x, y], axis=-1)


def _angle_diff(a, b):
    """Smallest absolute difference between headings, degrees (poses equal modulo 360)."""
    d = np.mod(np.asarray(a, dtype=float) - np.asarray(b, dtype=float), 360.0)
    return np.minimum(d, 360.0 - d)


def _same_pose(p, q) -> bool:
    return bool(math.hypot(p[0] - q[0], p[1] - q[1]) <= POSE_TOL and _angle_diff(p[2], q[2]) <= ANGLE_TOL)


def _fmt_pose(p) -> str:
    return f"({p[0]:.3f}, {p[1]:.3f}, {p[2]:.1f}°)"


def _interp_rows(rows: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Piecewise-linear pose at ``times`` from trajectory rows, held outside them."""
    return np.stack([np.interp(times, rows[:, 0], rows[:, c]) for c in (1, 2, 3)], axis=-1)


def _inner_radius(verts: np.ndarray) -> float:
    """Radius of the largest disc about the body origin inside the polygon (0 if the origin is outside).

    Two bodies whose such discs overlap surely collide: a cheap sure-hit test in numpy.
    """
    poly = shapely.polygons(verts)
    if not shapely.contains_xy(poly, 0.0, 0.0):
        return 0.0
    return float(shapely.distance(shapely.points(0.0, 0.0), shapely.get_exterior_ring(poly)))


def _same_shape(a, b) -> bool:
    if a.area == 0 or b.area == 0:
        return False
    return float(shapely.area(shapely.symmetric_difference(a, b))) <= 1e-9 * max(a.area, b.area, 1.0)


def _floor_room(placed: np.ndarray, width: float, height: float) -> np.ndarray:
    """How far each placed footprint ``(P, V, 2)`` keeps from the floor's walls (negative: out by that much);
    its vertices are its extremes."""
    return np.minimum(np.minimum(placed[..., 0], width - placed[..., 0]),
                      np.minimum(placed[..., 1], height - placed[..., 1])).min(axis=1)
