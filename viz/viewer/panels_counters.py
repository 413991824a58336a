"""The Counters window: what the traversal has cost so far, and the hit as known at this step.

No spoilers (:mod:`viz.viewer.outcome`): the structure's totals and the final
hit appear only on the last step, or when the "show answer" switch (off by
default) is on.  The naive loop's column stays: it is the yardstick (every shape
tested), not this query's answer.
"""

from __future__ import annotations

from imgui_bundle import imgui

from raycaster.events import Counters
from viz.viewer.outcome import hit_line, revealed
from viz.viewer.look import COUNTER_NAMES
from viz.viewer.state import AppState


def gui_counters(state: AppState) -> None:
    """Node visits, box tests, cell visits, primitive tests and early exits: so far, in all
    (with the answer shown), and naive's; the hit as known at this step; the "show answer" switch."""
    query, step = state.query, state.query.player.step
    total = query.trace.counters if revealed(query.trace, step, state.window.show_answer) else None
    so_far = Counters.of_events(query.trace.events[: step + 1])
    naive = query.naive
    shown: dict[str, tuple[int, int | None, int | None]] = {}
    flags = imgui.TableFlags_.borders_inner_h | imgui.TableFlags_.row_bg
    if imgui.begin_table("counters", 4, flags):
        imgui.table_setup_column("", imgui.TableColumnFlags_.width_stretch, 2.2)
        for heading in ("so far", state.kind, "naive"):
            imgui.table_setup_column(heading, imgui.TableColumnFlags_.width_stretch, 1.0)
        imgui.table_headers_row()
        for name, label in COUNTER_NAMES:
            values = (getattr(so_far, name), getattr(total, name) if total else None,
                      getattr(naive, name) if naive else None)
            shown[name] = values
            imgui.table_next_row()
            for text in (label, *("?" if v is None else str(v) for v in values[:2]),
                         "-" if values[2] is None else str(values[2])):
                imgui.table_next_column()
                imgui.text(text)
        imgui.end_table()
    if total is None:
        imgui.set_item_tooltip(f"The {state.kind} column (the whole query's cost) shows on the last step, "
                               "or with \"show answer\".")
    line = hit_line(query.trace, step, query.scene, state.window.show_answer)
    imgui.text(line)
    _, state.window.show_answer = imgui.checkbox("show answer", state.window.show_answer)
    imgui.set_item_tooltip("Reveal the final hit and the total counts now (off: they appear at the step "
                           "where they happen).")
    state.window.shown["counters"] = shown
    state.window.shown["hit_line"] = line
