"""The lesson's own words beside its title: the slides it reproduces and its summary; and the key help.

:func:`gui_lesson_info` is drawn at the top of the Narration window,
:func:`gui_help` (H) shows the presenter keys with the same lesson text, so a
teacher who projects the help also shows which slide the lesson is.
"""

from __future__ import annotations

from imgui_bundle import imgui

from viz.viewer.look import CURRENT
from viz.viewer.state import AppState

HELP_KEYS = (("Right / PageDown", "next step"), ("Left / PageUp", "previous step"), ("Space", "play / pause"),
             ("Home / End", "first / last step"), ("B", "blank screen (any key to come back)"),
             ("F", "presenter mode: the slide on the whole screen (F or Esc to leave)"),
             ("C", "compare mode: 2 to 4 structures in step"),
             ("P", "predict mode: answer before each step (1-9, or click); Right reveals"), ("H", "this help"),
             ("Esc", "close help, leave presenter mode or the blank screen"))
#: Width of the help window's wrapped lesson text, in font heights.
HELP_TEXT_EMS = 34.0


def lesson_text(state: AppState) -> dict[str, object]:
    """The lesson's title, slide titles and summary (empty for a mesh opened on its own)."""
    lesson = state.query.lesson
    if lesson is None:
        return {"title": state.query.title, "slides": [], "summary": ""}
    return {"title": lesson.spec.title, "slides": list(lesson.spec.slides), "summary": lesson.spec.summary}


def gui_lesson_info(state: AppState) -> None:
    """"About the lesson", open at first (a click folds it away, to give the pseudocode room):
    the lesson's title, "Slide: ..." for each slide it reproduces, then its summary, wrapped."""
    text = lesson_text(state)
    if state.query.lesson is None:
        return
    opened = imgui.collapsing_header("About the lesson###lesson-info", imgui.TreeNodeFlags_.default_open)
    if opened:
        imgui.push_style_color(imgui.Col_.text, CURRENT)
        imgui.text_wrapped(str(text["title"]))
        imgui.pop_style_color()
        _slides_and_summary(text)
        imgui.separator()
    state.window.shown["lesson"] = text if opened else {}


def _slides_and_summary(text: dict[str, object]) -> None:
    slides = text["slides"]
    assert isinstance(slides, list)
    for slide in slides:
        imgui.text_wrapped(f"Slide: {slide}")
    if text["summary"]:
        imgui.text_wrapped(str(text["summary"]))


def gui_help(state: AppState) -> None:
    """The presenter keys and the lesson's slides and summary, in a window over the middle of the screen (H)."""
    if not state.window.show_help:
        return
    viewport = imgui.get_main_viewport()
    imgui.set_next_window_pos(viewport.get_center(), imgui.Cond_.always, imgui.ImVec2(0.5, 0.5))
    flags = imgui.WindowFlags_.always_auto_resize | imgui.WindowFlags_.no_collapse | imgui.WindowFlags_.no_docking
    imgui.set_next_window_bg_alpha(0.97)
    opened, state.window.show_help = imgui.begin("Keys", state.window.show_help, flags)
    if opened:
        text = lesson_text(state)
        if state.query.lesson is not None:
            imgui.push_text_wrap_pos(imgui.get_cursor_pos_x() + HELP_TEXT_EMS * imgui.get_font_size())
            imgui.text_colored(CURRENT, str(text["title"]))
            _slides_and_summary(text)
            imgui.pop_text_wrap_pos()
            imgui.separator()
        if imgui.begin_table("keys", 2):
            for key, what in HELP_KEYS:
                imgui.table_next_row()
                imgui.table_next_column()
                imgui.text_colored(CURRENT, key)
                imgui.table_next_column()
                imgui.text(what)
            imgui.end_table()
        state.window.shown["help_lesson"] = text
    imgui.end()
    state.window.shown["help"] = [key for key, _ in HELP_KEYS]
