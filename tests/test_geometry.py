"""Rays, the slab test and planes: validation, exact cases and the nasty ones.

Every slab test runs under ``np.errstate(all="raise")`` and with warnings as
errors, so a ``1/0`` or a ``0 * inf = nan`` anywhere fails the test.
"""

from __future__ import annotations

import math
import warnings
from contextlib import contextmanager

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from raycaster import AABB, Plane, Ray


@contextmanager
def strict():
    """No floating-point exception and no warning may happen inside."""
    with np.errstate(all="raise"), warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def slab(box: AABB, ray: Ray):
    with strict():
        return box.intersect(ray)


UNIT2 = AABB([0.0, 0.0], [1.0, 1.0])
UNIT3 = AABB([0.0, 0.0, 0.0], [1.0, 1.0, 1.0])


# Ray validation -----------------------------------------------------------

@pytest.mark.parametrize("origin,direction,fragment", [
    ([math.nan, 0.0], [1.0, 0.0], "origin"),
    ([0.0, math.inf, 0.0], [1.0, 0.0, 0.0], "origin"),
    ([0.0, -math.inf], [1.0, 0.0], "origin"),
    ([0.0, 0.0], [math.nan, 1.0], "direction"),
    ([0.0, 0.0, 0.0], [1.0, 0.0, math.inf], "direction"),
    ([0.0, 0.0], [-math.inf, 0.0], "direction"),
])
def test_ray_rejects_nan_and_inf(origin, direction, fragment):
    with pytest.raises(ValueError, match=fragment) as info:
        Ray(origin, direction)
    assert "NaN or infinite" in str(info.value)


@pytest.mark.parametrize("direction", [[0.0, 0.0], [-0.0, 0.0], [0.0, -0.0, 0.0], [-0.0, -0.0, -0.0]])
def test_ray_rejects_zero_direction(direction):
    with pytest.raises(ValueError, match="zero vector"):
        Ray([0.0] * len(direction), direction)


@pytest.mark.parametrize("t_min,t_max", [(1.0, 1.0), (2.0, 1.0), (0.0, 0.0), (0.0, -math.inf),
                                         (5.0, -5.0)])
def test_ray_rejects_empty_interval(t_min, t_max):
    with pytest.raises(ValueError, match="t_max") as info:
        Ray([0.0, 0.0], [1.0, 0.0], t_min=t_min, t_max=t_max)
    assert "t_min" in str(info.value)


@pytest.mark.parametrize("t_min,t_max,fragment", [
    (math.nan, 1.0, "t_min"), (0.0, math.nan, "t_max"), (math.nan, math.nan, "t_min"),
    (math.inf, math.inf, "t_min"), (-math.inf, 1.0, "t_min"),
])
def test_ray_rejects_nan_and_infinite_t(t_min, t_max, fragment):
    with pytest.raises(ValueError, match=fragment):
        Ray([0.0, 0.0], [1.0, 0.0], t_min=t_min, t_max=t_max)


def test_ray_accepts_infinite_t_max_and_negative_t_min():
    ray = Ray([0.0, 0.0], [1.0, 0.0], t_min=-2.0)
    assert ray.t_min == -2.0 and ray.t_max == math.inf


@pytest.mark.parametrize("origin,direction", [([0.0, 0.0], [1.0, 0.0, 0.0]),
                                              ([0.0, 0.0, 0.0], [1.0, 0.0])])
def test_ray_rejects_dimension_mismatch(origin, direction):
    with pytest.raises(ValueError, match="origin has .* components but direction has"):
        Ray(origin, direction)


@pytest.mark.parametrize("origin,direction,fragment", [
    ([0.0], [1.0], "origin must have 2 or 3 components, got 1"),
    ([0.0, 0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], "origin must have 2 or 3 components, got 4"),
    ([0.0, 0.0], [1.0, 0.0, 0.0, 0.0], "direction must have 2 or 3 components, got 4"),
    ([], [1.0, 0.0], "origin must have 2 or 3 components, got 0"),
    ([0.0, 0.0], [1.0], "direction must have 2 or 3 components, got 1"),
    ("ab", [1.0, 0.0], "origin must be a sequence"),
    ([[0.0, 1.0], [2.0]], [1.0, 0.0], "origin must be a sequence"),
])
def test_ray_rejects_wrong_number_of_components(origin, direction, fragment):
    with pytest.raises(ValueError, match=fragment):
        Ray(origin, direction)


def test_ray_copies_its_inputs():
    origin, direction = np.array([0.0, 0.0]), np.array([1.0, 0.0])
    ray = Ray(origin, direction)
    origin[0], direction[0] = 5.0, 7.0
    assert ray.origin.tolist() == [0.0, 0.0] and ray.direction.tolist() == [1.0, 0.0]


def test_ray_at():
    ray = Ray([1.0, 2.0, 3.0], [0.5, -1.0, 2.0])
    assert ray.at(0.0).tolist() == [1.0, 2.0, 3.0]
    assert ray.at(2.0).tolist() == [2.0, 0.0, 7.0]
    assert ray.at(-1.0).tolist() == [0.5, 3.0, 1.0]
    assert ray.dim == 3 and Ray([0, 0], [0, 1]).dim == 2


def test_ray_dict_round_trip():
    for ray in (Ray([1.0, 2.0], [0.0, -1.0]), Ray([1, 2, 3], [1, 1, 0], t_min=0.5, t_max=4.0)):
        again = Ray.from_dict(ray.to_dict())
        assert again.origin.tolist() == ray.origin.tolist()
        assert again.direction.tolist() == ray.direction.tolist()
        assert (again.t_min, again.t_max) == (ray.t_min, ray.t_max)


# The slab test --------------------------------------------------------------

@pytest.mark.parametrize("zero", [0.0, -0.0], ids=["+0", "-0"])
def test_slab_signed_zero_components_2d(zero):
    # Parallel to the y slabs, inside them: only x decides.
    assert slab(UNIT2, Ray([-1.0, 0.5], [1.0, zero])) == pytest.approx((1.0, 2.0))
    assert slab(UNIT2, Ray([2.0, 0.5], [-1.0, zero])) == pytest.approx((1.0, 2.0))
    assert slab(UNIT2, Ray([0.5, -3.0], [zero, 2.0])) == pytest.approx((1.5, 2.0))
    # Parallel and outside: a miss, whatever the other axis says.
    assert slab(UNIT2, Ray([-1.0, 1.5], [1.0, zero])) is None
    assert slab(UNIT2, Ray([-1.0, -0.5], [1.0, zero])) is None
    assert slab(UNIT2, Ray([1.5, -1.0], [zero, 1.0])) is None
    # Parallel and exactly on the slab's boundary: inside (closed box).
    assert slab(UNIT2, Ray([-1.0, 0.0], [1.0, zero])) == pytest.approx((1.0, 2.0))
    assert slab(UNIT2, Ray([-1.0, 1.0], [1.0, zero])) == pytest.approx((1.0, 2.0))


@pytest.mark.parametrize("zero", [0.0, -0.0], ids=["+0", "-0"])
def test_slab_signed_zero_components_3d(zero):
    assert slab(UNIT3, Ray([0.5, 0.5, -1.0], [zero, zero, 1.0])) == pytest.approx((1.0, 2.0))
    assert slab(UNIT3, Ray([0.5, 0.5, 2.0], [zero, -zero, -1.0])) == pytest.approx((1.0, 2.0))
    assert slab(UNIT3, Ray([1.0, 1.0, -1.0], [zero, zero, 1.0])) == pytest.approx((1.0, 2.0))
    assert slab(UNIT3, Ray([1.5, 0.5, -1.0], [zero, zero, 1.0])) is None
    assert slab(UNIT3, Ray([0.5, -0.0, 0.5], [zero, 1.0, zero])) == pytest.approx((0.0, 1.0))
    # Inverse direction of a zero component is infinite, never NaN.
    ray = Ray([0.0, 0.0, 0.0], [zero, 1.0, zero])
    assert not np.any(np.isnan(ray.inv_direction))


def test_slab_origin_inside():
    assert slab(UNIT2, Ray([0.5, 0.5], [1.0, 0.0])) == pytest.approx((0.0, 0.5))
    assert slab(UNIT3, Ray([0.25, 0.5, 0.75], [-1.0, -1.0, -1.0])) == pytest.approx((0.0, 0.25))
    # t_min is where the interval starts, even inside the box.
    assert slab(UNIT2, Ray([0.5, 0.5], [1.0, 0.0], t_min=0.25)) == pytest.approx((0.25, 0.5))


def test_slab_origin_on_a_face():
    # Entering through the face, leaving through it, and sliding along it.
    assert slab(UNIT2, Ray([0.0, 0.5], [1.0, 0.0])) == pytest.approx((0.0, 1.0))
    near, far = slab(UNIT2, Ray([0.0, 0.5], [-1.0, 0.0]))
    assert near == 0.0 and far == pytest.approx(0.0, abs=1e-15)
    assert slab(UNIT2, Ray([0.0, 0.5], [0.0, 1.0])) == pytest.approx((0.0, 0.5))
    assert slab(UNIT3, Ray([0.5, 0.5, 1.0], [0.0, 0.0, -1.0])) == pytest.approx((0.0, 1.0))


def test_slab_origin_on_a_corner():
    assert slab(UNIT2, Ray([0.0, 0.0], [1.0, 1.0])) == pytest.approx((0.0, 1.0))
    assert slab(UNIT3, Ray([1.0, 1.0, 1.0], [-1.0, -1.0, -1.0])) == pytest.approx((0.0, 1.0))
    near, far = slab(UNIT2, Ray([1.0, 1.0], [1.0, 1.0]))  # leaving through the corner at once
    assert near == 0.0 and far == pytest.approx(0.0, abs=1e-15)
    assert slab(UNIT2, Ray([1.0, 1.0], [1.0, -1.0])) is not None  # touches, closed box
    assert slab(UNIT2, Ray([1.0, 1.0], [1.0, 0.5], t_min=0.5)) is None


def test_slab_grazing_an_edge():
    # Along the edge y = 1 of the square (exactly representable).
    assert slab(UNIT2, Ray([-2.0, 1.0], [1.0, 0.0])) == pytest.approx((2.0, 3.0))
    # Through the corner (0, 1) only, diagonally, with inexact arithmetic.
    got = slab(UNIT2, Ray([-0.3, 0.7], [0.3, 0.3]))
    assert got is not None and got[0] == pytest.approx(1.0) and got[1] == pytest.approx(1.0)
    got = slab(UNIT2, Ray([-0.1, 1.1], [0.1, -0.1]))
    assert got is not None and got[0] == pytest.approx(1.0)
    # Along an edge of the cube, and a ray just outside it.
    assert slab(UNIT3, Ray([-1.0, 1.0, 0.0], [1.0, 0.0, 0.0])) == pytest.approx((1.0, 2.0))
    assert slab(UNIT3, Ray([-1.0, 1.0 + 1e-12, 0.0], [1.0, 0.0, 0.0])) is None


@settings(max_examples=200, deadline=None)
@given(x=st.floats(0.0, 1.0), y=st.floats(-5, 5).filter(lambda v: abs(v) > 1e-3),
       s=st.floats(0.01, 10.0))
def test_slab_rays_through_a_boundary_point_never_miss(x, y, s):
    # A ray aimed exactly at a point of the top edge of the unit square, from
    # anywhere, finds the box (the far padding absorbs rounding).
    target = np.array([x, 1.0])
    origin = np.array([x - s, 1.0 + y])
    got = slab(UNIT2, Ray(origin, target - origin))
    if y > 0:  # coming from above: must at least touch at t = 1
        assert got is not None and got[0] <= 1.0 + 1e-12


def test_slab_box_behind_the_ray():
    assert slab(UNIT2, Ray([2.0, 0.5], [1.0, 0.0])) is None
    assert slab(UNIT3, Ray([0.5, 0.5, -1.0], [0.0, 0.0, -1.0])) is None
    assert slab(UNIT2, Ray([-1.0, 0.5], [1.0, 0.0], t_max=0.5)) is None  # stops short
    assert slab(UNIT2, Ray([-1.0, 0.5], [1.0, 0.0], t_min=2.5)) is None  # starts past it
    assert slab(UNIT2, Ray([-1.0, 0.5], [1.0, 0.0], t_max=1.5)) == pytest.approx((1.0, 1.5))


def test_slab_misses_beside_the_box():
    assert slab(UNIT2, Ray([-1.0, 3.0], [1.0, 1.0])) is None
    assert slab(UNIT3, Ray([2.0, 2.0, 2.0], [1.0, 0.0, 1.0])) is None


def test_slab_empty_box_is_never_hit():
    for dim in (2, 3):
        empty = AABB.empty(dim)
        assert empty.is_empty
        assert slab(empty, Ray([0.0] * dim, [1.0] + [0.0] * (dim - 1))) is None
        assert slab(empty, Ray([0.0] * dim, [1.0] * dim)) is None


def test_slab_flat_boxes():
    flat2 = AABB([0.0, 1.0], [2.0, 1.0])  # a horizontal segment's box
    got = slab(flat2, Ray([1.0, 0.0], [0.0, 1.0]))
    assert got is not None and got[0] == pytest.approx(1.0) and got[1] == pytest.approx(1.0)
    got = slab(flat2, Ray([0.0, 0.0], [1.0, 1.0]))
    assert got is not None and got[0] == pytest.approx(1.0)
    assert slab(flat2, Ray([-1.0, 1.0], [1.0, 0.0])) == pytest.approx((1.0, 3.0))  # within the plane
    assert slab(flat2, Ray([3.0, 0.0], [0.0, 1.0])) is None
    flat3 = AABB([0.0, 0.0, 2.0], [1.0, 1.0, 2.0])  # an axis-aligned triangle's box
    got = slab(flat3, Ray([0.5, 0.5, 0.0], [0.0, 0.0, 1.0]))
    assert got is not None and got[0] == pytest.approx(2.0)
    got = slab(flat3, Ray([0.1, 0.2, 0.3], [0.1, 0.1, 0.7]))  # inexact crossing of the flat slab
    assert got is not None and got[0] == pytest.approx(1.7 / 0.7)
    point = AABB([1.0, 1.0, 1.0], [1.0, 1.0, 1.0])  # fully singular
    got = slab(point, Ray([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]))
    assert got is not None and got[0] == pytest.approx(1.0)


def test_thickened_flat_boxes():
    flat = AABB([0.0, 1.0, 0.0], [2.0, 1.0, 3.0])
    thick = flat.thickened(1e-6)
    assert thick.lo.tolist() == pytest.approx([0.0, 1.0 - 5e-7, 0.0])
    assert thick.hi.tolist() == pytest.approx([2.0, 1.0 + 5e-7, 3.0])
    assert np.all(thick.extent >= 1e-6 * (1 - 1e-9))
    assert thick.contains(flat.lo) and thick.contains(flat.hi)
    # A box that is thick enough is unchanged.
    assert UNIT3.thickened(1e-6).lo.tolist() == [0.0, 0.0, 0.0]
    assert UNIT3.thickened(1e-6).hi.tolist() == [1.0, 1.0, 1.0]
    # The thickened box is hit by a ray grazing the flat one, with a real interval.
    got = slab(thick, Ray([1.0, 0.0, 1.0], [0.0, 1.0, 0.0]))
    assert got is not None and got[1] - got[0] == pytest.approx(1e-6, rel=1e-6)
    assert thick.thickened(1e-6).lo.tolist() == thick.lo.tolist()  # idempotent
    point = AABB([1.0, 2.0], [1.0, 2.0]).thickened(0.5)
    assert point.lo.tolist() == [0.75, 1.75] and point.hi.tolist() == [1.25, 2.25]


def test_slab_huge_coordinates():
    big = AABB([1e30, -1e30, 1e30], [2e30, 1e30, 3e30])
    got = slab(big, Ray([0.0, 0.0, 2e30], [1.0, 0.0, 0.0]))
    assert got == pytest.approx((1e30, 2e30))
    got = slab(big, Ray([0.0, 0.0, 0.0], [1e30, 0.0, 2e30]))
    assert got is not None and got[0] == pytest.approx(1.0) and got[1] == pytest.approx(1.5)
    assert slab(big, Ray([0.0, 2e30, 2e30], [1.0, 0.0, 0.0])) is None
    assert slab(big, Ray([-1e30, 0.0, 2e30], [1e-30, 0.0, 0.0])) == pytest.approx((2e60, 3e60))


def test_slab_tiny_coordinates():
    tiny = AABB([1e-8, 1e-8], [2e-8, 3e-8])
    assert slab(tiny, Ray([0.0, 2e-8], [1.0, 0.0])) == pytest.approx((1e-8, 2e-8))
    got = slab(tiny, Ray([0.0, 0.0], [1e-8, 1e-8]))
    assert got is not None and got[0] == pytest.approx(1.0) and got[1] == pytest.approx(2.0)
    assert slab(tiny, Ray([0.0, 3.0000001e-8], [1.0, 0.0])) is None
    # A tiny box at a huge distance along the ray.
    far = AABB([1e8, -1e-8], [1e8 + 1e-8, 1e-8])
    got = slab(far, Ray([0.0, 0.0], [1.0, 0.0]))
    assert got is not None and got[0] == pytest.approx(1e8)


@settings(max_examples=300, deadline=None)
@given(lo=st.tuples(*[st.integers(-8, 8)] * 3), size=st.tuples(*[st.integers(0, 4)] * 3),
       origin=st.tuples(*[st.integers(-12, 12)] * 3), direction=st.tuples(*[st.integers(-2, 2)] * 3),
       signs=st.tuples(*[st.booleans()] * 3))
def test_slab_agrees_with_sampling(lo, size, origin, direction, signs):
    # Lattice boxes and rays, zeros with either sign: the slab interval
    # contains exactly the lattice-sampled parameters at which p(t) is in the box.
    if not any(direction):
        return
    d = [float(c) if c else (-0.0 if s else 0.0) for c, s in zip(direction, signs)]
    box = AABB(np.array(lo, float) / 4, (np.array(lo) + np.array(size)) / 4)
    ray = Ray(np.array(origin, float) / 4, d)
    got = slab(box, ray)
    ts = np.arange(0, 801) / 32
    inside = [t for t in ts if box.contains(ray.at(t))]
    if inside:
        assert got is not None
        assert got[0] <= min(inside) + 1e-12 and got[1] >= max(inside) - 1e-12
    if got is not None:
        mid = (got[0] + min(got[1], 1e3)) / 2
        assert box.padded(1e-9).contains(ray.at(mid))


# Planes -------------------------------------------------------------------

def test_plane_algebraic_t_formula():
    plane = Plane([0.0, 0.0, 1.0], 2.0)  # z = 2
    assert plane.intersect_t(Ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])) == 2.0
    assert plane.intersect_t(Ray([0.0, 0.0, 0.0], [0.0, 0.0, 0.5])) == 4.0
    assert plane.intersect_t(Ray([1.0, 1.0, 5.0], [1.0, 0.0, -1.0])) == 3.0
    # t is returned even behind the ray: the caller clips.
    assert plane.intersect_t(Ray([0.0, 0.0, 3.0], [0.0, 0.0, 1.0])) == -1.0
    oblique = Plane.through([1.0, 2.0, 3.0], [1.0, 1.0, 1.0])  # x + y + z = 6
    assert oblique.d == 6.0
    ray = Ray([0.0, 0.0, 0.0], [1.0, 2.0, 3.0])
    t = oblique.intersect_t(ray)
    assert t == 1.0 and oblique.phi(ray.at(t)) == 0.0
    line = Plane.line_through([0.0, 0.0], [2.0, 2.0])  # y = x
    assert line.intersect_t(Ray([2.0, 0.0], [-1.0, 1.0])) == pytest.approx(1.0)
    # -(<p0, n> - d) / <v, n> literally.
    p0, v, n, d = np.array([3.0, -1.0, 2.0]), np.array([0.5, 2.0, -1.0]), np.array([1.0, -2.0, 4.0]), 7.0
    expected = -(p0 @ n - d) / (v @ n)
    assert Plane(n, d).intersect_t(Ray(p0, v)) == pytest.approx(expected)


def test_plane_parallel_returns_none():
    plane = Plane([0.0, 0.0, 1.0], 2.0)
    assert plane.intersect_t(Ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0])) is None
    assert plane.intersect_t(Ray([0.0, 0.0, 2.0], [1.0, 1.0, 0.0])) is None  # inside the plane
    assert plane.intersect_t(Ray([0.0, 0.0, 0.0], [1.0, -1.0, -0.0])) is None
    line = Plane.line_through([0.0, 0.0], [1.0, 1.0])
    assert line.intersect_t(Ray([5.0, 0.0], [2.0, 2.0])) is None


def test_plane_line_through_right_side():
    # Walking from a to b, the right side has phi > 0.
    east = Plane.line_through([0.0, 0.0], [1.0, 0.0])
    assert east.phi([0.5, -1.0]) > 0 and east.phi([0.5, 1.0]) < 0 and east.phi([7.0, 0.0]) == 0
    north = Plane.line_through([0.0, 0.0], [0.0, 1.0])
    assert north.phi([1.0, 0.5]) > 0 and north.phi([-1.0, 0.5]) < 0
    diagonal = Plane.line_through([1.0, 1.0], [3.0, 2.0])
    heading = np.array([2.0, 1.0])
    right = np.array([1.0, 1.0]) + np.array([heading[1], -heading[0]])  # turn right
    left = np.array([1.0, 1.0]) - np.array([heading[1], -heading[0]])
    assert diagonal.phi(right) > 0 and diagonal.phi(left) < 0
    assert diagonal.phi([1.0, 1.0]) == 0 and diagonal.phi([3.0, 2.0]) == 0
    assert Plane.line_through([3.0, 2.0], [1.0, 1.0]).phi(right) < 0  # the other way round


def test_plane_validation():
    with pytest.raises(ValueError, match="zero vector"):
        Plane([0.0, 0.0], 1.0)
    with pytest.raises(ValueError, match="NaN or infinite"):
        Plane([math.nan, 1.0], 0.0)
    with pytest.raises(ValueError, match="coincide"):
        Plane.line_through([1.0, 1.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="2D"):
        Plane.line_through([0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
