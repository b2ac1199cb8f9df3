"""Configuration-space half-planes of piece parts against a footprint's parts, kept for reuse.

A footprint that comes back at one heading (a robot that does not turn)
clips against the same C-obstacles again and again: they are made once per
(footprint, heading) and piece part, and parts that are translations of one
another share a row.
"""

from __future__ import annotations

import numpy as np

from ..geometry import chains, convex_parts, gentle, halfplanes, place
from ..util import Kept, unique


MAX_CACHED_HEADINGS = 16  # half-plane caches a set keeps: see docs/design/safety.md, 'Half-plane caches'


class _PlaneCache:
    """C-obstacle half-planes of piece parts against one robot part at one heading, filled on first use.

    Parts that are translations of one another share a row: element ``i``
    reads row ``slot[i]`` for a query point moved by ``-shift[i]`` (a
    half-plane moved by ``d`` holds ``x`` exactly when the unmoved one holds
    ``x - d``).
    """

    def __init__(self, n_elems: int, robot, corners: bool, width: int):
        self.robot = robot  # chains of the reflected robot parts
        self.corners = corners
        self.width = width  # chain width of the pieces it was made for
        self.slot = np.full(n_elems, -1, dtype=np.int64)  # (room for more: elements past n are not yet asked for)
        self.shift = np.zeros((n_elems, 2))
        self.n = n_elems
        self.planes = None  # (nx, ny, support), rows by slot
        self.used = 0
        self.complete_to = 0  # every element before this one has a row

    def grow(self, n_elems: int) -> None:
        """Make room for pieces appended to the set (their ids follow the old ones)."""
        if n_elems > len(self.slot):  # room grown geometrically: a set that grows body by body copies little
            room = max(n_elems, int(1.5 * len(self.slot)) + 64)
            self.slot = np.concatenate([self.slot[:self.n], np.full(room - self.n, -1, dtype=np.int64)])
            self.shift = np.concatenate([self.shift[:self.n], np.zeros((room - self.n, 2))])
        self.n = max(self.n, n_elems)

    def complete(self, compute) -> None:
        """Rows for every element not known yet (see :meth:`lookup`)."""
        missing = self.complete_to + np.flatnonzero(self.slot[self.complete_to:self.n] < 0)
        if len(missing):
            self.lookup(missing, compute)
        elif self.planes is None:
            self.planes = tuple(np.zeros((1, 1)) for _ in range(3))
        self.complete_to = self.n  # elements are only appended: those before are known from now on

    def lookup(self, elem: np.ndarray, compute):
        """``(planes, rows, shift)`` of elements ``elem``; ``compute(ids)`` gives ``(planes, row, shift)`` of new ones."""
        idx = self.slot[elem]
        missing = idx < 0
        need = unique(elem[missing]) if missing.any() else ()
        if len(need):
            planes, row, shift = compute(need)
            width = max(planes[0].shape[1], self.planes[0].shape[1] if self.planes is not None else 0)
            n_new = len(planes[0])
            if self.planes is None or self.used + n_new > len(self.planes[0]) or width > self.planes[0].shape[1]:
                cap = max(2 * (self.used + n_new), 64)
                # unused columns are zero half-planes, which bound nothing
                grown = [np.zeros((cap, width)) for _ in planes]
                for old, new in zip(self.planes or (), grown):
                    new[:self.used, :old.shape[1]] = old[:self.used]
                self.planes = grown
            for store, new in zip(self.planes, planes):
                store[self.used:self.used + n_new, :new.shape[1]] = new  # rows not yet used are zeros
            self.slot[need] = self.used + row
            self.shift[need] = shift
            self.used += n_new
            idx = self.slot[elem]
        return self.planes, idx, self.shift[elem]


_ROBOT_CHAINS = Kept(limit=4 * MAX_CACHED_HEADINGS)  # (footprint bytes, heading) -> chains of its reflected parts


def _robot_chains(parts: np.ndarray, heads: np.ndarray):
    """Chains of the reflected robot parts at each heading; row ``h * len(parts) + i`` is part i at heads[h]."""
    poses = np.column_stack([np.zeros((len(heads), 2)), heads])
    rob = np.stack([place(part, poses) for part in parts], axis=1)
    return chains(-rob.reshape(len(heads) * len(parts), -1, 2))


class _HalfPlanes:
    """The half-plane caches of one obstacle set: a :class:`_PlaneCache` per footprint and heading.

    The most recently used ones are kept; they survive bodies being added to
    the set (pieces are only appended). Each call is given the set's piece
    chains ``(start, edges, angles, chain)`` (each part's start, the shapes' chains, each part's chain) and the
    key of each piece part (which shape's part it translates).
    """

    def __init__(self):
        self._kept = Kept(limit=MAX_CACHED_HEADINGS)  # (footprint bytes, heading) -> _PlaneCache

    def cache(self, verts, heading: float, pieces) -> _PlaneCache:
        """The half-plane cache of footprint ``verts`` at ``heading``, made room in for every piece part."""
        p_start, p_edges = pieces[:2]
        key = (np.ascontiguousarray(verts, dtype=float).tobytes(), heading)
        cache = self._kept.get(key)
        if cache is not None and cache.width != p_edges.shape[1]:
            cache = None  # a body with more vertices widened every chain: start again
        if cache is None:
            parts = convex_parts(verts)
            rob = _ROBOT_CHAINS.get(key)
            if rob is None:  # the same for every set (a fleet's imprints make a new set per robot)
                rob = _robot_chains(parts, np.array([heading]))
                _ROBOT_CHAINS.put(key, rob)
            cache = _PlaneCache(len(p_start) * len(parts), rob, not gentle(parts), p_edges.shape[1])
            self._kept.put(key, cache)
        cache.grow(len(p_start) * len(cache.robot[0]))  # bodies added since: their parts are not known yet
        return cache

    @staticmethod
    def rows(cache: _PlaneCache, pieces, elem_key: np.ndarray):
        """``ids -> (planes, row, shift)`` for :meth:`_PlaneCache.lookup`: one row per shape's part and robot part.

        The parts of other pieces of the shape are moved by the offset of their chain's start.
        """
        p_start, c_edges, c_ang, chain = pieces
        nr = len(cache.robot[0])
        r_start, r_edges, r_ang = cache.robot

        def compute(ids):
            el, rp = ids // nr, ids % nr
            _, first, inv = np.unique(elem_key[el] * nr + rp, return_index=True, return_inverse=True)
            inv = inv.ravel()
            e0, r0 = el[first], rp[first]
            planes = halfplanes(p_start[e0], c_edges[chain[e0]], c_ang[chain[e0]], r_start[r0], r_edges[r0], r_ang[r0],
                                corners=cache.corners, compact=True)
            return planes, inv, p_start[el] - p_start[e0[inv]]

        return compute

    def lookup(self, verts, heading: float, elem, rpart, pieces, elem_key: np.ndarray):
        """C-obstacle half-planes of piece parts against robot parts at one heading, kept for reuse.

        Returns the cache's ``(nx, ny, support)`` arrays, the row of each
        element in them and the shift of each element from its row (see
        :class:`_PlaneCache`).
        """
        cache = self.cache(verts, heading, pieces)
        return cache.lookup(elem * len(cache.robot[0]) + rpart, self.rows(cache, pieces, elem_key))
