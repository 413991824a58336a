"""What the output commands' options share: a ``WIDTHxHEIGHT`` size within limits, and a
new file that is not written over without ``--force``."""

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
