"""Frames per second of a 1920x1080 PNG export: a 2D lesson, and a 3D scene of a
50k-triangle mesh (render + PNG encode, headless EGL, one reused context).

    .venv/bin/python benchmarks/export_fps.py [--frames 20]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from lessons.loader import find_lesson
from lessons.runner import run_lesson
from raycaster import Ray, Scene, build, meshes
from viz.drawlist import draw_list
from viz.gl import FrameRenderer


def fps(drawlists: list, renderer: FrameRenderer, size: tuple[int, int], folder: Path) -> float:
    renderer.render(drawlists[0], size=size)  # warm up: shaders, buffers, mesh upload
    start = time.perf_counter()
    for k, dl in enumerate(drawlists):
        renderer.render(dl, size=size).save(folder / f"frame-{k:03d}.png")
    return len(drawlists) / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=20)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    size = (1920, 1080)
    results = {}
    with FrameRenderer() as renderer, tempfile.TemporaryDirectory() as tmp:
        run = run_lesson(find_lesson("bsp-example-3"))
        trace = run.queries[0].trace
        dls = [draw_list(run.scene, run.structure, trace, k % len(trace.events), title="bsp-example-3")
               for k in range(args.frames)]
        results["2d_bsp_example_3_fps"] = fps(dls, renderer, size, Path(tmp))

        mesh = meshes.torus(radius=1.0, sections=224)
        scene = Scene.from_trimesh(mesh)
        start = time.perf_counter()
        bvh = build("bvh", scene, leaf_size=4)
        results["3d_bvh_build_s"] = time.perf_counter() - start
        trace = bvh.trace(Ray((2.5, 1.5, 2.5), (-1.5, -1.5, -2.5)))
        dls = [draw_list(scene, bvh, trace, k % len(trace.events), title="torus")
               for k in range(args.frames)]
        results["3d_triangles"] = len(scene)
        results["3d_mesh_fps"] = fps(dls, renderer, size, Path(tmp))
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        for name, value in results.items():
            print(f"{name:>24}: {value:.2f}" if isinstance(value, float) else f"{name:>24}: {value}")


if __name__ == "__main__":
    main()
