"""How long ``rayviz show MESH`` takes from launch to the first frame that can be stepped.

Run from the repository root (under a display, or it starts ``xvfb-run`` itself)::

    .venv/bin/python benchmarks/show_launch.py ../shared/meshes/stanford-bunny.obj --runs 3

Each run is a fresh process (``python -m benchmarks.show_launch --probe MESH``): the
viewer opens on the mesh as ``rayviz show`` does, and the probe notes the wall-clock
times when the window drew its first frame, when the mesh was on screen, and when
the structure was built and the ray traced (the first frame that can be stepped),
and when that frame was drawn (the next frame began); then it closes the window.
The loading thread's own times come too: when it started (after the first frame),
when it began building (the mesh read), tracing (the structure built) and was done.  The times count from just before the process was
started, so they include Python's start-up and every import.  Prints min, median
and max over the runs.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def probe(mesh: str) -> int:
    """In the child: open the viewer on ``mesh``, print the times (``time.time()``) of its milestones as JSON."""
    sys.path.insert(0, str(ROOT))
    from imgui_bundle import hello_imgui, immapp

    from viz.viewer.app import runner_params
    from viz.viewer.sources import open_source

    state = open_source(mesh)
    load = state.window.loading
    seen: dict[str, float] = {}

    def on_frame(_: object) -> None:
        now = time.time()
        seen.setdefault("window", now)
        if len(state.query.scene):
            seen.setdefault("mesh_shown", now)
        if "steppable" in seen:   # the frame that showed the steppable state is drawn
            seen.setdefault("drawn", now)
            hello_imgui.get_runner_params().app_shall_exit = True
        elif state.window.loading is None and state.kind != "naive":
            seen.setdefault("steppable", now)

    immapp.run(runner_params(state, on_frame))
    stages = {f"load {stage}": when for stage, when in (load.times.items() if load is not None else ())}
    print(json.dumps({**seen, **stages, "status": state.view.status}))
    return 0


def one_run(mesh: str) -> dict[str, float]:
    """Launch one probe; the seconds from launch to each milestone."""
    command = [sys.executable, "-m", "benchmarks.show_launch", "--probe", mesh]
    if not os.environ.get("DISPLAY"):
        xvfb = shutil.which("xvfb-run")
        if xvfb is None:
            raise SystemExit("show_launch: no display and no xvfb-run (apt-get install xvfb)")
        command = [xvfb, "-a", "-s", "-screen 0 1920x1080x24"] + command
    start = time.time()
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, check=False, timeout=600)
    if done.returncode != 0:
        raise SystemExit(f"show_launch: the probe failed:\n{done.stderr[-2000:]}")
    seen = json.loads(done.stdout.strip().splitlines()[-1])
    return {k: v - start for k, v in seen.items() if isinstance(v, float)} | {"status": seen["status"]}


def uncompiled() -> int:
    """How many of the project's modules have no up-to-date cached bytecode (each launch compiles those:
    where ``PYTHONDONTWRITEBYTECODE`` is set, ``make setup`` compiles them once)."""
    count = 0
    for source in [*ROOT.glob("raycaster/**/*.py"), *ROOT.glob("viz/**/*.py"), *ROOT.glob("lessons/**/*.py")]:
        cached = Path(importlib.util.cache_from_source(str(source)))
        count += not cached.exists() or cached.stat().st_mtime < source.stat().st_mtime
    return count


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mesh", help="a mesh file (e.g. ../shared/meshes/stanford-bunny.obj)")
    parser.add_argument("--runs", type=int, default=3, help="fresh launches (default 3)")
    parser.add_argument("--probe", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.probe:
        return probe(args.mesh)
    if args.runs < 1:
        parser.error("--runs must be at least 1")
    runs = [one_run(args.mesh) for _ in range(args.runs)]
    print(f"rayviz show {args.mesh}: {runs[-1]['status']}")
    stale = uncompiled()
    if stale:
        print(f"  ({stale} of the project's modules have no cached bytecode: each launch compiles them;"
              " `python -m compileall raycaster viz lessons` or `make setup` caches it)")
    for milestone in ("window", "load started", "mesh_shown", "load building", "load tracing", "load done",
                      "steppable", "drawn"):
        values = [r[milestone] for r in runs if milestone in r]
        if values:
            print(f"  launch to {milestone:<13} min {min(values):6.2f} s  median {statistics.median(values):6.2f} s"
                  f"  max {max(values):6.2f} s  ({len(values)} runs)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
