"""The exact shortest path of a translating robot among static obstacles: a reference, not a planner.

The robot keeps one heading and only translates, so its configuration space is the plane of its origin
(Lozano-Pérez & Wesley 1979). Each static obstacle, grown by ``planner.dilation`` as the planner grows it,
is split into convex parts, and so is the footprint; a configuration-space obstacle is the Minkowski sum of
an obstacle part and a reflected footprint part, the convex hull of the pairwise vertex sums (exact for
convex polygons). The floor shrinks by the footprint's extent. The free space is the shrunk floor minus the
union of those sums, and the shortest path among polygons runs along the reduced visibility graph over the
free space's reflex corners, start and goal (de Berg et al., Computational Geometry, ch. 15), searched by
Dijkstra. See docs/design/check.md, 'The exact reference of a translating robot'.

It imports only ``util``, ``geometry`` and ``scenario``, like the validator: nothing of the planner.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from ..geometry import StaticWorld, convex_parts, place, shape_vertices
from ..scenario import static_polygons

__all__ = ["ExactPath", "configuration_obstacles", "exact_shortest_path", "free_space", "visibility_path"]


@dataclass(frozen=True)
class ExactPath:
    """The exact shortest path of one robot's origin.

    Attributes
    ----------
    length : float
        Its length (m); ``inf`` when start and goal are not connected in the free space.
    points : numpy.ndarray
        ``(K, 2)`` corners of the path from start to goal (empty without a path).
    heading : float
        The fixed heading (deg) the footprint keeps.
    free : shapely.Geometry
        The free space of the robot's origin (closed: its boundary is allowed).
    """

    length: float
    points: np.ndarray
    heading: float
    free: object


def _parts(polys) -> list[np.ndarray]:
    """The convex parts (``(V, 2)`` arrays, padded as ``convex_parts`` pads) of polygons, holes not allowed."""
    out = []
    for p in polys:
        for g in shapely.get_parts(p):
            if g.is_empty or g.area <= 0.0:
                continue
            verts = np.asarray(g.exterior.coords)[:-1]
            out.extend(convex_parts(verts))
    return out


def configuration_obstacles(obstacles, footprint: np.ndarray, dilation: float = 0.0) -> np.ndarray:
    """Configuration-space obstacles of a translating footprint: one convex polygon per pair of convex parts.

    Parameters
    ----------
    obstacles : sequence of shapely.Polygon
        Static obstacles in the floor frame, not dilated.
    footprint : numpy.ndarray
        ``(N, 2)`` vertices of the footprint at its fixed heading, about the robot's origin (any simple
        polygon; a non-convex one is split into convex parts too).
    dilation : float
        How much the obstacles are grown first, with the planner's own polygon of the rounded corners
        (``geometry.StaticWorld``); its vertices lie on the true circle, so the grown obstacle is inside the
        exact disc dilation by at most ``dilation * (1 - cos(pi / 32))``.

    Returns
    -------
    numpy.ndarray
        shapely Polygons ``O_i (+) (-F_j)``: the origins at which part ``F_j`` of the footprint overlaps part
        ``O_i`` of a grown obstacle are their interiors; on their boundaries the two touch.
    """
    obstacles = list(obstacles)
    if not obstacles:
        return np.empty(0, dtype=object)
    grown = StaticWorld(1.0, 1.0, obstacles, dilation).dilated
    obs = _parts(grown)
    foot = convex_parts(np.asarray(footprint, dtype=float))
    width = max(len(p) for p in obs)
    o = np.array([np.vstack([p, np.repeat(p[-1:], width - len(p), axis=0)]) for p in obs])  # (A, V, 2)
    f = -np.asarray(foot)  # (B, W, 2): the reflected footprint
    sums = o[:, None, :, None, :] + f[None, :, None, :, :]  # (A, B, V, W, 2)
    a, b, v, w, _ = sums.shape
    return shapely.convex_hull(shapely.multipoints(sums.reshape(a * b, v * w, 2)))


def free_space(width: float, height: float, obstacles, footprint: np.ndarray, dilation: float = 0.0):
    """The closed set of origins where the footprint lies inside the floor and overlaps no grown obstacle.

    Parameters
    ----------
    width, height : float
        The floor ``[0, width] x [0, height]``.
    obstacles, footprint, dilation
        As :func:`configuration_obstacles`.

    Returns
    -------
    shapely.Geometry
        The floor shrunk by the footprint's extent, minus the union of the configuration-space obstacles
        (a Polygon, a MultiPolygon or empty). Touching an obstacle or the floor's edge is inside it.
    """
    footprint = np.asarray(footprint, dtype=float)
    lo, hi = footprint.min(axis=0), footprint.max(axis=0)
    x0, y0, x1, y1 = -lo[0], -lo[1], width - hi[0], height - hi[1]
    if x1 < x0 or y1 < y0:
        return shapely.Polygon()
    floor = shapely.box(x0, y0, x1, y1)
    cobs = configuration_obstacles(obstacles, footprint, dilation)
    if len(cobs) == 0:
        return floor
    return shapely.difference(floor, shapely.union_all(cobs))


def _corners(free) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(corners, before, after)``: the reflex corners of the free space and their neighbours on its boundary.

    A shortest path among polygons bends only at corners where the free space turns away (an obstacle's
    convex corner), so only those are nodes; the floor's corners and collinear points never are.
    """
    out = [], [], []
    for poly in shapely.get_parts(free):
        for k, ring in enumerate([poly.exterior, *poly.interiors]):
            c = np.asarray(ring.coords)[:-1]
            if len(c) < 3:
                continue
            if shapely.is_ccw(ring) != (k == 0):  # outer ring counter-clockwise, holes clockwise:
                c = c[::-1]                       # the free space on the left of every ring
            prev, nxt = np.roll(c, 1, axis=0), np.roll(c, -1, axis=0)
            e1, e2 = c - prev, nxt - c
            turn = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
            keep = turn < 0.0
            for lst, arr in zip(out, (c, prev, nxt)):
                lst.append(arr[keep])
    if not out[0]:
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2))
    return tuple(np.concatenate(x) for x in out)


def _tangent(p: np.ndarray, q: np.ndarray, before: np.ndarray, after: np.ndarray) -> np.ndarray:
    """Whether the line ``p -> q`` leaves both boundary neighbours of corner ``p`` on one side (or on it)."""
    d = q - p
    s1 = d[:, 0] * (before[:, 1] - p[:, 1]) - d[:, 1] * (before[:, 0] - p[:, 0])
    s2 = d[:, 0] * (after[:, 1] - p[:, 1]) - d[:, 1] * (after[:, 0] - p[:, 0])
    return s1 * s2 >= 0.0


def visibility_path(free, start, goal) -> tuple[float, np.ndarray]:
    """The shortest path from ``start`` to ``goal`` inside a closed polygonal region.

    Parameters
    ----------
    free : shapely.Geometry
        The region (Polygon or MultiPolygon); a path may run along its boundary.
    start, goal : array_like
        ``(2,)`` points.

    Returns
    -------
    (float, numpy.ndarray)
        The length (``inf`` when either point is outside the region or they are not connected) and the
        ``(K, 2)`` corners of the path (empty without one).

    Notes
    -----
    Nodes are the region's reflex corners plus start and goal; an edge joins two nodes when the segment
    between them lies in the region (``shapely.covers``, the region prepared) and is tangent at each corner
    end (the reduced visibility graph: no shortest path uses any other). Segments are tested as one shapely
    array, those that cross no bounding box of a hole or of the outside first.
    """
    start, goal = np.asarray(start, dtype=float)[:2], np.asarray(goal, dtype=float)[:2]
    if free.is_empty or not (shapely.covers(free, shapely.points(start)) and shapely.covers(free, shapely.points(goal))):
        return np.inf, np.zeros((0, 2))
    corners, before, after = _corners(free)
    nodes = np.vstack([start, goal, corners])
    n = len(nodes)
    i, j = np.triu_indices(n, k=1)
    ok = np.ones(len(i), dtype=bool)
    c = np.arange(n) >= 2  # corner nodes (start and goal need no tangency)
    ci, cj = c[i], c[j]
    ok[ci] &= _tangent(nodes[i[ci]], nodes[j[ci]], before[i[ci] - 2], after[i[ci] - 2])
    ok[cj & ok] &= _tangent(nodes[j[cj & ok]], nodes[i[cj & ok]], before[j[cj & ok] - 2], after[j[cj & ok] - 2])
    i, j = i[ok], j[ok]
    segs = shapely.linestrings(np.stack([nodes[i], nodes[j]], axis=1))
    # boxes first: a segment whose box meets no box of what lies outside the region (holes, and the region's
    # hull minus itself) is inside it, the region's outer rings being within its hull's box
    outside = shapely.get_parts(shapely.difference(shapely.envelope(free), free))
    valid = np.ones(len(i), dtype=bool)
    if len(outside):
        tree = shapely.STRtree(outside)
        near = np.unique(tree.query(segs)[0])
        shapely.prepare(free)
        valid[near] = shapely.covers(free, segs[near])
    i, j = i[valid], j[valid]
    w = np.hypot(*(nodes[i] - nodes[j]).T)
    graph = coo_matrix((np.maximum(w, 1e-300), (i, j)), shape=(n, n)).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=0, return_predecessors=True)
    if not np.isfinite(dist[1]):
        return np.inf, np.zeros((0, 2))
    order = [1]
    while order[-1] != 0:
        order.append(pred[order[-1]])
    return float(dist[1]), nodes[order[::-1]]


def exact_shortest_path(scenario, robot) -> ExactPath:
    """The exact shortest collision-free path of a robot that translates at its start heading, alone on the floor.

    Moving obstacles and other robots are left out; the static obstacles are grown by ``planner.dilation``.

    Parameters
    ----------
    scenario : scenario.Scenario
    robot : scenario.Robot or str
        The robot (or its name); one with ``legs`` is refused. Its start heading is kept, whatever its
        ``rotation`` says (with rotation, a turning robot may do better: then this is no bound for it).

    Returns
    -------
    ExactPath

    Raises
    ------
    ValueError
        A robot with legs, or one whose goal heading differs from its start heading.

    Notes
    -----
    The planner counts touching as collision, and the path found here touches the configuration-space
    obstacles' boundaries (it wraps around their corners), so its length is an infimum: every collision-free
    path is at least as long, and there are collision-free paths as close to it as one likes (where the free
    space has no zero-width passage). A path that a planner finds on the same grown obstacles is never
    shorter.
    """
    if isinstance(robot, str):
        robot = next(r for r in scenario.robots if r.name == robot)
    if robot.legs:
        raise ValueError(f"robot {robot.name!r} has legs: the exact reference knows one start and one goal")
    start, goal = np.asarray(robot.start, dtype=float), np.asarray(robot.goal, dtype=float)
    heading = float(start[2]) if len(start) > 2 else 0.0
    goal_heading = float(goal[2]) if len(goal) > 2 else 0.0
    if (goal_heading - heading) % 360.0 > 1e-9 and (heading - goal_heading) % 360.0 > 1e-9:
        raise ValueError(f"robot {robot.name!r} turns from {heading} to {goal_heading} degrees: not a translation")
    footprint = place(shape_vertices(robot.shape), np.array([0.0, 0.0, heading]))[0]
    free = free_space(scenario.floor.width, scenario.floor.height, static_polygons(scenario), footprint,
                      float(scenario.planner.dilation))
    length, points = visibility_path(free, start[:2], goal[:2])
    return ExactPath(length=length, points=points, heading=heading, free=free)
