"""Issue 15, family 6: text and dependencies -- encodings, byte-order marks,
terminal control characters, warnings, long lists, a camera that sees nothing."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hardening import ROOT, assert_one_line_error, rayviz, snapshot
from lessons.loader import LessonError, load_lesson
from raycaster import meshes

NAIVE = (ROOT / "lessons" / "naive-loop.toml").read_text(encoding="utf-8")
TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\n# caf\u00e9 cr\u00e8me\nf 1 2 3\n"


def shapes_lesson(labels: list[str], params: str = "", ray: str = "[1.0, 0.0]", coords: float = 1.0) -> str:
    lines = ['id = "text"', 'title = "Text"', 'slides = ["x"]', ""]
    for k, label in enumerate(labels):
        lines += ["[[scene.shapes]]", 'kind = "segment"', f"label = {json.dumps(label)}",
                  f"a = [{(k + 2) * coords}, -1.0]", f"b = [{(k + 2) * coords}, 1.0]", ""]
    lines += ["[structure]", 'kind = "bvh"', params, "", "[[queries]]",
              f"ray = {{ origin = [0.0, 0.0], direction = {ray} }}", ""]
    return "\n".join(lines)


@pytest.mark.parametrize("encoding", ["latin-1", "utf-16", "utf-8-sig", "cp1252"])
def test_mesh_text_in_other_encodings_is_read(tmp_path: Path, encoding: str) -> None:
    path = tmp_path / "tri.obj"
    path.write_bytes(TRIANGLE.encode(encoding))
    assert len(meshes.load_scene(path)) == 1
    result = rayviz(["render", path, "--out", tmp_path / "o.png", "--size", "4x4"])
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("name,data", [
    ("garbage.stl", bytes(range(256)) * 4),
    ("garbage.obj", bytes(range(256)) * 4),
    ("garbage.ply", b"ply\n" + bytes(range(256)) * 4),
    ("empty.off", b""),
])
def test_garbage_mesh_is_one_line_without_a_missing_module(tmp_path: Path, name: str, data: bytes) -> None:
    (tmp_path / name).write_bytes(data)
    line = assert_one_line_error(rayviz(["render", tmp_path / name, "--out", tmp_path / "o.png"]), name)
    assert "No module named" not in line
    assert snapshot(tmp_path).keys() == {name}


@pytest.mark.parametrize("ray,coords", [("[1e308, 1e308]", 1.0), ("[1.0, 0.0]", 1e300), ("[1e-300, 1.0]", 1.0)])
def test_no_python_warning_next_to_the_result(tmp_path: Path, ray: str, coords: float) -> None:
    path = tmp_path / "lesson.toml"
    path.write_text(shapes_lesson(["A", "B"], ray=ray, coords=coords))
    result = rayviz(["trace", path])
    assert "Warning" not in result.stderr, result.stderr
    assert "Traceback" not in result.stderr, result.stderr
    assert len(result.stderr.splitlines()) <= 1


def test_control_characters_in_a_label_are_escaped_when_printed(tmp_path: Path) -> None:
    path = tmp_path / "lesson.toml"
    path.write_text(shapes_lesson(["A\u001b[2J\u001b]0;owned\u0007", "B\u009b"]))
    result = rayviz(["trace", path])
    assert result.returncode == 0, result.stderr
    assert "\x1b" not in result.stdout and "\x07" not in result.stdout and "\x9b" not in result.stdout
    assert "\\x1b[2J" in result.stdout


def test_control_characters_in_an_error_are_escaped(tmp_path: Path) -> None:
    path = tmp_path / "lesson.toml"
    path.write_text(shapes_lesson(["A", "B"], params='params = { groups = [["A", "B", "\\u001b[2J"]] }'))
    line = assert_one_line_error(rayviz(["trace", path]), "\\x1b[2J")
    assert "\x1b" not in line


def test_a_utf8_byte_order_mark_is_accepted(tmp_path: Path) -> None:
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + NAIVE.replace('id = "naive-loop"', 'id = "bom"').encode("utf-8"))
    assert load_lesson(path).id == "bom"
    result = rayviz(["trace", path])
    assert result.returncode == 0, result.stderr


def test_a_lesson_that_is_not_utf8_is_one_line(tmp_path: Path) -> None:
    path = tmp_path / "latin.toml"
    path.write_bytes(NAIVE.encode("latin-1", errors="replace"))
    assert_one_line_error(rayviz(["trace", path]), "latin.toml:", "not UTF-8")


def test_a_long_list_of_missing_shapes_is_capped(tmp_path: Path) -> None:
    labels = [f"S{k}" for k in range(1000)]
    path = tmp_path / "many.toml"
    path.write_text(shapes_lesson(labels, params='params = { groups = [["S0"]] }'))
    line = assert_one_line_error(rayviz(["trace", path], timeout=300), "S1, S2", "... and 989 more")
    assert len(line) < 400


@pytest.mark.parametrize("camera,field", [
    ("eye = [1.0, 2.0, 3.0]\ntarget = [1.0, 2.0, 3.0]", "camera.target"),
    ("eye = [0.0, 5.0, 0.0]\ntarget = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]", "camera"),
])
def test_a_camera_that_sees_nothing_is_refused(tmp_path: Path, camera: str, field: str) -> None:
    text = (ROOT / "lessons" / "bvh-3d.toml").read_text(encoding="utf-8")
    start = text.index("[camera]")
    end = text.index("\n[", start + 1)
    path = tmp_path / "cam.toml"
    path.write_text(text[:start] + "[camera]\n" + camera + "\n" + text[end:])
    with pytest.raises(LessonError, match=field):
        load_lesson(path)
    out = tmp_path / "frames"
    assert_one_line_error(rayviz(["export", path, "--out", out, "--size", "64x64"]), field)
    assert not out.exists()
