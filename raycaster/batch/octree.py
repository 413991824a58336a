"""The octree for whole images: its packed form and its FindIntersection and Traverse, compiled.

The reference (:meth:`raycaster.structures.octree.Octree.intersect`) recurses,
sharing one ``min_t`` between all calls.  Here the pending calls are entries
``(cell, cell_t)`` on an explicit stack: a node's hit children are sorted front
to back by ``cell_t`` (ties: child order), exactly as the reference sorts
them, and pushed far to near, so the nearest is popped, and its whole subtree
traversed, before the next sibling: the reference's order of calls.

The bail-out ``if( min_t < cell_t[child_cell] ) break`` is checked as each
entry is popped.  That prunes what the reference prunes: once it holds for a
child, it holds for every later sibling too (their ``cell_t`` is no smaller
and nothing is traversed between them, so ``min_t`` does not change), and the
reference counts one early exit for each of them, as this does.

The counters are the reference's:

- ``node_visits``: calls of Traverse (entries popped and not pruned);
- ``box_tests``: every slab test, the root's included;
- ``primitive_tests``: every ``Intersect( ray , shape )`` (leaves have no mailbox);
- ``early_exits``: children skipped by the bail-out.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np
from numpy.typing import NDArray

from raycaster.batch.jit import njit, prange
from raycaster.batch.kernels import compiled_closer, parallel_of, ray_of, slab3, test_triangle, triangle_constants
from raycaster.batch.packing import Answers, Packed, Rays, offsets, packer, rows_of
from raycaster.batch.result import BOX_TESTS, EARLY_EXITS, NODE_VISITS, PRIMITIVE_TESTS

if TYPE_CHECKING:
    from raycaster.structures.octree import Octree

__all__ = ["PackedOctree", "pack", "trace_many"]


@dataclass(frozen=True, eq=False)
class PackedOctree(Packed):
    """The arrays the octree kernel reads, taken from the built tree as it stands
    (its padded boxes, children and leaves), nodes in the tree's own breadth-first order.

    Attributes
    ----------
    info : (nodes, 5) int ndarray
        Per node: its children are ``children[info[k, 0]:info[k, 1]]`` (none for
        a leaf), its primitives rows ``info[k, 2]:info[k, 3]`` of ``triangles``;
        ``info[k, 4]`` is 1 if its box is empty (never, for an octree).
    lo, hi : (nodes, 3) float ndarray
        Each node's padded box, what the reference tests rays against.
    children : int ndarray
        The children of every node, node after node, in the reference's order.
    triangles : (references, 17) float ndarray
        One row per primitive reference, leaf after leaf (see :mod:`raycaster.batch.kernels`).
    shapes : (references,) int ndarray
        The scene index of each row's primitive.
    stack : int
        The most entries the traversal's stack can hold.
    max_children : int
        The most children of one node (8).
    """

    info: NDArray[np.int64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    children: NDArray[np.int64]
    triangles: NDArray[np.float64]
    shapes: NDArray[np.int64]
    stack: int
    max_children: int

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The tuple the kernel takes: ``(info, lo, hi, children, triangles, shapes)``."""
        return (self.info, self.lo, self.hi, self.children, self.triangles, self.shapes)

    def trace(self, rays: Rays, answers: Answers, params: Mapping[str, Any]) -> None:
        """:func:`trace_many` of the rays (an empty scene has no root: every ray misses, counting nothing)."""
        if len(self.info):
            trace_many(self.arrays(), *rays, *triangle_constants(), self.stack, self.max_children, *answers)


@packer("octree", "octree traversal")
def pack(tree: Octree) -> PackedOctree:
    """The arrays of a built 3D :class:`~raycaster.structures.octree.Octree`, from its ``nodes()``
    and its :attr:`~raycaster.structures.octree.Octree.padded_boxes`."""
    nodes, boxes = tree.nodes(), tree.padded_boxes
    child_start = offsets([len(n.children) for n in nodes])
    prim_start = offsets([len(n.primitives) for n in nodes])
    info = np.empty((len(nodes), 5), dtype=np.int64)
    info[:, 0], info[:, 1] = child_start[:-1], child_start[1:]
    info[:, 2], info[:, 3] = prim_start[:-1], prim_start[1:]
    lo = np.array([box.lo for box in boxes], dtype=np.float64).reshape(len(nodes), 3)
    hi = np.array([box.hi for box in boxes], dtype=np.float64).reshape(len(nodes), 3)
    info[:, 4] = np.any(lo > hi, axis=1)                  # box.is_empty, every box at once
    children = np.fromiter((c for n in nodes for c in n.children), dtype=np.int64, count=int(child_start[-1]))
    shapes = np.fromiter((p for n in nodes for p in n.primitives), dtype=np.int64, count=int(prim_start[-1]))
    widest = max(int(np.diff(child_start).max(initial=0)), 1)
    # Each interior node popped pushes at most `widest` entries, one level down.
    depth = max((n.depth for n in nodes), default=0)
    return PackedOctree(info, lo, hi, children,
                        rows_of(tree.scene, shapes), shapes, stack=1 + depth * widest, max_children=widest)


@njit
def trace_octree(pk: tuple, ray: tuple, parallel: float, inside: float, fused: bool, s_node: np.ndarray,
                 s_t: np.ndarray, c_node: np.ndarray, c_t: np.ndarray) -> tuple[float, int, int, int, int, int]:
    """FindIntersection( ray , tree ) for one ray.

    ``pk`` is :meth:`PackedOctree.arrays`; ``ray`` is
    ``(ox, oy, oz, dx, dy, dz, ix, iy, iz, t_min, t_max, pad)``; ``s_*`` the
    stack (a cell and its ``cell_t``), ``c_*`` scratch for one node's sorted
    children.  Returns ``(t, primitive, node_visits, box_tests,
    primitive_tests, early_exits)``; ``(inf, -1, ...)`` on a miss."""
    info, lo, hi, children, tris, shapes = pk[0], pk[1], pk[2], pk[3], pk[4], pk[5]
    visits, box_tests, tests, exits = 0, 1, 0, 0
    best_t, best_p = np.inf, -1                             # { min_t , first_shape } = { inf , NULL }
    ok, t_root = slab3(lo, hi, info, 0, ray)                # if( intersect( ray , tree.root.box ) )
    if not ok:
        return np.inf, -1, visits, box_tests, tests, exits
    s_node[0], s_t[0], top = 0, t_root, 1                   # Traverse( ray , tree.root , min_t , first_shape )
    while top > 0:
        top -= 1
        node, cell_t = s_node[top], s_t[top]
        if best_p >= 0 and best_t < cell_t:                 # if( min_t < cell_t[child_cell] ) break
            exits += 1
            continue
        visits += 1
        if info[node, 0] == info[node, 1]:                  # if( node is a leaf )
            for k in range(info[node, 2], info[node, 3]):   # foreach shape in node
                shape = shapes[k]
                tests += 1
                t = test_triangle(tris, k, ray, parallel, inside, fused)   # t = Intersect( ray , shape )
                if t == t and compiled_closer(t, shape, best_t, best_p):          # if( t < min_t )
                    best_t, best_p = t, shape
            continue
        n = 0
        for k in range(info[node, 0], info[node, 1]):       # foreach child_cell of node
            child = children[k]
            box_tests += 1
            ok, t_box = slab3(lo, hi, info, child, ray)     # cell_t[child_cell] = intersect( ray , child_cell.box )
            if ok:                                          # insert, keeping cell_t sorted (ties: child order)
                m = n
                while m > 0 and c_t[m - 1] > t_box:
                    c_t[m], c_node[m] = c_t[m - 1], c_node[m - 1]
                    m -= 1
                c_t[m], c_node[m] = t_box, child
                n += 1
        for m in range(n - 1, -1, -1):                      # for each intersected child_cell, near first
            s_node[top], s_t[top] = c_node[m], c_t[m]
            top += 1
    return (best_t if best_p >= 0 else np.inf), best_p, visits, box_tests, tests, exits


@njit(parallel=True)
def trace_many(pk: tuple, origins: np.ndarray, directions: np.ndarray, inverses: np.ndarray,
               t_mins: np.ndarray, t_maxs: np.ndarray, tolerance: float, pad: float, inside: float,
               fused: bool, stack: int, max_children: int, t_out: np.ndarray, p_out: np.ndarray,
               counts: np.ndarray) -> None:
    """Trace every ray (rows of ``origins``/``directions``), in chunks across threads.

    ``tolerance``, ``pad``, ``inside`` and ``fused`` are :func:`~raycaster.batch.kernels.triangle_constants`,
    ``stack`` the most entries the stack can hold.  Writes ``t_out`` (inf on a miss), ``p_out`` (-1 on a
    miss) and ``counts`` (a row of counters a ray)."""
    count = origins.shape[0]
    chunk = 256
    for c in prange((count + chunk - 1) // chunk):
        s_node = np.empty(stack, dtype=np.int64)
        s_t = np.empty(stack)
        c_node = np.empty(max_children, dtype=np.int64)
        c_t = np.empty(max_children)
        for r in range(c * chunk, min(count, (c + 1) * chunk)):
            ray = ray_of(r, origins, directions, inverses, t_mins, t_maxs, pad)
            parallel = parallel_of(ray, tolerance, fused)
            t, p, visits, box_tests, tests, exits = trace_octree(pk, ray, parallel, inside, fused, s_node, s_t,
                                                                 c_node, c_t)
            t_out[r], p_out[r] = t, p
            counts[r, NODE_VISITS], counts[r, BOX_TESTS] = visits, box_tests
            counts[r, PRIMITIVE_TESTS], counts[r, EARLY_EXITS] = tests, exits
