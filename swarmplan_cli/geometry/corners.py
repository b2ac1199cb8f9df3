"""Poses at the corners of the configuration-space obstacles of a translating footprint.

A shortest path of a translating robot among polygons bends only at vertices
of the obstacles grown by the footprint (the configuration-space, or C-,
obstacles); between them it is straight. A roadmap's nodes lie at random
(a PRM) or at cell centres, never at those corners, so its paths bend a little
away from them. Poses just outside the corners, offered to the roadmap's
straight moves, let a path bend where the true shortest path does
(docs/design/geometry.md, 'Corner poses').

The C-obstacle of a dilated obstacle ``O`` for a footprint ``F`` at heading
``theta`` is ``O ⊕ (-F(theta))``. For a convex part ``Q`` of ``-F`` it is
``O + q`` (any one vertex ``q`` of ``Q``) together with the convex hulls of
every boundary edge of ``O`` swept by ``Q``; the union over the parts is the
whole.
"""

from __future__ import annotations

import numpy as np
import shapely

from ..util import Kept
from .contact import convex_parts
from .shapes import place
from .static import StaticWorld

__all__ = ["corner_poses"]

_KEPT = Kept(limit=16)  # (world, footprint, heading, offset) -> poses


def corner_poses(world: StaticWorld, verts: np.ndarray, heading: float, offset: float,
                 spacing: float = 0.0) -> np.ndarray:
    """Valid poses ``offset`` outside each corner of the C-obstacles of ``verts`` at ``heading``.

    Parameters
    ----------
    world : StaticWorld
        Floor and dilated static obstacles.
    verts : numpy.ndarray
        ``(n, 2)`` body-frame footprint.
    heading : float
        The footprint's fixed heading (degrees).
    offset : float
        How far outside the C-obstacles the poses lie (m), off both edges at each corner.
    spacing : float, optional
        Corners closer than about this (m) give one pose: the many short edges of a rounded corner (the
        dilation's arcs) give a few poses, not one per vertex.

    Returns
    -------
    numpy.ndarray
        ``(k, 3)`` poses ``(x, y, heading)`` that are valid in ``world``, in a
        fixed order (the same world and footprint give the same poses).
    """
    verts = np.ascontiguousarray(verts, dtype=float)
    key = (id(world), verts.tobytes(), float(heading), float(offset), float(spacing))
    hit = _KEPT.get(key)
    if hit is not None and hit[0] is world:
        return hit[1]
    poses = _corner_poses(world, verts, float(heading), float(offset), float(spacing))
    poses.setflags(write=False)
    _KEPT.put(key, (world, poses))
    return poses


def _corner_poses(world: StaticWorld, verts: np.ndarray, heading: float, offset: float, spacing: float) -> np.ndarray:
    if len(world.dilated) == 0:
        return np.zeros((0, 3))
    c_obstacles = shapely.get_parts(_c_obstacles(world.dilated, -place(verts, np.array([0.0, 0.0, heading]))[0]))
    xy = _convex_corners(c_obstacles, offset)
    xy = xy[(xy[:, 0] >= 0) & (xy[:, 0] <= world.width) & (xy[:, 1] >= 0) & (xy[:, 1] <= world.height)]
    if spacing > 0.0 and len(xy):  # one corner per cell of a grid of that spacing (the first in ring order)
        _, first = np.unique(np.floor(xy / spacing).astype(np.int64), axis=0, return_index=True)
        xy = xy[np.sort(first)]
    xy = np.unique(np.round(xy, 12), axis=0)
    poses = np.column_stack([xy, np.full(len(xy), heading)])
    return poses[world.poses_valid(verts, poses)] if len(poses) else poses


def _convex_corners(polys: np.ndarray, offset: float) -> np.ndarray:
    """The points ``offset`` out from both edges at every corner of ``polys`` where the polygon is convex.

    Shortest paths bend only there. Walking a ring, the polygon lies left where the ring is an exterior
    walked counter-clockwise or a hole walked clockwise (``side`` +1), right otherwise; a corner is convex
    where the walk turns towards the polygon.
    """
    rings, owner = shapely.get_rings(polys, return_index=True)
    exterior = np.concatenate([[True], owner[1:] != owner[:-1]]) if len(owner) else np.zeros(0, dtype=bool)
    out = []
    for ring, ext in zip(rings, exterior):
        pts = shapely.get_coordinates(ring)[:-1]  # the last point repeats the first
        if len(pts) < 3:
            continue
        nxt = np.roll(pts, -1, axis=0)
        area = 0.5 * np.sum(pts[:, 0] * nxt[:, 1] - nxt[:, 0] * pts[:, 1])
        side = np.sign(area) * (1.0 if ext else -1.0)
        e_out = nxt - pts
        e_out /= np.maximum(np.hypot(e_out[:, 0], e_out[:, 1]), 1e-300)[:, None]
        e_in = np.roll(e_out, 1, axis=0)  # the edge arriving at each point
        turn = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
        convex = turn * side > 1e-12
        n_in = side * np.column_stack([e_in[:, 1], -e_in[:, 0]])  # away from the polygon
        n_out = side * np.column_stack([e_out[:, 1], -e_out[:, 0]])
        mitre = (n_in + n_out) / np.maximum(1.0 + np.sum(n_in * n_out, axis=1), 0.1)[:, None]
        out.append((pts + offset * mitre)[convex])
    return np.concatenate(out) if out else np.zeros((0, 2))


def _c_obstacles(obstacles: np.ndarray, reflected: np.ndarray):
    """The union of ``obstacles ⊕ reflected`` (``reflected``: the footprint turned and mirrored through its origin).

    For a convex part ``Q`` the sum is the obstacle moved by one vertex of ``Q``, ``Q`` at every boundary
    point of the obstacle's rings, and for every boundary edge the parallelogram that ``Q``'s two vertices
    farthest out across it sweep along it.
    """
    rings = shapely.get_rings(shapely.get_parts(obstacles))
    xy, ring = shapely.get_coordinates(rings, return_index=True)
    same = ring[1:] == ring[:-1]
    p1, p2 = xy[:-1][same], xy[1:][same]  # every boundary edge
    d = p2 - p1
    pieces = []
    for part in convex_parts(reflected):
        pieces.append(shapely.polygons(p1[:, None, :] + part[None]))
        across = part @ np.array([[0.0, -1.0], [1.0, 0.0]]) @ d.T  # (V, edges): each vertex across each edge
        lo, hi = part[across.argmin(axis=0)], part[across.argmax(axis=0)]
        quads = np.stack([p1 + lo, p2 + lo, p2 + hi, p1 + hi], axis=1)
        pieces.append(shapely.make_valid(shapely.polygons(quads)))
        pieces.append(shapely.transform(obstacles, lambda c, q=part[0]: c + q))
    return shapely.union_all(np.concatenate(pieces))
