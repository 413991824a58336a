"""A query's quiz settings (``[queries.quiz]``): switch kinds of generated
question off, or add the lesson's own questions.

The questions themselves are made from the query's trace (:mod:`viz.quiz.questions`);
a lesson needs none of this to be a quiz.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

#: The kinds of generated question, as ``off`` names them.
QUESTION_KINDS = ("next", "box-hit", "shape-hit", "side-first", "back-part", "pruned", "closest", "count",
                  "split-or-leaf", "axis", "stores")

QuestionKind = Literal["next", "box-hit", "shape-hit", "side-first", "back-part", "pruned", "closest", "count",
                       "split-or-leaf", "axis", "stores"]


class OwnQuestion(BaseModel):
    """A question the lesson asks itself, before key step ``step`` (1-based, as ``rayviz trace`` numbers it)."""

    model_config = ConfigDict(extra="forbid")

    step: Annotated[int, Field(ge=1)]
    prompt: Annotated[str, Field(min_length=1, max_length=500)]
    choices: Annotated[list[Annotated[str, Field(min_length=1, max_length=200)]], Field(min_length=2, max_length=8)]
    answer: str
    #: Why (default: the step's narration).
    reason: str | None = None

    @model_validator(mode="after")
    def _answer_is_a_choice(self) -> "OwnQuestion":
        if len(set(self.choices)) != len(self.choices):
            raise ValueError("choices must be different from each other")
        if self.answer not in self.choices:
            raise ValueError(f"answer {self.answer!r} is not one of the choices")
        return self


class QuizSpec(BaseModel):
    """``off``: kinds of generated question not asked; ``questions``: the lesson's own."""

    model_config = ConfigDict(extra="forbid")

    off: list[QuestionKind] = Field(default_factory=list)
    questions: list[OwnQuestion] = Field(default_factory=list)
