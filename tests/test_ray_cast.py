"""The ray-cast lesson: the first slide's loop, pixel by pixel, in the slide's order, with the image beside it."""

from __future__ import annotations

import numpy as np
import pytest

from lessons.loader import builtin_lessons, find_lesson
from lessons.runner import run_lesson
from raycaster.camera import construct_ray_through_pixel, ray_cast
from raycaster.events import EventKind
from raycaster.ray_cast_trace import PSEUDOCODE
from viz.drawlist.glyphs import Rect
from viz.drawlist.items import draw_list
from viz.drawlist.layout import layout
from viz.gl.camera import camera_3d
from viz.drawlist.marks import GridMark, ImageMark, mark_glyphs
from viz.drawlist.marks.image import pixel_rect

SIZE = (1920, 1080)


def glyphs_of(dl, lay):
    """The marks' glyphs as the PNG renderer makes them (3D: through the frame's own projection)."""
    project = (lambda points: camera_3d(dl, lay).project(points)[0]) if dl.dim == 3 else None
    return mark_glyphs(dl, lay, project)


@pytest.fixture(scope="module")
def run():
    return run_lesson(find_lesson("ray-cast"))


def camera_and_size(run):
    spec = run.queries[0].spec.image
    return spec.camera.to_camera(), spec.width, spec.height


def test_first_lesson_by_order() -> None:
    lessons = sorted(builtin_lessons(), key=lambda lesson: lesson.spec.order)
    assert lessons[0].id == "ray-cast"


def test_pseudocode_is_the_slides(run) -> None:
    trace = run.queries[0].trace
    assert trace.pseudocode == PSEUDOCODE
    assert "    for( int j=0 ; j<height ; j++ ) for( int i=0 ; i<width ; i++ )" in PSEUDOCODE
    lines = {e.data["stage"]: trace.pseudocode[e.line - 1].strip() for e in trace.events if e.line is not None}
    assert lines["image"] == "Image image( width , height );"
    assert lines["construct"] == "Ray< 3 > ray = ConstructRayThroughPixel( camera , i , j );"
    assert lines["find"] == "Intersection hit = FindIntersection( ray , scene );"
    assert lines["color"] == "image[i][j] = GetColor( hit );"
    assert lines["return"] == "return image;"


def test_events_in_the_slides_order(run) -> None:
    """j outer, i inner; each pixel: construct, find, colour."""
    camera, width, height = camera_and_size(run)
    events = run.queries[0].trace.events
    assert events[0].kind is EventKind.SETUP and events[0].line is None   # step 0: the scene, nothing cast
    assert events[1].data["stage"] == "image" and events[-1].kind is EventKind.DONE
    pixels = events[2:-1]
    expected = [((i, j), stage) for j in range(height) for i in range(width) for stage in ("construct", "find", "color")]
    assert [(tuple(e.data["pixel"]), e.data["stage"]) for e in pixels] == expected
    for e in pixels:   # each event's own ray: through its pixel
        i, j = e.data["pixel"]
        ray = construct_ray_through_pixel(camera, i, j, width, height)
        assert e.data["ray"]["origin"] == ray.origin.tolist() and e.data["ray"]["direction"] == ray.direction.tolist()


def test_colors_equal_a_direct_cast(run) -> None:
    """Differential: every pixel's colour is what :func:`ray_cast` gives that pixel."""
    camera, width, height = camera_and_size(run)
    direct = ray_cast(camera, run.structure, width, height, shading="normals")
    colored = [e for e in run.queries[0].trace.events if e.data.get("stage") == "color"]
    assert len(colored) == width * height
    for e in colored:
        i, j = e.data["pixel"]
        assert tuple(e.data["color"]) == tuple(int(c) for c in direct.image[j, i]), (i, j)
        hit = direct.primitive[j, i]
        assert e.data["label"] == (run.scene[int(hit)].label if hit >= 0 else None), (i, j)
    assert any(e.data["label"] is None for e in colored) and len({e.data["label"] for e in colored}) >= 3


def test_draw_list_uses_each_events_ray(run) -> None:
    trace = run.queries[0].trace
    camera, width, height = camera_and_size(run)
    assert draw_list(run.scene, run.structure, trace, 0).ray is None   # the setup: no ray made yet
    assert draw_list(run.scene, run.structure, trace, 1).ray is None   # the empty image: no ray yet either
    for step in (2, 3, 50, len(trace.events) - 2):
        e = trace.events[step]
        dl = draw_list(run.scene, run.structure, trace, step)
        direction = np.subtract(dl.ray.end, dl.ray.origin)
        wanted = np.asarray(e.data["ray"]["direction"])
        assert np.allclose(dl.ray.origin, camera.eye)
        assert np.allclose(direction / np.linalg.norm(direction), wanted)
        if e.best is not None:   # the hit marker is on this pixel's ray
            assert np.allclose(dl.ray.hit, camera.eye + e.best[0] * wanted)


def test_image_panel_shows_exactly_the_pixels_done(run) -> None:
    trace = run.queries[0].trace
    _, width, height = camera_and_size(run)
    for step in range(0, len(trace.events), 7):
        dl = draw_list(run.scene, run.structure, trace, step)
        lay = layout(dl, *SIZE)
        if step == 0:   # the setup frame: the scene and the camera, no image yet
            assert not any(isinstance(m, (ImageMark, GridMark)) for m in dl.marks)
            continue
        image = next(m for m in dl.marks if isinstance(m, ImageMark))
        done = [e for e in trace.events[: step + 1] if e.data.get("stage") == "color"]
        assert len(image.colors) == len(done)
        glyphs = glyphs_of(dl, lay)
        filled = {(round(g.x0), round(g.y0)): g.fill for g in glyphs.items
                  if isinstance(g, Rect) and g.group == "mark-image" and g.fill is not None
                  and g.fill_alpha == 1.0}
        for k, e in enumerate(done):
            i, j = e.data["pixel"]
            x0, y0, _, _ = pixel_rect(image, lay, i, j)
            assert filled.pop((round(x0), round(y0))) == tuple(c / 255 for c in e.data["color"])
        assert not filled, f"step {step}: pixels filled that are not done"
        current = trace.events[step].data.get("pixel")
        outlined = [g for g in glyphs.items if g.group == "mark-image-current"]
        assert (len(outlined) == 1) == (current is not None)
        grid = next(m for m in dl.marks if isinstance(m, GridMark))
        assert (grid.columns, grid.rows) == (width, height) and grid.current == (tuple(current) if current else None)
        assert grid.colors == image.colors   # the image plane in the scene fills as the panel does


def test_image_panel_inside_the_picture(run) -> None:
    trace = run.queries[0].trace
    dl = draw_list(run.scene, run.structure, trace, 3)
    lay = layout(dl, *SIZE)
    x0, y0, x1, y1 = lay.draw
    for g in glyphs_of(dl, lay).items:
        if isinstance(g, Rect) and g.group and g.group.startswith("mark-image"):
            assert x0 <= g.x0 and g.x1 <= x1 + 1 and y0 <= g.y0 and g.y1 <= y1, g


LESSON_2D = """id = "bad-image"
title = "x"
slides = ["Ray Casting"]

[[scene.shapes]]
kind = "segment"
label = "A"
a = [1.0, -1.0]
b = [1.0, 1.0]

[structure]
kind = "naive"

[[queries]]
image = { width = 4, height = 3, camera = { eye = [0.0, 0.0, 5.0] } }
"""

LESSON_NO_CAMERA = """id = "bad-image"
title = "x"
slides = ["Ray Casting"]

[[scene.shapes]]
kind = "sphere"
label = "A"
center = [0.0, 0.0, 0.0]
radius = 1.0

[structure]
kind = "naive"

[[queries]]
image = { width = 4, height = 3 }
"""


@pytest.mark.parametrize("text, message", [
    (LESSON_2D, "queries[0].image: an image query needs a 3D scene"),
    (LESSON_NO_CAMERA, "queries[0].image.camera: an image query needs a camera"),
    (LESSON_NO_CAMERA.replace("width = 4", "width = 400"), "queries[0].image.width: input should be less than or equal to 16"),
    (LESSON_NO_CAMERA.replace("image = {", "ray = { origin = [0.0, 0.0, 3.0], direction = [0.0, 0.0, -1.0] }\n"
                              "image = {"), "exactly one of 'ray', 'point', 'image' or 'build = true'"),
])
def test_a_bad_image_query_is_one_line(tmp_path, capsys, text: str, message: str) -> None:
    from viz.cli import main

    path = tmp_path / "bad-image.toml"
    path.write_text(text, encoding="utf-8")
    assert main(["trace", str(path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0], err
    assert message in err[0], err[0]
