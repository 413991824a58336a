"""The progress of a mesh opening in the background (:mod:`viz.viewer.loading`): a small
window over the top of the screen with the stage in words, a progress bar and the time so far.

The window keeps running while the mesh is read and its structure built: the
canvas shows the mesh as soon as it is read, and can be orbited meanwhile.
"""

from __future__ import annotations

from imgui_bundle import imgui

from viz.viewer.state import AppState

#: Width of the progress window, in font heights.
WIDTH_EMS = 26.0


def progress_text(state: AppState) -> str | None:
    """What the progress bar says (``None`` when nothing is loading): the stage and the seconds so far."""
    load = state.window.loading
    if load is None:
        return None
    return f"{load.message}… {load.elapsed:.1f} s"


def gui_loading(state: AppState) -> None:
    """Draw the progress window while a mesh loads (records what it showed in ``state.window.shown``)."""
    load = state.window.loading
    if load is None:
        state.window.shown.pop("loading", None)
        return
    viewport = imgui.get_main_viewport()
    centre = viewport.get_center()
    imgui.set_next_window_pos(imgui.ImVec2(centre.x, viewport.pos.y + 0.18 * viewport.size.y),
                              imgui.Cond_.always, imgui.ImVec2(0.5, 0.5))
    imgui.set_next_window_size(imgui.ImVec2(WIDTH_EMS * imgui.get_font_size(), 0.0))
    imgui.set_next_window_bg_alpha(0.95)
    flags = (imgui.WindowFlags_.no_decoration | imgui.WindowFlags_.no_docking | imgui.WindowFlags_.no_move
             | imgui.WindowFlags_.no_saved_settings | imgui.WindowFlags_.no_focus_on_appearing
             | imgui.WindowFlags_.no_nav | imgui.WindowFlags_.always_auto_resize)
    text = progress_text(state) or ""
    if imgui.begin("Opening", None, flags)[0]:
        imgui.text(f"Opening {load.path.name}")
        imgui.progress_bar(load.fraction, imgui.ImVec2(-1.0, 0.0), text)
        if load.preview is not None:
            imgui.text_disabled("The mesh is shown; it can be stepped once the structure is built.")
    imgui.end()
    state.window.shown["loading"] = {"text": text, "fraction": load.fraction, "stage": load.stage}
