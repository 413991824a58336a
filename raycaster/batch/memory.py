"""How much memory a structure takes, measured as the flat arrays its compiled
traversal reads (nodes or cells, primitive references, the triangles' rows)."""

from __future__ import annotations

from typing import Any


def packed_bytes(structure: Any) -> int | None:
    """Bytes of ``structure``'s packed arrays; ``None`` where there is no packed
    form (2D scenes, spheres: the reference traverses Python objects)."""
    from raycaster.batch.dispatch import compiled_path

    if not compiled_path(structure):
        return None
    kind = structure.kind
    if kind == "naive":
        from raycaster.batch.pack import pack_triangles

        return int(pack_triangles(structure.scene).nbytes)
    if kind == "bvh":
        from raycaster.batch.pack import pack as pack_any
    elif kind == "grid":
        from raycaster.batch.grid import pack_grid as pack_any
    elif kind == "octree":
        from raycaster.batch.octree import pack_octree as pack_any
    elif kind == "kdtree":
        from raycaster.batch.kdtree import pack as pack_any
    elif kind == "bsp":
        from raycaster.batch.bsp import pack as pack_any
    else:
        return None
    return int(sum(a.nbytes for a in pack_any(structure).arrays() if hasattr(a, "nbytes")))
