"""The player page: the template with its CSS, script and the lesson's data inlined.

Nothing on the page is fetched: the script and style are inline, 2D frames
are SVG text and 3D frames PNG ``data:`` URLs.  What repeats between steps is
stored once: every SVG is cut into its lines, each distinct line is kept once
(``chunks``), and a step lists its lines as runs ``[first, count, ...]`` of
chunk numbers; the whole JSON is gzipped and base64-encoded (the browser
unpacks it with ``DecompressionStream``).  A PNG that repeats is kept once.
"""

from __future__ import annotations

import base64
import gzip
import hashlib
import html
import json
from importlib import resources

from viz.html.steps import QuerySteps

#: The page's parts, package data of :mod:`viz.html`.
TEMPLATE, SCRIPT, STYLE = "page.html", "player.js", "player.css"


def _asset(name: str) -> str:
    return resources.files("viz.html").joinpath(name).read_text(encoding="utf-8")


class Chunks:
    """Distinct lines, numbered in the order first met; a text as runs of line numbers."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.index: dict[str, int] = {}

    def runs(self, text: str) -> list[int]:
        """``text``'s lines as ``[first, count, first, count, ...]`` (consecutive numbers merged)."""
        out: list[int] = []
        for line in text.split("\n"):
            k = self.index.get(line)
            if k is None:
                k = self.index[line] = len(self.lines)
                self.lines.append(line)
            if out and out[-2] + out[-1] == k:
                out[-1] += 1
            else:
                out += [k, 1]
        return out


def page_data(queries: list[QuerySteps]) -> tuple[dict, list[bytes]]:
    """The JSON the player reads, and the distinct PNGs its steps number (``img``)."""
    chunks = Chunks()
    images: list[bytes] = []
    seen: dict[str, int] = {}
    out = []
    for q in queries:
        code = q.steps[0].code if q.steps else ()
        steps = []
        for s in q.steps:
            item: dict = {"e": s.event, "k": s.key, "ks": s.key_step, "a": s.number_all, "n": s.narration,
                          "c": s.caption, "l": s.code_line, "cnt": s.counters}
            if s.code != code:
                item["code"] = list(s.code)
            if s.png:
                digest = hashlib.sha1(s.png).hexdigest()
                if digest not in seen:
                    seen[digest] = len(images)
                    images.append(s.png)
                item["img"] = seen[digest]
            else:
                item["svg"] = chunks.runs(s.svg)
            steps.append(item)
        out.append({"number": q.number, "title": q.title, "code": list(code), "steps": steps,
                    "questions": q.questions})
    return {"queries": out, "chunks": chunks.lines}, images


def _script_safe(text: str) -> str:
    """Text that cannot end the ``<script>`` element it sits in."""
    return text.replace("</", "<\\/")


def build_page(lesson_id: str, title: str, dim: int, queries: list[QuerySteps], start: str = "",
               size: tuple[int, int] = (1920, 1080), frame_ms: int = 1200) -> str:
    """The whole self-contained page of a lesson; ``start`` (``"q=2&step=7&predict"``) is where it opens
    when its address has no ``#...`` of its own."""
    data, images = page_data(queries)
    packed = base64.b64encode(gzip.compress(json.dumps(data, separators=(",", ":"), allow_nan=False).encode("utf-8"),
                                            compresslevel=9, mtime=0)).decode("ascii")
    meta = {"lesson": lesson_id, "title": title, "dim": dim, "encoding": "gzip", "generator": "rayviz",
            "start": start, "size": list(size), "frame_ms": frame_ms}
    image_tags = "\n".join(f'<script type="text/plain" class="rayviz-image" data-image="{k}">'
                           f'{base64.b64encode(png).decode("ascii")}</script>' for k, png in enumerate(images))
    parts = {"{{TITLE}}": html.escape(title), "{{CSS}}": _asset(STYLE), "{{JS}}": _asset(SCRIPT),
             "{{META}}": _script_safe(json.dumps(meta)), "{{DATA}}": packed, "{{IMAGES}}": image_tags}
    page = _asset(TEMPLATE)
    for key in ("{{TITLE}}", "{{CSS}}", "{{META}}", "{{DATA}}", "{{IMAGES}}", "{{JS}}"):
        page = page.replace(key, parts[key])
    return page
