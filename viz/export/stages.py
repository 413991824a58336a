"""What a long command is doing, on the terminal: one line per stage with the time it has taken.

``rayviz render`` and ``rayviz bench`` read a mesh and build a structure before
their first ray; on a big mesh those take seconds, so each such stage shows
``rayviz: building the BVH over 1,310,720 triangles… 2.5 s`` on stderr, the
time counting up while it runs and the line ending ``done in 3.1 s``.  Only on a
terminal: a pipe or a log file (and the tests) see nothing.
"""

from __future__ import annotations

import sys
import threading
import time
from contextlib import contextmanager
from typing import IO, Iterator

from raycaster.structures.base import NOUNS

#: Seconds between two refreshes of the running line.
REFRESH = 0.25


def _is_terminal(stream: IO[str]) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


@contextmanager
def stage(words: str, enabled: bool = True, stream: IO[str] | None = None) -> Iterator[None]:
    """Show ``words`` with a running time while the block runs (on a terminal, if ``enabled``).

    Parameters
    ----------
    words : str
        What the stage does ("reading bunny.obj", "building the BVH over 69,451 triangles").
    enabled : bool
        False: show nothing (``--quiet``, the library's callers).
    stream : file, optional
        Where to write (default ``sys.stderr``); nothing is written unless it is a terminal.
    """
    out = stream if stream is not None else sys.stderr
    if not enabled or not _is_terminal(out):
        yield
        return
    start = time.monotonic()
    stop = threading.Event()

    def show(end: str = "") -> None:
        out.write(f"\r\x1b[2Krayviz: {words}… {time.monotonic() - start:.1f} s{end}")
        out.flush()

    def tick() -> None:
        while not stop.wait(REFRESH):
            show()

    ticker = threading.Thread(target=tick, daemon=True)
    show()
    ticker.start()
    try:
        yield
    except BaseException:
        stop.set()
        ticker.join()
        out.write("\n")
        raise
    stop.set()
    ticker.join()
    out.write(f"\r\x1b[2Krayviz: {words}: done in {time.monotonic() - start:.1f} s\n")
    out.flush()


def structure_words(kind: str, count: int, what: str = "primitive") -> str:
    """"building the BVH over 69,451 triangles" (any kind, any count; ``what`` the primitives' noun)."""
    noun = "the naive loop" if kind == "naive" else f"the {NOUNS.get(kind, kind)}"   # the narration's nouns
    return f"building {noun} over {count:,} {what}{'s' if count != 1 else ''}"
