"""A 3D frame's box names: nested boxes share the corner their names sit at, and the names must
still read apart ("1" beside "3" would read "13")."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from viz.drawlist.items import State
from viz.drawlist.label_spots import relative_box
from viz.gl.lines3d import NAME_GAP, box_names


class Flat:
    """A projection that drops z: every point is in front."""

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return 100.0 * points[:, :2] + 400.0, np.ones(len(points), dtype=bool)


def volume(name: str, lo: tuple, hi: tuple) -> SimpleNamespace:
    return SimpleNamespace(name=name, lo=lo, hi=hi, state=State.PATH, pending=False)


def rooms(texts: list) -> list[tuple[float, float, float, float]]:
    out = []
    for t in texts:
        x0, y0, x1, y1 = relative_box(t.text, t.size, False)
        out.append((t.xy[0], t.xy[1] + y0, t.xy[0] + x1 - x0, t.xy[1] + y1))
    return out


def test_names_at_a_shared_corner_keep_apart() -> None:
    boxes = [volume("1", (0, 0, 0), (2, 2, 2)), volume("3", (0, 1, 0), (2, 2, 2)),
             volume("7", (0.001, 1, 1), (1, 2, 2)), volume("2", (1.5, -1, 0), (2, 0, 2))]
    texts: list = []
    box_names(SimpleNamespace(volumes=boxes), Flat(), SimpleNamespace(unit=1.0), texts)
    assert [t.text for t in texts] == ["1", "3", "7", "2"]           # every name found room
    placed = rooms(texts)
    for i, a in enumerate(placed):
        for b in placed[:i]:
            gap = NAME_GAP * texts[i].size
            apart = a[0] >= b[2] + gap or b[0] >= a[2] + gap or a[1] >= b[3] or b[1] >= a[3]
            assert apart, (a, b)
    assert texts[3].xy == (texts[3].xy[0], 400.0 - 0.6 * texts[3].size)  # a name with room stays at its corner
