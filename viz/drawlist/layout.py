"""Where things go in a frame: the same layout for PNG, SVG, PDF and the viewer."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from viz.drawlist import style
from viz.drawlist.items import DrawList


@dataclass(frozen=True)
class Layout:
    """Pixel rectangles of a ``width`` x ``height`` frame (origin top-left, y down)
    and the uniform world-to-pixel map of a 2D draw list's view."""

    width: int
    height: int
    draw: tuple[float, float, float, float]     # x0, y0, x1, y1 of the drawing area
    legend: tuple[float, float, float, float]
    title_at: tuple[float, float]               # top-left of the title text
    narration_at: tuple[float, float]           # top-left of the narration text
    caption_at: tuple[float, float]             # top-left of the caption text
    scale: float                                # pixels per world unit (2D)
    offset: tuple[float, float]                 # pixel position of world (0, 0) (2D)
    zoom: float = 1.0                           # labels and strokes this much larger (compact frames)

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


def layout(drawlist: DrawList, width: int, height: int) -> Layout:
    """The frame layout of ``drawlist`` at ``width`` x ``height`` pixels."""
    margin = 0.02 * width
    x0, y0 = margin, style.TOP_MARGIN * height
    x1, y1 = width * (1 - style.LEGEND_WIDTH) - margin, height * (1 - style.BOTTOM_MARGIN)
    if drawlist.compact:   # the drawing alone, edge to edge
        y0, x1, y1 = margin, width - margin, height - margin
    lo, hi = drawlist.view.lo[:2], drawlist.view.hi[:2]
    extent = np.maximum(hi - lo, 1e-12)
    scale = float(min((x1 - x0) / extent[0], (y1 - y0) / extent[1]))
    center_world = (lo + hi) / 2
    center_pixel = ((x0 + x1) / 2, (y0 + y1) / 2)
    offset = (center_pixel[0] - scale * center_world[0], center_pixel[1] + scale * center_world[1])
    return Layout(width, height, (x0, y0, x1, y1), (x1 + margin, y0, width - margin, y1),
                  (margin, 0.025 * height), (margin, y1 + 0.02 * height), (margin, y1 + 0.09 * height),
                  scale, offset, drawlist.zoom or (COMPACT_ZOOM if drawlist.compact else 1.0))


def legend_rows(dl: DrawList) -> list[tuple[str, object]]:
    """The legend's rows, the same in every output: ``(label, a State or the
    kind of swatch: "ray", "part", "hit", "plane" or "pending")``.

    On a 3D mesh, states painted alike share one row ("untested, skipped").
    """
    rows: list[tuple[str, object]] = [(label, state) for state, label in dl.legend]
    if dl.dim == 3:
        merged: dict[tuple, list] = {}
        for label, state in rows:
            merged.setdefault(style.mesh_color(state), [[], state])[0].append(label)  # type: ignore[arg-type]
        rows = [(", ".join(labels), state) for labels, state in merged.values()]
    if dl.ray is not None and not dl.ray.point_query:
        rows += [("ray", "ray"), ("part under test", "part")]
    if dl.ray is not None:
        rows.append(("query point" if dl.ray.point_query else "closest hit", "hit"))
    if dl.planes:
        rows.append(("split line", "plane"))
    if any(not v.leaf for v in dl.volumes):   # a tree: nodes wait on a stack (the same rows every step)
        rows.append(("pending (to visit)", "pending"))
    return rows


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
