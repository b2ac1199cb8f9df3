"""One robot's mission, and the whole fleet planned in priority order.

Takes a scenario (and a roadmap cache): it builds the roadmaps and the moving bodies itself.
Gives a fleet plan (``plan_scenario``): per robot a timed trajectory (or the reason it has none), and the order used;
and, for a plan made elsewhere, the safe intervals along its trajectories (``path_intervals_of_plan``).
Promises: each robot planned becomes a moving body for the robots after it, so the plans of the fleet are
safe against each other at every instant; each robot's path is SIPP's time-optimal one over its whole mission
graph (every leg, dwell and footprint) against the bodies planned before it, within the horizon.

Its modules, in the order a plan runs: ``prioritized`` (``plan_scenario`` and its steps), ``attempts`` (the
robots planned in one order after another, sharing what orders have in common), ``ordering`` (first order,
re-ordering after a failure, orders tried for a lower sum of arrival times), ``graph`` (a robot's legs as one
layered mission graph), ``robot`` (``plan_robot``: the mission's safety attached, SIPP run), ``trajectory``
(search result to trajectory rows and stops), and ``bodies`` (``robot_bodies``: where a planned robot becomes
a moving body for the next, and its imprints on a shared roadmap). ``planner.fleet`` plans robots jointly:
``groups`` (which robots, after the priority pass or instead of it), ``cbs`` (``plan_group``: conflict-based
search in continuous time over a group, ``plan_robot`` below) and ``constraints`` (what a robot may not do, when).
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "cbs": ["GroupResult", "plan_group"],
    "graph": ["mission", "roadmap_edge_ids"],
    "ordering": ["initial_order"],
    "prioritized": ["path_intervals_of_plan", "plan_scenario"],
    "trajectory": ["RobotPlan"],
})
