"""Vectorised traversals for whole images: the same answers and counters as the
reference ``intersect``, ray for ray, many rays a call.

>>> import numpy as np
>>> from raycaster import Scene, Segment, build
>>> bvh = build("bvh", Scene([Segment((1, -1), (1, 1)), Segment((2, -1), (2, 1))]))
>>> result = bvh.intersect_many(np.zeros((3, 2)), [(1, 0), (1, 0.5), (-1, 0)], method="reference")
>>> result.t.tolist(), result.primitive.tolist()   # a miss is t = inf, primitive -1
([1.0, 1.0, inf], [0, 0, -1])

The k-d tree and the BSP tree have theirs too (``kdtree.intersect_many``,
``bsp.intersect_many``: :mod:`raycaster.batch.kdtree`, :mod:`raycaster.batch.bsp`),
and so have the uniform grid and the octree (``grid.intersect_many``,
``octree.intersect_many``: :mod:`raycaster.batch.grid`, :mod:`raycaster.batch.octree`).

numba (the optional extra ``fast``) compiles the BVH's traversal; without it
the same results come from the reference, one ray at a time.
"""

from raycaster.batch.bsp import intersect_many as bsp_intersect_many
from raycaster.batch.bvh import compiled_path, intersect_many, reference_many
from raycaster.batch.grid import intersect_many as grid_intersect_many
from raycaster.batch.jit import HAVE_NUMBA
from raycaster.batch.kdtree import intersect_many as kdtree_intersect_many
from raycaster.batch.octree import intersect_many as octree_intersect_many
from raycaster.batch.result import BatchResult, check_rays

__all__ = ["BatchResult", "HAVE_NUMBA", "bsp_intersect_many", "check_rays", "compiled_path", "grid_intersect_many",
           "intersect_many", "kdtree_intersect_many", "octree_intersect_many", "reference_many"]
