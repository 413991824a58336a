"""Where things go in a frame: the same rectangles for PNG, SVG, PDF and the viewer.

A frame is a *slide* in one of four layouts (:data:`LAYOUTS`): ``slide``
(title and step counter on top; the picture, its legend under it; the
pseudocode and under it the tree diagram in the right column; the narration and caption
across the bottom), ``picture+code``, ``picture+tree`` and ``picture`` (the
picture alone, edge to edge).  :func:`layout` measures the words (with the
faces every output draws with) and returns the picture's rectangle with its
world-to-pixel map, and the rectangles of the panels round it
(``Layout.boxes``); :mod:`viz.slide` fills those panels with glyphs.

Pseudocode is never cut: when a line is wider than its panel it wraps with a
hanging indent (:func:`wrap_code`); when the code is too long for a panel
beside the tree it takes the whole right column down to the bottom edge.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Iterable

import numpy as np

from viz.drawlist import style
from viz.drawlist.glyphs import measure
from viz.drawlist.codewrap import code_height, code_note
from viz.drawlist.items import DrawList, State
from viz.drawlist.legend_rows import legend_height, legend_rows

BoxPx = tuple[float, float, float, float]

#: The layouts of a frame, the first the default.
LAYOUTS = ("slide", "picture+code", "picture+tree", "picture")

#: The least share of the right column's height a tree panel under the code may have; and the share it
#: keeps above code that fits beside it (a tree of four levels stays readable).
TREE_ROOM = 0.4
#: The line height of words, in font sizes.
LINE = 1.22


@dataclass(frozen=True)
class Layout:
    """Pixel rectangles of a ``width`` x ``height`` frame (origin top-left, y down)
    and the uniform world-to-pixel map of a 2D draw list's view.

    ``boxes`` names the panels round the picture (``"title"``, ``"counters"``,
    ``"legend"``, ``"tree"``, ``"code"``, ``"words"``), each only where the
    layout has it.
    """

    width: int
    height: int
    draw: BoxPx                                 # x0, y0, x1, y1 of the picture
    legend: BoxPx
    title_at: tuple[float, float]               # top-left of the title text
    narration_at: tuple[float, float]           # top-left of the narration text
    caption_at: tuple[float, float]             # top-left of the caption text
    scale: float                                # pixels per world unit (2D)
    offset: tuple[float, float]                 # pixel position of world (0, 0) (2D)
    zoom: float = 1.0                           # labels and strokes this much larger (compact frames)
    name: str = "slide"
    boxes: dict[str, BoxPx] = field(default_factory=dict)

    @property
    def unit(self) -> float:
        """Pixels per style point: sizes in style are for a 1080-pixel-high frame."""
        return self.zoom * self.height / 1080.0

    def to_pixels(self, points: np.ndarray) -> np.ndarray:
        """World ``(n, 2)`` points to pixel ``(n, 2)`` points (y flipped)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        return np.column_stack([self.offset[0] + self.scale * p[:, 0], self.offset[1] - self.scale * p[:, 1]])


#: How much larger labels and strokes are in a compact frame (a small pane, read from afar).
COMPACT_ZOOM = 2.0


def check_layout(name: str) -> str:
    """``name`` if it is one of :data:`LAYOUTS`, else a one-line ValueError."""
    if name not in LAYOUTS:
        raise ValueError(f"layout: unknown layout {name!r} (expected: {', '.join(LAYOUTS)})")
    return name


def has_tree(dl: DrawList) -> bool:
    """True when the frame has a tree panel to show: a tree model, or nodes or cells to draw."""
    return getattr(dl, "tree", None) is not None or bool(dl.volumes)


def layout(drawlist: DrawList, width: int, height: int, name: str | None = None,
           legend: Iterable[State] | None = None) -> Layout:
    """The frame layout of ``drawlist`` at ``width`` x ``height`` pixels in layout ``name``
    (default: the draw list's own); ``legend``: the states its legend lists (default: the draw list's)."""
    name = check_layout(name or getattr(drawlist, "layout", "slide"))
    u = height / 1080.0
    m, g = style.MARGIN * u, style.GAP * u
    if drawlist.compact or name == "picture":   # the drawing alone, edge to edge
        return _fit(drawlist, width, height, (m, m, width - m, height - m), name,
                    {}, COMPACT_ZOOM if drawlist.compact else 1.0)
    boxes: dict[str, BoxPx] = {}
    head = header_lines(drawlist, width - 2 * m, u)
    top = m + head[2] + g
    boxes["title"] = (m, m, m + head[3], top - g)
    boxes["counters"] = (width - m - head[4], m, width - m, top - g)
    tree = has_tree(drawlist) and name in ("slide", "picture+tree")
    code = bool(drawlist.code) and name in ("slide", "picture+code")
    share = {"slide": 0.52, "picture+code": 0.5, "picture+tree": 0.4}[name] if (tree or code) else 0.0
    inner = width - 2 * m
    bottom = height - m
    words_h = words_height(drawlist, width - 2 * m, u)
    mid_bottom = bottom - words_h - (g if words_h else 0)
    rx0, lx1 = _columns(m, inner, share, g)
    if code:
        # The code keeps to its panel (a long one shows a window of lines round the current one,
        # :func:`viz.slide.code.code_glyphs`), so the picture keeps its room.
        note = code_note(drawlist.code, drawlist.code_added)
        fit_h = code_height(drawlist.code, width - m - rx0, u, note=note)
        room = mid_bottom - top - (TREE_ROOM * (mid_bottom - top) if tree else 0)
        want = code_height(drawlist.code, width - m - rx0, u, style.CODE_SIZE, note)
        code_h = min(max(fit_h, want), room) if tree else mid_bottom - top
        boxes["code"] = (rx0, top, width - m, top + code_h)
    left_bottom = bottom - words_h - (g if words_h else 0)
    boxes["words"] = (m, bottom - words_h, width - m, bottom)
    if tree:
        tree_top = boxes["code"][3] + g if code else top   # under the code
        boxes["tree"] = (rx0, tree_top, width - m, mid_bottom)
    rows = legend_rows(drawlist, legend)
    legend_h = legend_height(rows, lx1 - m, u)
    boxes["legend"] = (m, left_bottom - legend_h, lx1, left_bottom)
    picture = (m, top, lx1, left_bottom - legend_h - g)
    return _fit(drawlist, width, height, picture, name, boxes, 1.0)


def _columns(m: float, inner: float, share: float, g: float) -> tuple[float, float]:
    """The left edge of a right column taking ``share`` of the ``inner`` width, and the right edge of the left one."""
    if not share:
        return m + inner, m + inner
    split = m + inner * (1 - share)
    return split + g / 2, split - g / 2


def _fit(dl: DrawList, width: int, height: int, box: BoxPx, name: str, boxes: dict[str, BoxPx],
         zoom: float) -> Layout:
    """The layout whose picture is ``box``: the view scaled uniformly to fit it, centred."""
    x0, y0, x1, y1 = box
    lo, hi = dl.view.lo[:2], dl.view.hi[:2]
    extent = np.maximum(hi - lo, 1e-12)
    scale = float(min(max(x1 - x0, 1.0) / extent[0], max(y1 - y0, 1.0) / extent[1]))
    center_world = (lo + hi) / 2
    center_pixel = ((x0 + x1) / 2, (y0 + y1) / 2)
    offset = (center_pixel[0] - scale * center_world[0], center_pixel[1] + scale * center_world[1])
    words = boxes.get("words", (x0, y1, x1, y1))
    return Layout(width, height, box, boxes.get("legend", (x1, y0, x1, y1)), (box[0], 0.0) if not boxes
                  else boxes["title"][:2], words[:2], words[:2], scale, offset, dl.zoom or zoom, name, boxes)


# Measuring the words -------------------------------------------------------------------------


def header_lines(dl: DrawList, width: float, u: float) -> tuple[list[str], float, float, float, float]:
    """The title's lines, their size, the header's height, the title's width and the counters' width.

    The counters (the non-zero ones, and always the shape tests) and the step
    counter sit on the right; the title takes the rest, shrunk to fit down to
    the least text size, then wrapped.
    """
    small = style.SMALL_SIZE * u
    texts = counter_texts(dl)
    right = max([measure(t, style.CAPTION_SIZE * u if k == 0 else small) for k, t in enumerate(texts)] + [0.0])
    room = max(width - right - 2 * style.GAP * u, 0.3 * width)
    size = style.TITLE_SIZE * u
    if dl.title:
        size = max(style.MIN_TEXT * u, size * min(1.0, room / max(measure(dl.title, size, True), 1.0)))
    lines = wrap_words(dl.title, room, lambda s: measure(s, size, True)) if dl.title else []
    if len(lines) > 2:   # a title of two lines at most
        lines = cut(lines[:2], room, lambda s: measure(s, size, True))
    counters_h = LINE * style.CAPTION_SIZE * u + (LINE * small if len(texts) > 1 else 0.0)
    height = max(len(lines) * LINE * size, counters_h, LINE * style.TITLE_SIZE * u)
    return lines, size, height, room, right


def counter_texts(dl: DrawList) -> list[str]:
    """The header's right side, top to bottom: the step counter, then the counters on one line."""
    shown = [f"{name} {dl.counters.get(key, 0)}" for key, name in style.COUNTER_NAMES.items()
             if dl.counters.get(key, 0) or key == "primitive_tests"]
    return [t for t in (step_text(dl), "   ".join(shown)) if t]


def step_text(dl: DrawList) -> str:
    """The step counter as the slide shows it: "setup" on a setup frame (step 0), else the draw list's."""
    counter = dl.counter
    if counter.startswith("step 0 /"):
        return "setup"
    return counter


#: The narration and caption take at most this much of the frame's height: longer text shrinks, then is cut.
WORDS_ROOM = 0.3


def narration_lines(dl: DrawList, width: float, u: float) -> tuple[float, list[str], float, list[str]]:
    """The narration's size and lines (bold) and the caption's, wrapped at ``width``.

    Sizes are ``NARRATION_SIZE`` and ``CAPTION_SIZE``; words taller than
    :data:`WORDS_ROOM` of the frame shrink together (to 60%), and what still
    does not fit is cut: the caption first, then the narration, ending in "…".
    """
    room = WORDS_ROOM * 1080 * u
    for shrink in (1.0, 0.9, 0.8, 0.7, 0.6):
        n_size, c_size = style.NARRATION_SIZE * u * shrink, max(style.CAPTION_SIZE * shrink, style.MIN_TEXT) * u
        n_lines = wrap_words(dl.narration, width, lambda s: measure(s, n_size, True))
        c_lines = wrap_words(dl.caption, width, lambda s: measure(s, c_size))
        if _words_h(n_size, len(n_lines), c_size, len(c_lines)) <= room:
            return n_size, n_lines, c_size, c_lines
    n_room = max(1, int(room / (LINE * n_size)))
    if len(n_lines) > n_room:
        return n_size, cut(n_lines[:n_room], width, lambda s: measure(s, n_size, True)), c_size, []
    while c_lines and _words_h(n_size, len(n_lines), c_size, len(c_lines)) > room:
        c_lines = cut(c_lines[:-1], width, lambda s: measure(s, c_size)) if len(c_lines) > 1 else []
    return n_size, n_lines, c_size, c_lines


def _words_h(n_size: float, n_rows: int, c_size: float, c_rows: int) -> float:
    """The height of ``n_rows`` of narration and ``c_rows`` of caption."""
    return n_rows * LINE * n_size + ((0.3 + c_rows * LINE) * c_size if c_rows else 0.0)


def cut(lines: list[str], width: float, measure: "Callable[[str], float]") -> list[str]:
    """``lines`` with the last one shortened to end in an ellipsis within ``width`` pixels."""
    last = lines[-1]
    while last and measure(last + " …") > width:
        last = last.rsplit(" ", 1)[0] if " " in last else last[:-1]
    return lines[:-1] + [last + " …"]


def words_height(dl: DrawList, width: float, u: float) -> float:
    """The height of the narration and caption wrapped at ``width``."""
    n_size, n_lines, c_size, c_lines = narration_lines(dl, width, u)
    return _words_h(n_size, len(n_lines), c_size, len(c_lines))


def wrap_words(text: str, width: float, measure: "Callable[[str], float]") -> list[str]:
    """Greedy word wrap shared by every renderer: ``text`` (paragraphs split by
    newlines) broken at spaces into non-empty lines whose ``measure`` (a width in
    pixels, from the renderer's own font metrics) is at most ``width``, where words allow."""
    lines: list[str] = []
    for paragraph in text.splitlines() or [""]:
        line = ""
        for word in paragraph.split():
            trial = f"{line} {word}".strip()
            if line and measure(trial) > width:
                lines.append(line)
                line = word
            else:
                line = trial
        lines.append(line)
    return [line for line in lines if line]
