"""Every step of a lesson's queries, as the HTML player needs it: the frame and its words.

A step is one event of a query's trace (``rayviz trace --jsonl`` numbers them:
``"step"``, the event's index, and ``"key_step"``); the player shows the key
steps, or every step.  Each step carries its frame (the slide composition:
2D as the ``--format svg`` SVG text, 3D as a PNG), its narration, caption,
counters and the pseudocode's current line, so they can be live text.
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass, field, replace
from typing import Callable

from lessons.runner import LessonRun, QueryRun
from raycaster.events import EventKind
from viz.drawlist.items import DrawList, draw_list
from viz.export.frames import caption_for
from viz.slide.legend import with_legend

#: The counters of the text panel, in the slide's words.
COUNTER_WORDS = {"node_visits": "nodes visited", "box_tests": "box tests", "cell_visits": "cells visited",
                 "primitive_tests": "shape tests", "early_exits": "early exits"}


@dataclass
class Step:
    """One step of a query: its event, its numbers in both modes, its words and its frame."""

    event: int                 # the event's index in the trace (``trace --jsonl``'s "step")
    key: bool                  # a key step (the slide's)
    key_step: int              # the key step it is, or follows (0: the setup frame)
    number_all: int            # its number among every step (``export --all``'s)
    narration: str
    caption: str
    code_line: int | None
    counters: str
    code: tuple[str, ...]
    frame: object = None       # the draw list (or small-multiples frame) to render
    svg: str = ""              # 2D: the frame as SVG text
    png: bytes = b""           # 3D: the frame as PNG


@dataclass
class QuerySteps:
    """A query's steps and, once merged in, its predict-mode questions."""

    number: int
    title: str
    steps: list[Step]
    questions: list[dict] = field(default_factory=list)


def key_step_numbers(run: QueryRun) -> list[int]:
    """Per event, the key step it is or follows, as ``rayviz trace`` numbers key steps (0: setup)."""
    numbers, number = [], 0
    for event in run.trace.events:
        number += event.key and event.kind is not EventKind.SETUP
        numbers.append(number)
    return numbers


def counters_text(counters: dict[str, int]) -> str:
    """``"nodes visited 1, box tests 3, shape tests 0"`` (the counters a draw list carries)."""
    return ", ".join(f"{COUNTER_WORDS.get(k, k.replace('_', ' '))} {v}" for k, v in counters.items())


def query_steps(run: LessonRun, query: int | None = None, layout: str = "slide") -> list[QuerySteps]:
    """Every event of every query (or of query ``query``, 1-based) as :class:`Step` s in slide layout
    ``layout``, frames not yet rendered."""
    from viz.drawlist.layout import LAYOUTS
    from viz.export.options import ExportError

    if layout not in LAYOUTS:
        raise ExportError(f"--layout: unknown layout {layout!r} (expected: {', '.join(LAYOUTS)})")
    if run.comparisons:
        return _multiples_steps(run, query)
    lesson = run.lesson
    camera = lesson.spec.camera.to_camera() if lesson.spec.camera else None
    out: list[QuerySteps] = []
    for q in run.queries:
        if query is not None and q.number != query:
            continue
        events = q.trace.events
        setup = bool(events) and events[0].kind is EventKind.SETUP
        title = lesson.spec.title if len(run.queries) == 1 else f"{lesson.spec.title} — {q.title}"
        structure = q.structure_of(run)
        steps = []
        for index, (event, ks) in enumerate(zip(events, key_step_numbers(q))):
            caption = caption_for(lesson, q.number, ks)
            dl = replace(draw_list(run.scene, structure, q.trace, index, title=title, caption=caption, camera=camera),
                         layout=layout)
            steps.append(Step(index, bool(event.key), ks, index if setup else index + 1, dl.narration, caption,
                              dl.code_line, counters_text(dl.counters), tuple(dl.code), dl))
        with_legend([[s.frame for s in steps]])   # the legend lists the states the query uses
        out.append(QuerySteps(q.number, q.title, steps))
    return out


def _multiples_steps(run: LessonRun, query: int | None) -> list[QuerySteps]:
    """A lesson comparing structures: its small-multiples frames (key steps: one pane per structure)."""
    from viz.export.multiples import export_frames

    by_query: dict[str, list[Step]] = {}
    for stem, number, frame in export_frames(run, None, query, False):
        words = "; ".join(f"{p.name}: {p.drawlist.narration}" for p in frame.panes if p.drawlist.narration)
        counters = "; ".join(f"{p.kind}: {counters_text(p.counters)}" for p in frame.panes)
        by_query.setdefault(stem, []).append(Step(number, True, number, number, words or frame.counter,
                                                  frame.caption, None, counters, (), frame))
    numbers = [q for q in run.queries if not q.spec.build and (query is None or q.number == query)]
    return [QuerySteps(q.number, q.title, steps) for q, steps in zip(numbers, by_query.values())]


#: What the page leaves out of matplotlib's SVG: the XML prolog, the DOCTYPE (a URL) and the metadata.
_PROLOG = re.compile(r"\A.*?(?=<svg\b)", re.S)
_METADATA = re.compile(r"\s*<metadata>.*?</metadata>", re.S)


def svg_text(frame: object, size: tuple[int, int]) -> str:
    """The frame as the ``--format svg`` SVG (ids, ``data-state``, ``data-current``), inline-ready."""
    from matplotlib import rc_context

    from viz import vector
    from viz.export.multiples import MultiFrame
    from viz.export import multiples_vector
    from viz.vector.glyphs import add_group_attributes

    with rc_context(vector.RC):
        fig = (multiples_vector.figure_for(frame, size) if isinstance(frame, MultiFrame)
               else vector.figure_for(frame, size))  # type: ignore[arg-type]
        buffer = io.StringIO()
        fig.savefig(buffer, format="svg", dpi=vector.DPI, metadata={"Date": None})
    text = add_group_attributes(buffer.getvalue(), getattr(fig, "rayviz_attributes", {}))
    return _METADATA.sub("", _PROLOG.sub("", text, count=1), count=1)


def png_bytes(frame: DrawList, size: tuple[int, int], renderer: object, colours: int = 256) -> bytes:
    """The 3D frame as a PNG of ``colours`` palette colours (a quarter of the bytes of full colour;
    ``colours=0``: full colour)."""
    from PIL import Image

    image = renderer.render(frame, size=size).convert("RGB")  # type: ignore[attr-defined]
    if colours:
        image = image.quantize(colours, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    buffer = io.BytesIO()
    image.save(buffer, format="PNG", optimize=bool(colours), compress_level=9)
    return buffer.getvalue()


def render_steps(queries: list[QuerySteps], dim: int, size: tuple[int, int], renderer: object | None = None,
                 tick: Callable[[], None] = lambda: None) -> None:
    """Render every step's frame: SVG text in 2D, PNG in 3D (with ``renderer``, by default a headless one)."""
    if dim == 3 and renderer is None:
        from viz.gl import FrameRenderer

        renderer = FrameRenderer()
    for q in queries:
        for step in q.steps:
            if dim == 3:
                step.png = png_bytes(step.frame, size, renderer)  # type: ignore[arg-type]
            else:
                step.svg = svg_text(step.frame, size)
            tick()


def only_key(queries: list[QuerySteps]) -> list[QuerySteps]:
    """The same queries with their key steps only."""
    return [replace(q, steps=[s for s in q.steps if s.key]) for q in queries]
