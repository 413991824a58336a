"""Exporting from the viewer: the current frame, or the whole lesson, through
the same exporter as ``rayviz export`` (and the window's own renderer)."""

from __future__ import annotations

from pathlib import Path

from viz.viewer.state import SLIDE_LAYOUT, AppState

#: Where the viewer writes, relative to the working folder.
EXPORT_ROOT = Path("out")


def _renderer(state: AppState) -> object | None:
    canvas = state.window.canvas
    return getattr(canvas, "renderer", None)


def export_frame(state: AppState, root: Path = EXPORT_ROOT, size: tuple[int, int] = (1920, 1080)) -> Path:
    """The current step as a 1920x1080 PNG in ``root/<title>/``; never overwrites (adds a number)."""
    from viz.gl import FrameRenderer

    name = (state.query.lesson.id if state.query.lesson is not None else Path(state.query.title).stem) or "frame"
    folder = root / name
    folder.mkdir(parents=True, exist_ok=True)
    number, _ = state.query.player.position
    base = f"{name}-q{state.query.number}-{number:03d}" if state.query.lesson is not None else f"{name}-{number:03d}"
    path, copy = folder / f"{base}.png", 1
    while path.exists():
        copy += 1
        path = folder / f"{base}-{copy}.png"
    renderer = _renderer(state)
    drawlist = state.drawlist(layout=SLIDE_LAYOUT)   # the whole slide, as `rayviz export` draws it
    image = (renderer or FrameRenderer()).render(drawlist, size=size)  # type: ignore[attr-defined]
    image.save(path, dpi=(144, 144))
    return path


def export_lesson(state: AppState, root: Path = EXPORT_ROOT, fmt: str = "png") -> list[Path]:
    """Every step of the lesson shown (as ``rayviz export LESSON --out root/<id>``, with ``--force``)."""
    from lessons.runner import run_lesson
    from viz.export.frames import export

    if state.query.lesson is None:
        raise ValueError("only a lesson can be exported as a whole; export the current frame instead")
    return export(run_lesson(state.query.lesson), root / state.query.lesson.id, fmt=fmt, force=True, progress=False,
                  renderer=_renderer(state))
