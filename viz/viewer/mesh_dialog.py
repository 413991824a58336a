"""Open a mesh from the viewer: a file dialog (``imgui_bundle.portable_file_dialogs``) or a typed path.

Plain data here; the operations are :mod:`viz.viewer.actions.mesh`.  The dialog is
non-blocking: :func:`~viz.viewer.actions.mesh.open_dialog` starts it and
:func:`~viz.viewer.actions.mesh.poll_dialog`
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
from typing import Any

from viz.export.render import MESH_SUFFIXES

#: The dialog's filter: a label, then its patterns (as portable-file-dialogs wants them).
FILTERS = [f"Meshes ({' '.join(MESH_SUFFIXES)})", " ".join("*" + suffix for suffix in MESH_SUFFIXES), "All files", "*"]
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


def dialog_available() -> bool:
    """Whether a native file dialog can open here (Windows and macOS always; elsewhere a program is needed)."""
    if sys.platform in ("win32", "darwin"):
        return True
    return any(shutil.which(program) for program in DIALOG_PROGRAMS)
