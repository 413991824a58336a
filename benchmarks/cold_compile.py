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

Importing numpy and numba and making the scene are not counted.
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
from raycaster import meshes
from raycaster.scene import Scene
from raycaster.structures import build
scene = Scene.from_trimesh(meshes.displaced_icosphere(3))
wall, cpu = time.perf_counter(), time.process_time()
for params in json.loads(sys.argv[2]):
    build(sys.argv[1], scene, **params)
print(json.dumps({"wall_s": time.perf_counter() - wall, "cpu_s": time.process_time() - cpu}))
"""

#: What each kind builds: the k-d tree's median and SAH builds share one kernel, both are timed.
PARAMS = {"kdtree": [{}, {"split": "sah"}], "bsp": [{}]}


def cold_build(kind: str) -> dict[str, float]:
    """The first build of ``kind`` in a fresh process with an empty numba cache."""
    with tempfile.TemporaryDirectory(prefix="rayviz-cold-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(ROOT)}
        done = subprocess.run([sys.executable, "-c", CHILD, kind, json.dumps(PARAMS.get(kind, [{}]))],
                              env=env, cwd=ROOT, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kind", action="append", help="a structure to time (repeatable; default kdtree, bsp)")
    parser.add_argument("--only", help="time only this structure (as build_times.py's --only)")
    parser.add_argument("--repeats", type=int, default=1, help="cold runs per structure, each reported")
    parser.add_argument("--json", type=Path, help="also write the rows as JSON to this file")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    kinds = [args.only] if args.only else args.kind or ["kdtree", "bsp"]
    rows = []
    for kind in kinds:
        for _ in range(args.repeats):
            row = {"structure": kind, **{k: round(v, 2) for k, v in cold_build(kind).items()}, "target_s": TARGET_S}
            rows.append(row)
            print(f"{kind:<8} cold first build {row['wall_s']:7.2f} s wall, {row['cpu_s']:7.2f} s CPU  "
                  f"target < {TARGET_S:.0f} s: {'met' if row['wall_s'] < TARGET_S else 'NOT met'}", flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
