"""Issue 15, family 4: a lesson's mesh path stays inside the lesson's folder
(or a folder named with --mesh-dir); anything else is refused in one line that
does not tell whether the file exists."""

from __future__ import annotations

from pathlib import Path

import pytest

from hardening import LESSON, assert_one_line_error, rayviz
from lessons.loader import LessonError, load_lesson
from lessons.runner import make_scene


TRIANGLE_OBJ = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


@pytest.fixture
def layout(tmp_path: Path) -> Path:
    """``lessons/a/b/`` holds the lesson; ``outside/secret.obj`` is a real mesh outside it."""
    (tmp_path / "lessons" / "a" / "b").mkdir(parents=True)
    (tmp_path / "outside").mkdir()
    (tmp_path / "outside" / "secret.obj").write_text(TRIANGLE_OBJ)
    (tmp_path / "lessons" / "a" / "b" / "own.obj").write_text(TRIANGLE_OBJ)
    return tmp_path


def lesson(layout: Path, mesh: str) -> Path:
    path = layout / "lessons" / "a" / "b" / "lesson.toml"
    path.write_text(LESSON.format(mesh=mesh), encoding="utf-8")
    return path


def refusal(layout: Path, mesh: str) -> str:
    line = assert_one_line_error(rayviz(["trace", lesson(layout, mesh)]), "scene.mesh", "outside the lesson's folder")
    return line.replace(mesh, "MESH")


def test_climbing_out_is_refused_the_same_whether_or_not_the_file_exists(layout: Path) -> None:
    existing = refusal(layout, "../../../outside/secret.obj")
    missing = refusal(layout, "../../../outside/no-such.obj")
    assert existing == missing
    assert "no such" not in existing and "secret" not in existing


def test_absolute_paths_are_refused_the_same_whether_or_not_the_file_exists(layout: Path) -> None:
    existing = refusal(layout, str(layout / "outside" / "secret.obj"))
    missing = refusal(layout, str(layout / "outside" / "missing.obj"))
    assert existing == missing
    assert refusal(layout, "/etc/passwd.obj") == existing


def test_a_symbolic_link_out_of_the_folder_is_refused(layout: Path) -> None:
    (layout / "lessons" / "a" / "b" / "link.obj").symlink_to(layout / "outside" / "secret.obj")
    refusal(layout, "link.obj")


def test_a_path_that_climbs_out_and_back_in_is_read(layout: Path) -> None:
    scene = make_scene(load_lesson(lesson(layout, "../b/own.obj")))
    assert len(scene) == 1


def test_mesh_inside_the_lesson_folder_is_read(layout: Path) -> None:
    result = rayviz(["trace", lesson(layout, "own.obj")])
    assert result.returncode == 0, result.stderr


def test_mesh_dir_allows_another_folder(layout: Path) -> None:
    path = lesson(layout, "../../../outside/secret.obj")
    result = rayviz(["trace", path, "--mesh-dir", layout / "outside"])
    assert result.returncode == 0, result.stderr
    scene = make_scene(load_lesson(path, (layout / "outside",)))
    assert len(scene) == 1


def test_mesh_dir_does_not_allow_a_third_folder(layout: Path) -> None:
    (layout / "third").mkdir()
    path = lesson(layout, "../../../outside/secret.obj")
    assert_one_line_error(rayviz(["trace", path, "--mesh-dir", layout / "third"]), "scene.mesh", "--mesh-dir")


def test_mesh_dir_must_exist(layout: Path) -> None:
    assert_one_line_error(rayviz(["trace", lesson(layout, "own.obj"), "--mesh-dir", layout / "nope"]),
                          "--mesh-dir", "no such folder")


def test_missing_mesh_inside_the_folder_still_says_so(layout: Path) -> None:
    with pytest.raises(LessonError, match="no such mesh file"):
        make_scene(load_lesson(lesson(layout, "gone.obj")))


def test_render_and_export_refuse_it_too(layout: Path, tmp_path: Path) -> None:
    path = lesson(layout, "../../../outside/secret.obj")
    assert_one_line_error(rayviz(["render", path, "--out", tmp_path / "r.png"]), "outside the lesson's folder")
    assert_one_line_error(rayviz(["export", path, "--out", tmp_path / "ex"]), "outside the lesson's folder")
    assert not (tmp_path / "r.png").exists() and not (tmp_path / "ex").exists()
