"""Issue 15, family 1 (build-side rounding): far from the origin every structure
still gives naive's answer.  A unit sphere 1e12 from the origin made the BSP
return a triangle behind the front face: Phi(p) = <p, n> - d rounds by ~1e-4
there, far more than the slide's thickness (1e-9 of the scene's size)."""

from __future__ import annotations

import numpy as np
import pytest

from raycaster import Ray, Scene, build, meshes
from raycaster.camera import Camera, primary_rays


def far_sphere(offset: np.ndarray) -> Scene:
    mesh = meshes.icosphere(1)
    mesh.vertices += offset
    return Scene.from_trimesh(mesh)


@pytest.mark.parametrize("distance", [1e8, 1e10, 1e12])
@pytest.mark.parametrize("axis", [(0, 0, 1), (1, 0, 0), (1, 1, 1)])
@pytest.mark.parametrize("kind", ["bsp", "octree", "kdtree", "grid", "bvh"])
def test_far_from_the_origin_every_structure_answers_like_naive(distance: float, axis: tuple, kind: str) -> None:
    direction = np.asarray(axis, float) / np.linalg.norm(axis)
    scene = far_sphere(distance * direction)
    tree, naive = build(kind, scene), build("naive", scene)
    origins, directions = primary_rays(Camera.fit(scene.bounds), 8, 8)
    for origin, towards in zip(origins, directions):
        ray = Ray(origin, towards)
        expected, got = naive.intersect(ray), tree.intersect(ray)
        assert (got is None) == (expected is None)
        if got is not None:
            assert got.primitive == expected.primitive, (got.t, expected.t)
    if hasattr(tree, "intersect_many"):
        batch = tree.intersect_many(origins, directions)
        want = [-1 if h is None else h.primitive for h in (naive.intersect(Ray(o, d)) for o, d in zip(origins, directions))]
        assert list(map(int, batch.primitive)) == want
