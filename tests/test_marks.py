"""The picture's marks say what the formula says, at the step that computes it, with readable labels apart."""

from __future__ import annotations

import numpy as np
import pytest

from lessons.loader import find_lesson
from lessons.runner import run_lesson
from raycaster import Ray, Scene, Segment, build
from raycaster.events import EventKind
from raycaster.primitives import Triangle
from viz.drawlist.glyphs import Label, label_box, overlaps
from viz.drawlist.items import draw_list
from viz.drawlist.labels import shape_label_at
from viz.drawlist.layout import layout
from viz.gl.camera import camera_3d
from viz.drawlist.marks import AreaMark, BandMark, TickMark, mark_glyphs, marks_for
from viz.drawlist.marks.build import bv_t, line_plane
from viz.drawlist import style

SIZE = (1920, 1080)


def glyphs_of(dl, lay):
    """The marks' glyphs as the PNG renderer makes them (3D: through the frame's own projection)."""
    project = (lambda points: camera_3d(dl, lay).project(points)[0]) if dl.dim == 3 else None
    return mark_glyphs(dl, lay, project)
ANNOTATED = ["ray-plane", "ray-triangle", "bvh-ordering", "bvh-singular-box"]


def frames(lesson_id: str):
    """``(query number, step, draw list)`` of every step of every query of a lesson."""
    run = run_lesson(find_lesson(lesson_id))
    for query in run.queries:
        for step in range(len(query.trace.events)):
            yield query, step, draw_list(run.scene, query.structure_of(run), query.trace, step)


def labels_by_mark(lesson_id: str, query: int, step: int) -> dict[str, str]:
    run = run_lesson(find_lesson(lesson_id))
    trace = run.queries[query - 1].trace
    return {m.name: m.label for m in marks_for(run.scene, run.structure, trace, step)}


def test_ray_plane_marks_at_their_steps() -> None:
    run = run_lesson(find_lesson("ray-plane"))
    trace = run.queries[0].trace
    tested = next(k for k, e in enumerate(trace.events) if e.kind is EventKind.PRIM_TEST)
    given = {"p0": "p0", "v": "v", "n-P": "n", "d-P": "d = 4"}
    for step in range(len(trace.events)):
        labels = {m.name: m.label for m in marks_for(run.scene, run.structure, trace, step)}
        assert given.items() <= labels.items(), step
        if step < tested:   # t is not shown before the step that computes it
            assert "t-P" not in labels, step
        else:
            assert labels["t-P"] == "t = 2" and labels["p-P"] == "p(t) = p0 + t v", step
    hit = next(m for m in marks_for(run.scene, run.structure, trace, tested) if m.name == "t-P")
    assert isinstance(hit, TickMark) and np.allclose(hit.at, trace.ray.at(2.0))


def test_ray_plane_normal_and_offset_are_the_narrations() -> None:
    segment = Segment([4.0, -2.0], [4.0, 4.5], "P")
    n, d = line_plane(segment)
    assert np.allclose(n, [1.0, 0.0]) and d == 4.0
    run = run_lesson(find_lesson("ray-plane"))
    marks = {m.name: m for m in marks_for(run.scene, run.structure, run.queries[0].trace, 0)}
    start, end = np.array(marks["n-P"].start), np.array(marks["n-P"].end)
    assert np.dot(start, n) == pytest.approx(d)                     # n stands on the plane...
    assert np.allclose((end - start) / np.linalg.norm(end - start), n)   # ...and points along n
    assert np.allclose(marks["d-P"].b, d * n)


def first_test_step(lesson_id: str, query: int) -> int:
    """The step of the query's first primitive test (after the setup frame, once there is one)."""
    trace = run_lesson(find_lesson(lesson_id)).queries[query - 1].trace
    return next(k for k, e in enumerate(trace.events) if e.kind is EventKind.PRIM_TEST)


def test_ray_plane_parallel_case_says_v_n_is_zero() -> None:
    tested = first_test_step("ray-plane", 2)
    for step in range(tested):
        assert labels_by_mark("ray-plane", 2, step).get("parallel-P") is None
    labels = labels_by_mark("ray-plane", 2, tested)
    assert labels["parallel-P"] == "<v, n> = 0" and "t-P" not in labels
    run = run_lesson(find_lesson("ray-plane"))
    marks = {m.name: m for m in marks_for(run.scene, run.structure, run.queries[1].trace, tested)}
    v = np.subtract(marks["v"].end, marks["v"].start)
    n = np.subtract(marks["n-at-p0-P"].end, marks["n-at-p0-P"].start)
    assert np.dot(v, n) == 0.0   # drawn perpendicular


def test_ray_triangle_corners_and_sub_triangles() -> None:
    run = run_lesson(find_lesson("ray-triangle"))
    for query in run.queries:
        trace = query.trace
        setup = {m.name: m.label for m in marks_for(run.scene, run.structure, trace, 0)}
        assert {"T-v1": "v1", "T-v2": "v2", "T-v3": "v3", "label-T": "T"}.items() <= setup.items()
    triangle: Triangle = run.scene[0]
    for number in (1, 2):
        trace = run.queries[number - 1].trace
        tested = next(k for k, e in enumerate(trace.events) if e.kind is EventKind.PRIM_TEST)
        areas = [m for m in marks_for(run.scene, run.structure, trace, tested) if isinstance(m, AreaMark)]
        assert sorted(m.role for m in areas) == ["alpha", "beta", "gamma"]
        t = -(np.dot(trace.ray.origin, triangle.normal) - triangle.d) / np.dot(trace.ray.direction, triangle.normal)
        weights = dict(zip(("alpha", "beta", "gamma"), triangle.barycentric(trace.ray.at(t))))
        whole = np.dot(np.cross(triangle.vertices[1] - triangle.vertices[0],
                                triangle.vertices[2] - triangle.vertices[0]), triangle.normal)
        for m in areas:   # each shaded area, signed, over the whole is the weight the primitive computes
            a, b, c = (np.array(p) for p in m.corners)
            assert np.dot(np.cross(b - a, c - a), triangle.normal) / whole == pytest.approx(weights[m.role])
            assert m.negative == (weights[m.role] < 0)
            assert m.label.split(" = ")[0] == {"alpha": "α", "beta": "β", "gamma": "γ"}[m.role]
    parallel = labels_by_mark("ray-triangle", 3, first_test_step("ray-triangle", 3))
    assert parallel["parallel-T"] == "<v, n> = 0" and not any(k.endswith("alpha") for k in parallel)


def test_bv_t_from_box_tests_or_the_sort_step() -> None:
    run = run_lesson(find_lesson("bvh-ordering"))
    trace = run.queries[0].trace
    last = len(trace.events) - 1
    ticks = {m.name: m.label for m in marks_for(run.scene, run.structure, trace, last) if isinstance(m, TickMark)}
    assert ticks == {"bv_t-2": "1st: bv_t[2] = 2", "bv_t-3": "2nd: bv_t[3] = 4.5", "min_t": "min_t = 2"}
    sort = next(e for e in trace.events if e.kind is EventKind.SORT)
    before = {m.name: m.label for m in marks_for(run.scene, run.structure, trace, sort.step - 1)}
    assert before["bv_t-2"] == "bv_t[2] = 2"   # numbered in processing order only once sorted
    first = {m.name for m in marks_for(run.scene, run.structure, trace, 0)}
    assert not any(name.startswith(("bv_t", "min_t")) for name in first)   # nothing before its box test
    prune = next(e for e in trace.events if e.kind is EventKind.PRUNE)
    marks = {m.name: m.label for m in marks_for(run.scene, run.structure, trace, prune.step)}
    assert "min_t" in marks and "bv_t-3" in marks   # the prune's two numbers are on the ray
    sorted_event = type(prune)(EventKind.NODE_ENTER, 0, "sort", data={"bv_t": [[2, 4.25]]})
    assert bv_t([sorted_event]) == {2: 4.25}   # the sort step's values when it carries them


def test_flat_boxes_are_drawn_thick_and_labelled() -> None:
    """Thickened (query 2), the flat boxes are drawn exaggerated with their ε; not thickened (query 1),
    the label says the box is flat."""
    run = run_lesson(find_lesson("bvh-singular-box"))
    for query, thickened in ((run.queries[1], True), (run.queries[0], False)):
        structure, trace = query.structure_of(run), query.trace
        bands = [m for m in marks_for(run.scene, structure, trace, 0) if isinstance(m, BandMark)]
        assert len(bands) >= 1 and sum(b.labelled for b in bands) == 1
        dl = draw_list(run.scene, structure, trace, 0)
        glyphs = glyphs_of(dl, layout(dl, *SIZE))
        texts = [g.text for g in glyphs.labels() if g.group and g.group.startswith("mark-flat")]
        assert len(texts) == 1
        if thickened:
            assert "thickened by ε" in texts[0] and "drawn ×10" in texts[0]
            assert all(0 < band.thickness < 1e-6 for band in bands)
        else:
            assert "is flat: width 0" in texts[0] and all(band.thickness == 0 for band in bands)


def test_no_marks_without_an_annotated_lesson() -> None:
    scene = Scene([Segment([1.0, -1.0], [1.0, 1.0], "A")])
    structure = build("naive", scene)
    trace = structure.trace(Ray([0.0, 0.0], [1.0, 0.0]))
    assert marks_for(scene, structure, trace, 0) == []


def _shape_label_boxes(dl, lay):
    size = style.LABEL_SIZE * lay.unit
    if dl.dim != 2:
        return []
    return [label_box(Label(s.label, *shape_label_at(s, lay, size), size, anchor="mm", bold=True))
            for s in dl.shapes if s.label]


@pytest.mark.parametrize("lesson_id", ANNOTATED)
def test_mark_labels_are_big_and_apart(lesson_id: str) -> None:
    """Every mark label is at least 28 px at 1080p, inside the picture, and overlaps no other mark label
    nor a shape's label."""
    for query, step, dl in frames(lesson_id):
        lay = layout(dl, *SIZE)
        labels = [g for g in glyphs_of(dl, lay).labels() if g.group and not g.group.startswith("mark-image")]
        boxes = [label_box(g) for g in labels]
        where = f"{lesson_id} query {query.number} step {step}"
        assert all(g.size >= 28 for g in labels), where
        for k, box in enumerate(boxes):
            x0, y0, x1, y1 = lay.draw
            assert x0 <= box[0] and box[2] <= x1 and y0 <= box[1] and box[3] <= y1, (where, labels[k].text)
            for j in range(k):
                assert not overlaps(box, boxes[j]), (where, labels[k].text, labels[j].text)
            for other in _shape_label_boxes(dl, lay):
                assert not overlaps(box, other), (where, labels[k].text)
            if dl.ray is not None and dl.ray.hit is not None:   # T's label (and every other) clear of the marker
                project = (lambda p: camera_3d(dl, lay).project(p)[0]) if dl.dim == 3 else lay.to_pixels
                (x, y), r = project(np.array([dl.ray.hit]))[0], (style.HIT_RADIUS + style.MARKER_EDGE) * lay.unit
                assert not overlaps(box, (x - r, y - r, x + r, y + r)), (where, labels[k].text)


def test_mark_groups_in_svg(tmp_path) -> None:
    from viz.vector import render_svg

    run = run_lesson(find_lesson("ray-plane"))
    trace = run.queries[0].trace
    svg = render_svg(draw_list(run.scene, run.structure, trace, 1), tmp_path / "f.svg").read_text()
    for gid in ("mark-p0", "mark-v", "mark-n-P", "mark-d-P", "mark-t-P"):
        assert f'<g id="{gid}"' in svg, gid
    assert "t = 2" in svg and "d = 4" in svg


def test_a_moved_ray_marks_the_origin_d_is_measured_from() -> None:
    """A student who moves the ray still sees where d starts (the origin) and where t lands."""
    scene = Scene([Segment([4.0, -2.0], [4.0, 4.5], "P")])
    structure = build("naive", scene, explain=True)
    trace = structure.trace(Ray([1.0, 1.0], [1.0, 0.5]))
    last = len(trace.events) - 1
    marks = {m.name: m for m in marks_for(scene, structure, trace, last)}
    assert marks["origin"].at == (0.0, 0.0) and marks["p0"].at == (1.0, 1.0)
    assert marks["t-P"].label == "t = 3" and np.allclose(marks["t-P"].at, [4.0, 2.5])
    dl = draw_list(scene, structure, trace, last)
    labels = glyphs_of(dl, layout(dl, *SIZE)).labels()
    boxes = [label_box(g) for g in labels]
    assert not any(overlaps(a, b) for k, a in enumerate(boxes) for b in boxes[:k])
