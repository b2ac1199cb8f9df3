"""Node safety: the safe intervals of a footprint standing at roadmap nodes.

A node is unsafe during a piece's span when the robot's footprint there is
within ``margin + pad`` of the piece; a node's safe intervals are the gaps
between the merged unsafe spans.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..util import unique
from .bodies import ObstacleSet
from .broad_phase import SegmentBoxes
from .interval_sets import INF, IntervalStore, _split, merge_intervals

if TYPE_CHECKING:
    from .projections import Imprints

__all__ = ["NodeIntervals", "node_intervals", "standing_bodies", "standing_contacts", "safe_complement",
           "LazyNodeIntervals"]


@dataclass(frozen=True)
class NodeIntervals:
    """Safe intervals of every node, CSR: node i has ``lo[ptr[i]:ptr[i+1]]`` to ``hi[...]``."""

    ptr: np.ndarray
    lo: np.ndarray
    hi: np.ndarray

    def of(self, node: int):
        a, b = self.ptr[node], self.ptr[node + 1]
        return list(zip(self.lo[a:b].tolist(), self.hi[a:b].tolist()))


def node_intervals(obstacles: ObstacleSet, verts: np.ndarray, poses: np.ndarray, margin: float) -> NodeIntervals:
    """Safe intervals of a footprint standing at each of ``poses``.

    A pose nothing ever approaches has the single interval ``[0, inf)``; a
    pose unsafe at time 0 has no interval starting at 0.
    """
    n = len(poses)
    return safe_complement(*merge_intervals(*standing_contacts(obstacles, verts, poses, margin), n), n)


def standing_contacts(obstacles: ObstacleSet, verts: np.ndarray, poses: np.ndarray, margin: float):
    """``(pose index, t0, t1)`` of every piece that comes within ``margin`` of the footprint standing at a pose."""
    poses = np.asarray(poses, dtype=float)
    same = len(poses) > 0 and np.ptp(poses[:, 2]) == 0.0
    xy = poses[:, :2]
    q, p, _, _ = obstacles.sweeps(verts, xy, xy, poses[:, 2], margin, cache=same)
    return (q, *obstacles.spans(p))


def standing_bodies(obstacles: ObstacleSet, verts: np.ndarray, pose, margin: float) -> list[tuple[str, float, float]]:
    """Which bodies come within ``margin`` of the footprint standing at ``pose``, and when.

    The unsafe spans of :func:`node_intervals` told apart by body, to say why a pose is not free.

    Parameters
    ----------
    obstacles : ObstacleSet
    verts : numpy.ndarray
        ``(N, 2)`` body-frame footprint.
    pose : array_like
        ``(x, y, theta_deg)``.
    margin : float

    Returns
    -------
    list of (str, float, float)
        ``(body name, from, to)`` for each run of time a body is too close: the spans of its pieces
        that come near, merged (bodies of one name, such as a robot's footprints, as one), by ``from``,
        then name. As the safe intervals, a run may begin and end up to a piece's length early and late
        (pieces are grown by their motion); ``to`` is ``INF`` for a body that stays to the horizon.
    """
    pose = np.asarray(pose, dtype=float).reshape(1, 3)
    _, p, _, _ = obstacles.sweeps(verts, pose[:, :2], pose[:, :2], pose[:, 2], margin)
    if len(p) == 0:
        return []
    t0, t1 = obstacles.spans(p)
    names, of_name = np.unique(np.asarray(obstacles.names, dtype=object).astype(str), return_inverse=True)
    ptr, lo, hi = merge_intervals(of_name[obstacles.body_of(p)], t0, t1, len(names))
    who = np.repeat(np.arange(len(names)), np.diff(ptr))
    order = np.lexsort((who, lo))
    return [(str(names[int(who[k])]), float(lo[k]), float(hi[k])) for k in order]


def safe_complement(uptr: np.ndarray, ulo: np.ndarray, uhi: np.ndarray, n: int) -> NodeIntervals:
    """Safe intervals of ``n`` nodes from their merged unsafe intervals (CSR, as :func:`merge_intervals` gives them)."""
    counts = np.diff(uptr)
    # complement: gaps before, between and after the unsafe runs
    gap_lo_parts, gap_hi_parts, owner_parts = [], [], []
    idx = np.arange(n)
    first = uptr[:-1]
    has = counts > 0
    # before the first unsafe run (or everything, when none)
    lead_hi = np.where(has, ulo[np.minimum(first, max(len(ulo) - 1, 0))] if len(ulo) else INF, INF)
    lead_ok = ~has | (lead_hi > 0.0)
    gap_lo_parts.append(np.zeros(n)[lead_ok])
    gap_hi_parts.append(lead_hi[lead_ok])
    owner_parts.append(idx[lead_ok])
    if len(ulo):
        owner_u = np.repeat(idx, counts)
        last = np.zeros(len(ulo), dtype=bool)
        last[uptr[1:][has] - 1] = True
        nxt = np.concatenate([ulo[1:], [INF]])
        g_lo = uhi
        g_hi = np.where(last, INF, nxt)
        ok = np.isfinite(g_lo)
        gap_lo_parts.append(g_lo[ok])
        gap_hi_parts.append(g_hi[ok])
        owner_parts.append(owner_u[ok])
    owner = np.concatenate(owner_parts)
    glo = np.concatenate(gap_lo_parts)
    ghi = np.concatenate(gap_hi_parts)
    order = np.lexsort((glo, owner))
    owner, glo, ghi = owner[order], glo[order], ghi[order]
    ptr = np.concatenate([[0], np.cumsum(np.bincount(owner, minlength=n))])
    return NodeIntervals(ptr, glo, ghi)


class LazyNodeIntervals:
    """Safe intervals of a footprint at some of ``poses``, computed when asked for (a batch at a time).

    :meth:`csr` gives them as flat arrays, calling it gives ``(lo list, hi
    list)`` per node, as :func:`node_intervals` would; a node is computed
    once. With ``imprints`` (of the same footprint, on a roadmap whose nodes
    are the first poses), those nodes are read from it instead. With
    ``node_boxes`` (a :class:`SegmentBoxes` of the first poses, each a point
    grown by the footprint's circumradius plus ``margin``), poses no moving
    body comes near get ``[0, inf)`` without a contact test.
    """

    def __init__(self, obstacles: ObstacleSet, verts: np.ndarray, poses: np.ndarray, margin: float,
                 imprints: "Imprints | None" = None, node_boxes: "SegmentBoxes | None" = None):
        self.obstacles, self.verts, self.poses, self.margin = obstacles, verts, np.asarray(poses, float), margin
        self.imprints = imprints
        self.node_boxes = node_boxes
        self._near = None  # with node_boxes: which of its poses a moving body comes near
        self._known = IntervalStore(len(self.poses))  # kept for later searches
        self._have = np.zeros(len(self.poses), dtype=bool)

    def csr(self, nodes) -> tuple:
        """``(counts, lo, hi)``: the safe intervals of each of ``nodes``, node after node."""
        nodes = np.asarray(nodes, dtype=np.int64)
        new = unique(nodes[~self._have[nodes]])
        if len(new) and self.imprints is not None:
            mapped = new[new < len(self.imprints.nodes)]
            if len(mapped):
                self._keep(mapped, self.imprints.node_safe(mapped))
            new = new[new >= len(self.imprints.nodes)]
        if len(new) and self.node_boxes is not None:
            if self._near is None:
                self._near = np.zeros(self.node_boxes.n, dtype=bool)
                self._near[self.node_boxes.near(self.obstacles)] = True
            clear = new[new < self.node_boxes.n]
            clear = clear[~self._near[clear]]
            if len(clear):
                self._keep(clear, NodeIntervals(np.arange(len(clear) + 1), np.zeros(len(clear)), np.full(len(clear), INF)))
                new = new[self._have[new] == 0]
        if len(new):
            self._keep(new, node_intervals(self.obstacles, self.verts, self.poses[new], self.margin))
        _, lo, hi = self._known.gather(nodes)
        return self._known.count[nodes], lo, hi

    def _keep(self, nodes, ivs: "NodeIntervals") -> None:
        self._known.put(nodes, ivs.ptr, ivs.lo, ivs.hi)
        self._have[nodes] = True

    def __call__(self, nodes) -> list:
        counts, lo, hi = self.csr(nodes)
        return _split(np.concatenate([[0], np.cumsum(counts)]), lo.tolist(), hi.tolist())
