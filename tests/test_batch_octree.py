"""The compiled octree traversal answers and counts exactly like the reference, ray for ray.

Every build variant, on meshes, random triangle soups and flat scenes, with
rays along the axes, from inside the scene, from cell corners and midplanes,
through vertices and edges, with finite ``t_max``, and misses: the very same
``t``, primitive and counters (node visits, box tests, primitive tests, early
exits) as ``octree.intersect(ray, CountingRecorder())``.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given
from hypothesis import strategies as st

from raycaster import Scene, Sphere, Triangle, build, meshes
from raycaster.structures import structure_class

from strategies import floats, lattice, rays, scenes
from test_batch_grid import (MESHES, SOUPS, assert_equals_reference, ids, mesh_rays, plane_rays, ray_batches,
                             trace, triangle_soups)

VARIANTS = structure_class("octree").variants + ({"max_depth": 0},)
IDS = ids(VARIANTS)


@pytest.fixture(scope="module", params=sorted(MESHES))
def mesh_case(request: pytest.FixtureRequest) -> tuple[str, trimesh.Trimesh, Scene]:
    mesh = MESHES[request.param]()
    return request.param, mesh, Scene.from_trimesh(mesh)


@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
def test_meshes_match_reference(params: dict, mesh_case: tuple[str, trimesh.Trimesh, Scene]) -> None:
    name, mesh, scene = mesh_case
    tree = build("octree", scene, **params)
    result = trace(tree, mesh_rays(mesh, 30, seed=len(name)))
    assert (result.primitive >= 0).any() and (result.primitive < 0).any()
    assert result.early_exits.any() == (tree.max_depth > 0) and not result.cell_visits.any()


@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
def test_rays_from_cell_corners_and_midplanes(params: dict) -> None:
    """Origins on the corners, face centres and centres of cells (a centre is
    where the children meet), heading along and across the splitting planes."""
    tree = build("octree", Scene.from_trimesh(meshes.icosphere(1)), **params)
    rng = np.random.default_rng(11)
    nodes = tree.nodes()
    cells = [nodes[k].bounds for k in rng.integers(0, len(nodes), 150)]
    pick = rng.integers(0, 3, (150, 3))                     # per axis: the cell's low side, middle or high side
    corners = np.array([np.choose(p, [c.lo, (c.lo + c.hi) / 2, c.hi]) for p, c in zip(pick, cells)])
    trace(tree, plane_rays(corners, rng))


@pytest.mark.parametrize("coord", ["lattice", "floats"])
@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
@SOUPS
@given(data=st.data())
def test_triangle_soups_match_reference(params: dict, coord: str, data: st.DataObject) -> None:
    """Dyadic coordinates (rays through edges and corners, axis-parallel, exact ties), then random floats."""
    values = lattice if coord == "lattice" else floats
    tree = build("octree", data.draw(triangle_soups(values)), **params)
    trace(tree, data.draw(ray_batches(values)))


@pytest.mark.parametrize("params", VARIANTS, ids=IDS)
@SOUPS
@given(data=st.data())
def test_flat_scenes_match_reference(params: dict, data: st.DataObject) -> None:
    """Triangles all in z = 0 (the root cube's midplane), rays in that plane and across it."""
    tree = build("octree", data.draw(triangle_soups(lattice, flat=True)), **params)
    trace(tree, data.draw(ray_batches(lattice, flat=True)))


def test_identical_triangles_and_empty_scene() -> None:
    """Stacked copies of one triangle (refinement stops: a leaf of many), and no triangles at all."""
    tri = ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    tree = build("octree", Scene([Triangle(*tri) for _ in range(5)] + [Triangle((2, 2, 2), (3, 2, 2), (2, 3, 2))]))
    rng = np.random.default_rng(2)
    origins = np.column_stack([rng.uniform(-0.5, 3, (40, 2)), np.full(40, -1.0)])
    directions = np.tile([0.0, 0.0, 1.0], (40, 1))
    result = trace(tree, (origins, directions, np.zeros(40), np.full(40, np.inf)))
    assert set(result.primitive.tolist()) >= {0, -1}
    empty = build("octree", Scene([]))
    assert trace(empty, (origins, directions, np.zeros(40), np.full(40, np.inf))).box_tests.sum() == 0


def test_spheres_fall_back_to_the_reference() -> None:
    """Spheres: the reference (and ``method="compiled"`` refuses); ``method="reference"`` on triangles."""
    rng = np.random.default_rng(3)
    cube = build("octree", Scene.from_trimesh(meshes.box(1.0)))
    spheres = build("octree", Scene([Sphere((0, 0, 0), 1.0), Triangle((2, 0, 0), (3, 0, 0), (2, 1, 0))]))
    origins, directions = rng.normal(size=(20, 3)) * 3, rng.normal(size=(20, 3))
    rays_ = (origins, directions, np.zeros(20), np.full(20, np.inf))
    assert_equals_reference(spheres, rays_, spheres.intersect_many(*rays_), method="reference")
    assert_equals_reference(cube, rays_, cube.intersect_many(*rays_, method="reference"), method="reference")
    with pytest.raises(ValueError, match="compiled octree traversal needs"):
        spheres.intersect_many(origins, directions, method="compiled")


@SOUPS
@given(scene=scenes(2), drawn=st.lists(rays(2), min_size=1, max_size=4))
def test_2d_scene_falls_back_and_equals_reference(scene: Scene, drawn: list) -> None:
    tree = build("octree", scene, max_depth=3)
    rays_ = (np.array([r.origin for r in drawn]), np.array([r.direction for r in drawn]),
             np.array([r.t_min for r in drawn]), np.full(len(drawn), np.inf))
    assert_equals_reference(tree, rays_, tree.intersect_many(*rays_), method="reference")


@pytest.mark.parametrize("origins,directions,message", [
    ([[0, 0, np.nan]], [[0, 0, 1]], "ray 0: origin"),
    ([[0, 0, 0], [0, 0, 0]], [[0, 0, 1], [0, 0, 0]], "ray 1: direction is the zero vector"),
    ([[0, 0, 0]], [[0, np.inf, 1]], "ray 0: direction"),
    ([[0, 0]], [[0, 1]], "2D rays"),
    ([[0, 0, 0]], [[0, 1]], "of one shape"),
])
def test_bad_rays_are_one_clear_error(origins: list, directions: list, message: str) -> None:
    tree = build("octree", Scene.from_trimesh(meshes.icosphere(1)))
    with pytest.raises(ValueError, match=message):
        tree.intersect_many(np.array(origins, dtype=float), np.array(directions, dtype=float))
    with pytest.raises(ValueError, match="ray 1: t_max must be greater"):
        tree.intersect_many([[0, 0, 0]] * 2, [[0, 0, 1]] * 2, t_min=[0.0, 1.0], t_max=1.0)
    with pytest.raises(ValueError, match="unknown method"):
        tree.intersect_many([[0, 0, 0]], [[0, 0, 1]], method="fast")
