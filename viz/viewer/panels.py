"""The viewer's windows, one ``gui_*`` function each (imgui-bundle).

Each function draws one window's contents from :class:`~viz.viewer.state.AppState`
and changes it only through the functions of :mod:`viz.viewer.state` (or the
timeline's :class:`~viz.viewer.timeline.Player`).  What a panel shows is also written
to ``state.window.shown`` so a test can read what the user read.  The editing panels
(build, ray) are in :mod:`viz.viewer.panels_edit`, the counters in
:mod:`viz.viewer.panels_counters`, the lesson's text and the key help in
:mod:`viz.viewer.panels_lesson`, presenter mode in :mod:`viz.viewer.presenter`.
"""

from __future__ import annotations

from imgui_bundle import imgui

from raycaster.events import Counters
from raycaster.scene import Scene
from raycaster.structures.base import NodeView
from viz.viewer.state import JUMP_KINDS, AppState
from viz.viewer.actions.query import node_at, select_query, set_ray, structure_stats
from viz.drawlist.items import node_views, step_counter
from viz.viewer.state import CANVAS_LAYOUTS
from viz.viewer.panels_predict import gui_predict_switch, next_or_reveal, predict_click, predict_pick

from viz.viewer.look import COUNTER_NAMES, CURRENT, GRAB_RADIUS  # noqa: F401 (shared by the panels)


def gui_canvas(state: AppState) -> None:
    """The frame of the current step, filling the window; click to pick a node, drag to move the ray.

    Left-drag from the ray's origin moves it; right-drag (or shift+left-drag)
    aims the ray at the mouse; a left click elsewhere selects the node under it.
    In 3D: drag orbits, right-drag pans, the wheel zooms, a click casts the
    camera ray through that pixel (:mod:`viz.viewer.panels_view`).
    """
    canvas = state.window.canvas
    if canvas is None:
        imgui.text("(no GL context yet)")
        return
    avail = imgui.get_content_region_avail()
    width, height = int(max(avail.x, 16)), int(max(avail.y, 16))
    # A live 3D frame goes straight into the window under the panels (no textured quad), where
    # nothing else can lie over the canvas: the canvas window docked, no framebuffer scaling.
    scale = imgui.get_io().display_framebuffer_scale
    into_window = canvas.direct and imgui.is_window_docked() and scale.x == 1.0 and scale.y == 1.0
    texture = canvas.update(state, (width, height), into_window)
    top_left = imgui.get_cursor_screen_pos()
    if texture is None:   # drawn by Canvas.draw_into_window before imgui draws: keep its place
        canvas.place((top_left.x, top_left.y))
        imgui.dummy(imgui.ImVec2(width, height))
    else:
        uv0, uv1 = canvas.uv   # a live 3D frame is drawn bottom-up
        imgui.image(imgui.ImTextureRef(texture.glo), imgui.ImVec2(width, height), imgui.ImVec2(*uv0),
                    imgui.ImVec2(*uv1))
    state.window.shown["canvas"] = (float(top_left.x), float(top_left.y), width, height)
    if state.query.scene.dim == 2:
        _canvas_mouse(state, top_left)
    else:   # orbit, pan, zoom; a click casts the ray through the pixel
        from viz.viewer.panels_view import canvas_mouse_3d

        canvas_mouse_3d(state, top_left, (width, height))


def _canvas_mouse(state: AppState, top_left: imgui.ImVec2) -> None:
    io = imgui.get_io()
    canvas = state.window.canvas
    local = (io.mouse_pos.x - top_left.x, io.mouse_pos.y - top_left.y)
    world = canvas.to_world(local)
    if world is None:
        return
    hovered = imgui.is_item_hovered()
    if hovered and imgui.is_mouse_clicked(imgui.MouseButton_.left):
        origin_px = canvas.to_pixel(tuple(state.query.ray[0])) if state.query.ray is not None else None
        if origin_px is not None and (origin_px[0] - local[0]) ** 2 + (origin_px[1] - local[1]) ** 2 <= GRAB_RADIUS ** 2:
            state.view.dragging = "origin"
        elif state.query.ray is not None and io.key_shift:
            state.view.dragging = "aim"
        elif not predict_click(state, world, node_at(state, world)):   # Predict mode: a click answers
            state.view.selected = node_at(state, world)
            state.view.reveal = True
    if hovered and imgui.is_mouse_clicked(imgui.MouseButton_.right) and state.query.ray is not None:
        state.view.dragging = "aim"
    if state.view.dragging and state.query.ray is not None:
        origin, direction = state.query.ray
        if state.view.dragging == "origin":
            if (world[0], world[1]) != (origin[0], origin[1]):
                set_ray(state, [world[0], world[1]], direction)
        else:
            aim = [world[0] - origin[0], world[1] - origin[1]]
            if any(aim) and aim != direction:
                set_ray(state, origin, aim)
        if not (imgui.is_mouse_down(imgui.MouseButton_.left) or imgui.is_mouse_down(imgui.MouseButton_.right)):
            state.view.dragging = None


def gui_timeline(state: AppState) -> None:
    """Step, play at a speed, scrub, first/last, and jump to the next event of a kind."""
    player = state.query.player
    k, n = player.position
    if imgui.button("|< First"):
        player.first()
    imgui.same_line()
    if imgui.button("< Back"):
        player.back()
    imgui.same_line()
    if imgui.button(("Pause" if player.playing else "Play") + "###play"):
        player.toggle()
    imgui.same_line()
    if imgui.button("Next >"):
        next_or_reveal(state, player)
    imgui.same_line()
    if imgui.button("Last >|"):
        player.last()
    imgui.same_line()
    imgui.set_next_item_width(120)
    _, player.speed = imgui.slider_float("speed", player.speed, 0.25, 8.0, "%.2f steps/s")
    imgui.same_line()
    gui_predict_switch(state)
    imgui.same_line()
    changed, key_only = imgui.checkbox("key steps only", player.key_only)
    if changed:   # stay on the same step, or on the last key step before it
        player.key_only = key_only
        player.seek(player.position[0])
    imgui.set_next_item_width(-1)
    counter = step_counter(state.query.trace, player.step).replace("%", "%%")   # "setup", "step k / n"
    changed, number = imgui.slider_int("##step", k, player.base, max(n, 1), counter)
    if changed:
        player.seek(number)
    imgui.text("Jump to the next:")
    for kind, label in JUMP_KINDS:
        imgui.same_line()
        if imgui.button(label):
            player.next_of(kind)
    if state.query.lesson is not None and len(state.query.lesson.spec.queries) > 1:
        imgui.same_line()
        imgui.set_next_item_width(260)
        queries = state.query.lesson.spec.queries
        if imgui.begin_combo("query", f"{state.query.number}. {_query_name(state, state.query.number)}"):
            for number in range(1, len(queries) + 1):
                if imgui.selectable(f"{number}. {_query_name(state, number)}", number == state.query.number)[0]:
                    select_query(state, number)
            imgui.end_combo()
    imgui.same_line()
    imgui.set_next_item_width(140)
    if imgui.begin_combo("canvas", state.view.canvas_layout):
        for name in CANVAS_LAYOUTS:
            if imgui.selectable(name, name == state.view.canvas_layout)[0]:
                state.view.canvas_layout = name
        imgui.end_combo()
    imgui.set_item_tooltip("What the canvas shows beside the panels: the picture alone, or with the tree, "
                           "the pseudocode, or the whole slide (F: the whole slide on the whole screen).")
    state.window.shown["position"] = player.position


def _query_name(state: AppState, number: int) -> str:
    assert state.query.lesson is not None
    spec = state.query.lesson.spec.queries[number - 1]
    return spec.name or ("the build" if spec.build else "point query" if spec.point is not None else "ray query")


def gui_narration(state: AppState) -> None:
    """The lesson's title, slides and summary; the section's caption, the step's narration and
    the pseudocode, its current line highlighted."""
    from viz.viewer.panels_lesson import gui_lesson_info

    gui_lesson_info(state)
    event = state.query.player.event
    section = _section_title(state)
    caption = state.caption()
    if section:
        imgui.text_colored(CURRENT, section)
    if caption:
        imgui.text_wrapped(caption)
        imgui.separator()
    counter = step_counter(state.query.trace, state.query.player.step)
    imgui.text(counter)
    imgui.text_wrapped(event.narration)
    imgui.separator()
    lines = state.query.trace.pseudocode
    if lines:
        imgui.text("Pseudocode")
        imgui.begin_child("pseudocode", imgui.ImVec2(0, 0), imgui.ChildFlags_.borders,
                          imgui.WindowFlags_.horizontal_scrollbar)
        for number, line in enumerate(lines, start=1):
            current = number == event.line
            if current:
                imgui.push_style_color(imgui.Col_.header, imgui.ImVec4(0.55, 0.38, 0.05, 1.0))
            imgui.selectable(f"{number:>2}  {line}##pc{number}", current)
            if current:
                imgui.pop_style_color()
                if state.window.shown.get("line") != number:
                    imgui.set_scroll_here_y(0.5)
        imgui.end_child()
    state.window.shown.update(narration=event.narration, caption=caption, section=section, line=event.line,
                              step_counter=counter)


def _section_title(state: AppState) -> str:
    if state.query.lesson is None:
        return ""
    title = ""
    for section in state.query.lesson.spec.sections:
        if section.query == state.query.number and section.step <= state.query.player.position[0]:
            title = section.title
    return title


def gui_structure(state: AppState) -> None:
    """The structure as a tree (or list of cells); a click selects a node and outlines it on the canvas."""
    nodes = node_views(state.query.structure)   # computed once per structure: a big tree's take seconds
    if not nodes:
        imgui.text_wrapped(f"{state.kind}: no nodes; every shape is tested in turn.")
        return
    stats = structure_stats(state.query.structure)
    deepest = stats["depth"]
    imgui.set_next_item_width(160)
    _, state.view.max_depth = imgui.slider_int("max depth", min(state.view.max_depth, deepest), 0, max(deepest, 1))
    imgui.text(f"{stats['nodes']} nodes, {stats['leaves']} leaves, depth {stats['depth']}")
    now = state.query.player.event.node
    reveal = _ancestors(nodes, state.view.selected) if state.view.reveal else set()
    imgui.begin_child("tree")
    roots = state.query.structure.root_ids
    for root in roots[:500]:
        _tree_node(state, nodes, root, now, reveal)
    if len(roots) > 500:
        imgui.text(f"... {len(roots) - 500} more")
    imgui.end_child()
    state.view.reveal = False
    if state.view.selected is not None and 0 <= state.view.selected < len(nodes):
        node = nodes[state.view.selected]
        labels = ", ".join(state.query.scene[i].label or str(i) for i in node.primitives[:12])
        state.window.shown["selected"] = f"{node.name}: depth {node.depth}, shapes {labels or '-'}"


def _ancestors(nodes: list, node_id: int | None) -> set[int]:
    found: set[int] = set()
    while node_id is not None:
        node_id = nodes[node_id].parent
        if node_id is not None:
            found.add(node_id)
    return found


def node_outline(scene: Scene, node: NodeView) -> str:
    """A node's line in the outline: a leaf with its shapes' labels ("right of 2: D", "4: empty"), else its name."""
    if node.children:
        return node.name
    labels = [scene[i].name() for i in node.primitives]
    shown = ", ".join(labels[:8]) + (f" +{len(labels) - 8}" if len(labels) > 8 else "")
    return f"{node.name}: {shown or 'empty'}"


def _tree_node(state: AppState, nodes: list, node_id: int, now: int | None, reveal: set[int]) -> None:
    node = nodes[node_id]
    children = [c for c in node.children if nodes[c].depth <= state.view.max_depth]
    flags = imgui.TreeNodeFlags_.open_on_arrow | imgui.TreeNodeFlags_.span_avail_width
    if not children:
        flags |= imgui.TreeNodeFlags_.leaf | imgui.TreeNodeFlags_.no_tree_push_on_open
    if node.depth < 2:
        flags |= imgui.TreeNodeFlags_.default_open
    if node_id == state.view.selected:
        flags |= imgui.TreeNodeFlags_.selected
    if node_id in reveal:
        imgui.set_next_item_open(True)
    mark = "   <- now" if node_id == now else ""
    opened = imgui.tree_node_ex(f"{node_outline(state.query.scene, node)}{mark}###node{node_id}", flags)
    if imgui.is_item_clicked() and not imgui.is_item_toggled_open() and not predict_pick(state, node_id):
        state.view.selected = None if state.view.selected == node_id else node_id
    if opened and children:
        for child in children[:500]:
            _tree_node(state, nodes, child, now, reveal)
        if len(children) > 500:
            imgui.text(f"... {len(children) - 500} more")
        imgui.tree_pop()


def gui_blank(state: AppState) -> None:
    """A black screen over everything while ``state.window.blank`` (the B key of a presentation clicker)."""
    if state.window.blank:
        viewport = imgui.get_main_viewport()
        draw = imgui.get_foreground_draw_list(viewport)
        p0 = viewport.pos
        p1 = imgui.ImVec2(p0.x + viewport.size.x, p0.y + viewport.size.y)
        draw.add_rect_filled(p0, p1, imgui.IM_COL32(0, 0, 0, 255))


def gui_status(state: AppState) -> None:
    """The status line: errors, what was loaded or rebuilt; and the export buttons."""
    from viz.viewer.app_export import export_frame, export_lesson

    if imgui.small_button("Export frame"):
        try:
            state.view.status = f"wrote {export_frame(state)}"
        except (OSError, ValueError) as error:
            state.view.status = f"export failed: {error}"
    imgui.same_line()
    if state.query.lesson is not None and imgui.small_button("Export lesson"):
        try:
            written = export_lesson(state)
            state.view.status = (f"wrote {len(written)} frames to {written[0].parent}" if written
                                 else "nothing to export")
        except (OSError, ValueError) as error:
            state.view.status = f"export failed: {error}"
    imgui.same_line()
    imgui.text(state.view.status or f"{state.query.title}  ·  {state.kind}")
