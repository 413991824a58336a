"""Helpers of the hardening tests (issue 15): the CLI in a subprocess under a
memory and time limit, a folder's snapshot, and the one-line-error check."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

ROOT = Path(__file__).resolve().parent.parent
#: The address space a CLI run may use: far below what a bomb would take.
MEMORY_LIMIT = 6 * 1024 ** 3
#: Seconds a CLI run may take (a regression that hangs fails here, not in CI's timeout).
TIME_LIMIT = 120


@dataclass
class Result:
    returncode: int
    stdout: str
    stderr: str


#: A lesson over one mesh file (format it with ``mesh=``), for the file and path cases.
LESSON = """id = "mesh-lesson"
title = "A lesson over a mesh file"
slides = ["x"]

[scene]
mesh = "{mesh}"

[structure]
kind = "bvh"
"""


def _limits() -> None:  # pragma: no cover - runs in the child
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def rayviz(args: Sequence[str], cwd: Path | None = None, timeout: float = TIME_LIMIT,
           env: dict[str, str] | None = None) -> Result:
    """``python -m viz.cli ARGS`` in a subprocess with a memory and time limit."""
    environment = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    environment.pop("PYTHONWARNINGS", None)
    done = subprocess.run([sys.executable, "-m", "viz.cli", *map(str, args)], cwd=cwd or ROOT,
                          capture_output=True, text=True, timeout=timeout, preexec_fn=_limits,
                          env=environment)
    return Result(done.returncode, done.stdout, done.stderr)


def snapshot(folder: Path) -> dict[str, bytes | None]:
    """Every file and folder under ``folder`` (hidden ones too): path -> bytes (None for a folder)."""
    if not folder.exists():
        return {}
    found: dict[str, bytes | None] = {}
    for path in sorted(folder.rglob("*")):
        name = str(path.relative_to(folder))
        found[name] = None if path.is_dir() else path.read_bytes()
    return found


def assert_one_line_error(result: Result, *fragments: str) -> str:
    """Exit status 1, exactly one line on stderr, no traceback, each fragment in it."""
    assert result.returncode == 1, (result.returncode, result.stderr)
    assert "Traceback" not in result.stderr, result.stderr
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    return lines[0]
