"""Footprints: shape specifications to simple polygons, placed at many poses at once.

Everything here works on raw vertex arrays with numpy; shapely 2 geometry
arrays are made from them in one vectorized call. Angles in poses are degrees,
as in the scenario files.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from ..util import Kept

__all__ = [
    "shape_vertices",
    "shape_to_dict",
    "circumradius",
    "inradius",
    "Extent",
    "extent",
    "oriented_boxes",
    "boxes_apart",
    "place",
    "polygons",
    "polygon_problem",
]


def _ccw(verts: np.ndarray) -> np.ndarray:
    x, y = verts[:, 0], verts[:, 1]
    signed = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    return verts if signed >= 0 else verts[::-1].copy()


def _regular(n: int, radius: float) -> np.ndarray:
    phi = 2.0 * np.pi * np.arange(n) / n
    return np.column_stack([radius * np.cos(phi), radius * np.sin(phi)])


def shape_vertices(shape) -> np.ndarray:
    """Return the body-frame polygon of a shape specification.

    Parameters
    ----------
    shape : object
        A scenario shape (the pydantic ``Shape`` model or anything with the
        same attributes): exactly one of ``polygon``, ``rectangle``,
        ``regular``, ``circle`` or ``ellipse`` is set; an optional ``rotate``
        (degrees, beside the kind or inside its mapping) turns the polygon
        counter-clockwise about the body origin.

    Returns
    -------
    numpy.ndarray
        ``(N, 2)`` float array of vertices in counter-clockwise order, not
        closed (the first vertex is not repeated). ``circle`` and ``ellipse``
        give the regular polygon that circumscribes the true curve.

    Examples
    --------
    >>> from types import SimpleNamespace as S
    >>> v = shape_vertices(S(polygon=None, rectangle=S(width=2.0, height=1.0),
    ...                      regular=None, circle=None, ellipse=None))
    >>> v.tolist()
    [[-1.0, -0.5], [1.0, -0.5], [1.0, 0.5], [-1.0, 0.5]]

    A frozen scenario shape gets one read-only array, kept for it.
    """
    frozen = bool(getattr(shape, "model_config", {}).get("frozen"))
    if frozen:
        hit = _VERTS.get(id(shape))
        if hit is not None and hit[0] is shape:
            return hit[1]
    verts = _vertices(shape)
    if frozen:
        verts.flags.writeable = False
        _VERTS.put(id(shape), (shape, verts))  # holding the shape keeps its id from being reused
    return verts


VERTS_KEPT = 1024
_VERTS = Kept(limit=VERTS_KEPT)  # id of a frozen shape -> (the shape, its vertices)


def _vertices(shape) -> np.ndarray:
    if getattr(shape, "polygon", None) is not None:
        verts = np.asarray(shape.polygon, dtype=float).reshape(-1, 2)
    elif getattr(shape, "rectangle", None) is not None:
        w, h = shape.rectangle.width / 2.0, shape.rectangle.height / 2.0
        verts = np.array([[-w, -h], [w, -h], [w, h], [-w, h]], dtype=float)
    elif getattr(shape, "regular", None) is not None:
        verts = _regular(int(shape.regular.sides), float(shape.regular.radius))
    elif getattr(shape, "circle", None) is not None:
        n = int(shape.circle.points)
        verts = _regular(n, float(shape.circle.radius) / np.cos(np.pi / n))
    elif getattr(shape, "ellipse", None) is not None:
        n = int(shape.ellipse.points)
        unit = _regular(n, 1.0 / np.cos(np.pi / n))
        verts = unit * np.array([shape.ellipse.width / 2.0, shape.ellipse.height / 2.0])
    else:
        raise ValueError("shape has no kind set")
    turn = _rotation_of(shape)
    if turn:
        th = np.radians(turn)
        c, s = np.cos(th), np.sin(th)
        verts = verts @ np.array([[c, s], [-s, c]])  # counter-clockwise about the body origin
    return _ccw(verts)


def _rotation_of(shape) -> float:
    """The shape's ``rotate`` (deg): beside its kind, or inside the kind's mapping; 0 when neither is given."""
    turn = getattr(shape, "rotate", None)
    if turn is None:
        for kind in ("rectangle", "regular", "circle", "ellipse"):
            spec = getattr(shape, kind, None)
            if spec is not None:
                turn = getattr(spec, "rotate", None)
                break
    return float(turn or 0.0)


_POLYGON_NAMES = {3: "triangle", 4: "square", 5: "pentagon", 6: "hexagon", 8: "octagon"}


def describe_shape(shape) -> str:
    """A scenario shape in words, with its size: ``"rectangle 1.2 x 0.4 m"``, ``"octagon r 0.3 m"``.

    Parameters
    ----------
    shape : scenario.Shape

    Returns
    -------
    str
        Its kind and size (m) as the scenario gives them (a polygon: its vertices and extent), and its
        ``rotate`` when it has one.
    """
    if getattr(shape, "rectangle", None) is not None:
        text = f"rectangle {shape.rectangle.width:g} x {shape.rectangle.height:g} m"
    elif getattr(shape, "regular", None) is not None:
        sides = int(shape.regular.sides)
        text = f"{_POLYGON_NAMES.get(sides, f'{sides}-gon')} r {shape.regular.radius:g} m"
    elif getattr(shape, "circle", None) is not None:
        text = f"circle r {shape.circle.radius:g} m"
    elif getattr(shape, "ellipse", None) is not None:
        text = f"ellipse {shape.ellipse.width:g} x {shape.ellipse.height:g} m"
    else:
        verts = shape_vertices(shape)
        w, h = np.ptp(verts, axis=0)
        text = f"polygon of {len(verts)} vertices, {w:.3g} x {h:.3g} m"
    turn = _rotation_of(shape)
    return text + (f", turned {turn:g} deg" if turn else "")


def shape_to_dict(shape) -> dict:
    """The shape as a plain mapping in the scenario format (for plan.json)."""
    if hasattr(shape, "model_dump"):
        return shape.model_dump(exclude_none=True)
    return dict(shape)


def polygon_problem(verts: np.ndarray) -> str | None:
    """Why a vertex list is not a simple polygon of positive area, or None when it is."""
    verts = np.asarray(verts, dtype=float)
    if len(verts) < 3:
        return "needs at least 3 points"
    if len(np.unique(verts, axis=0)) != len(verts):
        return "repeats a point"
    centred = verts - verts.mean(axis=0)
    if np.linalg.matrix_rank(centred, tol=1e-12 * max(1.0, float(np.abs(centred).max()))) < 2:
        return "has zero area"
    poly = shapely.Polygon(verts)
    if not poly.is_valid:
        return "crosses itself"
    if poly.area <= 1e-12:
        return "has zero area"
    return None


def circumradius(verts: np.ndarray) -> float:
    """Largest distance of a vertex from the body origin."""
    return float(np.max(np.hypot(verts[:, 0], verts[:, 1])))


def inradius(verts: np.ndarray) -> float:
    """Radius of the largest disc about the body origin inside the polygon (0 when the origin is outside)."""
    poly = shapely.Polygon(verts)
    origin = shapely.Point(0.0, 0.0)
    if not poly.contains(origin):
        return 0.0
    return float(poly.exterior.distance(origin))


@dataclass(frozen=True)
class Extent:
    """Bounds of a footprint about its body origin, for broad-phase tests.

    ``radius`` bounds it from outside (circumradius), ``inner`` from inside
    (a disc about the origin, 0 when the origin is outside), and the body-frame
    box ``centre +- half`` contains it.
    """

    radius: float
    inner: float
    centre: tuple[float, float]
    half: tuple[float, float]


def extent(verts: np.ndarray) -> Extent:
    """The :class:`Extent` of a body-frame polygon."""
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    return Extent(circumradius(verts), inradius(verts), tuple((0.5 * (lo + hi)).tolist()), tuple((0.5 * (hi - lo)).tolist()))


def oriented_boxes(ext: Extent, poses: np.ndarray, scale: np.ndarray | None = None, grow=0.0) -> np.ndarray:
    """``(P, 5)`` boxes ``[cx, cy, angle_rad, half_x, half_y]`` containing the footprint at each pose, grown by ``grow``."""
    poses = np.atleast_2d(poses)
    s = np.ones((len(poses), 2)) if scale is None else np.atleast_2d(scale)
    th = np.radians(poses[:, 2])
    c, si = np.cos(th), np.sin(th)
    ox, oy = ext.centre[0] * s[:, 0], ext.centre[1] * s[:, 1]
    return np.column_stack([
        poses[:, 0] + c * ox - si * oy,
        poses[:, 1] + si * ox + c * oy,
        th,
        ext.half[0] * s[:, 0] + grow,
        ext.half[1] * s[:, 1] + grow,
    ])


def boxes_apart(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Which pairs of oriented boxes ``a[k]``, ``b[k]`` are disjoint (separating-axis test)."""
    ua = np.stack([np.cos(a[:, 2]), np.sin(a[:, 2])], axis=1)
    va = np.stack([-ua[:, 1], ua[:, 0]], axis=1)
    ub = np.stack([np.cos(b[:, 2]), np.sin(b[:, 2])], axis=1)
    vb = np.stack([-ub[:, 1], ub[:, 0]], axis=1)
    d = b[:, :2] - a[:, :2]
    apart = np.zeros(len(a), dtype=bool)
    for axis in (ua, va, ub, vb):
        ra = a[:, 3] * np.abs(np.sum(ua * axis, 1)) + a[:, 4] * np.abs(np.sum(va * axis, 1))
        rb = b[:, 3] * np.abs(np.sum(ub * axis, 1)) + b[:, 4] * np.abs(np.sum(vb * axis, 1))
        apart |= np.abs(np.sum(d * axis, 1)) > ra + rb
    return apart


def place(verts: np.ndarray, poses: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
    """Place a body-frame polygon at many poses at once.

    Parameters
    ----------
    verts : numpy.ndarray
        ``(N, 2)`` body-frame vertices.
    poses : numpy.ndarray
        ``(P, 3)`` poses ``[x, y, theta_deg]`` (or ``(3,)`` for one pose).
    scale : numpy.ndarray, optional
        ``(P, 2)`` scale factors along the body axes, applied before the
        rotation (about the body origin). Default: no scaling.

    Returns
    -------
    numpy.ndarray
        ``(P, N, 2)`` placed vertices.
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    th = np.radians(poses[:, 2])
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    bx = np.broadcast_to(verts[:, 0], (len(poses), len(verts)))
    by = np.broadcast_to(verts[:, 1], (len(poses), len(verts)))
    if scale is not None:
        scale = np.atleast_2d(np.asarray(scale, dtype=float))
        bx = bx * scale[:, 0:1]
        by = by * scale[:, 1:2]
    x = poses[:, 0:1] + c * bx - s * by
    y = poses[:, 1:2] + s * bx + c * by
    return np.stack([x, y], axis=-1)


def polygons(placed: np.ndarray) -> np.ndarray:
    """Shapely polygons from an ``(P, N, 2)`` array of placed vertices."""
    return shapely.polygons(np.asarray(placed, dtype=float))
