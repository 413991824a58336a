"""Build it yourself, without a window: the hand tree's steps, its cost next to the automatic
tree's, and the saved lesson (:mod:`raycaster.handmade`, :mod:`lessons.save_tree`)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lessons.loader import LessonError, find_lesson, load_lesson
from lessons.runner import run_lesson
from lessons.save_tree import save_tree_lesson
from raycaster.events import EventKind
from raycaster.geometry import Ray
from raycaster.handmade import HandError, HandTree, random_rays, sah_cost, tree_cost
from raycaster.structures import build

ROOT = Path(__file__).resolve().parent.parent
KD_RAY = Ray([0.0, 2.6], [1.0, -0.25])     # the kd-tree lesson's ray
BSP_RAY = Ray([-5.5, 1.0], [1.0, -0.2])
BVH_RAY = Ray([0.0, 2.0], [1.0, 0.0])      # the bvh-ordering lesson's ray


def scene_of(lesson_id: str):
    return run_lesson(find_lesson(lesson_id)).scene


def kd_steps(tree) -> list[dict]:
    """The automatic k-d tree's splits as the hand tree gives them (numbered in preorder)."""
    nodes = tree.nodes()
    number = {n.id: k + 1 for k, n in enumerate(x for x in nodes if not x.is_leaf)}
    steps = []
    for n in nodes:
        if n.is_leaf:
            continue
        axis = int(np.argmax(n.plane.normal))
        step = {"axis": "xy"[axis], "at": float(n.plane.d)}
        if n.parent is not None:
            step.update(parent=number[n.parent], side="left" if nodes[n.parent].children[0] == n.id else "right")
        steps.append(step)
    return steps


def same_cost(a, b) -> None:
    assert a.sah == pytest.approx(b.sah, rel=1e-12)
    assert (a.nodes, a.leaves, a.ray) == (b.nodes, b.leaves, b.ray)
    assert a.random == pytest.approx(b.random, rel=1e-12)


# --- hand tree = automatic tree: equal figures ------------------------------------------------

def test_a_kd_tree_given_the_automatic_splits_costs_the_same():
    scene = scene_of("kd-tree")
    auto = build("kdtree", scene)
    hand = HandTree("kdtree", scene, steps=kd_steps(auto))
    built = hand.structure()
    assert [(n.children, n.primitives) for n in built.nodes()] == [(n.children, n.primitives) for n in auto.nodes()]
    same_cost(tree_cost(built, KD_RAY), tree_cost(auto, KD_RAY))
    assert tree_cost(auto, KD_RAY).ray["hit"] == "B"


def test_a_bsp_given_the_lessons_planes_costs_the_same():
    run = run_lesson(find_lesson("bsp-example-3"))
    hand = HandTree("bsp", run.scene, run.structure.params, steps=list(run.structure.params["planes"]))
    same_cost(tree_cost(hand.structure(), BSP_RAY), tree_cost(run.structure, BSP_RAY))


def test_a_bvh_grouped_by_boxes_like_the_lesson_costs_the_same():
    run = run_lesson(find_lesson("bvh-ordering"))
    hand = HandTree("bvh", run.scene, run.structure.params)
    hand.group_box([2.0, 1.5], [3.0, 2.5])      # C
    hand.group_box([4.4, -0.5], [7.5, 4.0])     # D, E, F
    hand.group_box([0.5, -3.5], [6.0, -0.5])    # A, B
    assert hand.groups() == [["C"], ["D", "E", "F"], ["A", "B"]]
    same_cost(tree_cost(hand.structure(), BVH_RAY), tree_cost(run.structure, BVH_RAY))
    assert sah_cost(run.structure) == pytest.approx(run.structure.sah_cost())


# --- a worse tree costs more -----------------------------------------------------------------

def test_a_worse_kd_tree_costs_more():
    scene = scene_of("kd-tree")
    auto = tree_cost(build("kdtree", scene), KD_RAY)
    hand = HandTree("kdtree", scene)
    assert tree_cost(hand.structure()).sah == len(scene)          # one region: every shape, every ray
    hand.split_at([3.5, 3.0])                                     # A, B, D | C, E
    good = tree_cost(hand.structure(), KD_RAY)
    hand.undo()
    hand.split_at([6.4, 3.0])                                     # all five | C, E: separates nothing
    worse = tree_cost(hand.structure(), KD_RAY)
    assert worse.sah > good.sah
    assert worse.random["primitive_tests"] > good.random["primitive_tests"] > auto.random["primitive_tests"]
    assert worse.ray["primitive_tests"] > auto.ray["primitive_tests"]


def test_a_worse_bsp_and_bvh_cost_more():
    run = run_lesson(find_lesson("bsp-example-3"))
    one = HandTree("bsp", run.scene, run.structure.params)
    assert tree_cost(one.structure()).sah == len(run.scene)
    one.plane_through([5.5, -6.0], [5.5, 6.0])                    # one plane, all shapes on one side
    assert tree_cost(one.structure()).sah > tree_cost(run.structure).sah
    assert tree_cost(one.structure()).random["primitive_tests"] > tree_cost(run.structure).random["primitive_tests"]
    bvh = run_lesson(find_lesson("bvh-ordering"))
    flat = HandTree("bvh", bvh.scene, bvh.structure.params)
    assert tree_cost(flat.structure()).sah == len(bvh.scene)
    flat.group_box([0.5, -2.5], [3.2, 2.6])                       # A with C, far apart
    flat.group_box([4.4, -3.5], [7.5, 4.0])
    assert flat.groups() == [["A", "C"], ["B", "D", "E", "F"]]
    worse, lesson = tree_cost(flat.structure(), BVH_RAY), tree_cost(bvh.structure, BVH_RAY)
    assert worse.sah > lesson.sah
    assert worse.ray["primitive_tests"] > lesson.ray["primitive_tests"]
    assert worse.random["primitive_tests"] > lesson.random["primitive_tests"]


def test_random_rays_are_the_same_for_the_same_scene_and_enter_its_box():
    scene = scene_of("kd-tree")
    (o1, d1), (o2, d2) = random_rays(scene), random_rays(scene)
    assert np.array_equal(o1, o2) and np.array_equal(d1, d2) and len(o1) == 300
    box = scene.bounds
    assert all(box.intersect(Ray(o, d)) is not None for o, d in zip(o1, d1))


# --- placing and undoing -----------------------------------------------------------------------

def test_kd_clicks_split_the_region_under_the_cursor_on_alternating_axes():
    hand = HandTree("kdtree", scene_of("kd-tree"))
    hand.split_at([3.5, 3.0])
    hand.split_at([1.0, 2.6])          # left of x = 3.5: a y split there
    hand.split_at([1.75, 4.0])         # above y = 2.6 on the left: an x split
    assert hand.steps == [{"axis": "x", "at": 3.5}, {"axis": "y", "at": 2.6, "parent": 1, "side": "left"},
                          {"axis": "x", "at": 1.75, "parent": 2, "side": "right"}]
    hand.axis = "x"
    hand.split_at([5.0, 1.0])          # chosen axis
    assert hand.steps[-1] == {"axis": "x", "at": 5.0, "parent": 1, "side": "right"}
    tree = hand.structure()
    assert len(tree.nodes()) == 9
    assert hand.undo() == {"axis": "x", "at": 5.0, "parent": 1, "side": "right"}
    assert len(hand.structure().nodes()) == 7
    with pytest.raises(HandError, match="inside the scene"):
        hand.split_at([50.0, 1.0])


def test_bsp_drags_and_bvh_boxes_that_do_not_fit_are_refused():
    run = run_lesson(find_lesson("bsp-example-3"))
    hand = HandTree("bsp", run.scene)
    with pytest.raises(HandError, match="drag a line"):
        hand.plane_through([1.0, 1.0], [1.0, 1.0])
    hand.plane_through([0.0, -6.0], [0.0, 6.0])
    hand.plane_through([1.0, 0.0], [-3.0, 0.0])      # its middle (-1, 0) is left of the first
    assert hand.steps[1]["parent"] == 1 and hand.steps[1]["side"] == "left"
    bvh = HandTree("bvh", scene_of("bvh-ordering"))
    bvh.group_box([4.4, -0.5], [7.5, 4.0])
    with pytest.raises(HandError, match="cuts a group"):
        bvh.group_box([1.9, 0.4], [5.6, 2.6])         # C and D, not E and F
    with pytest.raises(HandError, match="group already"):
        bvh.group_box([4.4, -0.5], [7.5, 4.0])
    with pytest.raises(HandError, match="around whole shapes"):
        bvh.group_box([10.0, 10.0], [11.0, 11.0])
    assert bvh.steps == [["D", "E", "F"]]


def test_a_given_kd_split_outside_its_region_names_the_field(tmp_path):
    lesson = find_lesson("kd-tree")
    bad = lesson.text.replace('params = { max_prims = 1, split = "median" }',
                              'params = { splits = [{ axis = "x", at = 3.5 }, '
                              '{ axis = "x", at = 5.0, parent = 1, side = "left" }] }')
    path = tmp_path / "bad.toml"
    path.write_text(bad)
    with pytest.raises(LessonError, match=r"structure\.params\.splits\[1\]\.at: must lie inside its region") as error:
        run_lesson(load_lesson(path))
    assert "\n" not in str(error.value)


# --- the saved lesson ----------------------------------------------------------------------------

@pytest.mark.parametrize("lesson_id, place", [
    ("kd-tree", lambda h: (h.split_at([3.5, 3.0]), h.split_at([1.0, 2.6]), h.split_at([5.0, 3.0]))),
    ("bsp-example-1", lambda h: (h.plane_through([0.0, -6.0], [0.0, 6.0]), h.plane_through([2.0, 3.0], [0.0, 1.0]))),
    ("bvh-ordering", lambda h: (h.group_box([2.0, 1.5], [3.0, 2.5]), h.group_box([4.4, -0.5], [7.5, 4.0]))),
])
def test_a_saved_tree_loads_and_runs_and_its_hits_are_naives(tmp_path, lesson_id, place):
    lesson = find_lesson(lesson_id)
    run = run_lesson(lesson)
    hand = HandTree(run.structure.kind, run.scene, run.structure.params)
    place(hand)
    path = tmp_path / "my tree.toml"
    saved = save_tree_lesson(lesson, hand.kind, hand.params(), path)
    assert saved.id == "my-tree" and saved.spec.structure.kind == hand.kind
    again = run_lesson(load_lesson(path))
    assert [(n.children, n.primitives) for n in again.structure.nodes()] == \
        [(n.children, n.primitives) for n in hand.structure().nodes()]
    naive = build("naive", again.scene)
    for query in again.queries:
        assert query.trace.events[-1].kind is EventKind.DONE
        if query.spec.ray is not None:
            ray = Ray(query.spec.ray.origin, query.spec.ray.direction)
            expected = naive.intersect(ray)
            got = query.trace.hit
            assert (got is None) == (expected is None)
            if got is not None:
                assert (got.primitive, got.t) == (expected.primitive, pytest.approx(expected.t))
    done = subprocess.run([sys.executable, "-m", "viz.cli", "trace", str(path)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "Done!" in done.stdout or "No intersection!" in done.stdout


def test_saving_never_clobbers_an_existing_file_unless_asked(tmp_path):
    lesson = find_lesson("kd-tree")
    path = tmp_path / "kept.toml"
    path.write_text("# the teacher's file\n")
    with pytest.raises(FileExistsError):
        save_tree_lesson(lesson, "kdtree", {"splits": [{"axis": "x", "at": 3.5}]}, path)
    assert path.read_text() == "# the teacher's file\n"
    save_tree_lesson(lesson, "kdtree", {"splits": [{"axis": "x", "at": 3.5}]}, path, overwrite=True)
    assert load_lesson(path).spec.structure.params == {"splits": [{"axis": "x", "at": 3.5}]}
    assert not list(tmp_path.glob("*.part"))


def test_the_lesson_writer_round_trips_through_tomllib():
    import tomllib

    from lessons.save_tree import to_toml

    data = {"id": "x", "title": 'quotes " and \\ back — “unicode” →\nnew line', "order": 3, "ok": True,
            "scene": {"shapes": [{"kind": "circle", "center": [0.5, -1e-7], "radius": 2}]},
            "structure": {"kind": "bsp", "params": {"planes": [{"through": [[0.0, 1.0], [2.0, 3.0]]},
                                                               {"normal": [1.0, 0.0], "d": 2.5, "parent": 1,
                                                                "side": "left"}]}},
            "queries": [{"ray": {"origin": [0.0, 0.0], "direction": [1.0, 0.0]}, "groups": [["A"], "B"]}],
            "odd key": {"a.b": 1}}
    assert tomllib.loads(to_toml(data)) == data
    with pytest.raises(ValueError, match="finite"):
        to_toml({"x": float("nan")})


@pytest.mark.parametrize("kind", ["kdtree", "bsp"])
def test_random_hand_trees_answer_like_naive(kind):
    run = run_lesson(find_lesson("kd-tree" if kind == "kdtree" else "bsp-example-3"))
    scene, rng = run.scene, np.random.default_rng(7)
    naive = build("naive", scene)
    origins, directions = random_rays(scene, 120, seed=3)
    want = [-1 if h is None else h.primitive for h in (naive.intersect(Ray(o, d)) for o, d in zip(origins, directions))]
    lo, hi = scene.bounds.lo, scene.bounds.hi
    for _ in range(4):
        hand = HandTree(kind, scene)
        while len(hand.steps) < 6:
            a, b = lo + rng.uniform(0, 1, 2) * (hi - lo), lo + rng.uniform(0, 1, 2) * (hi - lo)
            hand.axis = str(rng.choice(["alternate", "x", "y"]))
            try:
                hand.split_at(a) if kind == "kdtree" else hand.plane_through(a, b)
            except HandError:
                continue
        got = hand.structure().intersect_many(origins, directions)
        assert list(map(int, got.primitive)) == want, hand.steps


def test_the_viewer_mode_without_a_window_places_recounts_and_gives_the_tree_back():
    from viz.viewer.actions import build_yourself as by
    from viz.viewer.actions.query import select_query, set_ray
    from viz.viewer.sources import open_source

    state = open_source("kd-tree")
    select_query(state, 2)
    assert by.start(state) and state.query.structure.params["splits"] == []
    assert by.place(state, (3.5, 3.0)) and not by.place(state, (50.0, 3.0))
    mode = state.window.build_yourself
    assert "inside the scene" in mode.message and len(mode.hand.steps) == 1
    set_ray(state, [0.0, 4.5], [1.0, 0.0])
    by.recount_ray(state)
    ray = Ray([0.0, 4.5], [1.0, 0.0])
    assert mode.hand_cost.ray == tree_cost(state.query.structure, ray).ray
    assert mode.auto_cost.ray == tree_cost(mode.auto, ray).ray and mode.auto_cost.ray["hit"] == "D"
    by.stop(state)
    assert state.query.structure.params["splits"] is None and not mode.active
    naive = open_source("naive-loop")
    assert not by.start(naive) and "k-d tree, BSP tree or BVH" in naive.view.status
