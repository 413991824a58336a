"""Label placement (viz.drawlist.labels): on every step of every 2D lesson no two labels overlap,
none covers the closest hit or the query point, and a leader line ends on its element."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

from lessons.loader import builtin_lessons, find_lesson
from lessons.runner import LessonRun, run_lesson
from viz.drawlist import style
from viz.drawlist.glyphs import overlaps
from viz.drawlist.items import DrawList, draw_list
from viz.drawlist.labels import PlacedLabel, place_labels
from viz.drawlist.layout import Layout, layout

SIZE = (1920, 1080)


@lru_cache(maxsize=None)
def _run(lesson_id: str) -> LessonRun:
    return run_lesson(find_lesson(lesson_id))


def _lessons_2d() -> list[str]:
    return [lesson.id for lesson in builtin_lessons() if _run(lesson.id).scene.dim == 2]


def _frames(lesson_id: str) -> list[tuple[str, DrawList]]:
    run = _run(lesson_id)
    frames = []
    for query in run.queries:
        for k in range(len(query.trace.events)):
            frames.append((f"{lesson_id} q{query.number} event {k}", draw_list(run.scene, query.structure_of(run), query.trace, k)))
    return frames


def _near_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    d = b - a
    t = float(np.clip(np.dot(p - a, d) / max(float(np.dot(d, d)), 1e-12), 0.0, 1.0))
    return float(np.hypot(*(p - (a + t * d))))


def _on_element(label: PlacedLabel, dl: DrawList, lay: Layout) -> float:
    """How far (pixels) the label's target is from the element it names."""
    p = np.array(label.target)
    px = lay.to_pixels
    if label.kind == "shape":
        shape = next(s for s in dl.shapes if s.label == label.text)
        g = shape.geometry
        if g["kind"] == "segment":
            a, b = px(np.array([g["a"][:2], g["b"][:2]]))
            return _near_segment(p, a, b)
        if g["kind"] == "circle":
            c = px(np.array(g["center"][:2]))[0]
            return max(0.0, float(np.hypot(*(p - c))) - float(g["radius"]) * lay.scale)
        ring = px(np.array(g["points"]))
        inside = ring.min(axis=0) - 1 <= p
        return 0.0 if inside.all() and (p <= ring.max(axis=0) + 1).all() else \
            min(_near_segment(p, a, b) for a, b in zip(ring, np.roll(ring, -1, axis=0)))
    if label.kind == "plane":
        plane = next(q for q in dl.planes if q.name == label.text)
        a, b = px(np.array([plane.a[:2], plane.b[:2]]))
        return _near_segment(p, a, b)
    volume = next(v for v in dl.volumes if v.name == label.text)
    (ax, ay), (bx, by) = px(np.array([volume.lo[:2], volume.hi[:2]]))
    grow = (max(v.depth for v in dl.volumes) - volume.depth) * style.NEST_GAP * lay.unit + 1
    return 0.0 if min(ax, bx) - grow <= p[0] <= max(ax, bx) + grow and min(ay, by) - grow <= p[1] <= \
        max(ay, by) + grow else 99.0


@pytest.mark.parametrize("lesson_id", _lessons_2d())
def test_no_two_labels_overlap_on_any_step(lesson_id: str) -> None:
    for where, dl in _frames(lesson_id):
        lay = layout(dl, *SIZE)
        labels = place_labels(dl, lay)
        shapes = {s.label for s in dl.shapes if s.label}
        assert shapes <= {lab.text for lab in labels if lab.kind == "shape"}, f"{where}: a shape lost its letter"
        for i, a in enumerate(labels):
            for b in labels[i + 1:]:
                assert not overlaps(a.box, b.box), f"{where}: {a.text!r} overlaps {b.text!r}"
            x0, y0, x1, y1 = lay.draw
            assert x0 <= a.box[0] and a.box[2] <= x1 and y0 <= a.box[1] and a.box[3] <= y1, f"{where}: {a.text}"
            if a.leader is not None:
                assert a.leader[1] == a.target, f"{where}: {a.text!r}'s leader does not end at its element"
                start = np.array(a.leader[0])
                assert a.box[0] - 0.5 <= start[0] <= a.box[2] + 0.5 and a.box[1] - 0.5 <= start[1] <= a.box[3] + 0.5
            assert _on_element(a, dl, lay) <= 1.5, f"{where}: {a.text!r} names a point off its element"


@pytest.mark.parametrize("lesson_id", _lessons_2d())
def test_labels_keep_clear_of_the_closest_hit_and_the_query_point(lesson_id: str) -> None:
    for where, dl in _frames(lesson_id):
        if dl.ray is None or (dl.ray.hit is None and not dl.ray.point_query):
            continue
        lay = layout(dl, *SIZE)
        x, y = lay.to_pixels(np.array((dl.ray.hit or dl.ray.origin)[:2]))[0]
        r = style.HIT_RADIUS * lay.unit
        for label in place_labels(dl, lay):
            assert not overlaps(label.box, (x - r, y - r, x + r, y + r)), f"{where}: {label.text!r} covers the marker"


def test_label_sizes() -> None:
    """Shape letters and split-line numbers at the style's label size; box and cell names at least 28 px at 1080p."""
    for lesson_id in ("all-structures", "uniform-grid", "kd-tree"):
        for _, dl in _frames(lesson_id)[:3]:
            for label in place_labels(dl, layout(dl, *SIZE)):
                want = style.NODE_LABEL_SIZE if label.kind == "volume" else style.LABEL_SIZE
                assert label.size == pytest.approx(want)
    assert style.NODE_LABEL_SIZE >= 28


def test_the_known_collisions_are_gone() -> None:
    """The corner "1 2 5 10" of all-structures, k-d "3/5", the grid's "(3, 0)" over C, bvh-singular-box's 3 and 5."""
    cases = [("all-structures", {"1", "2", "5", "10"}), ("kd-tree", {"3", "5"}), ("bvh-singular-box", {"3", "5"})]
    for lesson_id, names in cases:
        for where, dl in _frames(lesson_id):
            labels = [lab for lab in place_labels(dl, layout(dl, *SIZE)) if lab.text in names]
            for i, a in enumerate(labels):
                assert not any(overlaps(a.box, b.box) for b in labels[i + 1:]), where
    run = _run("uniform-grid")
    for where, dl in _frames("uniform-grid"):
        lay = layout(dl, *SIZE)
        c = next(s for s in dl.shapes if s.label == "C")
        ring = lay.to_pixels(np.array(c.geometry["points"]))
        box = (*ring.min(axis=0), *ring.max(axis=0))
        for label in place_labels(dl, lay):
            if label.kind == "volume":
                assert not overlaps(label.box, box), f"{where}: cell {label.text} over C"
    assert run.structure.kind == "grid"


def test_both_painters_draw_the_placed_labels(tmp_path) -> None:
    """The PNG painter's texts and the SVG's label groups are the placed labels, where they were placed."""
    from viz.gl.flat import paint_scene
    from viz.gl.tessellate import Batch
    from viz.vector import render_svg

    run = _run("all-structures")
    query = run.queries[0]
    dl = draw_list(run.scene, query.structure_of(run), query.trace, len(query.trace.events) // 2)
    lay = layout(dl, *SIZE)
    placed = place_labels(dl, lay)
    texts: list = []
    paint_scene(dl, lay, Batch(), texts)
    drawn = {(t.text, round(t.xy[0], 3), round(t.xy[1], 3)) for t in texts}
    assert {(p.text, round(p.x, 3), round(p.y, 3)) for p in placed} <= drawn
    svg = render_svg(dl, tmp_path / "frame.svg", size=SIZE).read_text(encoding="utf-8")
    for p in placed:
        kind = {"shape": "shape-label", "plane": "plane-name", "volume": "volume-name"}[p.kind]
        assert f'id="{kind}-{p.text}' in svg


def test_labels_at_points_move_apart_and_keep_off_what_they_avoid() -> None:
    """3D views place their projected labels the same way: ten names at one point end up apart."""
    from viz.drawlist.labels import place_at_points

    marker = (490.0, 290.0, 510.0, 310.0)
    requests = [(f"volume-{k}", str(k), 28.0, (500.0, 300.0)) for k in range(10)]
    placed = place_at_points(requests, (0.0, 0.0, 1000.0, 600.0), avoid=[marker])
    assert [p.text for p in placed] == [str(k) for k in range(10)]
    for i, a in enumerate(placed):
        assert not overlaps(a.box, marker)
        assert not any(overlaps(a.box, b.box) for b in placed[i + 1:])
        assert a.target == (500.0, 300.0)
        assert a.leader is None or a.leader[1] == a.target
