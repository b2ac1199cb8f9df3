"""Static validity of poses and motions (the point check / motion check split).

A pose is valid when the placed footprint lies inside the floor and does not
touch any static obstacle grown by the dilation. A straight motion between two
poses is valid when every pose along it, at the translation and rotation
resolution, is valid. Both checks take many poses or motions at once.
"""

from __future__ import annotations

import numpy as np
import shapely

from ..util import unique
from .poses import angle_delta, interpolate_motions
from .shapes import circumradius, inradius, place, polygons

__all__ = ["StaticWorld"]


COARSE = 8  # a motion's poses are checked every this many first (see StaticWorld.motions_valid)
BUFFER_SEGMENTS = 8  # segments per quarter circle of the dilated obstacles' rounded corners
DENSE_BOXES = 256  # up to this many obstacles, translations are filtered by their boxes in numpy


HEADING_POSITIONS_KEPT = 50_000  # positions whose arcs of headings a world keeps per footprint, at most


class StaticWorld:
    """Floor and dilated static obstacles, with vectorized pose and motion checks.

    Parameters
    ----------
    width, height : float
        Floor size; the floor is ``[0, width] x [0, height]``.
    obstacles : sequence of shapely.Polygon
        Static obstacles placed in the spatial frame.
    dilation : float
        How much the obstacles are grown (m).
    """

    def __init__(self, width: float, height: float, obstacles, dilation: float):
        self.width = float(width)
        self.height = float(height)
        self.dilation = float(dilation)
        obstacles = np.asarray(list(obstacles), dtype=object)
        self.dilated = shapely.buffer(obstacles, dilation, quad_segs=BUFFER_SEGMENTS) if dilation > 0 else obstacles
        self.tree = shapely.STRtree(self.dilated)
        self._union = None  # built when clearance is first asked for (a map's many boxes take a while)
        self._bounds = None  # the dilated obstacles' boxes, for translations_valid
        self._edges = None  # the dilated obstacles' edges and their tree, for turns_valid
        self._headings = {}  # footprint bytes -> (positions, their HeadingSets), for turns_valid

    def poses_valid(self, verts: np.ndarray, poses: np.ndarray, floor_pad=0.0) -> np.ndarray:
        """Which of the ``(P, 3)`` poses place the footprint ``verts`` validly.

        ``floor_pad`` (per pose, or one for all) is room kept from the floor's
        edges besides, for poses of a turn (see :meth:`motions_valid`).
        """
        poses = np.atleast_2d(poses)
        ok = self._inside_floor(place(verts, poses), floor_pad)
        idx = np.flatnonzero(ok)
        ok[idx[self.meets_obstacles(verts, poses[idx])]] = False
        return ok

    def _inside_floor(self, placed: np.ndarray, pad) -> np.ndarray:
        """Which placed footprints ``(P, V, 2)`` keep ``pad`` (per pose, or one) inside the floor."""
        pad = np.asarray(pad, dtype=float)
        return (
            (placed[..., 0].min(axis=1) >= pad)
            & (placed[..., 0].max(axis=1) <= self.width - pad)
            & (placed[..., 1].min(axis=1) >= pad)
            & (placed[..., 1].max(axis=1) <= self.height - pad)
        )

    def meets_obstacles(self, verts: np.ndarray, poses: np.ndarray) -> np.ndarray:
        """Which of the ``(P, 3)`` poses place the footprint ``verts`` touching a dilated obstacle (floor aside)."""
        poses = np.atleast_2d(poses)
        hit = np.zeros(len(poses), dtype=bool)
        idx = np.arange(len(poses))
        if len(idx) and len(self.dilated):
            # only a footprint whose centre is within its circumradius of an obstacle can meet it: the others
            # are not made polygons (a little wider, for rounding in the rotated vertices)
            reach = circumradius(verts) * (1.0 + 1e-9) + 1e-12
            centres = shapely.points(poses[idx, :2])
            near = unique(self.tree.query(centres, predicate="dwithin", distance=reach)[0])
            # and one whose centre is nearer than its inner disc's radius meets it (a little narrower)
            inner = inradius(verts) * (1.0 - 1e-9) - 1e-12
            inside = np.zeros(0, dtype=np.int64)
            if inner > 0.0 and len(near):
                inside = unique(self.tree.query(centres[near], predicate="dwithin", distance=inner)[0])
                hit[idx[near[inside]]] = True
            idx = idx[np.delete(near, inside)]
        if len(idx) and len(self.dilated):
            met = self.tree.query(polygons(place(verts, poses[idx])), predicate="intersects")[0]
            hit[idx[met]] = True
        return hit

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """Distance of ``(P, 2)`` points to the nearest dilated obstacle (inf when there is none)."""
        if len(self.dilated) == 0:
            return np.full(len(points), np.inf)
        if self._union is None:
            self._union = shapely.union_all(self.dilated)
            shapely.prepare(self._union)
        return shapely.distance(shapely.points(points), self._union)

    def motions_valid(
        self,
        verts: np.ndarray,
        a: np.ndarray,
        b: np.ndarray,
        res_translation: float,
        res_rotation_deg: float,
    ) -> np.ndarray:
        """Which straight motions ``a[i] -> b[i]`` are valid at every checked pose.

        Poses are checked at most ``res_translation`` and ``res_rotation_deg``
        apart, and closer when the dilation needs it to cover the gap between
        two checked poses: between them a point of the footprint (at most the
        circumradius R from its origin) is within ``d / 2 + R * a / 2`` of
        where it is at one of them, for a step of ``d`` metres and ``a``
        radians, so the steps are cut until that is within the dilation (less
        the buffer's chords at corners). A turn also bows a point out past the
        chord between two checked poses by up to ``R * (1 - cos(a / 2))``: that
        much room is kept from the floor's edges on turns. With no dilation,
        nothing covers the gap (the planner warns).

        Broad phase: a motion whose centre segment stays farther than the
        footprint's circumradius from every dilated obstacle, and whose ends
        keep that radius from the floor's walls, is valid without pose checks.
        """
        a = np.atleast_2d(np.asarray(a, dtype=float))
        b = np.atleast_2d(np.asarray(b, dtype=float))
        if len(a) == 0:
            return np.zeros(0, dtype=bool)
        radius = float(np.max(np.hypot(verts[:, 0], verts[:, 1])))
        ok = np.ones(len(a), dtype=bool)
        todo = np.flatnonzero(~self._clear_without_poses(a, b, radius))
        if len(todo) == 0:
            return ok
        counts, turn = self._pose_counts(a[todo], b[todo], radius, res_translation, res_rotation_deg)
        ok[todo] = ~self._blocked(verts, a[todo], b[todo], counts, turn, radius)
        return ok

    def turns_valid(
        self,
        verts: np.ndarray,
        a: np.ndarray,
        b: np.ndarray,
        res_translation: float,
        res_rotation_deg: float,
    ) -> np.ndarray:
        """:meth:`motions_valid` of turns on the spot (``a[i]`` and ``b[i]`` at one position): the same answers.

        The same poses are checked, the floor as there; whether each meets a dilated obstacle is looked
        up in the arcs of headings of its position (:func:`headings.heading_sets`, found once per
        position and footprint and kept), and only a pose at an arc's end is placed and checked.
        Motions that translate are left to :meth:`motions_valid`.
        """
        a = np.atleast_2d(np.asarray(a, dtype=float))
        b = np.atleast_2d(np.asarray(b, dtype=float))
        ok = np.ones(len(a), dtype=bool)
        moves = np.flatnonzero(np.any(a[:, :2] != b[:, :2], axis=1))
        if len(moves):
            ok[moves] = self.motions_valid(verts, a[moves], b[moves], res_translation, res_rotation_deg)
        turns = np.flatnonzero(np.all(a[:, :2] == b[:, :2], axis=1))
        if not len(turns):
            return ok
        radius = float(np.max(np.hypot(verts[:, 0], verts[:, 1])))
        z = a[turns, 0] + 1j * a[turns, 1]  # positions as complex numbers: they sort by x, then y
        spots = unique(z)
        spot = np.searchsorted(spots, z)
        xy = np.column_stack([spots.real, spots.imag])
        keep = ~self._clear_without_poses(xy, xy, radius)[spot]  # the broad phase, once per position
        todo, spot = turns[keep], spot[keep]
        if not len(todo):
            return ok
        counts, turn = self._pose_counts(a[todo], b[todo], radius, res_translation, res_rotation_deg)
        poses = interpolate_motions(a[todo], b[todo], counts)
        step_turn = np.radians(turn) / np.maximum(counts - 1, 1)
        bow = np.repeat(radius * (1.0 - np.cos(0.5 * step_turn)), counts)
        owner = np.repeat(np.arange(len(todo)), counts)
        bad = ~self.spot_poses_valid(verts, poses, bow, radius=radius, spots=(spots, spot[owner]))
        ok[todo] = np.bincount(owner[bad], minlength=len(todo)) == 0
        return ok

    def spot_poses_valid(self, verts: np.ndarray, poses: np.ndarray, floor_pad=0.0, radius=None,
                         spots=None) -> np.ndarray:
        """:meth:`poses_valid`'s answers, the obstacles looked up in the arcs of headings kept per position.

        For many poses at few positions (the turns and drives of moves between nodes): each position's
        arcs (:func:`headings.heading_sets`) are found once per footprint; a pose at an arc's end is
        placed and checked. ``radius``: the footprint's circumradius, when known; ``spots``: ``(z, at)``,
        the sorted distinct positions (``x + iy``) and each pose's index among them, when known.
        """
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        if radius is None:
            radius = float(np.max(np.hypot(verts[:, 0], verts[:, 1])))
        pad = np.broadcast_to(np.asarray(floor_pad, dtype=float), (len(poses),))
        bad = np.zeros(len(poses), dtype=bool)
        # the floor: only a pose whose centre is within its circumradius (and pad) of a wall can leave it
        reach = radius * (1.0 + 1e-9) + 1e-12 + pad
        x, y = poses[:, 0], poses[:, 1]
        walls = np.flatnonzero((x - reach < 0) | (x + reach > self.width) | (y - reach < 0) | (y + reach > self.height))
        if len(walls):
            bad[walls] = ~self._inside_floor(place(verts, poses[walls]), pad[walls])
        if len(self.dilated) and len(poses):
            if spots is None:
                z = poses[:, 0] + 1j * poses[:, 1]  # positions as complex numbers: they sort by x, then y
                spots = (unique(z), None)
                spots = (spots[0], np.searchsorted(spots[0], z))
            sets, at = self._heading_sets_of(verts, spots[0])
            meets, unsure = sets.blocked(at[spots[1]], poses[:, 2])
            bad |= meets & ~unsure
            check = np.flatnonzero(unsure & ~bad)
            bad[check] = self.meets_obstacles(verts, poses[check])
        return ~bad

    def _heading_sets_of(self, verts: np.ndarray, z: np.ndarray) -> tuple:
        """``(sets, at)``: :class:`headings.HeadingSets` holding positions ``z`` (``x + iy``), and each one's index
        there; kept per footprint, grown by the positions not known yet."""
        from .headings import HeadingSets, heading_sets

        key = np.ascontiguousarray(verts, dtype=float).tobytes()
        known, sets = self._headings.get(key, (np.zeros(0, dtype=complex), None))
        if len(known) > HEADING_POSITIONS_KEPT:  # bounded: started afresh (the answers do not depend on it)
            known, sets = np.zeros(0, dtype=complex), None
        found = np.zeros(len(z), dtype=bool)
        idx = np.full(len(z), -1, dtype=np.int64)
        if len(known):
            order = np.argsort(known, kind="stable")
            at = np.minimum(np.searchsorted(known[order], z), len(known) - 1)
            found = known[order][at] == z
            idx[found] = order[at[found]]
        fresh = unique(z[~found])
        if len(fresh):
            new = heading_sets(self, verts, np.column_stack([fresh.real, fresh.imag]))
            if sets is None:
                sets = new
            else:
                sets = HeadingSets(np.concatenate([sets.ptr, sets.ptr[-1] + new.ptr[1:]]),
                                   np.concatenate([sets.cuts, new.cuts]), np.concatenate([sets.meets, new.meets]),
                                   np.concatenate([sets.constant, new.constant]))
            at_fresh = len(known) + np.searchsorted(fresh, z[~found])
            idx[~found] = at_fresh
            known = np.concatenate([known, fresh])
            self._headings[key] = (known, sets)
        return sets, idx

    def edge_tree(self) -> tuple:
        """``(q0, q1, tree)``: the ends of the dilated obstacles' edges and an STRtree of them as segments."""
        if self._edges is None:
            from .headings import obstacle_edges

            q0, q1 = obstacle_edges(self.dilated)
            self._edges = (q0, q1, shapely.STRtree(shapely.linestrings(np.stack([q0, q1], axis=1))))
        return self._edges

    def translations_valid(self, verts: np.ndarray, a: np.ndarray, b: np.ndarray, ends_valid: bool = False) -> np.ndarray:
        """Which straight translations ``a[i] -> b[i]`` (one heading at both ends) are valid, exactly.

        The region a translating convex part sweeps is the convex hull of the
        part at both ends: the part at each end and the parallelogram between
        its two vertices farthest out across the motion, at both ends. So a
        translation is valid when the footprint is valid at both ends (the
        floor is convex) and no part's parallelogram meets a dilated obstacle:
        an exact test, where :meth:`motions_valid` checks poses a resolution
        apart (and relies on the dilation between them). With ``ends_valid``
        the ends are known to be valid poses (nodes of a roadmap) and are not
        checked again.
        """
        from .contact import convex_parts  # contact imports numba: only when a translation is checked

        a = np.atleast_2d(np.asarray(a, dtype=float))
        b = np.atleast_2d(np.asarray(b, dtype=float))
        ok = np.ones(len(a), dtype=bool) if ends_valid else self.poses_valid(verts, a) & self.poses_valid(verts, b)
        todo = np.flatnonzero(ok)
        if not len(todo) or not len(self.dilated):
            return ok
        todo = todo[self._boxes_meet(a[todo], b[todo], circumradius(verts))]
        for part in convex_parts(verts):
            if not len(todo):
                break
            at_a = place(part, a[todo])  # (m, V, 2)
            d = b[todo, None, :2] - a[todo, None, :2]
            across = np.einsum("mvk,mk->mv", at_a, np.column_stack([-d[:, 0, 1], d[:, 0, 0]]))
            rows = np.arange(len(todo))
            lo, hi = at_a[rows, across.argmin(axis=1)], at_a[rows, across.argmax(axis=1)]
            quads = np.stack([lo, lo + d[:, 0], hi + d[:, 0], hi], axis=1)
            hit = unique(self.tree.query(shapely.polygons(quads), predicate="intersects")[0])
            ok[todo[hit]] = False
            todo = np.delete(todo, hit)
        return ok

    def _boxes_meet(self, a: np.ndarray, b: np.ndarray, radius: float) -> np.ndarray:
        """Which motions' boxes (their segment's, grown by ``radius``) meet some dilated obstacle's box.

        Dense over motions x obstacles in numpy where the obstacles are few; with many (a map's cells) the
        tree's own box test, in :meth:`translations_valid`'s query, does it.
        """
        if len(self.dilated) > DENSE_BOXES:
            return np.ones(len(a), dtype=bool)
        if self._bounds is None:
            self._bounds = shapely.bounds(self.dilated)
        lo = np.minimum(a[:, :2], b[:, :2]) - radius
        hi = np.maximum(a[:, :2], b[:, :2]) + radius
        bx = self._bounds
        meet = np.zeros(len(a), dtype=bool)
        for k in range(0, len(a), 4096):  # bounded memory: 4096 x DENSE_BOXES
            l, h = lo[k:k + 4096, None, :], hi[k:k + 4096, None, :]
            meet[k:k + 4096] = np.any((l[..., 0] <= bx[:, 2]) & (h[..., 0] >= bx[:, 0])
                                      & (l[..., 1] <= bx[:, 3]) & (h[..., 1] >= bx[:, 1]), axis=1)
        return meet

    def _clear_without_poses(self, a: np.ndarray, b: np.ndarray, radius: float) -> np.ndarray:
        """The broad phase of :meth:`motions_valid`: which motions are valid with no pose checked."""
        ends_clear = np.ones(len(a), dtype=bool)
        for p in (a, b):
            ends_clear &= (
                (p[:, 0] >= radius) & (p[:, 0] <= self.width - radius)
                & (p[:, 1] >= radius) & (p[:, 1] <= self.height - radius)
            )
        if len(self.dilated):
            segs = shapely.linestrings(np.stack([a[:, :2], b[:, :2]], axis=1))
            # a turn in place is a point: GEOS finds nothing within any distance of a zero-length line
            still = np.all(a[:, :2] == b[:, :2], axis=1)
            segs[still] = shapely.points(a[still, :2])
            near = self.tree.query(segs, predicate="dwithin", distance=radius)[0]
            far = np.ones(len(a), dtype=bool)
            far[near] = False
        else:
            far = np.ones(len(a), dtype=bool)
        return far & ends_clear

    def _pose_counts(self, a: np.ndarray, b: np.ndarray, radius: float, res_translation: float,
                     res_rotation_deg: float):
        """``(counts, turn)``: the poses checked along each motion (ends included), and its turn in degrees."""
        length = np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1])
        turn = np.abs(angle_delta(a[:, 2], b[:, 2]))
        steps = np.maximum(np.ceil(length / res_translation), np.ceil(turn / res_rotation_deg))
        if self.dilation > 0.0:
            cover = self.dilation * np.cos(np.pi / (4 * BUFFER_SEGMENTS)) * (1.0 - 1e-9)
            steps = np.maximum(steps, np.ceil((length + radius * np.radians(turn)) / (2.0 * cover)))
        return steps.astype(int) + 1, turn

    def _blocked(self, verts: np.ndarray, a: np.ndarray, b: np.ndarray, counts: np.ndarray, turn: np.ndarray,
                 radius: float) -> np.ndarray:
        """Which motions have an invalid pose among their ``counts`` checked ones (a turn's bow kept from the walls)."""
        poses = interpolate_motions(a, b, counts)
        step_turn = np.radians(turn) / np.maximum(counts - 1, 1)
        bow = np.repeat(radius * (1.0 - np.cos(0.5 * step_turn)), counts)  # 0 for a motion that does not turn
        # every COARSE-th pose and the ends first: most motions that fail, fail there, and their other poses
        # need no check (see docs/design/geometry.md, 'Motion checks')
        owner = np.repeat(np.arange(len(a)), counts)
        local = np.arange(len(poses)) - np.repeat(np.cumsum(counts) - counts, counts)
        first = (local % COARSE == 0) | (local == counts[owner] - 1)
        bad = np.zeros(len(a), dtype=bool)
        bad[owner[first][~self.poses_valid(verts, poses[first], bow[first])]] = True
        rest = np.flatnonzero(~first & ~bad[owner])
        bad[owner[rest][~self.poses_valid(verts, poses[rest], bow[rest])]] = True
        return bad
