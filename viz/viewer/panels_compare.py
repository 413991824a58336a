"""The Compare window: two to four structures side by side, stepping in lockstep (imgui-bundle).

Each pane is the exporter's frame of its own trace, rendered by a
:class:`~viz.gl.FrameRenderer` on the window's GL context into a texture at
the pane's size (re-rendered only when its step, size or view changes), with
the structure's name, its step and its counters under it.  In 2D the ray can
be dragged in any pane as on the canvas (drag the origin; right-drag to aim):
every pane re-traces.  The logic (which step each pane shows) is
:mod:`viz.viewer.compare`.
"""

from __future__ import annotations

import dataclasses

from typing import Any

import numpy as np
from imgui_bundle import imgui

from raycaster.structures import kinds
from viz.viewer import compare as model
from viz.viewer.actions import compare as cmp
from viz.viewer.state import AppState
from viz.viewer.actions.query import set_ray
from viz.viewer.canvas import upload
from viz.viewer.outcome import hit_line, revealed
from viz.drawlist.items import draw_list, step_counter
from viz.drawlist.layout import Layout, layout
from viz.viewer.look import COUNTER_NAMES, CURRENT, GRAB_RADIUS

#: Colour of a pane's "done" mark.
DONE = imgui.ImVec4(0.35, 0.85, 0.45, 1.0)
ERROR = imgui.ImVec4(1.0, 0.45, 0.35, 1.0)
#: Text lines kept under each pane's frame (title, narration, counters).
LINES_UNDER = 12


def gui_compare(state: AppState) -> None:
    """The Compare window, while compare mode is on (C, or the button in the Build window)."""
    compare = state.window.compare
    if not compare.on:
        return
    cmp.sync(state)
    canvas = state.window.shown.get("canvas")
    if canvas is not None:   # open over the canvas, the same size
        imgui.set_next_window_pos(imgui.ImVec2(canvas[0], canvas[1] - 20), imgui.Cond_.appearing)
        imgui.set_next_window_size(imgui.ImVec2(canvas[2], canvas[3] + 20), imgui.Cond_.appearing)
    else:
        imgui.set_next_window_size(imgui.ImVec2(900, 600), imgui.Cond_.appearing)
    flags = imgui.WindowFlags_.no_scrollbar | imgui.WindowFlags_.no_scroll_with_mouse | imgui.WindowFlags_.no_docking
    imgui.set_next_window_bg_alpha(1.0)   # over the canvas: opaque
    opened, keep = imgui.begin("Compare", True, flags)
    if opened:
        _kind_picker(state)
        _controls(state)
        _panes(state)
    imgui.end()
    if not keep:
        cmp.toggle(state)


def _kind_picker(state: AppState) -> None:
    imgui.text("Compare:")
    for kind in kinds():
        imgui.same_line()
        changed, wanted = imgui.checkbox(f"{kind}##compare", kind in state.window.compare.kinds)
        if changed:
            cmp.choose(state, kind, wanted)
    imgui.same_line()
    imgui.text_disabled(f"({model.MIN_PANES} to {model.MAX_PANES})")
    imgui.set_item_tooltip("The current structure with its own parameters, the others with their defaults.")


def _controls(state: AppState) -> None:
    lockstep = cmp.Lockstep(state)
    if imgui.button("|< First"):
        lockstep.first()
    imgui.same_line()
    if imgui.button("< Back"):
        lockstep.back()
    imgui.same_line()
    if imgui.button(("Pause" if state.window.compare.playing else "Play") + "###compare-play"):
        lockstep.toggle()
    imgui.same_line()
    if imgui.button("Next >"):
        lockstep.next()
    imgui.same_line()
    if imgui.button("Last >|"):
        lockstep.last()
    imgui.same_line()
    imgui.text(f"step {state.window.compare.number} of {cmp.length(state)}")
    imgui.set_item_tooltip("Every pane shows its own step of this number; a shorter trace stays on its "
                           "final hit, marked done.")
    imgui.same_line()
    _, state.window.show_answer = imgui.checkbox("show answer##compare", state.window.show_answer)
    imgui.set_item_tooltip("Reveal each pane's final hit and totals now (off: they appear on its last step).")


def _panes(state: AppState) -> None:
    panes = state.window.compare.panes
    shown: list[dict[str, Any]] = []
    avail = imgui.get_content_region_avail()
    frame_h = int(max(80.0, avail.y - LINES_UNDER * imgui.get_text_line_height_with_spacing()))
    if panes and imgui.begin_table("panes", len(panes), imgui.TableFlags_.borders_inner_v):
        imgui.table_next_row()
        for index, pane in enumerate(panes):
            imgui.table_next_column()
            shown.append(_pane(state, index, pane, frame_h))
        imgui.end_table()
    state.window.shown["compare"] = shown


def _pane(state: AppState, index: int, pane: model.Pane, frame_h: int) -> dict[str, Any]:
    """One pane: its frame, name, step and counters; what it showed, for ``state.window.shown``."""
    if pane.player is None or pane.trace is None:
        imgui.text_colored(ERROR, pane.kind)
        imgui.text_wrapped(pane.error)
        return {"kind": pane.kind, "error": pane.error}
    width = int(max(16.0, imgui.get_content_region_avail().x))
    top_left = imgui.get_cursor_screen_pos()
    texture, lay = _frame(state, index, pane, (width, frame_h))
    imgui.image(imgui.ImTextureRef(texture.glo), imgui.ImVec2(width, frame_h))
    if state.query.scene.dim == 2 and lay is not None:
        _drag_ray(state, index, lay, top_left)
    k, n = pane.player.position
    imgui.text_colored(CURRENT, pane.kind)
    imgui.same_line()
    imgui.text(step_counter(pane.trace, pane.player.step))
    if pane.done:
        imgui.same_line()
        imgui.text_colored(DONE, "done")
    imgui.text_wrapped(pane.player.event.narration)
    so_far = pane.so_far()   # no spoilers: the total only on the pane's last step or with the answer shown
    total = pane.trace.counters if revealed(pane.trace, pane.player.step, state.window.show_answer) else None
    if imgui.begin_table(f"counters{index}", 3, imgui.TableFlags_.borders_inner_h | imgui.TableFlags_.row_bg):
        imgui.table_setup_column("", imgui.TableColumnFlags_.width_stretch, 2.0)
        imgui.table_setup_column("so far", imgui.TableColumnFlags_.width_stretch, 1.0)
        imgui.table_setup_column("total", imgui.TableColumnFlags_.width_stretch, 1.0)
        imgui.table_headers_row()
        for name, label in COUNTER_NAMES:
            imgui.table_next_row()
            for text in (label, str(getattr(so_far, name)), str(getattr(total, name)) if total else "?"):
                imgui.table_next_column()
                imgui.text(text)
        imgui.end_table()
    hit = hit_line(pane.trace, pane.player.step, state.query.scene, state.window.show_answer)
    imgui.text(hit)
    return {"kind": pane.kind, "position": [k, n], "step": pane.player.step, "done": pane.done,
            "narration": pane.player.event.narration, "so_far": so_far.to_dict(),
            "total": total.to_dict() if total else None, "hit_line": hit,
            "frame": [float(top_left.x), float(top_left.y), width, frame_h]}


def _frame(state: AppState, index: int, pane: model.Pane, size: tuple[int, int]) -> tuple[Any, Layout | None]:
    """The pane's texture (re-rendered when its step, size or the camera changed) and its layout."""
    from viz.gl import FrameRenderer

    views = state.window.compare.views
    if "renderer" not in views:
        views["renderer"] = FrameRenderer(ctx=state.window.canvas.ctx)
    slots: dict[int, dict[str, Any]] = views.setdefault("panes", {})
    slot = slots.setdefault(index, {})
    width, height = max(16, min(3840, size[0])), max(16, min(2160, size[1]))
    key = (id(pane.trace), pane.player.step, width, height, state.view.camera)
    if slot.get("key") != key:
        dl = dataclasses.replace(draw_list(state.query.scene, pane.structure, pane.trace, pane.player.step,
                                           title=pane.kind, camera=state.view.camera), compact=True)
        image = views["renderer"].render(dl, (width, height))
        slot["layout"] = layout(dl, width, height)
        slot["texture"] = upload(state.window.canvas.ctx, slot.get("texture"), image)
        slot["key"], slot["image"] = key, image
    return slot["texture"], slot.get("layout")


def _drag_ray(state: AppState, index: int, lay: Layout, top_left: imgui.ImVec2) -> None:
    """Drag the ray's origin (left) or aim it (right, or shift+left) in a 2D pane."""
    if state.query.ray is None:
        return
    io = imgui.get_io()
    local = (io.mouse_pos.x - top_left.x, io.mouse_pos.y - top_left.y)
    world = ((local[0] - lay.offset[0]) / lay.scale, (lay.offset[1] - local[1]) / lay.scale)
    views = state.window.compare.views
    if imgui.is_item_hovered():
        origin = lay.to_pixels(np.array(state.query.ray[0][:2], dtype=float))[0]
        near = (origin[0] - local[0]) ** 2 + (origin[1] - local[1]) ** 2 <= GRAB_RADIUS ** 2
        if imgui.is_mouse_clicked(imgui.MouseButton_.left):
            views["dragging"] = (index, "aim") if io.key_shift else (index, "origin") if near else None
        if imgui.is_mouse_clicked(imgui.MouseButton_.right):
            views["dragging"] = (index, "aim")
    dragging = views.get("dragging")
    if dragging is None or dragging[0] != index:
        return
    origin, direction = state.query.ray
    if dragging[1] == "origin" and (world[0], world[1]) != (origin[0], origin[1]):
        set_ray(state, [world[0], world[1]], direction)
    elif dragging[1] == "aim":
        aim = [world[0] - origin[0], world[1] - origin[1]]
        if any(aim) and aim != direction:
            set_ray(state, origin, aim)
    if not (imgui.is_mouse_down(imgui.MouseButton_.left) or imgui.is_mouse_down(imgui.MouseButton_.right)):
        views["dragging"] = None


def close_compare_views(state: AppState) -> None:
    """Release the panes' textures and renderer (at exit; the context stays the window's)."""
    views = state.window.compare.views
    for slot in views.get("panes", {}).values():
        if slot.get("texture") is not None:
            slot["texture"].release()
    if "renderer" in views:
        views["renderer"].close()
    views.clear()
