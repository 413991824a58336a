"""`rayviz export`: every lesson in every format it supports, and safe file handling."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from PIL import Image

from lessons.loader import builtin_lessons, find_lesson
from lessons.runner import run_lesson
from viz.cli import main
from viz.export.frames import export, lesson_frames
from viz.export.multiples import export_frames

SMALL = (320, 180)
LESSONS = [lesson.id for lesson in builtin_lessons()]


@pytest.fixture(scope="module")
def runs() -> dict:
    return {lesson_id: run_lesson(find_lesson(lesson_id)) for lesson_id in LESSONS}


def _formats(run) -> list[str]:  # type: ignore[no-untyped-def]
    return ["png", "gif", "mp4"] + (["svg", "pdf"] if run.scene.dim == 2 else [])


@pytest.mark.parametrize("lesson_id", LESSONS)
def test_every_lesson_exports_in_every_format(lesson_id: str, runs: dict, tmp_path: Path) -> None:
    run = runs[lesson_id]
    # A lesson comparing structures exports small multiples (tests/test_multiples.py): one frame per shared step
    # (its first three here: six panes a frame, in five formats, take long).
    steps = "1-3" if run.comparisons else None
    frames = [stem for stem, _, _ in export_frames(run, steps)] if run.comparisons else \
        [f.stem for f in lesson_frames(run)]
    per_stem: dict[str, int] = {}
    for stem in frames:
        per_stem[stem] = per_stem.get(stem, 0) + 1
    for fmt in _formats(run):
        out = tmp_path / fmt
        written = export(run, out, fmt=fmt, size=SMALL, progress=False, steps=steps)
        assert written and all(p.exists() for p in written)
        assert not list(out.glob(".rayviz-export-*")), "staging folder left behind"
        if fmt == "png":
            assert len(written) == len(frames)
            image = Image.open(written[0])
            assert image.size == SMALL
        elif fmt == "svg":
            assert len(written) == len(frames)
            root = ET.parse(written[-1]).getroot()
            texts = " ".join(t for t in root.itertext())
            for shape in run.scene.primitives[:26] if run.scene.dim == 2 else []:
                assert shape.label in texts
        elif fmt == "pdf":
            assert [p.name for p in written] == [f"{stem}.pdf" for stem in per_stem]
            data = written[0].read_bytes()
            assert data.startswith(b"%PDF")
            pages = len(re.findall(rb"/Type\s*/Page[^s]", data))
            assert pages == per_stem[written[0].stem]
        else:
            assert [p.name for p in written] == [f"{stem}.{fmt}" for stem in per_stem]
            decoded = iio.imread(written[0], index=None)
            assert decoded.shape[0] == per_stem[written[0].stem]


def test_transparent_png_has_alpha(runs: dict, tmp_path: Path) -> None:
    written = export(runs["bsp-example-2"], tmp_path, fmt="png", size=SMALL, transparent=True,
                     steps="1", progress=False)
    image = np.asarray(Image.open(written[0]))
    assert image.shape[2] == 4 and image[0, 0, 3] == 0 and image[..., 3].max() == 255


def test_steps_select_frames(runs: dict, tmp_path: Path) -> None:
    written = export(runs["bsp-example-3"], tmp_path, fmt="png", size=SMALL, steps="3-5", progress=False)
    assert [p.name for p in written] == ["bsp-example-3-003.png", "bsp-example-3-004.png", "bsp-example-3-005.png"]


def test_no_overwrite_without_force(runs: dict, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    args = ["export", "bsp-example-2", "--out", str(tmp_path), "--size", "320x180", "--steps", "1"]
    assert main(args) == 0
    target = tmp_path / "bsp-example-2-001.png"
    before = target.read_bytes()
    target.write_bytes(b"mine")
    capsys.readouterr()
    assert main(args) == 1
    err = capsys.readouterr().err
    assert "already exists" in err and "--force" in err and len(err.strip().splitlines()) == 1
    assert target.read_bytes() == b"mine"
    assert main(args + ["--force"]) == 0
    assert target.read_bytes()[:8] == before[:8]


@pytest.mark.parametrize("bad", ["file", "under-file"])
def test_invalid_out_is_one_line(bad: str, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    blocker = tmp_path / "a-file"
    blocker.write_text("x")
    out = blocker if bad == "file" else blocker / "sub"
    assert main(["export", "bsp-example-2", "--out", str(out), "--size", "320x180"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("rayviz: --out:") and len(err.strip().splitlines()) == 1
    assert blocker.read_text() == "x"


@pytest.mark.parametrize("args,message", [
    (["--format", "tiff"], "--format: unknown format"),
    (["--size", "99999x10"], "--size:"),
    (["--size", "big"], "--size:"),
    (["--steps", "0-400"], "--steps:"),
    (["--format", "svg", "--transparent", "--steps", "x"], "--steps:"),
])
def test_bad_options_are_one_line(args: list, message: str, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["export", "bsp-example-2", "--out", str(tmp_path / "o")] + args) == 1
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_vector_formats_refuse_3d(runs: dict, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["export", "ray-triangle", "--out", str(tmp_path), "--format", "svg"]) == 1
    assert "3D" in capsys.readouterr().err
