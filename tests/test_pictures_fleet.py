"""Pictures at fleet size (issue #25): robot labels, distinct colours, the safe-interval chart's top waits and pages."""

from __future__ import annotations

import copy
import json

import numpy as np
from matplotlib.collections import PathCollection
from PIL import Image
from typer.testing import CliRunner

from helpers import BASE, plan_entry, plan_of, write
from swarmplan_cli.check import validate_plan
from swarmplan_cli.cli import app
from swarmplan_cli.output import render_run, robot_colors, snapshot_figure
from swarmplan_cli.output.pictures import diagnostics as D, scene as SC
from swarmplan_cli.scenario import Scenario, load_scenario

OCTAGON = {"regular": {"sides": 8, "radius": 0.2}}


def fleet(n: int) -> tuple[Scenario, dict]:
    """``n`` robots in rows crossing a 20 m floor; robot k waits k / 10 s at its start."""
    robots = [{"name": f"bot{k:02d}", "shape": OCTAGON, "start": [1.0, 0.5 + 0.6 * k, 0],
               "goal": [19.0, 0.5 + 0.6 * k, 0]} for k in range(n)]
    sc = Scenario.model_validate({
        "version": 1, "name": "fleet", "floor": {"width": 20.0, "height": 0.6 * n + 0.5},
        "time": {"horizon": 60.0, "step": 0.1}, "robots": robots,
    })
    entries = []
    for k, r in enumerate(robots):
        w = k / 10
        entries.append(plan_entry(r["name"], [[0, *r["start"]], [w, *r["start"]], [w + 18, *r["goal"]]], wait_time=w))
    return sc, plan_of(*entries)


def label_collection(ax) -> PathCollection:
    # the labels: glyph outlines without edges (the centres' scatters have black edges)
    cols = [c for c in ax.collections if isinstance(c, PathCollection) and len(c.get_paths())
            and c.get_offsets().shape[0] and not c.get_edgecolor().size]
    assert len(cols) == 1
    return cols[0]


def test_large_fleet_has_distinct_colours_and_numbers_paired_in_the_legend():
    colours = [c for c, _ in robot_colors(50)]
    assert len(set(colours)) == 50
    # no greys: every colour has some saturation
    assert all(max(c) - min(c) > 0.05 for c in colours)
    sc, plan = fleet(30)
    scene = SC._Scene(sc, plan)
    assert [r.tag for r in scene.robots[:3]] == ["1", "2", "3"]
    assert scene.robots[4].label == "5: bot04"
    fig, ax = snapshot_figure(sc, plan, 9.0, dpi=40)
    # one label per robot, each beside its own body, inside the frame
    labels = label_collection(ax)
    assert len(labels.get_paths()) == 30
    assert_beside_their_bodies(ax, scene, 9.0, labels)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "1: bot00" in legend and "30: bot29" in legend


def label_boxes(ax, scene, labels) -> list:
    """Each label's box (shapely, metres), from its offset, its glyphs' extents and the axes' scale."""
    import shapely

    from swarmplan_cli.output.pictures import draw as D

    corners = ax.transData.transform([[0.0, 0.0], [1.0, 1.0]])
    per_pt = ax.figure.dpi / 72.0 / np.abs(corners[1] - corners[0])
    out = []
    for r, (ox, oy) in zip(scene.robots, labels.get_offsets()):
        x0, y0, x1, y1 = D._glyph_extents(r.tag, D._label_size(r))
        out.append(shapely.box(ox + x0 * per_pt[0], oy + y0 * per_pt[1], ox + x1 * per_pt[0], oy + y1 * per_pt[1]))
    return out, float(per_pt[0])


def assert_beside_their_bodies(ax, scene, t, labels, others=()):
    """Every label inside the axes' view, touching no body, its own body within 4 points of it."""
    import shapely

    boxes, per_pt = label_boxes(ax, scene, labels)
    view = shapely.box(*sorted(ax.get_xlim())[:1], *sorted(ax.get_ylim())[:1], max(ax.get_xlim()), max(ax.get_ylim()))
    bodies = [shapely.Polygon(r.footprints([t])[0]) for r in scene.robots]
    for k, (r, box) in enumerate(zip(scene.robots, boxes)):
        assert view.contains(box), (r.name, box.bounds, view.bounds)
        assert not box.intersects(bodies[k]) and box.distance(bodies[k]) < 4.0 * per_pt, (r.name, box.bounds)
        for other in [b for j, b in enumerate(bodies) if j != k] + [shapely.Polygon(o) for o in others]:
            assert not box.intersects(other), (r.name, box.bounds, other.bounds)


def test_labels_stay_inside_the_frame_beside_their_bodies_and_off_their_neighbours():
    # a new user's trial: a label at the floor's right edge was cut (by the next panel, or the figure's edge), one
    # at its top ran into the panel's title, and in a crowded frame a label sat on the neighbour up and right
    robots = [{"name": "right-edge", "shape": OCTAGON, "start": [9.8, 2.0, 0], "goal": [9.8, 2.0, 0]},
              {"name": "top-corner", "shape": OCTAGON, "start": [9.8, 4.8, 0], "goal": [9.8, 4.8, 0]},
              {"name": "top-left", "shape": OCTAGON, "start": [0.2, 4.8, 0], "goal": [0.2, 4.8, 0]},
              {"name": "crowded", "shape": OCTAGON, "start": [4.0, 2.0, 0], "goal": [4.0, 2.0, 0]},
              {"name": "bar", "shape": {"rectangle": {"width": 1.6, "height": 0.3}}, "start": [4.9, 2.5, 0],
               "goal": [4.9, 2.5, 0]}]
    # a cart up and left of right-edge, where its label would go next
    cart = {"name": "cart", "shape": {"rectangle": {"width": 0.6, "height": 0.4}},
            "motion": {"waypoints": [{"t": 0, "pose": [9.1, 2.5, 0]}, {"t": 10, "pose": [9.1, 2.5, 0]}]}}
    sc = Scenario.model_validate({"version": 1, "name": "labels", "floor": {"width": 10.0, "height": 5.0},
                                  "time": {"horizon": 10.0, "step": 0.1}, "robots": robots,
                                  "dynamic_obstacles": [cart]})
    plan = plan_of(*[plan_entry(r["name"], [[0, *r["start"]], [1, *r["goal"]]]) for r in robots])
    assert validate_plan(sc, plan).ok
    scene = SC._Scene(sc, plan)
    moving = [p[0] for p in scene.dynamic_at([1.0])]
    for dpi in (40, 100):
        fig, ax = snapshot_figure(sc, plan, 1.0, dpi=dpi)
        assert_beside_their_bodies(ax, scene, 1.0, label_collection(ax), moving)
    # and in a grid of panels (snapshots.png), whose panels are smaller
    from swarmplan_cli.output.pictures import snapshots as S

    fig = S._snapshots(scene, 60, None)
    for ax in [a for a in fig.axes if a.get_visible()]:
        assert_beside_their_bodies(ax, scene, 1.0, label_collection(ax), moving)


def test_a_label_keeps_its_corner_on_a_tie_from_frame_to_frame():
    from swarmplan_cli.output.pictures import draw as D

    robots = [{"name": f"r{k}", "shape": OCTAGON, "start": [5.0 + 5.0 * k, 10.0, 0], "goal": [5.0 + 5.0 * k, 10.0, 0]}
              for k in range(3)]  # far apart, far from the edges: every corner is free
    sc = Scenario.model_validate({"version": 1, "name": "tie", "floor": {"width": 20.0, "height": 20.0},
                                  "time": {"horizon": 10.0, "step": 0.1}, "robots": robots})
    plan = plan_of(*[plan_entry(r["name"], [[0, *r["start"]], [1, *r["goal"]]]) for r in robots])
    assert validate_plan(sc, plan).ok
    scene = SC._Scene(sc, plan)
    fig, ax = snapshot_figure(sc, plan, 1.0, dpi=40)
    xy = [r.poses([1.0])[0, :2] for r in scene.robots]
    feet = [r.footprints([1.0])[0] for r in scene.robots]
    _, first = D._label_layout(ax, scene.robots, xy, feet)
    assert list(first) == [0, 0, 0]  # up-right when it is free
    _, kept = D._label_layout(ax, scene.robots, xy, feet, previous=np.array([1, 0, 1]))
    assert list(kept) == [1, 0, 1]  # up-left, as in the frame before, is as free: no jump


def test_small_fleet_is_labelled_by_name():
    sc, plan = fleet(3)
    scene = SC._Scene(sc, plan)
    assert [r.tag for r in scene.robots] == ["bot00", "bot01", "bot02"]
    assert scene.robots[0].label == "bot00"
    fig, ax = snapshot_figure(sc, plan, 1.0, dpi=40)
    assert len(label_collection(ax).get_paths()) == 3


def intervals_of(sc, plan) -> dict:
    """Two path nodes per robot, the start's safe interval open until it leaves."""
    out = {}
    for r in plan["robots"]:
        (_, *start), (_, *_), (t1, *goal) = r["trajectory"]
        out[r["name"]] = [
            {"pose": start, "arrival": 0.0, "departure": r["wait_time"], "intervals": [(0.0, 30.0)]},
            {"pose": goal, "arrival": t1, "departure": None, "intervals": [(5.0, float("inf"))]},
        ]
    return out


def titles(fig) -> list[str]:
    return [ax.get_title(loc="left").split(":")[1].strip() for ax in fig.axes]


def test_intervals_show_the_longest_waits_then_pages_for_all(tmp_path):
    sc, plan = fleet(30)
    scene = SC._Scene(sc, plan)
    pi = intervals_of(sc, plan)
    (name, fig), = D._intervals(scene, pi, 30)
    # the 12 longest waits, longest first: bot29 waits 2.9 s, ... bot18 1.8 s
    assert name == "intervals.png" and titles(fig) == [f"bot{k:02d}" for k in range(29, 17, -1)]
    pages = D._intervals(scene, pi, 30, None)
    assert [n for n, _ in pages] == ["intervals-1.png", "intervals-2.png", "intervals-3.png"]
    shown = [t for _, f in pages for t in titles(f)]
    assert shown == [f"bot{k:02d}" for k in range(29, -1, -1)]
    assert [len(f.axes) for _, f in pages] == [12, 12, 6]
    files = render_run(sc, plan, tmp_path, path_intervals=pi, gif=False, dpi=30, intervals=None)
    assert [p.name for p in files] == ["snapshots.png", "intervals-1.png", "intervals-2.png", "intervals-3.png"]
    for p in files:
        with Image.open(p) as im:
            assert im.size[1] < 2000  # 9 in wide, at most about 16 in high


def test_cli_intervals_all_pages_and_default_replaces_them(tmp_path):
    data = copy.deepcopy(BASE)
    data.update(static_obstacles=[], name="fourteen")
    data["planner"] = {"roadmap": {"lattice": {"connect": 8}}, "dilation": 0.05, "seed": 1}
    data["robots"] = [{"name": f"r{k:02d}", "shape": OCTAGON, "start": [0.5, 0.5 + (k % 7) * 1.4, 0] if k < 7 else
                       [9.5, 0.5 + (k % 7) * 1.4, 0], "goal": [8.5, 0.5 + (k % 7) * 1.4, 0] if k < 7 else
                       [1.5, 0.5 + (k % 7) * 1.4, 0]} for k in range(14)]
    path = write(tmp_path, data)
    out = tmp_path / "o"
    runner = CliRunner()
    args = ["run", str(path), "--out", str(out), "--cache-dir", str(tmp_path / "c"), "--no-gif", "--dpi", "30"]
    res = runner.invoke(app, [*args, "--intervals", "all"], catch_exceptions=False)
    assert res.exit_code == 0, res.output
    plan = json.loads((out / "plan.json").read_text())
    assert validate_plan(load_scenario(path), plan).ok
    assert (out / "intervals-1.png").exists() and (out / "intervals-2.png").exists()
    assert not (out / "intervals.png").exists()
    res = runner.invoke(app, ["render", str(path), str(out / "plan.json"), "--no-gif", "--dpi", "30",
                              "--intervals", "3"], catch_exceptions=False)
    assert res.exit_code == 0 and "intervals.png" in res.output
    res = runner.invoke(app, args, catch_exceptions=False)
    assert res.exit_code == 0 and (out / "intervals.png").exists()
    assert not list(out.glob("intervals-*.png"))
    res = runner.invoke(app, [*args, "--intervals", "none"], catch_exceptions=False)
    assert res.exit_code == 2 and "--intervals none" in res.output
