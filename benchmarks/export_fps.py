"""Frames per second of `rayviz export` at 1920x1080 PNG in the slide layout
(picture, tree, pseudocode, words: the default): a 2D lesson (bsp-example-3),
the `bvh-3d` lesson, and a 3D lesson of a 50,176-triangle torus in a BVH
(headless EGL on this machine's llvmpipe; compose + render + PNG encode + file
write, through the same code path as the command).

    .venv/bin/python benchmarks/export_fps.py [--json] [--layout slide|picture+code|picture+tree|picture]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from lessons.loader import find_lesson, load_lesson
from lessons.runner import run_lesson
from viz.export.frames import export, lesson_frames

TORUS_LESSON = """
id = "torus-50k"
title = "A 50k-triangle torus in a BVH"
slides = ["Data Partition: BVH"]

[scene.generator]
kind = "torus"
radius = 1.0
sections = 224

[structure]
kind = "bvh"
params = { leaf_size = 4 }

[camera]
eye = [2.6, 2.0, 3.2]

[[queries]]
ray = { origin = [2.5, 1.5, 2.5], direction = [-1.5, -1.5, -2.5] }
"""


def timed_export(run, folder: Path, layout: str = "slide") -> tuple[float, int]:  # type: ignore[no-untyped-def]
    frames = len(lesson_frames(run))
    start = time.perf_counter()
    export(run, folder, fmt="png", size=(1920, 1080), force=True, progress=False, layout=layout)
    return frames / (time.perf_counter() - start), frames


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--layout", default="slide")
    args = parser.parse_args()
    results: dict[str, float] = {"layout": args.layout}  # type: ignore[dict-item]
    with tempfile.TemporaryDirectory() as tmp:
        fps, frames = timed_export(run_lesson(find_lesson("bsp-example-3")), Path(tmp) / "2d", args.layout)
        results.update({"2d_lesson": "bsp-example-3", "2d_frames": frames, "2d_fps": fps})  # type: ignore[dict-item]
        fps, frames = timed_export(run_lesson(find_lesson("bvh-3d")), Path(tmp) / "bvh-3d", args.layout)
        results.update({"bvh_3d_frames": frames, "bvh_3d_fps": fps})
        lesson_file = Path(tmp) / "torus-50k.toml"
        lesson_file.write_text(TORUS_LESSON, encoding="utf-8")
        start = time.perf_counter()
        run = run_lesson(load_lesson(lesson_file))
        results["3d_triangles"] = len(run.scene)
        results["3d_build_and_trace_s"] = time.perf_counter() - start
        fps, frames = timed_export(run, Path(tmp) / "3d", args.layout)
        results.update({"3d_frames": frames, "3d_fps": fps})
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        for name, value in results.items():
            print(f"{name:>22}: {value:.2f}" if isinstance(value, float) else f"{name:>22}: {value}")


if __name__ == "__main__":
    main()
