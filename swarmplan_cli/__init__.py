"""swarmplan: time-optimal, collision-free trajectories for shape-aware robot fleets."""

__version__ = "0.1.0"
