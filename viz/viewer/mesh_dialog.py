"""Open a mesh from the viewer: a file dialog (``imgui_bundle.portable_file_dialogs``) or a typed path.

The dialog is non-blocking: :func:`open_dialog` starts it and :func:`poll_dialog`
(called once a frame) takes the chosen file when it is ready.  The file loads
into a BVH as ``rayviz show MESH`` does (:func:`viz.viewer.sources.from_mesh`); a file
that fails to load is one status line naming it, and the previous scene stays.
On Linux the dialog needs zenity, matedialog, qarma or kdialog; without one
the status line says so, and the path field of the Build window does the same.
"""

from __future__ import annotations

import shutil
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from viz.viewer.state import AppState

#: The dialog's filter: a label, then its patterns (as portable-file-dialogs wants them).
FILTERS = ["Meshes (.obj .ply .stl .glb .gltf .off)", "*.obj *.ply *.stl *.glb *.gltf *.off", "All files", "*"]
#: The programs portable-file-dialogs shows its dialogs with on Linux and the BSDs.
DIALOG_PROGRAMS = ("zenity", "matedialog", "qarma", "kdialog")


@dataclass
class MeshDialog:
    """The open-mesh controls' state.

    Attributes
    ----------
    path : str
        The path typed in the Build window's field (the fallback to the dialog).
    pending : portable_file_dialogs.open_file or None
        The dialog while it is open.
    """

    path: str = ""
    pending: Any = None


def one_line(text: str) -> str:
    """``text`` with its line breaks and runs of spaces collapsed (a status line is one line)."""
    return " ".join(str(text).split())


def load_mesh_into(state: AppState, path: str | Path) -> bool:
    """Show the mesh file ``path`` in a BVH, as ``rayviz show MESH`` does; True when it loaded.

    A missing, unreadable or empty file (or one that is no mesh) leaves the scene
    as it was and says why on the status line, in one line naming the file.
    """
    from viz.viewer.state import replace_with  # (app_state holds a MeshDialog: imported here)
    from viz.viewer.sources import from_mesh

    text = str(path).strip()
    if not text:
        state.status = "rayviz: type the path of a mesh file (OBJ, PLY, STL, GLB, OFF) first"
        return False
    try:
        loaded = from_mesh(Path(text).expanduser())
    except (ValueError, OSError) as error:
        state.status = one_line(f"rayviz: {error}")
        return False
    replace_with(state, loaded)
    return True


def dialog_available() -> bool:
    """Whether a native file dialog can open here (Windows and macOS always; elsewhere a program is needed)."""
    if sys.platform in ("win32", "darwin"):
        return True
    return any(shutil.which(program) for program in DIALOG_PROGRAMS)


def open_dialog(state: AppState) -> bool:
    """Start the file dialog (non-blocking); False with a status line when it cannot open."""
    dialog = state.mesh_dialog
    if dialog.pending is not None:
        return True
    if not dialog_available():
        state.status = ("rayviz: no file dialog here (it needs " + ", ".join(DIALOG_PROGRAMS[:-1])
                        + f" or {DIALOG_PROGRAMS[-1]}); type the mesh's path in the Build window instead")
        return False
    try:
        from imgui_bundle import portable_file_dialogs as pfd

        dialog.pending = pfd.open_file("Open mesh", dialog.path or str(Path.cwd()), FILTERS)
    except Exception as error:  # the native dialog failed to start: say so, keep running
        state.status = one_line(f"rayviz: cannot open the file dialog: {error}")
        return False
    return True


def poll_dialog(state: AppState) -> bool:
    """Load the file chosen in the dialog once it is ready (call once a frame); True when a mesh loaded."""
    dialog = state.mesh_dialog
    if dialog.pending is None or not dialog.pending.ready(0):
        return False
    chosen = list(dialog.pending.result())
    dialog.pending = None
    if not chosen:
        return False   # cancelled
    dialog.path = chosen[0]
    return load_mesh_into(state, chosen[0])


def gui_open_mesh(state: AppState) -> None:
    """The Build window's "Open mesh..." button, and the path field with its Load button."""
    from imgui_bundle import imgui

    dialog = state.mesh_dialog
    if imgui.button("Open mesh..."):
        open_dialog(state)
    imgui.set_item_tooltip("OBJ, PLY, STL, GLB or OFF, into a BVH")
    imgui.same_line()
    style = imgui.get_style()
    imgui.set_next_item_width(-(imgui.calc_text_size("Load").x + 2 * style.frame_padding.x + style.item_spacing.x))
    entered, dialog.path = imgui.input_text_with_hint("##mesh path", "or type a mesh's path", dialog.path,
                                                      imgui.InputTextFlags_.enter_returns_true)
    imgui.same_line()
    if imgui.button("Load") or entered:
        load_mesh_into(state, dialog.path)
