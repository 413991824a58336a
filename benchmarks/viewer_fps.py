"""Frames per second of the viewer's live 3D view while the camera orbits, on a ~100k-triangle mesh.

A torus of 99,856 triangles in a BVH (leaf size 4), opened as ``rayviz show
torus.ply`` opens a mesh, with the camera turned one degree every frame, so
every frame is a live frame (:class:`viz.gl.live.LivePainter`).  Two ways:

``--offscreen`` (the default)
    The live painter alone in a headless EGL context (Mesa llvmpipe here),
    1280x800, ``ctx.finish()`` after each frame: the mesh and the boxes the
    viewer shows (half way through the trace), with and without back-face
    culling, with every triangle and simplified to the viewer's budget on a
    software renderer (``viz.viewer.canvas.LIVE_BUDGET``); the mesh alone; the mesh
    with every box of the tree down to ``--depth`` (one instanced draw call);
    the boxes alone; each without and with 4x MSAA; the exporter's frame,
    which the canvas drew for every camera before; and what a step (Next)
    costs the canvas at its size in the window: the step's draw list and its
    still frame (the "fps" of that row is steps per second).
``--window``
    The whole viewer in a real 1280x800 window (run it under
    ``xvfb-run -a -s "-screen 0 1920x1080x24"``), every panel drawn, the
    canvas docked in the middle, as ``rayviz show`` opens it (so on llvmpipe
    the mesh is simplified while the camera moves; ``--full-mesh`` draws
    every triangle); the frame interval, and the part of it spent drawing the
    canvas, timed on one frame in ``SAMPLE_EVERY`` with a ``glFinish`` after
    it (which the viewer itself does not do).  A 2-core VM's runs vary by
    +-15%: ``--runs N`` opens N fresh windows one after another (each in a
    child process) and reports each run and their median.

::

    .venv/bin/python benchmarks/viewer_fps.py [--seconds 3] [--json]
    xvfb-run -a -s "-screen 0 1920x1080x24" .venv/bin/python benchmarks/viewer_fps.py --window [--full-mesh] [--runs 5]

Not a test: it measures and reports, it asserts nothing.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

SIZE = (1280, 800)
SECTIONS = 316   # torus(1, 316): 316 x 158 x 2 = 99,856 triangles
CANVAS = (663, 601)   # the canvas's size in the 1280x800 window
SAMPLE_EVERY = 8   # --window: the canvas is timed (with a glFinish) on one frame in this many


def open_torus() -> tuple[Any, float]:
    """The viewer's state on the torus (as ``rayviz show torus.ply``), and the seconds it took."""
    from raycaster import meshes
    from viz.viewer.sources import from_mesh

    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"torus-{SECTIONS}.ply"
        meshes.torus(1.0, SECTIONS).export(path)
        state = from_mesh(path)
    return state, time.perf_counter() - start


def timed(frame: Callable[[int], None], seconds: float) -> dict[str, float]:
    """Call ``frame(k)`` for ``seconds`` (after one warm-up frame); frames per second and ms per frame."""
    frame(0)
    times = []
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        t = time.perf_counter()
        frame(len(times) + 1)
        times.append(time.perf_counter() - t)
    mean = float(np.mean(times))
    return {"frames": len(times), "fps": 1.0 / mean, "ms_mean": 1000 * mean, "ms_median": 1000 * float(np.median(times))}


def offscreen(state: Any, seconds: float, depth: int) -> dict[str, dict[str, float]]:
    """The live painter alone, headless, in each configuration, without and with 4x MSAA."""
    import moderngl

    from viz.viewer.canvas import LIVE_BUDGET
    from viz.drawlist.items import State
    from viz.gl.live import LivePainter
    from viz.viewer.orbit import orbit

    ctx = moderngl.create_standalone_context(backend="egl", require=330)
    shown = state.drawlist()
    tree = [dataclasses.replace(v, state=State.MISSED) for v in shown.volumes if v.depth <= depth]   # none quiet
    simpler = f"simplified to {LIVE_BUDGET:,}"
    configs = {"mesh + boxes shown": (shown, True, None),
               f"mesh {simpler} + boxes shown": (shown, True, LIVE_BUDGET),
               "mesh + boxes shown, no culling": (shown, False, None),
               "mesh only": (dataclasses.replace(shown, volumes=[]), True, None),
               f"mesh {simpler} only": (dataclasses.replace(shown, volumes=[]), True, LIVE_BUDGET),
               f"mesh + every box to depth {depth}": (dataclasses.replace(shown, volumes=tree), True, None),
               "boxes shown only": (dataclasses.replace(shown, triangles=None, triangle_states=None), True, None)}
    results = {}
    for samples in (0, 4):
        for name, (dl, cull, budget) in configs.items():
            live = LivePainter(ctx, samples, cull=cull, budget=budget)
            live.prepare(dl)   # the viewer simplifies the mesh with its first still frame
            camera = dict(shown.camera)

            def frame(k: int, live: LivePainter = live, dl: Any = dl) -> None:
                nonlocal camera
                camera = orbit(camera, 1.0, 0.0)
                live.render(dataclasses.replace(dl, camera=camera), SIZE)
                ctx.finish()

            result: dict[str, Any] = timed(frame, seconds)
            result["boxes"] = live._boxes[2].count if live._boxes is not None else 0
            result["culled"] = live.culled
            result["triangles drawn"] = live.simplified or (len(dl.triangles) if dl.triangles is not None else 0)
            results[f"{name}, {'MSAA 4x' if samples else 'no MSAA'}"] = result
            live.close()
    results["exporter's frame (the canvas before)"] = exporter(ctx, shown, seconds)
    results["a step: draw list + the still frame"] = stepping(ctx, state)
    ctx.release()
    return results


def exporter(ctx: Any, dl: Any, seconds: float) -> dict[str, float]:
    """The still frame of every camera: FrameRenderer (4x MSAA, readback, Pillow text), as the canvas had it."""
    from viz.gl import FrameRenderer
    from viz.viewer.orbit import orbit

    renderer = FrameRenderer(ctx=ctx)
    camera = dict(dl.camera)

    def frame(k: int) -> None:
        nonlocal camera
        camera = orbit(camera, 1.0, 0.0)
        renderer.render(dataclasses.replace(dl, camera=camera), SIZE)

    result = timed(frame, seconds)
    renderer.close()
    return result


def stepping(ctx: Any, state: Any) -> dict[str, float]:
    """What Next costs on the canvas: the step's draw list and its still frame, at the canvas's size."""
    from viz.viewer.canvas import Canvas

    canvas = Canvas(ctx)
    state.window.canvas, first = canvas, state.query.player.step
    last = state.query.player.position[1]
    canvas.update(state, CANVAS)   # the first frame builds the caches
    times, draw_lists = [], []
    for k in range(1, min(last, 40)):
        state.query.player.seek(k)
        t = time.perf_counter()
        canvas.drawlist(state)          # the step's draw list (the canvas keeps it for the frame)
        middle = time.perf_counter()
        canvas.update(state, CANVAS)    # and its still frame
        times.append(time.perf_counter() - t)
        draw_lists.append(middle - t)
    state.query.player.seek(first)
    state.window.canvas = None
    canvas.close()
    mean = float(np.mean(times))
    return {"frames": len(times), "fps": 1.0 / mean, "ms_mean": 1000 * mean, "ms_median": 1000 * float(np.median(times)),
            "draw_list_ms_mean": 1000 * float(np.mean(draw_lists))}


def window(state: Any, seconds: float, full_mesh: bool) -> dict[str, dict[str, float]]:
    """The whole viewer in a window, the camera turned every frame; frame intervals and canvas time."""
    from imgui_bundle import hello_imgui, immapp

    from viz.viewer.app import runner_params
    from viz.viewer.display import NO_DISPLAY, has_display, window_error
    from viz.viewer.orbit import orbit

    if not has_display() or window_error() is not None:
        raise SystemExit(window_error() or NO_DISPLAY)
    ticks: list[float] = []
    canvas_times: list[float] = []
    seen: dict[str, Any] = {}

    def timed(method: Callable[..., Any]) -> Callable[..., Any]:
        def call(*args: Any) -> Any:
            if len(ticks) % SAMPLE_EVERY:   # most frames untouched: a glFinish stalls the pipeline
                return method(*args)
            t = time.perf_counter()
            result = method(*args)
            canvas.ctx.finish()
            canvas_times.append(time.perf_counter() - t)
            return result
        return call

    def on_frame(state: Any) -> None:
        nonlocal canvas
        if state.window.canvas is not None and canvas is None:   # time the canvas's part of each frame
            canvas = state.window.canvas
            if full_mesh:
                canvas.live.budget = None
            canvas.update, canvas.draw_into_window = timed(canvas.update), timed(canvas.draw_into_window)
        if canvas is not None:
            seen["mode"], seen["into window"] = canvas.mode, canvas.window_frames > 0
            seen["triangles drawn"] = canvas.live.simplified or len(state.query.scene)
        state.view.camera = orbit(state.view.camera, 1.0, 0.0)
        ticks.append(time.perf_counter())
        if len(ticks) > 5 and ticks[-1] - ticks[5] > seconds:
            hello_imgui.get_runner_params().app_shall_exit = True

    canvas: Any = None
    params = runner_params(state, on_frame=on_frame)
    params.fps_idling.enable_idling = False
    immapp.run(params)
    intervals = np.diff(ticks[5:])   # the first frames open the window and upload the mesh
    frames = len(intervals)
    sampled = len(canvas_times) // 2 * 2
    inside = np.asarray(canvas_times[:sampled]).reshape(-1, 2).sum(axis=1)[1:] if sampled > 2 else np.zeros(1)
    return {"window 1280x800, whole viewer": {
        "frames": frames, "fps": 1.0 / float(np.mean(intervals)), "ms_mean": 1000 * float(np.mean(intervals)),
        "ms_median": 1000 * float(np.median(intervals)), "canvas_ms_mean": 1000 * float(np.mean(inside)),
        "canvas_mode": seen.get("mode"), "into window": seen.get("into window"),
        "triangles drawn": seen.get("triangles drawn")}}


def window_runs(argv: list[str], runs: int) -> dict[str, dict[str, Any]]:
    """``--window`` ``runs`` times, each in a fresh process (and window): every run, and the median run."""
    results: dict[str, dict[str, Any]] = {}
    for k in range(runs):
        child = subprocess.run([sys.executable, __file__, *argv, "--json"], capture_output=True, text=True)
        if child.returncode != 0:
            raise SystemExit(child.stderr.strip().splitlines()[-1] if child.stderr.strip() else
                             f"viewer_fps: run {k + 1} failed")
        (result,) = json.loads(child.stdout)["results"].values()
        results[f"window 1280x800, run {k + 1} of {runs}"] = result
    middle = sorted(results.values(), key=lambda r: r["fps"])[(runs - 1) // 2]
    results["window 1280x800, the median run"] = dict(middle)
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--offscreen", action="store_true", help="the live painter alone, EGL (the default)")
    where.add_argument("--window", action="store_true", help="the whole viewer in a window (needs a display)")
    parser.add_argument("--seconds", type=float, default=3.0, help="orbiting time per configuration")
    parser.add_argument("--depth", type=int, default=10, help="the tree's boxes drawn in the 'every box' run")
    parser.add_argument("--source", help="a 3D lesson or mesh file instead of the torus (as `rayviz show` opens it)")
    parser.add_argument("--full-mesh", action="store_true",
                        help="--window: every triangle while the camera moves, even on a software renderer")
    parser.add_argument("--runs", type=int, default=1, help="--window: this many fresh windows, and their median")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    if not args.seconds > 0:
        raise SystemExit(f"viewer_fps: --seconds must be positive, got {args.seconds}")
    if args.runs < 1 or (args.runs > 1 and not args.window):
        raise SystemExit(f"viewer_fps: --runs needs --window and at least 1, got {args.runs}")
    if args.runs > 1:
        argv = ["--window", "--seconds", str(args.seconds)] + (["--full-mesh"] if args.full_mesh else []) + \
            (["--source", args.source] if args.source else [])
        results = window_runs(argv, args.runs)
        if args.json:
            print(json.dumps({"results": results}, indent=2))
        else:
            report(results)
        return
    if args.source:
        from viz.viewer.sources import open_source

        start = time.perf_counter()
        try:
            state = open_source(args.source)
        except ValueError as error:
            raise SystemExit(f"viewer_fps: {error}") from None
        setup = time.perf_counter() - start
        if state.query.scene.dim != 3:
            raise SystemExit(f"viewer_fps: {args.source} is not a 3D scene")
    else:
        state, setup = open_torus()
    state.query.player.seek(state.query.player.position[1] // 2)   # half way: the boxes the ray has touched so far
    print(f"{len(state.query.scene)} triangles, {len(state.query.structure.nodes())} BVH nodes, set up in {setup:.1f} s",
          file=sys.stderr)
    results = window(state, args.seconds, args.full_mesh) if args.window else offscreen(state, args.seconds, args.depth)
    if args.json:
        print(json.dumps({"triangles": len(state.query.scene), "results": results}, indent=2))
        return
    report(results)


def report(results: dict[str, dict[str, Any]]) -> None:
    """One line per configuration: frames per second, ms per frame, and what else it measured."""
    for name, r in results.items():
        extra = "".join(f", {k} {v:.1f}" if isinstance(v, float) else f", {k}: {v}" for k, v in r.items()
                        if k not in ("frames", "fps", "ms_mean", "ms_median"))
        print(f"{name:>40}: {r['fps']:6.1f} fps, {r['ms_mean']:6.1f} ms/frame (median {r['ms_median']:.1f}, "
              f"{r['frames']} frames{extra})")


if __name__ == "__main__":
    main()
