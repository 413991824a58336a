"""The parts of a question set: a question, what the student has seen when it is asked,
and the error a lesson's own question gets (:mod:`viz.quiz.questions` makes the sets)."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from raycaster.events import Event
from raycaster.structures import Structure
from raycaster.trace import Trace

__all__ = ["Question", "QuizError", "Seen"]


class QuizError(ValueError):
    """A lesson's own question that cannot be asked; ``str(error)`` names the field
    (``field``: its dotted path in the lesson, ``rule``: what is wrong)."""

    def __init__(self, field: str, rule: str) -> None:
        super().__init__(f"{field}: {rule}")
        self.field, self.rule = field, rule


@dataclass(frozen=True)
class Question:
    """One prediction the student makes before a step is shown.

    Attributes
    ----------
    step : int
        The 1-based key step that answers it (as ``rayviz trace`` numbers it);
        it is asked before that step is shown.
    kind : str
        One of :data:`QUESTION_KINDS`, or ``"lesson"`` for a lesson's own question.
    prompt : str
    choices : tuple of str
    answer : str
        One of ``choices``.
    targets : dict
        Choice -> the SVG element id a student can click for it (``"volume-3"``,
        ``"cell-1-0"``, ``"region-left-of-2"``, ``"shape-A"``), where one exists.
    reason : str
        The answering step's narration.
    line : int or None
        The answering step's pseudocode line (1-based).
    tree : dict
        Choice -> the tree diagram's node id (``"node-2"``: structure node 2), where one exists.
    event : int
        The index in ``trace.events`` of the event the question is about (-1: a lesson's own).
    """

    step: int
    kind: str
    prompt: str
    choices: tuple[str, ...]
    answer: str
    targets: dict[str, str] = field(default_factory=dict)
    reason: str = ""
    line: int | None = None
    tree: dict[str, str] = field(default_factory=dict)
    event: int = -1

    def __post_init__(self) -> None:
        if self.answer not in self.choices:
            raise ValueError(f"answer {self.answer!r} is not one of the choices {self.choices}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: ``step``, ``kind``, ``prompt``, ``choices`` (a list), ``answer``,
        ``targets``, ``reason``, ``line``, ``tree``, ``event``."""
        return {"step": self.step, "kind": self.kind, "prompt": self.prompt, "choices": list(self.choices),
                "answer": self.answer, "targets": dict(self.targets), "reason": self.reason, "line": self.line,
                "tree": dict(self.tree), "event": self.event}

    def choice_for(self, reply: str) -> str | None:
        """The choice a student's reply names: its text (case and surrounding spaces ignored),
        else its 1-based number, else an element id of ``targets``/``tree``; ``None`` if none.
        (Where the choices are numbers, as a count's are, a number is the choice's text.)"""
        text = reply.strip()
        folded = text.casefold()
        for choice in self.choices:
            if choice.casefold() == folded:
                return choice
        if text.isdigit() and not self.numeric:
            k = int(text)
            return self.choices[k - 1] if 1 <= k <= len(self.choices) else None
        for ids in (self.targets, self.tree):
            for choice, element in ids.items():
                if element == text:
                    return choice
        squeezed = _squeeze(text)   # "(1,1)" for "cell (1, 1)", "right of 2" for "cell right of 2"
        named = [c for c in self.choices if squeezed and squeezed in (_squeeze(c), _squeeze(c.partition(" ")[2]))]
        return named[0] if len(named) == 1 else None

    @property
    def numeric(self) -> bool:
        """True where the choices are numbers (then a reply's number is a choice's text, not its position)."""
        return all(re.fullmatch(r"-?\d+", c) for c in self.choices)


def _squeeze(text: str) -> str:
    return re.sub(r"\s+", "", text).casefold()


@dataclass(frozen=True)
class Seen:
    """What the student has seen before the answering step, and what is asked about.

    Attributes
    ----------
    structure : Structure
    trace : Trace
    index : int
        The event asked about (index in ``trace.events``).
    step : int
        The key step that shows it.
    shown : Event or None
        The last event shown before that step (``None``: nothing yet).
    """

    structure: Structure
    trace: Trace
    index: int
    step: int
    shown: Event | None

    @property
    def event(self) -> Event:
        return self.trace.events[self.index]

    @property
    def answering(self) -> Event:
        """The key step's own event (its narration and line are the reason)."""
        return self.trace.events[self.trace.key_steps[self.step]]

    def ask(self, kind: str, prompt: str, choices: list[str], answer: str,
            targets: dict[str, str] | None = None, tree: dict[str, str] | None = None) -> Question:
        """A question about this event, answered by its key step."""
        event = self.answering
        reason = event.narration
        if self.event is not event and self.event.narration not in reason:
            reason = f"{self.event.narration}; {reason}"   # a bookkeeping step: its own words first
        keep = set(choices)
        return Question(self.step, kind, prompt, tuple(choices), answer,
                        {c: v for c, v in (targets or {}).items() if c in keep}, reason, event.line,
                        {c: v for c, v in (tree or {}).items() if c in keep}, self.index)
