"""One robot's mission, and the whole fleet planned in priority order.

Takes a scenario, its roadmaps and the moving obstacles.
Gives a fleet plan: per robot a timed trajectory (or the reason it has none), and the order used.
Promises: each robot planned becomes a moving body for the robots after it, so the plans of the fleet are
safe against each other at every instant.
"""

from ..util.lazy import face

__getattr__, __dir__, __all__ = face(__name__, {
    "graph": ["mission", "roadmap_edge_ids"],
    "prioritized": ["initial_order", "path_intervals_of_plan", "plan_scenario"],
    "trajectory": ["RobotPlan"],
})
