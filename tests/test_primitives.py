"""The ray-primitive tests of the slides, the box overlap tests, and scenes."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from raycaster import Circle, Polygon, Ray, Scene, Segment, Sphere, Triangle
from raycaster.geometry import AABB
from raycaster.scene import default_label

from strategies import floats, lattice, points, rays, shapes2d, shapes3d

SETTINGS = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def both_methods(a, b, c):
    return Triangle(a, b, c, method="area"), Triangle(a, b, c, method="moller")


def near_edge(tri: Triangle, p: np.ndarray, tol: float) -> bool:
    """Is ``p`` within ``tol`` (relative to the triangle's size) of the triangle's boundary?"""
    return min(abs(w) for w in tri.barycentric(p)) <= tol


# Triangle: the slide's method against Moller-Trumbore ---------------------

def check_methods_agree(a, b, c, ray: Ray, edge_tol: float) -> None:
    area, moller = both_methods(a, b, c)
    assume(not area.is_degenerate)
    h1, h2 = area.intersect(ray), moller.intersect(ray)
    # A ray (almost) in the plane meets the triangle in a segment, and rounding
    # decides which of its points, if any, a method reports: each reported
    # point must still be on the triangle.
    grazing = abs(np.dot(ray.direction, area.normal)) <= 1e-9 * np.linalg.norm(ray.direction)
    if grazing:
        for hit in (h1, h2):
            if hit is not None:
                tol = 1e-6 * max(1.0, float(np.max(np.abs(area.vertices))))
                assert area.contains_point(hit.point, tolerance=tol), hit
        return
    if (h1 is None) != (h2 is None):
        hit = h1 or h2
        # Only allowed at an edge/vertex or at the ends of [t_min, t_max].
        at_end = math.isclose(hit.t, ray.t_min, abs_tol=1e-9)
        assert at_end or near_edge(area, hit.point, edge_tol), (
            f"area={h1} moller={h2} weights={area.barycentric(hit.point)}")
        return
    if h1 is None:
        return
    scale = max(1.0, float(np.max(np.abs(area.vertices))), float(np.max(np.abs(ray.origin))))
    assert h1.t == pytest.approx(h2.t, rel=1e-9, abs=1e-9 * scale)
    assert h1.barycentric == pytest.approx(h2.barycentric, rel=1e-7, abs=1e-7)
    assert h1.point == pytest.approx(h2.point, rel=1e-9, abs=1e-9 * scale)


@SETTINGS
@given(a=points(3), b=points(3), c=points(3), ray=rays(3))
@example(a=(0, 0, 0), b=(1, 0, 0), c=(0, 1, 0), ray=Ray([0.5, 0.5, 1.0], [0.0, 0.0, -1.0]))  # hypotenuse
@example(a=(0, 0, 0), b=(1, 0, 0), c=(0, 1, 0), ray=Ray([0.0, 0.0, 1.0], [0.0, -0.0, -1.0]))  # vertex
def test_area_and_moller_agree_on_the_lattice(a, b, c, ray):
    check_methods_agree(a, b, c, ray, edge_tol=1e-9)


@SETTINGS
@given(a=points(3, floats), b=points(3, floats), c=points(3, floats), ray=rays(3, floats))
def test_area_and_moller_agree_on_floats(a, b, c, ray):
    check_methods_agree(a, b, c, ray, edge_tol=1e-7)


@SETTINGS
@given(a=points(3, floats), b=points(3, floats), c=points(3, floats),
       w=st.tuples(st.floats(-0.5, 1.5), st.floats(-0.5, 1.5)), height=st.floats(0.5, 4.0))
def test_area_and_moller_agree_on_rays_toward_the_plane(a, b, c, w, height):
    # Rays aimed at a point with known weights: both methods hit iff inside.
    area, moller = both_methods(a, b, c)
    assume(not area.is_degenerate and area._double_area > 1e-3)
    weights = (1 - w[0] - w[1], w[0], w[1])
    target = weights[0] * area.vertices[0] + weights[1] * area.vertices[1] + weights[2] * area.vertices[2]
    origin = target + height * area.normal
    ray = Ray(origin, target - origin)
    for tri in (area, moller):
        hit = tri.intersect(ray)
        if min(weights) > 1e-6:
            assert hit is not None, tri.method
            assert hit.t == pytest.approx(1.0)
            assert hit.barycentric == pytest.approx(weights, abs=1e-6)
        elif min(weights) < -1e-6:
            assert hit is None, tri.method


@SETTINGS
@given(a=points(3, floats), b=points(3, floats), c=points(3, floats),
       w=st.tuples(st.floats(-2, 2), st.floats(-2, 2)))
def test_barycentric_weights_sum_to_one_and_reproduce_the_point(a, b, c, w):
    tri = Triangle(a, b, c)
    assume(not tri.is_degenerate and tri._double_area > 1e-3)
    weights = (1 - w[0] - w[1], w[0], w[1])
    p = weights[0] * tri.vertices[0] + weights[1] * tri.vertices[1] + weights[2] * tri.vertices[2]
    got = tri.barycentric(p)
    assert sum(got) == pytest.approx(1.0, abs=1e-9)
    scale = max(1.0, float(np.max(np.abs(tri.vertices))))
    rebuilt = got[0] * tri.vertices[0] + got[1] * tri.vertices[1] + got[2] * tri.vertices[2]
    assert rebuilt == pytest.approx(p, abs=1e-9 * scale * 10)
    # The weights of a vertex are a unit vector.
    for i, v in enumerate(tri.vertices):
        assert tri.barycentric(v) == pytest.approx(tuple(float(j == i) for j in range(3)), abs=1e-9)


@SETTINGS
@given(a=points(3), b=points(3), c=points(3), p=points(3, st.integers(-12, 12).map(lambda k: k / 8)))
def test_inside_iff_all_weights_nonnegative(a, b, c, p):
    tri = Triangle(a, b, c)
    assume(not tri.is_degenerate)
    # Project p onto the plane, then shoot along the normal at it.
    p = np.array(p, float)
    p = p - (np.dot(p, tri.normal) - tri.d) * tri.normal
    weights = tri.barycentric(p)
    assert sum(weights) == pytest.approx(1.0)
    assume(min(abs(w) for w in weights) > 1e-9)  # off the edges
    inside = min(weights) >= 0
    for method in ("area", "moller"):
        probe = Triangle(a, b, c, method=method)
        hit = probe.intersect(Ray(p + tri.normal, -tri.normal))
        assert (hit is not None) == inside, (method, weights)
        assert probe.contains_point(p) == inside


def test_barycentric_of_a_known_triangle():
    tri = Triangle([0, 0, 0], [4, 0, 0], [0, 4, 0])
    assert tri.barycentric(np.array([1.0, 1.0, 0.0])) == pytest.approx((0.5, 0.25, 0.25))
    assert tri.barycentric(np.array([2.0, 2.0, 0.0])) == pytest.approx((0.0, 0.5, 0.5))
    assert tri.barycentric(np.array([-1.0, 1.0, 0.0])) == pytest.approx((1.0, -0.25, 0.25))
    for method in ("area", "moller"):
        hit = Triangle([0, 0, 0], [4, 0, 0], [0, 4, 0], method=method).intersect(
            Ray([1.0, 1.0, 3.0], [0.0, 0.0, -1.0]))
        assert hit.t == 3.0 and hit.point.tolist() == [1.0, 1.0, 0.0]
        assert hit.barycentric == pytest.approx((0.5, 0.25, 0.25))
        assert hit.normal.tolist() == [0.0, 0.0, 1.0]


@pytest.mark.parametrize("method", ["area", "moller"])
def test_rays_parallel_to_or_inside_the_plane_miss(method):
    tri = Triangle([0, 0, 0], [2, 0, 0], [0, 2, 0], method=method)
    assert tri.intersect(Ray([0.5, 0.5, 1.0], [1.0, 0.0, 0.0])) is None     # parallel, above
    assert tri.intersect(Ray([-1.0, 0.5, 0.0], [1.0, 0.0, 0.0])) is None    # inside the plane
    assert tri.intersect(Ray([0.5, 0.5, 0.0], [1.0, 1.0, -0.0])) is None    # in the plane, from inside
    assert tri.intersect(Ray([-1.0, -1.0, 0.0], [1.0, 1.0, 0.0])) is None   # through a vertex, in-plane
    tilted = Triangle([0.1, 0.2, 0.3], [1.7, 0.4, 0.9], [0.3, 1.9, 1.1], method=method)
    u, v = tilted.vertices[1] - tilted.vertices[0], tilted.vertices[2] - tilted.vertices[0]
    centroid = tilted.vertices.mean(axis=0)
    hit = tilted.intersect(Ray(centroid - u, u))  # in the plane, up to rounding
    assert hit is None or abs(hit.t - 1.0) < 1e-6
    assert tilted.intersect(Ray(centroid + tilted.normal, u + v)) is None  # parallel, off it


@pytest.mark.parametrize("method", ["area", "moller"])
def test_ray_behind_and_t_interval(method):
    tri = Triangle([0, 0, 0], [2, 0, 0], [0, 2, 0], method=method)
    assert tri.intersect(Ray([0.5, 0.5, 1.0], [0.0, 0.0, 1.0])) is None           # behind
    assert tri.intersect(Ray([0.5, 0.5, 1.0], [0.0, 0.0, -1.0], t_max=0.5)) is None
    assert tri.intersect(Ray([0.5, 0.5, 1.0], [0.0, 0.0, -1.0], t_min=1.5)) is None
    assert tri.intersect(Ray([0.5, 0.5, 1.0], [0.0, 0.0, -1.0], t_max=1.0)).t == 1.0
    assert tri.intersect(Ray([0.5, 0.5, 1.0], [0.0, 0.0, -1.0], t_min=1.0)).t == 1.0
    assert tri.intersect(Ray([0.5, 0.5, -1.0], [0.0, 0.0, 1.0])).t == 1.0          # from the back


@pytest.mark.parametrize("method", ["area", "moller"])
def test_shared_edge_and_vertex_of_two_triangles(method):
    # Two triangles sharing the edge (0,0)-(1,1): a ray through it hits at least one.
    left = Triangle([0, 0, 0], [1, 1, 0], [0, 1, 0], method=method)
    right = Triangle([0, 0, 0], [1, 0, 0], [1, 1, 0], method=method)
    offset = np.array([0.3, 0.7, 2.0])
    for s in np.linspace(0, 1, 37):
        ray = Ray(np.array([s, s, 0.0]) + offset, -offset)
        hits = [h for h in (left.intersect(ray), right.intersect(ray)) if h is not None]
        assert hits, s
        assert all(h.t == pytest.approx(1.0) for h in hits)


@pytest.mark.parametrize("method", ["area", "moller"])
def test_needle_triangles(method):
    needle = Triangle([0, 0, 0], [10, 0, 0], [5, 1e-7, 0], method=method)
    assert not needle.is_degenerate
    hit = needle.intersect(Ray([5.0, 0.5e-7, 1.0], [0.0, 0.0, -1.0]))
    assert hit is not None and hit.t == pytest.approx(1.0)
    assert sum(hit.barycentric) == pytest.approx(1.0)
    assert needle.intersect(Ray([5.0, 2e-7, 1.0], [0.0, 0.0, -1.0])) is None
    assert needle.intersect(Ray([5.0, -1e-7, 1.0], [0.0, 0.0, -1.0])) is None
    assert needle.intersect(Ray([11.0, 0.0, 1.0], [0.0, 0.0, -1.0])) is None
    # A sliver: three almost collinear vertices, hit along its length.
    sliver = Triangle([0, 0, 0], [1, 1, 1], [2, 2 + 1e-6, 2], method=method)
    assert not sliver.is_degenerate
    mid = (sliver.vertices[0] + sliver.vertices[2]) / 2 * 0.999 + sliver.vertices[1] * 0.001
    hit = sliver.intersect(Ray(mid + sliver.normal, -sliver.normal))
    assert hit is not None and hit.t == pytest.approx(1.0)


def test_contains_point_on_needles():
    # Points of a needle (up to rounding, ~1e-16 away) are on it, whatever its width.
    rng = np.random.default_rng(0)
    for width in (1e-4, 1e-7, 1e-10):
        for verts in (((0, 0, 1), (0, 1, 0), (0, width, 1)), ((0, 0, 0), (4, 0, 0), (2, width, 0))):
            needle = Triangle(*verts)
            v = needle.vertices
            inner = [w @ v for w in rng.dirichlet(np.ones(3), 20)]
            on_edges = [v[i] + u * (v[(i + 1) % 3] - v[i]) for i in range(3) for u in rng.uniform(0, 1, 5)]
            for p in inner + on_edges:
                assert needle.contains_point(p, tolerance=1e-9), (verts, p.tolist(), needle.barycentric(p))


def test_zero_area_triangles_are_degenerate_and_never_hit():
    for verts in ([[0, 0, 0], [1, 1, 1], [2, 2, 2]], [[1, 2, 3], [1, 2, 3], [4, 5, 6]],
                  [[1, 1, 1], [1, 1, 1], [1, 1, 1]]):
        for method in ("area", "moller"):
            tri = Triangle(*verts, method=method)
            assert tri.is_degenerate
            assert tri.intersect(Ray([1.0, 0.0, 0.0], [0.0, 1.0, 1.0])) is None
            assert tri.intersect(Ray([0.0, 0.0, 0.0], [1.0, 1.0, 1.0])) is None
            assert not tri.contains_point(np.array(verts[0], float))


def test_triangle_rejects_unknown_method():
    with pytest.raises(ValueError, match="method"):
        Triangle([0, 0, 0], [1, 0, 0], [0, 1, 0], method="plucker")


# Segments, circles, polygons, spheres --------------------------------------

def test_segment_known_hits():
    seg = Segment([1.0, -1.0], [1.0, 1.0])
    hit = seg.intersect(Ray([0.0, 0.0], [1.0, 0.0]))
    assert hit.t == 1.0 and hit.point.tolist() == [1.0, 0.0]
    assert abs(hit.normal).tolist() == [1.0, 0.0]
    assert seg.intersect(Ray([0.0, 0.0], [-1.0, 0.0])) is None          # behind
    assert seg.intersect(Ray([0.0, 2.0], [1.0, 0.0])) is None           # beside
    assert seg.intersect(Ray([0.0, 1.0], [1.0, 0.0])).t == 1.0         # its end point
    assert seg.intersect(Ray([0.0, -1.0], [1.0, 0.0])).t == 1.0
    assert seg.intersect(Ray([0.0, 0.0], [1.0, 1.0])).t == 1.0         # its end, diagonally
    assert seg.intersect(Ray([0.0, 0.0], [1.0, 0.0], t_max=0.5)) is None
    assert seg.intersect(Ray([0.0, 0.0], [1.0, 0.0], t_min=1.5)) is None
    assert seg.intersect(Ray([0.0, 0.0], [2.0, 0.0])).t == 0.5
    assert seg.intersect(Ray([1.0, 0.0], [1.0, 0.0])).t == 0.0          # origin on it


def test_segment_collinear_ray_hits_its_near_end():
    seg = Segment([1.0, 0.0], [3.0, 0.0])
    assert seg.intersect(Ray([0.0, 0.0], [1.0, 0.0])).t == 1.0
    assert seg.intersect(Ray([4.0, 0.0], [-1.0, 0.0])).t == 1.0
    assert seg.intersect(Ray([0.0, 0.0], [0.5, 0.0])).t == 2.0
    assert seg.intersect(Ray([2.0, 0.0], [1.0, 0.0])).t == 0.0          # inside: at t_min
    assert seg.intersect(Ray([2.0, 0.0], [1.0, 0.0], t_min=0.5)).t == 0.5
    assert seg.intersect(Ray([0.0, 0.0], [1.0, 0.0], t_min=1.5)).t == 1.5
    assert seg.intersect(Ray([0.0, 0.0], [1.0, 0.0], t_min=3.5)) is None
    assert seg.intersect(Ray([0.0, 0.0], [1.0, 0.0], t_max=0.5)) is None
    assert seg.intersect(Ray([4.0, 0.0], [1.0, 0.0])) is None           # pointing away
    assert seg.intersect(Ray([0.0, 0.0], [-1.0, 0.0])) is None
    diagonal = Segment([1.0, 1.0], [2.0, 2.0])
    assert diagonal.intersect(Ray([0.0, 0.0], [1.0, 1.0])).t == 1.0
    assert diagonal.intersect(Ray([3.0, 3.0], [-1.0, -1.0])).t == 1.0


def test_circle_known_hits():
    circle = Circle([0.0, 0.0], 1.0)
    hit = circle.intersect(Ray([-3.0, 0.0], [1.0, 0.0]))
    assert hit.t == 2.0 and hit.normal.tolist() == [-1.0, 0.0]
    hit = circle.intersect(Ray([-2.0, 1.0], [1.0, 0.0]))                # tangent
    assert hit is not None and hit.t == 2.0 and hit.point.tolist() == [0.0, 1.0]
    assert circle.intersect(Ray([-2.0, 1.0 + 1e-9], [1.0, 0.0])) is None
    hit = circle.intersect(Ray([0.0, 0.0], [1.0, 0.0]))                 # inside: the exit
    assert hit.t == 1.0 and hit.point.tolist() == [1.0, 0.0]
    hit = circle.intersect(Ray([0.5, 0.0], [-1.0, 0.0]))
    assert hit.t == 1.5
    assert circle.intersect(Ray([-3.0, 0.0], [1.0, 0.0], t_min=2.5)).t == 4.0  # t_min past entry
    assert circle.intersect(Ray([-3.0, 0.0], [1.0, 0.0], t_min=4.5)) is None
    assert circle.intersect(Ray([-3.0, 0.0], [1.0, 0.0], t_max=1.5)) is None
    assert circle.intersect(Ray([-3.0, 0.0], [-1.0, 0.0])) is None         # behind
    assert circle.intersect(Ray([1.0, 0.0], [1.0, 0.0])).t == 0.0          # origin on it, leaving
    assert circle.intersect(Ray([-3.0, 0.0], [2.0, 0.0])).t == 1.0


def test_sphere_known_hits():
    sphere = Sphere([0.0, 0.0, 0.0], 1.0)
    hit = sphere.intersect(Ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]))
    assert hit.t == 4.0 and hit.normal.tolist() == [0.0, 0.0, -1.0]
    assert sphere.intersect(Ray([0.0, 0.0, 0.0], [0.0, 1.0, 0.0])).t == 1.0    # inside: the exit
    assert sphere.intersect(Ray([1.0, 0.0, -5.0], [0.0, 0.0, 1.0])).t == 5.0   # tangent
    assert sphere.intersect(Ray([1.5, 0.0, -5.0], [0.0, 0.0, 1.0])) is None
    assert sphere.intersect(Ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0], t_min=4.5)).t == 6.0
    assert sphere.intersect(Ray([0.0, 0.0, -5.0], [0.0, 0.0, -1.0])) is None
    big = Sphere([1e30, 0.0, 0.0], 1e29)
    assert big.intersect(Ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0])).t == pytest.approx(9e29)
    tiny = Sphere([1e-8, 0.0, 0.0], 1e-9)
    assert tiny.intersect(Ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0])).t == pytest.approx(9e-9)


def test_polygon_known_hits():
    for points in ([(1, 1), (2, 1), (2, 2), (1, 2)], [(1, 2), (2, 2), (2, 1), (1, 1)]):
        square = Polygon(points)
        hit = square.intersect(Ray([0.0, 1.5], [1.0, 0.0]))
        assert hit.t == 1.0 and hit.normal.tolist() == [-1.0, 0.0]        # outward, either winding
        hit = square.intersect(Ray([1.5, 1.5], [0.0, 1.0]))              # inside: the exit
        assert hit.t == 0.5 and hit.normal.tolist() == [0.0, 1.0]
        assert square.intersect(Ray([0.0, 1.0], [1.0, 0.0])).t == 1.0     # along an edge
        assert square.intersect(Ray([0.0, 0.0], [1.0, 1.0])).t == 1.0     # through corners
        assert square.intersect(Ray([0.0, 0.0], [1.0, 3.0])) is None
        assert square.intersect(Ray([0.0, 1.5], [1.0, 0.0], t_min=1.5)).t == 2.0
        assert square.intersect(Ray([3.0, 1.5], [1.0, 0.0])) is None


def test_polygon_rejects_non_convex_and_too_few_points():
    with pytest.raises(ValueError, match="at least 3 points, got 2"):
        Polygon([(0, 0), (1, 0)])
    with pytest.raises(ValueError, match="at least 3 points, got 0"):
        Polygon([])
    with pytest.raises(ValueError, match="not convex"):
        Polygon([(0, 0), (2, 0), (1, 0.5), (2, 2), (0, 2)])                # a dart
    with pytest.raises(ValueError, match="not convex"):
        Polygon([(0, 0), (2, 0), (0, 1), (2, 1)])                          # a bow tie
    with pytest.raises(ValueError, match="NaN or infinite"):
        Polygon([(0, 0), (math.nan, 0), (0, 1)])


def test_polygon_rejects_a_pentagram():
    # Every turn of a pentagram has the same sign, but it winds twice: not convex.
    corners = [(math.cos(2 * math.pi * k / 5), math.sin(2 * math.pi * k / 5)) for k in range(5)]
    star = [corners[(2 * k) % 5] for k in range(5)]
    with pytest.raises(ValueError, match="not convex"):
        Polygon(star)


def test_circle_and_sphere_validation():
    for radius in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match="radius"):
            Circle([0.0, 0.0], radius)
        with pytest.raises(ValueError, match="radius"):
            Sphere([0.0, 0.0, 0.0], radius)
    with pytest.raises(ValueError, match="2D"):
        Circle([0.0, 0.0, 0.0], 1.0)
    with pytest.raises(ValueError, match="3D"):
        Sphere([0.0, 0.0], 1.0)


@pytest.mark.parametrize("make", [
    lambda: Triangle([0, 0, math.nan], [1, 0, 0], [0, 1, 0]),
    lambda: Triangle([0, 0, 0], [1, math.inf, 0], [0, 1, 0]),
    lambda: Triangle([0, 0, 0], [1, 0, 0], [0, -math.inf, 0]),
    lambda: Segment([math.nan, 0], [1, 0]),
    lambda: Segment([0, 0], [1, math.inf]),
    lambda: Circle([math.nan, 0], 1.0),
    lambda: Sphere([0, math.inf, 0], 1.0),
    lambda: Polygon([(0, 0), (1, 0), (0, math.nan)]),
], ids=["triangle-a", "triangle-b", "triangle-c", "segment-a", "segment-b", "circle", "sphere",
        "polygon"])
def test_vertices_with_nan_or_inf_raise(make):
    with pytest.raises(ValueError, match="NaN or infinite"):
        make()


def test_triangle_nan_names_the_vertex():
    with pytest.raises(ValueError, match="vertex b"):
        Triangle([0, 0, 0], [math.nan, 0, 0], [0, 1, 0], label="T")
    with pytest.raises(ValueError, match="point b"):
        Segment([0, 0], [math.nan, 0])


# overlaps_box is conservative ------------------------------------------------

def sample_points(shape, rng: np.random.Generator, count: int = 12) -> list[np.ndarray]:
    """Points of the shape (as the structures must see it): its boundary and,
    for the solid shapes, its interior."""
    if isinstance(shape, Segment):
        return [shape.a + u * (shape.b - shape.a) for u in rng.uniform(0, 1, count)] + [shape.a, shape.b]
    if isinstance(shape, (Circle, Sphere)):
        dirs = rng.normal(size=(count, shape.dim))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        radii = np.concatenate([np.ones(count // 2), rng.uniform(0, 1, count - count // 2)])
        return [shape.center + r * shape.radius * d for r, d in zip(radii, dirs)]
    verts = shape.points if isinstance(shape, Polygon) else shape.vertices
    n = len(verts)
    weights = rng.dirichlet(np.ones(n), count)
    edges = [verts[i] + u * (verts[(i + 1) % n] - verts[i]) for i, u in enumerate(rng.uniform(0, 1, n))]
    return [w @ verts for w in weights] + list(verts) + edges


@st.composite
def shape_and_box(draw, coord):
    shape = draw(st.one_of(shapes2d(coord), shapes3d(coord)))
    assume(not shape.is_degenerate)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    pts = sample_points(shape, rng)
    p = pts[draw(st.integers(0, len(pts) - 1))]
    margin = 1e-9 * max(1.0, float(np.max(np.abs(p))))
    below = np.array(draw(st.tuples(*[st.sampled_from([0.0, 0.1, 0.25, 1.0])] * shape.dim)))
    above = np.array(draw(st.tuples(*[st.sampled_from([0.0, 0.1, 0.25, 1.0])] * shape.dim)))
    box = AABB(p - below - margin, p + above + margin)
    return shape, box, p


@settings(max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.filter_too_much])
@given(case=shape_and_box(lattice))
def test_overlaps_box_is_conservative_on_the_lattice(case):
    shape, box, p = case
    assert box.contains(p)
    assert shape.overlaps_box(box), f"{shape.to_dict()} has {p} in {box.to_dict()} but says no overlap"


@settings(max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.filter_too_much])
@given(case=shape_and_box(floats))
def test_overlaps_box_is_conservative_on_floats(case):
    shape, box, p = case
    assert shape.overlaps_box(box), f"{shape.to_dict()} has {p} in {box.to_dict()} but says no overlap"


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.filter_too_much])
@given(shape=st.one_of(shapes2d(), shapes3d()), lo=st.tuples(*[lattice] * 3),
       size=st.tuples(*[st.integers(0, 8).map(lambda k: k / 4)] * 3), seed=st.integers(0, 2**16))
@example(shape=Triangle((-0.5, -2.5, 1.25), (1.25, -0.25, 0.5), (-2, 3, 1.25)), lo=(1.25, -0.25, 0.5),
         size=(0.75, 1.5, 0.0), seed=0)  # a flat box whose corner is a vertex
def test_overlaps_box_on_random_boxes(shape, lo, size, seed):
    # Any box (flat ones too): a sampled point inside means overlap.  Lattice
    # vertices and end points are exact, so even zero-width boxes count.
    assume(not shape.is_degenerate)
    dim = shape.dim
    box = AABB(np.array(lo[:dim]), np.array(lo[:dim]) + np.array(size[:dim]))
    exact = ([shape.a, shape.b] if isinstance(shape, Segment)
             else list(shape.points) if isinstance(shape, Polygon)
             else list(shape.vertices) if isinstance(shape, Triangle)
             else [shape.center + shape.radius * e for e in np.vstack([np.eye(dim), -np.eye(dim)])])
    for p in exact:
        if box.contains(p):
            assert shape.overlaps_box(box), (shape.to_dict(), p, box.to_dict())
    for p in sample_points(shape, np.random.default_rng(seed)):
        if box.padded(-1e-9).contains(p):
            assert shape.overlaps_box(box), (shape.to_dict(), p, box.to_dict())


def test_overlaps_box_known_cases():
    tri = Triangle([0, 0, 0], [4, 0, 0], [0, 4, 0])
    assert tri.overlaps_box(AABB([1, 1, -1], [2, 2, 1]))
    assert not tri.overlaps_box(AABB([3, 3, -1], [4, 4, 1]))      # beside the hypotenuse
    assert tri.overlaps_box(AABB([2, 2, 0], [3, 3, 0]))           # touching the hypotenuse, flat
    assert not tri.overlaps_box(AABB([1, 1, 0.5], [2, 2, 1]))     # above the plane
    assert tri.overlaps_box(AABB([-1, -1, -1], [0, 0, 0]))        # at the vertex
    seg = Segment([0, 0], [4, 4])
    assert seg.overlaps_box(AABB([1, 1], [1, 1]))
    assert not seg.overlaps_box(AABB([2, 0], [3, 1]))
    assert seg.overlaps_box(AABB([3, 0], [4, 3]))                 # touching the corner (3, 3)
    assert Circle([0, 0], 1).overlaps_box(AABB([1, -1], [2, 1]))
    assert not Circle([0, 0], 1).overlaps_box(AABB([0.8, 0.8], [2, 2]))
    assert Sphere([0, 0, 0], 1).overlaps_box(AABB([-5, -5, -5], [5, 5, 5]))   # box around it
    assert Polygon([(0, 0), (2, 0), (0, 2)]).overlaps_box(AABB([0.5, 0.5], [0.6, 0.6]))
    assert not Polygon([(0, 0), (2, 0), (0, 2)]).overlaps_box(AABB([1.5, 1.5], [3, 3]))


def test_contains_point():
    tri = Triangle([0, 0, 0], [4, 0, 0], [0, 4, 0])
    assert tri.contains_point(np.array([1.0, 1.0, 0.0]))
    assert tri.contains_point(np.array([2.0, 2.0, 0.0]))              # on an edge
    assert tri.contains_point(np.array([0.0, 0.0, 0.0]))              # a vertex
    assert not tri.contains_point(np.array([1.0, 1.0, 0.1]))
    assert not tri.contains_point(np.array([3.0, 3.0, 0.0]))
    seg = Segment([0, 0], [2, 2])
    assert seg.contains_point(np.array([1.0, 1.0])) and seg.contains_point(np.array([2.0, 2.0]))
    assert not seg.contains_point(np.array([1.0, 1.1])) and not seg.contains_point(np.array([3.0, 3.0]))
    circle = Circle([0, 0], 1)
    assert circle.contains_point(np.array([0.0, 0.0])) and circle.contains_point(np.array([1.0, 0.0]))
    assert not circle.contains_point(np.array([0.8, 0.8]))
    sphere = Sphere([0, 0, 0], 1)
    assert sphere.contains_point(np.array([0.0, 0.0, -1.0])) and not sphere.contains_point(np.ones(3))
    for pts in ([(0, 0), (2, 0), (0, 2)], [(0, 0), (0, 2), (2, 0)]):
        poly = Polygon(pts)
        assert poly.contains_point(np.array([0.5, 0.5])) and poly.contains_point(np.array([1.0, 1.0]))
        assert not poly.contains_point(np.array([1.5, 1.5]))
        assert not poly.contains_point(np.array([-0.1, 0.5]))


@settings(max_examples=200, deadline=None)
@given(shape=st.one_of(shapes2d(floats), shapes3d(floats)), seed=st.integers(0, 2**16))
@example(shape=Triangle((0, 0, 1), (0, 1, 0), (0, 1e-10, 1)), seed=0)  # a needle
def test_sampled_points_are_contained(shape, seed):
    assume(not shape.is_degenerate)
    tol = 1e-9 * max(1.0, float(np.max(np.abs(shape.bounds().hi))), float(np.max(np.abs(shape.bounds().lo))))
    for p in sample_points(shape, np.random.default_rng(seed)):
        assert shape.contains_point(p, tolerance=tol), (shape.to_dict(), p)
        assert shape.bounds().padded(tol).contains(p)


# Scenes -------------------------------------------------------------------------

def test_from_trimesh_drops_zero_area_faces():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 2, 2], [3, 3, 3], [0, 0, 1]], float)
    faces = np.array([[0, 1, 2],   # fine
                      [0, 3, 4],   # collinear: zero area
                      [1, 1, 2],   # repeated vertex
                      [0, 1, 5],   # fine
                      [2, 2, 2]])  # a point
    mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    scene = Scene.from_trimesh(mesh)
    assert len(scene) == 2
    assert len(scene.dropped) == 3
    assert [d.index for d in scene.dropped] == [1, 2, 4]
    assert all("degenerate" in d.reason for d in scene.dropped)
    assert scene.labels == ["T0", "T3"]


def test_from_trimesh_of_a_real_mesh_keeps_every_face():
    mesh = trimesh.creation.icosphere(subdivisions=1)
    scene = Scene.from_trimesh(mesh)
    assert len(scene) == len(mesh.faces) and scene.dropped == []
    assert scene.bounds.lo == pytest.approx(mesh.bounds[0]) and scene.bounds.hi == pytest.approx(mesh.bounds[1])


def test_from_trimesh_rejects_nan_vertices():
    class Mesh:
        vertices = np.array([[0, 0, 0], [1, math.nan, 0], [0, 1, 0]], float)
        faces = np.array([[0, 1, 2]])
    with pytest.raises(ValueError, match="NaN"):
        Scene.from_trimesh(Mesh())


def test_from_trimesh_rejects_bad_faces():
    class Mesh:
        vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
        faces = np.array([[0, 1, 3]])
    with pytest.raises(ValueError, match="vertices that do not exist"):
        Scene.from_trimesh(Mesh())


def test_scene_drops_degenerate_primitives():
    scene = Scene([Segment([0, 0], [1, 1]), Segment([2, 2], [2, 2]), Polygon([(0, 0), (1, 1), (2, 2)]),
                   Segment([0, 1], [1, 0])])
    assert len(scene) == 2 and len(scene.dropped) == 2
    assert [d.index for d in scene.dropped] == [1, 2]
    assert scene.labels == ["A", "D"]  # labels survive dropping


def test_mixing_2d_and_3d_raises():
    with pytest.raises(ValueError, match="2D or all 3D"):
        Scene([Segment([0, 0], [1, 1]), Triangle([0, 0, 0], [1, 0, 0], [0, 1, 0])])
    with pytest.raises(ValueError, match="2D or all 3D"):
        Scene([Sphere([0, 0, 0], 1.0), Circle([0, 0], 1.0)])


def test_labels_default_to_letters():
    scene = Scene([Segment([i, 0], [i, 1]) for i in range(60)])
    labels = scene.labels
    assert labels[:3] == ["A", "B", "C"]
    assert labels[25] == "Z" and labels[26] == "AA" and labels[27] == "AB" and labels[51] == "AZ"
    assert labels[52] == "BA"
    assert len(set(labels)) == 60
    assert [default_label(i) for i in (0, 25, 26, 701, 702)] == ["A", "Z", "AA", "ZZ", "AAA"]
    given_labels = Scene([Segment([0, 0], [1, 1], label="wall"), Segment([0, 1], [1, 0])])
    assert given_labels.labels == ["wall", "B"]
    assert given_labels.index_of("B") == 1


def test_empty_scene():
    scene = Scene([])
    assert len(scene) == 0 and scene.dropped == [] and scene.bounds.is_empty
    assert scene.scale() == 1.0
