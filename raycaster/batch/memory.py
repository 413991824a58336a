"""How much memory a structure takes, measured as the flat arrays its compiled
traversal reads (nodes or cells, primitive references, the triangles' rows)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from raycaster.batch.driver import compiled_path

if TYPE_CHECKING:
    from raycaster.structures.base import Structure


def packed_bytes(structure: Structure) -> int | None:
    """Bytes of ``structure``'s packed arrays (:attr:`Packed.nbytes <raycaster.batch.packing.Packed.nbytes>`);
    ``None`` where there is no packed form (2D scenes, spheres: the reference traverses Python objects)."""
    return structure.packed.nbytes if compiled_path(structure) else None
