"""Small multiples: every structure of a lesson's ``compare`` list side by side, one pane each.

"All are independent of the viewer position; all need to be adapted if the
geometry changes" — the ``all-structures`` lesson shows the same scene and ray
through every structure.  Its frames are grids of panes (2x3 for six), one
pane per structure (the lesson's own first, then its ``compare`` list), each a
compact draw list of that structure's own trace at the same step number ``k``
(a pane whose trace has ended shows its last step, marked "done"), with the
structure's name and its counters so far.  After the side-by-side part comes,
where the lesson ``moves`` shapes, the moved scene: every structure rebuilt on
it and traced again, so the panes end on the new hit.

Captions: the lesson's sections caption the side-by-side part by their step
(counted on the shared step ``k``); in a lesson with ``moves``, its last
section captions the frames after the move instead.

:func:`multiples_frames` makes the frames (plain data); :class:`MultiplesRenderer`
draws them as PNG images (and anything else with the renderer it wraps); the
panels around the panes (title, step, caption, pane names and counters) are
:class:`~viz.drawlist.glyphs.Glyphs`, so the SVG/PDF writer
(:mod:`viz.export.multiples_vector`) draws the same.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from PIL import Image, ImageDraw

from lessons.runner import LessonRun
from raycaster.events import EventKind
from raycaster.trace import Trace
from viz.drawlist import style
from viz.drawlist.glyphs import Glyphs, Label, Rect, measure
from viz.drawlist.items import DrawList, draw_list
from viz.drawlist.layout import wrap_words

#: The counters a pane shows, short (the non-zero ones; shape tests always).
COUNTERS = {"primitive_tests": "shape tests", "box_tests": "box tests", "cell_visits": "cells",
            "node_visits": "nodes", "early_exits": "early exits"}
#: Text sizes in pixels at 1080p: pane names, counters, the step, the caption, the title.
NAME_SIZE, COUNTER_SIZE, STEP_SIZE, CAPTION_SIZE, TITLE_SIZE = 30, 24, 28, 28, 34
#: Shape and box labels inside a pane, pixels at 1080p.
PANE_LABEL_SIZE = 28
BORDER = style.LIGHT_GREY


@dataclass
class Pane:
    """One structure at one step: its compact draw list, its counters so far, and whether its trace has ended."""

    kind: str
    name: str                # as shown: "bvh (this lesson's)", "grid"...
    drawlist: DrawList
    step: int                # the pane's own key step shown (1-based)
    steps: int               # its trace's key steps
    done: bool
    counters: dict[str, int]
    hit: str | None = None   # the closest hit so far, by label (shown only once the pane is done)


@dataclass
class MultiFrame:
    """A frame of small multiples: the lesson's title, the shared step, the caption and one pane per structure."""

    title: str
    step: int
    steps: int
    caption: str
    panes: list[Pane]
    moved: bool = False      # after the lesson's ``moves``: the moved scene, every structure rebuilt
    dim: int = 2

    @property
    def counter(self) -> str:
        """The step as shown: ``"step 3 / 18"``, after the move ``"after the move: step 3 / 19"``."""
        where = "setup" if self.step == 0 else f"step {self.step} / {self.steps}"
        return ("after the move: " if self.moved else "") + where


def structures_of(run: LessonRun) -> list[tuple[str, object, list[Trace]]]:
    """``(kind, structure, traces per ray query)`` for the lesson's own structure and each one it compares."""
    from lessons.runner import make_structure

    own = [q.trace for q in run.queries if not q.spec.build]
    rows: list[tuple[str, object, list[Trace]]] = [(run.structure.kind, run.structure, own)]
    for kind, traces in run.comparisons.items():
        if kind != run.structure.kind:
            rows.append((kind, make_structure(run.lesson, run.scene, kind), traces))
    return rows


def _keys(trace: Trace, all_steps: bool = False) -> list[int]:
    """The events a pane steps through: the key ones (the slide's steps), or every one."""
    return [k for k, e in enumerate(trace.events) if e.key or all_steps] or list(range(len(trace.events)))


def _part(run: LessonRun, query: int, title: str, captions: list[tuple[int, str]], moved: bool,
          all_steps: bool = False) -> list[MultiFrame]:
    """The frames of ray query ``query`` (0-based among the ray queries) of ``run``, every structure in step."""
    rows = structures_of(run)
    keys = [_keys(traces[query], all_steps) for _, _, traces in rows]
    # Frame 0 is the setup frame (every pane's scene and structure, nothing tested) where the traces open with one.
    setup = all(traces[query].events and traces[query].events[0].kind is EventKind.SETUP for _, _, traces in rows)
    base = 0 if setup else 1
    steps = max(len(k) for k in keys) - 1 + base
    frames = []
    for k in range(base, steps + 1):
        panes, taken = [], []     # taken: the key steps each pane has taken, and whether it is done
        for (kind, structure, traces), key in zip(rows, keys):
            trace = traces[query]
            mine = min(k - base, len(key) - 1)   # the pane's own event shown: an index into ``key``
            done = mine == len(key) - 1
            taken.append((sum(1 for e in key[:mine + 1] if trace.events[e].key
                              and trace.events[e].kind is not EventKind.SETUP), done))
            dl = draw_list(run.scene, structure, trace, key[mine], title=kind)  # type: ignore[arg-type]
            dl = dataclasses.replace(dl, compact=True)
            event = trace.events[key[mine]]
            hit = run.scene[event.best[1]].label if done and event.best is not None else None
            name = kind + (" (this lesson's)" if kind == run.structure.kind and len(rows) > 1 else "")
            panes.append(Pane(kind, name, dl, mine + base, len(key) - 1 + base, done, dict(dl.counters), hit))
        # The sections count the key steps every pane still running has taken (all of them once all are done).
        running = [n for n, done in taken if not done]
        reached = min(running) if running else max(n for n, _ in taken)
        caption = ""
        for first, text in captions:
            if first <= reached:
                caption = text
        frames.append(MultiFrame(title, k, steps, caption, panes, moved, run.scene.dim))
    return frames


def multiples_frames(run: LessonRun, all_steps: bool = False) -> list[tuple[str, list[MultiFrame]]]:
    """The small-multiples frames of a lesson with a ``compare`` list: ``(file stem, frames)`` per ray query,
    each the side-by-side part and, where the lesson moves shapes, the part after the move; with
    ``all_steps`` the panes step through every event, not only the key ones."""
    lesson = run.lesson
    sections = list(lesson.spec.sections)
    after = sections.pop() if run.after_moves is not None and len(sections) > 1 else None
    ray_queries = [q for q in run.queries if not q.spec.build]
    out = []
    for i, query in enumerate(ray_queries):
        title = lesson.spec.title if len(ray_queries) == 1 else f"{lesson.spec.title} — {query.title}"
        captions = [(s.step, s.caption) for s in sections if s.query == query.number]
        frames = _part(run, i, title, captions, False, all_steps)
        if run.after_moves is not None:
            moved_caption = [(0, after.caption)] if after is not None else []
            frames += _part(run.after_moves, i, title, moved_caption, True, all_steps)
        stem = lesson.id if len(ray_queries) == 1 else f"{lesson.id}-q{query.number}"
        out.append((stem, frames))
    return out


def export_frames(run: LessonRun, steps: str | None = None, query: int | None = None,
                  all_steps: bool = False) -> list[tuple[str, int, MultiFrame]]:
    """``(file stem, number, frame)`` for ``rayviz export``: every part of every ray query (or of query
    ``query``), numbered on from 0 (the setup frame, where the traces open with one) through the part after
    the move; ``steps`` picks numbers as ``--steps`` does."""
    from viz.export.options import ExportError, parse_steps

    parts = multiples_frames(run, all_steps)
    numbers = [q.number for q in run.queries if not q.spec.build]
    if query is not None and query not in numbers:
        raise ExportError(f"--query: lesson {run.lesson.id} has ray queries {', '.join(map(str, numbers))}")
    chosen = []
    for number, (stem, frames) in zip(numbers, parts):
        if query is None or number == query:
            first = frames[0].step if frames else 1   # 0: the first frame is the setup frame
            chosen += [(stem, k, frames[k - first]) for k in parse_steps(steps, len(frames) - 1 + first, first)]
    return chosen


@dataclass(frozen=True)
class Grid:
    """Where a multiples frame's parts go, in pixels: the panes' boxes and the picture box inside each."""

    width: int
    height: int
    unit: float
    panes: list[tuple[float, float, float, float]]      # each pane's border
    pictures: list[tuple[int, int, int, int]]           # each pane's picture (whole pixels)
    caption_top: float


def grid(frame: MultiFrame, width: int, height: int) -> Grid:
    """The layout of ``frame`` at ``width`` x ``height``: panes in rows of three (two for four panes)."""
    u = height / 1080.0
    n = len(frame.panes)
    cols = 2 if n == 4 else min(n, 3) if n <= 6 else math.ceil(math.sqrt(n * 16 / 9))
    rows = math.ceil(n / cols)
    margin, gap = 0.02 * width, 14 * u
    caption_lines = max(1, len(_caption_lines(frame.caption, CAPTION_SIZE * u, width - 2 * margin)))
    caption_top = height - margin - caption_lines * 1.25 * CAPTION_SIZE * u
    top, bottom = 0.085 * height, caption_top - 10 * u
    w = (width - 2 * margin - (cols - 1) * gap) / cols
    h = (bottom - top - (rows - 1) * gap) / rows
    header = (1.3 * NAME_SIZE + 1.3 * COUNTER_SIZE + 10) * u
    panes, pictures = [], []
    for k in range(n):
        r, c = divmod(k, cols)
        x0, y0 = margin + c * (w + gap), top + r * (h + gap)
        panes.append((x0, y0, x0 + w, y0 + h))
        pictures.append((round(x0 + 4 * u), round(y0 + header), round(x0 + w - 4 * u), round(y0 + h - 4 * u)))
    return Grid(width, height, u, panes, pictures, caption_top)


def _caption_lines(text: str, size: float, width: float) -> list[str]:
    return wrap_words(text, width, lambda line: measure(line, size)) if text else []


def pane_zoom(picture: tuple[int, int, int, int], unit: float) -> float:
    """The zoom of a pane's compact layout that draws its labels ``PANE_LABEL_SIZE`` pixels (at 1080p) high
    in a frame of ``unit`` pixels per 1080p pixel."""
    height = max(picture[3] - picture[1], 16)
    return PANE_LABEL_SIZE * unit * 1080.0 / (style.LABEL_SIZE * height)


def panel_glyphs(frame: MultiFrame, g: Grid) -> Glyphs:
    """Everything but the pictures, as glyphs: title, step, caption, and per pane its border, name and counters."""
    u, glyphs = g.unit, Glyphs()
    margin = 0.02 * g.width
    room = g.width - 2 * margin - measure(frame.counter, STEP_SIZE * u) - 30 * u
    title = TITLE_SIZE * u * min(1.0, max(24 / TITLE_SIZE, room / max(measure(frame.title, TITLE_SIZE * u, True), 1)))
    glyphs.add(Label(frame.title, margin, 0.025 * g.height + (TITLE_SIZE * u - title) / 2, title, bold=True,
                     group="title"))
    glyphs.add(Label(frame.counter, g.width - margin, 0.025 * g.height + 3 * u, STEP_SIZE * u, style.GREY, "ra",
                     group="step"))
    for k, line in enumerate(_caption_lines(frame.caption, CAPTION_SIZE * u, g.width - 2 * margin)):
        glyphs.add(Label(line, margin, g.caption_top + k * 1.25 * CAPTION_SIZE * u, CAPTION_SIZE * u,
                         group="caption"))
    for pane, (x0, y0, x1, y1) in zip(frame.panes, g.panes):
        gid = glyphs.group(f"pane-{pane.kind}", data_kind=pane.kind, data_done=str(pane.done).lower())
        glyphs.add(Rect(x0, y0, x1, y1, stroke=style.TEXT if pane.done else BORDER, width=2 * u, radius=6 * u,
                        group=gid))
        glyphs.add(Label(pane.name, x0 + 12 * u, y0 + 8 * u, NAME_SIZE * u, bold=True, group=gid))
        state = f"done: hit {pane.hit}" if pane.done and pane.hit else "done: no hit" if pane.done else \
            "setup" if pane.step == 0 else f"step {pane.step} / {pane.steps}"
        glyphs.add(Label(state, x1 - 12 * u, y0 + 11 * u, COUNTER_SIZE * u, style.TEXT if pane.done else style.GREY,
                         "ra", bold=pane.done, group=gid))
        shown = [f"{name} {pane.counters.get(key, 0)}" for key, name in COUNTERS.items()
                 if pane.counters.get(key, 0) or key == "primitive_tests"]
        text = " · ".join(shown)
        while len(shown) > 1 and measure(text, COUNTER_SIZE * u) > x1 - x0 - 24 * u:
            shown.pop()
            text = " · ".join(shown)
        glyphs.add(Label(text, x0 + 12 * u, y0 + (8 + 1.3 * NAME_SIZE) * u, COUNTER_SIZE * u, style.GREY,
                         group=gid))
    return glyphs


def pane_drawlist(pane: Pane, picture: tuple[int, int, int, int], unit: float) -> DrawList:
    """``pane``'s compact draw list, zoomed so that its labels read at the pane's size."""
    return dataclasses.replace(pane.drawlist, zoom=pane_zoom(picture, unit))


class MultiplesRenderer:
    """Renders :class:`MultiFrame` images (and plain draw lists) with a :class:`viz.gl.FrameRenderer`.

    It stands in for the frame renderer of :func:`viz.export.frames.export`:
    ``render(item, size, transparent)`` takes either kind of frame.
    """

    def __init__(self, inner: object | None = None) -> None:
        if inner is None:
            from viz.gl import FrameRenderer

            inner = FrameRenderer()
        self.inner = inner

    def render(self, item: object, size: tuple[int, int] = (1920, 1080), transparent: bool = False) -> Image.Image:
        """The image of ``item`` (a :class:`MultiFrame` or a draw list) at ``size``."""
        if not isinstance(item, MultiFrame):
            return self.inner.render(item, size=size, transparent=transparent)  # type: ignore[attr-defined]
        width, height = size
        g = grid(item, width, height)
        background = (0, 0, 0, 0) if transparent else tuple(round(255 * c) for c in style.BACKGROUND) + (255,)
        image = Image.new("RGBA", (width, height), background)
        for pane, box in zip(item.panes, g.pictures):
            w, h = max(16, box[2] - box[0]), max(16, box[3] - box[1])
            picture = self.inner.render(pane_drawlist(pane, box, g.unit), size=(w, h),  # type: ignore[attr-defined]
                                        transparent=transparent)
            image.alpha_composite(picture, (box[0], box[1]))
        return paint_pillow(image, panel_glyphs(item, g))

    def close(self) -> None:
        """Close the wrapped renderer."""
        self.inner.close()  # type: ignore[attr-defined]


def paint_pillow(image: Image.Image, glyphs: Glyphs) -> Image.Image:
    """``glyphs``' rectangles (outlines) and labels drawn over ``image`` with Pillow."""
    from viz.gl.text import Text, draw_texts

    draw = ImageDraw.Draw(image)
    texts = []
    for glyph in glyphs.items:
        if isinstance(glyph, Rect) and glyph.stroke is not None:
            color = tuple(round(255 * c) for c in glyph.stroke) + (255,)
            draw.rounded_rectangle((glyph.x0, glyph.y0, glyph.x1, glyph.y1), radius=glyph.radius, outline=color,
                                   width=max(1, round(glyph.width)))
        elif isinstance(glyph, Label):
            texts.append(Text(glyph.text, (glyph.x, glyph.y), glyph.size, glyph.color, glyph.anchor, glyph.bold,
                              halo=False))
    return draw_texts(image, texts)
