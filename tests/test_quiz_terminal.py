"""``rayviz quiz`` driven through stdin: right, wrong, garbage, end of input; the key as JSON; bad input."""

from __future__ import annotations

import io
import json
import subprocess
import sys

import pytest

from lessons.loader import find_lesson
from lessons.runner import run_lesson
from viz.cli import main
from viz.quiz.questions import questions_for


def quiz(capsys: pytest.CaptureFixture, monkeypatch: pytest.MonkeyPatch, argv: list[str], stdin: str) -> tuple[int, str, str]:
    monkeypatch.setattr(sys, "stdin", io.StringIO(stdin))
    code = main(["quiz", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def key(lesson: str, *more: str) -> list[dict]:
    """The key as the command prints it (in a process of its own: what a teacher runs)."""
    out = subprocess.run([sys.executable, "-m", "viz.cli", "quiz", lesson, "--key", "--json", *more],
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out)


def test_the_key_is_a_json_list_of_questions() -> None:
    rows = key("bvh-ordering")
    run = run_lesson(find_lesson("bvh-ordering"))
    expected = questions_for(run.queries[0])
    assert len(rows) == len(expected) > 0
    for row, q in zip(rows, expected):
        assert {"step", "kind", "prompt", "choices", "answer"} <= set(row)
        assert isinstance(row["choices"], list) and row["answer"] in row["choices"]
        assert row["step"] == q.step and row["answer"] == q.answer and row["query"] == 1


def test_answering_with_the_key_gives_full_marks(capsys, monkeypatch) -> None:
    rows = key("kd-tree")
    code, out, _ = quiz(capsys, monkeypatch, ["kd-tree"], "".join(r["answer"] + "\n" for r in rows))
    assert code == 0
    assert out.rstrip().splitlines()[-1] == f"score: {len(rows)}/{len(rows)}"
    assert out.count("  => right") == len(rows) and "wrong" not in out
    # the steps play as `rayviz trace` numbers them, the last one the answer
    assert "16. Intersection with B. Done!" in out


def test_right_wrong_garbage_and_the_end_of_input(capsys, monkeypatch) -> None:
    rows = key("bvh-ordering")
    first, second = rows[0], rows[1]
    wrong = next(c for c in second["choices"] if c != second["answer"])
    number = str(first["choices"].index(first["answer"]) + 1)
    code, out, err = quiz(capsys, monkeypatch, ["bvh-ordering"], f"{number}\nblue\n\n99\n{wrong}\n")
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert "  => right" in lines
    assert out.count("is not one of the choices") == 3          # blue, the empty line, 99: asked again
    assert f"wrong: the answer is {second['answer']!r}. Why: {second['reason']}" in out
    assert f"(pseudocode line {second['line']}:" in out            # the reason's line of pseudocode
    assert " 3. Test volume 2: hit, t from 2 to 3" in lines        # the step plays after the answer
    assert lines[-1] == "score: 1/2" and "box tests 1/2" in lines  # the third was asked, never answered: not counted
    assert "Traceback" not in out + err


def test_end_of_input_at_once_is_score_zero(capsys, monkeypatch) -> None:
    code, out, _ = quiz(capsys, monkeypatch, ["bsp-example-3"], "")
    assert code == 0 and out.splitlines()[-1] == "score: 0/0"


def test_not_text_is_asked_again(capsys, monkeypatch) -> None:
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(b"\xff\xfe\n1\n"), encoding="utf-8"))
    code = main(["quiz", "naive-loop"])
    out = capsys.readouterr().out
    assert code == 0 and "is not one of the choices" in out and out.splitlines()[-1].startswith("score: ")


def test_the_seed_is_printed_and_the_quiz_graded_by_its_own_trace(capsys, monkeypatch) -> None:
    rows = key("bvh-ordering", "--seed", "7")
    assert rows and all(r["seed"] == 7 for r in rows)
    assert rows != key("bvh-ordering")
    code, out, _ = quiz(capsys, monkeypatch, ["bvh-ordering", "--seed", "7"], "".join(r["answer"] + "\n" for r in rows))
    assert code == 0 and "seed: 7" in out and "--seed 7" in out
    assert out.splitlines()[-1] == f"score: {len(rows)}/{len(rows)}"


@pytest.mark.parametrize("argv,words", [
    (["no-such-lesson"], "no such lesson"),
    (["bvh-ordering", "--query", "2"], "--query: lesson bvh-ordering has queries 1 to 1"),
    (["bvh-ordering", "--seed", "-3"], "--seed: must be a whole number"),
    (["bvh-ordering", "--seed", "4294967296"], "--seed: must be a whole number"),
    (["bvh-ordering", "--seed", "seven"], "--seed: invalid int value"),
    (["bvh-ordering", "--json"], "--json: prints the key"),
])
def test_bad_input_is_one_line_and_exit_1(argv: list[str], words: str, capsys, monkeypatch) -> None:
    monkeypatch.setattr(sys, "stdin", io.StringIO(""))
    try:
        code = main(["quiz", *argv])
    except SystemExit as stop:   # argparse's own errors
        code = stop.code
    out, err = capsys.readouterr()
    assert code == 1
    assert out == "" and len(err.strip().splitlines()) == 1 and words in err


def test_picture_writes_the_setup_frame_to_predict_from(tmp_path, capsys, monkeypatch) -> None:
    from PIL import Image

    code, out, _ = quiz(capsys, monkeypatch, ["uniform-grid", "--query", "2", "--seed", "3", "--picture",
                                              str(tmp_path)], "")
    frame = tmp_path / "uniform-grid-q2-000.png"
    assert code == 0 and f"the picture of query 2: {frame}" in out
    assert Image.open(frame).size == (1920, 1080)
    assert "rayviz quiz uniform-grid --query 2 --seed 3 gives this exercise again" in out
    code, out, err = quiz(capsys, monkeypatch, ["uniform-grid", "--query", "2", "--picture", str(tmp_path)], "")
    assert code == 1 and "already exists" in err and len(err.strip().splitlines()) == 1   # never overwritten
