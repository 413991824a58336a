"""The live 3D view offscreen (EGL): instanced boxes, the live painter, back-face culling, the canvas's switch.

The live painter must draw what the exporter draws (less the text), upload
the mesh once, and put every box in one instanced draw call; the canvas shows
live frames while the camera moves and the exporter's frame once it rests.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

LESSON = "bvh-3d"


@pytest.fixture(scope="module")
def gl_context():
    import moderngl

    try:
        ctx = moderngl.create_standalone_context(backend="egl", require=330)
    except Exception as error:  # pragma: no cover - no EGL here
        pytest.fail(f"no EGL context: {error}")
    yield ctx
    ctx.release()


def _state(max_depth: int = 64):
    from lessons.loader import find_lesson
    from viz.viewer.actions.query import from_lesson

    state = from_lesson(find_lesson(LESSON))
    state.view.max_depth = max_depth
    return state


def ink(pixels: np.ndarray, rect: tuple[int, int, int, int] | None = None) -> float:
    """The share of the pixels (within ``rect``: x0, y0, x1, y1) that are not the white background.

    Two frames that are the same because both are blank prove nothing: a
    frame of the lesson's mesh and boxes inks about 15% of its 3D rectangle.
    """
    if rect is not None:
        x0, y0, x1, y1 = rect
        pixels = pixels[y0:y1, x0:x1]
    return float((np.asarray(pixels)[..., :3] < 250).any(axis=-1).mean())


@pytest.mark.parametrize("depth", [0, 1, 2, 3, 64])
def test_one_instance_per_box_shown_at_the_depth_filter(depth):
    from viz.gl.instanced import box_instances, shown_volumes

    state = _state(depth)
    state.query.player.seek(8)
    dl = state.drawlist()
    shown = shown_volumes(dl)
    instances, batches = box_instances(shown, 1.0)
    nodes = [n for n in state.query.structure.nodes() if n.bounds is not None and not n.bounds.is_empty]
    assert len(dl.volumes) == sum(1 for n in nodes if n.depth <= depth)
    assert len(instances) == len(shown) == len(dl.volumes)   # bvh-3d: few enough boxes to show them all
    assert batches == len({v.state for v in shown})
    by_node = {v.node: v for v in shown}
    assert {tuple(np.round(r[:3], 5)) for r in instances} == \
        {tuple(np.round(np.float32(v.lo), 5)) for v in by_node.values()}


def test_a_big_tree_shows_only_the_boxes_the_ray_touched(gl_context):
    from viz.drawlist import style
    from viz.gl.instanced import box_instances, shown_volumes
    from viz.gl.live import LivePainter

    state = _state()
    live = LivePainter(gl_context)
    for stop in (8, state.query.player.position[1]):   # part way down the tree; the end (with prunes and misses)
        state.query.player.seek(stop)
        dl = state.drawlist()
        assert shown_volumes(dl) is dl.volumes   # a small tree: every box
        # What the ray touched, from the trace itself: the root and every node its events name so far.
        events = state.query.player.trace.events[: state.query.player.step + 1]
        touched = {0} | {e.node for e in events if e.node is not None}
        assert len(touched) > 3
        by_node = {v.node: v for v in dl.volumes}
        quiet = [v for v in dl.volumes if v.node not in touched]   # untested or skipped: never near the ray
        assert quiet and touched <= set(by_node)
        dl = replace(dl, volumes=dl.volumes + quiet * (style.MAX_3D_QUIET_BOXES // len(quiet) + 1))   # a big tree
        shown = shown_volumes(dl)
        assert sorted(v.node for v in shown) == sorted(touched), stop   # each touched box once, nothing else
        instances, _ = box_instances(shown, 1.0)
        assert {tuple(r[:3]) for r in instances} == {tuple(np.float32(by_node[n].lo)) for n in touched}
        calls = live.solid.boxes.draw_calls   # and what the live view draws: those boxes, in one call
        live.render(dl, (320, 200))
        assert live._boxes[2].count == len(touched) and live.solid.boxes.draw_calls == calls + 1
    live.close()


def test_all_boxes_go_in_one_instanced_draw_call(gl_context):
    from viz.gl.live import LivePainter

    state = _state()
    state.query.player.seek(10)
    live = LivePainter(gl_context)
    calls = live.solid.boxes.draw_calls
    live.render(state.drawlist(), (640, 400))
    assert live.solid.boxes.draw_calls == calls + 1 and live._boxes[2].count == len(state.drawlist().volumes)
    live.close()


def test_live_frame_is_the_exported_frame_without_the_text(gl_context):
    """With the exporter's MSAA the live view draws the 3D rectangle pixel for pixel as the exporter."""
    from viz.gl import FrameRenderer
    from viz.gl.live import LivePainter

    state = _state()
    state.query.player.seek(12)
    dl = state.drawlist()
    still = np.asarray(FrameRenderer(ctx=gl_context).render(dl, (720, 480))).astype(int)
    live = LivePainter(gl_context, samples=4)
    _, cam = live.render(dl, (720, 480))
    frame = live.read().astype(int)
    x0, y0, x1, y1 = cam.rect
    assert ink(frame, cam.rect) > 0.05 and ink(still, cam.rect) > 0.05   # the same, and not for being blank
    difference = np.abs(frame[y0:y1, x0:x1] - still[y0:y1, x0:x1])
    assert difference.mean() < 0.5 and (difference.max(axis=2) > 48).mean() < 0.001
    assert live.culled   # even without the sphere's back faces
    assert (frame[: y0 - 10] >= 250).all()   # no title: the text is left out
    live.close()


def test_live_painter_uploads_the_mesh_once_and_colours_per_step(gl_context):
    from viz.gl.live import LivePainter
    from viz.viewer.orbit import orbit

    state = _state()
    live = LivePainter(gl_context)
    dl = state.drawlist()
    first = live.render(dl, (320, 200))[0]
    first_pixels = live.read()
    for k in range(5):   # the camera moves: nothing is uploaded again
        dl.camera = orbit(dl.camera, 10.0, 2.0)
        live.render(dl, (320, 200))
    assert live.uploads == {"mesh": 1, "colors": 1, "boxes": 1}
    assert not np.array_equal(live.read(), first_pixels)
    state.query.player.seek(20)
    live.render(state.drawlist(), (320, 200))   # a new step: its colours and boxes, not the mesh
    assert live.uploads == {"mesh": 1, "colors": 2, "boxes": 2}
    assert live.texture is first   # the same texture, drawn again
    live.close()


def test_the_ray_and_markers_reuse_their_buffers_from_frame_to_frame(gl_context):
    from viz.gl.live import LivePainter
    from viz.viewer.orbit import orbit

    state = _state()
    state.query.player.seek(state.query.player.position[1])   # the end: a hit, its marker and the ray
    live = LivePainter(gl_context)
    dl = state.drawlist()
    live.render(dl, (320, 200))
    made = live.solid.scratch.made
    assert made >= 3   # the ray, its hidden part and the markers
    for k in range(4):
        dl.camera = orbit(dl.camera, 15.0, 0.0)
        live.render(dl, (320, 200))
        pixels = live.read()
    assert live.solid.scratch.made == made and ink(pixels) > 0.05
    fresh = LivePainter(gl_context)   # the same frame from new buffers: the same picture
    fresh.render(dl, (320, 200))
    assert np.array_equal(fresh.read(), pixels)
    fresh.close()
    live.close()


def test_scratch_buffers_are_written_over_and_grow_when_outgrown(gl_context):
    from viz.gl.scratch import MIN_BYTES, Scratch
    from viz.gl.shaders import FRAGMENT_2D, VERTEX_2D

    program = gl_context.program(vertex_shader=VERTEX_2D, fragment_shader=FRAGMENT_2D)
    other = gl_context.program(vertex_shader=VERTEX_2D, fragment_shader=FRAGMENT_2D)
    layout = ("2f 4f", "in_pos", "in_color")
    scratch = Scratch(gl_context)
    rows = np.arange(18, dtype=np.float32).reshape(3, 6)
    vao, count = scratch.vertex_array("a", program, rows, layout)
    assert count == 3 and scratch.made == 1
    again, count = scratch.vertex_array("a", program, rows[:2], layout)
    assert again is vao and count == 2 and scratch.made == 1
    assert np.frombuffer(scratch._slots["a"][0].read(), np.float32)[:12].tolist() == rows[:2].ravel().tolist()
    big = np.ones((MIN_BYTES // 24 * 3, 6), np.float32)   # more than the first buffer holds
    grown, count = scratch.vertex_array("a", program, big, layout)
    assert grown is not vao and count == len(big) and scratch.made == 2
    scratch.vertex_array("b", program, rows, layout)   # another use, another program: their own
    scratch.vertex_array("a", other, rows, layout)
    assert scratch.made == 4
    empty, count = scratch.vertex_array("b", program, np.zeros((0, 6), np.float32), layout)
    assert count == 0 and scratch.made == 4
    scratch.release()
    assert scratch._slots == {}
    program.release()
    other.release()


def test_canvas_goes_live_while_the_camera_moves_and_still_once_it_rests(gl_context, monkeypatch):
    from viz.viewer.canvas import GL_UV, IMAGE_UV, Canvas
    from viz.viewer.view3d import orbit_view

    state = _state()
    canvas = Canvas(gl_context)
    state.window.canvas = canvas
    monkeypatch.setattr("viz.viewer.canvas.SETTLE_S", 3600.0)   # the camera never rests...
    canvas.update(state, (480, 320))
    assert canvas.mode == "still" and canvas.uv == IMAGE_UV and canvas.renders == 1
    orbit_view(state, 30.0, 0.0)
    texture = canvas.update(state, (480, 320))
    assert canvas.mode == "live" and canvas.uv == GL_UV and texture is canvas.live.texture
    assert canvas.renders == 1 and canvas.live_frames == 1
    canvas.update(state, (480, 320))   # nothing changed: nothing drawn
    assert canvas.live_frames == 1
    state.query.player.seek(3)                # a step while it moves: a live frame of that step
    canvas.update(state, (480, 320))
    assert canvas.live_frames == 2 and canvas.live.uploads["colors"] == 2
    monkeypatch.setattr("viz.viewer.canvas.SETTLE_S", 0.0)      # ...until it has
    canvas.update(state, (480, 320))
    assert canvas.mode == "still" and canvas.renders == 2
    assert canvas.camera3d.rect == canvas.live.render(canvas.drawlist(state), (480, 320))[1].rect
    state.view.max_depth = 1                 # the depth filter: a new still frame
    canvas.update(state, (480, 320))
    assert canvas.renders == 3
    canvas.close()


def test_a_frame_drawn_into_a_window_framebuffer_is_the_texture_frame_at_its_place(gl_context):
    """``render(into=...)`` draws the same pixels, at the offset asked, and leaves the rest alone."""
    from viz.gl.live import LivePainter

    state = _state()
    state.query.player.seek(12)
    dl = state.drawlist()
    live = LivePainter(gl_context)
    _, cam = live.render(dl, (320, 200))
    alone = live.read().astype(int)
    assert ink(alone, cam.rect) > 0.05
    window = gl_context.framebuffer([gl_context.texture((640, 400), 4)], gl_context.depth_renderbuffer((640, 400)))
    window.clear(0.2, 0.1, 0.3, 1.0)
    texture, placed = live.render(dl, (320, 200), into=(window, (100, 50)))
    assert texture is None and placed.rect == cam.rect   # clicks map through the same camera
    pixels = np.frombuffer(window.read(components=4), np.uint8).reshape(400, 640, 4)[::-1].astype(int)
    top = 400 - 50 - 200   # GL's y = 50 is the bottom of the frame
    assert np.abs(pixels[top:top + 200, 100:420] - alone).max() <= 1
    outside = np.ones((400, 640), bool)
    outside[top:top + 200, 100:420] = False
    assert np.abs(pixels[0, 0] - [51, 26, 77, 255]).max() <= 1
    assert (pixels[outside] == pixels[0, 0]).all()   # not a pixel outside the frame changed
    window.release()
    live.close()


def test_the_canvas_leaves_a_live_frame_for_the_window_and_draws_it_where_placed(gl_context, monkeypatch):
    from viz.viewer.canvas import Canvas
    from viz.viewer.view3d import orbit_view

    state = _state()
    window = gl_context.framebuffer([gl_context.texture((640, 480), 4)], gl_context.depth_renderbuffer((640, 480)))
    bound = gl_context.fbo
    window.use()
    monkeypatch.setattr(type(gl_context), "screen", property(lambda ctx: window))   # as the window's would be
    canvas = Canvas(gl_context, direct=True)
    state.window.canvas = canvas
    monkeypatch.setattr("viz.viewer.canvas.SETTLE_S", 3600.0)
    assert canvas.update(state, (320, 240), into_window=True) is not None   # a still frame: a texture
    orbit_view(state, 30.0, 0.0)
    assert canvas.update(state, (320, 240), into_window=True) is None
    assert canvas.mode == "live" and canvas.pending is not None and canvas.camera3d is not None
    assert not canvas.draw_into_window(480)   # not placed yet: nothing drawn
    canvas.update(state, (320, 240), into_window=True)
    canvas.place((40.0, 100.0))
    window.clear(0.0, 0.0, 0.0, 1.0)
    assert canvas.draw_into_window(480) and canvas.pending is None and canvas.window_frames == 1
    pixels = np.frombuffer(window.read(components=3), np.uint8).reshape(480, 640, 3)[::-1]
    frame = pixels[100:340, 40:360]
    assert (frame >= 250).all(axis=2).mean() > 0.3   # the white background of the view, with the mesh on it
    assert not (frame >= 250).all()
    pixels_out = np.concatenate([pixels[:100].reshape(-1, 3), pixels[340:].reshape(-1, 3)])
    assert (pixels_out == 0).all()
    assert not canvas.draw_into_window(480)   # once a frame: the next one is left pending again
    canvas.close()
    if bound is not None:   # never leave the released framebuffer bound for the next test
        bound.use()
    else:
        gl_context.fbo = None
    window.release()


def test_winding_tells_closed_meshes_from_open_and_inconsistent_ones():
    from raycaster import meshes
    from viz.gl.closed import winding

    sphere = np.asarray(meshes.icosphere(2).triangles)
    assert winding(sphere) == 1 and winding(np.asarray(meshes.torus(1.0, 24).triangles)) == 1
    assert winding(sphere[:, ::-1]) == -1                                      # wound the other way
    assert winding(sphere[1:]) == 0                                            # a hole
    assert winding(np.concatenate([sphere[:1, ::-1], sphere[1:]])) == 0        # one triangle flipped
    assert winding(np.concatenate([sphere, sphere])) == 0                      # every edge used twice
    assert winding(np.zeros((0, 3, 3))) == 0


def test_culling_back_faces_changes_no_pixel_and_stops_inside(gl_context):
    from viz.gl.live import LivePainter
    from viz.viewer.orbit import dolly

    state = _state()
    state.query.player.seek(12)
    dl = state.drawlist()
    culled, both = LivePainter(gl_context, cull=True), LivePainter(gl_context, cull=False)
    culled.render(dl, (640, 400))
    both.render(dl, (640, 400))
    assert culled.culled and not both.culled
    assert ink(culled.read()) > 0.05
    difference = np.abs(culled.read().astype(int) - both.read().astype(int))
    assert difference.mean() < 0.05 and (difference.max(axis=2) > 48).mean() < 0.0005
    dl.camera = dolly(dl.camera, 40.0)   # the eye inside the sphere: every face may show
    culled.render(dl, (640, 400))
    assert not culled.culled
    culled.close()
    both.close()
