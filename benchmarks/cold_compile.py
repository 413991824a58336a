"""How long a structure's first build takes in a fresh process with a cold numba cache.

Issue 16 asks for the cold first run of each compiled build under 10 s.  Each
case runs in its own Python process with ``NUMBA_CACHE_DIR`` pointing at a new
empty folder, builds the structure once over the 1,280-triangle mesh of
:mod:`raycaster.warmup` (big enough to take the compiled path), and reports
that build's wall-clock and CPU seconds (the CPU time is the steadier figure on
a busy machine: compiling is single-threaded)::

    .venv/bin/python benchmarks/cold_compile.py                 # k-d tree and BSP
    .venv/bin/python benchmarks/cold_compile.py --only kdtree --repeats 3
    .venv/bin/python benchmarks/cold_compile.py --kind bvh --kind grid
    .venv/bin/python benchmarks/cold_compile.py --kind bvh --trace   # and the first batch trace

Importing numpy and numba and making the scene are not counted.  With
``--trace`` the same process then casts 64 rays through the structure with
``intersect_many`` (as :mod:`raycaster.warmup` does) and reports that first
call's seconds too: the batch traversal's cold compile, timed apart from the build.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TARGET_S = 10.0

#: Built in the child process; prints one JSON line.
CHILD = """
import json, sys, time
import numpy as np
from raycaster import meshes
from raycaster.scene import Scene
from raycaster.structures import build
scene = Scene.from_trimesh(meshes.displaced_icosphere(3))
wall, cpu = time.perf_counter(), time.process_time()
for params in json.loads(sys.argv[2]):
    structure = build(sys.argv[1], scene, **params)
row = {"wall_s": time.perf_counter() - wall, "cpu_s": time.process_time() - cpu}
if sys.argv[3] == "trace":
    rays = np.random.default_rng(0).normal(size=(64, 3))
    origins = np.tile([0.0, 0.0, 3.0], (64, 1))
    wall, cpu = time.perf_counter(), time.process_time()
    structure.intersect_many(origins, rays - origins)
    row.update(trace_wall_s=time.perf_counter() - wall, trace_cpu_s=time.process_time() - cpu)
print(json.dumps(row))
"""

#: What each kind builds: the k-d tree's median and SAH builds share one kernel, both are timed.
PARAMS = {"kdtree": [{}, {"split": "sah"}], "bsp": [{}]}


def cold_build(kind: str, trace: bool = False) -> dict[str, float]:
    """The first build of ``kind`` in a fresh process with an empty numba cache (``trace``: and then
    the first ``intersect_many`` call, its seconds as ``trace_wall_s`` and ``trace_cpu_s``)."""
    with tempfile.TemporaryDirectory(prefix="rayviz-cold-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(ROOT)}
        argv = [sys.executable, "-c", CHILD, kind, json.dumps(PARAMS.get(kind, [{}])), "trace" if trace else "-"]
        done = subprocess.run(argv, env=env, cwd=ROOT, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kind", action="append", help="a structure to time (repeatable; default kdtree, bsp)")
    parser.add_argument("--only", help="time only this structure (as build_times.py's --only)")
    parser.add_argument("--repeats", type=int, default=1, help="cold runs per structure, each reported")
    parser.add_argument("--trace", action="store_true", help="also time the first intersect_many call after the build")
    parser.add_argument("--json", type=Path, help="also write the rows as JSON to this file")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    kinds = [args.only] if args.only else args.kind or ["kdtree", "bsp"]
    rows = []
    for kind in kinds:
        for _ in range(args.repeats):
            timed = cold_build(kind, args.trace)
            row = {"structure": kind, **{k: round(v, 2) for k, v in timed.items()}, "target_s": TARGET_S}
            rows.append(row)
            trace = (f"; first trace {row['trace_wall_s']:6.2f} s wall, {row['trace_cpu_s']:6.2f} s CPU: "
                     f"{'met' if row['trace_wall_s'] < TARGET_S else 'NOT met'}") if args.trace else ""
            print(f"{kind:<8} cold first build {row['wall_s']:7.2f} s wall, {row['cpu_s']:7.2f} s CPU  "
                  f"target < {TARGET_S:.0f} s: {'met' if row['wall_s'] < TARGET_S else 'NOT met'}{trace}", flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
