"""Predict mode in the viewer (P): before a step that answers a question, the student predicts it.

Pure logic, no imgui (the window and the key and click hooks are in
:mod:`viz.viewer.panels_predict`).  The questions are the query's question set
(:func:`viz.quiz.questions.trace_questions`), made again whenever the trace
changes (another query, a ray dragged, another build).  While a question of
the next key step is open, the player does not go on: the picture, counters
and narration stay those of the step before.  An answer (a click on a node,
cell or shape, a click in the tree, a number key, a choice's button) is graded
at once: right, and the step plays; wrong, and the right answer is shown and
picked, with the step's narration and pseudocode line as the reason, and the
step plays.  The presenter's Next (Right/PageDown, a clicker) reveals the
open questions and plays the step: in class the teacher reveals.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from viz.quiz.grade import Score

if TYPE_CHECKING:   # (the questions read the lessons' quiz spec, and pydantic with it: loaded when asked)
    from viz.quiz.questions import Question


@dataclass
class Feedback:
    """What the last answer showed: right or wrong (``None``: revealed), the answer and why."""

    right: bool | None
    text: str
    answer: str = ""
    step: int = 0


@dataclass
class Predict:
    """Predict mode's state: the questions of the trace shown, the answers given, the score.

    Attributes
    ----------
    on : bool
    questions : list of Question
    answers : dict
        Question index -> the choice given (``None``: revealed by the presenter, not scored).
    feedback : Feedback or None
    score : Score
    """

    on: bool = False
    #: The seed typed in the Predict window, and the trace its ray made (to show "seed N" while it is shown).
    seed: int = 1
    seeded_trace: Any = None
    questions: list[Question] = field(default_factory=list)
    answers: dict[int, str | None] = field(default_factory=dict)
    feedback: Feedback | None = None
    score: Score = field(default_factory=Score)
    _trace: Any = None

    def sync(self, structure: Any, trace: Any, off: frozenset[str] = frozenset()) -> None:
        """The questions of ``trace`` (traced in ``structure``), made again when the trace changes;
        kinds in ``off`` (the lesson's ``quiz.off``) are not asked."""
        if trace is self._trace:
            return
        self._trace = trace
        from viz.quiz.questions import trace_questions

        self.questions = [q for q in trace_questions(structure, trace) if q.kind not in off]
        self.restart()

    def restart(self) -> None:
        """Every question open again, the score back to nothing."""
        self.answers, self.feedback, self.score = {}, None, Score()

    def open_question(self, player: Any) -> int | None:
        """The index of the first unanswered question of the step after ``player``'s, if any."""
        if not self.on or not player.key_only:
            return None
        k, n = player.position
        if k >= n:
            return None
        for index, question in enumerate(self.questions):
            if question.step == k + 1 and index not in self.answers:
                return index
        return None

    def question(self, player: Any) -> Question | None:
        index = self.open_question(player)
        return self.questions[index] if index is not None else None

    def answer(self, player: Any, reply: str) -> Feedback | None:
        """Grade ``reply`` (a choice's text or number, or an element id) to the open question;
        the step plays once its questions are answered.  ``None`` if no question is open or the
        reply names no choice."""
        index = self.open_question(player)
        if index is None:
            return None
        question = self.questions[index]
        choice = question.choice_for(reply)
        if choice is None:
            return None
        self.answers[index] = choice
        right = self.score.record(question, choice)
        self.feedback = Feedback(True, "right", question.answer, question.step) if right else \
            Feedback(False, f"wrong: the answer is {question.answer}. Why: {question.reason}{_code(question, player)}",
                     question.answer, question.step)
        self._go_on(player)
        return self.feedback

    def reveal(self, player: Any) -> bool:
        """The presenter's Next with questions open: show their answers and play the step (not scored).
        False if none was open (the Next is an ordinary one)."""
        shown = []
        while (index := self.open_question(player)) is not None:
            self.answers[index] = None
            shown.append(self.questions[index])
        if not shown:
            return False
        last = shown[-1]
        self.feedback = Feedback(None, "; ".join(f"{q.prompt} {q.answer}" for q in shown)
                                 + f". Why: {last.reason}{_code(last, player)}", last.answer, last.step)
        player.next()
        return True

    def hold(self, player: Any) -> None:
        """Playing stops before a step with an open question."""
        if player.playing and self.open_question(player) is not None:
            player.playing = False

    def _go_on(self, player: Any) -> None:
        if self.open_question(player) is None:
            player.next()

    def finished(self, player: Any) -> bool:
        """At the last step with every question dealt with."""
        k, n = player.position
        return self.on and k >= n and all(i in self.answers for i in range(len(self.questions)))

    def summary(self) -> str:
        """``"box tests 5/6, order 3/4 -- score: 8/10"`` (the revealed questions not counted)."""
        kinds = self.score.by_kind()
        return f"{kinds} -- {self.score.line()}" if kinds else self.score.line()


def _code(question: Question, player: Any) -> str:
    lines = player.trace.pseudocode
    if question.line is not None and 1 <= question.line <= len(lines):
        return f" (pseudocode line {question.line}: {lines[question.line - 1].strip()})"
    return ""


def node_of(question: Question, choice: str) -> int | None:
    """The structure node a choice stands for (its tree id ``node-N``), if any."""
    element = question.tree.get(choice, "")
    return int(element.removeprefix("node-")) if element.startswith("node-") else None
