"""Finding, reading and validating lesson files.

Every problem becomes one :class:`LessonError` line of the form
``lessons/x.toml:12: scene.shapes[2].kind: unknown shape 'circl' (expected: segment, circle, polygon)``.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from lessons.schema import SHAPES_2D, SHAPES_3D, LessonSpec
from raycaster.structures.params import ParamError
from raycaster.files import read_bytes

#: The largest lesson file read (the built-in ones are under 3 KB).
MAX_LESSON_BYTES = 1024 * 1024
#: The deepest nesting of tables and arrays in a lesson (the built-in ones use 4).
MAX_LESSON_DEPTH = 32


class LessonError(ValueError):
    """A lesson that cannot be used; ``str(error)`` is the one line to show."""


@dataclass
class Lesson:
    """A validated lesson and where it came from."""

    spec: LessonSpec
    path: Path
    text: str
    #: Folders besides the lesson's own that its mesh files may be in (``--mesh-dir``).
    mesh_dirs: tuple[Path, ...] = field(default=())

    @property
    def id(self) -> str:
        return self.spec.id

    def error(self, field: str, message: str) -> LessonError:
        """A one-line error about ``field`` (a dotted path), with its line if found."""
        return LessonError(_format(self.path, self.text, _parse_path(field), message))


def lesson_dir() -> Path:
    """The folder of the built-in lessons (inside the installed package)."""
    return Path(str(resources.files("lessons")))


def builtin_lessons() -> list[Lesson]:
    """Every built-in lesson, in lecture order."""
    found = [load_lesson(path) for path in sorted(lesson_dir().glob("*.toml"))]
    return sorted(found, key=lambda lesson: (lesson.spec.order, lesson.id))


def find_lesson(name: str, mesh_dirs: tuple[Path, ...] = ()) -> Lesson:
    """A lesson by id (built-in) or by path to a ``.toml`` file; its mesh files
    may also be in ``mesh_dirs``."""
    path = Path(name)
    if path.suffix == ".toml" or path.exists() or "/" in name:
        return load_lesson(path, mesh_dirs)
    candidate = lesson_dir() / f"{name}.toml"
    if candidate.exists():
        return load_lesson(candidate, mesh_dirs)
    ids = ", ".join(lesson.id for lesson in builtin_lessons())
    raise LessonError(f"{name}: no such lesson (built-in lessons: {ids})")


def load_lesson(path: Path, mesh_dirs: tuple[Path, ...] = ()) -> Lesson:
    """Read and validate one lesson file (a regular file of at most
    :data:`MAX_LESSON_BYTES` bytes of UTF-8, a byte-order mark allowed)."""
    try:
        raw = read_bytes(path, MAX_LESSON_BYTES, "lesson file", decompress=False)
    except FileNotFoundError:
        raise LessonError(f"{path}: no such lesson file") from None
    except ValueError as error:
        raise LessonError(str(error)) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        line = raw[:error.start].count(b"\n") + 1
        raise LessonError(f"{path}:{line}: not UTF-8 text (byte {raw[error.start]:#04x}); "
                          "save the lesson as UTF-8") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        match = re.search(r"\(at line (\d+), column \d+\)", str(error))
        message = re.sub(r"\s*\(at line \d+, column \d+\)", "", str(error))
        where = f"{path}:{match.group(1)}" if match else str(path)
        raise LessonError(f"{where}: invalid TOML: {message}") from None
    except RecursionError:
        raise LessonError(f"{path}: nested deeper than the limit of {MAX_LESSON_DEPTH} levels") from None
    deepest = _depth(data)
    if deepest > MAX_LESSON_DEPTH:
        raise LessonError(f"{path}: nested {deepest} levels deep, over the limit of {MAX_LESSON_DEPTH}")
    try:
        spec = LessonSpec.model_validate(data)
    except ValidationError as error:
        raise LessonError(_describe(path, text, data, error)) from None
    lesson = Lesson(spec, path, text, tuple(mesh_dirs))
    _check_camera(lesson)
    return lesson


def _depth(data: Any) -> int:
    """How deep tables and arrays nest in ``data`` (iteratively: no recursion to overflow)."""
    deepest, stack = 0, [(data, 1)]
    while stack:
        value, level = stack.pop()
        if isinstance(value, (dict, list)):
            deepest = max(deepest, level)
            if level <= MAX_LESSON_DEPTH:
                stack.extend((item, level + 1) for item in (value.values() if isinstance(value, dict) else value))
    return deepest


def _check_camera(lesson: Lesson) -> None:
    """A camera that looks somewhere: eye and target apart, up not along the view."""
    camera = lesson.spec.camera
    if camera is None:
        return
    try:
        camera.to_camera()
    except ValueError as error:
        field_name = "camera.target" if "coincide" in str(error) else "camera"
        raise lesson.error(field_name, str(error)) from None


# Error messages ---------------------------------------------------------------

def _describe(path: Path, text: str, data: Any, error: ValidationError) -> str:
    """The first validation error as one line naming file, line, field path."""
    first = error.errors()[0]
    loc = tuple(first["loc"])
    kind, ctx = first["type"], first.get("ctx", {})
    message = first["msg"]
    if kind == "union_tag_invalid":
        expected = _expected_shapes(data, loc)
        loc = loc + ("kind",)
        message = f"unknown shape {ctx.get('tag')!r} (expected: {expected})"
    elif kind == "union_tag_not_found":
        loc = loc + ("kind",)
        message = "missing (every shape needs a kind)"
    elif kind == "extra_forbidden":
        message = f"unknown field {loc[-1]!r}"
    elif kind == "missing":
        message = "missing"
    elif kind == "finite_number":
        message = "must be a finite number (not NaN or inf)"
    elif kind.startswith("value_error") and isinstance(ctx.get("error"), ParamError):
        loc, message = loc + ("params",) + _parse_path(ctx["error"].field), ctx["error"].rule
    elif kind.startswith("value_error"):
        message = message.removeprefix("Value error, ")
    elif "input" in first and kind not in ("too_short", "too_long"):
        message = f"{message[0].lower()}{message[1:]}, got {first['input']!r}"
    else:
        message = f"{message[0].lower()}{message[1:]}"
    # Drop pydantic's union member names ("segment", "circle"...) from the path.
    loc = tuple(part for i, part in enumerate(loc)
                if not (isinstance(part, str) and part in SHAPES_2D + SHAPES_3D and i > 0
                        and isinstance(loc[i - 1], int)))
    return _format(path, text, loc, message)


def _expected_shapes(data: Any, loc: tuple) -> str:
    try:
        shapes = data["scene"]["shapes"]
        kinds = {s.get("kind") for s in shapes if isinstance(s, dict)}
    except (KeyError, TypeError):
        kinds = set()
    if kinds & set(SHAPES_3D) and not kinds & set(SHAPES_2D):
        return ", ".join(SHAPES_3D)
    if kinds & set(SHAPES_2D) and not kinds & set(SHAPES_3D):
        return ", ".join(SHAPES_2D)
    return ", ".join(SHAPES_2D + SHAPES_3D)


def _parse_path(field: str) -> tuple:
    parts: list[Any] = []
    for name, index in re.findall(r"([^.\[\]]+)|\[(\d+)\]", field):
        parts.append(int(index) if index else name)
    return tuple(parts)


def _dotted(loc: tuple) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _format(path: Path, text: str, loc: tuple, message: str) -> str:
    line = find_line(text, loc)
    where = f"{path}:{line}" if line else str(path)
    field = _dotted(loc)
    return f"{where}: {field}: {message}" if field else f"{where}: {message}"


def find_line(text: str, loc: tuple) -> int | None:
    """The line where the field at ``loc`` (or its nearest enclosing field) is set.

    A small scan of TOML's table headers and ``key =`` lines; good enough to
    point a teacher at the right place in a hand-written lesson.
    """
    positions: dict[tuple, int] = {}
    table: tuple = ()
    counts: dict[tuple, int] = {}
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if line.startswith("[["):
            name = tuple(line.strip("[] ").split("."))
            counts[name] = counts.get(name, -1) + 1
            table = _with_indices(name, counts)
            positions.setdefault(table, number)
        elif line.startswith("["):
            table = _with_indices(tuple(line.strip("[] ").split(".")), counts)
            positions.setdefault(table, number)
        elif "=" in line and not line.startswith("#"):
            key = line.split("=", 1)[0].strip().strip('"')
            positions.setdefault(table + tuple(key.split(".")), number)
    for end in range(len(loc), 0, -1):
        if loc[:end] in positions:
            return positions[loc[:end]]
    return None


def _with_indices(name: tuple, counts: dict[tuple, int]) -> tuple:
    """``("queries", "expect")`` becomes ``("queries", 2, "expect")`` inside the third ``[[queries]]``."""
    out: list[Any] = []
    for i in range(1, len(name) + 1):
        out.append(name[i - 1])
        if name[:i] in counts and i < len(name):
            out.append(counts[name[:i]])
    if name in counts:
        out.append(counts[name])
    return tuple(out)
