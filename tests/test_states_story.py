"""Every step's picture tells the trace's story: states that match it, trails kept, nothing early,
each key step a new picture, and at most one translucent fill over any point.

Every lesson, every query, every step (issue 14): no *hit* on anything that is
not a shape the trace hit so far; *closest* only on ``event.best``'s shape;
no *pending* at or after DONE; a node walked at step k is never *untested*
later; no closest-hit marker before the hit is found; each key step's draw
list differs from the previous key step's; filled volumes never overlap;
and rendered frames hold no area of a colour outside the legend.
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache

import numpy as np
import pytest

from lessons.loader import builtin_lessons, find_lesson
from lessons.runner import run_lesson
from raycaster.events import EventKind
from viz.drawlist import style
from viz.drawlist.fills import corners, overlap
from viz.drawlist.items import DrawList, draw_list
from viz.drawlist.states import State, states_used

LESSONS = builtin_lessons()
WALKED = (State.VISITED, State.CURRENT, State.PATH)
NEVER_ON_NODES = (State.HIT, State.CLOSEST)


@lru_cache(maxsize=None)
def _run(lesson_id: str):  # type: ignore[no-untyped-def]
    return run_lesson(find_lesson(lesson_id))


def _ray_queries(run):  # type: ignore[no-untyped-def]
    """The queries of a lesson that trace a ray or a point (not a build)."""
    return [q for q in run.queries if q.trace.ray is not None or q.trace.point is not None]


def _structure(run, trace):  # type: ignore[no-untyped-def]
    """The structure ``trace`` was traced in (a query may build its own)."""
    return next((q.structure_of(run) for q in run.queries if q.trace is trace), run.structure)


def _frames(run, trace) -> list[DrawList]:  # type: ignore[no-untyped-def]
    return [draw_list(run.scene, _structure(run, trace), trace, k) for k in range(len(trace.events))]


def signature(dl: DrawList) -> tuple:
    """What a picture shows, as data: the states of shapes, volumes (and pending marks), planes,
    3D triangles, and the ray: its part under test, hit marker and end."""
    ray = (dl.ray.part, dl.ray.hit, dl.ray.end) if dl.ray is not None else None
    triangles = tuple(dl.triangle_states.tolist()) if dl.triangle_states is not None else ()
    return (tuple(s.state for s in dl.shapes), tuple((v.node, v.state, v.pending) for v in dl.volumes),
            tuple(p.state for p in dl.planes), triangles, ray, tuple(repr(m) for m in dl.marks))


@pytest.mark.parametrize("lesson", LESSONS, ids=[lesson.id for lesson in LESSONS])
def test_the_states_match_the_trace(lesson) -> None:  # type: ignore[no-untyped-def]
    run = _run(lesson.id)
    for query in _ray_queries(run):
        trace = query.trace
        walked: set[int] = set()
        found = False
        for k, (event, dl) in enumerate(zip(trace.events, _frames(run, trace))):
            where = f"{lesson.id} query {query.number} step {k}"
            volumes = {v.node: v for v in dl.volumes}
            assert not [v for v in dl.volumes if v.state in NEVER_ON_NODES], where
            assert not [p for p in dl.planes if p.state in NEVER_ON_NODES], where
            for s in dl.shapes:
                if s.state is State.HIT:
                    assert s.index in event.hit_primitives, where
                if s.state is State.CLOSEST:
                    assert event.best is not None and event.best[1] == s.index, where
            if event.best is not None and event.kind is not EventKind.PRIM_TEST:
                best = [s for s in dl.shapes if s.index == event.best[1]]
                assert all(s.state is State.CLOSEST for s in best), where
            if event.kind is EventKind.DONE:
                assert not [v for v in dl.volumes if v.state is State.PENDING or v.pending], where
            # trails: what was walked stays marked
            assert not [n for n in walked if n in volumes and volumes[n].state is State.UNTESTED], where
            walked |= {v.node for v in dl.volumes if v.state in WALKED}
            # no spoilers: the closest hit appears with the step that finds it
            found = found or event.kind is EventKind.HIT
            if "ray" in event.data:   # an image query (ray-cast): each pixel's ray has its own hit
                found = event.best is not None
            if not found:
                assert dl.ray is None or dl.ray.hit is None, where
                assert not [s for s in dl.shapes if s.state is State.CLOSEST or s.best], where


@pytest.mark.parametrize("lesson", LESSONS, ids=[lesson.id for lesson in LESSONS])
def test_each_key_step_changes_the_picture(lesson) -> None:  # type: ignore[no-untyped-def]
    run = _run(lesson.id)
    for query in _ray_queries(run):
        trace = query.trace
        keys = [k for k, e in enumerate(trace.events) if e.key]
        pictures = [signature(draw_list(run.scene, _structure(run, trace), trace, k)) for k in keys]
        same = [(a + 1, b + 1) for (a, pa), (b, pb) in zip(zip(keys, pictures), zip(keys[1:], pictures[1:]))
                if pa == pb]
        assert not same, f"{lesson.id} query {query.number}: steps {same} show the same picture"


@pytest.mark.parametrize("lesson", LESSONS, ids=[lesson.id for lesson in LESSONS])
def test_filled_volumes_never_overlap(lesson) -> None:  # type: ignore[no-untyped-def]
    run = _run(lesson.id)
    if run.scene.dim != 2:
        return
    for query in run.queries:
        for k, dl in enumerate(_frames(run, query.trace)):
            fills = dl.fills
            filled = [v for v in dl.volumes if v.node in fills]
            assert all(style.look(v.state).fill_alpha > 0 for v in filled)
            for i, a in enumerate(filled):
                for b in filled[i + 1:]:
                    assert not overlap(corners(a), corners(b)), f"{lesson.id} step {k}: {a.name} and {b.name}"


@pytest.mark.parametrize("lesson", [l for l in LESSONS if any(q.spec.build for q in _run(l.id).queries)],
                         ids=lambda lesson: lesson.id)
def test_a_build_tests_nothing(lesson) -> None:  # type: ignore[no-untyped-def]
    """A build shows the node being made (and its shapes) as testing; nothing hit, skipped or walked."""
    run = _run(lesson.id)
    for query in run.queries:
        if query.spec.build:
            assert set(states_used(_frames(run, query.trace))) <= {State.UNTESTED, State.TESTING}, lesson.id


def test_the_setup_step_shows_everything_untested() -> None:
    run = _run("bsp-example-3")
    trace = run.queries[0].trace
    setup = dataclasses.replace(trace.events[0], kind=getattr(EventKind, "SETUP", "setup"), step=0,
                                narration="The scene and its BSP tree, before any test", node=None,
                                t_range=None, visited=(), pending=(), tested=(), best=None, key=True, data={})
    with_setup = dataclasses.replace(trace, events=[setup, *trace.events])
    dl = draw_list(run.scene, run.structure, with_setup, 0)
    assert states_used([dl]) == [State.UNTESTED]
    assert dl.ray is not None and dl.ray.part is None and dl.ray.hit is None
    assert not [v for v in dl.volumes if v.pending]


def test_states_used_lists_the_states_in_order() -> None:
    run = _run("bvh-ordering")
    trace = run.queries[0].trace
    used = states_used(_frames(run, trace))
    assert used == [s for s in State if s in used]
    assert {State.UNTESTED, State.TESTING, State.CURRENT, State.PENDING, State.PRUNED, State.MISSED,
            State.CLOSEST} <= set(used)
    assert State.HIT not in used     # C is the only hit, and it is the closest


@pytest.mark.parametrize("lesson_id", ["bsp-example-3", "bvh-ordering", "uniform-grid"])
def test_the_svg_says_the_draw_lists_states(lesson_id: str, tmp_path) -> None:  # type: ignore[no-untyped-def]
    import re

    from viz import vector
    from viz.vector.canvas import gid

    run = _run(lesson_id)
    trace = _ray_queries(run)[0].trace
    for k in [k for k, e in enumerate(trace.events) if e.key]:
        dl = draw_list(run.scene, _structure(run, trace), trace, k)
        svg = vector.render_svg(dl, tmp_path / f"{k}.svg", size=(960, 540)).read_text(encoding="utf-8")
        said = dict(re.findall(r'<g id="([^"]+)" data-state="([a-z]+)"', svg))
        expected = {gid("shape", s.label): s.state.value for s in dl.shapes if s.label}
        expected |= {gid("plane", p.name): p.state.value for p in dl.planes}
        expected |= {gid("region" if v.polygon else "cell" if v.name.startswith("(") else "volume", v.name):
                     v.state.value for v in dl.volumes}   # grid cells are named "(1, 0)": ids cell-1-0
        assert {key: said.get(key) for key in expected} == expected, f"{lesson_id} step {k}"


# Rendered pixels: every area of the frame is a colour the legend shows ---------------------------

#: Frames that stacked translucent fills into an olive no legend shows (issue 14).
STACKED = [("bvh-rejection", 0, 6), ("bvh-rejection", 0, 8), ("bvh-rejection", 0, 10),
           ("bsp-example-3", 0, 3), ("bsp-example-3", 0, 7), ("kd-tree", 1, 2), ("quadtree", 1, 2)]


def _palette() -> np.ndarray:
    colours = [style.BACKGROUND, style.TEXT, style.RAY_COLOR, style.PLANE_COLOR, style.HIT_COLOR, style.ARROW_COLOR]
    for state in State:
        lk = style.look(state)
        colours += [lk.color, style.fill_color(lk)]
    return np.array(colours) * 255


def foreign_area(pixels: np.ndarray, tolerance: float = 10, radius: int = 2) -> int:
    """How many pixels of ``pixels`` (``(h, w, 3)``) lie inside an area (a ``2 radius + 1`` square)
    of colours that are no legend colour, background, single fill over it, line or grey text."""
    h, w, _ = pixels.shape
    flat = pixels.reshape(-1, 3).astype(float)
    distance = np.abs(flat[:, None, :] - _palette()[None]).max(axis=2).min(axis=1)
    bad = ((distance > tolerance) & (np.ptp(flat, axis=1) > 8)).reshape(h, w)
    core = bad.copy()
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            core[radius:h - radius, radius:w - radius] &= bad[radius + dy:h - radius + dy, radius + dx:w - radius + dx]
    core[:radius] = core[-radius:] = False
    core[:, :radius] = core[:, -radius:] = False
    return int(core.sum())


@pytest.fixture(scope="module")
def renderer():  # type: ignore[no-untyped-def]
    from viz.gl import FrameRenderer

    try:
        r = FrameRenderer()
    except RuntimeError as error:   # no EGL on this machine
        pytest.skip(str(error))
    yield r
    r.close()


@pytest.mark.parametrize("lesson_id, query, step", STACKED)
def test_no_area_of_a_colour_outside_the_legend(renderer, lesson_id: str, query: int, step: int) -> None:  # type: ignore[no-untyped-def]
    run = _run(lesson_id)
    dl = draw_list(run.scene, run.structure, run.queries[query].trace, step)
    dl = dataclasses.replace(dl, layout="picture")   # the picture alone (the slide's panels have their own inks)
    pixels = np.asarray(renderer.render(dl, (960, 540)).convert("RGB"))
    assert foreign_area(pixels) < 50, f"{lesson_id} query {query + 1} step {step}"
