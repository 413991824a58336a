"""The viewer's editing windows: the build (structure kind and parameters) and the ray.

Every change rebuilds or re-traces at once (:func:`~viz.viewer.actions.query.rebuild`,
:func:`~viz.viewer.actions.query.set_ray`) and the timeline restarts at step 1.
"""

from __future__ import annotations

from typing import Any

from imgui_bundle import imgui

from raycaster.structures import kinds, structure_class
from viz.viewer.actions import compare
from viz.viewer.state import AppState
from viz.viewer.actions.mesh import load_mesh_into, open_dialog
from viz.viewer.actions.query import from_lesson, rebuild, ray_angle, replace_with, set_ray, set_ray_angle, \
    structure_stats

def gui_build(state: AppState) -> None:
    """The lesson, the structure kind and its parameters; any change rebuilds live."""
    current = state.query.lesson.id if state.query.lesson is not None else state.query.title
    imgui.set_next_item_width(-90)
    if imgui.begin_combo("lesson", current):
        from lessons.loader import builtin_lessons   # (when the list is opened: a mesh's window loads no lesson)

        for lesson in builtin_lessons():
            if imgui.selectable(f"{lesson.id}###{lesson.id}", lesson.id == current)[0] and lesson.id != current:
                try:
                    replace_with(state, from_lesson(lesson))
                except ValueError as error:
                    state.view.status = f"rayviz: {error}"
            imgui.set_item_tooltip(lesson.spec.title)
        imgui.end_combo()
    imgui.set_next_item_width(-90)
    if imgui.begin_combo("structure", state.kind):
        for kind in kinds():
            if imgui.selectable(kind, kind == state.kind)[0] and kind != state.kind:
                rebuild(state, kind)
        imgui.end_combo()
    params = dict(state.query.structure.params)
    for name, default in structure_class(state.kind).defaults.items():
        value = params.get(name, default)
        new = _param_widget(state.kind, name, value, default)
        if new is not _UNCHANGED and new != value:
            rebuild(state, state.kind, {**params, name: new})
            return
    stats = structure_stats(state.query.structure)
    imgui.text(f"{stats['nodes']} nodes, {stats['leaves']} leaves, depth {stats['depth']}")
    imgui.text(f"{stats['references_per_primitive']:.2f} references per shape")
    imgui.separator()
    if imgui.button("Compare... (C)"):
        compare.toggle(state)
    imgui.same_line()
    if imgui.button("Image..."):
        state.window.image.on = not state.window.image.on
    imgui.same_line()
    if imgui.button("Build it yourself (Y)"):
        from viz.viewer.actions.build_yourself import toggle

        toggle(state)
    gui_open_mesh(state)


_UNCHANGED = object()


def _param_widget(kind: str, name: str, value: Any, default: Any) -> Any:
    """One parameter's widget, as its declaration says (:meth:`Structure.parameter`); the new value, or ``_UNCHANGED``."""
    param = structure_class(kind).parameter(name)
    low = param.minimum if param.minimum is not None else (param.above or 0.0) + 0.01
    high = param.maximum if param.maximum is not None else float("inf")
    imgui.set_next_item_width(-90)
    if param.type == "bool":
        changed, new = imgui.checkbox(name, bool(value))
        return new if changed else _UNCHANGED
    if param.type == "choice":
        chosen: Any = _UNCHANGED
        if imgui.begin_combo(name, str(value)):
            for choice in param.choices:
                if imgui.selectable(choice, choice == value)[0]:
                    chosen = choice
            imgui.end_combo()
        return chosen
    if param.type == "number" and value is not None:
        changed, new = imgui.input_float(name, float(value), 0.25, 1.0, "%.2f")
        return min(max(new, low), high) if changed else _UNCHANGED
    if param.type == "int" or (param.type == "resolution" and not isinstance(value, (list, tuple))):
        changed, new = imgui.input_int(name, 0 if value is None else int(value))
        imgui.set_item_tooltip(param.doc + (" 0 = chosen by the build." if param.auto else ""))
        if not changed:
            return _UNCHANGED
        if param.auto and new <= 0:
            return None
        return int(min(max(new, max(low, 1) if param.auto else low), high))
    if value is not None:   # BSP planes, BVH groups, a grid's (nx, ny, nz): shown, not edited
        text = f"{len(value)} given" if isinstance(value, (list, tuple)) and name in ("planes", "groups", "splits") else value
        imgui.text(f"{name}: {text}")
    return _UNCHANGED


def gui_ray(state: AppState) -> None:
    """The ray's origin and direction (2D: x, y and an angle; 3D: two vectors); the trace re-records.

    In 3D, also "Reset view": the camera as the lesson had it.
    """
    if state.query.scene.dim == 3:
        from viz.viewer.panels_view import gui_view_buttons

        gui_view_buttons(state)
    if state.query.ray is None:
        imgui.text_wrapped("This query has no ray (it is the build, or a point query).")
        return
    origin, direction = state.query.ray
    if state.query.scene.dim == 2:
        imgui.set_next_item_width(-80)
        changed_x, x = imgui.drag_float("origin x", origin[0], 0.05, 0.0, 0.0, "%.2f")
        imgui.set_next_item_width(-80)
        changed_y, y = imgui.drag_float("origin y", origin[1], 0.05, 0.0, 0.0, "%.2f")
        if changed_x or changed_y:
            set_ray(state, [x, y], direction)
        imgui.set_next_item_width(-80)
        changed, degrees = imgui.slider_float("direction", ray_angle(state), -180.0, 180.0, "%.1f deg")
        if changed:
            set_ray_angle(state, degrees)
        imgui.text_wrapped("On the canvas: drag the origin; right-drag to aim.")
    else:
        imgui.set_next_item_width(-90)
        changed_o, new_origin = imgui.drag_float3("origin", list(origin), 0.02, 0.0, 0.0, "%.2f")
        imgui.set_next_item_width(-90)
        changed_d, new_direction = imgui.drag_float3("direction", list(direction), 0.01, 0.0, 0.0, "%.3f")
        if changed_o or changed_d:
            set_ray(state, new_origin, new_direction)
    if state.query.lesson is not None and imgui.button("Reset to the lesson's ray"):
        from viz.viewer.actions.query import select_query

        select_query(state, state.query.number)


def gui_open_mesh(state: AppState) -> None:
    """The Build window's "Open mesh..." button, and the path field with its Load button."""
    from imgui_bundle import imgui

    dialog = state.window.mesh_dialog
    if imgui.button("Open mesh..."):
        open_dialog(state)
    imgui.set_item_tooltip("OBJ, PLY, STL, GLB or OFF, into a BVH")
    imgui.same_line()
    style = imgui.get_style()
    imgui.set_next_item_width(-(imgui.calc_text_size("Load").x + 2 * style.frame_padding.x + style.item_spacing.x))
    entered, dialog.path = imgui.input_text_with_hint("##mesh path", "or type a mesh's path", dialog.path,
                                                      imgui.InputTextFlags_.enter_returns_true)
    imgui.same_line()
    if imgui.button("Load") or entered:
        load_mesh_into(state, dialog.path, background=True)
