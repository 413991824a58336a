"""How long each structure takes to build on real and procedural meshes.

Run from the repository root::

    .venv/bin/python benchmarks/build_times.py            # every case
    .venv/bin/python benchmarks/build_times.py --only bvh # one structure
    .venv/bin/python benchmarks/build_times.py --json out.json

Cases: ``Scene.from_trimesh`` and every structure's default build on the Stanford
bunny (``../shared/meshes/stanford-bunny.obj``, skipped with a note where it is
absent), the BVH (default, ``split="sah", stop="sah"``, and ``optimize="off"``: the
tree before the treelet passes) on the 81,920-triangle displaced icosphere of
``rayviz bench`` with its SAH cost, the k-d tree (SAH and
median) on the bunny and the icosphere, and the BSP autopartition on a
10,000-triangle soup.  The grid's and the octree's time is what a user waits
for: the build, what the viewer's first frame reads of it, and the packed
arrays ``rayviz render`` traces (each part printed beside the total).  Each
time is the best of ``--repeats``
runs (wall clock, one process), after one untimed warm-up run that also warms
numba's cache; the cold first run is printed beside it.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import trimesh  # noqa: E402

from raycaster import meshes  # noqa: E402
from raycaster.scene import Scene  # noqa: E402
from raycaster.structures import build  # noqa: E402

BUNNY = ROOT.parent / "shared" / "meshes" / "stanford-bunny.obj"


@dataclass
class Case:
    """One thing to time: ``run()`` builds it and returns what to report beside the time."""

    name: str
    structure: str
    target_s: float
    run: Callable[[], dict[str, Any]]
    extra: dict[str, Any] = field(default_factory=dict)


def _structure(kind: str, scene: Callable[[], Scene], **params: Any) -> Callable[[], dict[str, Any]]:
    def run() -> dict[str, Any]:
        built = build(kind, scene(), **params)
        cost = built.sah_cost() if kind == "bvh" else None
        return {"nodes": len(built.nodes()), **({"sah_cost": round(cost, 2)} if cost is not None else {})}
    return run


def first_frame(built: Any) -> None:
    """Read what the viewer's first frame reads of a structure (the draw list, the
    tree panel, the status line), each computed once and kept by the structure."""
    len(built.node_list), built.summary, built.node_has_box, built.node_depths, built.root_ids, built.preorder
    nodes, boxes = built.node_list, built.node_boxes
    if len(nodes):
        nodes[len(nodes) - 1], boxes.get(len(nodes) - 1)


def _ready(kind: str, scene: Callable[[], Scene], **params: Any) -> Callable[[], dict[str, Any]]:
    """What a user waits for before the first frame: the build, then :func:`first_frame`
    (``rayviz show``), then the batch path's packed arrays (``rayviz render``, 3D triangles);
    the three parts are reported beside the total."""
    def run() -> dict[str, Any]:
        start = time.perf_counter()
        built = build(kind, scene(), **params)
        built_at = time.perf_counter()
        first_frame(built)
        viewed_at = time.perf_counter()
        if built.scene.dim == 3 and bool(built.scene.is_triangle.all()):
            built.packed
        return {"nodes": len(built.nodes()), "build_s": round(built_at - start, 3),
                "first_frame_s": round(viewed_at - built_at, 3), "pack_s": round(time.perf_counter() - viewed_at, 3)}
    return run


def cases(bunny_path: Path = BUNNY) -> list[Case]:
    """Every case this machine can run (the bunny's only where the file is there)."""
    found: list[Case] = []
    memo: dict[str, Any] = {}

    def once(key: str, make: Callable[[], Any]) -> Callable[[], Any]:
        def get() -> Any:
            if key not in memo:
                memo[key] = make()
            return memo[key]
        return get

    if bunny_path.exists():
        bunny_mesh = once("bunny-mesh", lambda: trimesh.load(bunny_path, force="mesh"))
        bunny = once("bunny", lambda: Scene.from_trimesh(bunny_mesh()))
        found.append(Case("Scene.from_trimesh, bunny", "scene", 0.3,
                          lambda: {"triangles": len(Scene.from_trimesh(bunny_mesh()))}))
        found.append(Case("BVH build, bunny", "bvh", 1.0, _structure("bvh", bunny)))
        found.append(Case("grid build, bunny", "grid", 1.0, _ready("grid", bunny)))
        found.append(Case("octree build, bunny", "octree", 1.0, _ready("octree", bunny)))
        found.append(Case("k-d tree build (SAH), bunny", "kdtree", 2.0, _structure("kdtree", bunny, split="sah")))
        found.append(Case("k-d tree build (median), bunny", "kdtree", 2.0, _structure("kdtree", bunny)))
    else:
        print(f"note: {bunny_path} not found; the bunny's cases are skipped (--bunny PATH)", file=sys.stderr)
    ico = once("ico", lambda: Scene.from_trimesh(meshes.displaced_icosphere(6)))
    found.append(Case("BVH build (binned SAH), 82k icosphere", "bvh", 1.0, _structure("bvh", ico)))
    found.append(Case("BVH stop=sah leaf 8, 82k icosphere", "bvh", 1.0, _structure("bvh", ico, split="sah", stop="sah", leaf_size=8)))
    found.append(Case("BVH optimize=off (no treelets), 82k icosphere", "bvh", 1.0,
                      _structure("bvh", ico, optimize="off")))
    found.append(Case("grid build, 82k icosphere", "grid", 1.0, _ready("grid", ico)))
    found.append(Case("octree build, 82k icosphere", "octree", 1.0, _ready("octree", ico)))
    found.append(Case("k-d tree build (SAH), 82k icosphere", "kdtree", 2.0, _structure("kdtree", ico, split="sah")))
    found.append(Case("k-d tree build (median), 82k icosphere", "kdtree", 2.0, _structure("kdtree", ico)))
    soup = once("soup", lambda: Scene.from_trimesh(meshes.soup(10000, size=0.6 / 100 * 3, seed=1)))
    found.append(Case("BSP autopartition, 10k triangles", "bsp", 2.0, _structure("bsp", soup)))
    return found


def time_case(case: Case, repeats: int) -> dict[str, Any]:
    """The cold first run, then the best of ``repeats`` warm runs."""
    start = time.perf_counter()
    extra = case.run()
    cold = time.perf_counter() - start
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        run = case.run()
        took = time.perf_counter() - start
        if took < best:
            best, extra = took, run          # the figures beside the time are the best run's
    return {"case": case.name, "structure": case.structure, "cold_s": round(cold, 3),
            "best_s": round(best, 3), "target_s": case.target_s, "met": best < case.target_s, **extra}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", help="time only this structure (scene, bvh, grid, octree, kdtree, bsp)")
    parser.add_argument("--repeats", type=int, default=3, help="warm runs per case, the best is kept (default 3)")
    parser.add_argument("--json", type=Path, help="also write the rows as JSON to this file")
    parser.add_argument("--bunny", type=Path, default=BUNNY, help=f"the Stanford bunny (default {BUNNY})")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    rows = []
    for case in cases(args.bunny):
        if args.only and case.structure != args.only:
            continue
        row = time_case(case, args.repeats)
        rows.append(row)
        details = ", ".join(f"{k} {v}" for k, v in row.items()
                            if k not in {"case", "structure", "cold_s", "best_s", "target_s", "met"})
        print(f"{row['case']:<48} {row['best_s']:8.3f} s (cold {row['cold_s']:.3f} s)  "
              f"target < {row['target_s']} s: {'met' if row['met'] else 'NOT met'}  {details}", flush=True)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
