"""all-structures as small multiples (viz.export.multiples): one pane per structure, each at the same
step of its own trace; after the move, the moved scene with every structure rebuilt and hitting D."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from lessons.loader import find_lesson
from lessons.runner import LessonRun, run_lesson
from viz.export.frames import export
from viz.export.multiples import MultiFrame, grid, multiples_frames, panel_glyphs

KINDS = ["bvh", "naive", "grid", "octree", "kdtree", "bsp"]


@lru_cache(maxsize=1)
def _run() -> LessonRun:
    return run_lesson(find_lesson("all-structures"))


@lru_cache(maxsize=1)
def _frames() -> tuple[MultiFrame, ...]:
    parts = multiples_frames(_run())
    assert [stem for stem, _ in parts] == ["all-structures"]
    return tuple(parts[0][1])


def _c_corner(frame: MultiFrame, pane: int = 0) -> np.ndarray:
    shape = next(s for s in frame.panes[pane].drawlist.shapes if s.label == "C")
    return np.array(shape.geometry["points"][0])


def test_every_frame_has_one_pane_per_structure_at_the_same_step() -> None:
    frames = _frames()
    before = [f for f in frames if not f.moved]
    after = [f for f in frames if f.moved]
    assert before and after and frames[: len(before)] == tuple(before)
    for part in (before, after):
        for k, frame in enumerate(part):   # frame 0: the setup frame, every pane before any test
            assert [p.kind for p in frame.panes] == KINDS
            assert frame.step == k and frame.steps == len(part) - 1
            for pane in frame.panes:
                assert pane.drawlist.compact and pane.drawlist.title == pane.kind
                assert pane.step == min(k, pane.steps)        # its own step k; its last once its trace has ended
                assert pane.done == (k >= pane.steps)
        assert part[0].counter.endswith("setup") and not any(p.done for p in part[0].panes)
        assert max(p.steps for p in part[0].panes) == len(part) - 1
        assert all(p.done for p in part[-1].panes)


def test_counters_are_each_structures_own_so_far() -> None:
    run = _run()
    last = [f for f in _frames() if not f.moved][-1]
    traces = {run.structure.kind: run.queries[0].trace, **{k: t[0] for k, t in run.comparisons.items()}}
    for pane in last.panes:
        assert pane.counters == traces[pane.kind].counters.to_dict()
    first = _frames()[0]
    assert all(sum(p.counters.values()) <= 1 for p in first.panes)


def test_the_moved_frames_show_the_moved_scene_and_every_structure_hits_d() -> None:
    frames = _frames()
    before = [f for f in frames if not f.moved]
    after = [f for f in frames if f.moved]
    for frame in before:
        for k in range(len(KINDS)):
            assert np.allclose(_c_corner(frame, k), [2.0, 0.5])
    for frame in after:
        for k in range(len(KINDS)):
            assert np.allclose(_c_corner(frame, k), [2.0, 3.5])     # C moved by (0, 3) in every pane
    for pane in after[-1].panes:
        assert pane.hit == "D", pane.kind
        d = next(s for s in pane.drawlist.shapes if s.label == "D")
        assert d.best
    for pane in before[-1].panes:
        assert pane.hit == "C", pane.kind


def test_captions_tell_nothing_before_its_time() -> None:
    """The side-by-side conclusion only once every pane is done; the move's caption only on the moved scene."""
    for frame in _frames():
        if "same first hit" in frame.caption:
            assert not frame.moved and all(p.done for p in frame.panes)
        if "moved" in frame.caption:
            assert frame.moved
        if frame.moved:
            assert "moved" in frame.caption
        assert "hits D" not in frame.caption or all(p.done for p in frame.panes)
    assert any("same first hit" in f.caption for f in _frames())


def test_panels_name_every_pane_and_its_counters() -> None:
    frame = _frames()[5]
    g = grid(frame, 1920, 1080)
    glyphs = panel_glyphs(frame, g)
    assert [gid for gid in glyphs.groups if gid.startswith("pane-")] == [f"pane-{k}" for k in KINDS]
    texts = [label.text for label in glyphs.labels()]
    assert frame.title in texts and frame.counter in texts
    for pane in frame.panes:
        assert pane.name in texts
        assert any(t.startswith("shape tests ") for t in texts)
    for label in glyphs.labels():
        assert label.size >= 24          # nothing under 24 px at 1080p
    for a in g.panes:                    # panes apart, inside the frame
        assert 0 <= a[0] < a[2] <= 1920 and 0 <= a[1] < a[3] <= 1080
        assert sum(1 for b in g.panes if a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]) == 1


def test_export_writes_the_multiples(tmp_path: Path) -> None:
    """rayviz export all-structures: one PNG per shared step, the side-by-side part then the moved one."""
    frames = _frames()
    last = len(frames) - 1   # numbered from 0, the setup frame
    moved = next(k for k, f in enumerate(frames) if f.moved)
    written = export(_run(), tmp_path, size=(960, 540), steps=f"0,{moved},{last}", progress=False)
    assert [p.name for p in written] == [f"all-structures-{k:03d}.png" for k in (0, moved, last)]
    for path in written:
        image = Image.open(path)
        assert image.size == (960, 540)
        pixels = np.asarray(image.convert("RGB"))
        assert (pixels < 200).any(axis=2).mean() > 0.01       # something drawn in the panes
    with pytest.raises(ValueError):
        export(_run(), tmp_path, steps=f"{last + 1}", progress=False)


def test_svg_frame_has_a_group_per_pane_and_unique_ids(tmp_path: Path) -> None:
    import re

    from viz.export.multiples_vector import render_svg

    frame = _frames()[-1]
    svg = render_svg(frame, tmp_path / "frame.svg").read_text(encoding="utf-8")
    for kind in KINDS:
        assert f'<g id="pane-{kind}" data-kind="{kind}" data-done="true"' in svg
        assert f'id="{kind}-shape-D"' in svg
    ids = re.findall(r' id="([^"]+)"', svg)
    assert len(ids) == len(set(ids))
    assert svg.count("done: hit D") == len(KINDS)


def test_all_steps_keep_the_captions_in_step() -> None:
    """--all-steps: every event of each pane's trace; the conclusion still waits for every pane to be done."""
    parts = multiples_frames(_run(), all_steps=True)
    frames = parts[0][1]
    assert len(frames) >= len(_frames())
    for frame in frames:
        if "same first hit" in frame.caption:
            assert all(p.done for p in frame.panes)
