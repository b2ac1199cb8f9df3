"""The graphs of the roadmap stage: a :class:`Roadmap` (poses and undirected edges) and a :class:`QueryGraph`.

A roadmap is what the PRM (:mod:`.prm`) or the lattice (:mod:`.lattice`)
builds and the cache (:mod:`.cache`) stores; a query graph is a roadmap with
a robot's query poses attached, as CSR adjacency both ways, which the search
reads.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..geometry import angle_delta

__all__ = ["Roadmap", "QueryGraph", "edge_times", "query_graph"]


@dataclass(frozen=True)
class Roadmap:
    """A static roadmap: node poses and undirected edges (``i < j``)."""

    nodes: np.ndarray  # (n, 3) x, y, theta_deg
    edges: np.ndarray  # (m, 2) int
    key: str
    rotation: bool
    radius: float  # footprint circumradius used for the rotation metric

    def to_networkx(self, speed: float = 1.0, turn_rate: float = 90.0):
        """The roadmap as a ``networkx.Graph`` with ``pose`` node and ``time`` edge attributes."""
        import networkx as nx

        g = nx.Graph()
        for i, p in enumerate(self.nodes):
            g.add_node(i, pose=tuple(float(v) for v in p))
        times = edge_times(self.nodes, self.edges, speed, turn_rate)
        for (i, j), t in zip(self.edges.tolist(), times.tolist()):
            g.add_edge(i, j, time=t)
        return g


def edge_times(nodes, edges, speed: float, turn_rate: float) -> np.ndarray:
    """Travel time of each edge: ``max(distance / speed, |dtheta| / turn_rate)``."""
    i, j = edges[:, 0], edges[:, 1]
    x, y, th = nodes[:, 0], nodes[:, 1], nodes[:, 2]
    times = np.hypot(x[j] - x[i], y[j] - y[i]) / speed
    if len(th) and np.all(th == th[0]):  # no edge turns (a roadmap of one heading: every translating robot's)
        return times
    return np.maximum(times, np.abs(angle_delta(th[i], th[j])) / turn_rate)


@dataclass(frozen=True)
class QueryGraph:
    """A roadmap with query poses attached, as CSR adjacency (both directions)."""

    nodes: np.ndarray  # (n + q, 3)
    edges: np.ndarray  # (m', 2) undirected
    query_nodes: np.ndarray  # index of each query pose
    indptr: np.ndarray
    indices: np.ndarray  # neighbour node
    edge_of: np.ndarray  # undirected edge id of each CSR entry
    shared: bool = False  # the same (read-only) graph is handed to every robot: what is derived from it may be kept


def query_graph(nodes: np.ndarray, edges: np.ndarray, query_nodes: np.ndarray) -> QueryGraph:
    """A :class:`QueryGraph` over ``nodes``: undirected ``edges`` (duplicates dropped) as CSR both ways.

    Parameters
    ----------
    nodes : numpy.ndarray
        ``(n, 3)`` poses.
    edges : array_like
        ``(m, 2)`` node pairs, either way round, repeats allowed.
    query_nodes : numpy.ndarray
        The node of each query pose.

    Returns
    -------
    QueryGraph
        Edges ``i <= j`` sorted and distinct; each CSR row sorted by neighbour.
    """
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    n = max(len(nodes), 1)
    # an edge (i <= j) as the number i * n + j: sorting those sorts the pairs (a roadmap's own edges come
    # sorted, and a stable sort takes them as one run); not numpy's unique over rows: see
    # docs/design/roadmap.md, 'Query graph CSR'
    key = np.sort(np.minimum(edges[:, 0], edges[:, 1]) * n + np.maximum(edges[:, 0], edges[:, 1]), kind="stable")
    key = key[np.concatenate([[True], key[1:] != key[:-1]])] if len(key) else key
    edges = np.column_stack([key // n, key % n])
    indptr, indices, edge_of = _csr(edges[:, 0], edges[:, 1], len(nodes))
    return QueryGraph(nodes, edges, query_nodes, indptr, indices, edge_of)


@njit(cache=True)
def _csr(lo, hi, n):
    """CSR of undirected edges ``lo[e] <= hi[e]``, sorted by ``(lo, hi)``, both ways: ``(indptr, neighbour,
    edge)``, each row by neighbour (a counting sort: in row u, the edges from lower nodes come first)."""
    m = len(lo)
    indptr = np.zeros(n + 1, dtype=np.int64)
    for e in range(m):
        indptr[lo[e] + 1] += 1
        indptr[hi[e] + 1] += 1
    for u in range(n):
        indptr[u + 1] += indptr[u]
    fill = indptr[:-1].copy()
    indices = np.empty(2 * m, dtype=np.int64)
    edge_of = np.empty(2 * m, dtype=np.int64)
    for e in range(m):  # row hi[e], neighbour lo[e]: in edge order, so by neighbour
        r = hi[e]
        indices[fill[r]], edge_of[fill[r]] = lo[e], e
        fill[r] += 1
    for e in range(m):  # row lo[e], neighbour hi[e], after those
        r = lo[e]
        indices[fill[r]], edge_of[fill[r]] = hi[e], e
        fill[r] += 1
    return indptr, indices, edge_of
