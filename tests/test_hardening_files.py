"""Issue 15, family 2 (the file side): no file makes rayviz read, decompress or
parse without bound.  Each bomb runs the CLI under a memory and time limit."""

from __future__ import annotations

import bz2
import gzip
import lzma
import os
import struct
from pathlib import Path

import pytest

from hardening import LESSON, assert_one_line_error, rayviz, snapshot
from lessons.loader import MAX_LESSON_BYTES, MAX_LESSON_DEPTH, LessonError, load_lesson
from raycaster import meshes
from raycaster.files import read_bytes


TRIANGLE_OBJ = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


def lesson_over(folder: Path, mesh: str) -> Path:
    path = folder / "lesson.toml"
    path.write_text(LESSON.format(mesh=mesh), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def bombs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Small compressed files that expand far past the mesh limit."""
    folder = tmp_path_factory.mktemp("bombs")
    zeros = b"\0" * (meshes.MAX_MESH_BYTES + 4096)
    (folder / "bomb.obj.bz2").write_bytes(bz2.compress(zeros, 9))
    (folder / "bomb.obj.gz").write_bytes(gzip.compress(zeros, 9))
    (folder / "bomb.obj.xz").write_bytes(lzma.compress(zeros))
    return folder


@pytest.mark.parametrize("name", ["bomb.obj.bz2", "bomb.obj.gz", "bomb.obj.xz"])
def test_decompression_bomb_is_refused_under_a_memory_limit(bombs: Path, name: str) -> None:
    assert (bombs / name).stat().st_size < 200_000       # small on disk ...
    before = snapshot(bombs)
    line = assert_one_line_error(rayviz(["render", bombs / name, "--out", bombs / "out.png", "--size", "8x8"]),
                                 name, f"{meshes.MAX_MESH_BYTES:,} bytes after decompression")
    assert "mesh" in line
    assert snapshot(bombs) == before


def test_decompression_bomb_in_a_lesson(bombs: Path, tmp_path: Path) -> None:
    (tmp_path / "bomb.obj.bz2").write_bytes((bombs / "bomb.obj.bz2").read_bytes())
    lesson = lesson_over(tmp_path, "bomb.obj.bz2")
    assert_one_line_error(rayviz(["trace", lesson]), "scene.mesh", "limit")


def test_a_compressed_mesh_within_the_limits_is_read(tmp_path: Path) -> None:
    (tmp_path / "t.obj.bz2").write_bytes(bz2.compress(TRIANGLE_OBJ))
    (tmp_path / "t.obj.gz").write_bytes(gzip.compress(TRIANGLE_OBJ))
    assert len(meshes.load_scene(tmp_path / "t.obj.bz2")) == 1
    assert len(meshes.load_scene(tmp_path / "t.obj.gz")) == 1


def test_truncated_compressed_mesh_is_one_line(tmp_path: Path) -> None:
    (tmp_path / "cut.obj.bz2").write_bytes(bz2.compress(TRIANGLE_OBJ * 100)[:-20])
    assert_one_line_error(rayviz(["render", tmp_path / "cut.obj.bz2", "--out", tmp_path / "o.png"]),
                          "corrupt bz2 data")
    assert snapshot(tmp_path).keys() == {"cut.obj.bz2"}


def test_dev_zero_as_a_lesson_is_refused_at_once() -> None:
    assert_one_line_error(rayviz(["trace", "/dev/zero"], timeout=30), "/dev/zero", "not a regular file")


def test_dev_zero_as_a_mesh_is_refused_at_once(tmp_path: Path) -> None:
    (tmp_path / "zero.obj").symlink_to("/dev/zero")
    assert_one_line_error(rayviz(["render", tmp_path / "zero.obj", "--out", tmp_path / "o.png"], timeout=30),
                          "not a regular file")


def test_named_pipe_as_a_lesson_does_not_hang(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "pipe.toml")
    assert_one_line_error(rayviz(["trace", tmp_path / "pipe.toml"], timeout=30), "not a regular file")


def test_named_pipe_as_a_lessons_mesh_does_not_hang(tmp_path: Path) -> None:
    os.mkfifo(tmp_path / "pipe.obj")
    assert_one_line_error(rayviz(["trace", lesson_over(tmp_path, "pipe.obj")], timeout=30),
                          "scene.mesh", "not a regular file")


def test_a_folder_as_a_lesson(tmp_path: Path) -> None:
    (tmp_path / "folder.toml").mkdir()
    assert_one_line_error(rayviz(["trace", tmp_path / "folder.toml"]), "is a folder")


def test_lesson_file_over_the_size_limit(tmp_path: Path) -> None:
    path = tmp_path / "big.toml"
    path.write_text(LESSON.format(mesh="x.obj") + "# padding\n" * (MAX_LESSON_BYTES // 10 + 1))
    assert_one_line_error(rayviz(["trace", path]), "lesson file", f"{MAX_LESSON_BYTES:,} bytes")
    with pytest.raises(LessonError, match="limit"):
        load_lesson(path)


def test_binary_stl_claiming_too_many_triangles_is_refused_before_parsing(tmp_path: Path) -> None:
    path = tmp_path / "liar.stl"
    path.write_bytes(b"\0" * 80 + struct.pack("<I", 3_000_000_000) + b"\0" * 50)
    assert_one_line_error(rayviz(["render", path, "--out", tmp_path / "o.png"]),
                          "triangles is over the limit", f"{meshes.MAX_MESH_TRIANGLES:,}")


def test_obj_with_too_many_triangles_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(meshes, "MAX_MESH_TRIANGLES", 5)
    path = tmp_path / "many.obj"
    path.write_bytes(b"v 0 0 0\nv 1 0 0\nv 0 1 0\n" + b"f 1 2 3\n" * 6)
    with pytest.raises(ValueError, match="6 triangles is over the limit of 5"):
        meshes.load_scene(path)


def test_mesh_file_over_the_byte_limit(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(meshes, "MAX_MESH_BYTES", 10)
    (tmp_path / "t.obj").write_bytes(TRIANGLE_OBJ)
    with pytest.raises(ValueError, match="larger than the limit of 10 bytes"):
        meshes.load_scene(tmp_path / "t.obj")


@pytest.mark.parametrize("depth", [MAX_LESSON_DEPTH + 1, 200, 100_000])
def test_deep_nesting_in_a_lesson_is_one_line(tmp_path: Path, depth: int) -> None:
    path = tmp_path / "deep.toml"
    path.write_text(LESSON.format(mesh="x.obj") + "[structure.params]\nx = " + "[" * depth + "]" * depth + "\n")
    line = assert_one_line_error(rayviz(["trace", path]), "deep.toml", "nested")
    assert str(MAX_LESSON_DEPTH) in line


def test_read_bytes_refuses_what_is_not_a_regular_file(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="not a regular file"):
        read_bytes(Path("/dev/null"), 10)
    with pytest.raises(ValueError, match="is a folder"):
        read_bytes(tmp_path, 10)
    with pytest.raises(FileNotFoundError):
        read_bytes(tmp_path / "missing", 10)
