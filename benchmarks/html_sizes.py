"""The size of every lesson's HTML player page against issue 18's budget, and how long each takes.

Run from the repository root::

    .venv/bin/python benchmarks/html_sizes.py                 # every built-in lesson
    .venv/bin/python benchmarks/html_sizes.py bsp-example-3 bvh-3d
    .venv/bin/python benchmarks/html_sizes.py --json out.json

Each page is made as ``rayviz export LESSON --format html`` makes it, at the default
size (1920x1080), in memory.  Budget: a 2D lesson under 2 MB, ``bvh-3d`` under 15 MB
(the issue gives no budget for the other 3D lessons; their sizes are printed).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from lessons.loader import builtin_lessons, find_lesson  # noqa: E402
from lessons.runner import run_lesson  # noqa: E402
from viz.html import lesson_page  # noqa: E402

#: Issue 18's budget, in bytes: a 2D lesson, and bvh-3d.
BUDGET_2D, BUDGET_BVH_3D = 2_000_000, 15_000_000


def budget(lesson_id: str, dim: int) -> int | None:
    """The lesson's size budget in bytes (``None``: none given)."""
    if dim == 2:
        return BUDGET_2D
    return BUDGET_BVH_3D if lesson_id == "bvh-3d" else None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("lessons", nargs="*", help="lesson ids (default: every built-in lesson)")
    parser.add_argument("--json", help="also write the results to this JSON file")
    args = parser.parse_args(argv)
    lessons = [find_lesson(name) for name in args.lessons] if args.lessons else builtin_lessons()
    rows, over = [], 0
    print(f"{'lesson':<18}{'dim':>4}{'steps':>7}{'bytes':>12}{'budget':>12}{'seconds':>9}")
    for lesson in lessons:
        start = time.perf_counter()
        run = run_lesson(lesson)
        page = lesson_page(run)
        seconds = time.perf_counter() - start
        size = len(page.encode("utf-8"))
        steps = sum(len(q.trace.events) for q in run.queries)
        limit = budget(lesson.id, run.scene.dim)
        over += limit is not None and size >= limit
        rows.append({"lesson": lesson.id, "dim": run.scene.dim, "steps": steps, "bytes": size, "budget": limit,
                     "seconds": round(seconds, 2)})
        mark = "" if limit is None or size < limit else "  OVER"
        print(f"{lesson.id:<18}{run.scene.dim:>4}{steps:>7}{size:>12,}{(f'{limit:,}' if limit else '-'):>12}"
              f"{seconds:>9.1f}{mark}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2), encoding="utf-8")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
