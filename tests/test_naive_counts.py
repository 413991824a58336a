"""The naive loop's counts without running it (what the viewer shows beside a mesh's structure)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from raycaster.events import CountingRecorder
from raycaster.geometry import Ray
from raycaster.scene import Scene
from raycaster.structures import build
from tests.strategies import rays, scenes


@settings(max_examples=40, deadline=None)
@given(st.sampled_from([2, 3]).flatmap(lambda dim: st.tuples(scenes(dim), rays(dim))))
def test_the_naive_counts_without_the_loop_equal_the_loops(case):
    scene, ray = case
    naive = build("naive", scene)
    recorder = CountingRecorder()
    naive.intersect(ray, recorder)
    assert naive.counters_for(ray) == recorder.counters


def test_the_naive_counts_refuse_a_bad_ray():
    scene = Scene.from_triangles(np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], float))
    with pytest.raises(ValueError):
        build("naive", scene).counters_for(Ray([0, 0, 1], [0, 0, 0]))
