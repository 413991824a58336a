"""Every lesson loads, runs and meets its expectations; broken lessons fail in one line."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from typing import Callable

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
    """One numbering: the setup frame is step 0, the slide's steps 1, 2, ... in
    ``trace``, ``trace --jsonl`` (``step``: the event's index, ``key_step``: the
    number ``trace`` gives it) and ``export``."""
    assert main(["trace", "bsp-example-3"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].strip() == "0. The scene and its BSP tree, before any test"
    assert lines[1].strip() == "1. Test back (left)"
    assert lines[11].strip() == "11. Intersection with D. Done!"
    assert main(["trace", "bsp-example-3", "--jsonl"]) == 0
    events = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert events[0]["kind"] == "setup" and events[0]["step"] == 0 and events[0]["key_step"] == 0
    assert [e["step"] for e in events] == list(range(len(events)))
    assert events[-1]["kind"] == "done" and events[-1]["key_step"] == 11
    assert [e["narration"] for e in events if e["key"] and e["kind"] != "setup"] == BSP_SLIDES["bsp-example-3"]
    numbered = {e["key_step"]: e["narration"] for e in events if e["key"]}
    assert all(line.split(". ", 1) == [str(k), numbered[k]] for k, line in
               ((int(line.split(".")[0]), line.strip()) for line in lines[:12]))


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


def test_rayviz_lessons_long_shows_slides_and_summary(capsys: pytest.CaptureFixture) -> None:
    assert main(["lessons", "--long"]) == 0
    out = capsys.readouterr().out
    for lesson in builtin_lessons():
        for slide in lesson.spec.slides:
            assert f"slide: {slide}" in out
        assert lesson.spec.summary.split()[0] in out
    assert "Discard groups of primitives" in out


@pytest.mark.parametrize("lesson_id", LESSON_IDS)
def test_every_query_opens_with_a_setup_frame(lesson_id: str) -> None:
    """Step 0: the scene and the structure, nothing tested, no line; not in the key narration."""
    for query in run_lesson(find_lesson(lesson_id)).queries:
        first = query.trace.events[0]
        assert first.kind.value == "setup" and first.step == 0 and first.key and first.line is None
        assert not (first.visited or first.tested or first.cells or first.box_hits or first.pending)
        assert first.best is None and first.narration.startswith("The scene")
        assert first.narration not in query.trace.key_narration
        assert all(e.kind.value != "setup" for e in query.trace.events[1:])
        assert query.trace.counters == type(query.trace.counters).of_events(query.trace.events[1:])


def _copy(tmp_path: Path, lesson_id: str, edit: Callable[[str], str]) -> Path:
    text = (lesson_dir() / f"{lesson_id}.toml").read_text(encoding="utf-8")
    path = tmp_path / f"{lesson_id}.toml"
    path.write_text(edit(text), encoding="utf-8")
    return path


def test_a_section_past_the_end_is_clamped_with_a_warning(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """A copied lesson whose ray moved still runs: the section starts at the last step."""
    path = _copy(tmp_path, "bvh-rejection", lambda t: t.replace("step = 13", "step = 99"))
    run = run_lesson(load_lesson(path))
    steps = len(run.queries[0].trace.key_narration)
    assert run.lesson.spec.sections[-1].step == steps
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"warning: {path}:") and "sections[2].step" in err[0]
    assert main(["trace", str(path)]) == 0


def test_a_caption_before_its_evidence_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    """No spoilers: the conclusion of bvh-rejection may not show before D, E, F are tested
    and volume 4 is missed."""
    path = _copy(tmp_path, "bvh-rejection", lambda t: t.replace("step = 13", "step = 6"))
    with pytest.raises(LessonError) as error:
        run_lesson(load_lesson(path))
    message = str(error.value)
    assert message.startswith(f"{path}:") and "sections[2].step" in message and "\n" not in message
    assert "happens at step" in message
    assert main(["trace", str(path)]) == 1
    assert "sections[2].step" in capsys.readouterr().err


@pytest.mark.parametrize("phrase, words", [("tasted D", "cannot read"), ("tested Q", "never happens"),
                                           ("pruned volume 9", "never happens")])
def test_bad_evidence_is_one_line_naming_the_field(tmp_path: Path, phrase: str, words: str) -> None:
    path = _copy(tmp_path, "bvh-rejection", lambda t: t.replace('evidence = ["', f'evidence = ["{phrase}", "'))
    with pytest.raises(LessonError) as error:
        run_lesson(load_lesson(path))
    assert "sections[1].evidence[0]" in str(error.value) and words in str(error.value)


@pytest.mark.parametrize("lesson_id", LESSON_IDS)
def test_declared_evidence_comes_no_later_than_its_section(lesson_id: str) -> None:
    from lessons.evidence import evidence_step

    run = run_lesson(find_lesson(lesson_id))
    for section in run.lesson.spec.sections:
        query = run.queries[section.query - 1]
        for phrase in section.evidence:
            assert evidence_step(phrase, query.trace, query.structure_of(run)) <= section.step


def test_spoiler_lessons_declare_their_evidence() -> None:
    """The conclusions of bvh-rejection and bvh-ordering start where their evidence is."""
    for lesson_id, at in (("bvh-rejection", 13), ("bvh-ordering", 10)):
        lesson = find_lesson(lesson_id)
        conclusion = lesson.spec.sections[-1]
        assert conclusion.evidence and conclusion.step >= at


def test_export_numbers_the_setup_frame_0(tmp_path: Path) -> None:
    """``export --steps 0`` is the setup frame, file ``...-000``; ``--steps 1`` the first slide step."""
    from raycaster.events import EventKind
    from viz.export.frames import lesson_frames, targets

    run = run_lesson(find_lesson("bsp-example-3"))
    frames = lesson_frames(run)
    assert [f.number for f in frames] == list(range(12))
    assert list(targets(frames[:2], "png")) == ["bsp-example-3-000.png", "bsp-example-3-001.png"]
    first = lesson_frames(run, steps="0")[0].drawlist
    assert first.counter == "setup" and first.narration.startswith("The scene and its BSP tree")
    assert run.queries[0].trace.events[first.step].kind is EventKind.SETUP
    one = lesson_frames(run, steps="1")[0].drawlist
    assert one.narration == "Test back (left)" and one.counter == "step 1 / 11"
    every = lesson_frames(run, all_steps=True)
    assert [f.number for f in every] == list(range(len(run.queries[0].trace.events)))
