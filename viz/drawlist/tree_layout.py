"""The tree diagram laid out in a pixel box, as :class:`~viz.drawlist.glyphs.Glyphs`.

:func:`tree_glyphs` draws a :class:`~viz.drawlist.tree.TreeModel` top-down:
each node a rounded box with its name in its state's look
(:func:`viz.drawlist.style.look`), the edges as lines in the child's look (the
edge to an untested child thin and grey), a leaf's shapes under it, and the
counts of collapsed nodes ("+ 117 nodes") in grey.  The layout is tidy in the
manner of Reingold and Tilford: each subtree is laid out on its own, then
pushed as close to its left sibling as their outlines (row by row) allow, and
a parent is centred over its children.

Text is as large as :data:`NAME_SIZES` allows: at 1080p (``unit`` 1) node
names are at least 28 px and all other text at least 24 px.  When the tree
does not fit the box at those sizes the diagram collapses more (keeps the path
to the current node and its siblings, then elides the top of the path) —
text is never drawn smaller and labels never overlap.  A grid's row of cells
(:mod:`viz.drawlist.tree_row`) wraps onto lines and counts the earliest cells
when there are too many.  A layout is kept per tree shape (entries without
their states), so the steps of a lesson showing the same tree lay it out once.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Iterator

from viz.drawlist import style
from viz.drawlist.glyphs import BoxPx, Glyphs, Label, Polyline
from viz.drawlist.tree_boxes import NAME_SIZES, SMALL_BELOW, SPREADS, Metrics, box_width, node_box, text_width
from viz.drawlist.tree_collapse import TreeModel, collapse, elide, focus_keys
from viz.drawlist.tree_row import row_glyphs

__all__ = ["NAME_SIZES", "SMALL_BELOW", "SPREADS", "tree_glyphs"]

Contour = dict[int, tuple[float, float]]   # row -> (left, right) relative to a subtree's root


def tree_glyphs(model: TreeModel | None, box: BoxPx, unit: float) -> Glyphs:
    """The diagram of ``model`` laid out in the pixel box ``(x0, y0, x1, y1)``.

    ``unit`` is pixels per 1080p style pixel (a frame's height / 1080).  Each
    node is one group ``node-<id>`` with ``data-state``; each edge one group
    ``edge-<id>`` (the child's id) with the child's state and ``data-side``; a
    count one group ``more-<id>``.  ``None`` (no tree) gives no glyphs.
    """
    if model is None:
        return Glyphs()
    if not model.nodes:   # the setup frame of a build, or a grid before its first cell: say so
        return _empty_note(model, box, unit)
    inset = 3.0 * unit   # the widest outline stays inside the box
    box = (box[0] + inset, box[1] + inset, box[2] - inset, box[3] - inset)
    if model.kind == "row":
        return row_glyphs(model, box, unit)
    index, placed, m = _layout(_Shape(tuple((n.key, n.name, n.parent, n.shapes_text, n.path) for n in model.nodes),
                                      model), box, unit)
    candidate = next(c for k, c in enumerate(_candidates(model)) if k == index)
    return _draw(candidate, placed, m, box)


def _empty_note(model: TreeModel, box: BoxPx, unit: float) -> Glyphs:
    """One line in place of a diagram with nothing in it yet."""
    if model.kind == "row":
        words = f"no cell walked yet ({model.size} cells)"
    else:
        words = "nothing built yet" if model.build else "no node yet"
    glyphs = Glyphs()
    glyphs.add(Label(words, (box[0] + box[2]) / 2, box[1] + 8 * unit, 28 * unit, style.GREY, "ma",
                     group=glyphs.group("tree-empty")))
    return glyphs


@dataclass(frozen=True)
class _Shape:
    """A model as its layout sees it: its entries without their states (equal and hashed by ``entries``)."""

    entries: tuple
    model: TreeModel = field(compare=False, hash=False)


@lru_cache(maxsize=512)
def _layout(shape: _Shape, box: BoxPx, unit: float) -> tuple[int, dict[str, tuple[float, float]], Metrics]:
    """Which of the model's candidates is drawn, where, at which sizes: the least collapsed that fits the
    box, at the largest sizes.  Kept per shape, so the steps of a lesson that show the same tree (in
    other states) lay it out once."""
    model = shape.model
    last = None
    least = Metrics(NAME_SIZES[-1] * unit, (NAME_SIZES[-1] - SMALL_BELOW) * unit, unit, SPREADS[-1])
    for index, candidate in enumerate(_candidates(model)):
        last = (index, _place(candidate, least), least)
        if not _fits(candidate, last[1], least, box):   # not even at the least sizes: collapse more
            continue
        for size in NAME_SIZES:
            for spread in SPREADS:
                m = Metrics(size * unit, (size - SMALL_BELOW) * unit, unit, spread)
                placed = _place(candidate, m) if m != least else last[1]
                if _fits(candidate, placed, m, box):
                    return index, placed, m
    assert last is not None
    return last   # nothing fits: the most collapsed, at the least sizes


def _fits(model: TreeModel, placed: dict[str, tuple[float, float]], m: Metrics, box: BoxPx) -> bool:
    width, height = _extent(model, placed, m)
    return width <= box[2] - box[0] and height <= box[3] - box[1]


def _candidates(model: TreeModel) -> Iterator[TreeModel]:
    """``model``, then ever more collapsed versions of it (each different from those before), made as asked."""
    seen: set[tuple[str, ...]] = set()
    big = len(model.nodes)
    depth = sum(1 for n in model.nodes if n.path)
    trims = [lambda: model,
             lambda: collapse(model, focus_keys(model, big)),
             lambda: collapse(model, focus_keys(model, big, current_children=False)),
             lambda: collapse(model, focus_keys(model, big, siblings_levels=2, current_children=False)),
             lambda: collapse(model, focus_keys(model, big, siblings_levels=0, current_children=False))]
    made: dict[int, TreeModel] = {}

    def trimmed(k: int) -> TreeModel:
        if k not in made:
            made[k] = trims[k]()
        return made[k]

    tries = [(k, 0) for k in range(len(trims))] + [(k, j) for j in range(2, depth) for k in (2, 4)]
    for k, j in tries:
        candidate = elide(trimmed(k), j) if j else trimmed(k)
        keys = tuple(n.key for n in candidate.nodes)
        if keys not in seen:
            seen.add(keys)
            yield candidate


def _place(model: TreeModel, m: Metrics) -> dict[str, tuple[float, float]]:
    """Each entry's centre x and top y (relative to the diagram's left and top), laid out tidily."""
    children = model.children()
    by_key = {n.key: n for n in model.nodes}
    placed: dict[str, tuple[float, float]] = {}

    def subtree(key: str | None, level: int) -> tuple[Contour, dict[str, float]]:
        entry = by_key[key] if key is not None else None
        kids = children.get(key, [])
        half = box_width(entry, m) / 2 if entry is not None else 0.0
        own: Contour = {0: (-half, half)} if entry is not None else {}
        if not kids:
            under = text_width(entry.shapes_text, m.small) / 2 if entry is not None and entry.shapes_text else 0.0
            if under:
                own[1] = (-under, under)
            return own, {key: 0.0} if key is not None else {}
        merged: Contour = {}
        xs: dict[str, float] = {}
        centres = []
        for kid in kids:
            contour, kid_xs = subtree(kid.key, level + 1)
            shift = 0.0
            if merged:
                shift = max(merged[r][1] + m.gap - contour[r - 2][0] for r in merged if r - 2 in contour)
            for r, (lo, hi) in contour.items():
                old = merged.get(r + 2)
                merged[r + 2] = (lo + shift, hi + shift) if old is None else (min(old[0], lo + shift),
                                                                              max(old[1], hi + shift))
            xs.update({k: x + shift for k, x in kid_xs.items()})
            centres.append(shift)
        middle = (centres[0] + centres[-1]) / 2
        contour = {r: (lo - middle, hi - middle) for r, (lo, hi) in merged.items()}
        contour.update(own)
        if entry is not None:
            contour[1] = (centres[0] - middle - m.gap / 2, centres[-1] - middle + m.gap / 2)
            xs[key] = middle
        return contour, {k: x - middle for k, x in xs.items()}

    def levels(key: str | None, level: int) -> None:
        for kid in children.get(key, []):
            placed[kid.key] = (xs[kid.key], level)
            levels(kid.key, level + 1)

    contour, xs = subtree(None, -1)
    levels(None, 0)
    left = min(lo for lo, _ in contour.values())
    deepest = max(level for _, level in placed.values())
    under = [False] * (deepest + 1)   # a level with shapes under a leaf needs room below it
    for entry in model.nodes:
        under[placed[entry.key][1]] |= bool(entry.shapes_text)
    tops = [0.0]
    for level in range(deepest):
        tops.append(tops[-1] + m.box_h + (m.band if under[level] else m.link))
    return {k: (x - left, tops[level]) for k, (x, level) in placed.items()}


def _extent(model: TreeModel, placed: dict[str, tuple[float, float]], m: Metrics) -> tuple[float, float]:
    """The width and height the laid-out diagram needs."""
    right = bottom = 0.0
    for entry in model.nodes:
        x, top = placed[entry.key]
        half = max(box_width(entry, m), text_width(entry.shapes_text, m.small) if entry.shapes_text else 0.0) / 2
        right = max(right, x + half)
        low = top + m.box_h + (m.band if entry.shapes_text else 0.0)
        bottom = max(bottom, low)
    return right, bottom


def _draw(model: TreeModel, placed: dict[str, tuple[float, float]], m: Metrics, box: BoxPx) -> Glyphs:
    """The glyphs of the laid-out diagram, centred across ``box`` and from its top."""
    glyphs = Glyphs()
    width, _ = _extent(model, placed, m)
    x0 = box[0] + max(0.0, (box[2] - box[0] - width) / 2)
    y0 = box[1]

    def centre(key: str) -> tuple[float, float]:
        x, top = placed[key]
        return x0 + x, y0 + top

    for entry in model.nodes:   # edges first, under the boxes
        if entry.parent is None:
            continue
        (px, py), (cx, cy) = centre(entry.parent), centre(entry.key)
        attrs = {"data_state": entry.state.value} if entry.state is not None else {}
        if entry.side:
            attrs["data_side"] = entry.side   # "left"/"right", or the child's index
        gid = glyphs.group(f"edge-{entry.key.split('-', 1)[1]}", **attrs)
        if entry.is_count:
            color, width, dash = style.LIGHT_GREY, 2.0 * m.unit, "dotted"
        else:
            look = style.look(entry.state)
            color, width, dash = look.color, look.width * m.unit, look.dash
        glyphs.add(Polyline(((px, py + m.box_h), (cx, cy)), color, width, dash, group=gid))
    for entry in model.nodes:
        node_box(glyphs, entry, *centre(entry.key), m)
    return glyphs
