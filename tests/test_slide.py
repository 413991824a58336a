"""The slide composition: every lesson in every layout exports, its text is readable from the back row,
its labels never overlap, and its SVG is machine-readable (ids, data-state, the current code line)."""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from lessons.loader import builtin_lessons, find_lesson
from lessons.runner import run_lesson
from raycaster.narration import Script
from raycaster.structures import bsp, bvh, grid, kdtree, naive, octree
from raycaster.trace import Trace
from viz.drawlist import style
from viz.drawlist.codewrap import wrap_code
from viz.drawlist.glyphs import label_box, overlaps
from viz.drawlist.items import DrawList
from viz.drawlist.layout import LAYOUTS
from viz.export.frames import ExportError, export, frame_size, lesson_frames
from viz.slide.compose import compose

LESSONS = [lesson.id for lesson in builtin_lessons()]
SIZE = (1920, 1080)


@lru_cache(maxsize=None)
def _run(lesson_id: str) -> object:
    return run_lesson(find_lesson(lesson_id))


@lru_cache(maxsize=None)
def _frames(lesson_id: str) -> tuple[DrawList, ...]:
    return tuple(f.drawlist for f in lesson_frames(_run(lesson_id)))  # type: ignore[arg-type]


def _svg_groups(svg: str) -> dict[str, str]:
    """Each ``<g id=...>`` element's id and its whole opening tag."""
    return {m.group(1): m.group(0) for m in re.finditer(r'<g id="([^"]+)"[^>]*>', svg)}


# Sizes and overlaps, measured on the composition -------------------------------------------------


@pytest.mark.parametrize("lesson_id", LESSONS)
def test_text_is_readable_from_the_back_row(lesson_id: str) -> None:
    """At 1920x1080 in slide layout: the narration at least 40 px, nothing under 24 px,
    shape and node labels of the picture at least 28 px (their style sizes)."""
    assert style.LABEL_SIZE >= 28 and style.LEGEND_SIZE >= 28
    for dl in _frames(lesson_id):
        glyphs = compose(dl, *SIZE).glyphs
        labels = [g for g in glyphs.labels() if g.text.strip()]
        assert labels
        assert min(g.size for g in labels) >= 24, (lesson_id, dl.counter, min(labels, key=lambda g: g.size))
        narration = [g for g in labels if g.group == "narration"]
        assert narration or not dl.narration
        assert all(g.size >= 40 for g in narration)


@pytest.mark.parametrize("lesson_id", LESSONS)
def test_no_two_labels_of_the_composition_overlap(lesson_id: str) -> None:
    for dl in _frames(lesson_id):
        boxes = [(g, label_box(g)) for g in compose(dl, *SIZE).glyphs.labels() if g.text.strip()]
        for k, (a, box_a) in enumerate(boxes):
            for b, box_b in boxes[k + 1:]:
                assert not overlaps(box_a, box_b), (lesson_id, dl.counter, a.text, b.text)


@pytest.mark.parametrize("lesson_id", LESSONS)
def test_panels_stay_inside_the_frame_and_off_the_picture(lesson_id: str) -> None:
    for dl in _frames(lesson_id)[:3]:
        slide = compose(dl, *SIZE)
        x0, y0, x1, y1 = slide.picture.draw
        for g in slide.glyphs.labels():
            if not g.text.strip():
                continue
            bx0, by0, bx1, by1 = label_box(g)
            assert 0 <= bx0 and bx1 <= SIZE[0] and 0 <= by0 and by1 <= SIZE[1], (lesson_id, g.text)
            assert not overlaps((bx0, by0, bx1, by1), (x0, y0, x1, y1)), (lesson_id, g.text)


@pytest.mark.parametrize("lesson_id", LESSONS)
def test_the_picture_layout_fills_the_frame(lesson_id: str) -> None:
    """``picture``: no words, and the scene's view fills at least 85% of the width or the height."""
    dl = _frames(lesson_id)[0]
    slide = compose(dl, *SIZE, layout="picture")
    assert slide.glyphs.items == []
    if dl.dim == 2:
        (ax, ay), (bx, by) = slide.picture.to_pixels(np.array([dl.view.lo[:2], dl.view.hi[:2]]))
        assert max(abs(bx - ax) / SIZE[0], abs(by - ay) / SIZE[1]) >= 0.85
    else:
        x0, y0, x1, y1 = slide.picture.draw
        assert max((x1 - x0) / SIZE[0], (y1 - y0) / SIZE[1]) >= 0.85


def test_every_code_line_is_whole() -> None:
    """Wrapped code keeps every character of every line, in order, with a hanging indent."""
    lines = kdtree.PSEUDOCODE
    rows = wrap_code(lines, 24.0, 700.0)
    for number, line in enumerate(lines, start=1):
        parts = [text for n, text in rows if n == number]
        assert "".join(p.strip() for p in parts).replace(" ", "") == line.strip().replace(" ", "")
        assert all(p.startswith(" " * (len(line) - len(line.lstrip()) + 1)) for p in parts[1:])


def test_the_code_panel_marks_the_current_line_and_added_lines() -> None:
    dl = next(d for d in _frames("kd-tree") if d.code_line is not None)
    glyphs = compose(dl, *SIZE).glyphs
    current = [gid for gid, attrs in glyphs.groups.items() if attrs.get("data-current") == "true"]
    assert current == [f"code-line-{dl.code_line}"]
    assert any(g.group == "code-note" and "not give" in g.text for g in glyphs.labels())
    assert all(g.bold for g in glyphs.labels() if g.group == f"code-line-{dl.code_line}")
    ordering = next(d for d in _frames("bvh-ordering") if d.code)
    notes = [g.text for g in compose(ordering, *SIZE).glyphs.labels() if g.group == "code-note"]
    assert notes and "not on the slide" in " ".join(notes)


def test_which_lines_are_added_follows_the_lecture() -> None:
    assert bsp.RAY_SCRIPT.added == frozenset() and bvh.REJECTION_SCRIPT.added == frozenset()
    assert naive.SCRIPT.added == frozenset()
    assert bvh.ORDERING_SCRIPT.added == {4, 6, 9}    # the slide's three "..." filled in
    for script in (grid.SCRIPT, kdtree.SCRIPT, octree.SCRIPT):
        assert script.added == {k for k, line in enumerate(script.pseudocode, 1) if line.strip()}
    assert 4 not in bsp.POINT_SCRIPT.added       # "Recursively test what side we are on" is the slide's
    with pytest.raises(ValueError, match="added line 9"):
        Script.of(("a", "b"), added=(9,))


def test_added_lines_round_trip_through_a_trace_and_old_traces_load() -> None:
    trace = next(q.trace for q in _run("uniform-grid").queries if q.trace.pseudocode)  # type: ignore[attr-defined]
    assert trace.added_lines
    again = Trace.from_json(trace.to_json())
    assert again.added_lines == trace.added_lines
    data = trace.to_dict()
    del data["added_lines"]
    assert Trace.from_dict(data).added_lines == frozenset()
    data["added_lines"] = ["x"]
    with pytest.raises(ValueError, match=r"added_lines\[0\]"):
        Trace.from_dict(data)


def test_the_legend_lists_only_the_states_the_query_uses() -> None:
    for dl in _frames("bsp-example-1"):
        states = {state for state, _ in dl.legend}
        used = {s.state for d in _frames("bsp-example-1") for s in d.shapes} | \
            {v.state for d in _frames("bsp-example-1") for v in d.volumes} | \
            {p.state for d in _frames("bsp-example-1") for p in d.planes}
        assert states <= used


def test_aspect_and_size() -> None:
    assert frame_size(None, "16:9") == (1920, 1080)
    assert frame_size(None, "4:3") == (1440, 1080)
    assert frame_size("800x600", "4:3") == (800, 600)
    with pytest.raises(ExportError, match="--aspect"):
        frame_size(None, "21:9")
    with pytest.raises(ExportError, match="--layout"):
        lesson_frames(_run("naive-loop"), layout="poster")  # type: ignore[arg-type]


# Exports: every lesson x every layout ----------------------------------------------------------


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("lesson_id", LESSONS)
def test_every_lesson_exports_in_every_layout(lesson_id: str, layout: str, tmp_path: Path) -> None:
    """PNG (one step) and, for 2D, SVG of every step: the code lines are ``<text>``, exactly one
    line is current on each step that has one, and picture elements carry a ``data-state``."""
    run = _run(lesson_id)
    written = export(run, tmp_path / "png", fmt="png", size=(960, 540), steps="1", query=1 if len(
        run.queries) > 1 else None, progress=False, layout=layout)  # type: ignore[arg-type]
    assert written and all(p.stat().st_size > 0 for p in written)
    if run.scene.dim != 2:  # type: ignore[attr-defined]
        return
    svgs = export(run, tmp_path / "svg", fmt="svg", size=(960, 540), progress=False, layout=layout)  # type: ignore
    if run.comparisons:   # small multiples, one pane per structure (tests/test_multiples.py)
        from viz.export.multiples import export_frames

        assert len(svgs) == len(export_frames(run))
        return
    frames = lesson_frames(run, layout=layout)  # type: ignore[arg-type]
    assert len(svgs) == len(frames)
    for path, frame in zip(svgs, frames):
        svg = path.read_text(encoding="utf-8")
        groups = _svg_groups(svg)
        states = re.findall(r'data-state="([a-z]+)"', svg)
        assert states and set(states) <= {s.value for s in style.LOOKS}
        dl = frame.drawlist
        code_shown = layout in ("slide", "picture+code") and dl.code
        current = [gid for gid, tag in groups.items() if 'data-current="true"' in tag]
        if code_shown:
            assert current == ([f"code-line-{dl.code_line}"] if dl.code_line else [])
            # every line, or (a long code) a window of whole lines round the current one, the rest counted
            shown = sorted(int(g.rsplit("-", 1)[1]) for g in groups if re.fullmatch(r"code-line-\d+(-\d+)?", g)
                           and g.count("-") == 2)
            texts = " ".join(re.findall(r"<text[^>]*>([^<]*)</text>", svg))
            hidden = [n for n, line in enumerate(dl.code, start=1) if line.strip() and n not in shown]
            if hidden:
                assert shown == list(range(shown[0], shown[-1] + 1)) and (dl.code_line or shown[0]) in shown
                above, below = [n for n in hidden if n < shown[0]], [n for n in hidden if n > shown[-1]]
                assert not above or re.search(r"⋮ \d+ lines above", texts)
                assert not below or re.search(r"⋮ \d+ lines below", texts)
            if 1 in shown:
                first = dl.code[0].split("(")[0].strip()
                assert first.replace("<", "&lt;") in texts
        else:
            assert current == [] and not any(g.startswith("code-line-") for g in groups)
        if getattr(dl, "tree", None) is not None and layout in ("slide", "picture+tree"):   # the tree diagram
            nodes = [tag for gid, tag in groups.items() if re.fullmatch(r"node-\d+", gid)]
            if dl.tree.nodes:
                assert nodes and all("data-state=" in tag for tag in nodes)
            else:   # a build's setup frame, a grid before its first cell: one line says so
                assert "tree-empty" in groups and not nodes
        if layout == "picture":
            assert "narration" not in groups and not any(g.startswith("legend-") for g in groups)
