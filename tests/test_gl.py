"""The OpenGL renderer: PNGs that decode, straight alpha, colours, DPI, 3D, golden frames.

Golden frames live in tests/golden/ and are compared with a tolerance on
llvmpipe; they are rewritten only with ``RAYVIZ_UPDATE_GOLDEN=1``.
"""

from __future__ import annotations

import dataclasses
import os
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from lessons.loader import find_lesson
from lessons.runner import run_lesson
from raycaster import meshes
from raycaster.camera import Camera
from raycaster.geometry import AABB
from viz.drawlist import style
from viz.drawlist.items import STATE_CODES, DrawList, RayItem, ShapeItem, State, VolumeItem, draw_list

GOLDEN = Path(__file__).parent / "golden"
UPDATE = os.environ.get("RAYVIZ_UPDATE_GOLDEN") == "1"
SIZE = (640, 360)


@pytest.fixture(scope="module")
def renderer():
    from viz.gl import FrameRenderer

    try:
        r = FrameRenderer()
    except RuntimeError as error:   # no EGL on this machine: nothing here can run
        pytest.skip(str(error))
    yield r
    r.close()


@lru_cache(maxsize=None)
def _run(lesson_id: str):
    return run_lesson(find_lesson(lesson_id))


def lesson_frame(lesson_id: str, step: int, query: int = 0) -> DrawList:
    """The draw list of a lesson's step (negative: from the end), with its title and section caption."""
    run = _run(lesson_id)
    trace = run.queries[query].trace
    step = step % len(trace.events)
    keys = sum(1 for e in trace.events[: step + 1] if e.key)
    sections = [s for s in run.lesson.spec.sections if s.query == query + 1 and s.step <= max(keys, 1)]
    camera = run.lesson.spec.camera
    return draw_list(run.scene, run.structure, trace, step, title=run.lesson.spec.title,
                     caption=sections[-1].caption if sections else "",
                     camera=camera.to_camera() if camera is not None else None)


def near(pixels: np.ndarray, color: tuple[float, float, float], tolerance: int = 12) -> np.ndarray:
    """A mask of pixels within ``tolerance`` (per channel, 0..255) of ``color``."""
    target = np.array([round(255 * c) for c in color])
    return np.all(np.abs(pixels[..., :3].astype(int) - target) <= tolerance, axis=-1)


def draw_box(image: Image.Image, dl: DrawList) -> np.ndarray:
    """The pixels of the drawing area (where the scene is, without legend and text)."""
    from viz.drawlist.layout import layout

    x0, y0, x1, y1 = (round(v) for v in layout(dl, *image.size).draw)
    return np.asarray(image)[y0:y1, x0:x1]


def one_segment(state: State = State.HIT) -> DrawList:
    """Nothing but one thick segment: every partially covered pixel is an edge of it."""
    view = AABB(np.array([0.0, 0.0]), np.array([10.0, 10.0]))
    shape = ShapeItem(0, "", {"kind": "segment", "a": [1.0, 2.0], "b": [9.0, 7.5]}, state)
    return DrawList(2, view, [shape], [], [], None, "", "", "", 0, 0, legend=[])


def big_mesh_frame() -> DrawList:
    """A 81,920-triangle displaced icosphere, some of it tested, in a box, with a ray."""
    mesh = meshes.displaced_icosphere(6, 1.0, 0.03, 0)
    triangles = np.asarray(mesh.vertices)[np.asarray(mesh.faces)]
    centers = triangles.mean(axis=1)
    states = np.zeros(len(triangles), dtype=np.int8)
    states[centers[:, 0] > 0.4] = STATE_CODES.index(State.MISSED)
    states[(centers[:, 0] > 0.4) & (centers[:, 2] > 0.6)] = STATE_CODES.index(State.HIT)
    view = AABB(np.full(3, -1.2), np.array([1.2, 1.2, 2.6]))
    box = VolumeItem(0, "1", (-1.05,) * 3, (1.05,) * 3, 0, State.HIT, True)
    ray = RayItem((0.7, 0.3, 2.5), (0.4, 0.2, -1.2), None, (0.62, 0.27, 0.75))
    camera = Camera((3.0, 2.0, 4.5), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 40.0)
    return DrawList(3, view, [], [box], [], ray, "A displaced icosphere", "", "", 0, 1,
                    triangles=triangles, triangle_states=states, camera=camera)


# ---------------------------------------------------------------- files

def test_png_decodes_with_size_mode_and_dpi(renderer, tmp_path):
    from viz.gl import render_png

    path = render_png(lesson_frame("bsp-example-3", 5), tmp_path / "frame.png", size=SIZE, dpi=144,
                      renderer=renderer)
    with Image.open(path) as image:
        image.load()
        assert image.format == "PNG"
        assert image.size == SIZE
        assert image.mode == "RGBA"
        assert image.info["dpi"] == pytest.approx((144, 144), abs=0.5)


def test_render_png_without_a_renderer_makes_its_own(tmp_path):
    from viz.gl import render_png

    try:
        path = render_png(one_segment(), tmp_path / "own.png", size=(64, 48), dpi=300)
    except RuntimeError as error:
        pytest.skip(str(error))
    with Image.open(path) as image:
        assert image.size == (64, 48)
        assert image.info["dpi"] == pytest.approx((300, 300), abs=0.5)


@pytest.mark.parametrize("size", [(15, 100), (100, 15), (3841, 1080), (1920, 2161), (0, 0), (-5, 100)])
def test_invalid_size_raises(renderer, tmp_path, size):
    from viz.gl import render_png

    with pytest.raises(ValueError, match="size"):
        renderer.render(one_segment(), size)
    with pytest.raises(ValueError):
        render_png(one_segment(), tmp_path / "bad.png", size=size, renderer=renderer)
    assert not (tmp_path / "bad.png").exists()


def test_smallest_and_largest_sizes(renderer):
    dl = lesson_frame("bvh-ordering", -1)
    assert renderer.render(dl, (16, 16)).size == (16, 16)
    big = renderer.render(dl, (3840, 2160))
    assert big.size == (3840, 2160)
    assert near(draw_box(big, dl), style.HIT_COLOR, 8).any()


# ---------------------------------------------------------------- alpha

def test_opaque_frames_have_full_alpha(renderer):
    image = np.asarray(renderer.render(lesson_frame("bvh-ordering", -1), SIZE))
    assert (image[..., 3] == 255).all()
    assert (image[0, 0, :3] == [round(255 * c) for c in style.BACKGROUND]).all()


def test_transparent_corners_are_clear_and_edges_not_darkened(renderer):
    dl = one_segment(State.HIT)
    image = renderer.render(dl, SIZE, transparent=True)
    pixels = np.asarray(image)
    for corner in (pixels[0, 0], pixels[0, -1], pixels[-1, 0], pixels[-1, -1]):
        assert corner[3] == 0
    scene = draw_box(image, dl)
    edge = (scene[..., 3] > 10) & (scene[..., 3] < 245)
    assert edge.sum() > 50, "antialiasing should leave partially covered pixels along the segment"
    # Straight alpha: an edge pixel has the stroke's own colour, not colour * coverage.
    color = np.array([round(255 * c) for c in style.look(State.HIT).color])
    error = np.abs(scene[edge][:, :3].astype(int) - color).max(axis=1)
    assert np.percentile(error, 95) <= 16, "edge colours are darkened: not un-premultiplied"


def test_transparent_frame_over_white_matches_the_opaque_frame(renderer):
    dl = lesson_frame("bsp-example-3", 5)
    opaque = np.asarray(renderer.render(dl, SIZE)).astype(int)
    clear = renderer.render(dl, SIZE, transparent=True)
    over_white = Image.alpha_composite(Image.new("RGBA", SIZE, (255, 255, 255, 255)), clear)
    difference = np.abs(np.asarray(over_white).astype(int) - opaque)[..., :3]
    assert (opaque[..., :3] < 250).any(axis=-1).mean() > 0.01   # not equal for being blank
    assert difference.mean() < 0.5
    assert (difference.max(axis=-1) > 8).mean() < 0.001


# ---------------------------------------------------------------- colours and text

def test_hit_shape_and_best_hit_have_their_colours(renderer):
    import dataclasses

    dl = dataclasses.replace(lesson_frame("bvh-ordering", -1), layout="picture")   # C is hit: the ray's closest hit
    assert any(s.state is State.CLOSEST for s in dl.shapes) and dl.ray.hit is not None
    scene = draw_box(renderer.render(dl, SIZE), dl)
    closest = style.look(State.CLOSEST)
    assert near(scene, closest.color).sum() > 40 and near(scene, style.fill_color(closest)).sum() > 100
    assert near(scene, style.HIT_COLOR).sum() > 8   # the marker: a 3-pixel dot at this size


def test_every_state_colour_shows_in_the_legend(renderer):
    from viz.drawlist.layout import layout

    dl = lesson_frame("bsp-example-3", 5)
    image = np.asarray(renderer.render(dl, SIZE))
    x0, y0, x1, y1 = (round(v) for v in layout(dl, *SIZE).legend)
    legend = image[y0:y1, x0:x1]
    for state, _ in dl.legend:
        assert near(legend, style.look(state).color, 20).any(), state


def test_text_is_drawn_and_long_captions_wrap(renderer):
    from viz.gl.text import text_width, wrap

    dl = lesson_frame("bsp-example-3", 5)
    dl.caption = "A very long caption that goes on and on " * 6
    image = np.asarray(renderer.render(dl, SIZE))
    bottom = image[int(0.85 * SIZE[1]):, :, :3]
    assert (bottom < 100).all(axis=-1).sum() > 200, "narration and caption text should be dark pixels"
    lines = wrap(dl.caption, 13, 600)
    assert len(lines) > 2
    assert all(text_width(line, 13) <= 600 for line in lines)


def test_pending_names_get_a_dashed_box(renderer):
    dl = lesson_frame("bsp-example-3", 5)   # split lines 3 and 4 wait on the stack
    assert any(v.pending for v in dl.volumes)
    marked = draw_box(renderer.render(dl, (960, 540)), dl)
    dl.volumes = [dataclasses.replace(v, pending=False) for v in dl.volumes]
    plain = draw_box(renderer.render(dl, (960, 540)), dl)
    changed = np.any(marked != plain, axis=-1)
    assert changed.sum() > 40, "a box round each pending name"
    assert near(marked[changed][None], style.PENDING_COLOR, 60).sum() > 20, "in the pending colour"


def test_a_renderer_serves_many_sizes_and_frames(renderer):
    for size, step in (((320, 180), 0), ((800, 450), 3), ((320, 180), -1)):
        assert renderer.render(lesson_frame("bsp-example-1", step), size).size == size


# ---------------------------------------------------------------- 3D

def test_3d_lesson_frame_draws_the_mesh_in_the_middle(renderer):
    dl = lesson_frame("ray-triangle", 0)
    assert dl.dim == 3 and dl.triangles is not None
    scene = draw_box(renderer.render(dl, SIZE), dl)
    h, w = scene.shape[:2]
    middle = scene[h // 3: 2 * h // 3, w // 3: 2 * w // 3]
    background = near(middle, style.BACKGROUND, 3)
    assert (~background).mean() > 0.1
    assert near(middle, style.look(State.TESTING).color, 120).any()


def test_3d_mesh_of_80k_triangles_renders(renderer):
    dl = big_mesh_frame()
    assert len(dl.triangles) > 50_000
    renderer.render(dl, (960, 540))   # first frame: uploads the mesh
    image = renderer.render(dl, (960, 540))   # its speed: benchmarks/export_fps.py, not a unit test
    scene = draw_box(image, dl)
    h, w = scene.shape[:2]
    middle = scene[h // 3: 2 * h // 3, w // 3: 2 * w // 3]
    assert (~near(middle, style.BACKGROUND, 3)).mean() > 0.5
    assert near(scene, style.HIT_COLOR, 10).any(), "the best hit marker"


def test_3d_sphere_shapes_and_empty_frames(renderer):
    view = AABB(np.full(3, -2.0), np.full(3, 2.0))
    sphere = ShapeItem(0, "S", {"kind": "sphere", "center": [0.0, 0.0, 0.0], "radius": 1.0}, State.HIT,
                       label_at=(0.0, 0.0, 0.0))
    dl = DrawList(3, view, [sphere], [], [], None, "", "", "", 0, 1,
                  camera=Camera((0.0, 0.0, 6.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), 40))
    scene = draw_box(renderer.render(dl, SIZE), dl)
    assert near(scene, style.look(State.HIT).color, 60).sum() > 1000
    empty = DrawList(2, AABB(np.zeros(2), np.ones(2)), [], [], [], None, "", "", "", 0, 0)
    assert renderer.render(empty, (64, 64)).size == (64, 64)


# ---------------------------------------------------------------- golden frames

GOLDEN_FRAMES = [("bsp-example-3", 5), ("bvh-ordering", -1), ("ray-triangle", 0)]


@pytest.mark.parametrize("lesson_id,step", GOLDEN_FRAMES)
def test_golden_frame(renderer, lesson_id, step):
    dl = lesson_frame(lesson_id, step)
    image = renderer.render(dl, (960, 540))
    path = GOLDEN / f"{lesson_id}-step{dl.step}.png"
    if UPDATE:
        GOLDEN.mkdir(exist_ok=True)
        image.save(path)
        return
    if not path.exists():
        pytest.fail(f"missing golden frame {path}; generate it with "
                    "RAYVIZ_UPDATE_GOLDEN=1 .venv/bin/python -m pytest tests/test_gl.py -k golden, then look at it")
    with Image.open(path) as golden:
        expected = np.asarray(golden.convert("RGBA")).astype(int)
    actual = np.asarray(image).astype(int)
    assert actual.shape == expected.shape
    difference = np.abs(actual - expected)
    assert difference.mean(axis=(0, 1)).max() < 2.0, "frame differs from its golden: mean difference"
    assert (difference.max(axis=-1) > 48).mean() < 0.001, "frame differs from its golden: >0.1% pixels changed"


def test_a_compact_frame_is_the_drawing_alone(renderer):
    """Compare panes: no title, legend or narration; the drawing fills the frame, labels twice as large."""
    import dataclasses

    from viz.drawlist.layout import COMPACT_ZOOM, layout

    dl = lesson_frame("bsp-example-3", 5)
    compact = dataclasses.replace(dl, compact=True)
    full, small = layout(dl, *SIZE), layout(compact, *SIZE)
    assert small.scale > full.scale and small.unit == pytest.approx(COMPACT_ZOOM * full.unit)
    image = np.asarray(renderer.render(compact, SIZE).convert("RGB"), dtype=int)
    background = np.array(style.BACKGROUND[:3]) * 255
    x0, y0, x1, y1 = (round(v) for v in full.legend)   # the slide's legend, left of the compact scene
    x1 = min(x1, round(float(small.to_pixels(np.array(dl.view.lo[:2]))[0, 0])) - 2)
    legend_ink = np.abs(image[y0:y1, x0:x1] - background).sum(axis=2) > 60
    full_ink = np.abs(np.asarray(renderer.render(dl, SIZE).convert("RGB"), dtype=int)[y0:y1, x0:x1]
                      - background).sum(axis=2) > 60
    assert legend_ink.mean() < 0.5 * full_ink.mean()   # the scene may reach there, the panels are gone
    words = dataclasses.replace(compact, title="A TITLE", narration="Some narration", caption="A caption")
    assert np.array_equal(np.asarray(renderer.render(words, SIZE)), np.asarray(renderer.render(
        dataclasses.replace(compact, title="", narration="", caption="", counter=""), SIZE)))   # no text around it
