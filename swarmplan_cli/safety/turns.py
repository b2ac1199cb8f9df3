"""Turns on the spot cut on a heading grid shared by every edge, and their still contacts computed once.

A turn on the spot from heading ``h0`` to ``h1`` (a differential robot's, at
either end of a move) is cut where it crosses the lines ``k * cell`` of a grid
of ``360 / cell`` headings. A piece between two grid lines (a *full* cell)
is the footprint at the cell's mid heading, grown by the farthest a point
moves turning half a cell; a piece at an end of the turn (between ``h0`` or
``h1`` and the nearest line) is the same over its own heading range. Every
heading of a piece is within half its range of its mid heading, so the grown
footprint holds it (the bound :class:`EdgeSafety` uses for every turn).

The pieces do not move, so which moving bodies they meet depends only on the
position, the heading range and the clearance: the same full cell at a node
is met by every edge that turns through it there, and the end piece at a
node's own heading by every edge that leaves (or reaches) it turning the same
way. :class:`StillContacts` computes each such query once per robot.
"""

from __future__ import annotations

import numpy as np

from ..util import ragged

__all__ = ["StillContacts", "grid_cell", "turn_cells"]

STILL_REACH = 0.0  # s: a piece swept for a window is swept this much before and after it too
NAME_TOL = 1e-9  # deg: pieces of one name are at headings this close (else they are swept on their own)
EDGE_TOL = 1e-9  # deg: a grid line this near a turn's end cuts nothing there


def grid_cell(radius: float, sweep: float) -> float:
    """The grid's cell (degrees) for a footprint of ``radius``: the largest ``360 / N`` whose turn moves no point
    farther than ``sweep`` metres (one cell for a point footprint)."""
    if radius <= 0.0 or sweep <= 0.0:
        return 360.0
    n = max(1, int(np.ceil(360.0 / np.degrees(sweep / radius) - 1e-9)))
    return 360.0 / n


def turn_cells(h0: np.ndarray, h1: np.ndarray, cell: float) -> tuple:
    """The pieces of turns ``h0[i] -> h1[i]`` (unwrapped degrees, ``h0 != h1``) cut on the grid ``k * cell``.

    Returns
    -------
    owner : ndarray
        The turn each piece belongs to.
    lo, hi : ndarray
        The piece's heading range, ``lo < hi`` (unwrapped as the turn is).
    frac0, frac1 : ndarray
        Where along its turn (0 at ``h0``, 1 at ``h1``) the piece starts and ends, ``frac0 < frac1``.
    cell_of : ndarray
        A full cell's ``k mod N`` (``N = 360 / cell``; it runs from ``k * cell`` to ``(k + 1) * cell``),
        -1 for an end piece.
    side : ndarray
        0 for a full cell; an end piece holds ``h0`` (1), ``h1`` (2) or both (3).
    """
    h0, h1 = np.asarray(h0, dtype=float), np.asarray(h1, dtype=float)
    a, b = np.minimum(h0, h1), np.maximum(h0, h1)
    k_first = np.floor((a + EDGE_TOL) / cell).astype(np.int64) + 1  # the first line strictly inside
    k_last = np.ceil((b - EDGE_TOL) / cell).astype(np.int64) - 1
    lines = np.maximum(0, k_last - k_first + 1)
    owner, local = ragged(lines + 1)
    # piece j of a turn runs from boundary j to j + 1 in increasing heading: a, the lines, b
    k_lo = k_first[owner] + local - 1
    lo = np.where(local == 0, a[owner], k_lo * cell)
    last = local == lines[owner]
    hi = np.where(last, b[owner], (k_lo + 1) * cell)
    full = (local > 0) & ~last
    n = int(round(360.0 / cell))
    cell_of = np.where(full, np.mod(k_lo, n), -1)
    up = (h1 > h0)[owner]  # the turn runs up: its start is the lowest heading
    has_a, has_b = local == 0, last
    side = np.where(up, has_a * 1 + has_b * 2, has_a * 2 + has_b * 1)
    turn = (h1 - h0)[owner]
    f_lo, f_hi = (lo - h0[owner]) / turn, (hi - h0[owner]) / turn
    frac0, frac1 = np.minimum(f_lo, f_hi), np.maximum(f_lo, f_hi)
    frac0 = np.where(frac0 < 1e-12, 0.0, frac0)
    frac1 = np.where(frac1 > 1.0 - 1e-12, 1.0, frac1)
    return owner, lo, hi, frac0, frac1, cell_of, side


class StillContacts:
    """Contacts of footprints standing still, each kind of piece swept once (over the widest window asked).

    A piece is named by an integer (:meth:`EdgeSafety._moving` names a full
    cell by its place and cell, an end piece at a node's own heading by the
    node and the way it turns); pieces of one name are the same footprint, pad
    and place (up to the rounding of unwrapped headings), so the first one
    asked is swept for all of them. A piece named -1 is swept each time.

    Parameters
    ----------
    obstacles : ObstacleSet
        The moving bodies (not changed while this is used).
    verts : ndarray
        The footprint.
    """

    def __init__(self, obstacles, verts):
        self.obstacles = obstacles
        self.verts = verts
        self._names = np.zeros(0, dtype=np.int64)  # sorted names known
        self._slot = np.zeros(0, dtype=np.int64)  # their slots
        self._w = np.zeros((0, 2))  # window each slot is exact over
        self._geometry = np.zeros((0, 2))  # its heading and clearance
        self._start = np.zeros(0, dtype=np.int64)  # its contacts in the flat columns
        self._count = np.zeros(0, dtype=np.int64)
        self._cols = np.zeros((4, 0))  # t0, t1, s_lo, s_hi (grown by doubling)
        self._used = 0
        self.asked = 0  # pieces asked for
        self.swept = 0  # pieces swept

    def contacts(self, names, pos, heading, grow, w_lo, w_hi) -> tuple:
        """Contacts of still pieces with the moving bodies present in ``[w_lo[i], w_hi[i]]`` (and perhaps others).

        Parameters
        ----------
        names : ndarray
            Integer name of each piece (-1: none, not kept).
        pos, heading, grow : ndarray
            ``(n, 2)`` place, mid heading (degrees) and clearance of each piece.
        w_lo, w_hi : ndarray
            The window of moving bodies each piece needs.

        Returns
        -------
        tuple
            ``(i, t0, t1, s_lo, s_hi)`` per contact: the piece, the body piece's span, and the still
            footprint's parameter range (as :meth:`ObstacleSet.sweeps` gives them).
        """
        names = self._checked(np.asarray(names, dtype=np.int64), heading, grow)
        self.asked += len(names)
        kept = np.flatnonzero(names >= 0)
        once = np.flatnonzero(names < 0)
        order = np.argsort(names[kept], kind="stable")
        by_name = names[kept][order]
        heads = np.flatnonzero(np.concatenate([[True], by_name[1:] != by_name[:-1]])) if len(order) else order
        uniq, first = by_name[heads], order[heads]
        inv = np.empty(len(order), dtype=np.int64)
        inv[order] = np.cumsum(np.concatenate([[False], by_name[1:] != by_name[:-1]])) if len(order) else order
        u_lo, u_hi = w_lo[kept][first], w_hi[kept][first]
        if len(kept) and (np.isfinite(w_lo[kept]).any() or np.isfinite(w_hi[kept]).any()):
            u_lo = np.minimum.reduceat(w_lo[kept][order], heads)
            u_hi = np.maximum.reduceat(w_hi[kept][order], heads)
        wide_lo, wide_hi = u_lo - STILL_REACH, u_hi + STILL_REACH  # the window a piece is known over once swept
        at = np.minimum(np.searchsorted(self._names, uniq), max(len(self._names) - 1, 0))
        found = (self._names[at] == uniq) if len(self._names) else np.zeros(len(uniq), dtype=bool)
        slot = np.where(found, self._slot[at] if len(self._names) else 0, -1)
        w = self._w[np.maximum(slot, 0)] if len(self._w) else np.zeros((len(uniq), 2))
        redo = np.flatnonzero(~found | (u_lo < w[:, 0]) | (u_hi > w[:, 1]))
        fnd, old_lo, old_hi = found[redo], w[redo, 0], w[redo, 1]
        new_lo = np.where(fnd, np.minimum(wide_lo[redo], old_lo), wide_lo[redo])
        new_hi = np.where(fnd, np.maximum(wide_hi[redo], old_hi), wide_hi[redo])
        # a piece known over a window is swept only over what its new window adds, before and after it
        left, right = ~fnd | (new_lo < old_lo), fnd & (new_hi > old_hi)
        qj = np.concatenate([np.flatnonzero(left), np.flatnonzero(right)])
        q_lo = np.concatenate([new_lo[left], old_hi[right]])
        q_hi = np.concatenate([np.where(fnd, old_lo, new_hi)[left], new_hi[right]])
        rows = np.concatenate([kept[first[redo]][qj], once])
        q, t0, t1, s_lo, s_hi = self._sweep(pos[rows], heading[rows], grow[rows], np.concatenate([q_lo, w_lo[once]]),
                                            np.concatenate([q_hi, w_hi[once]]))
        n_q = len(qj)
        if len(redo):
            ref = kept[first[redo]]
            self._keep(uniq[redo], slot[redo], new_lo, new_hi, qj[q[q < n_q]],
                       np.stack([t0[q < n_q], t1[q < n_q], s_lo[q < n_q], s_hi[q < n_q]]),
                       np.column_stack([heading[ref], grow[ref]]))
            at = np.minimum(np.searchsorted(self._names, uniq[redo]), len(self._names) - 1)
            slot = slot.copy()
            slot[redo] = self._slot[at]
        piece_slot = slot[inv]
        own, local = ragged(self._count[piece_slot])
        cols = self._cols[:, self._start[piece_slot][own] + local]
        meets = (cols[1] >= w_lo[kept][own]) & (cols[0] <= w_hi[kept][own])  # the body pieces its window asks for
        own, cols = own[meets], cols[:, meets]
        other = q >= n_q
        return (np.concatenate([kept[own], once[q[other] - n_q]]), np.concatenate([cols[0], t0[other]]),
                np.concatenate([cols[1], t1[other]]), np.concatenate([cols[2], s_lo[other]]),
                np.concatenate([cols[3], s_hi[other]]))

    def _checked(self, names, heading, grow):
        """``names`` with -1 for each piece whose heading or clearance is not its name's (kept, or the first
        asked now): a name that two kinds of piece would share sweeps neither for the other."""
        named = np.flatnonzero(names >= 0)
        if not len(named):
            return names
        u, first, inv = np.unique(names[named], return_index=True, return_inverse=True)
        ref_h, ref_g = heading[named][first], grow[named][first]
        if len(self._names):
            at = np.minimum(np.searchsorted(self._names, u), len(self._names) - 1)
            found = self._names[at] == u
            slot = self._slot[at[found]]
            ref_h[found], ref_g[found] = self._geometry[slot, 0], self._geometry[slot, 1]
        inv = inv.reshape(-1)
        off = np.abs(np.mod(heading[named] - ref_h[inv] + 180.0, 360.0) - 180.0) > NAME_TOL
        off |= np.abs(grow[named] - ref_g[inv]) > 1e-12
        if off.any():
            names = names.copy()
            names[named[off]] = -1
        return names

    def _keep(self, names, slot, lo, hi, key_of, block, geometry) -> None:
        """Keep pieces ``names`` (slot -1: new) as known over ``[lo, hi]``: their old contacts and the new
        ``block`` columns, row ``r`` of which is piece ``key_of[r]``'s."""
        n = len(names)
        new = slot < 0
        if new.any():
            add = int(new.sum())
            fresh = len(self._w) + np.arange(add)
            slot = slot.copy()
            slot[new] = fresh
            self._w = np.concatenate([self._w, np.zeros((add, 2))])
            self._geometry = np.concatenate([self._geometry, geometry[new]])
            self._start = np.concatenate([self._start, np.zeros(add, dtype=np.int64)])
            self._count = np.concatenate([self._count, np.zeros(add, dtype=np.int64)])
            names_all = np.concatenate([self._names, names[new]])
            order = np.argsort(names_all, kind="stable")
            self._names = names_all[order]
            self._slot = np.concatenate([self._slot, fresh])[order]
        old_n = self._count[slot]
        own, local = ragged(old_n)
        old = self._cols[:, self._start[slot][own] + local]
        key = np.concatenate([own, key_of])
        order = np.argsort(key, kind="stable")
        merged = np.concatenate([old, block], axis=1)[:, order]
        counts = np.bincount(key, minlength=n)
        self._w[slot] = np.column_stack([lo, hi])
        self._count[slot] = counts
        self._start[slot] = self._used + np.concatenate([[0], np.cumsum(counts)[:-1]])
        self._append(merged)

    def _append(self, block: np.ndarray) -> None:
        need = self._used + block.shape[1]
        if need > self._cols.shape[1]:
            grown = np.zeros((4, max(need, 2 * self._cols.shape[1], 1024)))
            grown[:, :self._used] = self._cols[:, :self._used]
            self._cols = grown
        self._cols[:, self._used:need] = block
        self._used = need

    def _sweep(self, pos, heading, grow, lo, hi) -> tuple:
        """Contacts ``(q, t0, t1, s_lo, s_hi)`` of still pieces over windows ``[lo, hi]``, sorted by piece."""
        self.swept += len(pos)
        pos = np.ascontiguousarray(pos, dtype=float)
        window = bool(np.isfinite(lo).any() or np.isfinite(hi).any())
        q, p, s_lo, s_hi = self.obstacles.sweeps(self.verts, pos, pos, heading, grow, lo if window else None,
                                                 hi if window else None, cache=False)
        t0, t1 = self.obstacles.spans(p)
        order = np.argsort(q, kind="stable")
        return q[order], t0[order], t1[order], s_lo[order], s_hi[order]
