"""Fleet projections: what robots planned earlier make unsafe on a shared roadmap, kept as they are added.

Each planned robot becomes a moving body for all later ones; it is projected
once, over its whole time span, onto every edge traversal and node of the
roadmap it comes near, and the result is merged into stores the later
searches read without asking.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import circumradius
from ..util import ragged
from .bodies import ObstacleSet
from .broad_phase import SegmentBoxes
from .edge_safety import EdgeSafety
from .interval_sets import IntervalStore, merge_intervals
from .node_safety import NodeIntervals, safe_complement, standing_contacts

__all__ = ["Imprint", "Imprints"]


@dataclass(frozen=True)
class Imprint:
    """What some bodies make unsafe on a roadmap (:meth:`Imprints.project`), as :meth:`IntervalStore.merge` takes it.

    ``edge`` is ``(keys, group, lo, hi)`` of the forbidden departures of
    traversals ``2 * edge + forward`` (interval ``i`` belongs to
    ``keys[group[i]]``), ``node`` the same of the nodes' unsafe times.
    """

    edge: tuple
    node: tuple

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for part in (self.edge, self.node) for a in part)


class Imprints:
    """What moving bodies make unsafe on one roadmap, per edge traversal and node, kept as bodies are added.

    For a fleet, where each planned robot becomes a body for all later ones:
    every body is projected once, over its whole time span, onto all the
    roadmap's edges and nodes it comes near (in one vectorized pass), instead
    of each later search asking for the edges it reaches. The sets are the
    same ones :class:`EdgeSafety` and :func:`node_intervals` compute against
    all the bodies together: exact for every departure time (why: see
    docs/design/safety.md, 'Imprints').

    Parameters
    ----------
    horizon, step : float
        As for :class:`ObstacleSet`.
    verts : numpy.ndarray
        Robot footprint.
    nodes, edges, durations : numpy.ndarray
        The roadmap's node poses, undirected edges and travel times (of one speed and turn rate).
    margin : float
        Clearance kept.
    boxes : dict, optional
        Where the :class:`SegmentBoxes` of the roadmap's edges and nodes are
        kept as they are first needed; imprints of one roadmap, footprint and
        margin may share one (they are the same).
    more_nodes : numpy.ndarray, optional
        ``(k, 3)`` poses that are not the roadmap's (corner poses, say), numbered after ``nodes`` for
        ``edges`` only: their moves are imprinted, their node intervals are not (:attr:`nodes` stays the
        roadmap's, whose node intervals are kept).
    """

    def __init__(self, horizon: float, step: float, verts, nodes, edges, durations, margin: float,
                 boxes: dict | None = None, more_nodes: np.ndarray | None = None):
        self.horizon, self.step, self.margin = float(horizon), float(step), float(margin)
        self.verts, self.nodes, self.edges, self.durations = verts, nodes, edges, durations
        self.more_nodes = np.zeros((0, 3)) if more_nodes is None else more_nodes
        # the poses the edges are numbered over: the roadmap's nodes, then the others
        self.edge_nodes = nodes if not len(self.more_nodes) else np.concatenate([nodes, self.more_nodes])
        self.radius = circumradius(verts)
        self.edge_store = IntervalStore(2 * len(edges))  # unsafe departures of traversal 2 * edge + forward
        self._node = IntervalStore(len(nodes))  # unsafe times of each node
        self._boxes: dict[str, SegmentBoxes] = {} if boxes is None else boxes  # edges and nodes, grown by the reach
        self._key_maps = None

    @property
    def nbytes(self) -> int:
        """Memory its stores take."""
        return self.edge_store.nbytes + self._node.nbytes

    def copy(self) -> "Imprints":
        """Another store with the same contents (for a new planning order)."""
        other = Imprints(self.horizon, self.step, self.verts, self.nodes, self.edges, self.durations, self.margin,
                         self._boxes, self.more_nodes)
        other.edge_store, other._node = self.edge_store.copy(), self._node.copy()
        return other

    def _near(self, kind: str, mine: ObstacleSet) -> np.ndarray:
        """Roadmap edges (``kind`` "edge") or nodes ("node") that a chunk of ``mine`` comes near (see :class:`SegmentBoxes`)."""
        boxes = self._boxes.get(kind)
        if boxes is None:
            a = self.edge_nodes[self.edges[:, 0], :2] if kind == "edge" else self.nodes[:, :2]
            b = self.edge_nodes[self.edges[:, 1], :2] if kind == "edge" else a
            boxes = self._boxes[kind] = SegmentBoxes(a, b, self.radius + self.margin)
        return boxes.near(mine)

    def add(self, bodies) -> None:
        """Project bodies (a list, or an :class:`ObstacleSet` holding them) onto every edge and node they come near."""
        self.merge_in(self.project(bodies))

    def project(self, bodies) -> "Imprint":
        """What bodies (a list, or an :class:`ObstacleSet` holding them) make unsafe here, without keeping it."""
        if isinstance(bodies, ObstacleSet):
            mine = bodies
        else:
            mine = ObstacleSet(self.horizon, self.step)
            for body in bodies:
                mine.add(body)
        edge = node = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0))
        if len(self.edges) == 0 or len(mine) == 0:
            return Imprint(edge, node)
        near = self._near("edge", mine)
        if len(near):
            es = EdgeSafety(mine, self.verts, self.edge_nodes, self.edges, self.durations, self.margin, self.step)
            ptr, lo, hi = es.both_ways(near)
            edge = (np.concatenate([2 * near + 1, 2 * near]), ragged(np.diff(ptr))[0], lo, hi)
        near = self._near("node", mine)
        if len(near):
            q, t0, t1 = standing_contacts(mine, self.verts, self.nodes[near], self.margin)
            ptr, lo, hi = merge_intervals(q, t0, t1, len(near))  # merged: a kept imprint takes less room
            node = (near, ragged(np.diff(ptr))[0], lo, hi)
        return Imprint(edge, node)

    def merge_in(self, imprint: Imprint) -> None:
        """Union a :meth:`project` result (of this roadmap, footprint and margin) into the stores."""
        self.edge_store.merge(*imprint.edge)
        self._node.merge(*imprint.node)

    def key_map(self, ids: np.ndarray, flip: np.ndarray, n_keys: int, copy: bool = True) -> np.ndarray:
        """Traversal key ``2 * edge + forward`` of a query graph -> its roadmap edge's key here (-1: none); a fresh copy.

        ``ids[e]`` is the roadmap edge of query-graph edge ``e`` (-1: none, e.g. an
        attachment edge) and ``flip[e]`` whether it runs the roadmap edge backwards; the
        map is kept for the last ``ids`` array seen (robots of a lattice share one). With ``copy`` False, the
        kept map itself, which the caller must not write to.
        """
        hit = self._key_maps
        if hit is None or hit[0] is not ids or hit[1] is not flip or len(hit[2]) != n_keys:
            key_map = np.full(n_keys, -1, dtype=np.int64)
            on = np.flatnonzero(ids >= 0)
            key_map[2 * on + 1], key_map[2 * on] = self.traversal_keys(ids[on], flip[on])
            hit = self._key_maps = (ids, flip, key_map)
        return hit[2].copy() if copy else hit[2]

    @staticmethod
    def traversal_keys(ids: np.ndarray, flip: np.ndarray) -> tuple:
        """Keys here of the forward and the backward traversals of query edges on roadmap edges ``ids``
        (``flip``: listed the other way round there)."""
        f = np.asarray(flip).astype(np.int64)
        return 2 * ids + 1 - f, 2 * ids + f  # forward here is forward there unless flipped

    def edge(self, edge: int, forward: bool):
        """Forbidden departure times ``(lo, hi)`` of one traversal of a roadmap edge."""
        return self.edge_store.get(2 * edge + int(forward))

    def node_safe(self, nodes) -> NodeIntervals:
        """Safe intervals of roadmap nodes, CSR."""
        nodes = np.asarray(nodes, dtype=np.int64)
        _, lo, hi = self._node.gather(nodes)
        # the store's runs are sorted and disjoint already: they are the merged unsafe intervals
        ptr = np.concatenate([[0], np.cumsum(self._node.count[nodes])])
        return safe_complement(ptr, lo, hi, len(nodes))
