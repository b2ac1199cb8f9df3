import numpy as np
import pytest
import shapely
from shapely import affinity

from swarmplan_cli.geometry import circumradius, inradius, place, polygon_problem, polygons, shape_vertices
from swarmplan_cli.scenario import Shape


def verts(spec):
    return shape_vertices(Shape.model_validate(spec))


def test_rectangle_is_centred_with_width_along_x():
    v = verts({"rectangle": {"width": 2.0, "height": 1.0}})
    assert shapely.Polygon(v).area == pytest.approx(2.0)
    assert v[:, 0].min() == -1.0 and v[:, 0].max() == 1.0
    assert v[:, 1].min() == -0.5 and v[:, 1].max() == 0.5


def test_regular_first_vertex_on_body_x():
    v = verts({"regular": {"sides": 8, "radius": 0.3}})
    assert len(v) == 8
    assert v[0] == pytest.approx([0.3, 0.0])
    assert np.hypot(v[:, 0], v[:, 1]) == pytest.approx(np.full(8, 0.3))
    # area of a regular n-gon: n/2 r^2 sin(2 pi / n)
    assert shapely.Polygon(v).area == pytest.approx(4 * 0.09 * np.sin(np.pi / 4))


@pytest.mark.parametrize("points", [3, 8, 16, 64])
def test_circle_circumscribes(points):
    v = verts({"circle": {"radius": 1.0, "points": points}})
    poly = shapely.Polygon(v)
    assert len(v) == points
    # every edge is tangent to (never inside) the unit circle
    assert poly.exterior.distance(shapely.Point(0, 0)) == pytest.approx(1.0)
    assert poly.contains(shapely.Point(0, 0).buffer(0.999, quad_segs=64))
    assert poly.area == pytest.approx(points * np.tan(np.pi / points))


def test_ellipse_circumscribes():
    v = verts({"ellipse": {"width": 4.0, "height": 2.0, "points": 24}})
    poly = shapely.Polygon(v)
    t = np.linspace(0, 2 * np.pi, 400)
    pts = shapely.points(np.column_stack([2 * np.cos(t), np.sin(t)]) * 0.9999)
    assert np.all(shapely.contains(poly, pts))
    assert poly.area >= np.pi * 2 * 1


def test_polygon_either_winding_becomes_ccw():
    cw = verts({"polygon": [[0, 0], [0, 1], [1, 1], [1, 0]]})
    assert shapely.Polygon(cw).exterior.is_ccw
    assert shapely.Polygon(cw).area == pytest.approx(1.0)


def test_polygon_problems():
    assert polygon_problem(np.array([[0, 0], [1, 1], [1, 0], [0, 1]])) == "crosses itself"
    assert polygon_problem(np.array([[0, 0], [1, 0], [2, 0]])) == "has zero area"
    assert polygon_problem(np.array([[0, 0], [1, 0], [1, 0], [0, 1]])) == "repeats a point"
    assert polygon_problem(np.array([[0, 0], [1, 0], [0, 1]])) is None


def test_place_matches_shapely_affinity():
    rng = np.random.default_rng(3)
    v = verts({"polygon": [[0, 0], [2, 0], [2, 1], [1, 0.4], [0, 1]]})
    poses = np.column_stack([rng.uniform(-5, 5, 50), rng.uniform(-5, 5, 50), rng.uniform(-360, 360, 50)])
    scale = rng.uniform(0.5, 2.0, (50, 2))
    placed = polygons(place(v, poses, scale))
    body = shapely.Polygon(v)
    for k in range(50):
        ref = affinity.scale(body, scale[k, 0], scale[k, 1], origin=(0, 0))
        ref = affinity.rotate(ref, poses[k, 2], origin=(0, 0))
        ref = affinity.translate(ref, poses[k, 0], poses[k, 1])
        assert placed[k].symmetric_difference(ref).area < 1e-9


def test_radii():
    v = verts({"rectangle": {"width": 2.0, "height": 1.0}})
    assert circumradius(v) == pytest.approx(np.hypot(1.0, 0.5))
    assert inradius(v) == pytest.approx(0.5)
    off = verts({"polygon": [[1, 1], [2, 1], [2, 2]]})
    assert inradius(off) == 0.0
