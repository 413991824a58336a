"""SVG and PDF frames: they open, text stays text, colours come from the style, one PDF page per step."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
import zlib
from pathlib import Path

import pytest
from matplotlib.colors import to_hex
from matplotlib.figure import Figure

from lessons.loader import find_lesson
from lessons.runner import run_lesson
from viz import vector
from viz.drawlist import style
from viz.drawlist.items import DrawList, State, draw_list

SVG = "{http://www.w3.org/2000/svg}"


def _draw_lists(lesson_id: str) -> list[DrawList]:
    run = run_lesson(find_lesson(lesson_id))
    trace = run.queries[0].trace
    caption = run.lesson.spec.sections[0].caption if run.lesson.spec.sections else ""
    return [draw_list(run.scene, run.structure, trace, k, title=run.lesson.spec.title, caption=caption)
            for k in range(len(trace.events))]


@pytest.fixture(scope="module")
def bsp3() -> list[DrawList]:
    return _draw_lists("bsp-example-3")


def _svg_texts(path: Path) -> list[str]:
    root = ET.parse(path).getroot()     # parses as XML, or raises
    assert root.tag == f"{SVG}svg"
    return ["".join(t.itertext()) for t in root.iter(f"{SVG}text")]


def _pdf_texts(data: bytes) -> list[str]:
    """The strings shown by every BT..ET block of the (Flate) content streams, decoded
    as matplotlib writes Type 42 text: UTF-16BE in literal strings, kerned with TJ."""
    escapes = {b"n": b"\n", b"r": b"\r", b"t": b"\t", b"b": b"\b", b"f": b"\f"}
    unescape = lambda s: re.sub(rb"\\(.)", lambda m: escapes.get(m.group(1), m.group(1)), s, flags=re.S)  # noqa
    texts = []
    for raw in re.findall(rb"stream\r?\n(.*?)\r?\nendstream", data, re.S):
        try:
            content = zlib.decompress(raw)
        except zlib.error:
            continue
        for block in re.findall(rb"\bBT\b(.*?)\bET\b", content, re.S):
            parts = re.findall(rb"\(((?:\\.|[^\\)])*)\)", block, re.S)
            texts.append(b"".join(unescape(p) for p in parts).decode("utf-16-be", "replace"))
    return texts


def test_svg_has_every_label_and_the_narration_as_text(bsp3: list[DrawList], tmp_path: Path) -> None:
    frame = bsp3[3]
    out = vector.render_svg(frame, tmp_path / "frame.svg")
    assert out == tmp_path / "frame.svg" and out.exists()
    assert not list(tmp_path.glob(".*.tmp"))
    texts = _svg_texts(out)
    for shape in frame.shapes:
        assert shape.label in texts
    for plane in frame.planes:
        assert plane.name in texts
    joined = " ".join(texts)
    assert frame.narration and frame.narration in joined
    assert frame.title in joined and frame.caption in joined
    assert frame.counter in texts and frame.counter.startswith("step ")
    for _, label in frame.legend:
        assert label in texts
    assert "DejaVuSans-" not in out.read_text()     # no glyphs drawn as paths


def test_svg_colours_and_dashes_come_from_the_style(bsp3: list[DrawList], tmp_path: Path) -> None:
    svg = vector.render_svg(bsp3[3], tmp_path / "frame.svg").read_text()
    for state in State:     # every state is in the legend at least
        assert to_hex(style.look(state).color) in svg, state
    for color in (style.RAY_PART_COLOR, style.PLANE_COLOR, style.RAY_COLOR, style.TEXT):
        assert to_hex(color) in svg
    assert "stroke-dasharray" in svg            # pruned and skipped swatches
    assert 'id="shape-A"' in svg and 'id="narration"' in svg   # named groups, for editing


def test_svg_point_query_and_final_hit(bsp3: list[DrawList], tmp_path: Path) -> None:
    done = _svg_texts(vector.render_svg(bsp3[-1], tmp_path / "done.svg"))
    assert "Intersection with D. Done!" in " ".join(done) and "closest hit" in done
    point = _draw_lists("bsp-example-1")[-1]
    texts = _svg_texts(vector.render_svg(point, tmp_path / "point.svg", size=(1280, 720)))
    assert "query point" in texts and point.narration in " ".join(texts)


def test_pdf_has_one_page_per_draw_list_with_text_as_text(bsp3: list[DrawList], tmp_path: Path) -> None:
    out = vector.render_pdf(bsp3, tmp_path / "handout.pdf", size=(960, 540))
    data = out.read_bytes()
    assert data.startswith(b"%PDF")
    assert len(re.findall(rb"/Type\s*/Page\b", data)) == len(bsp3)
    assert b"/FontFile2" in data and b"/Type3" not in data     # embedded TrueType (fonttype 42)
    texts = _pdf_texts(data)
    joined = " ".join(texts)
    for frame in bsp3:
        assert frame.narration in joined
    for k in range(len(bsp3)):
        assert bsp3[k].counter in texts


def test_pdf_of_a_bvh_lesson(tmp_path: Path) -> None:
    frames = _draw_lists("bvh-ordering")[:3]
    data = vector.render_pdf(iter(frames), tmp_path / "bvh.pdf").read_bytes()
    assert len(re.findall(rb"/Type\s*/Page\b", data)) == 3


def test_figure_is_in_pixels_with_y_down(bsp3: list[DrawList]) -> None:
    fig = vector.figure_for(bsp3[0], (800, 450))
    assert isinstance(fig, Figure)
    assert tuple(fig.get_size_inches() * fig.dpi) == pytest.approx((800, 450))
    (ax,) = fig.axes
    assert ax.get_xlim() == (0, 800) and ax.get_ylim() == (450, 0)


def test_3d_is_refused(tmp_path: Path) -> None:
    frame = _draw_lists("ray-triangle")[0]
    assert frame.dim == 3
    message = "SVG/PDF export is for 2D lessons; use png for 3D"
    with pytest.raises(ValueError, match=re.escape(message)):
        vector.render_svg(frame, tmp_path / "x.svg")
    with pytest.raises(ValueError, match=re.escape(message)):
        vector.render_pdf([frame], tmp_path / "x.pdf")
    with pytest.raises(ValueError, match=re.escape(message)):
        vector.figure_for(frame, (640, 360))
    assert not list(tmp_path.iterdir())


def test_bad_arguments(bsp3: list[DrawList], tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        vector.render_pdf([], tmp_path / "empty.pdf")
    with pytest.raises(ValueError):
        vector.figure_for(bsp3[0], (0, 100))
    with pytest.raises(OSError):
        vector.render_svg(bsp3[0], tmp_path / "missing" / "frame.svg")
    assert [p.name for p in tmp_path.iterdir()] == []


def test_long_text_is_wrapped_or_cut(bsp3: list[DrawList], tmp_path: Path) -> None:
    frame = bsp3[0]
    frame = DrawList(**{**frame.__dict__, "title": "a long title " * 30, "narration": "word " * 1000})
    texts = _svg_texts(vector.render_svg(frame, tmp_path / "long.svg", size=(1280, 720)))
    narration = [t for t in texts if t.startswith("word")]
    assert narration and narration[-1].endswith("…")   # shrunk to half, then cut above the bottom
    assert sum(t.startswith("a long title") for t in texts) == 1
