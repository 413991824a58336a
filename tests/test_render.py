"""The camera, the reference RayCast loop, and `rayviz render`."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from raycaster import CountingRecorder, Scene, Segment, build, meshes
from raycaster.camera import Camera, construct_ray_through_pixel, primary_rays, ray_cast
from viz.cli import main
from viz.export.render import render


@pytest.fixture(scope="module")
def sphere() -> Scene:
    return Scene.from_trimesh(meshes.icosphere(2))


def test_camera_rays() -> None:
    camera = Camera((0, 0, 5), (0, 0, 0), (0, 1, 0), fov=90)
    centre = construct_ray_through_pixel(camera, 1, 1, 3, 3)
    assert np.allclose(centre.direction, (0, 0, -1)) and np.allclose(centre.origin, (0, 0, 5))
    corner = construct_ray_through_pixel(camera, 0, 0, 2, 2).direction      # top left
    assert corner[0] < 0 < corner[1] and math.isclose(np.linalg.norm(corner), 1.0)
    origins, directions = primary_rays(camera, 4, 3)
    for j in range(3):
        for i in range(4):   # the arrays are exactly the per-pixel rays, row by row
            assert np.array_equal(directions[j * 4 + i], construct_ray_through_pixel(camera, i, j, 4, 3).direction)
    with pytest.raises(ValueError, match="outside"):
        construct_ray_through_pixel(camera, 4, 0, 4, 3)


@pytest.mark.parametrize("kwargs,message", [
    ({"eye": (0, 0, 0), "target": (0, 0, 0)}, "coincide"),
    ({"eye": (0, 5, 0), "target": (0, 0, 0)}, "parallel"),
    ({"eye": (0, 0, 5), "target": (0, 0, 0), "fov": 180}, "fov"),
    ({"eye": (0, 0, np.nan), "target": (0, 0, 0)}, "NaN"),
])
def test_bad_cameras(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        Camera(**kwargs)


def test_a_camera_is_a_value() -> None:
    camera = Camera((1.0, 2.0, 3.0), (0.0, 0.0, 0.0), fov=40.0)
    same = Camera([1, 2, 3], np.zeros(3), (0, 1, 0), 40)
    assert camera == same and hash(camera) == hash(same) and len({camera, same}) == 1
    assert camera != Camera((1.0, 2.0, 3.0), (0.0, 0.0, 0.0), fov=41.0)
    assert camera != Camera((1.0, 2.0, 3.5), (0.0, 0.0, 0.0), fov=40.0)
    assert camera != (1.0, 2.0, 3.0) and camera is not None
    with pytest.raises(AttributeError):
        camera.fov = 30.0  # type: ignore[misc]


def test_ray_cast_is_the_reference_per_pixel(sphere: Scene) -> None:
    bvh = build("bvh", sphere)
    camera = Camera.fit(sphere.bounds)
    result = ray_cast(camera, bvh, 9, 7, shading="depth")
    assert result.image.shape == (7, 9, 3) and result.image.dtype == np.uint8
    assert (result.primitive >= 0).any() and (result.primitive < 0).any()
    for j, i in [(3, 4), (0, 0), (6, 8)]:
        recorder = CountingRecorder()
        hit = bvh.intersect(construct_ray_through_pixel(camera, i, j, 9, 7), recorder)
        assert result.primitive[j, i] == (hit.primitive if hit else -1)
        assert result.counters["box_tests"][j, i] == recorder.counters.box_tests
    assert np.all(np.isinf(result.t[result.primitive < 0]))


@pytest.mark.parametrize("ordering", [True, False])
def test_batch_render_equals_reference_loop(sphere: Scene, ordering: bool) -> None:
    bvh = build("bvh", sphere, ordering=ordering)
    camera = Camera((2.0, 1.0, 3.0), (0, 0, 0), fov=40)
    batch = render(bvh, camera, 16, 12, progress=False)
    loop = ray_cast(camera, bvh, 16, 12)
    assert np.array_equal(batch.primitive, loop.primitive)
    assert (loop.primitive >= 0).any() and (loop.primitive < 0).any()   # not equal for being all misses
    assert np.allclose(batch.t[np.isfinite(batch.t)], loop.t[np.isfinite(loop.t)], rtol=1e-12)
    for name in ("node_visits", "box_tests", "primitive_tests", "early_exits"):
        assert np.array_equal(batch.counters[name], loop.counters[name]), name
    assert np.abs(batch.image.astype(int) - loop.image.astype(int)).max() <= 1


def test_2d_render_is_a_scan_line() -> None:
    scene = Scene([Segment((2, -1), (2, 1)), Segment((4, -3), (4, 3))])
    camera = Camera((0, 0), (1, 0), fov=90)
    result = render(build("bvh", scene), camera, 20, 5, progress=False)
    assert result.image.shape == (5, 20, 3)
    assert (result.image == result.image[0]).all()                 # every row the same
    assert set(np.unique(result.primitive[0]).tolist()) == {-1, 0, 1}   # the fan is wider than B


def test_cli_render_writes_image_and_heatmap(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, heat = tmp_path / "image.png", tmp_path / "heat.png"
    assert main(["render", "bvh-3d", "--size", "40x30", "--out", str(out), "--heatmap", str(heat),
                 "--metric", "box_tests"]) == 0
    assert Image.open(out).size == (40, 30)
    heat_image = Image.open(heat)
    assert heat_image.size[0] > 40 and heat_image.size[1] > 30     # the map, the colour bar, the scale
    assert "box tests" in capsys.readouterr().out
    assert main(["render", "bvh-3d", "--size", "40x30", "--out", str(out)]) == 1       # exists: no --force
    assert "--force" in capsys.readouterr().err
    assert main(["render", "bvh-3d", "--size", "40x30", "--out", str(out), "--force", "--structure", "grid",
                 "--shading", "depth"]) == 0


def test_cli_render_a_mesh_file_and_a_2d_lesson(tmp_path: Path) -> None:
    mesh = tmp_path / "torus.ply"
    meshes.torus(1.0, 12).export(mesh)
    assert main(["render", str(mesh), "--size", "24x24", "--out", str(tmp_path / "t.png")]) == 0
    assert main(["render", "bvh-ordering", "--size", "32x8", "--out", str(tmp_path / "l.png")]) == 0
    assert Image.open(tmp_path / "l.png").size == (32, 8)


@pytest.mark.parametrize("argv,message", [
    (["missing.obj"], "no such mesh file"),
    (["bvh-3d", "--size", "12"], "--size"),
    (["bvh-3d", "--size", "0x10"], "--size"),
    (["bvh-3d", "--structure", "quadtree9"], "unknown structure"),
    (["bvh-3d", "--metric", "joules"], "--metric"),
    (["no-such-lesson"], "no such lesson"),
])
def test_cli_render_bad_input_is_one_line(argv: list[str], message: str, tmp_path: Path,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["render", *argv, "--out", str(tmp_path / "x.png")]) == 1
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err
    assert not (tmp_path / "x.png").exists()
