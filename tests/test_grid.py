"""The uniform grid: same closest hit as naive, cells listed right, a DDA walk that is exact."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from raycaster import Circle, EventKind, Polygon, Ray, Scene, Segment, Sphere, Trace, Triangle, build
from raycaster.events import Counters
from raycaster.structures.grid import Grid

from strategies import mixed_shapes, points

VARIANTS = Grid.variants
SETTINGS = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# Scenes and rays -----------------------------------------------------------

lattice = st.integers(-8, 8).map(lambda k: k / 4)
wide_lattice = st.integers(-12, 12).map(lambda k: k / 4)
floats = st.integers(-3_000_000, 3_000_000).map(lambda k: k / 1e6)


def shapes(dim: int, coord: st.SearchStrategy = lattice) -> st.SearchStrategy:
    return mixed_shapes(dim, coord, sizes=(0.25, 0.5, 1.0, 2.0))


def scenes(dim: int, coord: st.SearchStrategy = lattice, max_size: int = 8) -> st.SearchStrategy:
    return st.lists(shapes(dim, coord), min_size=0, max_size=max_size).map(Scene)


@st.composite
def rays(draw: st.DrawFn, dim: int, coord: st.SearchStrategy = wide_lattice) -> Ray:
    origin = draw(points(dim, coord))
    kind = draw(st.integers(0, 2))
    if kind == 0:  # axis-parallel: exact zeros
        direction = [0.0] * dim
        direction[draw(st.integers(0, dim - 1))] = draw(st.sampled_from([-1.0, 1.0, 0.5]))
    elif kind == 1:  # toward a lattice point: through edges and corners
        direction = [t - o for t, o in zip(draw(points(dim, coord)), origin)]
    else:
        direction = list(draw(points(dim, st.integers(-2, 2).map(float))))
    assume(any(d != 0 for d in direction))
    t_min = draw(st.sampled_from([0.0, 0.0, 0.5]))
    t_max = draw(st.sampled_from([math.inf, math.inf, 2.0]))
    return Ray(origin, direction, t_min, t_max)


# Checks ---------------------------------------------------------------------

def assert_same_hit(scene: Scene, ray: Ray, got, want, where: str = "") -> None:
    """Both miss, or the same t (1e-9 of the scene's size) on the same primitive or a true tie."""
    tol = 1e-9 * scene.scale()
    if want is None:
        assert got is None, f"{where}: expected a miss, got {got.label} at t = {got.t}"
        return
    assert got is not None, f"{where}: expected {want.label} at t = {want.t}, got a miss"
    assert abs(got.t - want.t) <= tol, f"{where}: t = {got.t} ({got.label}), naive t = {want.t} ({want.label})"
    if got.primitive != want.primitive:
        own = scene[got.primitive].intersect(ray)
        assert own is not None and abs(own.t - want.t) <= tol, f"{where}: {got.label} is no tie of {want.label}"


def check_trace(grid: Grid, ray: Ray, hit) -> None:
    """The invariants of a grid trace: the walk visits neighbouring cells closest to
    furthest, covers the ray without gaps, tests each primitive at most once."""
    trace = grid.trace(ray)
    events = trace.events
    assert events[-1].kind is EventKind.DONE
    assert (trace.hit is None) == (hit is None)
    if hit is not None:
        assert trace.hit.key() == hit.key() and events[-1].data["hit"]["primitive"] == hit.primitive
    assert trace.counters == Counters.of_events(events)
    bests = [e.best[0] for e in events if e.best is not None]
    assert all(b <= a for a, b in zip(bests, bests[1:])), "the best t went up"
    visits = [e for e in events if e.kind is EventKind.CELL_VISIT]
    tol = 1e-9 * grid.scene.scale()
    for visit in visits:
        t0, t1 = visit.t_range
        assert t0 <= t1
        assert visit.node == grid.node_id(visit.cell)
        assert all(0 <= i < n for i, n in zip(visit.cell, grid.resolution))
        mid = ray.at((t0 + t1) / 2) if math.isfinite(t1) else ray.at(t0)
        assert grid.cell_bounds(visit.cell).padded(tol).contains(mid), f"{visit.cell} not on the ray"
    for a, b in zip(visits, visits[1:]):
        assert sum(abs(i - j) for i, j in zip(a.cell, b.cell)) == 1, f"{a.cell} -> {b.cell} is no step"
        assert b.t_range[0] == a.t_range[1], "the walk left a gap"
    tests = [e for e in events if e.kind is EventKind.PRIM_TEST]
    assert len({e.primitive for e in tests}) == len(tests), "the mailbox let a primitive be tested twice"
    for test in tests:
        assert test.primitive in grid.cells[test.cell]
    # Every cell the walk went through (with positive length) was visited.
    if visits:
        t_start, t_end = visits[0].t_range[0], visits[-1].t_range[1]
        if math.isfinite(t_end) and t_end > t_start:
            seen = {v.cell for v in visits}
            for t in np.linspace(t_start, t_end, 41)[1:-1]:
                p = ray.at(t)
                assert grid.cell_of(p) in seen or any(
                    grid.cell_bounds(c).padded(tol).contains(p) for c in seen), f"skipped the cell at t = {t}"


def check_scene(scene: Scene, ray_list: list[Ray], variants=VARIANTS, traces: bool = True) -> None:
    naive = build("naive", scene)
    for params in variants:
        grid = build("grid", scene, **params)
        for ray in ray_list:
            want = naive.intersect(ray)
            got = grid.intersect(ray)
            assert_same_hit(scene, ray, got, want, f"grid {params} res {grid.resolution}")
            if traces:
                check_trace(grid, ray, got)


# Differential tests -----------------------------------------------------------

@pytest.mark.parametrize("dim", [2, 3])
@SETTINGS
@given(data=st.data())
def test_lattice_scenes_match_naive(dim: int, data: st.DataObject) -> None:
    check_scene(data.draw(scenes(dim)), data.draw(st.lists(rays(dim), min_size=1, max_size=3)))


@pytest.mark.parametrize("dim", [2, 3])
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_float_scenes_match_naive(dim: int, data: st.DataObject) -> None:
    check_scene(data.draw(scenes(dim, floats)), data.draw(st.lists(rays(dim, floats), min_size=1, max_size=3)))


@pytest.mark.parametrize("factor", [1e30, 1e-8])
@pytest.mark.parametrize("dim", [2, 3])
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_huge_and_tiny_scenes_match_naive(factor: float, dim: int, data: st.DataObject) -> None:
    scene = Scene([_scaled(p, factor) for p in data.draw(scenes(dim)).primitives])
    ray_list = [Ray(r.origin * factor, r.direction, r.t_min * factor, r.t_max * factor)
                for r in data.draw(st.lists(rays(dim), min_size=1, max_size=3))]
    check_scene(scene, ray_list)


def _scaled(p, f: float):
    if isinstance(p, Segment):
        return Segment(p.a * f, p.b * f)
    if isinstance(p, (Circle, Sphere)):
        return type(p)(p.center * f, p.radius * f)
    if isinstance(p, Polygon):
        return Polygon(p.points * f)
    return Triangle(*(p.vertices * f))


def _frame(dim: int, size: float = 4.0) -> list:
    """Two tiny primitives pinning the scene bounds to [0, size]^dim."""
    if dim == 2:
        return [Segment((0, 0), (0.25, 0)), Segment((size, size), (size - 0.25, size))]
    o, s = np.zeros(3), np.full(3, size)
    return [Triangle(o, o + [0.25, 0, 0], o + [0, 0.25, 0]), Triangle(s, s - [0.25, 0, 0], s - [0, 0.25, 0])]


@pytest.mark.parametrize("dim", [2, 3])
@settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_rays_along_grid_lines_and_through_corners(dim: int, data: st.DataObject) -> None:
    """Primitives with corners on grid corners, rays from grid corners through grid corners:
    every ray starts on a cell boundary and crosses corners and faces exactly."""
    frame = build("grid", Scene(_frame(dim)), resolution=4)

    def corner(k: st.SearchStrategy = st.integers(1, 3)) -> np.ndarray:
        return np.array([frame._plane(a, data.draw(k)) for a in range(dim)])

    extra = []
    for _ in range(data.draw(st.integers(1, 5))):
        extra.append(Segment(corner(), corner()) if dim == 2 else Triangle(corner(), corner(), corner()))
    scene = Scene(_frame(dim) + extra)
    grid = build("grid", scene, resolution=4)
    assert np.array_equal(grid.box.lo, frame.box.lo) and np.array_equal(grid.cell_size, frame.cell_size)
    ray_list = []
    for _ in range(3):
        steps = data.draw(st.lists(st.integers(-2, 2), min_size=dim, max_size=dim))
        assume(any(steps))
        ray_list.append(Ray(corner(st.integers(0, 4)), np.array(steps, dtype=float) * grid.cell_size))
    check_scene(scene, ray_list, variants=[{"resolution": 4}, {"resolution": (4, 2, 1)}])


# The cells --------------------------------------------------------------------

def test_a_segment_is_listed_in_exactly_the_cells_it_crosses() -> None:
    scene = Scene(_frame(2, 3.0) + [Segment((0.5, 0.5), (2.5, 1.5), label="C")])
    grid = build("grid", scene, resolution=3)
    c = scene.index_of("C")
    assert grid.resolution == (3, 3)
    assert sorted(i for i, prims in grid.cells.items() if c in prims) == [(0, 0), (1, 0), (1, 1), (2, 1)]
    nodes = grid.nodes()
    assert len(nodes) == 9 and [n.id for n in nodes] == list(range(9))
    assert nodes[grid.node_id((1, 0))].name == "(1, 0)" and c in nodes[grid.node_id((1, 0))].primitives
    assert grid.node_id((1, 0)) == 3  # row-major
    assert all(n.depth == 0 and n.children == () and n.parent is None for n in nodes)
    assert grid.cell_of((2.5, 1.5)) == (2, 1) and grid.cell_of((-5, 99)) == (0, 2)
    box = grid.cell_bounds((2, 1))
    assert box.contains((2.5, 1.5)) and not box.contains((1.5, 1.5))


@pytest.mark.parametrize("dim", [2, 3])
@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_cells_hold_exactly_the_overlapping_primitives(dim: int, data: st.DataObject) -> None:
    scene = data.draw(scenes(dim, st.one_of(lattice, floats)))
    for params in VARIANTS:
        grid = build("grid", scene, **params)
        assert len(grid.cells) == math.prod(grid.resolution) == len(grid.nodes())
        for index, prims in grid.cells.items():
            box = grid.cell_bounds(index).padded(grid.pad)
            assert prims == [i for i in range(len(scene)) if scene[i].overlaps_box(box)], index
        for i in range(len(scene)):  # nothing lies outside the grid
            bounds = scene.primitive_bounds(i)
            assert np.all(grid.box.lo < bounds.lo) and np.all(bounds.hi < grid.box.hi)


def test_heuristic_resolution() -> None:
    rng = np.random.default_rng(1)
    segments = [Segment(p, p + rng.uniform(-0.1, 0.1, 2)) for p in rng.uniform(0, [4, 1], (50, 2))]
    grid = build("grid", Scene(segments))
    nx, ny = grid.resolution
    assert 0.5 * 100 <= nx * ny <= 4 * 50 + 64 and 3 <= nx / ny <= 5  # about 2N cells, near-square
    assert math.prod(build("grid", Scene(segments), density=0.5).resolution) < nx * ny
    assert math.prod(build("grid", Scene(segments), density=1e6).resolution) <= 4 * 50 + 64
    flat = build("grid", Scene([Segment((i, 0), (i + 0.5, 0)) for i in range(10)]))
    assert flat.resolution[1] == 1 and 10 <= flat.resolution[0] <= 30 and flat.cell_size[1] > 0
    flat3 = build("grid", Scene([Triangle((i, 0, 0), (i + 1, 0, 0), (i, 1, 0)) for i in range(8)]))
    assert flat3.resolution[2] == 1 and flat3.cell_size[2] > 0
    assert build("grid", Scene([Circle((0, 0), 1)])).resolution == (1, 1)
    assert build("grid", Scene([])).resolution == (1, 1, 1)
    assert build("grid", Scene(segments), resolution=(5, 2, 3)).resolution == (5, 2)


@pytest.mark.parametrize("params", [{"resolution": 0}, {"resolution": -1}, {"resolution": 1.5},
                                    {"resolution": True}, {"resolution": "3"}, {"resolution": (2,)},
                                    {"resolution": (2, 0)}, {"resolution": 300},
                                    {"resolution": (256, 256, 256)}, {"density": 0}, {"density": -1.0},
                                    {"density": math.nan}, {"density": math.inf}, {"density": "2"},
                                    {"cells": 3}])
def test_bad_parameters_are_rejected(params: dict) -> None:
    scene = Scene([Triangle((0, 0, 0), (1, 0, 0), (0, 1, 1))])
    with pytest.raises(ValueError, match=next(iter(params))):
        build("grid", scene, **params)
    assert build("grid", Scene([Segment((0, 0), (1, 1))]), resolution=(256, 1)).resolution == (256, 1)


# The walk -----------------------------------------------------------------------

def test_a_hit_beyond_the_current_cell_does_not_end_the_walk() -> None:
    """P spans cells (0, 0) and (1, 0) and is hit in (1, 0); Q, only in (1, 0), is nearer."""
    scene = Scene(_frame(2, 3.0) + [Segment((0.2, 0.9), (1.9, 0.1), label="P"),
                                    Segment((1.02, 0.3), (1.02, 0.7), label="Q")])
    grid = build("grid", scene, resolution=3)
    p, q = scene.index_of("P"), scene.index_of("Q")
    assert grid.cells[(0, 0)].count(p) and not grid.cells[(0, 0)].count(q) and q in grid.cells[(1, 0)]
    ray = Ray((0.5, 0.5), (1, 0))
    trace = grid.trace(ray)
    assert trace.hit.label == "Q" and trace.hit.key() == build("naive", scene).intersect(ray).key()
    assert trace.narration[1:] == [   # [0]: the setup frame
        "Visit cell (0, 0): shapes A, P", "Test shape A: missed", "Test shape P: hit at t = 0.55",
        "P hit at t = 0.55, beyond this cell: keep walking",
        "Visit cell (1, 0): shapes P, Q (P already tested)", "Test shape Q: hit at t = 0.52",
        "Q is the closest so far (t = 0.52)", "Hit Q lies inside cell (1, 0). Done!"]
    assert trace.counters.primitive_tests == 3 and trace.counters.cell_visits == 2
    assert [e.line for e in trace.events[1:]] == [13, 18, 18, 19, 13, 18, 19, 21]
    assert all(grid.pseudocode[e.line - 1].strip() for e in trace.events[1:])


def test_a_ray_starting_on_a_cell_boundary() -> None:
    scene = Scene(_frame(2, 3.0) + [Circle((0.5, 0.5), 0.25, label="L"), Circle((1.5, 0.5), 0.25, label="R")])
    grid = build("grid", scene, resolution=3)
    x = grid._plane(0, 1)  # the boundary between columns 0 and 1
    for direction, first, label in [((-1, 0), (0, 0), "L"), ((1, 0), (1, 0), "R")]:
        ray = Ray((x, 0.5), direction)
        trace = grid.trace(ray)
        assert trace.events[1].cell == first and trace.hit.label == label  # events[0]: the setup frame
        assert trace.hit.key() == build("naive", scene).intersect(ray).key()
    # On the boundary between rows too: a corner, heading into the diagonal cell.
    corner = (grid._plane(0, 1), grid._plane(1, 1))
    trace = grid.trace(Ray(corner, (-1, -1)))
    assert trace.events[1].cell == (0, 0) and trace.hit.label == "L"
    # Along a boundary plane: the upper cell is walked, hits on the plane are found.
    wall = Scene(_frame(2, 3.0) + [Segment((x, 2.0), (x + 0.5, 2.0), label="W")])
    ray = Ray((x, 0.25), (0, 1))
    assert build("grid", wall, resolution=3).intersect(ray).label == "W"


@pytest.mark.parametrize("dim", [2, 3])
def test_a_ray_leaving_through_a_corner(dim: int) -> None:
    """A diagonal ray through a grid corner; the only shape touches that corner."""
    frame = build("grid", Scene(_frame(dim, 3.0)), resolution=3)
    c = np.array([frame._plane(a, 1) for a in range(dim)])
    if dim == 2:
        touching = Segment(c, c + [0.5, -0.5], label="T")  # in cell (1, 0), touches the corner
    else:
        touching = Triangle(c, c + [0.5, -0.5, 0], c + [0.5, 0, -0.5], label="T")
    scene = Scene(_frame(dim, 3.0) + [touching])
    grid = build("grid", scene, resolution=3)
    ray = Ray(c - 0.5 * grid.cell_size, grid.cell_size)
    got, want = grid.intersect(ray), build("naive", scene).intersect(ray)
    assert want is not None and want.label == "T"
    assert_same_hit(scene, ray, got, want)
    check_trace(grid, ray, got)
    # Leaving the grid through its corner (3, 0[, 0]): no hit, and the walk ends there.
    away = np.array([1.0] + [-1.0] * (dim - 1))
    start = np.array([frame._plane(a, 2 if a == 0 else 0) for a in range(dim)]) + 0.5 * grid.cell_size
    trace = grid.trace(Ray(start, away * grid.cell_size))
    assert trace.hit is None and trace.events[-1].narration == "The ray leaves the grid. No intersection!"
    assert [e.cell for e in trace.events[1:-1]] == [(2,) + (0,) * (dim - 1)]


def test_trace_round_trips_and_nodes_draw() -> None:
    scene = Scene(_frame(2, 3.0) + [Circle((1.5, 1.5), 0.5, label="C")])
    grid = build("grid", scene, resolution=(3, 2))
    trace = grid.trace(Ray((0.2, 0.2), (1, 0.9)))
    assert trace.hit.label == "C"
    again = Trace.from_json(trace.to_json())
    assert again.narration == trace.narration
    visit = trace.events[1]
    assert visit.kind is EventKind.CELL_VISIT and visit.data["primitives"] == grid.cells[visit.cell]
    stats = grid.stats()
    assert stats["nodes"] == 6 == stats["leaves"] and stats["depth"] == 0
    for node in grid.nodes():
        assert node.bounds.lo.tolist() == grid.cell_bounds(tuple(map(int, node.name[1:-1].split(", ")))).lo.tolist()


def test_nearly_collinear_ray_misses_the_segment() -> None:
    scene = Scene([Segment((0.1, 0.3), (1.2000000000000002, 0.6))])
    ray = Ray((-2.1, -0.3), (-1.1, -0.3))  # on the segment's line, heading away from it
    assert build("grid", scene).intersect(ray) is None
    assert build("naive", scene).intersect(ray) is None


def test_edge_cases() -> None:
    empty = build("grid", Scene([]))
    assert empty.intersect(Ray((0, 0), (1, 0))) is None and empty.intersect(Ray((0, 0, 0), (0, 0, 1))) is None
    assert empty.trace(Ray((0, 0), (1, 0))).narration[1:] == ["The scene is empty. No intersection!"]
    one = Scene([Sphere((0, 0, 0), 1)])
    check_scene(one, [Ray((0, 0, -5), (0, 0, 1)), Ray((0, 0, 0), (1, 0, 0)), Ray((0, 0, 5), (0, 0, 1))])
    same = Scene([Segment((0, 0), (1, 1)) for _ in range(5)])
    assert build("grid", same).intersect(Ray((0, 1), (1, -1))).primitive == 0
    check_scene(same, [Ray((0, 1), (1, -1)), Ray((-1, -1), (1, 1)), Ray((0.5, 0.5), (0, 1))])
    scene = Scene([Circle((0, 0), 1), Circle((3, 0), 1)])
    grid = build("grid", scene)
    assert grid.trace(Ray((0, 5), (1, 0))).narration[1:] == ["The ray misses the grid. No intersection!"]
    assert grid.intersect(Ray((5, 0), (1, 0))) is None  # outside, heading away
    assert grid.intersect(Ray((-3, 0), (1, 0), t_max=1.5)) is None  # ends before the first circle
    assert grid.intersect(Ray((-3, 0), (1, 0), t_min=4.5)).label == "B"  # starts past the first
    assert grid.intersect(Ray((0, 0), (1, 0))).t == 1.0  # from inside a circle
    with pytest.raises(ValueError):
        grid.intersect(Ray((0, 0, 0), (1, 0, 0)))


def test_no_recorder_and_recorder_agree_on_a_big_scene() -> None:
    rng = np.random.default_rng(3)
    centers = rng.uniform(-1, 1, (10_000, 1, 3))
    triangles = centers + rng.normal(scale=0.02, size=(10_000, 3, 3))
    scene = Scene.from_triangles(triangles)
    grid = build("grid", scene)   # its build time is measured by `rayviz bench`, not here
    naive = build("naive", scene)
    for ray in [Ray((-2, 0.1, 0.2), (1, 0, 0)), Ray((0, 0, 0), (0.3, -1, 0.5)), Ray((2, 2, 2), (-1, -1, -1))]:
        hit = grid.intersect(ray)
        assert_same_hit(scene, ray, hit, naive.intersect(ray))
        trace = grid.trace(ray)
        assert (trace.hit and trace.hit.key()) == (hit and hit.key())
        assert trace.counters.primitive_tests < 200


# What the viewer reads, made from the arrays ------------------------------------------------


def generic_views(grid: Grid) -> dict:
    """What :class:`Structure`'s own code computes node by node from ``nodes()`` (the oracle)."""
    from raycaster.structures.base import Structure

    return {name: getattr(Structure, name).func(grid) for name in ("node_boxes", "node_depths", "root_ids",
                                                                    "node_names", "node_leaves")} | \
        {"preorder": Structure.preorder.func(grid), "stats": Structure.stats(grid), "sah": Structure.sah_cost(grid)}


@pytest.mark.parametrize("dim", [2, 3])
@settings(max_examples=30, deadline=None)
@given(data=st.data())
def test_the_viewers_reads_equal_the_node_by_node_ones(dim: int, data: st.DataObject) -> None:
    scene = data.draw(scenes(dim, st.one_of(lattice, floats)))
    grid = build("grid", scene, **data.draw(st.sampled_from([*VARIANTS, {"resolution": 7}])))
    want = generic_views(grid)
    assert dict(grid.node_boxes) == want["node_boxes"] and list(grid.node_boxes) == list(want["node_boxes"])
    assert all(type(v) is float for lo, hi, _ in grid.node_boxes.values() for v in lo + hi)
    assert np.array_equal(grid.node_has_box, np.isin(np.arange(len(grid.cells)), list(want["node_boxes"])))
    assert np.array_equal(grid.node_depths, want["node_depths"]) and grid.root_ids == want["root_ids"]
    assert grid.node_names == want["node_names"] and np.array_equal(grid.node_leaves, want["node_leaves"])
    for field in ("position", "size", "prim_start", "prims"):
        assert np.array_equal(getattr(grid.preorder, field), getattr(want["preorder"], field)), field
    assert grid.stats() == want["stats"] and grid.summary == want["stats"] and grid.sah_cost() == want["sah"]


def test_cells_and_nodes_are_views_of_the_arrays() -> None:
    """``cells`` reads like the dict it was; ``nodes()`` and ``node_list`` make each view when read."""
    scene = Scene([Segment((0, 0), (1, 1)), Circle((1.5, 0.5), 0.25)])
    grid = build("grid", scene, resolution=(3, 2))
    assert list(grid.cells) == [(i, j) for i in range(3) for j in range(2)] and len(grid.cells) == 6
    assert dict(grid.cells) == {(0, 0): [0], (0, 1): [0], (1, 0): [], (1, 1): [0], (2, 0): [1], (2, 1): [1]}
    assert grid.cells[(np.int64(1), 0)] == [] and grid.cells[[2, 1]] == [1]
    for bad in [(3, 0), (0, -1), (0,), (0, 0, 0), "ab", (0.5, 0), 7]:
        with pytest.raises(KeyError):
            grid.cells[bad]  # type: ignore[index]
    assert (3, 0) not in grid.cells and (1, 1) in grid.cells
    grid.cells[(0, 0)].append(1)                          # a list read is the reader's own
    assert grid.cells[(0, 0)] == [0]
    nodes = grid.nodes()
    assert len(nodes) == 6 and nodes[-1].name == "(2, 1)" and [n.id for n in nodes] == list(range(6))
    assert [grid.cell_index(n.id) for n in nodes] == list(grid.cells)
    assert all(grid.node_id(grid.cell_index(i)) == i for i in range(6))
    assert grid.node_list[4].primitives == (1,) and grid.node_list[3].primitives == (0,) and len(grid.node_list) == 6
    assert grid.node_list[4] is grid.node_list[-2] and nodes[4] is not nodes[4]   # node_list keeps what it made
    assert [n.name for n in grid.node_list[1:3]] == ["(0, 1)", "(1, 0)"]
    assert list(grid.node_list) == list(grid.node_list)
    with pytest.raises(IndexError):
        grid.node_list[-7]
    with pytest.raises(IndexError):
        nodes[6]
    with pytest.raises(KeyError):
        grid.node_boxes[6]
