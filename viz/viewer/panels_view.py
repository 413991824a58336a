"""The 3D canvas's mouse: orbit, pan, zoom, and a click that casts the camera ray through a pixel.

- left-drag orbits around the target;
- right-drag, middle-drag or shift+left-drag pans;
- the wheel dollies towards the target (up) or away (down);
- a left click without a drag casts the ray through the pixel clicked; the
  hit it finds is ringed on the canvas (where it is, from any view) while
  that trace is shown: from the step that finds it, or from the first step
  with "show answer" on (no spoilers, :mod:`viz.viewer.outcome`).

An invisible button over the canvas image takes the mouse, so a drag never
moves or undocks the window.  What a gesture does to the camera is in
:mod:`viz.viewer.view3d` (and its math in :mod:`viz.viewer.orbit`).
"""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui

from viz.drawlist import style
from viz.viewer.outcome import revealed
from viz.viewer.state import AppState
from viz.viewer.view3d import cast_through_pixel, orbit_view, pan_view, reset_view, zoom_view

_BUTTONS = imgui.ButtonFlags_.mouse_button_left | imgui.ButtonFlags_.mouse_button_right | \
    imgui.ButtonFlags_.mouse_button_middle


def canvas_mouse_3d(state: AppState, top_left: imgui.ImVec2, size: tuple[int, int]) -> None:
    """Handle the mouse over the 3D canvas drawn at ``top_left`` (screen pixels), ``size`` pixels large."""
    canvas = state.window.canvas
    imgui.set_cursor_screen_pos(top_left)
    imgui.invisible_button("##view3d", imgui.ImVec2(*size), _BUTTONS)
    io = imgui.get_io()
    left, right, middle = imgui.MouseButton_.left, imgui.MouseButton_.right, imgui.MouseButton_.middle
    if imgui.is_item_activated():
        pans = imgui.is_mouse_clicked(right) or imgui.is_mouse_clicked(middle) or io.key_shift
        state.view.dragging = "pan" if pans else "orbit"
    if imgui.is_item_active() and state.view.dragging in ("orbit", "pan"):
        button = next((b for b in (left, right, middle) if imgui.is_mouse_down(b)), left)
        if imgui.is_mouse_dragging(button):
            delta = imgui.get_mouse_drag_delta(button)
            imgui.reset_mouse_drag_delta(button)
            if delta.x or delta.y:
                if state.view.dragging == "orbit":
                    orbit_view(state, delta.x, delta.y)
                else:
                    rect = canvas.camera3d.rect if canvas.camera3d is not None else (0, 0, size[0], size[1])
                    pan_view(state, delta.x, delta.y, rect[3] - rect[1])
    if imgui.is_item_deactivated():
        moved = io.mouse_drag_max_distance_sqr[left] >= io.mouse_drag_threshold ** 2
        clicked = state.view.dragging == "orbit" and not moved
        state.view.dragging = None
        if clicked and canvas.camera3d is not None:
            pixel = (io.mouse_pos.x - top_left.x, io.mouse_pos.y - top_left.y)
            if cast_through_pixel(state, pixel, canvas.camera3d.rect) and state.query.trace.hit is not None:
                origin, direction = (np.asarray(v, float) for v in state.query.ray)
                canvas.cast = (state.query.trace, origin + state.query.trace.hit.t * direction)
    if imgui.is_item_hovered() and io.mouse_wheel:
        zoom_view(state, io.mouse_wheel)
    _ring_cast_hit(state, top_left)
    state.window.shown["camera"] = state.view.camera


def _ring_cast_hit(state: AppState, top_left: imgui.ImVec2) -> None:
    """A ring round the hit of the ray cast by a click, while its trace is shown."""
    canvas = state.window.canvas
    cast = canvas.cast
    if cast is None or cast[0] is not state.query.trace or canvas.camera3d is None or not _hit_known(state):
        state.window.shown["cast_hit"] = None
        return
    (pixel,), front = canvas.camera3d.project(cast[1][None])
    if not front[0]:
        return
    at = imgui.ImVec2(top_left.x + float(pixel[0]), top_left.y + float(pixel[1]))
    draw = imgui.get_window_draw_list()
    r, g, b = (int(round(255 * c)) for c in style.HIT_COLOR)
    draw.add_circle(at, 11.0, imgui.IM_COL32(255, 255, 255, 255), 0, 5.0)
    draw.add_circle(at, 11.0, imgui.IM_COL32(r, g, b, 255), 0, 2.5)
    state.window.shown["cast_hit"] = (float(pixel[0]), float(pixel[1]))


def _hit_known(state: AppState) -> bool:
    """Whether the current step may show the trace's hit: it is found by now, or the answer is shown."""
    trace, step = state.query.trace, state.query.player.step
    if revealed(trace, step, state.window.show_answer):
        return True
    best, hit = trace.events[step].best, trace.hit
    return best is not None and hit is not None and best[1] == hit.primitive


def gui_view_buttons(state: AppState) -> None:
    """The 3D view's "Reset view" button, a line on what the mouse does, and, for a mesh
    bigger than the live view's budget, whether it is drawn simplified while the camera moves."""
    if imgui.button("Reset view"):
        reset_view(state)
    imgui.set_item_tooltip("back to the lesson's camera")
    imgui.same_line()
    imgui.text_disabled("(?)")
    imgui.set_item_tooltip("On the canvas: drag to orbit, right-drag (or shift+drag) to pan, "
                           "wheel to zoom, click to cast the ray through that pixel.")
    gui_quiet_boxes(state)
    gui_simpler_while_moving(state)


def gui_quiet_boxes(state: AppState) -> None:
    """The "hide untouched boxes" switch: the boxes the ray has not touched faint (off) or hidden (on)."""
    changed, hidden = imgui.checkbox("hide untouched boxes", state.view.quiet_boxes == "hidden")
    if changed:
        state.view.quiet_boxes = "hidden" if hidden else "faint"
    imgui.set_item_tooltip("Boxes off the ray's path so far are drawn faint; hide them to see only the path, "
                           "the current box and the tested ones.")
    state.window.shown["quiet_boxes"] = state.view.quiet_boxes


def gui_simpler_while_moving(state: AppState) -> None:
    """The "simpler mesh while moving" switch of the live view (:mod:`viz.gl.live_mesh`), for a big mesh."""
    from viz.viewer.canvas import LIVE_BUDGET

    canvas = state.window.canvas
    count = len(state.query.scene)
    if canvas is None or count <= LIVE_BUDGET:
        return
    live = canvas.live
    changed, simpler = imgui.checkbox("simpler mesh while moving", live.budget is not None)
    if changed:
        live.budget = LIVE_BUDGET if simpler else None
        live.prepare(canvas.drawlist(state))   # simplified now, not at the first frame of the next drag
    renderer = str(canvas.ctx.info.get("GL_RENDERER", "this renderer"))
    imgui.set_item_tooltip(f"While the camera moves, draw the {count:,}-triangle mesh simplified to about "
                           f"{LIVE_BUDGET:,} triangles (the tested ones exactly, on top); every triangle comes "
                           f"back once the camera rests. On by default on a software renderer ({renderer}).")
    state.window.shown["simpler_while_moving"] = live.budget is not None
