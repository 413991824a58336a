"""Every lesson loads, runs and meets its expectations; broken lessons fail in one line."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from lessons.expect import check_lesson
from lessons.loader import LessonError, builtin_lessons, find_lesson, lesson_dir, load_lesson
from lessons.runner import run_lesson
from viz.cli import main

BROKEN = Path(__file__).parent / "lessons_broken"
LESSON_IDS = [lesson.id for lesson in builtin_lessons()]


def test_lessons_exist() -> None:
    assert len(LESSON_IDS) >= 3
    assert len(set(LESSON_IDS)) == len(LESSON_IDS)
    for lesson in builtin_lessons():
        assert lesson.path.stem == lesson.id, f"{lesson.path.name} should be named after its id"


@pytest.mark.parametrize("lesson_id", LESSON_IDS)
def test_lesson_meets_expectations(lesson_id: str) -> None:
    lesson = find_lesson(lesson_id)
    run = run_lesson(lesson)
    assert run.queries, f"{lesson_id} has no query"
    assert any(q.spec.expect for q in run.queries) or lesson.spec.moves, f"{lesson_id} checks nothing"
    assert check_lesson(run) == []
    for query in run.queries:
        assert query.trace.events[-1].kind.value == "done"


@pytest.mark.parametrize("lesson_id", LESSON_IDS)
def test_expectations_can_fail(lesson_id: str) -> None:
    """A wrong expectation is reported: the checks are not vacuous."""
    run = run_lesson(find_lesson(lesson_id))
    query = next(q for q in run.queries if q.spec.expect is not None)
    query.spec.expect.hit = "no-such-shape"  # type: ignore[union-attr]
    assert check_lesson(run)


BSP_SLIDES = {
    "bsp-example-1": ["Left of 1 (root) → 2", "Left of 2 → 4", "Right of 4 → Test B",
                      "Missed B. No intersection!"],
    "bsp-example-2": ["Test back (left)", "Test back (right)", "Intersection with C. Done!"],
    "bsp-example-3": ["Test back (left)", "Test back (right)", "Missed C. Recurse!", "Test front (left)",
                      "No back (right). Recurse!", "Test front (left)", "Missed A. Recurse!",
                      "Test front (right)", "No back (right). Recurse!", "Test front (left)",
                      "Intersection with D. Done!"],
}


@pytest.mark.parametrize("lesson_id", sorted(BSP_SLIDES))
def test_bsp_examples_say_what_the_slides_say(lesson_id: str) -> None:
    """The narration comes from the recorded events of a real traversal."""
    run = run_lesson(find_lesson(lesson_id))
    assert run.queries[0].trace.key_narration == BSP_SLIDES[lesson_id]


def test_lesson_by_path_works_like_builtin(tmp_path: Path) -> None:
    source = lesson_dir() / "bsp-example-2.toml"
    copy = tmp_path / "my-lesson.toml"
    shutil.copy(source, copy)
    a, b = run_lesson(find_lesson("bsp-example-2")), run_lesson(find_lesson(str(copy)))
    assert a.queries[0].trace.to_dict() == b.queries[0].trace.to_dict()


EXPECTED_ERRORS = {
    "bad-toml.toml": "invalid TOML",
    "unknown-field.toml": ":4: colour: unknown field 'colour'",
    "wrong-type.toml": ":8: scene.shapes[0].radius:",
    "unknown-shape.toml": ":16: scene.shapes[2].kind: unknown shape 'circl' (expected: segment, circle, polygon)",
    "unknown-structure.toml": ":11: structure.kind: unknown structure 'bvhh'",
    "nan-ray.toml": ":14: queries[0].ray.origin[1]: must be a finite number",
    "missing-mesh.toml": ":6: scene.mesh: no such mesh file",
    "bad-param.toml": "structure.params: unknown parameter 'leafsize'",
    "zero-direction.toml": "queries[0].ray: ray direction is the zero vector",
    "bad-plane.toml": "structure.params.planes[1].parent:",
}


@pytest.mark.parametrize("name", sorted(EXPECTED_ERRORS))
def test_broken_lesson_is_one_line_and_exit_1(name: str, capsys: pytest.CaptureFixture) -> None:
    path = BROKEN / name
    assert main(["trace", str(path)]) == 1
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert str(path) in lines[0] and EXPECTED_ERRORS[name] in lines[0], lines[0]
    assert "Traceback" not in err


def test_every_broken_lesson_is_covered() -> None:
    assert sorted(p.name for p in BROKEN.glob("*.toml")) == sorted(EXPECTED_ERRORS)


def test_missing_lesson(capsys: pytest.CaptureFixture) -> None:
    assert main(["trace", "no-such-lesson"]) == 1
    assert "no such lesson" in capsys.readouterr().err


def test_rayviz_lessons_lists_id_and_title(capsys: pytest.CaptureFixture) -> None:
    assert main(["lessons"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == len(LESSON_IDS)
    assert [line.split()[0] for line in lines] == LESSON_IDS
    assert any(line.startswith("bsp-example-1") and "BSP tree — Example 1: point intersection query" in line
               for line in lines)


def test_rayviz_trace_numbered_and_jsonl(capsys: pytest.CaptureFixture) -> None:
    assert main(["trace", "bsp-example-3"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].strip() == "1. Test back (left)"
    assert lines[10].strip() == "11. Intersection with D. Done!"
    assert main(["trace", "bsp-example-3", "--jsonl"]) == 0
    events = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert events[-1]["kind"] == "done"
    assert [e["narration"] for e in events if e["key"]] == BSP_SLIDES["bsp-example-3"]


def test_load_errors_are_lesson_errors() -> None:
    with pytest.raises(LessonError):
        load_lesson(BROKEN / "unknown-shape.toml")


def test_lessons_ship_in_the_wheel(tmp_path: Path) -> None:
    """A non-editable install finds the lessons: they are inside the wheel."""
    root = Path(__file__).parent.parent
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
                    "-w", str(tmp_path), str(root)], check=True, capture_output=True)
    wheel = next(tmp_path.glob("rayviz-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    for lesson_id in LESSON_IDS:
        assert f"lessons/{lesson_id}.toml" in names


def test_mesh_path_resolves_relative_to_the_lesson(tmp_path: Path) -> None:
    import trimesh

    folder = tmp_path / "course"
    (folder / "meshes").mkdir(parents=True)
    trimesh.creation.icosphere(subdivisions=1).export(folder / "meshes" / "ball.obj")
    lesson_file = folder / "ball.toml"
    lesson_file.write_text(
        'id = "ball"\ntitle = "A ball"\nslides = ["x"]\n\n[scene]\nmesh = "meshes/ball.obj"\n\n'
        '[structure]\nkind = "bvh"\n\n[[queries]]\nray = { origin = [0.0, 0.0, 5.0], direction = [0.0, 0.0, -1.0] }\n'
        '[queries.expect]\nhit = "T0"\n', encoding="utf-8")
    run = run_lesson(find_lesson(str(lesson_file)))
    assert len(run.scene) == 80
    hit = run.queries[0].trace.hit
    assert hit is not None and abs(hit.point[2] - 1.0) < 0.1


def test_broken_mesh_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    (tmp_path / "broken.obj").write_text("v 0 0 0\nf 1 2 3 this is not a mesh\n")
    lesson_file = tmp_path / "broken.toml"
    lesson_file.write_text('id = "broken"\ntitle = "x"\nslides = ["x"]\n[scene]\nmesh = "broken.obj"\n'
                           '[structure]\nkind = "bvh"\n', encoding="utf-8")
    assert main(["trace", str(lesson_file)]) == 1
    err = capsys.readouterr().err
    assert "scene.mesh" in err and len(err.strip().splitlines()) == 1
