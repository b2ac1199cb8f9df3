"""The headings at which a footprint turning on the spot meets the dilated static obstacles, per position.

At a fixed position ``c`` the footprint placed at heading ``theta`` meets a dilated
obstacle (touching counts, as shapely's ``intersects``) on a closed set of headings
whose ends are *contact angles*: headings at which a footprint vertex lies on an
obstacle edge, or an obstacle vertex on a footprint edge (two polygons moving
continuously first touch so). Between two consecutive contact angles whether the
footprint meets an obstacle does not change, so one pose checked inside tells it
for the whole arc. :func:`heading_sets` finds every contact angle of each position
(a few too many cost a check each and change nothing) and checks one pose per arc;
:meth:`HeadingSets.blocked` then answers for any heading by looking its arc up.
A heading within :data:`NEAR_CUT` radians of a contact angle, where the angle's
rounding could put it in the wrong arc, is answered by its own pose check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from ..util import ragged
from .shapes import circumradius

__all__ = ["HeadingSets", "heading_sets", "obstacle_edges"]

TWO_PI = 2.0 * np.pi
NEAR_CUT = 1e-7  # rad: a heading this close to a contact angle is checked as a pose
ON_EDGE = 1e-9  # a contact point this far (relative to the edge) past an edge's end still counts
CHUNK = 200_000  # (position, edge, footprint vertex) rows handled at once (bounded memory)


@dataclass
class HeadingSets:
    """The arcs of headings, per position, at which a footprint meets the dilated obstacles.

    Attributes
    ----------
    ptr : ndarray
        Position ``i``'s contact angles are ``cuts[ptr[i]:ptr[i + 1]]``, increasing, in [0, 2 pi).
    cuts : ndarray
        The contact angles (radians).
    meets : ndarray
        ``meets[k]``: the footprint meets an obstacle on the open arc from ``cuts[k]`` to the next
        contact angle of its position (the first, past 2 pi, for the last).
    constant : ndarray
        Per position: whether it meets one at every heading, for a position without contact angles.
    """

    ptr: np.ndarray
    cuts: np.ndarray
    meets: np.ndarray
    constant: np.ndarray

    def blocked(self, pos: np.ndarray, heading_deg: np.ndarray) -> tuple:
        """``(meets, unsure)`` at headings ``heading_deg`` (degrees) of positions ``pos`` (indices).

        ``unsure``: the heading is within :data:`NEAR_CUT` of a contact angle; ``meets`` is not known there.
        """
        pos = np.asarray(pos, dtype=np.int64)
        h = np.mod(np.radians(np.asarray(heading_deg, dtype=float)), TWO_PI)
        h = np.where(h >= TWO_PI, 0.0, h)
        lo, hi = self.ptr[pos], self.ptr[pos + 1]
        has = hi > lo
        meets = self.constant[pos].copy()
        unsure = np.zeros(len(pos), dtype=bool)
        if not has.any():
            return meets, unsure
        owner = np.repeat(np.arange(len(self.ptr) - 1), np.diff(self.ptr))
        keys = owner + self.cuts / 8.0  # position, then angle (< 2 pi < 8): increasing
        p, hh = pos[has], h[has]
        j = np.searchsorted(keys, p + hh / 8.0, side="right") - 1
        first, last = self.ptr[p], self.ptr[p + 1] - 1
        j = np.where(j < first, last, j)  # before the first cut: on the arc from the last one
        nxt = np.where(j == last, first, j + 1)
        d = np.stack([np.mod(hh - self.cuts[j], TWO_PI), np.mod(self.cuts[nxt] - hh, TWO_PI)])
        d = np.minimum(d, TWO_PI - d).min(axis=0)
        meets[has] = self.meets[j]
        unsure[has] = d < NEAR_CUT
        return meets, unsure


def obstacle_edges(dilated) -> tuple:
    """``(q0, q1)``: the ``(E, 2)`` ends of every edge of the obstacles' rings (exteriors and holes)."""
    if not len(dilated):
        return np.zeros((0, 2)), np.zeros((0, 2))
    rings = shapely.get_parts(shapely.boundary(np.asarray(dilated, dtype=object)))
    coords, ring = shapely.get_coordinates(rings, return_index=True)
    same = ring[1:] == ring[:-1]
    return coords[:-1][same], coords[1:][same]


def _contact_angles(u, e0, e1):
    """Headings (radians) at which body-frame points ``u`` rotated about the origin lie on segments ``e0 e1``.

    Row-wise: ``(n, 2)`` points and segments (relative to the centre); returns the two candidate
    angles per row and whether each is a contact (on the segment, up to :data:`ON_EDGE`).
    """
    r = np.hypot(u[:, 0], u[:, 1])
    alpha = np.arctan2(u[:, 1], u[:, 0])
    e = e1 - e0
    length = np.hypot(e[:, 0], e[:, 1])
    safe = np.where(length > 0, length, 1.0)
    n = np.column_stack([-e[:, 1], e[:, 0]]) / safe[:, None]
    d = np.einsum("ij,ij->i", n, e0)
    beta = np.arctan2(n[:, 1], n[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.clip(d / r, -1.0, 1.0)
    reach = (np.abs(d) <= r * (1.0 + 1e-12) + 1e-12) & (r > 0) & (length > 0)
    out, ok = [], []
    for sign in (1.0, -1.0):
        th = beta - alpha + sign * np.arccos(ratio)
        c, s = np.cos(th), np.sin(th)
        px, py = c * u[:, 0] - s * u[:, 1], s * u[:, 0] + c * u[:, 1]
        t = ((px - e0[:, 0]) * e[:, 0] + (py - e0[:, 1]) * e[:, 1]) / (safe * safe)
        out.append(th)
        ok.append(reach & (t >= -ON_EDGE) & (t <= 1.0 + ON_EDGE))
    return np.stack(out, axis=1), np.stack(ok, axis=1)


def heading_sets(world, verts: np.ndarray, centres: np.ndarray) -> HeadingSets:
    """The :class:`HeadingSets` of footprint ``verts`` turning on the spot at each of ``centres`` ``(C, 2)``.

    Parameters
    ----------
    world : geometry.StaticWorld
        Its dilated obstacles (the floor is not part of it).
    verts : ndarray
        ``(V, 2)`` body-frame footprint.
    centres : ndarray
        ``(C, 2)`` positions.

    Returns
    -------
    HeadingSets
    """
    verts = np.asarray(verts, dtype=float)
    if len(verts) > 1 and np.array_equal(verts[0], verts[-1]):
        verts = verts[:-1]
    centres = np.atleast_2d(np.asarray(centres, dtype=float))
    n_c = len(centres)
    empty = HeadingSets(np.zeros(n_c + 1, dtype=np.int64), np.zeros(0), np.zeros(0, dtype=bool),
                        np.zeros(n_c, dtype=bool))
    if not len(world.dilated) or not n_c:
        return empty
    q0, q1, tree = world.edge_tree()
    reach = circumradius(verts) * (1.0 + 1e-9) + 1e-12
    ci, ei = tree.query(shapely.points(centres), predicate="dwithin", distance=reach)
    v0, v1 = verts, np.roll(verts, -1, axis=0)
    n_v = len(verts)
    own, ang = [], []
    step = max(1, CHUNK // n_v)
    for k in range(0, len(ci), step):
        c, e = ci[k:k + step], ei[k:k + step]
        a0, a1 = q0[e] - centres[c], q1[e] - centres[c]
        m = len(c)
        # a footprint vertex on an obstacle edge
        th, ok = _contact_angles(np.tile(verts, (m, 1)), np.repeat(a0, n_v, axis=0), np.repeat(a1, n_v, axis=0))
        own.append(np.repeat(np.repeat(c, n_v), 2)[ok.ravel()])
        ang.append(th.ravel()[ok.ravel()])
        # an obstacle vertex (each ring vertex starts one edge) on a footprint edge: the obstacle vertex,
        # turned by -theta, lies on the body-frame edge; so theta = -(the angle turning it onto the edge)
        th, ok = _contact_angles(np.repeat(a0, n_v, axis=0), np.tile(v0, (m, 1)), np.tile(v1, (m, 1)))
        own.append(np.repeat(np.repeat(c, n_v), 2)[ok.ravel()])
        ang.append(-th.ravel()[ok.ravel()])
    own = np.concatenate(own) if own else np.zeros(0, dtype=np.int64)
    ang = np.mod(np.concatenate(ang), TWO_PI) if ang else np.zeros(0)
    ang = np.where(ang >= TWO_PI, 0.0, ang)
    order = np.lexsort((ang, own))
    own, ang = own[order], ang[order]
    keep = np.ones(len(ang), dtype=bool)
    keep[1:] = (own[1:] != own[:-1]) | (ang[1:] != ang[:-1])
    own, ang = own[keep], ang[keep]
    counts = np.bincount(own, minlength=n_c)
    ptr = np.concatenate([[0], np.cumsum(counts)])
    # one pose per arc: the middle of each arc, and heading 0 of a position without cuts
    _, local = ragged(counts)
    nxt = np.where(local == counts[own] - 1, ptr[own], np.arange(len(ang)) + 1)
    span = np.mod(ang[nxt] - ang, TWO_PI)
    span = np.where(span == 0.0, TWO_PI, span)  # one cut only: the arc is the whole turn
    mid = ang + 0.5 * span
    bare = np.flatnonzero(counts == 0)
    pos = np.concatenate([own, bare])
    head = np.degrees(np.concatenate([mid, np.zeros(len(bare))]))
    hit = world.meets_obstacles(verts, np.column_stack([centres[pos], head]))
    constant = np.zeros(n_c, dtype=bool)
    constant[bare] = hit[len(own):]
    return HeadingSets(ptr, ang, hit[:len(own)], constant)
