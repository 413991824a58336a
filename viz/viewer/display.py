"""Whether a window can be opened here, and the one line to print when it cannot.

Kept apart from :mod:`viz.viewer.app` so that asking does not import imgui-bundle.
"""

from __future__ import annotations

import os

NO_DISPLAY = ("rayviz: no display (DISPLAY and WAYLAND_DISPLAY are unset); "
              "use `rayviz export LESSON --out DIR` to write the frames instead")


def has_display() -> bool:
    """True when a window can be opened (an X11 or a Wayland display is set)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def window_error() -> str | None:
    """Why GLFW cannot open a window on this display (one line), or ``None`` when it can."""
    try:
        import imgui_bundle  # noqa: F401  (points the glfw package at the bundled libglfw)
        import glfw

        glfw.ERROR_REPORTING = "ignore"
        if not glfw.init():
            where = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
            return f"rayviz: cannot open a window on display {where!r} (GLFW cannot initialise)"
        glfw.terminate()
    except Exception as error:  # no glfw library: say so in one line
        return f"rayviz: cannot open a window: {error}"
    return None
