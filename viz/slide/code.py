"""The pseudocode panel: the traversal's code, its current line highlighted, every line whole.

The code is monospace at the largest size that fits its panel (down to the
least text size; lines too wide wrap with a hanging indent, see
:func:`viz.drawlist.layout.wrap_code`).  Each line is one glyph group
``code-line-N``; the current one has ``data-current="true"``, a filled bar
and bold letters.  Lines that are not the slide's own are marked with a bar
on the left and a blue ink, and one sentence under the code says so.
"""

from __future__ import annotations

from viz.drawlist import style
from viz.drawlist.glyphs import Glyphs, Label, Rect
from viz.drawlist.items import DrawList, State
from viz.drawlist.codewrap import ADDED_MARK, CODE_LINE, NOTE_LINE, BoxPx, code_fit, code_note, code_room, \
    code_window, note_rows
from viz.drawlist.glyphs import measure

#: The panel's paper, the current line's bar, and the ink and bar of added lines.
PAPER = (0.975, 0.975, 0.975)
CURRENT_BAR = style.look(State.CURRENT).color
ADDED_INK = (0.13, 0.30, 0.55)
ADDED_BAR = (0.55, 0.62, 0.78)


def code_glyphs(dl: DrawList, box: BoxPx, u: float) -> Glyphs:
    """The pseudocode of ``dl`` laid out in pixel ``box`` (``u``: pixels per 1080p pixel).

    Returns
    -------
    Glyphs
        The panel (group ``code``), one group ``code-line-N`` per line with
        ``data-current`` on the current one (and ``data-added`` on added
        ones), and the note (group ``code-note``) when lines are added.
    """
    out = Glyphs()
    x0, y0, x1, y1 = box
    small = style.SMALL_SIZE * u
    pad = 0.6 * small
    out.add(Rect(x0, y0, x1, y1, fill=PAPER, stroke=style.LIGHT_GREY, width=1.5 * u, radius=6 * u, group="code"))
    note = code_note(dl.code, dl.code_added)
    size, rows = code_fit(dl.code, box, u, note)
    lh = CODE_LINE * size
    text_x = x0 + pad + 0.6 * small
    for number in range(1, len(dl.code) + 1):
        attrs = {"data_current": "true"} if number == dl.code_line else {}
        if number in dl.code_added:
            attrs["data_added"] = "true"
        out.group(f"code-line-{number}", **attrs)
    y = y0 + pad
    capacity = int(code_room(box, u, note)[1] // lh)
    first, last = code_window(rows, capacity, dl.code_line)   # a long code: the rows round the current line
    if first:
        y = _more(out, f"⋮ {len({n for n, _ in rows[:first]})} lines above", text_x, y, lh, small)
    for number, text in rows[first:last]:
        gid = f"code-line-{number}"
        current, added = number == dl.code_line, number in dl.code_added
        if current:
            out.add(Rect(x0 + 0.3 * pad, y, x1 - 0.3 * pad, y + lh, fill=CURRENT_BAR, fill_alpha=0.32, group=gid))
        if added:
            out.add(Rect(x0 + 0.4 * pad, y + 0.08 * lh, x0 + 0.4 * pad + 0.22 * size, y + 0.92 * lh,
                         fill=ADDED_BAR, group=gid))
        out.add(Label(text, text_x, y + lh / 2, size, ADDED_INK if added else style.TEXT, "lm", bold=current,
                      mono=True, group=gid))
        y += lh
    if last < len(rows):
        _more(out, f"⋮ {len({n for n, _ in rows[last:]} - {n for n, _ in rows[:last]})} lines below", text_x, y, lh,
              small)
    lines = note_rows(note, x1 - x0 - 2 * pad, u)
    ny = y1 - pad - len(lines) * NOTE_LINE * small
    for k, line in enumerate(lines):
        y = ny + k * NOTE_LINE * small
        before, mark, after = line.partition(ADDED_MARK)
        if not mark:
            out.add(Label(line, x0 + pad, y, small, style.GREY, "la", group="code-note"))
            continue
        x = x0 + pad   # the mark drawn as the bar the added lines have
        if before.strip():
            out.add(Label(before.rstrip(), x, y, small, style.GREY, "la", group="code-note"))
            x += measure(before, small)
        out.add(Rect(x, y + 0.05 * small, x + 0.22 * size, y + 1.0 * small, fill=ADDED_BAR, group="code-note"))
        out.add(Label(after.lstrip(), x + 0.22 * size + 0.4 * small, y, small, style.GREY, "la", group="code-note"))
    return out


def _more(out: Glyphs, words: str, x: float, y: float, lh: float, size: float) -> float:
    """A grey "⋮ n lines above/below" row at ``y`` (group ``code-more``); returns the next row's ``y``."""
    out.add(Label(words, x, y + lh / 2, size, style.GREY, "lm", group=out.group("code-more")))
    return y + lh
