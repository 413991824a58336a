"""Accelerated structures really accelerate: a count of primitive tests, not a time.

On 10k small random triangles (edges about 1% of the scene) the mean number of
primitive tests per ray of bvh, kdtree, grid and octree is under 5% of naive's.
"""

from __future__ import annotations

import numpy as np
import pytest

from raycaster import CountingRecorder, Ray, Scene, build, meshes

from strategies import assert_same_hit

N_TRIANGLES = 10_000
N_RAYS = 60


@pytest.fixture(scope="module")
def soup() -> tuple[Scene, list[Ray]]:
    scene = Scene.from_trimesh(meshes.soup(N_TRIANGLES, size=0.01, seed=1))
    rng = np.random.default_rng(2)
    origins = 0.5 + 1.5 * rng.normal(size=(N_RAYS, 3))
    targets = rng.uniform(0.0, 1.0, (N_RAYS, 3))
    return scene, [Ray(o, t - o) for o, t in zip(origins, targets)]


def _mean_tests(structure, rays: list[Ray]) -> float:  # type: ignore[no-untyped-def]
    counts = []
    for ray in rays:
        recorder = CountingRecorder()
        structure.intersect(ray, recorder)
        counts.append(recorder.counters.primitive_tests)
    return float(np.mean(counts))


def test_naive_tests_every_primitive(soup: tuple[Scene, list[Ray]]) -> None:
    scene, rays = soup
    assert _mean_tests(build("naive", scene), rays[:2]) == len(scene)


@pytest.mark.parametrize("kind", ["bvh", "kdtree", "grid", "octree"])
def test_structure_tests_under_5_percent_of_naive(kind: str, soup: tuple[Scene, list[Ray]]) -> None:
    scene, rays = soup
    structure = build(kind, scene)
    mean = _mean_tests(structure, rays)
    assert mean < 0.05 * len(scene), f"{kind}: {mean:.1f} primitive tests per ray"
    # ...and it still answers like the naive loop (checked with a vectorised brute force).
    for ray in rays[:20]:
        assert_same_hit(scene, ray, structure.intersect(ray), _brute_force(scene, ray), kind)


def _brute_force(scene: Scene, ray: Ray):  # type: ignore[no-untyped-def]
    """Moller-Trumbore over all triangles at once (numpy), then the reference
    test on the winner so the answer is a real Hit."""
    tri = np.array([p.vertices for p in scene.primitives])
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    pvec = np.cross(ray.direction, e2)
    det = np.einsum("ij,ij->i", e1, pvec)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
        tvec = ray.origin - tri[:, 0]
        u = np.einsum("ij,ij->i", tvec, pvec) * inv
        qvec = np.cross(tvec, e1)
        v = (qvec @ ray.direction) * inv
        t = np.einsum("ij,ij->i", e2, qvec) * inv
    ok = (det != 0) & (u >= -1e-9) & (v >= -1e-9) & (u + v <= 1 + 1e-9) & (t >= ray.t_min)
    candidates = np.flatnonzero(ok)
    best = None
    for index in candidates[np.argsort(t[candidates])][:8]:
        found = scene[int(index)].intersect(ray)
        if found is not None and (best is None or (found.t, index) < (best[0].t, best[1])):
            best = (found, int(index))
    if best is None:
        return None
    from raycaster.hit import Hit

    return Hit.of(best[0], best[1], scene[best[1]].label)
