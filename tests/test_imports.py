"""The model never pulls in the view: importing raycaster loads no OpenGL or GUI module."""

import subprocess
import sys


def test_import_raycaster_loads_no_opengl() -> None:
    code = ("import sys, raycaster, raycaster.structures, lessons.runner; "
            "bad = [m for m in sys.modules if m.split('.')[0] in "
            "('moderngl', 'glfw', 'imgui_bundle', 'OpenGL', 'pyglet', 'viz')]; print(bad)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
