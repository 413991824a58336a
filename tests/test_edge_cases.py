"""The edge cases of design.md, for every structure and every build variant.

Each test compares the structure's answer with an independent brute force
written here from the primitives' own ``intersect`` (:func:`brute_force`,
through :func:`strategies.assert_same_hit`) on a small hand-made scene and a fixed,
deterministic set of rays aimed at the awkward places: exact zeros, flat boxes,
box faces and corners, shared edges and vertices, split planes, cell
boundaries, and the extremes of scale.  Nothing here may hang: every call
must return (pytest would time out otherwise); there are no timing asserts.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import warnings
from functools import lru_cache
from typing import Callable, NamedTuple

import numpy as np
import pytest

from raycaster import Circle, EventKind, Polygon, Ray, Scene, Segment, Sphere, Triangle, build
from raycaster.structures import kinds, structure_class

from strategies import assert_same_hit, scale_of

#: One test item per structure; each runs every build variant of it (``structure_class(kind).variants``).
parametrize_structures = pytest.mark.parametrize("kind", kinds())

RNG_SEED = 20240611


# Helpers -------------------------------------------------------------------

def make_ray(origin, direction, t_min: float = 0.0, t_max: float = math.inf) -> Ray | None:
    try:
        return Ray(origin, direction, t_min=t_min, t_max=t_max)
    except ValueError:
        return None


def cap(rays: list[Ray | None], count: int, seed: int = RNG_SEED) -> list[Ray]:
    """At most ``count`` of ``rays`` (a fixed sample), the ``None``s left out."""
    rays = [r for r in rays if r is not None]
    if len(rays) <= count:
        return rays
    pick = np.random.default_rng(seed).choice(len(rays), count, replace=False)
    return [rays[i] for i in sorted(pick)]


def signed_axis_directions(dim: int) -> list[tuple[float, ...]]:
    """Every axis direction, with every sign of zero in the other components."""
    out = []
    for axis, sign in itertools.product(range(dim), (1.0, -1.0)):
        for zeros in itertools.product((0.0, -0.0), repeat=dim - 1):
            d = list(zeros)
            d.insert(axis, sign)
            out.append(tuple(d))
    return out


def diagonal_directions(dim: int) -> list[tuple[float, ...]]:
    dirs = [d for d in itertools.product((-1.0, 0.0, 1.0), repeat=dim) if any(d)]
    return dirs + [tuple([2.0, -1.0, 3.0][:dim]), tuple([-1.0, 3.0, -2.0][:dim])]


def aimed(origins, targets) -> list[Ray | None]:
    return [make_ray(o, np.subtract(t, o)) for o in origins for t in targets]


def corners(lo, hi) -> list[np.ndarray]:
    return [np.array(c) for c in itertools.product(*zip(lo, hi))]


def face_centres(lo, hi) -> list[np.ndarray]:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    centre, out = (lo + hi) / 2, []
    for axis in range(len(lo)):
        for value in (lo[axis], hi[axis]):
            p = centre.copy()
            p[axis] = value
            out.append(p)
    return out


class Answer(NamedTuple):
    """The oracle's answer to one ray: what :func:`strategies.assert_same_hit` reads of a hit."""

    t: float
    primitive: int
    label: str | None


def brute_force(scene: Scene, ray: Ray) -> Answer | None:
    """The closest hit by the primitives' own tests, ties to the smaller index.

    The oracle of every structure here, ``naive`` included: it asks each
    primitive's ``intersect`` and keeps the smallest ``t``; a later primitive
    at the same ``t`` does not replace an earlier one.  It shares no code with
    the structures (no ``Structure``, no ``Hit``, no ``closer``).
    """
    best: Answer | None = None
    for index, primitive in enumerate(scene.primitives):
        found = primitive.intersect(ray)
        if found is not None and (best is None or found.t < best.t):
            best = Answer(float(found.t), index, primitive.label)
    return best


@lru_cache(maxsize=None)
def oracle_answers(scene_name: str) -> tuple[Scene, tuple[Ray, ...], tuple[Answer | None, ...]]:
    """The named case's scene, its rays and the brute force's answer to each."""
    scene, rays = SCENES[scene_name]()
    return scene, tuple(rays), tuple(brute_force(scene, r) for r in rays)


_BUILT: dict[tuple[str, str, int], object] = {}


def built(kind: str, params: dict, scene: Scene):
    """``build(kind, scene, **params)``, once per scene object (scenes here are cached)."""
    key = (kind, repr(sorted(params.items())), id(scene))
    if key not in _BUILT:
        _BUILT[key] = (build(kind, scene, **params), scene)  # keep the scene alive with its id
    return _BUILT[key][0]


def variants(kind: str) -> tuple[dict, ...]:
    """Every build variant of the structure ``kind`` (its default first)."""
    return structure_class(kind).variants


def for_every_variant(kind: str, test: Callable[[dict], None]) -> None:
    """Run ``test(params)`` for every variant of ``kind`` and report every variant that fails.

    An assertion failing in one variant does not hide the others: the test
    fails once, listing each failing variant's first failure.  Any other
    exception is raised at once, with a note naming the variant.
    """
    failures = []
    for params in variants(kind):
        try:
            test(params)
        except AssertionError as failure:
            failures.append(f"{kind} {params}: {failure}")
        except Exception as error:
            error.add_note(f"in {kind} {params}")
            raise
    assert not failures, "\n".join(failures)


def same_hit(scene: Scene, scale: float, ray: Ray, got, want: Answer | None, where: Callable[[], str]) -> None:
    """:func:`strategies.assert_same_hit`, with a fast path for the usual case (a miss and a miss, or
    the same primitive at a close ``t``); ``where`` is only made for a message."""
    if want is None and got is None:
        return
    if want is not None and got is not None and got.primitive == want.primitive:
        tol = 1e-9 * scale * max(1.0, float(np.max(np.abs(ray.direction))))
        if math.isclose(got.t, want.t, rel_tol=1e-9, abs_tol=tol):
            return
    assert_same_hit(scene, ray, got, want, where())


def check(kind: str, scene_name: str, *, strict: bool = False, exact_ties: bool = False,
          must_hit: bool = False) -> None:
    """Every variant of the structure answers every ray of the named case like the brute force does.

    ``strict``: no floating-point exception or warning may happen (``1/0``,
    ``0 * inf``).  ``exact_ties``: on exact ties the smaller primitive index
    wins, as in the brute force.  ``must_hit``: every ray is known to hit something.
    """
    scene, rays, expected = oracle_answers(scene_name)
    if must_hit:
        gaps = [ray.to_dict() for ray, want in zip(rays, expected) if want is None]
        assert not gaps, f"the brute force has a gap on {scene_name}: {gaps[:3]}"
    scale = scale_of(scene)

    def one(params: dict) -> None:
        structure = built(kind, params, scene)
        with contextlib.ExitStack() as guard:
            if strict:
                guard.enter_context(np.errstate(all="raise"))
                guard.enter_context(warnings.catch_warnings())
                warnings.simplefilter("error")
            answers = [structure.intersect(ray) for ray in rays]
        for ray, got, want in zip(rays, answers, expected):
            def where() -> str:
                return f"on {scene_name}, ray {ray.to_dict()}"
            same_hit(scene, scale, ray, got, want, where)
            if exact_ties and want is not None:
                assert got.primitive == want.primitive, f"{where()}: tie went to {got.label}, not {want.label}"

    for_every_variant(kind, one)


# Scenes ----------------------------------------------------------------------

@lru_cache(maxsize=None)
def flat_scene_2d() -> Scene:
    """Axis-aligned segments (flat boxes), a rectangle and a circle, on the lattice."""
    return Scene([
        Segment((0, 0), (2, 0)), Segment((1, -1), (1, 1)), Segment((3, 0), (3, 2)),
        Segment((0, 2), (2, 2)), Polygon([(1.5, 1), (2.5, 1), (2.5, 1.5), (1.5, 1.5)]),
        Circle((0, 1), 0.5), Segment((-1, -1), (0, 0)),
    ])


@lru_cache(maxsize=None)
def flat_scene_3d() -> Scene:
    """Axis-aligned triangles (flat boxes), a tilted one and a sphere, on the lattice."""
    return Scene([
        Triangle((0, 0, 1), (2, 0, 1), (0, 2, 1)), Triangle((2, 0, 1), (2, 2, 1), (0, 2, 1)),
        Triangle((2, 0, 0), (2, 2, 0), (2, 0, 2)), Triangle((0, 0, 0), (1, 0, 0), (0, 0, 1)),
        Triangle((0, 0, 0), (1, 2, 3), (3, 1, 2)), Sphere((1, 1, -1), 0.5),
    ])


def lattice_origins(dim: int, values=(-1.0, 0.0, 0.5, 1.0, 2.0, 3.0)) -> list[tuple[float, ...]]:
    return list(itertools.product(values, repeat=dim))


def axis_parallel_2d():
    scene = flat_scene_2d()
    rays = [make_ray(o, d) for o in lattice_origins(2) for d in signed_axis_directions(2)]
    return scene, cap(rays, 100)


def axis_parallel_3d():
    scene = flat_scene_3d()
    rays = [make_ray(o, d) for o in lattice_origins(3, (-1.0, 0.0, 1.0, 2.0))
            for d in signed_axis_directions(3)]
    return scene, cap(rays, 120)


def flat_boxes_2d():
    scene = flat_scene_2d()
    targets = [(0.5, 0), (2, 0), (1, 0.5), (1, -1), (3, 1), (3, 2), (1, 2), (0, 2)]
    origins = [(-1.5, 0.25), (4, 3), (1.25, -2), (0.5, 3), (2.5, -0.5)]
    rays = aimed(origins, targets)
    rays += [make_ray((-2, y), (1, 0)) for y in (-1, 0, 1, 2)]     # along the flat boxes
    rays += [make_ray((x, -2), (0, 1)) for x in (0, 1, 2, 3)]
    return scene, cap(rays, 120)


def flat_boxes_3d():
    scene = flat_scene_3d()
    targets = [(0.5, 0.5, 1), (1, 1, 1), (2, 1, 1), (2, 0.5, 0.5), (0.5, 0, 0.25), (2, 2, 1), (0, 0, 1)]
    origins = [(-1, -1, 3), (4, 3, 2), (0.75, 0.25, -2), (3, -1, 0.5), (0.25, 3, 1)]
    rays = aimed(origins, targets)
    rays += [make_ray((-2, 1, z), (1, 0, 0)) for z in (0, 0.5, 1, 2)]   # along z = 1 and through x = 2
    rays += [make_ray((x, 0.5, -2), (0, -0.0, 1)) for x in (0, 1, 2)]
    return scene, cap(rays, 120)


def mixed_scene(dim: int) -> Scene:
    return flat_scene_2d() if dim == 2 else flat_scene_3d()


def node_boxes(dim: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Primitive boxes and the boxes/cells of every structure over the mixed scene."""
    scene = mixed_scene(dim)
    boxes = [(scene.primitive_bounds(i).lo, scene.primitive_bounds(i).hi) for i in range(len(scene))]
    boxes.append((scene.bounds.lo, scene.bounds.hi))
    for kind in kinds():
        for node in built(kind, {}, scene).nodes()[:40]:
            if node.bounds is not None and not node.bounds.is_empty and np.all(np.isfinite(node.bounds.lo)):
                boxes.append((node.bounds.lo, node.bounds.hi))
    return boxes


def origin_cases(dim: int, where: str):
    scene = mixed_scene(dim)
    origins = []
    for lo, hi in node_boxes(dim):
        if where == "inside":
            origins += [(lo + hi) / 2, lo + (hi - lo) / 4]
        elif where == "face":
            origins += face_centres(lo, hi)
        else:
            origins += corners(lo, hi)
    # Diagonal rays, and axis-parallel ones with signed zeros: those run exactly
    # along the box's faces, where a careless slab test computes 0 * inf.
    diagonal, axial = diagonal_directions(dim), signed_axis_directions(dim)
    rng = np.random.default_rng(RNG_SEED + dim)
    rays = [make_ray(o, dirs[i]) for o in origins for dirs in (diagonal, axial)
            for i in rng.choice(len(dirs), 2, replace=False)]
    return scene, cap(rays, 120)


def fan(dim: int) -> Scene:
    """Triangles (3D) or segments and polygons (2D) around a shared vertex at the origin."""
    if dim == 3:
        ring = [(1, 0, 0), (1, 1, 0), (0, 1, 0), (-1, 1, 0), (-1, 0, 0), (-1, -1, 0), (0, -1, 0), (1, -1, 0)]
        return Scene([Triangle((0, 0, 0), ring[i], ring[(i + 1) % 8]) for i in range(8)])
    ring = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)]
    # A closed polyline around the origin and wedges sharing edges at the origin.
    shapes = [Segment(ring[i], ring[(i + 1) % 8]) for i in range(8)]
    shapes += [Polygon([(0, 0), ring[i], ring[i + 1]]) for i in range(0, 8, 2)]
    return Scene(shapes)


def shared_edges(dim: int):
    scene = fan(dim)
    rays = []
    if dim == 3:
        ring = [np.array(p, float) for p in
                [(1, 0, 0), (1, 1, 0), (0, 1, 0), (-1, 1, 0), (-1, 0, 0), (-1, -1, 0), (0, -1, 0), (1, -1, 0)]]
        for v in ring:
            for u in (0.25, 1 / 3, 0.5, 0.7, 0.9):
                target = u * v  # on the shared edge from the centre to v
                for origin in ((0.0, 0.0, 2.0), (0.3, -0.2, 1.0), (-1.7, 0.4, -3.0), tuple(target + [0.1, 0.2, 0.5])):
                    rays.append(make_ray(origin, target - np.array(origin)))
    else:
        ring = [np.array(p, float) for p in [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)]]
        for i, v in enumerate(ring):
            w = ring[(i + 1) % 8]
            for u in (0.25, 1 / 3, 0.5, 0.7):
                for target in (u * v, v + u * (w - v)):  # on a wedge edge, on the polyline
                    for origin in ((3.0, 0.1), (-2.5, 2.0), (0.1, -3.3)):
                        rays.append(make_ray(origin, target - np.array(origin)))
    return scene, cap(rays, 100)


def shared_vertices(dim: int):
    scene = fan(dim)
    if dim == 3:
        vertices = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (-1, -1, 0)]
        origins = [(0, 0, 2), (0.3, -0.2, 1), (-1.7, 0.4, -3), (2.5, 2.5, 0.5), (0.1, 0.1, 0.1)]
    else:
        vertices = [(0, 0), (1, 0), (1, 1), (0, 1), (-1, -1), (0, -1)]
        origins = [(3, 0.1), (-2.5, 2), (0.1, -3.3), (0.25, 0.5), (5, 5)]
    rays = aimed(origins, vertices)
    return scene, cap(rays, 100)


def in_plane():
    # Rays inside the plane z = 0 of a patch of triangles: they miss those,
    # and hit the wall at x = 3 (or nothing).
    scene = Scene([Triangle((0, 0, 0), (2, 0, 0), (0, 2, 0)), Triangle((2, 0, 0), (2, 2, 0), (0, 2, 0)),
                   Triangle((3, -2, -1), (3, 3, -1), (3, 0, 2)), Triangle((0.5, 0.5, 0), (1, 0.5, 0), (0.5, 1, 0))])
    origins = [(-1, 1, 0), (0.5, 0.5, 0), (1, 1, 0), (0, 0, 0), (2, 2, 0), (-1, -1, 0), (1, -0.5, 0)]
    dirs = [(1, 0, 0), (1, 1, 0), (1, -0.0, 0.0), (-1, 0.5, 0), (0.0, 1, -0.0), (2, 1, 0), (1, 0.3, 0)]
    rays = [make_ray(o, d) for o in origins for d in dirs]
    rays += [make_ray((-1, 0.1 * k, 0), (1, 0, 0)) for k in range(-3, 25)]
    return scene, cap(rays, 100)


def parallel_to_plane():
    scene = Scene([Triangle((0, 0, 0), (2, 0, 0), (0, 2, 0)), Triangle((0, 0, 1), (2, 0, 1), (0, 2, 1)),
                   Triangle((0, 0, 2), (0, 2, 2), (2, 0, 2))])
    rays = [make_ray((x, y, z), d) for x, y, z in itertools.product((-1, 0.5, 1), (0.25, 1), (0.5, 1.5, 1))
            for d in [(1, 0, 0), (0, -1, 0), (1, 1, 0), (-1, -0.0, 0.0)]]
    rays += [make_ray((0.25, 0.25, z), (0, 0, -1)) for z in (3, 1.5, 0.5, 1, 2)]  # and across them
    return scene, cap(rays, 100)


def degenerate_triangles():
    # Zero-area ones are dropped by the scene; needles stay and must be found.
    scene = Scene([
        Triangle((0, 0, 0), (1, 1, 1), (2, 2, 2)),           # collinear: dropped
        Triangle((1, 0, 0), (1, 0, 0), (1, 2, 0)),           # repeated vertex: dropped
        Triangle((0, 0, 0), (4, 0, 0), (2, 1e-6, 0)),        # a needle
        Triangle((0, 1, 0), (0, 1, 4), (1e-7, 1, 2)),        # a needle, standing up
        Triangle((0, 0, 1), (3, 3, 1), (3, 3 + 1e-5, 1)),    # a long sliver
        Triangle((0, 0, 0), (1, 0, 0), (0, 1, 0)),           # an ordinary one, overlapping the needle
    ])
    assert len(scene.dropped) == 2
    targets = [(2, 0.5e-6, 0), (1, 0.25e-6, 0), (3.9, 0.01e-6, 0), (0.5e-7, 1, 2), (2, 2 + 1e-6, 1),
               (2, 1e-7, 0), (0.5, 0.25, 0)]
    origins = [(2, 0.5, 3), (-1, -1, -1), (0.5, 3, 1.5), (5, 5, 5), (1, -2, 0.5)]
    return scene, cap(aimed(origins, targets), 100)


def duplicates(dim: int):
    if dim == 2:
        seg = [(0, 0), (2, 1)]
        shapes = [Segment(*seg), Segment(*seg), Segment(seg[1], seg[0]),                 # duplicates, reversed
                  Segment((0, 0), (4, 2)),                                                 # coincident, longer
                  Circle((1, -1), 0.5), Circle((1, -1), 0.5),
                  Polygon([(3, 0), (4, 0), (4, 1)]), Polygon([(3, 0), (4, 0), (4, 1)])]
        targets = [(1, 0.5), (0, 0), (2, 1), (3, 1.5), (1, -0.5), (1.5, -1), (3.5, 0.25), (4, 0.5)]
        origins = [(0, 3), (3, -2), (-1, 1), (5, 5), (1, -1)]
    else:
        tri = [(0, 0, 0), (2, 0, 0), (0, 2, 0)]
        shapes = [Triangle(*tri), Triangle(*tri), Triangle(tri[1], tri[2], tri[0]),    # duplicates, rotated
                  Triangle((0, 0, 0), (4, 0, 0), (0, 4, 0)),                             # coplanar, overlapping
                  Sphere((1, 1, 2), 0.5), Sphere((1, 1, 2), 0.5)]
        targets = [(0.5, 0.5, 0), (1, 1, 0), (0, 0, 0), (2, 0, 0), (3, 0.5, 0), (1, 1, 2), (1, 1.5, 2)]
        origins = [(0.25, 0.25, 3), (3, -2, 1), (-1, 1, -1), (5, 5, 5), (1, 1, 2)]
    return Scene(shapes), cap(aimed(origins, targets), 100)


def identical(dim: int):
    if dim == 2:
        shapes = [Segment((0, 0), (1, 1)) for _ in range(12)]
        targets = [(0.5, 0.5), (0, 0), (1, 1), (0.25, 0.75)]
        origins = [(0, 1), (2, -1), (-1, -1), (0.5, 0.5)]
    else:
        shapes = [Triangle((0, 0, 0), (1, 0, 0), (0, 1, 0)) for _ in range(12)]
        targets = [(0.25, 0.25, 0), (0, 0, 0), (0.5, 0.5, 0), (1, 0, 0), (0.5, 0.6, 0)]
        origins = [(0.25, 0.25, 1), (2, -1, 3), (-1, -1, -1), (0.1, 0.1, 0)]
    return Scene(shapes), cap(aimed(origins, targets), 100)


def single(dim: int):
    if dim == 2:
        scenes = [Scene([Segment((0, 0), (1, 1))]), Scene([Circle((0, 0), 1)]),
                  Scene([Polygon([(0, 0), (1, 0), (0, 1)])]), Scene([Segment((0, 0), (0, 2))])]
        targets = [(0.5, 0.5), (0, 0), (1, 0), (0, 1), (0, 2), (2, 2)]
        origins = [(0, 1), (2, -1), (-1, -1), (0.25, 0.25), (0, -1)]
    else:
        scenes = [Scene([Triangle((0, 0, 0), (1, 0, 0), (0, 1, 0))]), Scene([Sphere((0, 0, 0), 1)]),
                  Scene([Triangle((0, 0, 0), (0, 1, 0), (0, 0, 1))])]
        targets = [(0.25, 0.25, 0), (0, 0, 0), (1, 0, 0), (0, 0.5, 0.5), (2, 2, 2)]
        origins = [(0.25, 0.25, 1), (2, -1, 3), (-1, -1, -1), (0.1, 0.1, 0.1), (-1, 0.2, 0.2)]
    return scenes, cap(aimed(origins, targets), 40)


def straddling(dim: int):
    # Long shapes crossing the middle of the scene, where k-d and BSP planes go.
    if dim == 2:
        shapes = [Segment((-4, 0), (4, 0.5)), Segment((0, -4), (0.25, 4)), Segment((-4, -4), (4, 4)),
                  Circle((0, 0), 1), Polygon([(-3, -1), (3, -1), (3, -0.5), (-3, -0.5)]),
                  Segment((-1, 2), (1, 2)), Segment((2, -3), (2, 3)), Circle((-2, 2), 0.5)]
        origins = [(-5, 0.1), (5, -2), (0.1, 5), (-0.5, -5), (0, 0), (3, 3)]
        targets = [(0, 0.25), (0.125, 0), (0, 0), (1, 1), (-2, -0.75), (2, 0), (0, 2), (-2, 1.5)]
    else:
        # Big triangles that cross the middle planes but not each other (crossing
        # triangles would make an octree with max_prims=1 subdivide to max_depth).
        shapes = [Triangle((-4, -4, 0), (4, -4, 0), (0, 1, 0)), Triangle((-4, -4, 0.5), (4, -4, 0.5), (0, 1, 0.5)),
                  Triangle((-4, 1.5, -3), (4, 1.5, -3), (0, 1.5, 4)),
                  Triangle((0.25, -4, -4), (0.25, 1, -4), (0.25, -1.5, -1)),
                  Sphere((2.5, -2.5, 2.5), 1), Triangle((-3, -3, 2), (-2, -3, 2), (-3, -2, 3))]
        origins = [(-5, 0.1, 0.2), (5, -2, 1), (0.1, 5, -1), (-0.5, -0.5, -5), (0, 0, 0), (3, 3, 3)]
        targets = [(0, 0, 0), (0.25, 0.25, 0.5), (0, 1.5, 0.2), (0.25, -1, -2), (2.5, -2.5, 2.5), (-2.75, -2.75, 2.25),
                   (0.25, 0, 0)]
    return Scene(shapes), cap(aimed(origins, targets), 100)


def cell_boundaries(dim: int):
    # Rays from the corners and faces of every cell/node toward other corners:
    # they start on a boundary and leave through corners.
    scene = mixed_scene(dim)
    boxes = node_boxes(dim)
    rng = np.random.default_rng(RNG_SEED + 7 * dim)
    rays = []
    for lo, hi in boxes:
        cs = corners(lo, hi)
        for i in rng.choice(len(cs), 2, replace=False):
            start = cs[i]
            rays.append(make_ray(start, cs[-1 - i] - start))       # the diagonal, out through a corner
            rays.append(make_ray(start, (cs[-1 - i] - start) * 3))
            other_lo, other_hi = boxes[rng.integers(len(boxes))]
            rays.append(make_ray(start, corners(other_lo, other_hi)[rng.integers(2 ** dim)] - start))
        f = face_centres(lo, hi)[rng.integers(2 * dim)]
        rays.append(make_ray(f, cs[rng.integers(len(cs))] - f))
    return scene, cap(rays, 120)


def scaled(dim: int, factor: float):
    base = mixed_scene(dim)
    shapes = []
    for p in base.primitives:
        if isinstance(p, Segment):
            shapes.append(Segment(p.a * factor, p.b * factor))
        elif isinstance(p, Circle):
            shapes.append(Circle(p.center * factor, p.radius * factor))
        elif isinstance(p, Polygon):
            shapes.append(Polygon(p.points * factor))
        elif isinstance(p, Triangle):
            shapes.append(Triangle(*(p.vertices * factor)))
        else:
            shapes.append(Sphere(p.center * factor, p.radius * factor))
    scene = Scene(shapes)
    _, base_rays = (axis_parallel_2d if dim == 2 else axis_parallel_3d)()
    _, aimed_rays = (flat_boxes_2d if dim == 2 else flat_boxes_3d)()
    rays = [make_ray(r.origin * factor, r.direction) for r in base_rays[::3]]
    rays += [make_ray(r.origin * factor, r.direction * factor) for r in aimed_rays[::2]]
    return scene, cap(rays, 100)


def t_intervals(dim: int):
    scene, rays = (flat_boxes_2d if dim == 2 else flat_boxes_3d)()
    out = []
    for ray in rays[::2]:
        hit = brute_force(scene, ray)
        if hit is None:
            out.append(make_ray(ray.origin, ray.direction, t_min=0.5, t_max=3.0))
            continue
        for t_min, t_max in ((0.0, hit.t), (0.0, hit.t * 0.999), (hit.t, math.inf), (hit.t * 1.001, math.inf),
                             (hit.t * 0.5, hit.t * 1.5)):
            if t_max > t_min:
                out.append(make_ray(ray.origin, ray.direction, t_min=t_min, t_max=t_max))
    return scene, cap(out, 100)


SCENES = {
    "axis-parallel-2d": axis_parallel_2d, "axis-parallel-3d": axis_parallel_3d,
    "flat-boxes-2d": flat_boxes_2d, "flat-boxes-3d": flat_boxes_3d,
    **{f"origin-{where}-{dim}d": (lambda w=where, d=dim: origin_cases(d, w))
       for where in ("inside", "face", "corner") for dim in (2, 3)},
    **{f"shared-edges-{d}d": (lambda d=d: shared_edges(d)) for d in (2, 3)},
    **{f"shared-vertices-{d}d": (lambda d=d: shared_vertices(d)) for d in (2, 3)},
    "in-plane": in_plane, "parallel-to-plane": parallel_to_plane,
    "degenerate-triangles": degenerate_triangles,
    **{f"duplicates-{d}d": (lambda d=d: duplicates(d)) for d in (2, 3)},
    **{f"identical-{d}d": (lambda d=d: identical(d)) for d in (2, 3)},
    **{f"straddling-{d}d": (lambda d=d: straddling(d)) for d in (2, 3)},
    **{f"cell-boundaries-{d}d": (lambda d=d: cell_boundaries(d)) for d in (2, 3)},
    **{f"huge-{d}d": (lambda d=d: scaled(d, 1e30)) for d in (2, 3)},
    **{f"tiny-{d}d": (lambda d=d: scaled(d, 1e-8)) for d in (2, 3)},
    **{f"t-interval-{d}d": (lambda d=d: t_intervals(d)) for d in (2, 3)},
}


# The edge cases ------------------------------------------------------------------

@parametrize_structures
def test_axis_parallel_rays_with_signed_zero_components(kind):
    # No 1/0, no 0 * inf = nan: any floating-point exception or warning fails.
    check(kind, "axis-parallel-2d", strict=True)
    check(kind, "axis-parallel-3d", strict=True)


@parametrize_structures
def test_flat_boxes(kind):
    # Axis-aligned segments (2D) and triangles (3D) have singular boxes.
    check(kind, "flat-boxes-2d")
    check(kind, "flat-boxes-3d")


#: Rays along the flat boxes of ``flat_scene_2d`` and what they hit, worked out by hand:
#: ``(origin, direction, t, primitive)``.  A ray running along a segment hits it
#: where it first touches it; at a shared end the smaller index wins.
ALONG_2D = [
    ((-2, -1), (1, 0), 1.0, 6),   # the end (-1, -1) of the diagonal segment, before segment 1's end
    ((-2, 0), (1, 0), 2.0, 0),    # along segment 0, from (0, 0): segments 0 and 6 meet there
    ((-2, 1), (1, 0), 1.5, 5),    # the circle's left side
    ((-2, 2), (1, 0), 2.0, 3),    # along segment 3, from (0, 2)
    ((0, -2), (0, 1), 2.0, 0),    # up through (0, 0): segments 0 and 6 again
    ((1, -2), (0, 1), 1.0, 1),    # along segment 1, from (1, -1)
    ((2, -2), (0, 1), 2.0, 0),    # the end (2, 0) of segment 0
    ((3, -2), (0, 1), 2.0, 2),    # along segment 2, from (3, 0)
]


@parametrize_structures
def test_rays_along_segments_hit_where_they_first_touch(kind):
    scene = flat_scene_2d()
    rays = [Ray(o, d) for o, d, _, _ in ALONG_2D]
    for ray, (_, _, t, primitive) in zip(rays, ALONG_2D):   # the oracle agrees with the hand-worked answer
        want = brute_force(scene, ray)
        assert want is not None and want.primitive == primitive and math.isclose(want.t, t), (ray, want)

    def one(params: dict) -> None:
        structure = built(kind, params, scene)
        for ray, (_, _, t, primitive) in zip(rays, ALONG_2D):
            hit = structure.intersect(ray)
            assert hit is not None and hit.primitive == primitive and math.isclose(hit.t, t, rel_tol=1e-12), (
                f"ray {ray.to_dict()}: {hit and (hit.label, hit.t)}, not {scene[primitive].label} at t = {t}")
            assert np.allclose(hit.point, ray.at(t))

    for_every_variant(kind, one)


@parametrize_structures
def test_origin_inside_a_box_or_cell(kind):
    check(kind, "origin-inside-2d", strict=True)
    check(kind, "origin-inside-3d", strict=True)


@parametrize_structures
def test_origin_on_a_face(kind):
    check(kind, "origin-face-2d", strict=True)
    check(kind, "origin-face-3d", strict=True)


@parametrize_structures
def test_origin_on_a_corner(kind):
    check(kind, "origin-corner-2d", strict=True)
    check(kind, "origin-corner-3d", strict=True)


def assert_aimed_at_a_surface(scene_name: str, exactly: bool) -> None:
    """Each ray of the case was aimed at a point on a primitive (``direction = target - origin``):
    the oracle finds a hit at ``t <= 1``, and at ``t = 1``, the target, when ``exactly``."""
    scene, rays, expected = oracle_answers(scene_name)
    for ray, want in zip(rays, expected):
        assert want is not None and want.t <= 1 + 1e-12, f"{scene_name}: ray {ray.to_dict()} found {want}"
        if exactly:
            assert math.isclose(want.t, 1.0, rel_tol=1e-12), f"{scene_name}: ray {ray.to_dict()} found {want}"


@parametrize_structures
def test_rays_through_shared_edges(kind):
    # Never a gap: the brute force and the structure both find a hit on every ray.
    check(kind, "shared-edges-2d", must_hit=True)
    check(kind, "shared-edges-3d", must_hit=True)
    assert_aimed_at_a_surface("shared-edges-2d", exactly=False)   # the polyline may come first
    assert_aimed_at_a_surface("shared-edges-3d", exactly=True)    # one plane: the target itself


@parametrize_structures
def test_rays_through_a_shared_vertex(kind):
    check(kind, "shared-vertices-2d", must_hit=True)
    check(kind, "shared-vertices-3d", must_hit=True)
    assert_aimed_at_a_surface("shared-vertices-2d", exactly=False)
    assert_aimed_at_a_surface("shared-vertices-3d", exactly=True)


@parametrize_structures
def test_rays_inside_a_triangles_plane(kind):
    check(kind, "in-plane")
    scene, rays, _ = oracle_answers("in-plane")

    def one(params: dict) -> None:
        structure = built(kind, params, scene)
        for ray in rays:
            hit = structure.intersect(ray)
            assert hit is None or hit.primitive == 2, f"in-plane ray {ray.to_dict()} hit {hit.label}"

    for_every_variant(kind, one)


@parametrize_structures
def test_rays_parallel_to_a_triangles_plane(kind):
    check(kind, "parallel-to-plane")


@parametrize_structures
def test_zero_area_and_needle_triangles(kind):
    check(kind, "degenerate-triangles")
    scene, rays, expected = oracle_answers("degenerate-triangles")
    assert sum(h is not None for h in expected) > len(rays) // 2  # the needles are really hit


@parametrize_structures
def test_duplicate_and_coincident_primitives(kind):
    # Exact duplicates tie exactly: the smaller index wins, as in the brute force.
    check(kind, "duplicates-2d", exact_ties=True)
    check(kind, "duplicates-3d", exact_ties=True)


@parametrize_structures
def test_all_primitives_identical(kind):
    check(kind, "identical-2d", exact_ties=True)
    check(kind, "identical-3d", exact_ties=True)
    for name in ("identical-2d", "identical-3d"):
        scene, _, expected = oracle_answers(name)
        assert all(h is None or h.primitive == 0 for h in expected)
        assert any(h is not None for h in expected)


@parametrize_structures
def test_primitives_straddling_split_planes(kind):
    check(kind, "straddling-2d")
    check(kind, "straddling-3d")


@parametrize_structures
def test_rays_starting_on_cell_boundaries_and_leaving_through_corners(kind):
    check(kind, "cell-boundaries-2d")
    check(kind, "cell-boundaries-3d")


@parametrize_structures
def test_empty_scene(kind):
    scene = Scene([])

    def one(params: dict) -> None:
        structure = build(kind, scene, **params)
        for dim in (2, 3):
            for ray in (Ray([0.0] * dim, [1.0] + [0.0] * (dim - 1)), Ray([1.0] * dim, [-1.0] * dim),
                        Ray([0.0] * dim, [-0.0] * (dim - 1) + [1.0])):
                assert structure.intersect(ray) is None
                trace = structure.trace(ray)
                assert trace.hit is None
                assert trace.events and trace.events[-1].kind is EventKind.DONE
                assert trace.events[-1].data.get("hit") is None

    for_every_variant(kind, one)


@parametrize_structures
def test_one_primitive(kind):
    cases = [(scene, rays, [brute_force(scene, r) for r in rays]) for scenes, rays in
             (single(2), single(3)) for scene in scenes]
    assert all(any(a is not None for a in answers) for _, _, answers in cases)   # each is hit by some ray

    def one(params: dict) -> None:
        for scene, rays, answers in cases:
            structure = build(kind, scene, **params)
            for ray, want in zip(rays, answers):
                assert_same_hit(scene, ray, structure.intersect(ray), want, f"on {scene.to_dict()}")
            trace = structure.trace(rays[0])
            assert trace.events[-1].kind is EventKind.DONE

    for_every_variant(kind, one)


@parametrize_structures
def test_huge_coordinates(kind):
    check(kind, "huge-2d")
    check(kind, "huge-3d")


@parametrize_structures
def test_tiny_coordinates(kind):
    check(kind, "tiny-2d")
    check(kind, "tiny-3d")


@parametrize_structures
def test_t_min_and_t_max_are_respected(kind):
    check(kind, "t-interval-2d")
    check(kind, "t-interval-3d")
    for name in ("t-interval-2d", "t-interval-3d"):
        scene, rays, expected = oracle_answers(name)
        for ray, hit in zip(rays, expected):
            assert hit is None or ray.t_min <= hit.t <= ray.t_max
        assert any(hit is not None for hit in expected) and any(hit is None for hit in expected)


@parametrize_structures
def test_ray_of_the_wrong_dimension_raises(kind):
    def one(params: dict) -> None:
        for scene, ray in ((flat_scene_3d(), Ray([0.0, 0.0], [1.0, 0.0])),
                           (flat_scene_2d(), Ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]))):
            structure = built(kind, params, scene)
            with pytest.raises(ValueError, match="cannot be cast"):
                structure.intersect(ray)

    for_every_variant(kind, one)
