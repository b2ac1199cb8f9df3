"""Lattice roadmaps: nodes at the centres of square cells, edges to their 4, 8 or 16 lattice neighbours.

A lattice is the graph grid planners search; building it as a
:class:`~swarmplan_cli.roadmap.Roadmap` lets swarmplan plan on exactly that
graph. A node is kept where the footprint fits (:meth:`StaticWorld.poses_valid`);
an edge is kept where the straight motion is valid at every checked pose
(:meth:`StaticWorld.motions_valid`, which checks closely enough for the
dilation to cover the gaps), like any roadmap edge. So with a disc
robot a diagonal move past a blocked corner is refused, as in grid planners
that require both side cells free.

With ``rotation`` the lattice has four headings per cell (0, 90, 180 and 270
degrees), joined by in-place quarter turns, and moves keep their heading.

With a ``reach`` (``planner.moves: any-angle``) the neighbourhood also holds
the straight moves: every step up to ``reach`` cells long that is not a whole
multiple of a shorter one (:func:`any_angle_offsets`), each checked exactly as
a translation (:meth:`StaticWorld.translations_valid`). The robots on the
lattice share them as they share its other edges (docs/design/roadmap.md,
'Any-angle lattice').
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..geometry import StaticWorld, circumradius, corner_poses
from ..util import Kept
from .cache import kept_for
from .graph import QueryGraph, Roadmap, query_graph

__all__ = ["OFFSETS", "any_angle_offsets", "lattice_cells", "build_lattice", "attach_lattice"]

#: Half of each neighbourhood, as (column step, row step); the other half is the reverse.
OFFSETS = {
    4: ((1, 0), (0, 1)),
    8: ((1, 0), (0, 1), (1, 1), (1, -1)),
    16: ((1, 0), (0, 1), (1, 1), (1, -1), (1, 2), (2, 1), (2, -1), (1, -2)),
}
_HEADINGS = (0.0, 90.0, 180.0, 270.0)
_CHUNK = 8192  # motions checked per call (bounds the memory of the pose checks)
#: Corner poses of an any-angle lattice lie this many dilations (at least 1 cm) outside the C-obstacles (so that
#: the chord between two next to each other on a rounded corner clears it),
CORNER_OFFSET = 1.0
#: ... at most one in a square this many dilations wide (a rounded corner keeps the poses a path bends at).
CORNER_SPACING = 4.0
#: ... and joined to the cells up to this many cells away (to other corner poses up to ``reach``).
CORNER_CELLS = 1.5


def lattice_cells(width: float, height: float, cell: float, origin) -> tuple[np.ndarray, np.ndarray]:
    """Centres of the lattice cells whose centre lies on the floor.

    Parameters
    ----------
    width, height : float
        Floor size (m).
    cell : float
        Cell size (m).
    origin : sequence of float
        Corner of cell (0, 0); cell ``(j, i)`` spans ``origin + cell * [j, j + 1] x [i, i + 1]``.

    Returns
    -------
    xs, ys : numpy.ndarray
        Increasing centre coordinates along x and along y.
    """
    ox, oy = float(origin[0]), float(origin[1])
    eps = 1e-9
    j = np.arange(np.ceil(-ox / cell - 0.5 - eps), np.floor((width - ox) / cell - 0.5 + eps) + 1)
    i = np.arange(np.ceil(-oy / cell - 0.5 - eps), np.floor((height - oy) / cell - 0.5 + eps) + 1)
    return ox + (j + 0.5) * cell, oy + (i + 0.5) * cell


def any_angle_offsets(reach: float, connect: int = 8) -> tuple:
    """Half of the any-angle neighbourhood beyond ``OFFSETS[connect]``: the steps ``(dx, dy)`` at most ``reach``
    cells long that are not a whole multiple of a shorter step (that would be the shorter move repeated, without
    the chance to wait halfway).

    Parameters
    ----------
    reach : float
        Longest step, in cells.
    connect : {4, 8, 16}
        The lattice's own neighbourhood, whose steps are left out (the lattice has them already).

    Returns
    -------
    tuple of (int, int)
        ``dx > 0``, or ``dx == 0`` and ``dy > 0`` (the other half is the reverse), shortest first.
    """
    r = int(np.floor(reach + 1e-9))
    own = set(OFFSETS[connect])
    out = [(dx, dy) for dx in range(0, r + 1) for dy in range(-r, r + 1)
           if (dx > 0 or dy > 0) and np.gcd(dx, dy) == 1 and np.hypot(dx, dy) <= reach * (1 + 1e-12)
           and (dx, dy) not in own and (-dx, -dy) not in own]
    return tuple(sorted(out, key=lambda o: (np.hypot(*o), o)))


def _valid_motions(world, verts, a, b, planner) -> np.ndarray:
    res = planner.resolution
    out = np.zeros(len(a), dtype=bool)
    for k in range(0, len(a), _CHUNK):
        out[k:k + _CHUNK] = world.motions_valid(verts, a[k:k + _CHUNK], b[k:k + _CHUNK], res.translation, res.rotation)
    return out


def build_lattice(
    world: StaticWorld, verts: np.ndarray, planner, *, rotation: bool, heading: float, key: str,
    cell: float, origin, connect: int, reach: float | None = None, corners: bool = False,
) -> Roadmap:
    """Build the lattice roadmap of one footprint.

    Parameters
    ----------
    world : StaticWorld
        Floor and dilated static obstacles.
    verts : numpy.ndarray
        ``(N, 2)`` body-frame footprint.
    planner : scenario.Planner
        ``resolution`` (edge checks) and ``max_edge`` (longer lattice edges
        are left out) are used.
    rotation : bool
        Four headings per cell with quarter turns between them; else every
        node has heading ``heading``.
    heading : float
        Fixed heading (deg) when ``rotation`` is false.
    key : str
        Cache key recorded in the roadmap.
    cell : float
        Cell size (m).
    origin : sequence of float
        Corner of cell (0, 0).
    connect : {4, 8, 16}
        Neighbourhood: sides; sides and diagonals; and also knight moves.
    reach : float, optional
        The any-angle neighbourhood: also every step of :func:`any_angle_offsets` (at most ``reach`` cells,
        and ``max_edge``, long), checked exactly as a translation. None: the ``connect`` steps only.

    Returns
    -------
    Roadmap
        Nodes ordered by heading, then row (bottom first), then column; edges
        ``i < j``, each a valid straight motion.
    """
    if connect not in OFFSETS:
        raise ValueError(f"connect must be 4, 8 or 16, got {connect!r}")
    radius = circumradius(verts)
    xs, ys = lattice_cells(world.width, world.height, cell, origin)
    headings = np.array(_HEADINGS if rotation else (float(heading),))
    nodes, ids = _lattice_nodes(world, verts, xs, ys, headings)
    pairs = _lattice_pairs(ids, OFFSETS[connect], cell, planner.max_edge, rotation)
    if len(pairs):
        pairs = pairs[_valid_motions(world, verts, nodes[pairs[:, 0]], nodes[pairs[:, 1]], planner)]
    if reach is not None:  # the straight moves: translations, checked exactly
        more = _lattice_pairs(ids, any_angle_offsets(reach, connect), cell, planner.max_edge, False)
        pairs = np.concatenate([pairs, more[_valid_translations(world, verts, nodes, more)]])
        if corners and not rotation:  # and the corners a translating robot's shortest path bends at
            nodes, pairs = _with_corners(world, verts, planner, nodes, pairs, heading, cell, reach)
    edges = np.unique(np.sort(pairs, axis=1), axis=0) if len(pairs) else np.zeros((0, 2), dtype=np.int64)
    return Roadmap(nodes, edges.astype(np.int64), key, rotation, radius)


def _lattice_nodes(world: StaticWorld, verts, xs, ys, headings):
    """The valid poses over the cells and headings, and the node of each ``ids[heading, row, column]`` (-1: none)."""
    nh, ny, nx = len(headings), len(ys), len(xs)
    gh, gy, gx = np.meshgrid(headings, ys, xs, indexing="ij")
    poses = np.column_stack([gx.ravel(), gy.ravel(), gh.ravel()])
    valid = np.zeros(len(poses), dtype=bool)
    for k in range(0, len(poses), _CHUNK * 4):
        valid[k:k + _CHUNK * 4] = world.poses_valid(verts, poses[k:k + _CHUNK * 4])
    ids = np.full(len(poses), -1, dtype=np.int64)
    ids[valid] = np.arange(int(valid.sum()))
    ids = ids.reshape(nh, ny, nx)
    return poses[valid], ids


def _valid_translations(world: StaticWorld, verts, nodes: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """Which of the translations between nodes ``pairs`` are valid (exactly: their swept hulls), in chunks."""
    out = np.zeros(len(pairs), dtype=bool)
    for k in range(0, len(pairs), _CHUNK):
        p = pairs[k:k + _CHUNK]
        out[k:k + _CHUNK] = world.translations_valid(verts, nodes[p[:, 0]], nodes[p[:, 1]], ends_valid=True)
    return out


def _with_corners(world: StaticWorld, verts, planner, nodes, pairs, heading: float, cell: float, reach: float):
    """The lattice's nodes and edges with corner poses (:func:`geometry.corner_poses`) after its cells, each
    joined by valid translations to the other corner poses up to ``reach`` cells (and ``max_edge``) away and to
    the cells up to ``CORNER_CELLS``."""
    pad = max(planner.dilation, 0.01)
    corners = corner_poses(world, verts, float(heading), CORNER_OFFSET * pad, CORNER_SPACING * pad)
    if not len(corners) or not len(nodes):
        return nodes, pairs
    n = len(nodes)
    everything = np.concatenate([nodes, corners])
    far = reach * cell if planner.max_edge is None else min(reach * cell, float(planner.max_edge))
    tree = cKDTree(everything[:, :2])
    near = tree.query_ball_point(corners[:, :2], r=far * (1 + 1e-12))
    a = np.concatenate([np.full(len(c), n + i, dtype=np.int64) for i, c in enumerate(near)])
    b = np.concatenate([np.asarray(c, dtype=np.int64) for c in near])
    keep = (b < a) & np.any(everything[a, :2] != everything[b, :2], axis=1)  # each pair once, no move in place
    keep &= (b >= n) | (np.hypot(*(everything[a, :2] - everything[b, :2]).T) <= CORNER_CELLS * cell * (1 + 1e-12))
    more = np.column_stack([b[keep], a[keep]])
    return everything, np.concatenate([pairs, more[_valid_translations(world, verts, everything, more)]])


def _lattice_pairs(ids: np.ndarray, offsets, cell: float, max_edge, rotation: bool) -> np.ndarray:
    """Candidate edges: node pairs one of the ``offsets`` steps apart, and with ``rotation`` quarter turns in
    place."""
    nh, ny, nx = ids.shape
    pairs = []
    for dx, dy in offsets:
        if max_edge is not None and np.hypot(dx, dy) * cell > max_edge * (1 + 1e-12):
            continue
        # a: cells (row i, col j), b: cells (i + dy, j + dx), over the overlap of the shifted grids
        if abs(dy) >= ny or dx >= nx:
            continue
        ya, yb = (slice(0, ny - dy), slice(dy, ny)) if dy >= 0 else (slice(-dy, ny), slice(0, ny + dy))
        xa, xb = slice(0, nx - dx), slice(dx, nx)
        a, b = ids[:, ya, xa].ravel(), ids[:, yb, xb].ravel()
        keep = (a >= 0) & (b >= 0)
        pairs.append(np.column_stack([a[keep], b[keep]]))
    if rotation:
        a, b = ids.reshape(nh, -1), np.roll(ids, -1, axis=0).reshape(nh, -1)
        keep = (a >= 0) & (b >= 0)
        pairs.append(np.column_stack([a[keep], b[keep]]))
    return np.concatenate(pairs) if pairs else np.zeros((0, 2), dtype=np.int64)


def attach_lattice(
    roadmap: Roadmap, world: StaticWorld, verts, planner, poses, *, cell: float, connect: int,
) -> QueryGraph:
    """Attach query poses (start, goal, stops) to a lattice roadmap the way grid planners do.

    A query pose that is a lattice node (same position and heading) *is* that
    node: it gets no extra edges, so the robot moves on the lattice graph
    only. Any other pose becomes a new node joined by valid straight motions
    to the nodes within one lattice step (the longest move of the
    neighbourhood) plus half a cell diagonal.

    Parameters
    ----------
    roadmap : Roadmap
        A roadmap from :func:`build_lattice`.
    world : StaticWorld
    verts : numpy.ndarray
        Body-frame footprint.
    planner : scenario.Planner
        ``resolution`` is used.
    poses : array_like
        ``(q, 3)`` query poses.
    cell : float
        The lattice's cell size.
    connect : {4, 8, 16}
        The lattice's neighbourhood.

    Returns
    -------
    QueryGraph
        Same layout as :func:`.prm.attach` returns.
    """
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    nodes = roadmap.nodes
    n = len(nodes)
    tree, plain = _kept(roadmap)
    qidx, extra = _query_nodes(poses, nodes, tree, cell)
    if not extra:  # every query pose is a lattice node: the lattice graph itself
        return QueryGraph(plain.nodes, plain.edges, qidx, plain.indptr, plain.indices, plain.edge_of, shared=True)
    all_nodes = np.concatenate([nodes, poses[extra]])
    parts = [roadmap.edges]
    if extra and n:
        parts.extend(_off_lattice_pairs(world, verts, planner, tree, all_nodes, poses[extra], n, cell, connect))
    return query_graph(all_nodes, np.concatenate(parts), qidx)


def _query_nodes(poses: np.ndarray, nodes: np.ndarray, tree, cell: float):
    """``(qidx, extra)``: the node of each query pose, the lattice's own where one has its position and heading;
    ``extra`` lists the poses that become new nodes ``n, n + 1, ...`` (identical ones share one)."""
    n = len(nodes)
    qidx = np.full(len(poses), -1, dtype=np.int64)
    if n:
        near = tree.query_ball_point(poses[:, :2], r=1e-9 * max(cell, 1.0))
        for k, cand in enumerate(near):
            same = [c for c in cand if abs((nodes[c, 2] - poses[k, 2] + 180.0) % 360.0 - 180.0) <= 1e-9]
            if same:
                qidx[k] = same[0]
    extra = []  # new nodes for poses off the lattice, identical ones shared
    for k in np.flatnonzero(qidx < 0):
        for m in extra:
            if np.allclose(poses[m], poses[k]):
                qidx[k] = qidx[m]
                break
        else:
            qidx[k] = n + len(extra)
            extra.append(k)
    return qidx, extra


def _off_lattice_pairs(world, verts, planner, tree, all_nodes, off, n: int, cell: float, connect: int) -> list:
    """Edges (as a list of at most one array) from the new nodes ``n, n + 1, ...`` at poses ``off`` to the lattice
    nodes within one lattice step plus half a cell diagonal, by valid straight motions."""
    reach = (max(np.hypot(dx, dy) for dx, dy in OFFSETS[connect]) + np.sqrt(0.5)) * cell
    cand = tree.query_ball_point(off[:, :2], r=reach)
    q = np.concatenate([np.full(len(c), n + i, dtype=np.int64) for i, c in enumerate(cand)])
    t = np.concatenate([np.asarray(c, dtype=np.int64) for c in cand])
    if not len(t):
        return []
    ok = _valid_motions(world, verts, all_nodes[q], all_nodes[t], planner)
    return [np.column_stack([t[ok], q[ok]])]


KEPT_LATTICES = 4
_KEPT = Kept(limit=KEPT_LATTICES)  # roadmap key -> (KD-tree, plain graph) with what cache.kept_for checks


def _kept(roadmap: Roadmap):
    """The node tree and plain query graph of a lattice, built once and shared by every robot attached to it.

    They are kept by the lattice's content (:func:`.cache.kept_for`), so a
    roadmap loaded again from the cache (another scenario on the same floor)
    finds them too, and with them everything that the robots of one floor keep
    per shared graph.
    """
    def build():
        tree = cKDTree(roadmap.nodes[:, :2]) if len(roadmap.nodes) else None
        plain = query_graph(roadmap.nodes.copy(), roadmap.edges.copy(), np.zeros(0, dtype=np.int64))
        for arr in (plain.nodes, plain.edges, plain.indptr, plain.indices, plain.edge_of):
            arr.flags.writeable = False  # shared between robots
        return tree, plain

    return kept_for(_KEPT, roadmap.key, roadmap, build)
