"""The naive loop's batch form equals the reference, ray for ray; memory figures of every structure."""

from __future__ import annotations

import numpy as np
import pytest

from raycaster import Scene, Segment, build, meshes
from raycaster.batch import HAVE_NUMBA, reference_many
from raycaster.batch.memory import packed_bytes
from raycaster.batch.result import check_rays
from raycaster.camera import Camera, primary_rays


def _equal(a, b) -> None:
    assert np.array_equal(a.t, b.t) and np.array_equal(a.primitive, b.primitive)
    for name, values in a.counter_arrays().items():
        assert np.array_equal(values, b.counter_arrays()[name]), name


@pytest.fixture(scope="module")
def torus() -> Scene:
    return Scene.from_trimesh(meshes.torus(1.0, 12))


def _rays(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    camera = Camera.fit(scene.bounds)
    o, d = primary_rays(camera, 24, 18)
    axis = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, -1.0]])
    return np.vstack([o, np.zeros((3, 3))]), np.vstack([d, axis])   # and from the middle, along the axes


@pytest.mark.parametrize("t_max", [np.inf, 2.5])
def test_naive_batch_equals_the_reference(torus: Scene, t_max: float) -> None:
    naive = build("naive", torus)
    o, d = _rays(torus)
    result = naive.intersect_many(o, d, t_max=t_max)
    assert result.method == ("compiled" if HAVE_NUMBA else "reference")
    _equal(result, reference_many(naive, *check_rays(o, d, 0.0, t_max, 3)))
    assert (result.primitive >= 0).any() and (result.primitive < 0).any()
    assert (result.primitive_tests == len(torus)).all()


def test_naive_batch_2d_falls_back() -> None:
    scene = Scene([Segment((1, -1), (1, 1)), Segment((2, -1), (2, 1))])
    result = build("naive", scene).intersect_many([[0.0, 0.0], [0.0, 5.0]], [[1.0, 0.0], [1.0, 0.0]])
    assert result.method == "reference"
    assert result.primitive.tolist() == [0, -1] and result.t[0] == 1.0


def test_naive_batch_bad_ray_is_one_line(torus: Scene) -> None:
    with pytest.raises(ValueError, match="ray 1"):
        build("naive", torus).intersect_many([[0, 0, 0], [0, 0, 0]], [[1, 0, 0], [0, 0, 0]])


def test_memory_of_every_structure(torus: Scene) -> None:
    """The packed arrays hold at least the triangles' rows, and trees hold more than the naive list."""
    naive = packed_bytes(build("naive", torus))
    assert naive == len(torus) * 17 * 8
    for kind in ("bvh", "grid", "octree", "kdtree", "bsp"):
        size = packed_bytes(build(kind, torus))
        assert size is not None and size > naive, kind
    assert packed_bytes(build("bvh", Scene([Segment((1, -1), (1, 1))]))) is None
