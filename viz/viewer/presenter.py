"""Presenter mode (F): the slide on the whole screen, and nothing else.

The window goes full screen on the primary monitor (where there is one), every
docked panel and the status bar are hidden, and one borderless window the size
of the viewport shows the canvas: the exporter's frame of the current step with
the draw list's layout set to ``"slide"`` (picture, tree diagram, pseudocode:
:meth:`~viz.viewer.state.AppState.drawlist`), rendered at the window's full
size.  F or Esc brings the panels back where the dock layout puts them.

The presenter keys keep working (they are read once a frame by
:func:`viz.viewer.app.handle_keys`), and the canvas's mouse too: a click maps
through the picture's layout in the frame (:func:`viz.drawlist.layout.layout`,
which places the picture where the draw list's layout puts it).
"""

from __future__ import annotations

from imgui_bundle import hello_imgui, imgui

from viz.viewer.state import AppState

#: Window size when leaving full screen with nothing remembered (logical pixels).
WINDOW_SIZE = (1280, 800)
#: Font scale in presenter mode (the help window, read from the back row).
PRESENTER_FONT_SCALE = 1.6
#: The presenter window's name (the test engine's reference is ``//Presenter``).
WINDOW_NAME = "Presenter"


def toggle_presenter(state: AppState, params: hello_imgui.RunnerParams | None = None) -> None:
    """Into presenter mode, or back to the panels (F)."""
    set_presenter(state, not state.window.presenter, params)


def set_presenter(state: AppState, on: bool, params: hello_imgui.RunnerParams | None = None) -> None:
    """Presenter mode on or off: full screen, the panels and the status bar hidden or shown.

    Parameters
    ----------
    state : AppState
    on : bool
    params : RunnerParams, optional
        The running app's (default: :func:`hello_imgui.get_runner_params`).
    """
    if on == state.window.presenter:
        return
    state.window.presenter = on
    if params is None:
        params = hello_imgui.get_runner_params()
    for window in params.docking_params.dockable_windows:
        found = params.docking_params.dockable_window_of_name(window.label)
        if found is not None:
            found.is_visible = not on
    params.imgui_window_params.show_status_bar = not on
    if not on:   # the panels back in the dock layout's places
        params.docking_params.layout_reset = True
    set_fullscreen(state, on)
    imgui.get_style().font_scale_main = PRESENTER_FONT_SCALE if on else 1.0


def set_fullscreen(state: AppState, on: bool) -> None:
    """The window on the whole primary monitor, or back as it was (no monitor: said in the status line)."""
    if on == state.window.fullscreen:
        return
    try:
        import glfw
        from imgui_bundle.glfw_utils import glfw_window_hello_imgui

        window = glfw_window_hello_imgui()
        if on:
            monitor = glfw.get_primary_monitor()
            mode = glfw.get_video_mode(monitor)
            state.window.shown["windowed"] = (*glfw.get_window_pos(window), *glfw.get_window_size(window))
            glfw.set_window_monitor(window, monitor, 0, 0, mode.size.width, mode.size.height, mode.refresh_rate)
        else:
            x, y, w, h = state.window.shown.get("windowed", (40, 40, *WINDOW_SIZE))
            glfw.set_window_monitor(window, None, x, y, w, h, 0)
    except Exception as error:  # no glfw, no monitor: say so, keep running (presenter mode fills the window)
        state.view.status = f"rayviz: cannot switch to fullscreen: {error}"
        return
    state.window.fullscreen = on


def gui_presenter(state: AppState) -> None:
    """The canvas on the whole viewport, without a border or padding, while presenter mode is on."""
    from viz.viewer.panels import gui_canvas

    if not state.window.presenter:
        return
    viewport = imgui.get_main_viewport()
    imgui.set_next_window_pos(viewport.pos)
    imgui.set_next_window_size(viewport.size)
    imgui.set_next_window_bg_alpha(1.0)
    flags = (imgui.WindowFlags_.no_decoration | imgui.WindowFlags_.no_move | imgui.WindowFlags_.no_docking
             | imgui.WindowFlags_.no_saved_settings | imgui.WindowFlags_.no_bring_to_front_on_focus
             | imgui.WindowFlags_.no_scroll_with_mouse | imgui.WindowFlags_.no_nav)
    imgui.push_style_var(imgui.StyleVar_.window_padding, imgui.ImVec2(0, 0))
    imgui.push_style_var(imgui.StyleVar_.window_border_size, 0.0)
    imgui.push_style_var(imgui.StyleVar_.window_rounding, 0.0)
    imgui.begin(WINDOW_NAME, None, flags)
    imgui.pop_style_var(3)
    gui_canvas(state)
    imgui.end()
    state.window.shown["presenter"] = {"viewport": (float(viewport.pos.x), float(viewport.pos.y),
                                                    float(viewport.size.x), float(viewport.size.y))}
