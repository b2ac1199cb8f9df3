"""One robot's query: attach start and goal, project the moving bodies, run SIPP, make the trajectory."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .collision import StaticWorld, angle_delta
from .intervals import EdgeSafety, NodeIntervals, ObstacleSet, node_intervals
from .roadmap import Roadmap, attach, edge_times
from .search import SearchProblem, SearchResult, connected, sipp

__all__ = ["RobotPlan", "plan_robot", "trajectory_rows"]


@dataclass
class RobotPlan:
    """Result of planning one robot."""

    name: str
    solved: bool
    arrival: float | None
    trajectory: list  # rows [t, x, y, theta_deg]
    reason: str | None = None
    path_length: float = 0.0
    wait_time: float = 0.0
    stats: dict = field(default_factory=dict)
    path_nodes: list = field(default_factory=list)  # (pose, arrival, departure, safe intervals)


def trajectory_rows(poses: np.ndarray, steps: list, start_time: float = 0.0) -> list:
    """Rows ``[t, x, y, theta]`` for a visit list ``(pose index, arrival, departure)``.

    One row per vertex visited plus one at the end of each wait; the heading is
    unwrapped so consecutive rows turn the short way.
    """
    rows = []
    theta = None
    for k, (node, arrive, depart) in enumerate(steps):
        x, y, th = (float(v) for v in poses[node])
        theta = th if theta is None else theta + float(angle_delta(theta, th))
        t_in = start_time if k == 0 else arrive
        rows.append([float(t_in), x, y, theta])
        if depart is not None and depart > t_in + 1e-12:
            rows.append([float(depart), x, y, theta])
    return rows


def plan_robot(robot, verts, roadmap: Roadmap, world: StaticWorld, obstacles: ObstacleSet, scenario) -> RobotPlan:
    """Plan one robot against the static world and every body in ``obstacles``.

    Never raises for an unsolvable query: the result says why.
    """
    t_start = time.perf_counter()
    planner = scenario.planner
    start = np.asarray(robot.start, dtype=float)
    goal = np.asarray(robot.goal, dtype=float)
    qg = attach(roadmap, world, verts, planner, np.stack([start, goal]))
    s_node, g_node = int(qg.query_nodes[0]), int(qg.query_nodes[1])
    durations = edge_times(qg.nodes, qg.edges, robot.speed, robot.turn_rate)
    t_graph = time.perf_counter()
    ivs: NodeIntervals = node_intervals(obstacles, verts, qg.nodes, planner.margin)
    edges = EdgeSafety(obstacles, verts, qg.nodes, qg.edges, durations, planner.margin, scenario.time.step)
    t_iv = time.perf_counter()
    dist = np.hypot(qg.nodes[:, 0] - goal[0], qg.nodes[:, 1] - goal[1])
    turn = np.abs(angle_delta(qg.nodes[:, 2], goal[2]))
    heuristic = np.maximum(dist / robot.speed, turn / robot.turn_rate)
    horizon = scenario.time.horizon
    # Search with a time cap first and widen it while moves were cut by it: edge checks
    # then only look at moving bodies in the times that matter.
    cap = min(horizon, robot.release + 2.0 * float(heuristic[s_node]) + 10.0)
    while True:
        if not connected(qg.indptr, qg.indices, s_node, g_node):
            result = SearchResult(False, None, reason="start and goal are not connected on the roadmap "
                                  "(no path even without moving obstacles)")
            break
        problem = SearchProblem(
            qg.indptr, qg.indices, qg.edge_of, durations, qg.edges[:, 0], ivs.ptr, ivs.lo, ivs.hi,
            edges.unsafe_many, heuristic, s_node, g_node, release=robot.release, horizon=cap,
        )
        result = sipp(problem)
        if result.solved or not result.pruned or cap >= horizon:
            break
        cap = min(horizon, 2.0 * cap)
    t_end = time.perf_counter()
    stats = {
        "attach_s": t_graph - t_start,
        "intervals_s": t_iv - t_graph,
        "search_s": t_end - t_iv,  # includes lazily computed edge checks
        "expansions": result.expansions,
        "edges_checked": edges.computed,
        "start_degree": int(qg.indptr[s_node + 1] - qg.indptr[s_node]),
        "goal_degree": int(qg.indptr[g_node + 1] - qg.indptr[g_node]),
    }
    if not result.solved:
        reason = result.reason
        if stats["start_degree"] == 0:
            reason = "the start cannot be connected to the roadmap"
        elif stats["goal_degree"] == 0:
            reason = "the goal cannot be connected to the roadmap"
        row = [0.0, *(float(v) for v in start)]
        return RobotPlan(robot.name, False, None, [row], reason, stats=stats)
    rows = trajectory_rows(qg.nodes, result.steps)
    arr = np.asarray(rows)
    length = float(np.sum(np.hypot(np.diff(arr[:, 1]), np.diff(arr[:, 2])))) if len(arr) > 1 else 0.0
    moving = float(sum(durations_between(qg, result.steps, durations)))
    path_nodes = [
        (qg.nodes[n].tolist(), a, d, ivs.of(n)) for n, a, d in result.steps
    ]
    return RobotPlan(
        robot.name, True, float(result.arrival), rows, None, length, float(result.arrival) - moving, stats, path_nodes
    )


def durations_between(qg, steps, durations):
    """Travel time of each edge of a visit list."""
    out = []
    for (u, _, _), (v, _, _) in zip(steps[:-1], steps[1:]):
        a, b = qg.indptr[u], qg.indptr[u + 1]
        k = a + int(np.flatnonzero(qg.indices[a:b] == v)[0])
        out.append(float(durations[qg.edge_of[k]]))
    return out
