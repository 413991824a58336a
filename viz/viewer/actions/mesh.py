"""Open a mesh from the viewer: the file dialog's start and poll, and loading a typed path.

The model is :mod:`viz.viewer.mesh_dialog` (see there how the dialog works).
"""

from __future__ import annotations

from pathlib import Path

from viz.viewer.actions.query import replace_with
from viz.viewer.mesh_dialog import DIALOG_PROGRAMS, FILTERS, dialog_available, one_line
from viz.viewer.sources import from_mesh
from viz.viewer.state import AppState


def load_mesh_into(state: AppState, path: str | Path) -> bool:
    """Show the mesh file ``path`` in a BVH, as ``rayviz show MESH`` does; True when it loaded.

    A missing, unreadable or empty file (or one that is no mesh) leaves the scene
    as it was and says why on the status line, in one line naming the file.
    """
    text = str(path).strip()
    if not text:
        state.view.status = "rayviz: type the path of a mesh file (OBJ, PLY, STL, GLB, OFF) first"
        return False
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
    return load_mesh_into(state, chosen[0])
