"""The parts every drawing of the tree panel shares: the text sizes tried, the sizes that follow from
them (:class:`Metrics`), and a node's box (:func:`node_box`) in its state's look, its name and its
shapes under it.  :mod:`viz.drawlist.tree_layout` draws a tree with them, :mod:`viz.drawlist.tree_row`
a grid's row of cells."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from viz.drawlist import style
from viz.drawlist.glyphs import Glyphs, Label, Rect, measure
from viz.drawlist.tree_collapse import TreeNode

__all__ = ["NAME_SIZES", "SMALL_BELOW", "SPREADS", "Metrics", "text_width", "box_width", "node_box"]

#: Node-name sizes tried, largest first, in pixels at 1080p (the last is the least allowed).
NAME_SIZES = (40, 36, 32, 30, 28)
#: How far apart siblings are tried, in node-name sizes, widest first.
SPREADS = (1.6, 1.1, 0.7)
#: Other text (shapes under leaves, counts, the row's heading) is this much smaller (24 px at the least).
SMALL_BELOW = 4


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
    def link(self) -> float:
        """The gap between two levels with no shapes under the upper one: room for the edges."""
        return 0.8 * self.name

    @property
    def gap(self) -> float:
        """The least gap between two siblings (and between their shapes' labels)."""
        return self.spread * self.name

    @property
    def step(self) -> float:
        return self.box_h + self.band


@lru_cache(maxsize=4096)
def text_width(text: str, size: float, bold: bool = False) -> float:
    return measure(text, size, bold)


def box_width(entry: TreeNode, m: Metrics) -> float:
    if entry.is_count:
        return text_width(entry.name, m.small) + 2 * m.pad
    return max(text_width(entry.name, m.name, True) + 2 * m.pad, m.box_h)


def node_box(glyphs: Glyphs, entry: TreeNode, cx: float, top: float, m: Metrics) -> None:
    """``entry`` centred at ``cx`` from ``top``: a rounded box in its state's look, its name, its shapes under it;
    a count: grey words in a dotted box."""
    half = box_width(entry, m) / 2
    if entry.is_count:
        gid = glyphs.group(entry.key)
        glyphs.add(Rect(cx - half, top + 0.1 * m.box_h, cx + half, top + 0.9 * m.box_h, stroke=style.LIGHT_GREY,
                        width=1.5 * m.unit, dash="dotted", radius=0.3 * m.name, group=gid))
        glyphs.add(Label(entry.name, cx, top + m.box_h / 2, m.small, style.GREY, "mm", group=gid))
        return
    assert entry.state is not None
    look = style.look(entry.state)
    gid = glyphs.group(entry.key, data_state=entry.state.value)
    radius = 0.3 * m.name
    glyphs.add(Rect(cx - half, top, cx + half, top + m.box_h, fill=style.BACKGROUND, radius=radius, group=gid))
    glyphs.add(Rect(cx - half, top, cx + half, top + m.box_h, fill=look.color, fill_alpha=look.fill_alpha,
                    stroke=look.color, width=look.width * m.unit, dash=look.dash, radius=radius, group=gid))
    glyphs.add(Label(entry.name, cx, top + m.box_h / 2, m.name, style.TEXT, "mm", bold=True, group=gid))
    if entry.shapes_text:
        glyphs.add(Label(entry.shapes_text, cx, top + m.box_h + 0.2 * m.name, m.small, style.TEXT, "ma", group=gid))
