"""Slide-ready frames from a lesson: PNG/SVG per step, a PDF handout, a GIF/MP4.

Every frame is a draw list rendered by the same painters the viewer uses.
Nothing is overwritten without ``force``, and nothing half-written is left
behind: frames are written into a temporary folder next to the target and
moved into place only when all of them are done.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Iterable


from lessons.loader import Lesson
from lessons.runner import LessonRun, run_lesson
from viz.export.atomic import commit
from viz.drawlist.items import DrawList, draw_list
from viz.drawlist.layout import LAYOUTS
from viz.slide.legend import with_legend
from viz.export import options
from viz.export.options import ExportError, parse_steps
from raycaster.events import EventKind

FORMATS = ("png", "svg", "pdf", "gif", "mp4")
MAX_SIZE = (3840, 2160)
#: zlib level of PNG frames: 4 encodes a slide about 20% faster than Pillow's default 6, for 2% more bytes.
PNG_LEVEL = 4
#: ``--aspect``: the frame size each aspect gives by default.
ASPECTS = {"16:9": (1920, 1080), "4:3": (1440, 1080)}


def parse_size(text: str) -> tuple[int, int]:
    """``"1920x1080"`` -> ``(1920, 1080)``, within 16x16 .. 3840x2160."""
    return options.parse_size(text, (16, 16), MAX_SIZE, "1920x1080", ExportError)


def frame_size(size: str | None, aspect: str = "16:9") -> tuple[int, int]:
    """The frame size: ``--size`` if given, else the default size of ``--aspect``."""
    if size is not None:
        return parse_size(size)
    if aspect not in ASPECTS:
        raise ExportError(f"--aspect: expected {' or '.join(ASPECTS)}, got {aspect!r}")
    return ASPECTS[aspect]


@dataclass
class Frame:
    """One frame to write: its draw list and the file stem it belongs to."""

    drawlist: DrawList
    stem: str
    number: int


def lesson_frames(run: LessonRun, steps: str | None = None, all_steps: bool = False,
                  query: int | None = None, layout: str = "slide") -> list[Frame]:
    """The frames of every query of a lesson (or of query ``query``, 1-based):
    its key steps (the slide's), or every event, in slide layout ``layout``;
    each query's legend lists the states it uses."""
    if layout not in LAYOUTS:
        raise ExportError(f"--layout: unknown layout {layout!r} (expected: {', '.join(LAYOUTS)})")
    lesson = run.lesson
    frames: list[Frame] = []
    camera = lesson.spec.camera.to_camera() if lesson.spec.camera else None
    if query is not None and not 1 <= query <= len(run.queries):
        raise ExportError(f"--query: lesson {lesson.id} has queries 1 to {len(run.queries)}")
    wholes: dict[str, list[DrawList]] = {}
    for query_run in run.queries:
        if query is not None and query_run.number != query:
            continue
        events = [k for k, e in enumerate(query_run.trace.events) if e.key or all_steps]
        setup = bool(events) and query_run.trace.events[events[0]].kind is EventKind.SETUP
        if not setup:
            events.insert(0, -1)   # no setup frame: the steps are still numbered from 1
        try:
            chosen = parse_steps(steps, len(events) - 1, 0 if setup else 1)
        except ExportError as error:
            if len(run.queries) > 1 and query is None:
                raise ExportError(f"{error} of query {query_run.number} (choose one with --query)") from None
            raise
        stem = lesson.id if len(run.queries) == 1 else f"{lesson.id}-q{query_run.number}"
        title = lesson.spec.title if len(run.queries) == 1 else f"{lesson.spec.title} — {query_run.title}"
        for number in chosen:
            caption = caption_for(lesson, query_run.number, number)
            dl = draw_list(run.scene, query_run.structure_of(run), query_run.trace, events[number], title=title,
                           caption=caption, camera=camera)
            frames.append(Frame(replace(dl, layout=layout), stem, number))
        if steps is not None:   # the legend is the whole query's, whichever steps are exported
            wholes[stem] = [draw_list(run.scene, query_run.structure_of(run), query_run.trace, k)
                            for k in events if k >= 0]
    stems = list(dict.fromkeys(f.stem for f in frames))
    with_legend([[f.drawlist for f in frames if f.stem == stem] for stem in stems],
                [wholes.get(stem) or [f.drawlist for f in frames if f.stem == stem] for stem in stems])
    return frames


def caption_for(lesson: Lesson, query: int, step: int) -> str:
    """The caption of the lesson section that step ``step`` of query ``query`` is in."""
    caption = ""
    for section in lesson.spec.sections:
        if section.query == query and section.step <= step:
            caption = section.caption
    return caption


def _check_out(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise ExportError(f"--out: {out} exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ExportError(f"--out: cannot create {out}: {error.strerror or error}") from None
    probe = out / ".rayviz-write-test"
    try:
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as error:
        raise ExportError(f"--out: cannot write into {out}: {error.strerror or error}") from None


def targets(frames: list[Frame], fmt: str) -> dict[str, list[Frame]]:
    """File name -> the frames it holds."""
    files: dict[str, list[Frame]] = {}
    if fmt in ("png", "svg"):
        width = max(3, len(str(max((f.number for f in frames), default=1))))
        for frame in frames:
            files[f"{frame.stem}-{frame.number:0{width}d}.{fmt}"] = [frame]
    else:
        for frame in frames:
            files.setdefault(f"{frame.stem}.{fmt}", []).append(frame)
    return files


def export(run: LessonRun, out: Path, fmt: str = "png", size: tuple[int, int] = (1920, 1080),
           transparent: bool = False, steps: str | None = None, force: bool = False,
           frame_ms: int = 1200, all_steps: bool = False, dpi: int = 144,
           progress: bool = True, query: int | None = None, renderer: object | None = None,
           layout: str = "slide") -> list[Path]:
    """Write the lesson's frames into ``out`` in slide layout ``layout``; return the files written.

    ``renderer`` is a :class:`viz.gl.FrameRenderer` to draw with (the viewer
    passes its window's); by default a headless one is made."""
    if fmt not in FORMATS:
        raise ExportError(f"--format: unknown format {fmt!r} (expected: {', '.join(FORMATS)}, or html)")
    if fmt in ("svg", "pdf") and run.scene.dim == 3:
        raise ExportError(f"--format: {fmt} is for 2D lessons; {run.lesson.id} is 3D (use png, gif or mp4)")
    check_dpi(dpi)
    if not 10 <= frame_ms <= 60_000:
        raise ExportError(f"--frame-ms: must be between 10 and 60000, got {frame_ms}")
    if transparent and fmt in ("mp4", "pdf"):
        raise ExportError(f"--transparent: {fmt} has no transparent background (use png, svg or gif)")
    if fmt == "mp4" and (size[0] % 2 or size[1] % 2):
        raise ExportError(f"--size: mp4 needs an even width and height, got {size[0]}x{size[1]}")
    if run.comparisons:   # a lesson comparing structures: small multiples, one pane per structure
        from viz.export.multiples import MultiplesRenderer, export_frames

        frames = [Frame(f, stem, k) for stem, k, f in export_frames(run, steps, query, all_steps)]  # type: ignore[arg-type]
        renderer = MultiplesRenderer(renderer)
    else:
        frames = lesson_frames(run, steps, all_steps, query, layout)
    if not frames:
        raise ExportError(f"{run.lesson.id}: nothing to export (the lesson has no queries)")
    files = targets(frames, fmt)
    for name in files:
        if (out / name).is_symlink() or ((out / name).exists() and not (out / name).is_file()):
            raise ExportError(f"--out: {out / name} exists and is not a regular file")
    existing = [name for name in files if (out / name).exists()]
    if existing and not force:
        raise ExportError(f"--out: {out / existing[0]} already exists (use --force to overwrite)")
    made = [folder for folder in (out, *out.parents) if not folder.exists()]
    _check_out(out)
    staging = Path(tempfile.mkdtemp(prefix=".rayviz-export-", dir=out))
    committed = False
    try:
        writer = _writer(fmt, size, transparent, frame_ms, dpi, renderer)
        with _progress(len(frames), progress and len(frames) > 3) as tick:
            for name, group in files.items():
                writer(staging / name, [f.drawlist for f in group], tick)
        commit([(staging / name, out / name) for name in files])
        committed = True
        return [out / name for name in files]
    finally:
        shutil.rmtree(staging, ignore_errors=True)
        if not committed:
            _remove_empty(made)


def _remove_empty(folders: list[Path]) -> None:
    """Remove the folders an export made (innermost first), as long as they are empty."""
    for folder in folders:
        try:
            folder.rmdir()
        except OSError:
            return


def check_dpi(dpi: int) -> None:
    """``--dpi``: a resolution a PNG can carry, 1 .. 10000."""
    if isinstance(dpi, bool) or not isinstance(dpi, int) or not 1 <= dpi <= 10_000:
        raise ExportError(f"--dpi: must be a whole number between 1 and 10000, got {dpi!r}")


Writer = Callable[[Path, list[DrawList], Callable[[], None]], None]


def _writer(fmt: str, size: tuple[int, int], transparent: bool, frame_ms: int, dpi: int,
            given: object | None = None) -> Writer:
    if fmt == "svg":
        from viz.export.multiples_vector import render_svg   # a draw list, or small multiples

        def write_svg(path: Path, dls: list[DrawList], tick: Callable[[], None]) -> None:
            render_svg(dls[0], path, size=size)
            tick()
        return write_svg
    if fmt == "pdf":
        from viz.export.multiples_vector import render_pdf

        def write_pdf(path: Path, dls: list[DrawList], tick: Callable[[], None]) -> None:
            render_pdf(dls, path, size=size)
            for _ in dls:
                tick()
        return write_pdf
    from viz.gl import FrameRenderer

    renderer = given if given is not None else FrameRenderer()
    if fmt == "png":
        def write_png(path: Path, dls: list[DrawList], tick: Callable[[], None]) -> None:
            renderer.render(dls[0], size=size, transparent=transparent).save(path, dpi=(dpi, dpi),
                                                                              compress_level=PNG_LEVEL)
            tick()
        return write_png

    def write_animation(path: Path, dls: list[DrawList], tick: Callable[[], None]) -> None:
        import imageio.v2 as imageio
        import numpy as np

        def images() -> Iterable[np.ndarray]:
            for dl in dls:
                image = renderer.render(dl, size=size, transparent=transparent and fmt == "gif")
                tick()
                yield np.asarray(image if fmt == "gif" else image.convert("RGB"))
        if fmt == "gif":
            imageio.mimwrite(path, list(images()), format="GIF", duration=frame_ms, loop=0)
        else:
            with imageio.get_writer(path, format="FFMPEG", fps=1000.0 / frame_ms, codec="libx264",
                                    macro_block_size=2, pixelformat="yuv420p", quality=8) as video:
                for image in images():
                    video.append_data(image)
    return write_animation


class _progress:
    """A tqdm progress bar on stderr for long exports (a no-op otherwise)."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="frame", file=sys.stderr, leave=False, disable=None)

    def __enter__(self) -> Callable[[], None]:
        return (lambda: self.bar.update(1)) if self.bar is not None else (lambda: None)

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.close()


def export_lesson(lesson: Lesson, out: Path, **options: object) -> list[Path]:
    """Run ``lesson`` and export it (see :func:`export`)."""
    return export(run_lesson(lesson), out, **options)  # type: ignore[arg-type]
