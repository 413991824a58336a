"""``rayviz export --format html``: one self-contained file, every step, the export's own SVG frames."""

from __future__ import annotations

import base64
import gzip
import json
import re
from pathlib import Path

import pytest

from lessons.loader import find_lesson
from lessons.runner import run_lesson
from viz.cli import main
from viz.export.frames import lesson_frames
from viz.html.steps import svg_text


def page_data(path: Path) -> dict:
    """The player's data, unpacked as the browser unpacks it."""
    text = path.read_text(encoding="utf-8")
    packed = re.search(r'<script type="application/octet-stream" id="rayviz-data">([^<]*)</script>', text).group(1)
    return json.loads(gzip.decompress(base64.b64decode(packed)))


def step_svg(data: dict, step: dict) -> str:
    runs = step["svg"]
    return "\n".join(data["chunks"][i] for r in range(0, len(runs), 2) for i in range(runs[r], runs[r] + runs[r + 1]))


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("html")
    assert main(["export", "bsp-example-2", "--format", "html", "--out", str(out)]) == 0
    return out / "bsp-example-2.html"


def test_one_file_with_every_step_of_every_query(exported, capsys):
    assert sorted(p.name for p in exported.parent.iterdir()) == ["bsp-example-2.html"]
    run = run_lesson(find_lesson("bsp-example-2"))
    data = page_data(exported)
    assert [q["number"] for q in data["queries"]] == [q.number for q in run.queries]
    for q, query in zip(data["queries"], run.queries):
        events = query.trace.events
        assert [s["n"] for s in q["steps"]] == [e.narration for e in events]
        assert [s["k"] for s in q["steps"]] == [bool(e.key) for e in events]
        keys = query.trace.key_steps
        assert [s["e"] for s in q["steps"] if s["k"]] == [k for k in keys if k is not None]


def test_each_key_step_is_the_svg_export_of_that_step(exported):
    run = run_lesson(find_lesson("bsp-example-2"))
    data = page_data(exported)
    steps = [s for s in data["queries"][0]["steps"] if s["k"]]
    frames = lesson_frames(run)
    assert len(frames) == len(steps)
    for frame, step in zip(frames, steps):
        assert step_svg(data, step) == svg_text(frame.drawlist, (1920, 1080)), frame.number
        assert 'data-state="' in step_svg(data, step) and 'id="code-line-' in step_svg(data, step)


def test_the_file_is_self_contained_and_small(exported):
    text = exported.read_text(encoding="utf-8")
    assert "http:" not in text and "https:" not in text
    assert not re.search(r"""(src|href)\s*=\s*["']?\s*(//|(?!data:)[a-z][a-z0-9+.-]*:)""", text, re.I)
    assert exported.stat().st_size < 2_000_000


def test_query_writes_that_query_only(tmp_path):
    assert main(["export", "kd-tree", "--format", "html", "--query", "2", "--out", str(tmp_path)]) == 0
    data = page_data(tmp_path / "kd-tree-q2.html")
    assert [q["number"] for q in data["queries"]] == [2]


@pytest.mark.parametrize("args, message", [
    (["--steps", "2-3"], "--steps: html holds every step"),
    (["--transparent"], "--transparent: html holds every step"),
    (["--query", "9"], "--query: lesson bsp-example-2 has queries 1 to 1"),
])
def test_bad_options_are_one_line(tmp_path, capsys, args, message):
    assert main(["export", "bsp-example-2", "--format", "html", "--out", str(tmp_path), *args]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
    assert list(tmp_path.iterdir()) == []


def test_an_existing_file_is_kept_without_force(exported, capsys):
    before = exported.read_bytes()
    assert main(["export", "bsp-example-2", "--format", "html", "--out", str(exported.parent)]) == 1
    assert "already exists (use --force to overwrite)" in capsys.readouterr().err
    assert exported.read_bytes() == before
