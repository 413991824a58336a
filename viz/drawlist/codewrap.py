"""Pseudocode that fits its panel: as large as fits, wrapped with a hanging indent, never cut.

:func:`code_fit` picks the size and rows the pseudocode panel draws
(:mod:`viz.slide.code`); :func:`code_height` is what the slide's layout
(:mod:`viz.drawlist.layout`) measures to decide where the code goes.
"""

from __future__ import annotations

import re
from typing import Sequence

from viz.drawlist import style
from viz.drawlist.glyphs import measure

BoxPx = tuple[float, float, float, float]

#: The line height of code, in font sizes; and of the note under it.
CODE_LINE = 1.12
NOTE_LINE = 1.22

#: The note under code with added lines, and the bar that marks them.
ADDED_MARK = "▎"
ADDED_NOTE = f"Lines marked {ADDED_MARK} are not on the slide: added to make the code complete."
ALL_ADDED_NOTE = f"{ADDED_MARK} The slides do not give this code: added to make the walk complete."


def code_note(lines: Sequence[str], added: frozenset[int]) -> str:
    """The sentence under the code: which lines are not the slide's own ("" when all are)."""
    if not added:
        return ""
    every = all(k in added for k, line in enumerate(lines, 1) if line.strip())
    return ALL_ADDED_NOTE if every else ADDED_NOTE


def note_rows(note: str, width: float, u: float) -> list[str]:
    """The note broken into at most a few rows ``width`` wide at ``SMALL_SIZE``."""
    size = style.SMALL_SIZE * u
    rows: list[str] = []
    for word in note.split():
        trial = f"{rows[-1]} {word}" if rows else word
        if rows and measure(trial, size) <= width:
            rows[-1] = trial
        else:
            rows.append(word)
    return rows


def wrap_code(lines: Sequence[str], size: float, width: float) -> list[tuple[int, str]]:
    """Pseudocode as rows no wider than ``width`` at monospace ``size``: ``(1-based line, text)``.

    A line too wide first closes up the spaces that align its trailing
    ``//`` comment; still too wide, it breaks at its last space that fits (or
    mid-word if none does) and the rest continues on the next row with a
    hanging indent (the line's own indent and four spaces).  Nothing is cut.
    """
    char = measure("M" * 10, size, mono=True) / 10
    fits = max(int(width / max(char, 1e-9)), 8)
    rows: list[tuple[int, str]] = []
    for number, line in enumerate(lines, start=1):
        text = line.rstrip()
        if len(text) > fits:
            text = re.sub(r"(\S) {3,}//", r"\1  //", text)
        hang = " " * min(len(text) - len(text.lstrip()) + 4, fits // 2)
        first = True
        while len(text) > fits:
            cut = _break_at(text, fits, len(hang) + 1 if not first else len(text) - len(text.lstrip()) + 1)
            rows.append((number, text[:cut].rstrip()))
            text, first = hang + text[cut:].lstrip(), False
        rows.append((number, text))
    return rows


def _break_at(text: str, fits: int, start: int) -> int:
    """Where to break ``text`` so its first row holds at most ``fits`` letters: before a trailing
    ``//`` comment, else at the last space that leaves more than a few letters to the next row."""
    comment = text.find("  //", start)
    if 0 < comment <= fits:
        return comment
    cut = text.rfind(" ", start, fits + 1)
    while cut > start and len(text) - cut < 8:
        cut = text.rfind(" ", start, cut)
    return cut if cut > start else fits


def code_fit(lines: Sequence[str], box: BoxPx, u: float, note: str = "") -> tuple[float, list[tuple[int, str]]]:
    """The size and rows at which ``lines`` fill ``box`` with the note under them.

    The code is as large as fits, up to ``CODE_SIZE``: it shrinks first so that
    no line wraps, down to ``MIN_TEXT`` (at 1080p); below that, lines wrap
    with a hanging indent.  Code still too long at the least size keeps that
    size: the panel shows a window of its rows (:func:`code_window`).
    """
    x0, y0, x1, y1 = box
    width, height = code_room(box, u, note)
    char = measure("M" * 10, 1.0 * 100, mono=True) / 1000   # a monospace letter's width per pixel of size
    widest = max((len(line.rstrip()) for line in lines), default=1) or 1
    size = min(style.CODE_SIZE * u, height / max(len(lines) * CODE_LINE, 1.0), width / (widest * char))
    size = max(size, style.MIN_TEXT * u)
    floor = style.MIN_TEXT * u
    while True:
        rows = wrap_code(lines, size, width)
        if len(rows) * CODE_LINE * size <= height or size <= floor:
            return size, rows
        size = max(size * 0.96, floor)


def code_room(box: BoxPx, u: float, note: str = "") -> tuple[float, float]:
    """The width and height the code's rows have in a panel ``box``: less the padding, the added-line bar and the note."""
    pad = style.SMALL_SIZE * u * 0.6
    return (box[2] - box[0] - 2 * pad - 0.6 * style.SMALL_SIZE * u,
            box[3] - box[1] - note_height(note, box[2] - box[0] - 2 * pad, u) - 2 * pad)


def code_height(lines: Sequence[str], width: float, u: float, size: float = style.MIN_TEXT, note: str = "") -> float:
    """The height a code panel ``width`` wide needs to show ``lines`` and ``note`` at ``size`` (1080p pixels)."""
    pad = style.SMALL_SIZE * u * 0.6
    room, _ = code_room((0.0, 0.0, width, 0.0), u, note)
    rows = wrap_code(lines, size * u, room)
    return len(rows) * CODE_LINE * size * u + note_height(note, width - 2 * pad, u) + 2 * pad + 1.0


def note_height(note: str, width: float, u: float) -> float:
    """The room under the code for its note, ``width`` wide (nothing without one)."""
    rows = len(note_rows(note, width, u))
    return (rows * NOTE_LINE + 0.3) * style.SMALL_SIZE * u if rows else 0.0


def code_window(rows: list[tuple[int, str]], capacity: int, current: int | None) -> tuple[int, int]:
    """The rows ``[first, last)`` a panel of ``capacity`` rows shows: all of them if they fit; else a
    window of whole lines round the current line, leaving a row above and/or below for "⋮ n lines"."""
    if len(rows) <= capacity:
        return 0, len(rows)
    mine = [k for k, (number, _) in enumerate(rows) if number == current] or [0]
    shown = max(capacity - 2, len(mine))
    first = max(0, min(mine[0] - (shown - len(mine)) // 2, len(rows) - shown))
    while first > 0 and rows[first - 1][0] == rows[first][0]:   # start at the first row of a line
        first -= 1
    last = min(len(rows), first + shown + (1 if first == 0 else 0))
    if last >= len(rows) - 1:   # the marker row would hide a single row: show it instead
        last = len(rows)
    while last < len(rows) and last > mine[-1] + 1 and rows[last][0] == rows[last - 1][0]:
        last -= 1   # end after the last row of a line
    return first, last
