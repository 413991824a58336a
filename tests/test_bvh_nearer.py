"""The fast chunk kernel of the BVH's ordering traversal (:mod:`raycaster.batch.bvh_nearer`)
gives what the general one (:func:`~raycaster.batch.bvh_traversal.trace_nearer_first`) and the
reference give, ray for ray, counters included: on rays it takes itself, on rays it hands to
the general kernel (a zero direction component, an infinite inverse), and on rays whose slab
``t`` overflows (a tiny direction component: the far plane's ``-inf`` padded to NaN).  And the
batch's ray check, which now answers a good batch in one pass, refuses exactly the bad ones."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raycaster import Scene, Triangle, build, meshes
from raycaster.batch import HAVE_NUMBA
from raycaster.batch.driver import inverses_of
from raycaster.batch.kernels import ray_of, triangle_constants

from batch_cases import FIELDS, as_rays, trace

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba (extra 'fast') is not installed")

#: Direction components: ordinary, zero (the general kernel), tiny (inverse overflows the slab's t), subnormal.
COMPONENTS = st.one_of(st.floats(-1, 1, allow_subnormal=False), st.just(0.0), st.sampled_from([1e-300, -1e-300]),
                       st.sampled_from([5e-324, -5e-324]), st.floats(-1e-12, 1e-12, allow_subnormal=False))


def general(structure, origins, directions, t_min, t_max) -> dict[str, np.ndarray]:
    """Every ray through ``trace_nearer_first`` alone, one call a ray."""
    from raycaster.batch.bvh_traversal import trace_nearer_first

    pk = structure.packed
    inverses = inverses_of(directions)
    tolerance, pad, inside, fused = triangle_constants()
    frames = pk.depth + 2
    f_t, f_p = np.empty(frames), np.empty(frames, dtype=np.int64)
    f_far, f_far_t = np.empty(frames, dtype=np.int64), np.empty(frames)
    out = {name: [] for name in ("t", "primitive", "node_visits", "box_tests", "primitive_tests", "early_exits")}
    for r in range(len(origins)):
        ray = ray_of(r, origins, directions, inverses, t_min, t_max, pad)
        parallel = tolerance * float(np.sqrt(directions[r] @ directions[r]))
        answer = trace_nearer_first(pk.arrays(), ray, parallel, inside, fused, f_t, f_p, f_far, f_far_t)
        for name, value in zip(out, answer):
            out[name].append(value)
    return {name: np.array(values) for name, values in out.items()}


def assert_equals_general(structure, rays_) -> None:
    assert structure.packed.max_children <= 2                 # the trees this kernel is for
    origins, directions, t_min, t_max = (np.ascontiguousarray(a, dtype=float) for a in rays_)
    fast = trace(structure, (origins, directions, t_min, t_max))      # also equal to the reference
    want = general(structure, origins, directions, t_min, t_max)
    for name, values in want.items():
        assert np.array_equal(getattr(fast, name), values), name


@pytest.fixture(scope="module")
def sphere_bvh():
    return build("bvh", Scene.from_trimesh(meshes.displaced_icosphere(2)))


@pytest.fixture(scope="module")
def scaled_bvhs():
    """The same mesh at scales where a slab's ``t`` can overflow for ordinary directions."""
    mesh = meshes.displaced_icosphere(1)
    with warnings.catch_warnings(), np.errstate(over="ignore", invalid="ignore"):
        warnings.simplefilter("ignore", RuntimeWarning)      # at 1e298 the normals overflow (flat triangles)
        return {scale: build("bvh", Scene.from_trimesh(mesh.copy().apply_scale(scale))) for scale in (1e150, 1e298)}


def test_the_bvh_takes_the_fast_kernel_and_it_equals_the_general_one(sphere_bvh) -> None:
    """Rays from all around a mesh, some with exact zero components: the same answers and counts."""
    from raycaster.batch import bvh as batch_bvh
    from raycaster.batch.bvh_nearer import chunk_nearer_first

    assert batch_bvh.chunk_nearer_first is chunk_nearer_first
    rng = np.random.default_rng(11)
    origins = rng.normal(size=(400, 3)) * 3
    directions = rng.normal(size=(400, 3)) * 0.3 - origins
    directions[::7, rng.integers(0, 3)] = 0.0                  # parallel to a slab: the general kernel
    directions[3::11, :2] = 0.0                                # along the z axis
    assert_equals_general(sphere_bvh, as_rays(origins, directions, t_min=0.0, t_max=np.inf))
    result = sphere_bvh.intersect_many(origins, directions)
    assert (result.primitive >= 0).any() and (result.primitive < 0).any() and result.early_exits.any()


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_odd_directions_and_intervals(sphere_bvh, data: st.DataObject) -> None:
    """Directions with zero, tiny and subnormal components, and finite intervals."""
    count = data.draw(st.integers(1, 12))
    directions = np.array(data.draw(st.lists(st.tuples(COMPONENTS, COMPONENTS, COMPONENTS), min_size=count,
                                             max_size=count)), dtype=float)
    axis = np.array(data.draw(st.lists(st.integers(0, 2), min_size=count, max_size=count)))
    small = np.abs(directions).max(axis=1) < 1e-3          # one ordinary component in every ray
    directions[np.flatnonzero(small), axis[small]] = 0.5
    origins = np.array(data.draw(st.lists(st.tuples(*[st.floats(-3, 3)] * 3), min_size=count, max_size=count)))
    t_min = np.array(data.draw(st.lists(st.sampled_from([0.0, 0.5, 1.0]), min_size=count, max_size=count)))
    t_max = t_min + np.array(data.draw(st.lists(st.sampled_from([0.25, 2.0, np.inf]), min_size=count,
                                                max_size=count)))
    assert_equals_general(sphere_bvh, (origins, directions, t_min, t_max))


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                  HealthCheck.function_scoped_fixture])
@given(data=st.data(), scale=st.sampled_from([1e150, 1e298]))
def test_huge_scenes_where_a_t_overflows(scaled_bvhs, data: st.DataObject, scale: float) -> None:
    """Coordinates near the top of the floats: rays whose box ``t`` could overflow take the
    general kernel, the others this one; both give the reference's numbers."""
    count = data.draw(st.integers(1, 10))
    origins = scale * np.array(data.draw(st.lists(st.tuples(*[st.floats(-3, 3)] * 3), min_size=count,
                                                  max_size=count)))
    directions = np.array(data.draw(st.lists(st.tuples(*[st.floats(-1, 1).filter(lambda x: abs(x) > 1e-3)] * 3),
                                             min_size=count, max_size=count)))
    directions *= data.draw(st.sampled_from([1.0, 1e-3, 1e3]))
    assert_equals_general(scaled_bvhs[scale], as_rays(origins, directions))


def test_moller_triangles_empty_boxes_and_thick_boxes() -> None:
    """Triangles of both methods; a hand-made binary hierarchy with an empty group (an empty box) and
    shapes in inner nodes; boxes thickened; a flat scene (flat boxes)."""
    rng = np.random.default_rng(4)
    tris = [Triangle(*rng.uniform(-1, 1, (3, 3)), label=chr(65 + k), method="moller" if k % 2 else "area")
            for k in range(16)]
    scene = Scene(tris)
    origins = rng.normal(size=(300, 3)) * 3
    directions = rng.uniform(-0.5, 0.5, (300, 3)) - origins
    flat = [Triangle((x, 0.0, z), (x + 1, 0.0, z), (x, 0.0, z + 1)) for x in range(-2, 2) for z in range(-2, 2)]
    for structure in (build("bvh", scene), build("bvh", scene, thicken=True),
                      build("bvh", scene, groups=[[["A", "B"], []], [["C", "D"], list("EFGHIJKLMNOP")]]),
                      build("bvh", Scene(flat))):
        assert_equals_general(structure, as_rays(origins, directions))
        for name in FIELDS:
            assert getattr(structure.intersect_many(origins, directions), name).shape[0] == 300


ODD = st.one_of(st.floats(-3, 3), st.sampled_from([0.0, np.nan, np.inf, -np.inf, 1e-200, 1e200, 5e-324]))


@settings(max_examples=200, deadline=None)
@given(data=st.data())
def test_check_rays_refuses_exactly_the_bad_rays(data: st.DataObject) -> None:
    """``check_rays`` answers a whole batch at once when every ray is good; it must refuse a batch
    exactly when some ray fails one of the row checks (and name a ray that does)."""
    from raycaster.batch import check_rays

    count = data.draw(st.integers(1, 6))
    rows = st.lists(st.tuples(ODD, ODD, ODD), min_size=count, max_size=count)
    o, d = np.array(data.draw(rows), dtype=float), np.array(data.draw(rows), dtype=float)
    lo = np.array(data.draw(st.lists(ODD, min_size=count, max_size=count)), dtype=float)
    hi = np.array(data.draw(st.lists(ODD, min_size=count, max_size=count)), dtype=float)
    with np.errstate(all="ignore"):
        length2 = np.sum(d * d, axis=1)
        bad = (~np.isfinite(o).all(axis=1) | ~np.isfinite(d).all(axis=1) | (length2 == 0.0) | ~np.isfinite(length2)
               | ~np.isfinite(lo) | np.isnan(hi) | ~(hi > lo))
    if bad.any():
        with pytest.raises(ValueError, match=r"^ray \d+: "):
            check_rays(o, d, lo, hi, 3)
    else:
        checked = check_rays(o, d, lo, hi, 3)
        assert all(np.array_equal(a, b) for a, b in zip(checked, (o, d, lo, hi)))
