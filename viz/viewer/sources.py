"""What ``rayviz show`` opens: a lesson (id or file) or a mesh file read through trimesh.

A mesh becomes a scene with a BVH over it and a ray from the default camera;
a mesh that fails to load opens the first lesson instead, with the error on
the status line, so the window always opens.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lessons.loader import builtin_lessons, find_lesson
from raycaster import meshes
from raycaster.structures import build
from viz.viewer.state import AppState, Query
from viz.viewer.actions.query import fallback_ray, from_lesson, naive_counters
from viz.drawlist.items import default_camera
from viz.export.render import MESH_SUFFIXES
from viz.viewer.timeline import Player



def from_mesh(path: str | Path, kind: str = "bvh") -> AppState:
    """A mesh file as a scene, a ``kind`` structure over it and a ray from the default camera.

    Raises ``ValueError`` (one line) when the file cannot be read as a triangle mesh.
    """
    path = Path(path)
    scene = meshes.load_scene(path)
    structure = build(kind, scene)
    ray = fallback_ray(scene)
    trace = structure.trace(ray)
    state = AppState(Query(scene, structure, trace, Player(trace), title=path.name))
    state.view.camera = default_camera(scene.bounds.padded(0.08 * float(np.max(scene.bounds.extent))))
    state.query.ray = (list(map(float, ray.origin)), list(map(float, ray.direction)))
    state.query.naive = naive_counters(state)
    state.view.status = f"{path.name}: {len(scene)} triangles" + (
        f" ({len(scene.dropped)} degenerate ones dropped)" if getattr(scene, "dropped", None) else "")
    return state


def open_source(source: str | None) -> AppState:
    """The viewer on a lesson id, a lesson file or a mesh file (default: the first lesson).

    A mesh that fails to load opens the first lesson instead, with the error
    in the status line; a lesson that fails raises its one-line ``ValueError``.
    """
    if source is not None and meshes.is_mesh_file(source):
        try:
            return from_mesh(source)
        except ValueError as error:
            state = from_lesson(builtin_lessons()[0])
            state.view.status = f"rayviz: {error}"
            return state
    return from_lesson(find_lesson(source) if source is not None else builtin_lessons()[0])
