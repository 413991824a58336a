"""What the export commands' options share: a ``WIDTHxHEIGHT`` size within limits."""

from __future__ import annotations

import re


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
