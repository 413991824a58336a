"""Time and peak memory of ``rayviz render``'s stages on big meshes (issue 15, family 7 "Scale").

Run from the repository root::

    .venv/bin/python benchmarks/scale.py                   # 82k, 330k and 1.3M triangles
    .venv/bin/python benchmarks/scale.py --sizes 6 7       # icosphere subdivisions 6 and 7 only
    prlimit --as=9000000000 .venv/bin/python benchmarks/scale.py --sizes 8 --json out.json
    .venv/bin/python benchmarks/scale.py --until scene    # only reading the file and making the scene

Each case is the displaced icosphere of :func:`raycaster.meshes.displaced_icosphere`
(subdivision 6, 7, 8: 81,920, 327,680 and 1,310,720 triangles) written once to an
``.obj`` (or ``.ply``, ``--format``) under ``--cache-dir``, then, in a fresh
Python process, taken through the stages of ``rayviz render FILE --size 64x64``:

- ``read``: :func:`raycaster.meshes.read_mesh` (the file's bytes, within limits, parsed);
- ``scene``: :meth:`raycaster.scene.Scene.from_trimesh`;
- ``bvh``: the BVH's default build (the *bvh* structure's own figures);
- ``pack``: ``structure.packed``, the BVH as the flat arrays its compiled traversal reads
  (paid once, on the first batch of rays);
- ``cast+shade``: :func:`viz.export.render.render` of a 64x64 image through a fitted camera
  (the compiled traversal of every pixel's ray, and the shading).

For each stage it prints the wall time (and microseconds per triangle) and the
process's peak resident memory once the stage is done (``ru_maxrss``, a
high-water mark), with the growth over the previous stage in bytes per
triangle.  The whole case's peak is read by a parent process with
``resource.getrusage(RUSAGE_CHILDREN)`` (one parent per case, so cases do not
mix).  Wall times are from one run on whatever machine runs this: compare
old and new on the same machine, one after the other.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
STAGES = ("read", "scene", "bvh", "pack", "cast+shade")
SIDE = 64


def _peak_bytes(who: int) -> int:
    """``ru_maxrss`` in bytes (Linux reports kilobytes)."""
    return resource.getrusage(who).ru_maxrss * 1024


def mesh_file(subdivisions: int, fmt: str, cache_dir: Path) -> Path:
    """The displaced icosphere of ``subdivisions`` as a file (written once, in a subprocess)."""
    path = cache_dir / f"displaced-icosphere-{subdivisions}.{fmt}"
    if not path.exists():
        cache_dir.mkdir(parents=True, exist_ok=True)
        code = ("import sys; from raycaster import meshes; "
                f"meshes.displaced_icosphere({subdivisions}).export(sys.argv[1] + '.part', file_type={fmt!r})")
        subprocess.run([sys.executable, "-c", code, str(path)], check=True, cwd=ROOT)
        os.replace(str(path) + ".part", path)
    return path


def worker(path: Path, until: str = "cast+shade") -> dict[str, Any]:
    """The stages on ``path`` in this process, up to ``until`` (``"scene"``: only reading and the scene);
    one row per stage."""
    sys.path.insert(0, str(ROOT))
    start = time.perf_counter()
    from raycaster import meshes
    from raycaster.camera import Camera
    from raycaster.scene import Scene
    from raycaster.structures import build
    from viz.export.render import render

    rows = [{"stage": "import", "s": time.perf_counter() - start, "peak_bytes": _peak_bytes(resource.RUSAGE_SELF)}]

    def stage(name: str, work: Any) -> Any:
        begin = time.perf_counter()
        value = work()
        rows.append({"stage": name, "s": time.perf_counter() - begin, "peak_bytes": _peak_bytes(resource.RUSAGE_SELF)})
        return value

    mesh = stage("read", lambda: meshes.read_mesh(path))
    triangles = len(mesh.faces)
    scene = stage("scene", lambda: Scene.from_trimesh(mesh))
    del mesh
    if until == "scene":
        return {"triangles": triangles, "primitives": len(scene), "hits": None, "stages": rows}
    structure = stage("bvh", lambda: build("bvh", scene))
    stage("pack", lambda: structure.packed)
    result = stage("cast+shade", lambda: render(structure, Camera.fit(scene.bounds), SIDE, SIDE, progress=False))
    hits = int((result.primitive >= 0).sum())
    return {"triangles": triangles, "primitives": len(scene), "hits": hits, "stages": rows}


def run_case(path: Path, until: str) -> dict[str, Any]:
    """One case: the worker in a child process, its peak memory read here."""
    done = subprocess.run([sys.executable, __file__, "--worker", str(path), "--until", until],
                          capture_output=True, text=True, cwd=ROOT)
    if done.returncode != 0:
        return {"file": str(path), "error": (done.stderr.strip().splitlines() or ["exit %d" % done.returncode])[-1]}
    case = json.loads(done.stdout.strip().splitlines()[-1])
    case["file"] = str(path)
    case["peak_bytes"] = _peak_bytes(resource.RUSAGE_CHILDREN)
    return case


def report(case: dict[str, Any]) -> None:
    """The case's table on stdout."""
    if "error" in case:
        print(f"{case['file']}: FAILED: {case['error']}", flush=True)
        return
    n = case["triangles"]
    shown = f"{SIDE}x{SIDE} render, {case['hits']} pixels hit" if case["hits"] is not None else "no render"
    print(f"\n{Path(case['file']).name}: {n:,} triangles ({case['primitives']:,} kept), {shown}")
    print(f"  {'stage':<11} {'seconds':>8} {'us/tri':>8} {'peak MB':>8} {'+bytes/tri':>11}")
    previous = None
    work = 0.0
    for row in case["stages"]:
        grown = "" if previous is None else f"{(row['peak_bytes'] - previous) / n:11.0f}"
        per = "" if row["stage"] == "import" else f"{row['s'] * 1e6 / n:8.2f}"
        print(f"  {row['stage']:<11} {row['s']:8.2f} {per:>8} {row['peak_bytes'] / 2**20:8.0f} {grown:>11}")
        previous = row["peak_bytes"]
        work += row["s"] if row["stage"] != "import" else 0.0
    print(f"  {'all':<11} {work:8.2f} {work * 1e6 / n:8.2f} {case['peak_bytes'] / 2**20:8.0f}"
          f" {case['peak_bytes'] / n:11.0f}  (whole process, RUSAGE_CHILDREN)", flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[6, 7, 8],
                        help="icosphere subdivisions (20 * 4**s triangles; default 6 7 8)")
    parser.add_argument("--format", choices=("obj", "ply"), default="obj", help="mesh file format (default obj)")
    parser.add_argument("--cache-dir", type=Path, default=Path("/tmp/rayviz-scale"),
                        help="where the mesh files are written once (default /tmp/rayviz-scale)")
    parser.add_argument("--json", type=Path, help="also write the cases as JSON to this file")
    parser.add_argument("--until", choices=("scene", "cast+shade"), default="cast+shade",
                        help="the last stage run (scene: only reading the file and making the scene)")
    parser.add_argument("--worker", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--case", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.worker, args.until)))
        return 0
    if args.case:  # one case in its own parent, so RUSAGE_CHILDREN is this case's alone
        print(json.dumps(run_case(args.case, args.until)))
        return 0
    cases = []
    for subdivisions in args.sizes:
        if not 1 <= subdivisions <= 9:
            parser.error("--sizes: each subdivision must be 1 .. 9")
        path = mesh_file(subdivisions, args.format, args.cache_dir)
        done = subprocess.run([sys.executable, __file__, "--case", str(path), "--until", args.until],
                              capture_output=True, text=True)
        case = json.loads(done.stdout.strip().splitlines()[-1]) if done.returncode == 0 else \
            {"file": str(path), "error": done.stderr.strip()[-300:]}
        report(case)
        cases.append(case)
    if args.json:
        args.json.write_text(json.dumps(cases, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
