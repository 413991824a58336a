"""The ``rayviz`` command line.

Every user error (a bad lesson, a missing file, a NaN ray) is one line on
stderr and exit status 1; never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Sequence


def cmd_lessons(args: argparse.Namespace) -> int:
    """One line per lesson: id, title, the slide it mirrors."""
    from lessons.loader import builtin_lessons

    found = builtin_lessons()
    width = max((len(lesson.id) for lesson in found), default=0)
    for lesson in found:
        print(f"{lesson.id:<{width}}  {lesson.spec.title}")
    return 0


def cmd_trace(args: argparse.Namespace) -> int:
    """The narration of a lesson's queries, one step a line, numbered."""
    from lessons.loader import find_lesson
    from lessons.runner import run_lesson

    run = run_lesson(find_lesson(args.lesson))
    queries = run.queries
    if args.query is not None:
        if not 1 <= args.query <= len(queries):
            raise ValueError(f"--query: lesson {run.lesson.id} has queries 1 to {len(queries)}")
        queries = [queries[args.query - 1]]
    for query in queries:
        if args.jsonl:
            for event in query.trace.events:
                print(json.dumps({"query": query.number, **event.to_dict()}, allow_nan=False))
            continue
        if len(run.queries) > 1 or args.query is not None:
            print(f"# {run.lesson.spec.title} — query {query.number}: {query.title}")
        shown = [e for e in query.trace.events if e.key or args.all]
        width = len(str(len(shown)))
        for number, event in enumerate(shown, start=1):
            marker = "" if event.key else "  · "
            print(f"{number:>{width}}. {marker}{event.narration}")
        counters = query.trace.counters
        print(f"   ({counters.node_visits} node visits, {counters.box_tests} box tests, "
              f"{counters.cell_visits} cell visits, {counters.primitive_tests} primitive tests, "
              f"{counters.early_exits} early exits)")
    if run.comparisons and not args.jsonl:
        _print_comparison(run, "Side by side")
        if run.after_moves is not None:
            moves = "; ".join(f"{m.shape} moves by {m.by}" for m in run.lesson.spec.moves)
            _print_comparison(run.after_moves, f"After the geometry changes ({moves}), every structure rebuilt")
    return 0


def _print_comparison(run: object, heading: str) -> None:
    """A table of every structure's hit and counters, query by query."""
    rows = {run.structure.kind: [q.trace for q in run.queries if not q.spec.build]}  # type: ignore[attr-defined]
    rows.update(run.comparisons)  # type: ignore[attr-defined]
    print(f"\n{heading}:")
    print(f"   {'structure':<10}{'hit':<6}{'nodes':>6}{'boxes':>7}{'cells':>7}{'shapes':>8}{'early exits':>13}")
    for kind, traces in rows.items():
        for trace in traces:
            c = trace.counters
            label = trace.hit.label if trace.hit is not None else "-"
            print(f"   {kind:<10}{label:<6}{c.node_visits:>6}{c.box_tests:>7}{c.cell_visits:>7}"
                  f"{c.primitive_tests:>8}{c.early_exits:>13}")


def cmd_export(args: argparse.Namespace) -> int:
    """Write a lesson's frames into a folder."""
    from pathlib import Path

    from lessons.loader import find_lesson
    from viz.export.frames import export_lesson, parse_size

    written = export_lesson(find_lesson(args.lesson), Path(args.out), fmt=args.format,
                            size=parse_size(args.size), transparent=args.transparent, steps=args.steps,
                            force=args.force, frame_ms=args.frame_ms, all_steps=args.all, dpi=args.dpi,
                            query=args.query)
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
                     shading=args.shading, force=args.force))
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
    render.set_defaults(func=cmd_render)


def cmd_bench(args: argparse.Namespace) -> int:
    """Benchmark the structures against each other and against real ray engines."""
    from viz.bench.report import run

    return run(args)


def add_bench_parser(sub: "argparse._SubParsersAction[argparse.ArgumentParser]") -> None:
    """The ``bench`` subcommand (its options live with the benchmark, in viz/bench/options.py)."""
    from viz.bench.options import add_arguments

    bench = sub.add_parser("bench", help="benchmark the structures, and the batch BVH against embreex and trimesh")
    add_arguments(bench)
    bench.set_defaults(func=cmd_bench)


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rayviz", description="Step through accelerated ray casting.")
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("lessons", help="list the lessons").set_defaults(func=cmd_lessons)
    trace = sub.add_parser("trace", help="print the narration of a lesson's traversal")
    trace.add_argument("lesson", help="a lesson id (see `rayviz lessons`) or a path to a .toml file")
    trace.add_argument("--jsonl", action="store_true", help="print the events as JSON lines")
    trace.add_argument("--query", type=int, help="only this query (1-based)")
    trace.add_argument("--all", action="store_true",
                       help="also print the bookkeeping steps between the slide's steps")
    trace.set_defaults(func=cmd_trace)
    export = sub.add_parser("export", help="write slide-ready frames of a lesson")
    export.add_argument("lesson", help="a lesson id or a path to a .toml file")
    export.add_argument("--out", required=True, help="the folder to write into (created if missing)")
    export.add_argument("--format", default="png", help="png, svg (one file per step), pdf (a handout), gif or mp4")
    export.add_argument("--size", default="1920x1080", help="WIDTHxHEIGHT, up to 3840x2160")
    export.add_argument("--transparent", action="store_true", help="transparent background (png, svg, gif)")
    export.add_argument("--steps", help="which steps, e.g. 3-10 or 1,4,6-8 (as numbered by `rayviz trace`)")
    export.add_argument("--query", type=int, help="only this query of the lesson (1-based)")
    export.add_argument("--force", action="store_true", help="overwrite existing files")
    export.add_argument("--frame-ms", type=int, default=1200, help="time per frame of a gif/mp4, in ms")
    export.add_argument("--all", action="store_true", help="also the bookkeeping steps between the slide's steps")
    export.add_argument("--dpi", type=int, default=144, help="DPI written into PNG files")
    export.set_defaults(func=cmd_export)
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
    args = make_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except BrokenPipeError:  # e.g. `rayviz trace x | head`
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (ValueError, OSError) as error:  # LessonError is a ValueError
        print(f"rayviz: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
