"""PRM roadmap over (x, y) or (x, y, theta), built against the static world, and its cache.

Sampling: ``GAUSS_SHARE`` of the nodes by Gaussian sampling near obstacles (a
pair of poses at a footprint-sized distance, keeping the valid one when its
partner is invalid), ``BRIDGE_SHARE`` by the bridge test (the free midpoint of
two blocked poses, so doors and narrow gaps get nodes), the rest uniformly over
the floor; a share the floor does not yield is topped up with uniform nodes. Connection: each node is joined to its nearest
neighbours, in a metric that weights rotation by the footprint's
circumradius, until it has ``min_edges`` valid edges or its candidates run
out. Query poses (start, goal, stops) are attached with more neighbours and
never change the cached roadmap.
"""

from __future__ import annotations

import hashlib
import json
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit
from scipy.spatial import cKDTree

from ..geometry import StaticWorld, angle_delta
from ..util import atomic_write
from ..geometry import circumradius
from ..util import Kept

__all__ = ["Roadmap", "QueryGraph", "build_roadmap", "roadmap_key", "query_graph", "RoadmapCache", "CACHE_FORMAT"]

CACHE_FORMAT = "swarmplan-roadmap/4"  # 2: bridge-test samples; 3: 15 % of them; 4: checks cover the gap on turns
GAUSS_SHARE = 0.15
BRIDGE_SHARE = 0.15
BRIDGE_ROUNDS = 12
QUERY_NEIGHBOURS = 4  # query poses try this many times min_edges candidates
_MAX_ROUNDS = 6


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
    a, b = nodes[edges[:, 0]], nodes[edges[:, 1]]
    dist = np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1])
    turn = np.abs(angle_delta(a[:, 2], b[:, 2]))
    return np.maximum(dist / speed, turn / turn_rate)


def roadmap_key(payload: dict) -> str:
    """Hash of everything a roadmap depends on (a JSON-able mapping)."""
    sampling = {"gauss": GAUSS_SHARE, "bridge": BRIDGE_SHARE, "bridge_rounds": BRIDGE_ROUNDS}
    blob = json.dumps({"format": CACHE_FORMAT, "sampling": sampling, **payload}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:24]


def _metric_coords(poses: np.ndarray, radius: float, rotation: bool) -> np.ndarray:
    if not rotation:
        return poses[:, :2]
    th = np.mod(np.radians(poses[:, 2]), 2 * np.pi) * radius
    return np.column_stack([poses[:, :2], th])


def _tree(poses, radius, rotation) -> cKDTree:
    coords = _metric_coords(poses, radius, rotation)
    if not rotation:
        return cKDTree(coords)
    big = float(np.max(np.abs(coords[:, :2]))) * 4 + 10.0
    return cKDTree(coords, boxsize=[big, big, 2 * np.pi * radius])


def _sample(world: StaticWorld, verts, rng, count: int, rotation: bool, heading: float) -> np.ndarray:
    """Draw ``count`` valid poses (fewer if the free space is too small to find them)."""
    radius = circumradius(verts)
    obstacles = len(world.dilated) > 0
    want = {
        "gauss": int(round(count * GAUSS_SHARE)) if obstacles else 0,
        "bridge": int(round(count * BRIDGE_SHARE)) if obstacles else 0,
    }
    want["uniform"] = count - want["gauss"] - want["bridge"]

    def uniform(n):
        th = rng.uniform(-180.0, 180.0, n) if rotation else np.full(n, heading)
        return np.column_stack([rng.uniform(0, world.width, n), rng.uniform(0, world.height, n), th])

    def partner(p1, scale):
        p2 = p1.copy()
        p2[:, :2] += rng.normal(0.0, scale, (len(p1), 2))
        if rotation:
            p2[:, 2] = np.mod(p2[:, 2] + rng.normal(0.0, 30.0, len(p1)) + 180.0, 360.0) - 180.0
        return p2

    found = {k: [] for k in want}
    have = dict.fromkeys(want, 0)
    for rnd in range(200):
        # the bridge test finds little on an open floor: it gets a few rounds, the rest is topped up
        if all(have[k] >= want[k] for k in want if k != "bridge") and (have["bridge"] >= want["bridge"] or rnd >= BRIDGE_ROUNDS):
            break
        batch = max(2 * count, 256)
        if have["uniform"] < want["uniform"]:
            p = uniform(batch)
            p = p[world.poses_valid(verts, p)]
            found["uniform"].append(p)
            have["uniform"] += len(p)
        if have["gauss"] < want["gauss"]:
            p1 = uniform(batch)
            p2 = partner(p1, radius)
            v1, v2 = world.poses_valid(verts, p1), world.poses_valid(verts, p2)
            p = np.concatenate([p1[v1 & ~v2], p2[v2 & ~v1]])
            found["gauss"].append(p)
            have["gauss"] += len(p)
        if have["bridge"] < want["bridge"] and rnd < BRIDGE_ROUNDS:
            # bridge test (Hsu et al., 2003): two blocked poses whose midpoint is free lie across a
            # narrow passage; the midpoint is kept
            p1 = uniform(batch)
            p1 = p1[~world.poses_valid(verts, p1)]
            p2 = partner(p1, 2.0 * radius)
            blocked = ~world.poses_valid(verts, p2)
            mid = p1[blocked].copy()
            mid[:, :2] = 0.5 * (p1[blocked, :2] + p2[blocked, :2])
            if rotation:
                mid[:, 2] = p1[blocked, 2] + 0.5 * angle_delta(p1[blocked, 2], p2[blocked, 2])
            p = mid[world.poses_valid(verts, mid)]
            found["bridge"].append(p)
            have["bridge"] += len(p)
    taken = {k: np.concatenate(found[k])[:want[k]] if found[k] else np.zeros((0, 3)) for k in want}
    short = want["gauss"] + want["bridge"] - len(taken["gauss"]) - len(taken["bridge"])
    if short > 0:  # top the shares up with uniform nodes
        spare = np.concatenate(found["uniform"])[want["uniform"]:] if found["uniform"] else np.zeros((0, 3))
        extra = spare[:short]
        if len(extra) < short:
            more = uniform(max(4 * short, 256))
            extra = np.concatenate([extra, more[world.poses_valid(verts, more)]])[:short]
        taken["uniform"] = np.concatenate([taken["uniform"], extra])
    return np.concatenate([taken["uniform"], taken["gauss"], taken["bridge"]])


def _connect(world, verts, nodes, tree_nodes, radius, rotation, query_idx, k_min, planner, max_edge, k_start):
    """Edges from the nodes ``query_idx`` to their nearest valid neighbours among ``tree_nodes``.

    Returns an array of pairs ``(query node, tree node)`` of valid motions.
    """
    tree = _tree(tree_nodes, radius, rotation)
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
        )
        parts.append(pairs)
    if len(poses) > 1:
        ii, jj = np.triu_indices(len(poses), 1)
        a, b = poses[ii], poses[jj]
        keep = ~np.all(np.isclose(a, b), axis=1)
        if planner.max_edge is not None:
            keep &= np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]) <= planner.max_edge
        ok = np.zeros(len(ii), dtype=bool)
        ok[keep] = world.motions_valid(verts, a[keep], b[keep], planner.resolution.translation, planner.resolution.rotation)
        parts.append(np.column_stack([qidx[ii[ok]], qidx[jj[ok]]]))
    # identical query poses share one node
    for k in range(1, len(poses)):
        same = np.flatnonzero(np.all(np.isclose(poses[:k], poses[k]), axis=1))
        if len(same):
            qidx[k] = qidx[same[0]]
    return query_graph(nodes, np.concatenate(parts), qidx)


def query_graph(nodes: np.ndarray, edges: np.ndarray, query_nodes: np.ndarray) -> QueryGraph:
    """A :class:`QueryGraph` over ``nodes``: undirected ``edges`` (duplicates dropped) as CSR both ways."""
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    n = max(len(nodes), 1)
    # an edge (i <= j) as the number i * n + j: sorting those sorts the pairs (a roadmap's own edges come
    # sorted, and a stable sort takes them as one run), far quicker than numpy's unique over rows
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


def kept_for(store: Kept, key, roadmap: Roadmap, build):
    """``build()``, kept in ``store`` under ``key`` for this roadmap's content.

    A roadmap loaded again (new arrays, same content) finds what was kept; one
    whose arrays changed since, even the same ones written to, does not: the
    read-only arrays seen are trusted by identity, the others compared with
    copies taken then.
    """
    hit = store.get(key)
    if hit is not None and not all(
            (y is seen and not y.flags.writeable) or np.array_equal(x, y)
            for x, seen, y in zip(hit[0], hit[1], (roadmap.nodes, roadmap.edges))):
        hit = None
    if hit is None:
        hit = ((roadmap.nodes.copy(), roadmap.edges.copy()), (roadmap.nodes, roadmap.edges), build())
        store.put(key, hit)
    return hit[2]


HELD_ROADMAPS = 8  # roadmaps a cache keeps in memory after loading them


class RoadmapCache:
    """Roadmaps stored one file per key in a folder; corrupt files are rebuilt with a warning."""

    def __init__(self, folder):
        self.folder = Path(folder)
        # roadmaps this cache loaded (read-only), by key, with the file's (inode, size, mtime, ctime) then: a
        # file unchanged since is not read and checked again (many scenarios on one floor, one process)
        self._held = Kept(limit=HELD_ROADMAPS)

    @staticmethod
    def _stamp(path: Path):
        st = path.stat()
        return st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns

    def path(self, key: str) -> Path:
        return self.folder / f"{key}.npz"

    @staticmethod
    def _checksum(nodes, edges) -> str:
        h = hashlib.sha256()
        h.update(np.ascontiguousarray(nodes, dtype="<f8").tobytes())
        h.update(np.ascontiguousarray(edges, dtype="<i8").tobytes())
        return h.hexdigest()

    def load(self, key: str) -> Roadmap | None:
        """The cached roadmap for ``key``, or None when absent or unusable (warned)."""
        path = self.path(key)
        if not path.exists():
            return None
        held = self._held.get(key)
        if held is not None:
            try:
                if held[0] == self._stamp(path):
                    return held[1]
            except OSError:
                pass
        try:
            with np.load(path, allow_pickle=False) as data:
                meta = json.loads(str(data["meta"]))
                nodes = np.array(data["nodes"], dtype=float)
                edges = np.array(data["edges"], dtype=np.int64)
            problem = None
            if meta.get("format") != CACHE_FORMAT:
                problem = f"format {meta.get('format')!r}, expected {CACHE_FORMAT!r}"
            elif meta.get("key") != key:
                problem = "its key does not match its name"
            elif meta.get("checksum") != self._checksum(nodes, edges):
                problem = "checksum mismatch"
            elif nodes.ndim != 2 or nodes.shape[1] != 3 or edges.ndim != 2 or edges.shape[1] != 2:
                problem = "arrays of the wrong shape"
            elif len(edges) and (edges.min() < 0 or edges.max() >= len(nodes)):
                problem = "edges name missing nodes"
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, json.JSONDecodeError) as exc:
            problem = f"unreadable ({type(exc).__name__})"
        if problem:
            warnings.warn(f"roadmap cache {path}: {problem}; rebuilding", RuntimeWarning, stacklevel=2)
            return None
        nodes.flags.writeable = edges.flags.writeable = False  # held and handed out again
        roadmap = Roadmap(nodes, edges, key, bool(meta["rotation"]), float(meta["radius"]))
        self._hold(path, roadmap)
        return roadmap

    def _hold(self, path: Path, roadmap: Roadmap) -> None:
        try:
            stamp = self._stamp(path)
        except OSError:
            return
        self._held.put(roadmap.key, (stamp, roadmap))

    def save(self, roadmap: Roadmap) -> Path:
        """Write atomically (temporary file in the same folder, then rename)."""
        self.folder.mkdir(parents=True, exist_ok=True)
        meta = {
            "format": CACHE_FORMAT,
            "key": roadmap.key,
            "rotation": roadmap.rotation,
            "radius": roadmap.radius,
            "checksum": self._checksum(roadmap.nodes, roadmap.edges),
        }
        path = self.path(roadmap.key)

        def write(tmp: str) -> None:
            with open(tmp, "wb") as fh:
                np.savez(fh, nodes=roadmap.nodes, edges=roadmap.edges, meta=np.array(json.dumps(meta)))

        atomic_write(path, write)
        return path
