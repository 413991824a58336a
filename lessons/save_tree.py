"""Saving a tree built by hand as a lesson file: the lesson's scene and rays, the tree given by hand.

The saved lesson is the lesson it was built in, with the structure's
hand-given parameter (a k-d tree's ``splits``, a BSP's ``planes``, a BVH's
``groups``) set to the student's tree.  What was written about the lesson's
own tree does not hold for another one, so the queries lose their
``expect`` tables and the lesson its ``sections``; everything else (scene,
rays, build and point queries, camera) is kept.  The file is TOML, written by
:func:`to_toml` (the standard library reads TOML but does not write it).

An existing file is never overwritten unless ``overwrite=True`` (the viewer
asks first).
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from pathlib import Path
from typing import Any

from lessons.loader import Lesson, load_lesson

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(name: str) -> str:
    return name if _BARE_KEY.match(name) else json.dumps(name, ensure_ascii=False)


def _value(value: Any) -> str:
    """One TOML value, inline."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"a lesson file has finite numbers only, got {value!r}")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write a {type(value).__name__} into a lesson file")


def _is_tables(value: Any) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def to_toml(data: dict[str, Any], prefix: str = "") -> str:
    """``data`` as TOML text: plain values first, then tables (``[a.b]``) and arrays of tables (``[[a.b]]``)."""
    lines = [f"{_key(k)} = {_value(v)}" for k, v in data.items()
             if not isinstance(v, dict) and not _is_tables(v)]
    for k, v in data.items():
        name = f"{prefix}{_key(k)}"
        if isinstance(v, dict):
            lines += ["", f"[{name}]", to_toml(v, name + ".")]
        elif _is_tables(v):
            for table in v:
                lines += ["", f"[[{name}]]", to_toml(table, name + ".")]
    return "\n".join(line for line in lines).strip("\n")


def tree_lesson(lesson: Lesson, kind: str, params: dict[str, Any], lesson_id: str) -> dict[str, Any]:
    """The lesson's data (as its file has it) with the structure ``kind`` built with ``params``."""
    data = tomllib.loads(lesson.text)
    data["id"] = lesson_id
    data["title"] = f"{data.get('title', lesson_id)} (a tree built by hand)"
    data["structure"] = {"kind": kind, "params": params}
    data.pop("sections", None)
    data.pop("compare", None)
    for query in data.get("queries", []):
        query.pop("expect", None)
    return data


def lesson_id_for(path: Path) -> str:
    """A lesson id from a file name: ``"My kd tree.toml"`` -> ``"my-kd-tree"``."""
    slug = re.sub(r"[^a-z0-9]+", "-", path.stem.lower()).strip("-")
    return slug or "built-by-hand"


def save_tree_lesson(lesson: Lesson, kind: str, params: dict[str, Any], path: Path,
                     overwrite: bool = False) -> Lesson:
    """Write the lesson of a tree built by hand to ``path`` and read it back; the lesson read.

    Raises
    ------
    FileExistsError
        If ``path`` exists and ``overwrite`` is false (nothing is written).
    lessons.loader.LessonError
        If the file written does not load (it is removed again).
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists already")
    text = "# A tree built by hand in rayviz's viewer (Build it yourself).\n" \
        + to_toml(tree_lesson(lesson, kind, params, lesson_id_for(path))) + "\n"
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(text, encoding="utf-8")
    try:
        load_lesson(tmp, lesson.mesh_dirs)
    except Exception:
        tmp.unlink()
        raise
    tmp.replace(path)
    return load_lesson(path, lesson.mesh_dirs)
