"""Grading a quiz: a score per kind of question ("box tests 5/6, order 3/4") and overall ("score: R/N")."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:   # (annotations only: the viewer makes a Score without loading the question makers)
    from viz.quiz.questions import Question

#: How the score names each kind of question, in the order it lists them.
KIND_NAMES = {
    "next": "order", "box-hit": "box tests", "shape-hit": "shape tests", "side-first": "sides first",
    "back-part": "back parts", "pruned": "early exits", "closest": "closest hits", "count": "counts",
    "split-or-leaf": "splits", "axis": "axes", "stores": "cell contents",
    "lesson": "the lesson's questions",
}


@dataclass
class Score:
    """The answers given so far: right and asked, per kind of question."""

    right: dict[str, int] = field(default_factory=dict)
    asked: dict[str, int] = field(default_factory=dict)

    def record(self, question: Question, choice: str | None) -> bool:
        """Count an answer (``None``: not answered, counted wrong); True if it is right."""
        ok = choice == question.answer
        self.asked[question.kind] = self.asked.get(question.kind, 0) + 1
        self.right[question.kind] = self.right.get(question.kind, 0) + int(ok)
        return ok

    @property
    def total(self) -> tuple[int, int]:
        """``(right, asked)`` over every kind."""
        return sum(self.right.values()), sum(self.asked.values())

    def by_kind(self) -> str:
        """``"box tests 5/6, order 3/4"``, the kinds in :data:`KIND_NAMES` order ("" when none was asked)."""
        order = list(KIND_NAMES) + sorted(set(self.asked) - set(KIND_NAMES))
        return ", ".join(f"{KIND_NAMES.get(k, k)} {self.right.get(k, 0)}/{self.asked[k]}"
                         for k in order if self.asked.get(k))

    def line(self) -> str:
        """``"score: R/N"``."""
        right, asked = self.total
        return f"score: {right}/{asked}"


def grade(questions: list[Question], replies: list[str | None]) -> Score:
    """The score of ``replies`` (a choice's text or number, or ``None``) to ``questions``, in order;
    questions without a reply count as asked and wrong."""
    score = Score()
    for k, question in enumerate(questions):
        reply = replies[k] if k < len(replies) else None
        score.record(question, question.choice_for(reply) if reply is not None else None)
    return score
