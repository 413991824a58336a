"""The Image window (3D scenes): the whole image of the current structure, its cost heatmap,
and click-to-cast: a click on a pixel of either picture makes that pixel's ray the current one.

The pictures are textures of the window's GL context, uploaded once per
render (nearest-neighbour, so pixels stay square) and scaled to the window's
width.  The model is :mod:`viz.viewer.heatmap_view`.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from imgui_bundle import imgui

from viz.viewer import heatmap_view as hv
from viz.viewer.actions import image
from viz.viewer.state import AppState

#: Where the window opens the first time (right of the canvas) and its size.
FIRST_POS, FIRST_SIZE = (860.0, 60.0), (400.0, 700.0)
#: Segments of the colour bar.
BAR_STEPS = 48


def gui_image(state: AppState) -> None:
    """The Image window, while ``state.window.image.on`` (the Image button of the Build window)."""
    view = state.window.image
    image.poll(state)
    image.forget_if_stale(state)
    if not view.on:
        return
    imgui.set_next_window_pos(imgui.ImVec2(*FIRST_POS), imgui.Cond_.first_use_ever)
    imgui.set_next_window_size(imgui.ImVec2(*FIRST_SIZE), imgui.Cond_.first_use_ever)
    imgui.set_next_window_bg_alpha(1.0)
    opened, view.on = imgui.begin("Image", True, imgui.WindowFlags_.no_docking)
    if opened:
        if state.query.scene.dim != 3:
            imgui.text_wrapped("The image and its heatmap are for 3D scenes (a mesh, or a 3D lesson "
                               "such as bvh-3d).")
        else:
            _controls(state)
            _pictures(state)
    imgui.end()


def _controls(state: AppState) -> None:
    view = state.window.image
    imgui.set_next_item_width(110)
    if imgui.begin_combo("size", f"{view.size[0]}x{view.size[1]}"):
        for size in hv.SIZES:
            if imgui.selectable(f"{size[0]}x{size[1]}", size == tuple(view.size))[0]:
                view.size = size
        imgui.end_combo()
    imgui.same_line()
    imgui.set_next_item_width(140)
    labels = dict(hv.METRICS)
    if imgui.begin_combo("metric", labels.get(view.metric, view.metric)):
        for name, label in hv.METRICS:
            if imgui.selectable(label, name == view.metric)[0]:
                view.metric = name
        imgui.end_combo()
    busy = view.job is not None
    imgui.begin_disabled(busy)
    if imgui.button("Render"):
        image.start_render(state)
    imgui.end_disabled()
    imgui.same_line()
    how = "batch" if hasattr(state.query.structure, "intersect_many") else "reference loop, one ray at a time"
    if view.job is not None:
        seconds = time.perf_counter() - view.job.started
        imgui.text(f"rendering… {view.job.size[0]}x{view.job.size[1]}, {state.kind} ({how}), {seconds:.1f} s")
    elif view.result is not None:
        width, height = view.rendered_size
        imgui.text(f"{width}x{height}, {view.structure.kind if view.structure else '?'}, {view.seconds:.2f} s")
        if image.out_of_date(state):
            imgui.text_disabled("(out of date: the structure or camera changed; press Render)")
    else:
        imgui.text_disabled(f"renders {state.kind} from the current camera ({how})")
    state.window.shown["image_status"] = "rendering" if view.job is not None else ("ready" if view.result else "empty")


def _pictures(state: AppState) -> None:
    view = state.window.image
    result = view.result
    if result is None:
        return
    textures = _upload(state)
    width, height = view.rendered_size
    avail = imgui.get_content_region_avail()   # both pictures, their titles and the colour bar fit the window
    below = 5 * imgui.get_text_line_height_with_spacing() + 16
    scale = max(0.25, min(avail.x / width, (avail.y - below) / (2 * height)))
    size = imgui.ImVec2(width * scale, height * scale)
    places: dict[str, Any] = {"scale": scale, "size": [width, height]}
    imgui.text("Image (click a pixel to step through its ray)")
    places["shaded"] = _picture(state, textures["shaded"], size, scale)
    values = result.counters[view.metric]
    top = max(int(values.max()), 1)
    label = dict(hv.METRICS).get(view.metric, view.metric)
    imgui.text(f"Cost: {label} per pixel (mean {values.mean():.2f}, max {int(values.max())})")
    places["heat"] = _picture(state, textures["heat"], size, scale)
    _colour_bar(top, size.x)
    state.window.shown["image"] = places


def _picture(state: AppState, texture: Any, size: imgui.ImVec2, scale: float) -> list[float]:
    """One picture; a click on it casts the pixel's ray, hovering names the pixel."""
    top_left = imgui.get_cursor_screen_pos()
    imgui.image(imgui.ImTextureRef(texture.glo), size)
    width, height = state.window.image.rendered_size
    mouse = imgui.get_io().mouse_pos
    i, j = int((mouse.x - top_left.x) / scale), int((mouse.y - top_left.y) / scale)
    inside = 0 <= i < width and 0 <= j < height
    if inside and imgui.is_item_hovered():
        result = state.window.image.result
        primitive = int(result.primitive[j, i])
        what = state.query.scene[primitive].label if primitive >= 0 else "no hit"
        imgui.set_tooltip(f"pixel ({i}, {j}): {what}; {int(result.counters[state.window.image.metric][j, i])} "
                          f"{dict(hv.METRICS)[state.window.image.metric]}")
        if imgui.is_item_clicked(imgui.MouseButton_.left):
            image.cast_pixel(state, i, j)
    return [float(top_left.x), float(top_left.y)]


def _colour_bar(top: int, width: float) -> None:
    """The heatmap's scale: the colour map from 0 to ``top``, labelled at both ends."""
    colours = hv.heat_colours(np.linspace(0.0, top, BAR_STEPS)[None, :], top)[0]
    draw = imgui.get_window_draw_list()
    p = imgui.get_cursor_screen_pos()
    step = width / BAR_STEPS
    for k, (r, g, b) in enumerate(colours):
        draw.add_rect_filled(imgui.ImVec2(p.x + k * step, p.y), imgui.ImVec2(p.x + (k + 1) * step + 1, p.y + 12),
                             imgui.IM_COL32(int(r), int(g), int(b), 255))
    imgui.dummy(imgui.ImVec2(width, 14))
    imgui.text("0")
    imgui.same_line(max(0.0, width - imgui.calc_text_size(str(top)).x))
    imgui.text(str(top))


def _upload(state: AppState) -> dict[str, Any]:
    """The shaded image and the heatmap as textures (uploaded again on a new render or metric)."""
    import moderngl

    view = state.window.image
    textures = view.textures
    key = (view.version, view.metric)
    if textures.get("key") != key:
        assert view.result is not None
        pictures = {"shaded": np.ascontiguousarray(view.result.image[..., :3], dtype=np.uint8),
                    "heat": hv.heat_colours(view.result.counters[view.metric])}
        for name, pixels in pictures.items():
            old = textures.get(name)
            if old is not None:
                old.release()
            texture = state.window.canvas.ctx.texture((pixels.shape[1], pixels.shape[0]), 3, pixels.tobytes())
            texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
            textures[name] = texture
        textures["key"] = key
    return textures


def close_image_views(state: AppState) -> None:
    """Release the window's textures (at exit)."""
    for name in ("shaded", "heat"):
        texture = state.window.image.textures.pop(name, None)
        if texture is not None:
            texture.release()
    state.window.image.textures.clear()
