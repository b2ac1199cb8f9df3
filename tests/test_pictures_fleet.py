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
    # one label per robot, each beside its robot (up and to the right by 0.75 of its reach)
    labels = label_collection(ax)
    assert len(labels.get_paths()) == 30
    want = np.array([r.poses([9.0])[0, :2] + 0.75 * r.reach for r in scene.robots])
    assert np.allclose(labels.get_offsets(), want)
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "1: bot00" in legend and "30: bot29" in legend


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
