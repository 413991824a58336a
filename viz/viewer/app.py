"""``rayviz show``: the interactive viewer (imgui-bundle, a GLFW window, a moderngl canvas).

The window is a dock space: the canvas in the middle, the build, ray and
counters on the left, the narration and the structure tree on the right, the
timeline under the canvas.  Each window is one ``gui_*`` function of
:mod:`viz.viewer.panels` / :mod:`viz.viewer.panels_edit`; all of them read and change one
:class:`~viz.viewer.state.AppState`.  Presenter keys (a clicker sends
PageDown/PageUp/B) are handled here, once a frame, before the windows; F
(presenter mode, :mod:`viz.viewer.presenter`) hides every panel and shows the
whole slide on the whole screen.

:func:`runner_params` sets the app up without running it, so a test can run
it under imgui's test engine (``imgui_bundle.immapp.testing.run``).
"""

from __future__ import annotations

from typing import Callable

from imgui_bundle import hello_imgui, imgui, immapp

from viz.viewer.actions import compare
from viz.viewer.state import AppState
from viz.viewer.display import NO_DISPLAY, has_display, window_error
from viz.viewer.actions.mesh import poll_dialog, poll_load, start_pending
from viz.viewer.panels import gui_blank, gui_canvas, gui_narration, gui_status, gui_structure, gui_timeline
from viz.viewer.panels_counters import gui_counters
from viz.viewer.panels_lesson import gui_help
from viz.viewer.panels_loading import gui_loading
from viz.viewer.panels_compare import close_compare_views, gui_compare
from viz.viewer.panels_edit import gui_build, gui_ray
from viz.viewer.panels_image import close_image_views, gui_image
from viz.viewer.panels_build_yourself import gui_build_yourself, handle_keys as build_yourself_keys
from viz.viewer.presenter import gui_presenter, set_presenter, toggle_presenter
from viz.viewer.panels_predict import gui_predict, hold, next_or_reveal, predict_keys
from viz.viewer.sources import open_source

__all__ = ["AppState", "has_display", "runner_params", "handle_keys", "toggle_fullscreen", "show", "NO_DISPLAY"]

#: Window size at start (logical pixels).
WINDOW_SIZE = (1280, 800)
#: Frames per second while nothing happens (no input, nothing playing), and while a mesh loads:
#: each frame costs CPU time (all of it, on a software renderer) that the loading thread needs;
#: a key or the mouse still brings the full rate back at once.
FPS_IDLE, FPS_IDLE_LOADING = 15.0, 4.0
#: Seconds of full rate after the last input event before the idle rate (hello_imgui's
#: default, 3 s), and while a mesh loads: the window's own events when it opens would
#: otherwise keep it at full rate through most of a load.
ACTIVE_S, ACTIVE_S_LOADING = 3.0, 0.5


def set_idling(idling: hello_imgui.FpsIdling, loading: bool) -> None:
    """The idle frame rate and the active time after an event, as :data:`FPS_IDLE` and :data:`ACTIVE_S`
    (or their loading values) say; an imgui-bundle without the active time keeps its own."""
    idling.fps_idle = FPS_IDLE_LOADING if loading else FPS_IDLE
    if hasattr(idling, "time_active_after_last_event"):
        idling.time_active_after_last_event = ACTIVE_S_LOADING if loading else ACTIVE_S


#: Wakes the window from any thread (the loading worker's :attr:`~viz.viewer.loading.MeshLoad.wake`);
#: None in an imgui-bundle without it (the window then sees each stage at its next idle frame).
WAKE = getattr(hello_imgui, "request_refresh", None)


def handle_keys(state: AppState) -> None:
    """The presenter keys: Right/PageDown next, Left/PageUp back, Space play, Home/End,
    B blank, F presenter mode, H help, C compare mode, P predict mode (1-9 answer, Right reveals), Esc closes help, blank and presenter mode.  Ignored while a text
    field has focus.  In compare mode the timeline keys step every pane (:mod:`viz.viewer.compare`)."""
    io = imgui.get_io()
    if io.want_text_input:
        return
    key = imgui.Key
    pressed = imgui.is_key_pressed
    if state.window.blank:   # any key (or a click) brings the screen back; the key does nothing else
        if any(pressed(k, False) for k in (key.b, key.escape, key.space, key.right_arrow, key.left_arrow,
                                            key.page_down, key.page_up, key.period)):
            state.window.blank = False
        return
    player = compare.timeline(state)
    predict_keys(state)   # P, and 1-9 answering in Predict mode
    if pressed(key.right_arrow) or pressed(key.page_down):
        next_or_reveal(state, player)   # in Predict mode, with a question open: reveal it
    if pressed(key.left_arrow) or pressed(key.page_up):
        player.back()
    if pressed(key.space, False):
        player.toggle()
    if pressed(key.home, False):
        player.first()
    if pressed(key.end, False):
        player.last()
    if pressed(key.b, False) or pressed(key.period, False):   # clickers send "." or "b" for a black screen
        state.window.blank = True
    if pressed(key.h, False):
        state.window.show_help = not state.window.show_help
    if pressed(key.c, False):
        compare.toggle(state)
    if pressed(key.escape, False):
        if not state.window.show_help and state.window.presenter:
            set_presenter(state, False)
        state.window.show_help = False
    if pressed(key.f, False) or pressed(key.f5, False):
        toggle_fullscreen(state)


def toggle_fullscreen(state: AppState) -> None:
    """Presenter mode (F): the slide full screen and nothing else, or back to the panels (:mod:`viz.viewer.presenter`)."""
    toggle_presenter(state)


def see_through_panels(params: hello_imgui.RunnerParams) -> None:
    """Docked windows draw no background of their own: the window is cleared to the colour they showed.

    A software renderer (llvmpipe) pays for every pixel imgui fills; a docked
    window's background is a blended quad over its whole area, drawn over the
    dock space's own, so the backgrounds alone cost about 10 ms a frame at
    1280x800.  The clear colour becomes what those two translucent layers gave
    (the same picture), the windows' background fully transparent (imgui then
    skips the quad).  Floating windows ask for their background back
    (``imgui.set_next_window_bg_alpha(1.0)``; :func:`_panel` for an undocked panel).
    """
    style = imgui.get_style()
    bg, under = style.color_(imgui.Col_.window_bg), params.imgui_window_params.background_color
    if bg.w == 0.0:   # done already (a theme change calls this again)
        return
    through = (1.0 - bg.w) ** 2   # the share of the clear colour left under two layers
    shown = [c * (1.0 - through) + u * through for c, u in zip((bg.x, bg.y, bg.z), (under.x, under.y, under.z))]
    params.imgui_window_params.background_color = imgui.ImVec4(*shown, 1.0)
    style.set_color_(imgui.Col_.window_bg, imgui.ImVec4(*shown, 0.0))


def _panel(gui: Callable[[AppState], None], state: AppState) -> Callable[[], None]:
    """A panel's window function: its background drawn by hand while it floats (see :func:`see_through_panels`)."""
    def function() -> None:
        if not imgui.is_window_docked():
            pos, size = imgui.get_window_pos(), imgui.get_window_size()
            colour = imgui.get_style().color_(imgui.Col_.window_bg)
            imgui.get_window_draw_list().add_rect_filled(
                pos, imgui.ImVec2(pos.x + size.x, pos.y + size.y),
                imgui.color_convert_float4_to_u32(imgui.ImVec4(colour.x, colour.y, colour.z, 1.0)))
        gui(state)
    return function


def _dock_layout() -> tuple[list[hello_imgui.DockingSplit], list[tuple[str, str]]]:
    """The splits of the main dock space, and which window goes where."""
    def split(initial: str, new: str, direction: imgui.Dir, ratio: float) -> hello_imgui.DockingSplit:
        s = hello_imgui.DockingSplit()
        s.initial_dock, s.new_dock, s.direction, s.ratio = initial, new, direction, ratio
        return s

    splits = [split("MainDockSpace", "LeftSpace", imgui.Dir.left, 0.24),
              split("MainDockSpace", "RightSpace", imgui.Dir.right, 0.30),
              split("MainDockSpace", "BottomSpace", imgui.Dir.down, 0.17),
              split("LeftSpace", "LeftMiddle", imgui.Dir.down, 0.62),
              split("LeftMiddle", "LeftBottom", imgui.Dir.down, 0.5),
              split("RightSpace", "RightBottom", imgui.Dir.down, 0.45)]
    where = [("Canvas", "MainDockSpace"), ("Timeline", "BottomSpace"), ("Build", "LeftSpace"),
             ("Ray", "LeftMiddle"), ("Counters", "LeftBottom"), ("Narration", "RightSpace"),
             ("Structure", "RightBottom")]
    return splits, where


def runner_params(state: AppState, on_frame: Callable[[AppState], None] | None = None) -> hello_imgui.RunnerParams:
    """The app for :func:`imgui_bundle.immapp.run` (or its test engine), not yet running.

    Parameters
    ----------
    state : AppState
        What the windows show; ``state.window.canvas`` is set once the window's GL context exists.
    on_frame : callable, optional
        Called once a frame after the keys are handled (tests, benchmarks).
    """
    params = hello_imgui.RunnerParams()
    params.app_window_params.window_title = f"rayviz — {state.query.title}"
    params.app_window_params.window_geometry.size = WINDOW_SIZE
    params.app_window_params.restore_previous_geometry = False
    params.ini_disable = True
    set_idling(params.fps_idling, False)
    # No MSAA for the window itself: imgui anti-aliases its own shapes and text, the canvas
    # is a texture rendered with its own MSAA, and a multisampled window costs a software
    # renderer (llvmpipe) more than everything else in the frame.
    gl_options = hello_imgui.OpenGlOptions()
    gl_options.anti_aliasing_samples = 0
    params.renderer_backend_options.open_gl_options = gl_options
    params.imgui_window_params.default_imgui_window_type = \
        hello_imgui.DefaultImGuiWindowType.provide_full_screen_dock_space
    params.imgui_window_params.show_status_bar = True
    params.imgui_window_params.show_status_fps = False
    params.imgui_window_params.remember_status_bar_settings = False
    splits, where = _dock_layout()
    guis = {"Canvas": gui_canvas, "Timeline": gui_timeline, "Build": gui_build, "Ray": gui_ray,
            "Counters": gui_counters, "Narration": gui_narration, "Structure": gui_structure}
    windows = []
    for label, space in where:
        window = hello_imgui.DockableWindow()
        window.label, window.dock_space_name = label, space
        window.gui_function = _panel(guis[label], state)
        window.can_be_closed = False
        if label == "Canvas":
            window.imgui_window_flags = imgui.WindowFlags_.no_scrollbar | imgui.WindowFlags_.no_scroll_with_mouse
        windows.append(window)
    params.docking_params.docking_splits = splits
    params.docking_params.dockable_windows = windows
    params.docking_params.layout_condition = hello_imgui.DockingLayoutCondition.application_start

    def post_init() -> None:
        import moderngl

        from viz.viewer.canvas import Canvas, window_has_depth

        io = imgui.get_io()   # arrows and Space are the presenter's keys, not widget navigation
        io.config_flags &= ~imgui.ConfigFlags_.nav_enable_keyboard
        ctx = moderngl.create_context()
        state.window.canvas = Canvas(ctx, direct=window_has_depth(ctx))

    def before_imgui_render() -> None:   # the window is cleared: a live 3D frame goes in under the panels
        if state.window.canvas is not None:
            state.window.canvas.draw_into_window(int(imgui.get_io().display_size.y))

    def before_exit() -> None:
        if state.window.loading is not None:   # a worker still running wakes no window that is gone
            state.window.loading.wake = None
        if state.window.canvas is not None:
            close_compare_views(state)
            close_image_views(state)
            state.window.canvas.close()
            state.window.canvas = None

    def show_gui() -> None:
        handle_keys(state)
        build_yourself_keys(state)
        hold(state)   # Predict mode: playing stops before a question
        compare.timeline(state).tick(imgui.get_io().delta_time)
        poll_dialog(state)
        poll_load(state)
        if state.window.loading is not None:   # each stage the worker ends draws a frame at once
            state.window.loading.wake = WAKE
        set_idling(hello_imgui.get_runner_params().fps_idling, state.window.loading is not None)
        if on_frame is not None:
            on_frame(state)
        gui_presenter(state)
        gui_compare(state)
        gui_image(state)
        gui_build_yourself(state)
        gui_help(state)
        gui_loading(state)
        gui_predict(state)
        gui_blank(state)

    theme_style = params.callbacks.setup_imgui_style

    def setup_style() -> None:
        if theme_style is not None:
            theme_style()
        see_through_panels(params)

    params.callbacks.setup_imgui_style = setup_style
    params.callbacks.theme_changed = lambda: see_through_panels(params)
    params.callbacks.post_init = post_init
    params.callbacks.before_imgui_render = before_imgui_render
    params.callbacks.before_exit = before_exit
    params.callbacks.after_swap = lambda: start_pending(state)   # a mesh's load begins once the window is up
    params.callbacks.show_gui = show_gui
    params.callbacks.show_status = lambda: gui_status(state)
    return params


def show(source: str | None = None) -> int:
    """Open the viewer on a lesson id, a lesson file or a mesh file; returns the exit status.

    Without a display this prints :data:`NO_DISPLAY` and returns 1.
    """
    import sys

    if not has_display():
        print(NO_DISPLAY, file=sys.stderr)
        return 1
    problem = window_error()
    if problem is not None:
        print(problem, file=sys.stderr)
        return 1
    state = open_source(source)
    immapp.run(runner_params(state))
    return 0
