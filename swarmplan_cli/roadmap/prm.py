"""PRM roadmap over (x, y) or (x, y, theta), built against the static world, and its query attachment.

Sampling: ``GAUSS_SHARE`` of the nodes by Gaussian sampling near obstacles (a
pair of poses at a footprint-sized distance, keeping the valid one when its
partner is invalid), ``BRIDGE_SHARE`` by the bridge test (the free midpoint of
two blocked poses, so doors and narrow gaps get nodes), the rest uniformly over
the floor; a share the floor does not yield is topped up with uniform nodes.
Connection: each node is joined to its nearest neighbours, in a metric that
weights rotation by the footprint's circumradius, until it has ``min_edges``
valid edges or its candidates run out. Query poses (start, goal, stops) are
attached with more neighbours and never change the cached roadmap.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..geometry import StaticWorld, angle_delta, circumradius
from ..util import Kept
from .graph import QueryGraph, Roadmap, query_graph

__all__ = ["build_roadmap", "attach"]

# the shares and rounds, and what was tried: docs/design/roadmap.md, 'Sampling shares and the bridge test'
GAUSS_SHARE = 0.15
BRIDGE_SHARE = 0.15
BRIDGE_ROUNDS = 12
QUERY_NEIGHBOURS = 4  # query poses try this many times min_edges candidates
_MAX_ROUNDS = 6


def _sampling() -> dict:
    """The sampling settings every PRM depends on, for its cache key (read when asked, as tests patch them)."""
    return {"gauss": GAUSS_SHARE, "bridge": BRIDGE_SHARE, "bridge_rounds": BRIDGE_ROUNDS}


def build_roadmap(world: StaticWorld, verts: np.ndarray, planner, *, rotation: bool, heading: float, key: str) -> Roadmap:
    """Build the PRM roadmap of one footprint.

    Parameters
    ----------
    world : StaticWorld
        Floor and dilated static obstacles.
    verts : numpy.ndarray
        ``(N, 2)`` body-frame footprint.
    planner : scenario.Planner
        ``samples``, ``min_edges``, ``max_edge``, ``resolution`` and ``seed`` are used.
    rotation : bool
        Sample headings too; else every node has heading ``heading``.
    heading : float
        Fixed heading (deg) when ``rotation`` is false.
    key : str
        Cache key recorded in the roadmap.
    """
    rng = np.random.default_rng(planner.seed)
    radius = circumradius(verts)
    nodes = _sample(world, verts, rng, planner.samples, rotation, heading)
    if len(nodes) < 2:
        return Roadmap(nodes, np.zeros((0, 2), dtype=int), key, rotation, radius)
    pairs = _connect(
        world, verts, nodes, nodes, radius, rotation, np.arange(len(nodes)),
        planner.min_edges, planner, planner.max_edge, planner.min_edges,
    )
    edges = np.unique(np.sort(pairs, axis=1), axis=0) if len(pairs) else np.zeros((0, 2), dtype=int)
    return Roadmap(nodes, edges.astype(np.int64), key, rotation, radius)


def attach(roadmap: Roadmap, world: StaticWorld, verts, planner, poses) -> QueryGraph:
    """Attach query poses (start, goal, stops) to a copy of the roadmap.

    Each pose is joined to its nearest valid roadmap nodes (``QUERY_NEIGHBOURS``
    times ``min_edges`` of them at first, more while fewer are valid) and to
    the other query poses it can reach directly.
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    n = len(roadmap.nodes)
    nodes = np.concatenate([roadmap.nodes, poses]) if n else poses.copy()
    qidx = np.arange(n, n + len(poses))
    parts = [roadmap.edges]
    if n:
        pairs = _connect(
            world, verts, nodes, roadmap.nodes, roadmap.radius, roadmap.rotation, qidx,
            planner.min_edges, planner, planner.max_edge, QUERY_NEIGHBOURS * planner.min_edges,
            tree=_roadmap_tree(roadmap),
        )
        parts.append(pairs)
    if len(poses) > 1:
        parts.append(_query_pairs(world, verts, planner, poses, qidx))
    # identical query poses share one node
    for k in range(1, len(poses)):
        same = np.flatnonzero(np.all(np.isclose(poses[:k], poses[k]), axis=1))
        if len(same):
            qidx[k] = qidx[same[0]]
    return query_graph(nodes, np.concatenate(parts), qidx)


def _query_pairs(world: StaticWorld, verts, planner, poses: np.ndarray, qidx: np.ndarray) -> np.ndarray:
    """Edges between the query poses (nodes ``qidx``) that reach each other by a valid straight motion."""
    ii, jj = np.triu_indices(len(poses), 1)
    a, b = poses[ii], poses[jj]
    keep = ~np.all(np.isclose(a, b), axis=1)
    if planner.max_edge is not None:
        keep &= np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]) <= planner.max_edge
    ok = np.zeros(len(ii), dtype=bool)
    ok[keep] = world.motions_valid(verts, a[keep], b[keep], planner.resolution.translation, planner.resolution.rotation)
    return np.column_stack([qidx[ii[ok]], qidx[jj[ok]]])


def _metric_coords(poses: np.ndarray, radius: float, rotation: bool) -> np.ndarray:
    if not rotation:
        return poses[:, :2]
    th = np.mod(np.radians(poses[:, 2]), 2 * np.pi) * radius
    return np.column_stack([poses[:, :2], th])


_TREES = Kept(limit=4)  # (roadmap key, radius, rotation) -> (its nodes array, their tree)


def _roadmap_tree(roadmap: Roadmap) -> cKDTree:
    """The k-d tree of a roadmap's nodes, kept: every robot's query poses attach to the same tree."""
    key = (roadmap.key, roadmap.radius, roadmap.rotation)
    hit = _TREES.get(key)
    if hit is None or hit[0] is not roadmap.nodes:
        hit = (roadmap.nodes, _tree(roadmap.nodes, roadmap.radius, roadmap.rotation))
        _TREES.put(key, hit)
    return hit[1]


def _tree(poses, radius, rotation) -> cKDTree:
    coords = _metric_coords(poses, radius, rotation)
    if not rotation:
        return cKDTree(coords)
    # Periodic in heading only: x and y get a period far beyond their spread, so no distance wraps.
    big = float(np.max(np.abs(coords[:, :2]))) * 4 + 10.0
    box = np.array([big, big, 2 * np.pi * radius])
    # cKDTree wants every coordinate in [0, period). A node's origin may lie off the floor (x or y < 0: a
    # footprint whose origin is outside it, off its centre), and a heading just under 0 can round up to a
    # whole turn; both are moved by whole periods, which keeps every distance (a coordinate already in
    # range is kept bit for bit: the remainder is exact).
    coords = np.mod(coords, box)
    coords[coords >= box] = 0.0  # -1e-20 plus a period rounds to the period
    return cKDTree(coords, boxsize=box)


def _sample(world: StaticWorld, verts, rng, count: int, rotation: bool, heading: float) -> np.ndarray:
    """Draw ``count`` valid poses (fewer if the free space is too small to find them).

    Uniform poses first, then the Gaussian ones, then the bridge test's (see
    :class:`_Samplers`): the order in which ``rng`` is drawn from, and so the
    roadmap of a seed, depends on it.
    """
    obstacles = len(world.dilated) > 0
    want = {
        "gauss": int(round(count * GAUSS_SHARE)) if obstacles else 0,
        "bridge": int(round(count * BRIDGE_SHARE)) if obstacles else 0,
    }
    want["uniform"] = count - want["gauss"] - want["bridge"]
    draw = _Samplers(world, verts, rng, rotation, heading)
    found = _draw_rounds(draw, want, count)
    return _top_up(draw, want, found)


class _Samplers:
    """The three samplers of the PRM over one floor and footprint, drawing from one generator."""

    def __init__(self, world: StaticWorld, verts, rng, rotation: bool, heading: float):
        self.world, self.verts, self.rng = world, verts, rng
        self.rotation, self.heading = rotation, heading
        self.radius = circumradius(verts)

    def uniform(self, n: int) -> np.ndarray:
        """``n`` poses uniformly over the floor (valid or not)."""
        rng = self.rng
        th = rng.uniform(-180.0, 180.0, n) if self.rotation else np.full(n, self.heading)
        return np.column_stack([rng.uniform(0, self.world.width, n), rng.uniform(0, self.world.height, n), th])

    def partner(self, p1: np.ndarray, scale: float) -> np.ndarray:
        """A pose near each of ``p1``: moved by a normal step of deviation ``scale`` (and turned, with rotation)."""
        p2 = p1.copy()
        p2[:, :2] += self.rng.normal(0.0, scale, (len(p1), 2))
        if self.rotation:
            p2[:, 2] = np.mod(p2[:, 2] + self.rng.normal(0.0, 30.0, len(p1)) + 180.0, 360.0) - 180.0
        return p2

    def valid_uniform(self, n: int) -> np.ndarray:
        """The valid ones of ``n`` uniform poses."""
        p = self.uniform(n)
        return p[self.world.poses_valid(self.verts, p)]

    def gauss(self, n: int) -> np.ndarray:
        """Of ``n`` uniform poses and their partners a footprint away, the valid one of each pair that has one."""
        p1 = self.uniform(n)
        p2 = self.partner(p1, self.radius)
        v1, v2 = self.world.poses_valid(self.verts, p1), self.world.poses_valid(self.verts, p2)
        return np.concatenate([p1[v1 & ~v2], p2[v2 & ~v1]])

    def bridge(self, n: int) -> np.ndarray:
        """The bridge test (Hsu et al., 2003) on ``n`` uniform poses.

        Two blocked poses whose midpoint is free lie across a narrow passage;
        the midpoint is kept.
        """
        world, verts = self.world, self.verts
        p1 = self.uniform(n)
        p1 = p1[~world.poses_valid(verts, p1)]
        p2 = self.partner(p1, 2.0 * self.radius)
        blocked = ~world.poses_valid(verts, p2)
        mid = p1[blocked].copy()
        mid[:, :2] = 0.5 * (p1[blocked, :2] + p2[blocked, :2])
        if self.rotation:
            mid[:, 2] = p1[blocked, 2] + 0.5 * angle_delta(p1[blocked, 2], p2[blocked, 2])
        return mid[world.poses_valid(verts, mid)]


def _draw_rounds(draw: _Samplers, want: dict, count: int) -> dict:
    """Rounds of each sampler still short of its share (the bridge test for ``BRIDGE_ROUNDS`` at most)."""
    found = {k: [] for k in want}
    have = dict.fromkeys(want, 0)
    for rnd in range(200):
        # the bridge test finds little on an open floor: it gets a few rounds, the rest is topped up
        if all(have[k] >= want[k] for k in want if k != "bridge") and (have["bridge"] >= want["bridge"] or rnd >= BRIDGE_ROUNDS):
            break
        batch = max(2 * count, 256)
        if have["uniform"] < want["uniform"]:
            p = draw.valid_uniform(batch)
            found["uniform"].append(p)
            have["uniform"] += len(p)
        if have["gauss"] < want["gauss"]:
            p = draw.gauss(batch)
            found["gauss"].append(p)
            have["gauss"] += len(p)
        if have["bridge"] < want["bridge"] and rnd < BRIDGE_ROUNDS:
            p = draw.bridge(batch)
            found["bridge"].append(p)
            have["bridge"] += len(p)
    return found


def _top_up(draw: _Samplers, want: dict, found: dict) -> np.ndarray:
    """Each share cut to what was wanted, the Gaussian and bridge ones topped up with uniform poses."""
    taken = {k: np.concatenate(found[k])[:want[k]] if found[k] else np.zeros((0, 3)) for k in want}
    short = want["gauss"] + want["bridge"] - len(taken["gauss"]) - len(taken["bridge"])
    if short > 0:  # top the shares up with uniform nodes
        spare = np.concatenate(found["uniform"])[want["uniform"]:] if found["uniform"] else np.zeros((0, 3))
        extra = spare[:short]
        if len(extra) < short:
            more = draw.uniform(max(4 * short, 256))
            extra = np.concatenate([extra, more[draw.world.poses_valid(draw.verts, more)]])[:short]
        taken["uniform"] = np.concatenate([taken["uniform"], extra])
    return np.concatenate([taken["uniform"], taken["gauss"], taken["bridge"]])


def _connect(world, verts, nodes, tree_nodes, radius, rotation, query_idx, k_min, planner, max_edge, k_start,
             tree: cKDTree | None = None):
    """Edges from the nodes ``query_idx`` to their nearest valid neighbours among ``tree_nodes``
    (``tree``: their k-d tree, when made before).

    Returns an array of pairs ``(query node, tree node)`` of valid motions.
    """
    tree = _tree(tree_nodes, radius, rotation) if tree is None else tree
    coords = _metric_coords(nodes[query_idx], radius, rotation)
    n_tree = len(tree_nodes)
    found = []
    degree = np.zeros(len(query_idx), dtype=int)
    checked = 0
    k = k_start
    pending = np.arange(len(query_idx))
    for _ in range(_MAX_ROUNDS):
        kk = min(k + 1, n_tree)
        if kk <= checked or len(pending) == 0:
            break
        dist, nbr = tree.query(coords[pending], k=list(range(checked + 1, kk + 1)))
        q = np.repeat(query_idx[pending], nbr.shape[1])
        t = nbr.ravel()
        live = (t < n_tree) & np.isfinite(dist.ravel())
        a_pose, b_pose = nodes[q], tree_nodes[np.minimum(t, n_tree - 1)]
        live &= ~np.all(np.isclose(a_pose, b_pose), axis=1)
        if max_edge is not None:
            live &= np.hypot(b_pose[:, 0] - a_pose[:, 0], b_pose[:, 1] - a_pose[:, 1]) <= max_edge
        q, t = q[live], t[live]
        owner = np.repeat(pending, nbr.shape[1])[live]
        ok = world.motions_valid(
            verts, nodes[q], tree_nodes[t], planner.resolution.translation, planner.resolution.rotation
        )
        found.append(np.column_stack([q[ok], t[ok]]))
        np.add.at(degree, owner[ok], 1)
        checked = kk
        pending = pending[degree[pending] < k_min]
        k *= 2
    return np.concatenate(found) if found else np.zeros((0, 2), dtype=int)
