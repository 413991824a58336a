"""What the output commands' options share: a ``WIDTHxHEIGHT`` size within limits, a new
file that is not written over without ``--force``, and ``--steps`` ranges."""

from __future__ import annotations

import re
from pathlib import Path


def parse_size(text: str, least: tuple[int, int], most: tuple[int, int], example: str,
               error: type[ValueError] = ValueError) -> tuple[int, int]:
    """``"1920x1080"`` -> ``(1920, 1080)``, each side within ``least`` .. ``most``.

    Raises ``error`` (one line, naming ``--size`` and giving ``example``) otherwise.
    """
    match = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not match:
        raise error(f"--size: expected WIDTHxHEIGHT such as {example}, got {text!r}")
    width, height = int(match.group(1)), int(match.group(2))
    if not (least[0] <= width <= most[0] and least[1] <= height <= most[1]):
        raise error(f"--size: {width}x{height} is outside {least[0]}x{least[1]} .. {most[0]}x{most[1]}")
    return width, height


def check_new_file(path: Path, force: bool, option: str, error: type[ValueError] = ValueError) -> None:
    """Refuse, before any work, to write ``path`` over anything but a regular file, or
    over a file without ``force``: ``error`` (one line, naming ``option``) otherwise."""
    if path.is_symlink() or (path.exists() and not path.is_file()):
        raise error(f"{option}: {path} exists and is not a regular file")
    if path.exists() and not force:
        raise error(f"{option}: {path} exists (use --force to overwrite it)")


class ExportError(ValueError):
    """A problem with the export request; ``str(error)`` is the one line to show."""


def parse_steps(text: str | None, count: int, first: int = 1) -> list[int]:
    """``"3-10"``, ``"2,5,7-9"`` or ``None`` (all) -> step numbers within ``first..count``
    (``first`` 0 where the trace opens with its setup frame, step 0)."""
    if text is None:
        return list(range(first, count + 1))
    chosen: list[int] = []
    for part in text.split(","):
        match = re.fullmatch(r"\s*(\d+)\s*(?:-\s*(\d+)\s*)?", part)
        if not match:
            raise ExportError(f"--steps: expected ranges like 3-10 or 2,5, got {text!r}")
        low, high = int(match.group(1)), int(match.group(2) or match.group(1))
        if low < first or high > count or low > high:
            raise ExportError(f"--steps: {part.strip()} is outside the lesson's steps {first}-{count}")
        chosen += [k for k in range(low, high + 1) if k not in chosen]
    return chosen
