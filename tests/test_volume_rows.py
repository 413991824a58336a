"""A big 3D tree's draw list holds its boxes as :class:`~viz.drawlist.volume_rows.VolumeRows`:
the same items as a list made box by box, but each made only when read, so a frame
makes the boxes it draws (the root and those the ray touched), not all of them."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from raycaster import Ray, Scene, build, meshes
from viz.drawlist import style
from raycaster.events import EventKind
from viz.drawlist.items import State, VolumeItem, draw_list
from viz.drawlist.legend_rows import legend_rows
from viz.drawlist.states import STATE_CODES, volume_codes
from viz.drawlist.volume_rows import VolumeRows


@pytest.fixture(scope="module")
def traced():
    scene = Scene.from_trimesh(meshes.displaced_icosphere(3))   # 1,280 triangles: 2,559 boxes
    bvh = build("bvh", scene)
    trace = bvh.trace(Ray((0.2, 0.1, 3.0), (-0.05, 0.0, -1.0)))
    assert len(bvh.node_list) > 4 * style.MAX_3D_QUIET_BOXES and trace.hit is not None
    return scene, bvh, trace


def made(structure) -> int:
    """How many items the draw lists of ``structure`` made and kept so far."""
    return sum(int(have.sum()) for _, have in structure.drawn_items.values())


def oracle_items(structure, trace, step: int) -> list[VolumeItem]:
    """Every box of the frame at ``step``, made one by one from the node views."""
    event = trace.events[step]
    codes = volume_codes(structure, event)
    pending = set() if event.kind is EventKind.DONE else set(event.pending)
    items = []
    for node in structure.node_list:
        if node.bounds is None or node.bounds.is_empty:
            continue
        lo, hi, _ = structure.node_boxes[node.id]
        items.append(VolumeItem(node.id, node.name, lo, hi, node.depth, STATE_CODES[int(codes[node.id])],
                                node.is_leaf, node.id in pending))
    return items


def test_the_rows_are_the_boxes_a_list_would_hold_and_shown_the_same(traced):
    scene, bvh, trace = traced
    for step in range(len(trace.events)):
        dl = draw_list(scene, bvh, trace, step)
        assert isinstance(dl.volumes, VolumeRows)
        expected = oracle_items(bvh, trace, step)
        shown = [v for v in expected if v.depth == 0 or v.state not in (State.UNTESTED, State.SKIPPED)]
        assert dl.shown_volumes == shown, step        # read first: the rows it makes are the right ones
        assert len(dl.volumes) == len(expected) and dl.volumes == expected, step
        assert dl.volumes[-1] == expected[-1] and dl.volumes[3:6] == expected[3:6]
        assert [*dl.volumes] + [] == expected and [] + dl.volumes == expected


def test_a_frame_makes_only_the_boxes_it_draws(traced):
    scene, _, trace = traced
    bvh = build("bvh", scene)   # nothing made yet
    first = draw_list(scene, bvh, trace, 0)   # the setup frame: the root alone is drawn
    assert made(bvh) == 0
    assert [v.node for v in first.shown_volumes] == [0] and made(bvh) == 1
    legend_rows(first)   # (asks whether any box is an inner node: the root says so)
    assert made(bvh) == 1
    later = draw_list(scene, bvh, trace, 6)
    shown = later.shown_volumes
    assert 1 < len(shown) < 20 and made(bvh) <= 1 + len(shown)
    assert len(later.volumes) == len(first.volumes) == int(bvh.node_has_box.sum())   # all of them still listed


def test_a_small_tree_or_a_2d_one_keeps_a_list():
    scene = Scene.from_trimesh(meshes.displaced_icosphere(1))   # 80 triangles
    bvh = build("bvh", scene)
    trace = bvh.trace(Ray((0.2, 0.1, 3.0), (-0.05, 0.0, -1.0)))
    assert len(bvh.node_list) <= style.MAX_3D_QUIET_BOXES
    assert isinstance(draw_list(scene, bvh, trace, 1).volumes, list)


@pytest.mark.parametrize("layout", ["picture", "picture+tree", "picture+code", "slide"])
def test_the_still_renderer_draws_a_big_tree_making_only_its_drawn_boxes(traced, layout):
    from viz.gl import FrameRenderer

    scene, _, trace = traced
    bvh = build("bvh", scene)
    dl = replace(draw_list(scene, bvh, trace, 6), layout=layout)
    renderer = FrameRenderer()
    try:
        image = np.asarray(renderer.render(dl, (640, 360)))
    finally:
        renderer.close()
    assert image.shape == (360, 640, 4) and len(np.unique(image.reshape(-1, 4), axis=0)) > 50   # a picture
    assert made(bvh) <= 1 + len(dl.shown_volumes) < 20
