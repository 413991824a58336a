"""The ``rayviz`` command line.

Every user error (a bad lesson, a missing file, a NaN ray) is one line on
stderr and exit status 1; never a traceback.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import textwrap
import warnings
from pathlib import Path
from typing import NoReturn, Sequence

#: Control characters (C0, DEL, C1) that a terminal would act on rather than show.
_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f-\x9f]")


def printable(text: object) -> str:
    """``text`` safe to print on a terminal: control characters (ESC...) shown as ``\\x1b``."""
    return _CONTROL.sub(lambda m: repr(m.group())[1:-1], str(text))


def mesh_dirs(args: argparse.Namespace) -> tuple[Path, ...]:
    """The folders named with ``--mesh-dir`` (each must exist)."""
    folders = tuple(Path(d) for d in getattr(args, "mesh_dir", None) or ())
    for folder in folders:
        if not folder.is_dir():
            raise ValueError(f"--mesh-dir: no such folder {str(folder)!r}")
    return folders


def _positive(option: str, value: int | None, low: int = 1, high: int | None = None) -> None:
    """One line naming ``option`` when ``value`` is outside ``low .. high``."""
    if value is None:
        return
    if value < low or (high is not None and value > high):
        bound = f"between {low:,} and {high:,}" if high is not None else f"at least {low:,}"
        raise ValueError(f"{option}: must be {bound}, got {value}")


def cmd_lessons(args: argparse.Namespace) -> int:
    """One line per lesson: id, title, the slide it mirrors."""
    from lessons.loader import builtin_lessons

    found = builtin_lessons()
    width = max((len(lesson.id) for lesson in found), default=0)
    for lesson in found:
        print(f"{lesson.id:<{width}}  {printable(lesson.spec.title)}")
        if args.long:
            indent = " " * (width + 2)
            for slide in lesson.spec.slides:
                print(printable(f"{indent}slide: {slide}"))
            if lesson.spec.summary:
                for line in textwrap.wrap(lesson.spec.summary, 96 - len(indent)):
                    print(printable(f"{indent}{line}"))
            print()
    return 0


def cmd_trace(args: argparse.Namespace) -> int:
    """The narration of a lesson's queries, one step a line, numbered."""
    from lessons.loader import find_lesson
    from lessons.runner import run_lesson

    run = run_lesson(find_lesson(args.lesson, mesh_dirs(args)))
    queries = run.queries
    if args.query is not None:
        if not 1 <= args.query <= len(queries):
            raise ValueError(f"--query: lesson {run.lesson.id} has queries 1 to {len(queries)}")
        queries = [queries[args.query - 1]]
    for query in queries:
        trace = query.trace
        first = 0 if trace.key_steps[0] is not None else 1   # step 0 is the setup frame
        if args.jsonl:   # "step": the event's index (0 the setup frame), as `trace --all` and `export --all` number it
            for event, key_step in zip(trace.events, _key_step_of(trace)):
                print(json.dumps({"query": query.number, **event.to_dict(), "key_step": key_step}, allow_nan=False))
            continue
        if len(run.queries) > 1 or args.query is not None:
            print(printable(f"# {run.lesson.spec.title} — query {query.number}: {query.title}"))
        shown = [e for e in trace.events if e.key or args.all]
        width = len(str(len(shown)))
        for number, event in enumerate(shown, start=first):
            marker = "" if event.key else "  · "
            print(f"{number:>{width}}. {marker}{printable(event.narration)}")
        counters = query.trace.counters
        print(f"   ({counters.node_visits} node visits, {counters.box_tests} box tests, "
              f"{counters.cell_visits} cell visits, {counters.primitive_tests} primitive tests, "
              f"{counters.early_exits} early exits)")
    if run.comparisons and not args.jsonl:
        _print_comparison(run, "Side by side")
        if run.after_moves is not None:
            moves = printable("; ".join(f"{m.shape} moves by {m.by}" for m in run.lesson.spec.moves))
            _print_comparison(run.after_moves, f"After the geometry changes ({moves}), every structure rebuilt")
    return 0


def _key_step_of(trace: object) -> list[int]:
    """Per event, the key step it is (or follows), as `rayviz trace` numbers the key steps (0: the setup frame)."""
    from raycaster.events import EventKind

    numbers, number = [], 0
    for event in trace.events:  # type: ignore[attr-defined]
        number += event.key and event.kind is not EventKind.SETUP
        numbers.append(number)
    return numbers


def _print_comparison(run: object, heading: str) -> None:
    """A table of every structure's hit and counters, query by query."""
    rows = {run.structure.kind: [q.trace for q in run.queries if not q.spec.build]}  # type: ignore[attr-defined]
    rows.update(run.comparisons)  # type: ignore[attr-defined]
    print(f"\n{heading}:")
    print(f"   {'structure':<10}{'hit':<6}{'nodes':>6}{'boxes':>7}{'cells':>7}{'shapes':>8}{'early exits':>13}")
    for kind, traces in rows.items():
        for trace in traces:
            c = trace.counters
            label = printable(trace.hit.label) if trace.hit is not None else "-"
            print(f"   {kind:<10}{label:<6}{c.node_visits:>6}{c.box_tests:>7}{c.cell_visits:>7}"
                  f"{c.primitive_tests:>8}{c.early_exits:>13}")


def cmd_quiz(args: argparse.Namespace) -> int:
    """A lesson as an exercise on stdin (``--key``: the teacher's key), see :mod:`viz.quiz.terminal`."""
    from viz.quiz import terminal

    return terminal.main(args, mesh_dirs(args), printable)


def cmd_export(args: argparse.Namespace) -> int:
    """Write a lesson's frames into a folder."""
    from pathlib import Path

    from lessons.loader import find_lesson
    from viz.export.frames import export_lesson, frame_size

    _positive("--frame-ms", args.frame_ms, 10, 60_000)
    _positive("--dpi", args.dpi, 1, 10_000)
    if args.format == "html":   # one self-contained page, every step: the browser player (viz.html)
        from viz.html import export_html

        written = export_html(find_lesson(args.lesson, mesh_dirs(args)), Path(args.out),
                              size=frame_size(args.size, args.aspect), steps=args.steps, transparent=args.transparent,
                              force=args.force, query=args.query, layout=args.layout, frame_ms=args.frame_ms)
    else:
        written = export_lesson(find_lesson(args.lesson, mesh_dirs(args)), Path(args.out), fmt=args.format,
                                size=frame_size(args.size, args.aspect), transparent=args.transparent,
                                steps=args.steps, force=args.force, frame_ms=args.frame_ms, all_steps=args.all,
                                dpi=args.dpi, query=args.query, layout=args.layout)
    for path in written:
        print(path)
    sys.stdout.flush()
    print(f"{len(written)} file{'s' if len(written) != 1 else ''} written to {args.out}", file=sys.stderr)
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    """Open the viewer window on a lesson or a mesh file (one line and status 1 without a display)."""
    from viz.viewer.display import NO_DISPLAY, has_display

    if not has_display():
        print(NO_DISPLAY, file=sys.stderr)
        return 1
    from viz.viewer.app import show

    return show(args.source)


def cmd_demo(args: argparse.Namespace) -> int:
    """The viewer on the first lesson; without a display, its PNG frames in ``out/demo``."""
    from viz.viewer.display import has_display

    if has_display():
        return cmd_show(argparse.Namespace(source=None))
    from pathlib import Path

    from lessons.loader import builtin_lessons
    from lessons.runner import run_lesson
    from viz.export.frames import export

    lesson = builtin_lessons()[0]
    out = Path("out") / "demo"
    written = export(run_lesson(lesson), out, fmt="png", force=True, progress=False)
    print(f"rayviz demo: no display, so the frames of lesson {lesson.id!r} "
          f"({len(written)} PNG files) were written to {out}/")
    return 0


def cmd_render(args: argparse.Namespace) -> int:
    """Ray-cast a whole image of a mesh or a lesson, and optionally its cost heatmap."""
    from viz.export.render import run_render

    print(run_render(args.scene, args.structure, args.size, args.out, heatmap=args.heatmap, metric=args.metric,
                     shading=args.shading, force=args.force, mesh_dirs=mesh_dirs(args)))
    return 0


def add_render_parser(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    """The ``render`` subcommand."""
    render = sub.add_parser("render", help="ray-cast an image of a mesh or lesson, and a cost heatmap")
    render.add_argument("scene", help="a mesh file (OBJ/PLY/STL/GLB/OFF), a lesson id or a .toml lesson")
    render.add_argument("--structure", default="bvh", help="naive, bvh, grid, octree, kdtree or bsp (default: bvh)")
    render.add_argument("--size", default="512x512", help="WIDTHxHEIGHT (default: 512x512)")
    render.add_argument("--out", required=True, help="the image to write (PNG)")
    render.add_argument("--heatmap", help="also write a heatmap of a counter per pixel, with a colour bar")
    render.add_argument("--metric", default="primitive_tests",
                        help="the heatmap's counter: primitive_tests (default), box_tests, node_visits, ...")
    render.add_argument("--shading", default="normals", choices=("normals", "depth"), help="how pixels are coloured")
    render.add_argument("--force", action="store_true", help="overwrite existing files")
    _add_mesh_dir(render)
    render.set_defaults(func=cmd_render)


def _add_mesh_dir(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--mesh-dir", action="append", metavar="DIR",
                        help="a folder besides the lesson's own that its mesh file may be in (repeatable)")


def cmd_bench(args: argparse.Namespace) -> int:
    """Benchmark the structures against each other and against real ray engines."""
    from viz.bench.report import run

    _positive("--repeats", args.repeats, 1, 1000)
    _positive("--size", args.size, 1, 4096)
    for option in ("max_triangles", "others_max", "bsp_max", "trimesh_rays", "brute_rays"):
        _positive("--" + option.replace("_", "-"), getattr(args, option), 0)
    return run(args)


def add_bench_parser(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    """The ``bench`` subcommand (its options live with the benchmark, in viz/bench/options.py)."""
    from viz.bench.options import add_arguments

    bench = sub.add_parser("bench", help="benchmark the structures, and the batch BVH against embreex and trimesh")
    add_arguments(bench)
    bench.set_defaults(func=cmd_bench)


class _Parser(argparse.ArgumentParser):
    """argparse, with a usage error as one line and exit status 1 (like every other user error)."""

    def error(self, message: str) -> NoReturn:
        print(printable(f"{self.prog}: {message} (see {self.prog} --help)"), file=sys.stderr)
        sys.exit(1)


def make_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="rayviz", description="Step through accelerated ray casting.")
    sub = parser.add_subparsers(dest="command", required=True)
    lessons = sub.add_parser("lessons", help="list the lessons")
    lessons.add_argument("--long", action="store_true", help="also each lesson's slides and summary")
    lessons.set_defaults(func=cmd_lessons)
    trace = sub.add_parser("trace", help="print the narration of a lesson's traversal")
    trace.add_argument("lesson", help="a lesson id (see `rayviz lessons`) or a path to a .toml file")
    trace.add_argument("--jsonl", action="store_true", help="print the events as JSON lines")
    trace.add_argument("--query", type=int, help="only this query (1-based)")
    trace.add_argument("--all", action="store_true",
                       help="also print the bookkeeping steps between the slide's steps")
    _add_mesh_dir(trace)
    trace.set_defaults(func=cmd_trace)
    export = sub.add_parser("export", help="write slide-ready frames of a lesson")
    export.add_argument("lesson", help="a lesson id or a path to a .toml file")
    export.add_argument("--out", required=True, help="the folder to write into (created if missing)")
    export.add_argument("--format", default="png", help="png, svg (one file per step), pdf (a handout), gif, mp4, "
                        "or html (one self-contained page: the browser player)")
    export.add_argument("--size", help="WIDTHxHEIGHT, up to 3840x2160 (default: 1920x1080, or as --aspect)")
    export.add_argument("--aspect", default="16:9", choices=("16:9", "4:3"),
                        help="the frame's default size: 16:9 is 1920x1080, 4:3 is 1440x1080 (--size wins)")
    export.add_argument("--layout", default="slide", choices=("slide", "picture+code", "picture+tree", "picture"),
                        help="slide: picture, tree and code (default); picture: the picture alone")
    export.add_argument("--transparent", action="store_true", help="transparent background (png, svg, gif)")
    export.add_argument("--steps", help="which steps, e.g. 3-10 or 1,4,6-8 (as numbered by `rayviz trace`)")
    export.add_argument("--query", type=int, help="only this query of the lesson (1-based)")
    export.add_argument("--force", action="store_true", help="overwrite existing files")
    export.add_argument("--frame-ms", type=int, default=1200, help="time per frame of a gif/mp4, in ms")
    export.add_argument("--all", action="store_true", help="also the bookkeeping steps between the slide's steps")
    export.add_argument("--dpi", type=int, default=144, help="DPI written into PNG files")
    _add_mesh_dir(export)
    export.set_defaults(func=cmd_export)
    quiz = sub.add_parser("quiz", help="take a lesson as an exercise: predict each step, graded by its trace")
    quiz.add_argument("lesson", help="a lesson id or a path to a .toml file")
    quiz.add_argument("--query", type=int, help="only this query (1-based; default: every query that asks)")
    quiz.add_argument("--seed", type=int, help="your own exercise: a new ray (and scene) drawn from this number")
    quiz.add_argument("--key", action="store_true", help="print the questions with their answers (the teacher's key)")
    quiz.add_argument("--json", action="store_true", help="with --key: as a JSON list, one object per question")
    quiz.add_argument("--picture", metavar="DIR", help="first write the setup frame (step 0) of each query asked, "
                                                       "as PNG, into DIR: the picture to predict from")
    _add_mesh_dir(quiz)
    quiz.set_defaults(func=cmd_quiz)
    show = sub.add_parser("show", help="open the interactive viewer on a lesson or a mesh")
    show.add_argument("source", nargs="?", default=None,
                      help="a lesson id, a .toml lesson, or a mesh file (OBJ/PLY/STL/GLB/OFF); "
                           "default: the first lesson")
    show.set_defaults(func=cmd_show)
    sub.add_parser("demo", help="open the viewer on the first lesson (no display: write its frames)"
                   ).set_defaults(func=cmd_demo)
    add_render_parser(sub)
    add_bench_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rayviz`` console script."""
    from viz.export.atomic import Stopped, stop_like_ctrl_c

    args = make_parser().parse_args(argv)
    stop_like_ctrl_c()
    try:
        with warnings.catch_warnings():
            if not sys.warnoptions:  # (python -W ... still shows them, for debugging)
                warnings.simplefilter("ignore")
            return int(args.func(args))
    except BrokenPipeError:  # e.g. `rayviz trace x | head`
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (ValueError, OSError) as error:  # LessonError is a ValueError
        print(printable(f"rayviz: {one_line(error)}"), file=sys.stderr)
        return 1
    except Stopped as stop:
        return 128 + stop.signum
    except KeyboardInterrupt:
        return 130


def one_line(error: BaseException) -> str:
    """An error's message on one line, at most 500 characters."""
    text = " ".join(str(error).split())
    return text if len(text) <= 500 else text[:497] + "..."


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
