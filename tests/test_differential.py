"""Every structure, every build option, 2D and 3D: the same closest hit as the naive loop."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raycaster import Ray, Scene, build
from raycaster.structures import kinds, structure_class

from strategies import assert_same_hit, floats, rays, scenes

ACCELERATED = [k for k in kinds() if k != "naive"]
CASES = [(kind, params) for kind in ACCELERATED for params in structure_class(kind).variants]
IDS = [f"{kind}-{'-'.join(f'{k}={v}' for k, v in params.items()) or 'default'}" for kind, params in CASES]


def check_scene(kind: str, params: dict, scene: Scene, ray_list: list[Ray]) -> None:
    naive = build("naive", scene)
    structure = build(kind, scene, **params)
    for ray in ray_list:
        assert_same_hit(scene, ray, structure.intersect(ray), naive.intersect(ray), f"{kind} {params}")


@pytest.mark.parametrize("kind,params", CASES, ids=IDS)
@pytest.mark.parametrize("dim", [2, 3])
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_lattice_scenes(kind: str, params: dict, dim: int, data: st.DataObject) -> None:
    scene = data.draw(scenes(dim))
    ray_list = data.draw(st.lists(rays(dim), min_size=1, max_size=4))
    check_scene(kind, params, scene, ray_list)


@pytest.mark.parametrize("kind,params", CASES, ids=IDS)
@pytest.mark.parametrize("dim", [2, 3])
@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_float_scenes(kind: str, params: dict, dim: int, data: st.DataObject) -> None:
    scene = data.draw(scenes(dim, floats))
    ray_list = data.draw(st.lists(rays(dim, floats), min_size=1, max_size=4))
    check_scene(kind, params, scene, ray_list)


def _mesh_rays(mesh: trimesh.Trimesh, count: int, seed: int) -> list[Ray]:
    rng = np.random.default_rng(seed)
    center, radius = mesh.bounds.mean(axis=0), float(np.linalg.norm(mesh.extents))
    origins = center + radius * rng.normal(size=(count, 3))
    targets = mesh.vertices[rng.integers(0, len(mesh.vertices), count)] + 0.05 * rng.normal(size=(count, 3))
    rays_ = [Ray(o, t - o) for o, t in zip(origins, targets)]
    # Rays from inside too, and through vertices exactly.
    rays_ += [Ray(center, v - center) for v in mesh.vertices[:: max(1, len(mesh.vertices) // 8)]]
    return rays_


MESHES = {
    "icosphere": lambda: trimesh.creation.icosphere(subdivisions=2),
    "torus": lambda: trimesh.creation.torus(major_radius=1.0, minor_radius=0.3, major_sections=16,
                                            minor_sections=8),
    "soup": lambda: trimesh.Trimesh(
        vertices=np.random.default_rng(7).uniform(-1, 1, (300, 3)),
        faces=np.random.default_rng(8).integers(0, 300, (100, 3)), process=False),
}


@pytest.mark.parametrize("mesh_name", sorted(MESHES))
@pytest.mark.parametrize("kind,params", CASES, ids=IDS)
def test_meshes(kind: str, params: dict, mesh_name: str) -> None:
    mesh = MESHES[mesh_name]()
    scene = Scene.from_trimesh(mesh)
    check_scene(kind, params, scene, _mesh_rays(mesh, 24, seed=len(mesh_name)))
