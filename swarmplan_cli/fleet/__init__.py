"""One robot's mission, and the whole fleet planned in priority order.

Takes a scenario, its roadmaps and the moving obstacles.
Gives a fleet plan (``plan_scenario``): per robot a timed trajectory (or the reason it has none), and the order used;
and, for a plan made elsewhere, the safe intervals along its trajectories (``path_intervals_of_plan``).
Promises: each robot planned becomes a moving body for the robots after it, so the plans of the fleet are
safe against each other at every instant; each robot's path is SIPP's time-optimal one over its whole mission
graph (every leg, dwell and footprint) against the bodies planned before it, within the horizon.
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "graph": ["mission", "roadmap_edge_ids"],
    "ordering": ["initial_order"],
    "prioritized": ["path_intervals_of_plan", "plan_scenario"],
    "trajectory": ["RobotPlan"],
})
