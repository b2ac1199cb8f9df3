"""Prioritized planning of a fleet: each planned robot becomes a moving body for the next.

Robots are planned in ascending ``priority``, ties in file order. A robot that
cannot be planned stays at its start for the whole horizon. When one fails,
robots of equal priority may be re-ordered: the failed robot moves to the
front of its priority group (as AA-SIPP-m's rescheduling does), within
``planner.reorder_attempts`` further attempts; the attempt that plans most
robots is kept.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .geometry import shape_vertices
from .intervals import Body, ObstacleSet
from .motion import Motion, PathMotion, from_spec, stationary
from .planner import RobotPlan, plan_robot
from .roadmap import RoadmapCache
from .world import get_roadmap, roadmap_specs, static_world

__all__ = ["FleetPlan", "plan_scenario", "robot_body", "initial_order"]


@dataclass
class FleetPlan:
    """Everything `swarmplan run` reports: robots in planned order, roadmaps, timing, attempts."""

    robots: list[RobotPlan]
    roadmaps: list[dict]
    timing: dict
    attempts: int = 1
    order: list[str] = field(default_factory=list)
    roadmap_data: list[dict] = field(default_factory=list)  # arrays, for pictures

    def path_intervals(self) -> dict:
        """Safe intervals of the nodes along each solved robot's path (for the interval chart)."""
        return {
            r.name: [{"pose": pose, "arrival": a, "departure": d, "intervals": iv} for pose, a, d, iv in r.path_nodes]
            for r in self.robots if r.solved
        }

    @property
    def solved(self) -> bool:
        return all(r.solved for r in self.robots)


def robot_body(robot, plan: RobotPlan | None) -> Body:
    """The moving body a robot is for robots planned after it (at its start when unplanned)."""
    verts = shape_vertices(robot.shape)
    if plan is None or not plan.solved:
        return Body(robot.name, verts, stationary(robot.start))
    rows = np.asarray(plan.trajectory, dtype=float)
    return Body(robot.name, verts, Motion(PathMotion(rows[:, 0], rows[:, 1:4])))


def initial_order(scenario) -> list[int]:
    """Robot indices by ascending priority, ties in file order."""
    return sorted(range(len(scenario.robots)), key=lambda i: (scenario.robots[i].priority, i))


def _next_order(order, failed_pos, robots):
    """Move the failed robot to the front of its priority group; None when it is already there."""
    r = order[failed_pos]
    prio = robots[r].priority
    first = next(k for k, i in enumerate(order) if robots[i].priority == prio)
    if first == failed_pos:
        return None
    return order[:first] + [r] + order[first:failed_pos] + order[failed_pos + 1:]


def plan_scenario(scenario, cache: RoadmapCache | None, progress: Callable[[str], None] | None = None) -> FleetPlan:
    """Plan every robot of a scenario.

    Parameters
    ----------
    scenario : scenario.Scenario
    cache : RoadmapCache or None
        Where roadmaps are looked up and saved; None builds them in memory.
    progress : callable, optional
        Called with a short message before each slow step.
    """
    say = progress or (lambda _m: None)
    t0 = time.perf_counter()
    world = static_world(scenario)
    roadmaps, by_key, roadmap_s, roadmap_data = [], {}, 0.0, []
    for spec in roadmap_specs(scenario):
        say(f"roadmap for {', '.join(spec.robots)}")
        rm, cached, secs = get_roadmap(spec, world, scenario.planner, cache)
        roadmap_s += secs
        by_key[spec.key] = rm
        roadmap_data.append({"robots": list(spec.robots), "nodes": rm.nodes, "edges": rm.edges, "rotation": rm.rotation})
        for name in spec.robots:
            roadmaps.append({
                "robot": name, "nodes": int(len(rm.nodes)), "edges": int(len(rm.edges)), "key": spec.key,
                "file": str(cache.path(spec.key)) if cache is not None else None, "cached": cached,
            })
    key_of = {}
    for spec in roadmap_specs(scenario):
        for name in spec.robots:
            key_of.setdefault(name, spec.key)

    base = ObstacleSet(scenario.time.horizon, scenario.time.step)
    for ob in scenario.dynamic_obstacles:
        base.add(Body(ob.name, shape_vertices(ob.shape), from_spec(ob.motion, ob.scale)))

    robots = scenario.robots
    order = initial_order(scenario)
    tried, best, attempts = set(), None, 0
    memo: dict[tuple, RobotPlan] = {}
    while order is not None and tuple(order) not in tried:
        tried.add(tuple(order))
        attempts += 1
        plans, failed_pos = [], None
        obstacles = base.copy()
        for pos, i in enumerate(order):
            prefix = tuple(order[: pos + 1])
            plan = memo.get(prefix)
            if plan is None:
                robot = robots[i]
                say(f"planning {robot.name} ({pos + 1}/{len(order)}, attempt {attempts})")
                rm = by_key[key_of[robot.name]]
                plan = plan_robot(robot, shape_vertices(robot.shape), rm, world, obstacles, scenario)
                memo[prefix] = plan
            plans.append(plan)
            if not plan.solved and failed_pos is None:
                failed_pos = pos
            obstacles.add(robot_body(robots[i], plan))
        score = sum(p.solved for p in plans)
        if best is None or score > best[0]:
            best = (score, plans, list(order), attempts)
        if failed_pos is None or attempts > scenario.planner.reorder_attempts:
            break
        order = _next_order(order, failed_pos, robots)

    _, plans, order, _ = best
    stats = [p.stats for p in plans]
    timing = {
        "roadmap_s": roadmap_s,
        "intervals_s": sum(s.get("intervals_s", 0.0) + s.get("attach_s", 0.0) for s in stats),
        "search_s": sum(s.get("search_s", 0.0) for s in stats),
        "total_s": time.perf_counter() - t0,
    }
    names = [robots[i].name for i in order]
    rank = {n: k for k, n in enumerate(names)}
    roadmaps.sort(key=lambda r: rank[r["robot"]])
    return FleetPlan(plans, roadmaps, timing, attempts, names, roadmap_data)


def path_intervals_of_plan(scenario, plan: dict) -> dict:
    """Safe intervals at the trajectory poses of each solved robot of an existing plan.

    Each robot is judged against the moving obstacles and every other robot of
    the plan (any order: a plan made elsewhere has no priorities we know of).
    """
    from .intervals import node_intervals

    robots = {r.name: r for r in scenario.robots}
    rows_of = {e["name"]: np.asarray(e["trajectory"], dtype=float) for e in plan["robots"]}
    bodies = {}
    for name, rows in rows_of.items():
        verts = shape_vertices(robots[name].shape)
        bodies[name] = Body(name, verts, Motion(PathMotion(rows[:, 0], rows[:, 1:4])))
    out = {}
    for entry in plan["robots"]:
        if not entry.get("solved"):
            continue
        name = entry["name"]
        obstacles = ObstacleSet(scenario.time.horizon, scenario.time.step)
        for ob in scenario.dynamic_obstacles:
            obstacles.add(Body(ob.name, shape_vertices(ob.shape), from_spec(ob.motion, ob.scale)))
        for other, body in bodies.items():
            if other != name:
                obstacles.add(body)
        rows = rows_of[name]
        ivs = node_intervals(obstacles, bodies[name].verts, rows[:, 1:4], scenario.planner.margin)
        visits = []
        for k, row in enumerate(rows):
            if visits and np.allclose(visits[-1]["pose"], row[1:4]):
                visits[-1]["departure"] = float(row[0])
                continue
            visits.append({"pose": row[1:4].tolist(), "arrival": float(row[0]), "departure": None,
                           "intervals": ivs.of(k)})
        for a, b in zip(visits[:-1], visits[1:]):
            if a["departure"] is None:
                a["departure"] = a["arrival"]
        out[name] = visits
    return out
