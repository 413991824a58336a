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
wraps onto lines and counts the earliest cells when there are too many.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Iterator

from viz.drawlist import style
from viz.drawlist.glyphs import BoxPx, Glyphs, Label, Polyline, Rect, measure
from viz.drawlist.tree_collapse import TreeModel, TreeNode, collapse, count_entry, elide, focus_keys

__all__ = ["NAME_SIZES", "SMALL_BELOW", "SPREADS", "tree_glyphs"]

#: Node-name sizes tried, largest first, in pixels at 1080p (the last is the least allowed).
NAME_SIZES = (40, 36, 32, 30, 28)
#: How far apart siblings are tried, in node-name sizes, widest first.
SPREADS = (1.6, 1.1, 0.7)
#: Other text (shapes under leaves, counts, the row's heading) is this much smaller (24 px at the least).
SMALL_BELOW = 4
Contour = dict[int, tuple[float, float]]   # row -> (left, right) relative to a subtree's root


@dataclass(frozen=True)
class Metrics:
    """The sizes of one try, in pixels."""

    name: float     # node names
    small: float    # shapes, counts, headings
    unit: float
    spread: float = SPREADS[-1]

    @property
    def box_h(self) -> float:
        return 1.35 * self.name

    @property
    def pad(self) -> float:
        return 0.4 * self.name

    @property
    def band(self) -> float:
        """The gap between two levels: room for a leaf's shapes under it."""
        return 1.2 * self.small + 0.35 * self.name

    @property
    def gap(self) -> float:
        """The least gap between two siblings (and between their shapes' labels)."""
        return self.spread * self.name

    @property
    def step(self) -> float:
        return self.box_h + self.band


@lru_cache(maxsize=4096)
def _width(text: str, size: float, bold: bool = False) -> float:
    return measure(text, size, bold)


def tree_glyphs(model: TreeModel | None, box: BoxPx, unit: float) -> Glyphs:
    """The diagram of ``model`` laid out in the pixel box ``(x0, y0, x1, y1)``.

    ``unit`` is pixels per 1080p style pixel (a frame's height / 1080).  Each
    node is one group ``node-<id>`` with ``data-state``; each edge one group
    ``edge-<id>`` (the child's id) with the child's state and ``data-side``; a
    count one group ``more-<id>``.  ``None`` (no tree) gives no glyphs.
    """
    if model is None or not model.nodes:
        return Glyphs()
    inset = 3.0 * unit   # the widest outline stays inside the box
    box = (box[0] + inset, box[1] + inset, box[2] - inset, box[3] - inset)
    if model.kind == "row":
        return _row_glyphs(model, box, unit)
    last = None
    least = Metrics(NAME_SIZES[-1] * unit, (NAME_SIZES[-1] - SMALL_BELOW) * unit, unit, SPREADS[-1])
    for candidate in _candidates(model):
        last = (candidate, _place(candidate, least), least)
        if not _fits(*last, box):   # not even at the least sizes: collapse more
            continue
        for size in NAME_SIZES:
            for spread in SPREADS:
                m = Metrics(size * unit, (size - SMALL_BELOW) * unit, unit, spread)
                placed = _place(candidate, m) if m != least else last[1]
                if _fits(candidate, placed, m, box):
                    return _draw(candidate, placed, m, box)
    assert last is not None
    return _draw(*last, box)   # nothing fits: the most collapsed, at the least sizes


def _fits(model: TreeModel, placed: dict[str, tuple[float, int]], m: Metrics, box: BoxPx) -> bool:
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


def _box_width(entry: TreeNode, m: Metrics) -> float:
    if entry.is_count:
        return _width(entry.name, m.small) + 2 * m.pad
    return max(_width(entry.name, m.name, True) + 2 * m.pad, m.box_h)


def _place(model: TreeModel, m: Metrics) -> dict[str, tuple[float, int]]:
    """Each entry's centre x (relative) and level, laid out tidily."""
    children = model.children()
    by_key = {n.key: n for n in model.nodes}
    placed: dict[str, tuple[float, int]] = {}

    def subtree(key: str | None, level: int) -> tuple[Contour, dict[str, float]]:
        entry = by_key[key] if key is not None else None
        kids = children.get(key, [])
        half = _box_width(entry, m) / 2 if entry is not None else 0.0
        own: Contour = {0: (-half, half)} if entry is not None else {}
        if not kids:
            under = _width(entry.shapes_text, m.small) / 2 if entry is not None and entry.shapes_text else 0.0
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
    return {k: (x - left, level) for k, (x, level) in placed.items()}


def _extent(model: TreeModel, placed: dict[str, tuple[float, int]], m: Metrics) -> tuple[float, float]:
    """The width and height the laid-out diagram needs."""
    right = bottom = 0.0
    for entry in model.nodes:
        x, level = placed[entry.key]
        half = max(_box_width(entry, m), _width(entry.shapes_text, m.small) if entry.shapes_text else 0.0) / 2
        right = max(right, x + half)
        low = level * m.step + m.box_h + (m.band if entry.shapes_text else 0.0)
        bottom = max(bottom, low)
    return right, bottom


def _draw(model: TreeModel, placed: dict[str, tuple[float, int]], m: Metrics, box: BoxPx) -> Glyphs:
    """The glyphs of the laid-out diagram, centred across ``box`` and from its top."""
    glyphs = Glyphs()
    width, _ = _extent(model, placed, m)
    x0 = box[0] + max(0.0, (box[2] - box[0] - width) / 2)
    y0 = box[1]

    def centre(key: str) -> tuple[float, float]:
        x, level = placed[key]
        return x0 + x, y0 + level * m.step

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
        _node_box(glyphs, entry, *centre(entry.key), m)
    return glyphs


def _node_box(glyphs: Glyphs, entry: TreeNode, cx: float, top: float, m: Metrics) -> None:
    """``entry`` centred at ``cx`` from ``top``: a rounded box in its state's look, its name, its shapes under it;
    a count: grey words in a dotted box."""
    half = _box_width(entry, m) / 2
    if entry.is_count:
        gid = glyphs.group(entry.key)
        glyphs.add(Rect(cx - half, top + 0.1 * m.box_h, cx + half, top + 0.9 * m.box_h, stroke=style.LIGHT_GREY,
                        width=1.5 * m.unit, dash="dotted", radius=0.3 * m.name, group=gid))
        glyphs.add(Label(entry.name, cx, top + m.box_h / 2, m.small, style.GREY, "mm", group=gid))
        return
    assert entry.state is not None
    look = style.look(entry.state)
    gid = glyphs.group(entry.key, data_state=entry.state.value)
    glyphs.add(Rect(cx - half, top, cx + half, top + m.box_h, fill=style.BACKGROUND, group=gid))
    glyphs.add(Rect(cx - half, top, cx + half, top + m.box_h, fill=look.color, fill_alpha=look.fill_alpha,
                    stroke=look.color, width=look.width * m.unit, dash=look.dash, radius=0.3 * m.name, group=gid))
    glyphs.add(Label(entry.name, cx, top + m.box_h / 2, m.name, style.TEXT, "mm", bold=True, group=gid))
    if entry.shapes_text:
        glyphs.add(Label(entry.shapes_text, cx, top + m.box_h + 0.2 * m.name, m.small, style.TEXT, "ma", group=gid))


def _row_glyphs(model: TreeModel, box: BoxPx, unit: float) -> Glyphs:
    """A grid's cells walked, left to right and wrapped, behind a heading; the earliest counted if need be."""
    cells = [n for n in model.nodes if not n.is_count]
    counted = sum(n.count for n in model.nodes if n.is_count)
    for size in NAME_SIZES:
        m = Metrics(size * unit, (size - SMALL_BELOW) * unit, unit)
        for drop in range(len(cells) + 1):
            entries = cells[drop:]
            if counted + drop:
                entries = [count_entry("more-cells", None, counted + drop, "cell")] + entries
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
        width = max(_box_width(entry, m), _width(entry.shapes_text, m.small) if entry.shapes_text else 0.0)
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
        _node_box(glyphs, entry, start + width / 2, top, m)
        x, previous = start + width, (start + width, top)
    return glyphs


def _arrow(glyphs: Glyphs, a: tuple[float, float], b: tuple[float, float], m: Metrics, gid: str) -> None:
    """A grey arrow from ``a`` to ``b`` (a line and a filled head, drawn alike by every renderer)."""
    head = 0.35 * m.name
    tip_x, y = b
    glyphs.add(Polyline((a, (tip_x - head, y)), style.GREY, 2.0 * m.unit, group=gid))
    glyphs.add(Polyline(((tip_x - head, y - head / 2), (tip_x, y), (tip_x - head, y + head / 2)), style.GREY, 0.0,
                        closed=True, fill=style.GREY, group=gid))
