"""Hypothesis scenes and rays for the differential tests.

Coordinates on the dyadic lattice k/4 make rays hit edges, corners and
axis-parallel cases exactly; random floats are the second layer.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st

from raycaster import Circle, Polygon, Ray, Scene, Segment, Sphere, Triangle

lattice = st.integers(-12, 12).map(lambda k: k / 4)
floats = st.floats(-3, 3, allow_nan=False, allow_infinity=False, width=64)


def points(dim: int, coord: st.SearchStrategy = lattice) -> st.SearchStrategy:
    return st.tuples(*[coord] * dim)


@st.composite
def shapes2d(draw: st.DrawFn, coord: st.SearchStrategy = lattice) -> object:
    kind = draw(st.sampled_from(["segment", "segment", "circle", "polygon"]))
    if kind == "segment":
        return Segment(draw(points(2, coord)), draw(points(2, coord)))
    if kind == "circle":
        return Circle(draw(points(2, coord)), draw(st.sampled_from([0.25, 0.5, 1.0])))
    # An axis-aligned rectangle or a triangle: convex by construction.
    x0, y0 = draw(points(2, coord))
    w, h = draw(st.sampled_from([0.25, 0.5, 1.0, 2.0])), draw(st.sampled_from([0.25, 0.5, 1.0]))
    if draw(st.booleans()):
        return Polygon([(x0, y0), (x0 + w, y0), (x0 + w, y0 + h), (x0, y0 + h)])
    return Polygon([(x0, y0), (x0 + w, y0), (x0, y0 + h)])


@st.composite
def mixed_shapes(draw: st.DrawFn, dim: int, coord: st.SearchStrategy = lattice,
                 sizes: tuple[float, ...] = (0.25, 0.5, 1.0)) -> object:
    """Segments, circles, rectangles and right triangles in 2D; triangles and
    (one in five) spheres in 3D; sizes from ``sizes``."""
    size = st.sampled_from(sizes)
    if dim == 3:
        if draw(st.integers(0, 4)) == 0:
            return Sphere(draw(points(3, coord)), draw(size))
        return Triangle(draw(points(3, coord)), draw(points(3, coord)), draw(points(3, coord)))
    kind = draw(st.sampled_from(["segment", "segment", "circle", "rectangle", "triangle"]))
    if kind == "segment":
        return Segment(draw(points(2, coord)), draw(points(2, coord)))
    if kind == "circle":
        return Circle(draw(points(2, coord)), draw(size))
    (x, y), w, h = draw(points(2, coord)), draw(size), draw(size)
    if kind == "rectangle":
        return Polygon([(x, y), (x + w, y), (x + w, y + h), (x, y + h)])
    return Polygon([(x, y), (x + w, y), (x, y + h)])


@st.composite
def shapes3d(draw: st.DrawFn, coord: st.SearchStrategy = lattice) -> object:
    if draw(st.integers(0, 5)) == 0:
        return Sphere(draw(points(3, coord)), draw(st.sampled_from([0.25, 0.5, 1.0])))
    return Triangle(draw(points(3, coord)), draw(points(3, coord)), draw(points(3, coord)))


@st.composite
def scenes(draw: st.DrawFn, dim: int, coord: st.SearchStrategy = lattice, max_size: int = 12) -> Scene:
    shape = shapes2d(coord) if dim == 2 else shapes3d(coord)
    return Scene(draw(st.lists(shape, min_size=0, max_size=max_size)))


@st.composite
def rays(draw: st.DrawFn, dim: int, coord: st.SearchStrategy = lattice) -> Ray:
    origin = draw(points(dim, coord))
    kind = draw(st.integers(0, 3))
    if kind == 0:  # axis-parallel, with exact zeros
        direction = [0.0] * dim
        direction[draw(st.integers(0, dim - 1))] = draw(st.sampled_from([-1.0, 1.0]))
    elif kind == 1:  # toward a lattice point (through corners and edges)
        target = draw(points(dim, coord))
        direction = [t - o for t, o in zip(target, origin)]
    else:
        direction = draw(points(dim, st.integers(-4, 4).map(float)))
    assume(any(d != 0 for d in direction))
    t_min = draw(st.sampled_from([0.0, 0.0, 0.5]))
    try:
        return Ray(origin, direction, t_min=t_min)
    except ValueError:  # a direction too small to square: Ray refuses it, as it should
        assume(False)
        raise


def scale_of(scene: Scene) -> float:
    return max(1.0, scene.scale())


def assert_same_hit(scene: Scene, ray: Ray, got, expected, where: str = "") -> None:
    """The structure's hit equals naive's: same t within tolerance, and the
    same primitive unless the two are a true tie on this ray."""
    tol = 1e-9 * scale_of(scene) * max(1.0, float(np.max(np.abs(ray.direction))))
    if expected is None:
        assert got is None, f"{where}: expected a miss, got {got.label} at t={got.t}"
        return
    assert got is not None, f"{where}: expected {expected.label} at t={expected.t}, got a miss"
    assert math.isclose(got.t, expected.t, rel_tol=1e-9, abs_tol=tol), (
        f"{where}: t={got.t} ({got.label}) but naive has t={expected.t} ({expected.label})")
    if got.primitive != expected.primitive:
        own = scene[got.primitive].intersect(ray)
        assert own is not None and math.isclose(own.t, expected.t, rel_tol=1e-9, abs_tol=tol), (
            f"{where}: {got.label} instead of {expected.label}, not a tie")
