"""The lesson player in a Jupyter notebook: ``Player("bsp-example-3")`` in a cell shows it inline.

It is the page ``rayviz export --format html`` writes (:func:`viz.html.lesson_page`),
shown in an ``<iframe srcdoc=...>`` so that its script, its keys and its
links to steps work inside the notebook as they do in a browser tab.
"""

from __future__ import annotations

import html
from pathlib import Path

__all__ = ["Player"]


class Player:
    """A lesson's player, for a notebook cell.

    Parameters
    ----------
    lesson : str or Path
        A lesson id (``rayviz lessons``) or a ``.toml`` lesson file.
    query : int, optional
        The query it opens on (1-based); by default the first.
    step : int, optional
        The key step it opens on (as ``rayviz trace`` numbers them); by default 0, the setup frame.
    predict : bool
        Open in predict mode (the lesson's questions, asked before each step is shown).
    size : tuple of int
        The frames' size in pixels.
    height : int
        The iframe's height in the notebook, in CSS pixels.
    """

    def __init__(self, lesson: str | Path, query: int | None = None, step: int | None = None,
                 predict: bool = False, size: tuple[int, int] = (1920, 1080), height: int = 640) -> None:
        from lessons.loader import find_lesson
        from lessons.runner import run_lesson

        self.run = run_lesson(find_lesson(str(lesson)))
        numbers = [q.number for q in self.run.queries]
        if query is not None and query not in numbers:
            raise ValueError(f"query: lesson {self.run.lesson.id} has queries 1 to {len(numbers)}")
        if step is not None and (isinstance(step, bool) or not isinstance(step, int) or step < 0):
            raise ValueError(f"step: expected a step number 0 or more, got {step!r}")
        self.query, self.step, self.predict, self.size, self.height = query, step, predict, size, height
        self._page: str | None = None

    @property
    def start(self) -> str:
        """Where the player opens: ``"q=1&step=3"``, with ``&predict``."""
        parts = [f"q={self.query or self.run.queries[0].number}"]
        if self.step is not None:
            parts.append(f"step={self.step}")
        if self.predict:
            parts.append("predict")
        return "&".join(parts)

    def page(self) -> str:
        """The whole player page (made once)."""
        if self._page is None:
            from viz.html import lesson_page

            self._page = lesson_page(self.run, self.size, start=self.start)
        return self._page

    def _repr_html_(self) -> str:
        return (f'<iframe class="rayviz-player" title="{html.escape(self.run.lesson.spec.title)}" '
                f'srcdoc="{html.escape(self.page(), quote=True)}" width="100%" height="{int(self.height)}" '
                f'style="border: 1px solid #ccc" allow="fullscreen" allowfullscreen></iframe>')

    def save(self, path: str | Path) -> Path:
        """Write the page to ``path`` (the same file ``rayviz export --format html`` writes)."""
        path = Path(path)
        path.write_text(self.page(), encoding="utf-8")
        return path
