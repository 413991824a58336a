"""Vectorised traversals for whole images: the same answers and counters as the
reference ``intersect``, ray for ray, many rays a call.

>>> import numpy as np
>>> from raycaster import Scene, Segment, build
>>> bvh = build("bvh", Scene([Segment((1, -1), (1, 1)), Segment((2, -1), (2, 1))]))
>>> result = bvh.intersect_many(np.zeros((3, 2)), [(1, 0), (1, 0.5), (-1, 0)], method="reference")
>>> result.t.tolist(), result.primitive.tolist()   # a miss is t = inf, primitive -1
([1.0, 1.0, inf], [0, 0, -1])

:meth:`Structure.intersect_many <raycaster.structures.base.Structure.intersect_many>`
(documented there) calls the one driver, :func:`raycaster.batch.driver.intersect_many`.
Each structure's module here supplies only its packed form and its compiled
kernel (the contract: :mod:`raycaster.batch.packing`): :mod:`~raycaster.batch.naive`,
:mod:`~raycaster.batch.bvh`, :mod:`~raycaster.batch.grid`, :mod:`~raycaster.batch.octree`,
:mod:`~raycaster.batch.kdtree` and :mod:`~raycaster.batch.bsp`; importing this
package registers them.  numba (the optional extra ``fast``) compiles the
kernels; without it the same results come from the reference, one ray at a time.
"""

from raycaster.batch import bsp, bvh, grid, kdtree, naive, octree  # noqa: F401  (each registers its packer)
from raycaster.batch.driver import compiled_path, intersect_many, reference_many
from raycaster.batch.jit import HAVE_NUMBA
from raycaster.batch.kernels import compiled_closer
from raycaster.batch.memory import packed_bytes
from raycaster.batch.packing import Packed, pack
from raycaster.batch.result import BatchResult, check_rays

__all__ = ["BatchResult", "HAVE_NUMBA", "Packed", "check_rays", "compiled_closer", "compiled_path",
           "intersect_many", "pack", "packed_bytes", "reference_many"]
