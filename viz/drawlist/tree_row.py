"""A grid's "tree": the row of cells walked so far, left to right and wrapped onto lines, each cell in its
state's look with its shapes under it, behind a heading ("cells walked: 3 of 8"); when the cells do
not all fit, the earliest are counted ("+ 12 cells")."""

from __future__ import annotations

from viz.drawlist import style
from viz.drawlist.glyphs import BoxPx, Glyphs, Label, Polyline
from viz.drawlist.tree_boxes import NAME_SIZES, SMALL_BELOW, Metrics, box_width, node_box, text_width
from viz.drawlist.tree_collapse import TreeModel, TreeNode, count_entry

__all__ = ["row_glyphs"]


def row_glyphs(model: TreeModel, box: BoxPx, unit: float) -> Glyphs:
    """A grid's cells walked, left to right and wrapped, behind a heading; the earliest counted if need be."""
    cells = [n for n in model.nodes if not n.is_count]
    counted = sum(n.count for n in model.nodes if n.is_count)
    for drop in range(len(cells) + 1):   # count the earliest cells only when all do not fit at the least sizes
        entries = cells[drop:]
        if counted + drop:
            entries = [count_entry("more-cells", None, counted + drop, "cell")] + entries
        for size in NAME_SIZES:
            m = Metrics(size * unit, (size - SMALL_BELOW) * unit, unit)
            glyphs = _row_try(model, entries, m, box)
            if glyphs is not None:
                return glyphs
    return _row_try(model, [count_entry("more-cells", None, counted + len(cells), "cell")], m, box, force=True) \
        or Glyphs()


def _row_try(model: TreeModel, entries: list[TreeNode], m: Metrics, box: BoxPx, force: bool = False) -> Glyphs | None:
    """The row laid out in ``box`` at sizes ``m``, or ``None`` if it does not fit."""
    glyphs = Glyphs()
    verb = "listed" if model.build else "walked"
    heading = f"cells {verb}: {sum(n.count for n in entries)} of {model.size}"
    glyphs.add(Label(heading, box[0], box[1], m.small, style.TEXT, "la"))
    arrow = 1.6 * m.name
    x, top = box[0], box[1] + 1.6 * m.small
    previous: tuple[float, float] | None = None
    for entry in entries:
        width = max(box_width(entry, m), text_width(entry.shapes_text, m.small) if entry.shapes_text else 0.0)
        start = x + (arrow if previous is not None else 0.0)
        if start + width > box[2] and previous is not None:
            x, top, start = box[0], top + m.step, box[0] + arrow
        if top + m.box_h + m.band > box[3] and not force:
            return None
        if previous is not None:
            key = entry.key.split("-", 1)[1]
            gid = glyphs.group(f"edge-{key}", **({"data_state": entry.state.value} if entry.state else {}))
            tail = previous[0] if abs(previous[1] - top) < 1 else box[0] + 0.1 * arrow   # from a line's start
            _arrow(glyphs, (tail + 0.15 * arrow, top + m.box_h / 2), (start - 0.15 * arrow, top + m.box_h / 2), m, gid)
        node_box(glyphs, entry, start + width / 2, top, m)
        x, previous = start + width, (start + width, top)
    return glyphs


def _arrow(glyphs: Glyphs, a: tuple[float, float], b: tuple[float, float], m: Metrics, gid: str) -> None:
    """A grey arrow from ``a`` to ``b`` (a line and a filled head, drawn alike by every renderer)."""
    head = 0.35 * m.name
    tip_x, y = b
    glyphs.add(Polyline((a, (tip_x - head, y)), style.GREY, 2.0 * m.unit, group=gid))
    glyphs.add(Polyline(((tip_x - head, y - head / 2), (tip_x, y), (tip_x - head, y + head / 2)), style.GREY, 0.0,
                        closed=True, fill=style.GREY, group=gid))
