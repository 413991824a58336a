"""Exporting from the viewer goes through the same exporter as `rayviz export`."""

from pathlib import Path

import numpy as np
from PIL import Image

from lessons.loader import find_lesson
from viz.viewer.app_export import export_frame, export_lesson
from viz.viewer.actions.query import from_lesson


def test_export_current_frame_and_never_overwrite(tmp_path: Path) -> None:
    state = from_lesson(find_lesson("bsp-example-3"))
    for _ in range(3):
        state.query.player.next()
    first = export_frame(state, tmp_path, size=(480, 270))
    second = export_frame(state, tmp_path, size=(480, 270))
    assert first.name == "bsp-example-3-q1-003.png" and second.name == "bsp-example-3-q1-003-2.png"   # step 3
    image = np.asarray(Image.open(first))
    assert image.shape == (270, 480, 4) and image[..., :3].min() < 128   # something is drawn


def test_export_whole_lesson(tmp_path: Path) -> None:
    state = from_lesson(find_lesson("bsp-example-2"))
    written = export_lesson(state, tmp_path)
    assert [p.name for p in written] == ["bsp-example-2-000.png", "bsp-example-2-001.png", "bsp-example-2-002.png",
                                         "bsp-example-2-003.png"]   # 000: the setup frame
    assert all(p.parent == tmp_path / "bsp-example-2" for p in written)


def test_depth_filter_applies_to_the_canvas() -> None:
    state = from_lesson(find_lesson("bsp-example-3"))
    every = state.drawlist()
    state.view.max_depth = 0
    shallow = state.drawlist()
    assert len(shallow.planes) == 1 and len(every.planes) == 4
    assert all(v.depth == 0 for v in shallow.volumes) and len(shallow.volumes) < len(every.volumes)
