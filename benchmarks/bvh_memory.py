"""Memory of a built BVH, in bytes per triangle (issue 15, family 7: "Scale").

Run from the repository root, one mesh per process (the peak is the process's)::

    .venv/bin/python benchmarks/bvh_memory.py 6        # displaced_icosphere(6): 81,920 triangles
    prlimit --as=8000000000 .venv/bin/python benchmarks/bvh_memory.py 8   # 1.3M triangles

Prints the resident memory (RSS, from ``/proc/self/status``) the BVH keeps after
its build and the peak during it, both over the RSS with the scene built, and the
build's wall time.  ``--nodes`` also reads every node once through ``nodes()``.
"""

from __future__ import annotations

import argparse
import gc
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from raycaster import meshes  # noqa: E402
from raycaster.scene import Scene  # noqa: E402
from raycaster.structures import build  # noqa: E402


def rss() -> tuple[int, int]:
    """``(current, peak)`` resident memory of this process, in bytes."""
    fields = dict(line.split(":", 1) for line in Path("/proc/self/status").read_text().splitlines() if ":" in line)
    return int(fields["VmRSS"].split()[0]) * 1024, int(fields["VmHWM"].split()[0]) * 1024


def reset_peak() -> None:
    """Start the peak again from the current RSS (Linux: ``/proc/self/clear_refs``)."""
    Path("/proc/self/clear_refs").write_text("5")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("subdivisions", type=int, help="of the displaced icosphere (6: 82k, 8: 1.3M triangles)")
    parser.add_argument("--nodes", action="store_true", help="also read every node once through nodes()")
    args = parser.parse_args(argv)
    scene = Scene.from_trimesh(meshes.displaced_icosphere(args.subdivisions))
    scene.box_lo, scene.box_hi, scene.centroids  # noqa: B018  (the scene's arrays, made before measuring)
    build("bvh", Scene.from_trimesh(meshes.icosphere(3)))          # the compiled builder, loaded
    gc.collect()
    before, _ = rss()
    reset_peak()
    start = time.perf_counter()
    bvh = build("bvh", scene)
    seconds = time.perf_counter() - start
    gc.collect()
    after, peak = rss()
    n = len(scene)
    arrays = getattr(bvh, "arrays", None)
    print(f"{n} triangles, {len(bvh.nodes())} nodes, build {seconds:.2f} s: keeps {(after - before) / n:.0f} B/triangle "
          f"(RSS), peak {(peak - before) / n:.0f} B/triangle"
          + (f"; arrays {arrays.nbytes / n:.0f} B/triangle" if arrays is not None else ""), flush=True)
    if args.nodes:
        reset_peak()
        start = time.perf_counter()
        count = sum(len(node.primitives) for node in bvh.nodes())
        _, peak = rss()
        print(f"nodes() read once: {time.perf_counter() - start:.2f} s, {count} primitives, "
              f"peak {(peak - after) / n:.0f} B/triangle over the built BVH")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
