"""A traversal's script: its pseudocode lines by label, and its words by step.

Each structure keeps the slide's pseudocode with a label on the lines its
steps stand on, and one table of narration (``WORDS``) keyed by the name of
a step.  A traversal names the step's words and line and passes the step's
fields (``rec.box_test("volume_hit", line="box_test", node=node, span=span)``);
only a recorder that records looks the words and the line up and formats the
words with those fields, so a traversal without one formats nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Sequence

#: A line of labeled pseudocode: its text, or ``(label, text)``.
Line = str | tuple[str, str]
#: A step's words: a template (``str.format`` fields, floats shown by :func:`fmt`),
#: or, for wording that depends on the values, a function of them (keyword
#: arguments; take ``**_`` for the values a function does not need).
Words = str | Callable[..., str]

#: The coordinate axes by index, as narration names them.
AXES = "xyz"


def fmt(x: float) -> str:
    """A number as narration shows it: short, exact for lattice values."""
    if x == float("inf"):
        return "∞"
    return f"{x:.4g}"


def names(scene: Any, indices: Sequence[int], empty: str = "") -> str:
    """The names of the shapes ``indices`` of ``scene``, comma separated (``empty`` if none)."""
    return ", ".join(scene[i].name() for i in indices) or empty


def labeled(lines: Sequence[Line]) -> tuple[tuple[str, ...], dict[str, int]]:
    """Split labeled pseudocode into the text shown and each label's 1-based line.

    Raises
    ------
    ValueError
        If a label is used on two lines.
    """
    text: list[str] = []
    numbers: dict[str, int] = {}
    for number, line in enumerate(lines, start=1):
        if isinstance(line, tuple):
            label, line = line
            if label in numbers:
                raise ValueError(f"pseudocode label {label!r} is on lines {numbers[label]} and {number}")
            numbers[label] = number
        text.append(line)
    return tuple(text), numbers


@dataclass(frozen=True)
class Script:
    """What a recorder needs to narrate one traversal.

    Attributes
    ----------
    pseudocode : tuple of str
        The pseudocode as shown, one string a line (labels stripped).
    lines : dict of str to int
        The pseudocode's labels and the 1-based line each stands on.
    words : mapping of str to Words
        The narration of each step, by the step's name.
    added : frozenset of int
        The 1-based lines that are not on the slide: added to make the code
        complete (the slide's "..." filled in, or code the slides do not give).
    """

    pseudocode: tuple[str, ...] = ()
    lines: Mapping[str, int] = field(default_factory=dict)
    words: Mapping[str, Words] = field(default_factory=dict)
    added: frozenset[int] = frozenset()

    @classmethod
    def of(cls, pseudocode: Sequence[Line], *words: Mapping[str, Words],
           added: Iterable[int] | str = ()) -> "Script":
        """The script of labeled ``pseudocode`` with the ``words`` tables (later ones win).

        ``added`` lists the lines not on the slide (1-based), or is ``"all"``
        for code the slides do not give (every line that is not blank).

        Raises
        ------
        ValueError
            If an added line is not a line of the pseudocode.
        """
        merged: dict[str, Words] = {}
        for table in words:
            merged.update(table)
        text, numbers = labeled(pseudocode)
        if added == "all":
            marked = frozenset(k for k, line in enumerate(text, start=1) if line.strip())
        else:
            marked = frozenset(int(k) for k in added)
            wrong = sorted(k for k in marked if not 1 <= k <= len(text))
            if wrong:
                raise ValueError(f"added line {wrong[0]} is not a line of the {len(text)}-line pseudocode")
        return cls(text, numbers, merged, marked)

    def line(self, label: str | None) -> int | None:
        """The line a label stands on (``None`` for no label)."""
        return None if label is None else self.lines[label]

    def say(self, step: str, values: Mapping[str, Any] | None) -> str:
        """The narration of ``step`` with ``values``."""
        words = self.words[step]
        values = values or {}
        if callable(words):
            return words(**values)
        return words.format(**{k: fmt(v) if isinstance(v, float) else v for k, v in values.items()})
