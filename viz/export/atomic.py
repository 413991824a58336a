"""All or nothing: files written under temporary names, moved into place together.

A command that writes several files (an export's frames, a render and its
heatmap) writes each one beside its target under a hidden name, and only when
every one is complete moves them all into place with :func:`commit`.  If a
move fails, the files already replaced are put back; while the moves run,
Ctrl-C, SIGTERM and SIGHUP wait (they take effect right after).
"""

from __future__ import annotations

import os
import signal
import threading
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Sequence

#: The signals that stop a command; held back while files move into place.
STOP_SIGNALS = tuple(s for s in (getattr(signal, "SIGINT", None), getattr(signal, "SIGTERM", None),
                                 getattr(signal, "SIGHUP", None)) if s is not None)


@contextmanager
def signals_held() -> Iterator[None]:
    """Hold back :data:`STOP_SIGNALS` inside the block (main thread, POSIX only)."""
    if not hasattr(signal, "pthread_sigmask") or threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def staged_name(target: Path) -> Path:
    """Where ``target`` is written before it is complete: a hidden name beside it."""
    return target.with_name(f".{target.name}.rayviz-{os.getpid()}.part")


def commit(moves: Sequence[tuple[Path, Path]]) -> None:
    """Move each finished ``(source, target)`` into place, all or none.

    An existing target is first renamed aside (beside itself, so on the same
    file system), so that a failed move can put every replaced file back.
    """
    done: list[tuple[Path, Path | None]] = []
    with signals_held():
        try:
            for source, target in moves:
                old = None
                if target.exists() or target.is_symlink():
                    old = target.with_name(f".{target.name}.rayviz-{os.getpid()}.old")
                    target.replace(old)
                try:
                    source.replace(target)
                except BaseException:
                    if old is not None:
                        old.replace(target)
                    raise
                done.append((target, old))
        except BaseException:
            for target, old in reversed(done):
                target.unlink(missing_ok=True)
                if old is not None:
                    old.replace(target)
            raise
        for _, old in done:
            if old is not None:
                old.unlink(missing_ok=True)


class Stopped(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised like Ctrl-C so that every ``finally`` cleans up."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def stop_like_ctrl_c() -> None:
    """Make SIGTERM and SIGHUP raise :class:`Stopped` (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        return

    def handler(signum: int, frame: object) -> None:
        raise Stopped(signum)

    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), handler)
