"""Open a mesh from the viewer: the file dialog's start and poll, loading a typed path,
and taking a mesh loaded in the background onto the screen.

The models are :mod:`viz.viewer.mesh_dialog` (see there how the dialog works) and
:mod:`viz.viewer.loading` (the background read, build and trace).
"""

from __future__ import annotations

from pathlib import Path

from viz.viewer.actions.query import from_lesson, replace_with
from viz.viewer.mesh_dialog import DIALOG_PROGRAMS, FILTERS, dialog_available, one_line
from viz.viewer.sources import from_mesh, load_in_background
from viz.viewer.state import AppState


def load_mesh_into(state: AppState, path: str | Path, background: bool = False) -> bool:
    """Show the mesh file ``path`` in a BVH, as ``rayviz show MESH`` does; True when it loaded
    (or, with ``background``, when its load started: :func:`poll_load` shows it when ready).

    A missing, unreadable or empty file (or one that is no mesh) leaves the scene
    as it was and says why on the status line, in one line naming the file.
    """
    text = str(path).strip()
    if not text:
        state.view.status = "rayviz: type the path of a mesh file (OBJ, PLY, STL, GLB, OFF) first"
        return False
    if background:
        if state.window.loading is not None and not state.window.loading.finished:
            state.view.status = f"rayviz: still opening {state.window.loading.path.name}; wait for it first"
            return False
        state.window.loading = load_in_background(Path(text).expanduser())
        state.view.status = f"opening {Path(text).name}…"
        return True
    try:
        loaded = from_mesh(Path(text).expanduser())
    except (ValueError, OSError) as error:
        state.view.status = one_line(f"rayviz: {error}")
        return False
    replace_with(state, loaded)
    return True


def open_dialog(state: AppState) -> bool:
    """Start the file dialog (non-blocking); False with a status line when it cannot open."""
    dialog = state.window.mesh_dialog
    if dialog.pending is not None:
        return True
    if not dialog_available():
        state.view.status = ("rayviz: no file dialog here (it needs " + ", ".join(DIALOG_PROGRAMS[:-1])
                        + f" or {DIALOG_PROGRAMS[-1]}); type the mesh's path in the Build window instead")
        return False
    try:
        from imgui_bundle import portable_file_dialogs as pfd

        dialog.pending = pfd.open_file("Open mesh", dialog.path or str(Path.cwd()), FILTERS)
    except Exception as error:  # the native dialog failed to start: say so, keep running
        state.view.status = one_line(f"rayviz: cannot open the file dialog: {error}")
        return False
    return True


def poll_dialog(state: AppState) -> bool:
    """Load the file chosen in the dialog once it is ready (call once a frame); True when a mesh loaded."""
    dialog = state.window.mesh_dialog
    if dialog.pending is None or not dialog.pending.ready(0):
        return False
    chosen = list(dialog.pending.result())
    dialog.pending = None
    if not chosen:
        return False   # cancelled
    dialog.path = chosen[0]
    return load_mesh_into(state, chosen[0], background=True)


def poll_load(state: AppState) -> bool:
    """Take a background load's progress onto the screen (call once a frame); True when its
    finished state was shown.

    The mesh alone is shown as soon as it is read; the finished state (structure
    built, ray traced) replaces it, keeping the view the user may have moved
    meanwhile.  A failed load says why on the status line and leaves what was
    shown; an empty window (``rayviz show`` on a mesh that does not load) shows
    the first lesson instead, so the window always has something to step.
    """
    load = state.window.loading
    if load is None:
        return False
    if load.stage == "failed":
        state.window.loading = None
        if not len(state.query.scene) and state.query.lesson is None:
            from lessons.loader import builtin_lessons

            replace_with(state, from_lesson(builtin_lessons()[0]))
        state.view.status = one_line(f"rayviz: {load.error}")
        return False
    if load.stage == "done":
        state.window.loading = None
        if load.previewed:   # the same scene is on screen: keep its view (camera, selection)
            state.query = load.result.query
            state.view.status = load.result.view.status
            state.version += 1
        else:
            replace_with(state, load.result)
        return True
    if load.preview is not None and not load.previewed:
        replace_with(state, load.preview)
        load.previewed = True
    return False


def start_pending(state: AppState) -> None:
    """Start the background load if it waits to be started (``rayviz show MESH``: the app calls
    this after each frame is on screen, so the window draws itself before the work begins)."""
    if state.window.loading is not None:
        state.window.loading.start()


def wait_for_load(state: AppState, timeout: float | None = None) -> bool:
    """Start the background load (if any) if it is pending, wait for it to end, then :func:`poll_load`;
    True when a mesh was shown."""
    load = state.window.loading
    if load is None:
        return False
    load.start()
    if load.thread is not None:
        load.thread.join(timeout)
    return poll_load(state)
