"""A robot's kinematics on a query graph: each edge's travel time both ways, and what the static world forbids.

A robot with today's model (holonomic, no acceleration) has no :class:`geometry.Kinematics`
here and keeps the undirected edge times of :func:`roadmap.edge_times`. Any other gets
the times of its moves (:func:`geometry.move_times`) forward and backward, which differ
for a differential robot that may not reverse. A differential move sweeps other
ground than the roadmap's edge (it turns on the spot at both ends), so each way is
checked in the static world (:func:`geometry.differential_valid`) and is inf when it
is not valid; the roadmap's own edges are checked once per roadmap, footprint and
kinematics, the attached and straight ones per graph.
"""

from __future__ import annotations

import numpy as np

from ..geometry import Kinematics, circumradius, differential_valid, move_times, shape_vertices
from ..util import Kept

__all__ = ["kinematics_of", "directed_times"]

INF = float("inf")
KEPT = 8
_VALID = Kept(limit=KEPT)  # (roadmap key, footprint, kinematics) -> validity of the roadmap's edges both ways
_TIMES = Kept(limit=KEPT)  # (roadmap key, kinematics) -> travel times of the roadmap's edges forward and backward
_OTHER = Kept(limit=KEPT)  # (id of a query graph's nodes, footprint, kinematics) -> (nodes, edge keys, validity)


def kinematics_of(robot) -> Kinematics | None:
    """The robot's :class:`geometry.Kinematics`, or None for today's model (holonomic, rates reached at once)."""
    if robot.kinematics == "holonomic" and robot.acceleration is None and robot.angular_acceleration is None:
        return None
    shapes = [robot.shape] + [leg.shape for leg in robot.legs or [] if leg.shape is not None]
    radius = max(circumradius(shape_vertices(s)) for s in shapes)
    return Kinematics(float(robot.speed), float(robot.turn_rate), robot.kinematics == "differential",
                      bool(robot.reverse), robot.acceleration, robot.angular_acceleration, float(radius))


def _valid_both_ways(world, verts, nodes, edges, kin: Kinematics, planner) -> np.ndarray:
    """``(m, 2)``: whether each edge's move is statically valid forward and backward."""
    res = planner.resolution
    a, b = nodes[edges[:, 0]], nodes[edges[:, 1]]
    return np.column_stack([differential_valid(world, verts, a, b, kin, res.translation, res.rotation),
                            differential_valid(world, verts, b, a, kin, res.translation, res.rotation)])


def directed_times(nodes: np.ndarray, edges: np.ndarray, kin: Kinematics, world, verts: np.ndarray, planner,
                   roadmap=None) -> tuple:
    """``(forward, backward)`` travel time of each edge of a query graph; inf where that way is not valid.

    Parameters
    ----------
    nodes, edges : ndarray
        The query graph's poses ``(n, 3)`` and undirected edges ``(m, 2)``.
    kin : geometry.Kinematics
    world : geometry.StaticWorld
    verts : ndarray
        The footprint driving these edges.
    planner : scenario.Planner
        Its resolution checks the turns.
    roadmap : roadmap.Roadmap, optional
        The roadmap the graph was made from: its edges' validity is kept for the next graph.

    Returns
    -------
    (ndarray, ndarray)
    """
    from .graph import roadmap_edge_ids  # graph imports this module

    on_roadmap = roadmap is not None and len(roadmap.edges) > 0 and len(edges) > 0
    if on_roadmap:
        ids, flip = roadmap_edge_ids(edges, roadmap.edges, len(nodes))
        found = ids >= 0
        forward, backward = _times(nodes, edges, kin, roadmap, ids, flip)
    else:
        a, b = nodes[edges[:, 0]], nodes[edges[:, 1]]
        forward, backward = move_times(a, b, kin), move_times(b, a, kin)
    if not kin.differential or not len(edges):
        return forward, backward

    ok = np.ones((len(edges), 2), dtype=bool)
    todo = np.arange(len(edges))
    if on_roadmap:
        key = (roadmap.key, np.ascontiguousarray(verts, dtype=float).tobytes(), kin)
        own = _VALID.get(key)
        if own is None:
            own = _valid_both_ways(world, verts, roadmap.nodes, roadmap.edges, kin, planner)
            _VALID.put(key, own)
        got = own[np.maximum(ids, 0)]
        ok[found] = np.where(flip[found, None], got[found][:, ::-1], got[found])
        todo = np.flatnonzero(~found)
    if len(todo):
        ok[todo] = _other_edges_valid(world, verts, nodes, edges[todo], kin, planner)
    return np.where(ok[:, 0], forward, INF), np.where(ok[:, 1], backward, INF)


def _times(nodes, edges, kin: Kinematics, roadmap, ids, flip) -> tuple:
    """``(forward, backward)`` travel times of a query graph's edges, those of the roadmap's edges (``ids``, -1 for
    the others; ``flip``: reversed there) kept per roadmap and kinematics for the next graph."""
    key = (roadmap.key, kin)
    own = _TIMES.get(key)
    if own is None:
        a, b = roadmap.nodes[roadmap.edges[:, 0]], roadmap.nodes[roadmap.edges[:, 1]]
        own = (move_times(a, b, kin), move_times(b, a, kin))
        _TIMES.put(key, own)
    found = ids >= 0
    at, back = ids[found], flip[found]
    forward, backward = np.empty(len(edges)), np.empty(len(edges))
    forward[found] = np.where(back, own[1][at], own[0][at])
    backward[found] = np.where(back, own[0][at], own[1][at])
    rest = np.flatnonzero(~found)
    if len(rest):
        a, b = nodes[edges[rest, 0]], nodes[edges[rest, 1]]
        forward[rest], backward[rest] = move_times(a, b, kin), move_times(b, a, kin)
    return forward, backward


def _other_edges_valid(world, verts, nodes, edges, kin: Kinematics, planner) -> np.ndarray:
    """:func:`_valid_both_ways` of edges not the roadmap's, kept for the same node array (a leg's graph as its
    corridor of straight moves grows: each round asks again for the moves of the one before)."""
    key = (id(nodes), np.ascontiguousarray(verts, dtype=float).tobytes(), kin)
    n = max(len(nodes), 1)
    keys = edges[:, 0].astype(np.int64) * n + edges[:, 1]
    hit = _OTHER.get(key)
    if hit is None or hit[0] is not nodes:
        hit = (nodes, np.zeros(0, dtype=np.int64), np.zeros((0, 2), dtype=bool))
    _, known, known_ok = hit
    at = np.minimum(np.searchsorted(known, keys), max(len(known) - 1, 0))
    found = (known[at] == keys) if len(known) else np.zeros(len(keys), dtype=bool)
    ok = np.zeros((len(edges), 2), dtype=bool)
    ok[found] = known_ok[at[found]]
    fresh = np.flatnonzero(~found)
    if len(fresh):
        ok[fresh] = _valid_both_ways(world, verts, nodes, edges[fresh], kin, planner)
        order = np.argsort(np.concatenate([known, keys[fresh]]), kind="stable")
        _OTHER.put(key, (nodes, np.concatenate([known, keys[fresh]])[order],
                         np.concatenate([known_ok, ok[fresh]])[order]))
    return ok
