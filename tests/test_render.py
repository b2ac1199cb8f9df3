"""Tests of the pictures (``swarmplan_cli.output.pictures``): files, frame counts, and robot pixels where the robot is."""

from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

from helpers import plan_entry, plan_of
from swarmplan_cli.output.pictures import animation as A, scene as SC, style as S
from swarmplan_cli.output import animation_frame_count, render_run, robot_colors, snapshot_figure, snapshot_times
from swarmplan_cli.scenario import Scenario

SQUARE = {"rectangle": {"width": 1.0, "height": 1.0}}
OCTAGON = {"regular": {"sides": 8, "radius": 0.3}}


def scenario(robots=None, **over) -> Scenario:
    """A 10 m x 6 m floor, one press, one cart crossing it, and by default one 1 m square robot."""
    data = {
        "version": 1,
        "name": "render-test",
        "floor": {"width": 10.0, "height": 6.0},
        "time": {"horizon": 20.0, "step": 0.05},
        "static_obstacles": [
            {"name": "press", "shape": {"rectangle": {"width": 2.0, "height": 1.0}}, "pose": [5.0, 5.0, 0]}
        ],
        "dynamic_obstacles": [
            {
                "name": "cart",
                "shape": {"rectangle": {"width": 0.6, "height": 0.3}},
                "motion": {"waypoints": [{"t": 0, "pose": [1.0, 4.0, 0]}, {"t": 10, "pose": [9.0, 4.0, 0]}]},
            }
        ],
        "robots": robots
        or [{"name": "amr1", "shape": SQUARE, "start": [2.0, 2.0, 0], "goal": [8.0, 2.0, 0], "speed": 1.0}],
    }
    data.update(over)
    return Scenario.model_validate(data)


#: amr1 drives from (2, 2) to (8, 2) in 6 s: at t = 3 it is at (5, 2).
ONE = plan_of(plan_entry("amr1", [[0, 2, 2, 0], [6, 8, 2, 0]]))


def fill_rgb(color) -> np.ndarray:
    """The colour of a robot's fill over the white background, 0-255."""
    c = np.asarray(color, dtype=float)
    return 255.0 * (S.ROBOT_ALPHA * c + (1.0 - S.ROBOT_ALPHA))


def pixels(fig) -> np.ndarray:
    """The figure as an (H, W, 3) array, row 0 at the top."""
    return np.asarray(fig.canvas.buffer_rgba())[:, :, :3].astype(float)


def to_pixel(ax, x, y, height) -> tuple[float, float]:
    """Column and row (from the top) of the point (x, y) in metres."""
    px, py = ax.transData.transform((x, y))
    return px, height - py


def matches(img, rgb, tol=14.0) -> np.ndarray:
    return np.all(np.abs(img - rgb) <= tol, axis=-1)


# --------------------------------------------------------------------------- files


def test_render_run_writes_every_picture(tmp_path):
    sc = scenario()
    roadmaps = [{
        "robots": ["amr1"],
        "nodes": np.array([[2, 2, 0], [5, 2, 0], [8, 2, 0], [5, 1, 0]], dtype=float),
        "edges": np.array([[0, 1], [1, 2], [1, 3]]),
        "rotation": False,
    }]
    intervals = {"amr1": [
        {"pose": [2, 2, 0], "arrival": 0.0, "departure": 0.0, "intervals": [(0.0, math.inf)]},
        {"pose": [5, 2, 0], "arrival": 3.0, "departure": 3.0, "intervals": [(0.0, 1.0), (2.5, math.inf)]},
        {"pose": [8, 2, 0], "arrival": 6.0, "departure": None, "intervals": [(0.0, math.inf)]},
    ]}
    files = render_run(sc, ONE, tmp_path, roadmaps=roadmaps, path_intervals=intervals, frames=5, dpi=40)
    names = [p.name for p in files]
    assert names == ["snapshots.png", "animation.gif", "roadmap.png", "intervals.png"]
    for p in files:
        assert p.exists() and p.parent == tmp_path
        with Image.open(p) as im:
            im.verify()
    for name in ("snapshots.png", "roadmap.png", "intervals.png"):
        with Image.open(tmp_path / name) as im:
            assert im.format == "PNG" and im.width > 80 and im.height > 80
    with Image.open(tmp_path / "animation.gif") as im:
        assert im.format == "GIF" and im.n_frames == 5
    # written atomically: no temporary files left beside them
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(names)


def test_optional_pictures_only_when_asked(tmp_path):
    sc = scenario()
    files = render_run(sc, ONE, tmp_path / "a", gif=False, dpi=30)
    assert [p.name for p in files] == ["snapshots.png"]
    files = render_run(sc, ONE, tmp_path / "b", pictures=False, frames=3, dpi=30)
    assert [p.name for p in files] == ["animation.gif"]
    assert sorted(p.name for p in (tmp_path / "b").iterdir()) == ["animation.gif"]


def test_existing_files_are_replaced(tmp_path):
    (tmp_path / "snapshots.png").write_bytes(b"old")
    render_run(scenario(), ONE, tmp_path, gif=False, dpi=30)
    with Image.open(tmp_path / "snapshots.png") as im:
        im.verify()


def test_gif_frames_and_size(tmp_path):
    sc = scenario()
    render_run(sc, ONE, tmp_path / "lo", pictures=False, frames=4, dpi=30)
    render_run(sc, ONE, tmp_path / "hi", pictures=False, frames=7, dpi=60)
    with Image.open(tmp_path / "lo" / "animation.gif") as lo, Image.open(tmp_path / "hi" / "animation.gif") as hi:
        assert lo.n_frames == 4 and hi.n_frames == 7
        # the size follows the dpi; the drawing is wider than tall for a 10 m x 6 m floor
        assert abs(hi.width - 2 * lo.width) <= 3 and abs(hi.height - 2 * lo.height) <= 3
        assert lo.width > lo.height
        sizes = set()
        for k in range(hi.n_frames):
            hi.seek(k)
            sizes.add(hi.size)
        assert sizes == {hi.size}
        # the last frame is held before the loop
        hi.seek(0)
        first = hi.info["duration"]
        hi.seek(hi.n_frames - 1)
        assert hi.info["duration"] >= first + 900


def test_default_frame_count(tmp_path):
    assert animation_frame_count(6.0) == 61
    assert animation_frame_count(0.25) == 4
    assert animation_frame_count(1000.0) == A.MAX_FRAMES
    assert animation_frame_count(1000.0, frames=12) == 12
    sc = scenario()
    short = plan_of(plan_entry("amr1", [[0, 2, 2, 0], [1.5, 3.5, 2, 0]]))
    render_run(sc, short, tmp_path, pictures=False, dpi=25)
    with Image.open(tmp_path / "animation.gif") as im:
        assert im.n_frames == 16


# --------------------------------------------------------------------------- pixels


def robot_box(ax, img, x, y, half):
    """Slices of the pixel box around (x, y) metres of half-width ``half`` metres."""
    h = img.shape[0]
    c0, r0 = to_pixel(ax, x - half, y + half, h)
    c1, r1 = to_pixel(ax, x + half, y - half, h)
    return slice(int(round(r0)), int(round(r1)) + 1), slice(int(round(c0)), int(round(c1)) + 1)


def axes_mask(fig, ax, img):
    """Pixels inside the axes."""
    bb = ax.get_window_extent()
    h = img.shape[0]
    mask = np.zeros(img.shape[:2], dtype=bool)
    mask[int(h - bb.y1) + 1:int(h - bb.y0), int(bb.x0) + 1:int(bb.x1)] = True
    return mask


@pytest.mark.parametrize("t, where", [(3.0, (5.0, 2.0)), (0.0, (2.0, 2.0)), (9.0, (8.0, 2.0)), (1.5, (3.5, 2.0))])
def test_robot_pixels_where_the_robot_is(t, where):
    sc = scenario()
    fig, ax = snapshot_figure(sc, ONE, t, dpi=50)
    img = pixels(fig)
    color = robot_colors(1)[0][0]
    hit = matches(img, fill_rgb(color)) & axes_mask(fig, ax, img)
    rows, cols = robot_box(ax, img, *where, 0.5)
    inside = np.zeros_like(hit)
    inside[rows, cols] = True
    box_area = inside.sum()
    assert box_area > 200  # the 1 m square is big enough to test at this dpi
    # most of the square shows the robot's fill, and that fill appears nowhere else
    assert hit[inside].sum() >= 0.6 * box_area
    outside = hit & ~_grow(inside, 3)
    assert outside.sum() <= 0.05 * hit[inside].sum()
    # the middle of the coloured pixels is at the robot's pixel location (medians: the goal's dashed
    # outline has a few pixels of the same colour where its antialiased edge blends with the white)
    r, c = np.nonzero(hit)
    cx, cy = to_pixel(ax, *where, img.shape[0])
    assert abs(np.median(c) - cx) < 2.5 and abs(np.median(r) - cy) < 2.5


def _grow(mask, k):
    out = mask.copy()
    r, c = np.nonzero(mask)
    out[max(r.min() - k, 0):r.max() + k + 1, max(c.min() - k, 0):c.max() + k + 1] = True
    return out


def test_unsolved_robot_is_drawn_at_its_start():
    sc = scenario()
    plan = plan_of(plan_entry("amr1", [[0, 2, 2, 0]], solved=False))
    fig, ax = snapshot_figure(sc, plan, 4.0, dpi=50)
    img = pixels(fig)
    hit = matches(img, fill_rgb(robot_colors(1)[0][0])) & axes_mask(fig, ax, img)
    r, c = np.nonzero(hit)
    cx, cy = to_pixel(ax, 2.0, 2.0, img.shape[0])
    assert len(r) > 200 and abs(np.median(c) - cx) < 2.5 and abs(np.median(r) - cy) < 2.5


def test_gif_frame_shows_the_robot_moving(tmp_path):
    """First and last GIF frames: the robot's fill moves from the start to the goal side."""
    sc = scenario()
    render_run(sc, ONE, tmp_path, pictures=False, frames=3, dpi=40)
    rgb = fill_rgb(robot_colors(1)[0][0])
    centres = []
    with Image.open(tmp_path / "animation.gif") as im:
        for k in (0, im.n_frames - 1):
            im.seek(k)
            img = np.asarray(im.convert("RGB"), dtype=float)
            # the GIF palette shifts colours a little
            _, c = np.nonzero(matches(img, rgb, tol=22.0))
            assert len(c) > 50
            centres.append(c.mean())
    # 6 m to the right: well over a hundred pixels at this size
    assert centres[1] - centres[0] > 0.4 * img.shape[1] * 6.0 / 10.0 / 2


# --------------------------------------------------------------------------- several robots, footprints, collisions


def three_robots():
    robots = [
        {"name": "amr1", "shape": OCTAGON, "start": [1.0, 1.0, 0], "goal": [9.0, 1.0, 0]},
        {"name": "amr2", "shape": {"rectangle": {"width": 0.6, "height": 0.4}}, "start": [1.0, 3.0, 0],
         "goal": [9.0, 3.0, 90], "rotation": True},
        {"name": "carrier", "shape": OCTAGON, "start": [1.0, 5.0, 0],
         "legs": [{"goal": [3.0, 5.0, 0], "dwell": 1.0, "shape": {"rectangle": {"width": 1.2, "height": 0.6}}},
                  {"goal": [3.0, 2.0, 0]}]},
    ]
    sc = scenario(robots)
    plan = plan_of(
        plan_entry("amr1", [[0, 1, 1, 0], [2, 1, 1, 0], [10, 9, 1, 0]]),
        plan_entry("amr2", [[0, 1, 3, 0]], solved=False),
        plan_entry("carrier", [[0, 1, 5, 0], [2, 3, 5, 0], [3, 3, 5, 0], [6, 3, 2, 0]],
              stops=[{"goal": [3.0, 5.0, 0.0], "arrival_time": 2.0, "depart_time": 3.0}],
              footprints=[{"from": 0.0, "shape": OCTAGON},
                          {"from": 3.0, "shape": {"rectangle": {"width": 1.2, "height": 0.6}}}]),
    )
    return sc, plan


def test_several_robots(tmp_path):
    sc, plan = three_robots()
    files = render_run(sc, plan, tmp_path, frames=4, dpi=30)
    assert [p.name for p in files] == ["snapshots.png", "animation.gif"]
    scene = SC._Scene(sc, plan)
    amr1, amr2, carrier = scene.robots
    # poses are held before the first and after the last row; the unsolved robot stays at its start
    assert np.allclose(amr1.poses([-1.0, 1.0, 6.0, 50.0])[:, :2], [[1, 1], [1, 1], [5, 1], [9, 1]])
    assert not amr2.solved and np.allclose(amr2.poses([0.0, 7.0])[:, :2], [[1, 3], [1, 3]])
    # the carrier takes its new footprint from the plan's schedule
    early, late = carrier.footprints([2.5, 3.5])
    assert len(early) == 8 and len(late) == 4
    assert np.allclose(np.ptp(late, axis=0), [1.2, 0.6])
    assert np.allclose(carrier.goal_verts.shape, (4, 2))
    # the longest waits are picked for snapshot panels; standing through its loading dwell, the carrier dwells
    times = snapshot_times(sc, plan)
    assert 4 <= len(times) <= 6
    notes = {note for _, note in times}
    assert "amr1 waits" in notes and "carrier dwells" in notes
    # the same still stretch without stops in the plan (another tool's plan) is a wait
    del plan["robots"][2]["stops"]
    assert "carrier waits" in {note for _, note in snapshot_times(sc, plan)}
    assert times[0][0] == 0.0 and times[-1][0] == pytest.approx(10.0)


def test_collision_instant_marked_in_red(tmp_path):
    sc, plan = three_robots()
    # amr1 drives straight into the press at (5, 5)
    plan["robots"][0] = plan_entry("amr1", [[0, 1, 1, 0], [4, 5, 5, 0], [5, 9, 1, 0]])
    at = 4.0
    times = snapshot_times(sc, plan, at=at)
    assert (at, "marked") in times
    fig, ax = snapshot_figure(sc, plan, at, dpi=40, at=True)
    assert ax.title.get_color() == S.ALERT
    red = [p for p in ax.patches if np.allclose(p.get_edgecolor()[:3], matplotlib_rgb(S.ALERT))]
    assert len(red) == 2  # the robot and the press
    # and at a safe time nothing is red
    fig, ax = snapshot_figure(sc, plan, 1.0, dpi=40)
    assert not [p for p in ax.patches if np.allclose(p.get_edgecolor()[:3], matplotlib_rgb(S.ALERT))]
    files = render_run(sc, plan, tmp_path, at=at, frames=3, dpi=30)
    assert [p.name for p in files] == ["snapshots.png", "animation.gif"]


def matplotlib_rgb(color):
    from matplotlib.colors import to_rgb

    return to_rgb(color)


def test_colours_stay_distinct_for_many_robots():
    styles = robot_colors(45)
    assert len(set(styles)) == 45
    assert len({c for c, _ in styles[:20]}) == 20
    assert styles[0][1] != styles[20][1] != styles[40][1]
    assert len({c for c, _ in robot_colors(10)}) == 10


def test_many_robots_render(tmp_path):
    robots = [
        {"name": f"r{i:02d}", "shape": {"regular": {"sides": 6, "radius": 0.15}}, "start": [0.5, 0.4 + 0.22 * i, 0],
         "goal": [9.5, 0.4 + 0.22 * i, 0]}
        for i in range(24)
    ]
    sc = scenario(robots, static_obstacles=[], dynamic_obstacles=[])
    plan = plan_of(*[plan_entry(r["name"], [[0, *r["start"]], [9, *r["goal"]]]) for r in robots])
    files = render_run(sc, plan, tmp_path, frames=3, dpi=30)
    for p in files:
        with Image.open(p) as im:
            im.verify()


def test_rendering_does_not_change_the_plan(tmp_path):
    import copy

    sc, plan = three_robots()
    before = copy.deepcopy(plan)
    render_run(sc, plan, tmp_path, frames=3, dpi=30)
    assert plan == before


def _roadmap_titles(tmp_path, scenario_file, rendered_from_plan=False):
    """Plan ``scenario_file`` through the CLI (pictures drawn), validate the plan, and give the roadmap figure's
    panel titles and their boxes (in pixels), the figure's size, and the plan."""
    import json

    from typer.testing import CliRunner

    from swarmplan_cli.check import validate_plan
    from swarmplan_cli.cli import _cached_roadmaps, app
    from swarmplan_cli.output.pictures.diagnostics import _roadmaps
    from swarmplan_cli.output.pictures.scene import _Scene
    from swarmplan_cli.scenario import load_scenario

    out = tmp_path / "out"
    res = CliRunner().invoke(app, ["run", str(scenario_file), "--out", str(out), "--cache-dir", str(tmp_path / "c"),
                                   "--no-gif", "--dpi", "40"])
    assert res.exit_code == 0, res.output
    assert (out / "roadmap.png").is_file()
    sc = load_scenario(scenario_file)
    plan = json.loads((out / "plan.json").read_text())
    report = validate_plan(sc, plan)
    assert report.ok, [str(v) for v in report.violations]
    fig = _roadmaps(_Scene(sc, plan), _cached_roadmaps(plan, sc), 40)  # as render draws it, from the cache
    renderer = fig.canvas.get_renderer()
    axes = [ax for ax in fig.axes if ax.get_visible()]
    titles = [ax.title.get_text() for ax in axes]
    boxes = [ax.title.get_window_extent(renderer) for ax in axes] + [ax.get_window_extent(renderer) for ax in axes]
    return titles, boxes, fig.bbox


def test_roadmap_titles_name_the_footprint_and_the_legs_on_it(tmp_path):
    nb = "\u00a0"
    from pathlib import Path

    titles, boxes, page = _roadmap_titles(tmp_path, Path(__file__).resolve().parents[1] / "scenarios" / "loaded-detour.yaml")
    # the carrier has two footprints: each panel says which, and between which stops the carrier has it
    assert [t.replace(nb, " ").split("\n") for t in titles] == [
        ["footprint octagon r 0.25 m, fixed heading", "carrier (to stop 0, parked at stop 1)", "1200 nodes, 5629 edges"],
        ["footprint rectangle 1.1 x 1.1 m, fixed heading", "carrier (stop 0 to 1)", "1200 nodes, 5584 edges"],
    ]
    _apart(boxes, page)


def _apart(boxes, page):
    """No two of the boxes (titles and panels) overlap, and all are on the page."""
    for k, a in enumerate(boxes):
        assert a.x0 >= page.x0 - 1 and a.x1 <= page.x1 + 1 and a.y0 >= page.y0 - 1 and a.y1 <= page.y1 + 1
        for b in boxes[k + 1:]:
            assert a.x1 <= b.x0 + 1 or b.x1 <= a.x0 + 1 or a.y1 <= b.y0 + 1 or b.y1 <= a.y0 + 1, (a, b)


def test_roadmap_titles_of_narrow_panels_wrap_and_do_not_overlap(tmp_path):
    import yaml

    rect = {"rectangle": {"width": 1.2, "height": 0.6}}
    ends = [((1.0, 1.0), (3.0, 11.0)), ((3.0, 1.0), (1.0, 11.0)), ((2.0, 3.0), (2.0, 9.0)), ((1.0, 5.0), (3.0, 7.0))]
    robots = [{"name": f"forklift-north-bay-0{k + 1}", "shape": rect, "start": [*a, 0], "goal": [*b, 0]}
              for k, (a, b) in enumerate(ends)]
    robots += [
        {"name": "tugger", "shape": {"polygon": [[-0.4, -0.3], [0.5, -0.3], [0.6, 0.0], [0.5, 0.3], [-0.4, 0.3]]},
         "start": [3.0, 5.0, 0], "goal": [1.0, 7.0, 0]},
        {"name": "amr", "shape": {"circle": {"radius": 0.3}}, "start": [2.0, 6.0, 0], "goal": [2.0, 1.0, 0], "rotation": True},
        {"name": "ell", "shape": {"ellipse": {"width": 0.8, "height": 0.4}, "rotate": 30}, "start": [1.0, 9.0, 0],
         "goal": [3.0, 3.0, 0]},
    ]
    data = {"version": 1, "name": "tall", "floor": {"width": 4.0, "height": 12.0}, "time": {"horizon": 60.0, "step": 0.05},
            "planner": {"samples": 300, "seed": 1}, "robots": robots}
    path = tmp_path / "tall.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    titles, boxes, page = _roadmap_titles(tmp_path, path)
    assert len(titles) == 4
    flat = sorted(t.replace("\u00a0", " ").replace("\n", " ") for t in titles)  # panels in the plan's order
    assert flat[0].startswith("footprint circle r 0.3 m, turns amr 300 nodes")
    assert flat[1].startswith("footprint ellipse 0.8 x 0.4 m, turned 30 deg, fixed heading ell 300 nodes")
    assert flat[2].startswith("footprint polygon of 5 vertices, 1 x 0.6 m, fixed heading tugger 300 nodes")
    assert flat[3].startswith("footprint rectangle 1.2 x 0.6 m, fixed heading forklift-north-bay-0")
    assert "+3 more" in flat[3]  # four long names do not fit a narrow panel
    sizes = ["r 0.3 m", "0.8 x 0.4 m", "1 x 0.6 m", "1.2 x 0.6 m"]  # each on one line of its title
    lines = [line.replace("\u00a0", " ") for t in titles for line in t.split("\n")]
    assert all(any(size in line for line in lines) for size in sizes)
    _apart(boxes, page)
