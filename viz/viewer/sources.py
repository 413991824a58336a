"""What ``rayviz show`` opens: a lesson (id or file) or a mesh file read through trimesh.

A mesh becomes a scene with a BVH over it and a ray from the default camera.
It is read and built in the background (:mod:`viz.viewer.loading`): the window
opens at once, shows the mesh as soon as it is read, and can be stepped once
the BVH is built.  A mesh that fails to load leaves the first lesson on
screen, with the error on the status line, so the window always opens.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from raycaster import meshes
from raycaster.events import Recorder
from raycaster.scene import Scene
from raycaster.structures import Structure, build
from raycaster.trace import Trace
from viz.viewer.state import AppState, Query
from viz.viewer.actions.query import fallback_ray, from_lesson, naive_counters
from viz.drawlist.items import default_camera
from viz.export.render import MESH_SUFFIXES
from viz.viewer.loading import MeshLoad, start_load, warm_up
from viz.viewer.timeline import Player


def _camera_on(state: AppState, scene: Scene) -> None:
    if len(scene):
        state.view.camera = default_camera(scene.bounds.padded(0.08 * float(np.max(scene.bounds.extent))))


def scene_only(scene: Scene, words: str, title: str = "") -> AppState:
    """The scene alone, nothing built yet: one step (the setup frame) saying ``words``.

    What the window shows while a mesh's structure is built in the background.
    """
    naive = build("naive", scene)
    recorder = Recorder()
    recorder.setup(words)
    ray = fallback_ray(scene) if len(scene) else None
    trace = Trace("naive", dict(naive.params), recorder.events, None, recorder.counters, ray=ray,
                  pseudocode=naive.pseudocode, added_lines=naive.added_lines)
    state = AppState(Query(scene, naive, trace, Player(trace), title=title))
    _camera_on(state, scene)
    return state


def mesh_state(scene: Scene, structure: Structure, title: str) -> AppState:
    """A mesh's scene with ``structure`` built over it and a ray from the default camera, traced."""
    ray = fallback_ray(scene)
    trace = structure.trace(ray)
    state = AppState(Query(scene, structure, trace, Player(trace), title=title))
    _camera_on(state, scene)
    state.query.ray = (list(map(float, ray.origin)), list(map(float, ray.direction)))
    state.query.naive = naive_counters(state)
    state.view.status = f"{title}: {len(scene)} triangles" + (
        f" ({len(scene.dropped)} degenerate ones dropped)" if getattr(scene, "dropped", None) else "")
    return state


def laid_out(state: AppState) -> AppState:
    """``state`` once its first frame's draw list has been made (and dropped): what a structure
    keeps for every frame (its preorder, node names and depths, the items of the boxes that
    frame draws) is then made in the loading thread, not in the window's first frame of it."""
    state.drawlist().shown_volumes   # noqa: B018  (made and kept on the structure)
    return state


def from_mesh(path: str | Path, kind: str = "bvh") -> AppState:
    """A mesh file as a scene, a ``kind`` structure over it and a ray from the default camera (in this thread).

    Raises ``ValueError`` (one line) when the file cannot be read as a triangle mesh.
    """
    path = Path(path)
    scene = meshes.load_scene(path)
    return mesh_state(scene, build(kind, scene), path.name)


def load_in_background(path: str | Path, kind: str = "bvh", background: bool = True,
                       deferred: bool = False) -> MeshLoad:
    """Start reading ``path`` and building ``kind`` over it (:mod:`viz.viewer.loading`); returns at once.

    With ``deferred`` the load's thread waits to be started (:meth:`~viz.viewer.loading.MeshLoad.start`).
    """
    name = Path(path).name
    return start_load(path, kind, lambda scene, words: scene_only(scene, words, name),
                      lambda scene, structure: laid_out(mesh_state(scene, structure, name)), background, deferred)


def open_source(source: str | None) -> AppState:
    """The viewer on a lesson id, a lesson file or a mesh file (default: the first lesson).

    A mesh opens at once on an empty scene titled with its name and loads in the
    background (``state.window.loading``, polled by
    :func:`viz.viewer.actions.mesh.poll_load`), once started: the app starts it
    after the window's first frame (:func:`viz.viewer.actions.mesh.start_pending`),
    :func:`~viz.viewer.actions.mesh.wait_for_load` when it waits for it; a mesh that fails to load leaves
    the first lesson on screen with the error in the status line.  A lesson that
    fails raises its one-line ``ValueError``.
    """
    if source is not None and meshes.is_mesh_file(source):
        state = scene_only(Scene([]), f"reading {Path(source).name}…", Path(source).name)
        state.window.loading = load_in_background(source, deferred=True)
        warm_up(state.window.loading.kind)   # its kernels load while the window opens
        return state
    from lessons.loader import builtin_lessons, find_lesson   # (not for a mesh: the lessons load pydantic)

    return from_lesson(find_lesson(source) if source is not None else builtin_lessons()[0])
