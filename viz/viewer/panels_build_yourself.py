"""The Build it yourself window and its canvas gestures (the mode: :mod:`viz.viewer.build_yourself`).

The window says what the canvas does, offers the k-d axis, Undo and Save,
and sets the hand tree's cost beside the automatic builder's: the SAH cost of
the tree, and the node visits, box tests and shape tests of the lesson's ray
and, on average, of a few hundred random rays.  What it shows is also written
to ``state.window.shown["build_yourself"]`` for tests.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from imgui_bundle import imgui

from raycaster.handmade.cost import RANDOM_RAYS
from viz.viewer.actions import build_yourself as by

if TYPE_CHECKING:
    from viz.viewer.state import AppState

#: Where the window opens the first time (over the Build, Ray and Counters windows, clear of the canvas), and its size.
FIRST_POS, FIRST_SIZE = (2.0, 24.0), (305.0, 640.0)
#: The colour of a drag in progress on the canvas.
DRAG_COLOUR = (255, 0, 200, 255)
#: How the window explains the SAH cost, per kind.
SAH_NOTE = {"bvh": "SAH cost: (sum of SA(volume) + sum of SA(leaf) x shapes(leaf)) / SA(root), "
                   "over the volumes' boxes (perimeters in 2D).",
            "kdtree": "SAH-like cost, the same for both trees: (sum of perimeter(region) + sum of "
                      "perimeter(leaf) x shapes(leaf)) / perimeter(root), over the regions (cells).",
            "bsp": "SAH-like cost, the same for both trees: (sum of perimeter(region) + sum of "
                   "perimeter(leaf) x shapes(leaf)) / perimeter(root), each region cut from the scene's box."}


def _rows(hand: Any, auto: Any) -> list[tuple[str, str, str]]:
    """The cost table: (what, your tree, automatic)."""
    def fmt(value: Any) -> str:
        if value is None:
            return "-"
        return f"{value:.2f}" if isinstance(value, float) else str(value)

    rows = [("SAH cost", fmt(hand.sah), fmt(auto.sah)), ("nodes", fmt(hand.nodes), fmt(auto.nodes)),
            ("leaves", fmt(hand.leaves), fmt(auto.leaves))]
    if hand.ray is not None and auto.ray is not None:
        rows += [("the lesson's ray:", "", "")]
        rows += [(f"  {name.replace('_', ' ')}", fmt(hand.ray[name]), fmt(auto.ray[name]))
                 for name in ("node_visits", "box_tests", "primitive_tests")]
        rows += [("  hit", fmt(hand.ray["hit"] or "none"), fmt(auto.ray["hit"] or "none"))]
    rows += [(f"{RANDOM_RAYS} rays, mean:", "", "")]
    rows += [(f"  {name.replace('_', ' ')}", fmt(hand.random[name]), fmt(auto.random[name]))
             for name in ("node_visits", "box_tests", "primitive_tests")]
    return rows


def nested(group: list) -> str:
    """A BVH's groups as text: ``["A", ["C"], ["D", "E"]]`` -> ``"(A (C) (D E))"``."""
    return "(" + " ".join(entry if isinstance(entry, str) else nested(entry) for entry in group) + ")"


def gui_build_yourself(state: "AppState") -> None:
    """The window, while the mode is on."""
    mode = state.window.build_yourself
    by.forget_if_stale(state)
    if not mode.active or mode.hand is None:
        state.window.shown.pop("build_yourself", None)
        return
    by.recount_ray(state)
    imgui.set_next_window_pos(imgui.ImVec2(*FIRST_POS), imgui.Cond_.first_use_ever)
    imgui.set_next_window_size(imgui.ImVec2(*FIRST_SIZE), imgui.Cond_.first_use_ever)
    imgui.set_next_window_bg_alpha(1.0)
    opened, keep = imgui.begin("Build it yourself", True, imgui.WindowFlags_.no_docking)
    shown: dict[str, Any] = {"kind": mode.hand.kind, "steps": len(mode.hand.steps), "message": mode.message}
    if opened:
        imgui.text_wrapped(by.HOW[mode.hand.kind])
        if mode.hand.kind == "kdtree":
            for axis in ("alternate", "x", "y"):
                if imgui.radio_button(f"{axis}##axis", mode.hand.axis == axis):
                    mode.hand.axis = axis
                imgui.same_line()
            imgui.text("axis")
        if imgui.button("Undo (Ctrl+Z)"):
            by.undo(state)
        imgui.same_line()
        imgui.text(f"{len(mode.hand.steps)} placed")
        imgui.text_wrapped(mode.message)
        if mode.hand.kind == "bvh":   # the root's own shapes too (the Structure window lists a volume's children)
            shown["groups"] = f"volumes: {nested(mode.hand.groups())}"
            imgui.text_wrapped(shown["groups"])
        imgui.separator()
        if mode.hand_cost is not None and mode.auto_cost is not None:
            rows = _rows(mode.hand_cost, mode.auto_cost)
            shown["rows"] = rows
            if imgui.begin_table("cost", 3, imgui.TableFlags_.borders_inner_h | imgui.TableFlags_.row_bg):
                imgui.table_setup_column("")
                imgui.table_setup_column("your tree")
                imgui.table_setup_column("automatic")
                imgui.table_headers_row()
                for row in rows:
                    imgui.table_next_row()
                    for text in row:
                        imgui.table_next_column()
                        imgui.text(text)
                imgui.end_table()
            imgui.text_wrapped(SAH_NOTE[mode.hand.kind])
        imgui.separator()
        _gui_save(state)
    imgui.end()
    state.window.shown["build_yourself"] = shown
    if not keep:
        by.stop(state)


def _gui_save(state: "AppState") -> None:
    mode = state.window.build_yourself
    imgui.set_next_item_width(-110)
    _, mode.save_path = imgui.input_text("##save path", mode.save_path)
    imgui.same_line()
    if imgui.button("Save lesson"):
        by.save(state)
    if mode.confirm is not None:
        imgui.push_style_color(imgui.Col_.text, imgui.ImVec4(1.0, 0.6, 0.2, 1.0))
        imgui.text_wrapped(f"{mode.confirm} exists already.")
        imgui.pop_style_color()
        if imgui.button("Replace it"):
            by.save(state, overwrite=True)
        imgui.same_line()
        if imgui.button("Keep it"):
            mode.confirm, mode.message = None, "not saved"


def handle_keys(state: "AppState") -> None:
    """Y enters or leaves the mode; Ctrl+Z (or U) undoes, while it is on."""
    if imgui.get_io().want_text_input:
        return
    if imgui.is_key_pressed(imgui.Key.y, False):
        by.toggle(state)
    mode = state.window.build_yourself
    ctrl_z = imgui.get_io().key_ctrl and imgui.is_key_pressed(imgui.Key.z, False)
    if mode.active and (ctrl_z or imgui.is_key_pressed(imgui.Key.u, False)):
        by.undo(state)


def canvas_mouse(state: "AppState", world: tuple[float, float], hovered: bool, top_left: Any) -> None:
    """The canvas's mouse while the mode is on: place splits instead of picking nodes and moving the ray."""
    mode = state.window.build_yourself
    canvas = state.window.canvas
    left = imgui.MouseButton_.left
    if hovered and imgui.is_mouse_clicked(left):
        if mode.hand.kind == "kdtree":
            by.place(state, world)
            return
        mode.drag_from = mode.drag_to = world
    if mode.drag_from is None:
        return
    mode.drag_to = world
    a, b = canvas.to_pixel(mode.drag_from), canvas.to_pixel(world)
    if a is not None and b is not None:
        draw = imgui.get_window_draw_list()
        p, q = imgui.ImVec2(top_left.x + a[0], top_left.y + a[1]), imgui.ImVec2(top_left.x + b[0], top_left.y + b[1])
        colour = imgui.IM_COL32(*DRAG_COLOUR)
        if mode.hand.kind == "bsp":
            draw.add_line(p, q, colour, 3.0)
        else:
            draw.add_rect(imgui.ImVec2(min(p.x, q.x), min(p.y, q.y)), imgui.ImVec2(max(p.x, q.x), max(p.y, q.y)),
                          colour, 0.0, 2.0)
    if not imgui.is_mouse_down(left):
        start, mode.drag_from, mode.drag_to = mode.drag_from, None, None
        by.place(state, start, world)
