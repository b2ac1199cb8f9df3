"""Drawing one trial of a capacity study: the fleet copied from the file's robots, and their tasks.

A trial is ``(size, trial index)`` with a seed made from the study's seed and those two numbers
(:func:`trial_seed`), so the same study seed draws the same trials wherever and in whatever order they run.
The trial's scenario is the file's own mapping with its ``robots`` replaced by the copies (``capacity`` and
``expect`` dropped): an ordinary scenario, validated like any other.
"""

from __future__ import annotations

import copy

import numpy as np
import shapely

from ..geometry import place, shape_vertices

__all__ = ["DrawError", "draw_robots", "trial_data", "trial_seed"]

#: Candidate poses drawn per robot (in batches) before a region is called full for this trial.
REGION_TRIES = 2000
#: Candidates tried at once.
BATCH = 64
#: Room kept between two drawn footprints besides the planner's margin (m).
APART = 0.05


class DrawError(RuntimeError):
    """This trial's tasks could not be drawn (regions too full for the fleet): the trial fails with this reason."""


def trial_seed(seed: int, size: int, trial: int) -> int:
    """The seed of trial ``trial`` of fleet size ``size`` in a study seeded ``seed``."""
    return int(np.random.SeedSequence([seed, size, trial]).generate_state(1, dtype=np.uint32)[0])


def _types(sc, size: int, rng) -> list:
    """The file's robot copied by each of the ``size`` robots, drawn by weight."""
    robots = {r.name: r for r in sc.robots}
    fleet = sc.capacity.fleet
    weights = np.array([e.weight for e in fleet], dtype=float)
    picks = rng.choice(len(fleet), size=size, p=weights / weights.sum())
    return [robots[fleet[int(k)].robot] for k in picks]


def _heading(robot, theta: float) -> float:
    return float(theta) if robot.rotation else float(robot.start[2])


def _from_stations(stations, types: list, rng) -> list[tuple[tuple, tuple]]:
    """Distinct start stations, distinct goal stations, no robot's goal its own start."""
    n = len(types)
    starts = rng.choice(len(stations), size=n, replace=False)
    while True:  # a derangement of the starts exists for n >= 2; a draw is one with probability >= 1/e
        goals = rng.choice(len(stations), size=n, replace=False)
        if not np.any(goals == starts):
            break
    out = []
    for robot, s, g in zip(types, starts, goals):
        a, b = stations[int(s)].pose, stations[int(g)].pose
        out.append(((a[0], a[1], _heading(robot, a[2])), (b[0], b[1], _heading(robot, b[2]))))
    return out


class _Regions:
    """Free poses drawn inside the regions, each footprint apart from those drawn before it."""

    def __init__(self, sc, world, rng):
        self.areas = [shapely.Polygon(r.polygon) for r in sc.capacity.tasks.regions]
        share = np.array([a.area for a in self.areas], dtype=float)
        self.share = share / share.sum()
        self.world, self.rng = world, rng
        self.gap = sc.planner.margin + APART

    def poses(self, types: list, what: str) -> list[tuple]:
        placed, out = [], []
        for k, robot in enumerate(types):
            pose, body = self._one(robot, placed)
            if pose is None:
                raise DrawError(f"could not draw a free {what} for robot {k + 1} of {len(types)} ({robot.name}) apart"
                                f" from the others in the regions ({REGION_TRIES} tries)")
            placed.append(body)
            out.append(pose)
        return out

    def _one(self, robot, placed: list):
        verts = shape_vertices(robot.shape)
        others = shapely.union_all(placed).buffer(self.gap) if placed else None
        for _ in range(REGION_TRIES // BATCH):
            which = int(self.rng.choice(len(self.areas), p=self.share))
            area = self.areas[which]
            x0, y0, x1, y1 = area.bounds
            xy = self.rng.uniform((x0, y0), (x1, y1), size=(BATCH, 2))
            theta = self.rng.uniform(-180.0, 180.0, size=BATCH) if robot.rotation else np.full(BATCH, robot.start[2])
            poses = np.column_stack([xy, theta])
            poses = poses[shapely.contains_xy(area, xy[:, 0], xy[:, 1])]
            if len(poses):
                poses = poses[self.world.poses_valid(verts, poses)]
            for pose in poses:
                body = shapely.Polygon(place(verts, pose)[0])
                if others is None or not body.intersects(others):
                    return (float(pose[0]), float(pose[1]), float(pose[2])), body
        return None, None


def draw_robots(sc, size: int, seed: int, world=None) -> list[dict]:
    """The ``size`` robots of one trial, as scenario mappings.

    Parameters
    ----------
    sc : scenario.Scenario
        A scenario with a ``capacity`` block.
    size : int
        Fleet size.
    seed : int
        The trial's seed (:func:`trial_seed`).
    world : geometry.StaticWorld, optional
        The scenario's static world; needed for ``regions``.

    Returns
    -------
    list of dict
        Robot ``<robot>-<k>`` (k from 1) copies the file's robot ``<robot>``: its mapping with ``start`` and
        ``goal`` drawn (``legs`` dropped).

    Raises
    ------
    DrawError
        When the regions have no room for this many robots apart.
    """
    rng = np.random.default_rng(seed)
    types = _types(sc, size, rng)
    tasks = sc.capacity.tasks
    if tasks.stations is not None:
        pairs = _from_stations(tasks.stations, types, rng)
    else:
        regions = _Regions(sc, world, rng)
        pairs = list(zip(regions.poses(types, "start"), regions.poses(types, "goal")))
    counts: dict[str, int] = {}
    out = []
    for robot, (start, goal) in zip(types, pairs):
        counts[robot.name] = counts.get(robot.name, 0) + 1
        data = robot.model_dump(mode="json", exclude_defaults=True, exclude={"legs", "goal", "start", "name"})
        out.append({"name": _copy_name(robot.name, counts[robot.name]), **data,
                    "start": [float(v) for v in start], "goal": [float(v) for v in goal]})
    return out


def _copy_name(name: str, k: int) -> str:
    base = name[: 64 - len(str(k)) - 1]
    return f"{base}-{k}"


def trial_data(data: dict, robots: list[dict], size: int, trial: int) -> dict:
    """The trial's scenario mapping: the file's mapping ``data`` with these robots, without capacity and expect."""
    out = {k: copy.deepcopy(v) for k, v in data.items() if k not in ("capacity", "expect", "robots")}
    out["name"] = f"{str(data.get('name', 'study'))[:40]}-n{size}-t{trial}"
    out["robots"] = robots
    return out
