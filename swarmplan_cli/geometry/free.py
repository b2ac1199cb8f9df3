"""Whether two positions are joined in the free space of a translating footprint or of a disc.

Used to say why a robot's start and goal are not connected on its roadmap (fleet's reasons), not to plan.
The free space of a footprint ``F`` at a fixed heading is the set of origins where ``F`` lies inside the floor
and clear of the dilated static obstacles: the floor shrunk by ``F``'s extent minus the C-obstacles
``O ⊕ (-F)`` (as in ``corners``). The free space of a disc of radius ``r`` about the origin is the floor shrunk
by ``r`` minus the obstacles grown by ``r``.

Two verdicts are sound, each one way:

- ``apart``: the positions lie in different parts of the free space (a closed set), so no motion of that body
  joins them; for a disc grown by at most the inscribed polygon of its circle (the free space is a little too
  large), which keeps this verdict sound;
- ``joined``: they lie in one part of the free space opened by ``spare`` (the union of the discs of radius
  ``spare`` inside it), so a motion keeps at least ``spare`` clear of everything on the way, but perhaps near
  its two ends; for a disc grown by a polygon around its circle (the free space a little too small).

Neither verdict (``narrow``): joined only where less than ``spare`` is left.
"""

from __future__ import annotations

import math

import numpy as np
import shapely

from ..util import Kept
from .corners import _c_obstacles
from .shapes import place
from .static import StaticWorld

__all__ = ["APART", "JOINED", "NARROW", "disc_free_space", "footprint_free_space", "joined_in"]

APART, JOINED, NARROW = "apart", "joined", "narrow"
_QUAD = 16  # segments per quarter circle of a grown disc
_KEPT = Kept(limit=8)  # (world, what) -> (world, free space)


def _kept(world: StaticWorld, key, build):
    hit = _KEPT.get((id(world), key))
    if hit is not None and hit[0] is world:
        return hit[1]
    free = build()
    _KEPT.put((id(world), key), (world, free))
    return free


def footprint_free_space(world: StaticWorld, verts: np.ndarray, heading: float):
    """The origins where footprint ``verts`` at ``heading`` (degrees) lies inside the floor, clear of the obstacles.

    Parameters
    ----------
    world : StaticWorld
        Floor and dilated static obstacles.
    verts : numpy.ndarray
        ``(n, 2)`` body-frame footprint.
    heading : float
        Its fixed heading (degrees).

    Returns
    -------
    shapely.Geometry
        A closed set (Polygon, MultiPolygon or empty).
    """
    verts = np.ascontiguousarray(verts, dtype=float)

    def build():
        placed = place(verts, np.array([0.0, 0.0, float(heading)]))[0]
        lo, hi = placed.min(axis=0), placed.max(axis=0)
        floor = _box(-lo[0], -lo[1], world.width - hi[0], world.height - hi[1])
        if floor.is_empty or len(world.dilated) == 0:
            return floor
        return shapely.difference(floor, _c_obstacles(world.dilated, -placed))

    return _kept(world, ("footprint", verts.tobytes(), float(heading)), build)


def disc_free_space(world: StaticWorld, radius: float, outside: bool):
    """The centres where a disc of ``radius`` lies inside the floor and clear of the obstacles.

    ``outside``: the obstacles are grown by a polygon around the circle (the free space is within the true one);
    else by the polygon inscribed in it (the free space holds the true one).
    """
    r = float(radius)

    def build():
        grow = r / math.cos(math.pi / (4 * _QUAD)) if outside else r
        floor = _box(r, r, world.width - r, world.height - r)
        if floor.is_empty or len(world.dilated) == 0:
            return floor
        grown = shapely.buffer(shapely.union_all(world.dilated), grow, quad_segs=_QUAD) if grow > 0 else \
            shapely.union_all(world.dilated)
        return shapely.difference(floor, grown)

    return _kept(world, ("disc", r, bool(outside)), build)


def _box(x0: float, y0: float, x1: float, y1: float):
    return shapely.box(x0, y0, x1, y1) if x1 >= x0 and y1 >= y0 else shapely.Polygon()


def joined_in(free, a, b, spare: float) -> str:
    """Are positions ``a`` and ``b`` joined in the closed set ``free``: ``APART``, ``JOINED`` or ``NARROW``.

    Parameters
    ----------
    free : shapely.Geometry
        A free space, as :func:`footprint_free_space` or :func:`disc_free_space` give.
    a, b : sequence of float
        Positions ``(x, y, ...)``; only the first two numbers are read.
    spare : float
        Room (m) a motion must keep from everything on the way for ``JOINED``.

    Returns
    -------
    str
        ``APART`` when no part of ``free`` holds both, ``JOINED`` when one part of ``free`` opened by ``spare``
        holds both, else ``NARROW``.
    """
    pa, pb = shapely.points([float(a[0]), float(b[0])], [float(a[1]), float(b[1])])
    if not _same_part(free, pa, pb):
        return APART
    opened = shapely.buffer(shapely.buffer(free, -spare, quad_segs=_QUAD), spare, quad_segs=_QUAD)
    return JOINED if _same_part(opened, pa, pb) else NARROW


def _same_part(geom, pa, pb) -> bool:
    parts = shapely.get_parts(geom)
    if len(parts) == 0:
        return False
    in_a, in_b = shapely.covers(parts, pa), shapely.covers(parts, pb)
    return bool(np.any(in_a & in_b))
