"""A mesh scene (arrays, triangles made on first access) is the scene of Triangle objects it replaces."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from raycaster import meshes
from raycaster.batch.packing import pack_triangles, triangles_only
from raycaster.mesh_scene import LazyTriangles, MeshScene
from raycaster.primitives import Triangle
from raycaster.scene import Scene
from raycaster.shading import hit_normals


def object_scene(vertices: np.ndarray, faces: np.ndarray, prefix: str = "T") -> Scene:
    """The scene ``Scene.from_trimesh`` made before: one Triangle per face."""
    vertices = np.asarray(vertices, dtype=np.float64)
    return Scene([Triangle(*vertices[face], label=f"{prefix}{i}") for i, face in enumerate(np.asarray(faces))])


def mesh(vertices: object, faces: object) -> SimpleNamespace:
    return SimpleNamespace(vertices=np.asarray(vertices, dtype=np.float64),
                           faces=np.asarray(faces, dtype=np.int64).reshape(-1, 3))


def assert_same(new: Scene, old: Scene) -> None:
    """Same primitives, labels, bounds, dropped list, dict, arrays, normals (bit for bit)."""
    assert isinstance(new, MeshScene)
    assert len(new) == len(old)
    assert new.dim == old.dim == 3
    assert new.labels == old.labels
    assert new.dropped == old.dropped
    assert new.to_dict() == old.to_dict()
    assert np.array_equal(new.bounds.lo, old.bounds.lo) and np.array_equal(new.bounds.hi, old.bounds.hi)
    assert new.scale() == old.scale()
    for name in ("box_lo", "box_hi", "centroids", "triangles", "is_triangle"):
        got, want = getattr(new, name), getattr(old, name)
        assert got.shape == want.shape and got.dtype == want.dtype, name
        assert np.array_equal(got, want), name
    for i, (a, b) in enumerate(zip(new.primitives, old.primitives)):
        assert type(a) is Triangle and a.label == b.label
        assert np.array_equal(a.vertices, b.vertices)
        assert np.array_equal(a.normal, b.normal) and a.double_area == b.double_area
        assert np.array_equal(a.scaled_normal, b.scaled_normal) and a.d == b.d
        assert a.is_degenerate is b.is_degenerate is False
        assert np.array_equal(new.primitive_bounds(i).lo, old.primitive_bounds(i).lo)
        assert np.array_equal(new.primitive_bounds(i).hi, old.primitive_bounds(i).hi)
        assert new.index_of(b.label) == old.index_of(b.label) == i
    if len(old):
        assert np.array_equal(new.normals, np.array([p.normal for p in old.primitives]))
        assert np.array_equal(pack_triangles(new), pack_triangles(old))
        assert triangles_only(new) and triangles_only(old)


def check(vertices: object, faces: object, prefix: str | None = None) -> MeshScene:
    m = mesh(vertices, faces)
    new = Scene.from_trimesh(m, prefix)
    assert_same(new, object_scene(m.vertices, m.faces, prefix or "T"))
    return new


SQUARE = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]


def test_two_triangles() -> None:
    scene = check(SQUARE, [(0, 1, 2), (0, 2, 3)])
    assert scene.labels == ["T0", "T1"] and not scene.dropped


def test_empty_mesh() -> None:
    scene = check(np.zeros((0, 3)), np.zeros((0, 3)))
    assert len(scene) == 0 and list(scene) == [] and scene.bounds.is_empty and scene.scale() == 1.0


def test_degenerate_faces_dropped_as_triangle_says() -> None:
    vertices = SQUARE + [(2, 0, 0), (0, 0, 0), (1e-170, 0, 0), (0, 1e-170, 0), (1e-85, 0, 0), (0, 1e-85, 0)]
    faces = [(0, 1, 2), (0, 1, 4), (0, 4, 5), (1, 1, 1), (0, 2, 3), (0, 5, 6), (0, 1, 4), (0, 7, 8)]
    # (0, 5, 6): its normal underflows to zero; (0, 7, 8): its normal is 1e-170, but |n|^2 underflows:
    # both degenerate, as Triangle.is_degenerate says
    scene = check(vertices, faces)
    assert [d.index for d in scene.dropped] == [1, 2, 3, 5, 6, 7]
    assert scene.dropped[0].reason == "degenerate triangle T1"
    assert scene.labels == ["T0", "T4"]
    assert scene.index_of("T4") == 1
    for label in ("T1", "T5", "T04", "T", "4", "X4", "T-4", "T4.0", "T٤"):
        with pytest.raises(KeyError):
            scene.index_of(label)


def test_duplicate_vertices_and_faces() -> None:
    vertices = SQUARE + SQUARE
    check(vertices, [(0, 1, 2), (4, 5, 6), (0, 1, 2), (0, 6, 7)])


@pytest.mark.parametrize("scale", [1e150, 1e-150, 1e300, 1e-300, 1e-160, 1e160])
def test_huge_and_tiny_coordinates(scale: float) -> None:
    rng = np.random.default_rng(3)
    vertices = rng.standard_normal((30, 3)) * scale
    faces = rng.integers(0, 30, (60, 3))
    check(vertices, faces)


def test_far_from_origin_and_random_meshes() -> None:
    rng = np.random.default_rng(4)
    vertices = 1e6 + rng.uniform(0, 1e-3, (200, 3))
    check(vertices, rng.integers(0, 200, (400, 3)), "M1")
    m = meshes.displaced_icosphere(3)
    check(m.vertices, m.faces)


def test_label_prefix_and_from_triangles() -> None:
    scene = check(SQUARE, [(0, 1, 2), (0, 2, 3)], "Q")
    assert scene.labels == ["Q0", "Q1"] and scene[1].label == "Q1"
    corners = np.array(SQUARE, float)[[[0, 1, 2], [0, 2, 3]]]
    made = Scene.from_triangles(corners)
    assert isinstance(made, MeshScene) and made.labels == ["T0", "T1"]
    assert made.to_dict() == Scene([Triangle(*c, label=f"T{i}") for i, c in enumerate(corners)]).to_dict()
    with pytest.raises(ValueError, match="NaN"):
        Scene.from_triangles([[(0, 0, 0), (1, 0, 0), (0, float("nan"), 0)]])


def test_primitives_behave_as_a_list() -> None:
    scene = check(SQUARE + [(5, 5, 5)], [(0, 1, 2), (0, 2, 3), (0, 1, 4)])
    prims = scene.primitives
    assert isinstance(prims, LazyTriangles)
    assert len(prims) == len(scene) == 3
    assert scene[0] is prims[0] is scene[0]  # made once, kept
    assert prims[-1] is prims[2] and prims[-3] is prims[0]
    assert [t.label for t in prims] == ["T0", "T1", "T2"] == [t.label for t in scene]
    assert prims[1:] == [prims[1], prims[2]] and prims[::-1] == list(reversed(prims))
    assert prims == list(prims) and prims != list(prims)[:2] and prims[0] in prims
    assert prims.index(prims[1]) == 1 and prims.count(prims[2]) == 1
    assert bool(prims) and not bool(Scene.from_trimesh(mesh(np.zeros((0, 3)), [])).primitives)
    for bad in (3, -4):
        with pytest.raises(IndexError):
            prims[bad]
    with pytest.raises(TypeError):
        prims["0"]  # type: ignore[index]
    assert scene[np.int64(1)] is prims[1]


def test_hit_normals_from_the_arrays() -> None:
    m = meshes.icosphere(2)
    new = Scene.from_trimesh(m)
    old = object_scene(m.vertices, m.faces)
    rng = np.random.default_rng(5)
    primitive = rng.integers(-1, len(new), 50)
    origins, directions, t = np.zeros((50, 3)), rng.standard_normal((50, 3)), np.ones(50)
    got = hit_normals(new, primitive, origins, directions, t)
    assert np.array_equal(got, hit_normals(old, primitive, origins, directions, t))
    assert np.all(got[primitive < 0] == 0) and np.allclose(np.linalg.norm(got[primitive >= 0], axis=1), 1)


def test_load_scene_gives_the_same_scene(tmp_path) -> None:
    import trimesh

    path = tmp_path / "quads.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 5\nf 1 3 4\n")
    scene = meshes.load_scene(path)
    loaded = trimesh.load(path, force="mesh")
    assert_same(scene, object_scene(loaded.vertices, loaded.faces))
    assert scene.labels == ["T0", "T2"] and [d.reason for d in scene.dropped] == ["degenerate triangle T1"]


PLAIN = ["v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n",
         "# a comment\n\nv 0.5 -1e-3 2E+5\r\nv 1.25 0 0\r\nv 0 1 0\r\nv 9 9 9\r\n\r\nf 1 2 3\r\nf 3 2 1\r\n",
         "f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 4 2 3\n# done",
         "v 1 2 3\nv 1 2 3.000000001\nv 4 5 6\nv 7 8 1\nf 1 3 4\nf 2 3 4\n"]
NOT_PLAIN = ["v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3 4\n",       # a quad
             "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n",  # normals
             "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n",                 # relative indices
             "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n",       # a material
             "v 0 0 0\nv 1 0 0 1 0 0\nv 0 1 0\nf 1 2 3\n",             # a colour
             "v 0 0 0\nv 1 0\nv 0 1 0 0\nf 1 2 3\n",                    # 2 and 4 numbers
             "v 0 0 0\nv 1 0 0\nv 0 1 nan\nf 1 2 3\n",
             "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",                    # out of range
             "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
             "v 0 0 0\nv 1 0 0\nv 0 1 0\n  f 1 2 3\n",
             "v 0 0 0\nv 1 0 0\nv 0 1 0\n"]


@pytest.mark.parametrize("text", PLAIN + NOT_PLAIN)
def test_plain_obj_reader_gives_trimesh_s_mesh(text: str, tmp_path) -> None:
    """A plain OBJ read by numpy is the mesh trimesh reads; anything else is left to trimesh."""
    import io

    import trimesh

    from raycaster.plain_obj import read_plain_obj

    plain = read_plain_obj(text.encode())
    assert (plain is not None) == (text in PLAIN)
    path = tmp_path / "mesh.obj"
    path.write_text(text, newline="")
    try:
        scene = meshes.load_scene(path)
    except ValueError as error:
        assert plain is None and str(path) in str(error)
        return
    if plain is not None:
        reference = trimesh.load(io.BytesIO(text.encode()), file_type="obj", force="mesh")
        made = trimesh.Trimesh(*plain, process=True)
        assert np.array_equal(made.vertices, reference.vertices) and np.array_equal(made.faces, reference.faces)
        assert_same(scene, object_scene(reference.vertices, reference.faces))


def test_packed_rows_of_a_mesh_scene() -> None:
    from raycaster.batch.packing import rows_of

    m = meshes.displaced_icosphere(2)
    new, old = Scene.from_trimesh(m), object_scene(m.vertices, m.faces)
    shapes = np.array([5, 0, 5, len(new) - 1, 17], dtype=np.int64)
    got = rows_of(new, shapes)
    assert got.flags.c_contiguous and np.array_equal(got, rows_of(old, shapes))
    assert rows_of(new, np.zeros(0, dtype=np.int64)).shape == (0, 17)
