"""The BVH for whole images: its packed form and its two FindIntersections, compiled.

The reference recurses; here each recursive call is a *frame* on an explicit
stack holding what the call holds: its node, its own ``min_t`` and shape (the
slides keep a local minimum per call), and how far it has got through its
children.  A frame that finishes hands its result to the frame below, which
keeps it if it is closer, exactly as ``{ t , shape } = FindIntersection(...)``
followed by ``if( t < min_t )`` does.  The counters are the reference's:

- ``node_visits``: calls of FindIntersection (frames pushed);
- ``box_tests``: every slab test, the root's included;
- ``primitive_tests``: every ``Intersect( ray , shape )``;
- ``early_exits``: children skipped by ``if( min_t < bv_t ) break``.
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
    from raycaster.structures.base import NodeView
    from raycaster.structures.bvh import BVH

__all__ = ["PackedBVH", "layout", "pack", "trace_many"]


@dataclass(frozen=True, eq=False)
class PackedBVH(Packed):
    """The arrays the traversal kernel reads, laid out so that a node visit
    touches few cache lines and a leaf's triangles lie side by side.

    Attributes
    ----------
    info : (nodes, 6) int ndarray
        Per node, in the order of :func:`layout`: its children are
        ``children[info[k, 0]:info[k, 1]]``, its primitives rows
        ``info[k, 2]:info[k, 3]`` of ``triangles``; ``info[k, 4]`` is 1 if its box
        is empty, ``info[k, 5]`` its id in the structure.
    lo, hi : (nodes, 3) float ndarray
        Each node's (padded) box.
    children : int ndarray
        The children of every node, node after node.
    triangles : (references, 17) float ndarray
        One row per primitive reference, in node order (see :mod:`raycaster.batch.kernels`).
    shapes : (references,) int ndarray
        The scene index of each row's primitive.
    depth : int
        The deepest node's depth (sizes the explicit stack).
    max_children : int
        The most children of one node.
    """

    info: NDArray[np.int64]
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    children: NDArray[np.int64]
    triangles: NDArray[np.float64]
    shapes: NDArray[np.int64]
    depth: int
    max_children: int

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The tuple the kernels take: ``(info, lo, hi, children, triangles, shapes)``."""
        return (self.info, self.lo, self.hi, self.children, self.triangles, self.shapes)

    def trace(self, rays: Rays, answers: Answers, params: Mapping[str, Any]) -> None:
        """:func:`trace_many` of the rays, with the ``ordering`` of ``params`` (either traversal, one tree)."""
        trace_many(self.arrays(), *rays, *triangle_constants(), bool(params["ordering"]), self.depth,
                   self.max_children, *answers)


def layout(nodes: list[NodeView]) -> list[int]:
    """The order nodes are stored in: depth first, but each node's children side
    by side (they are box-tested together), so a ray going down stays in a
    few cache lines.  The root comes first."""
    order, stack = [0], [0]
    while stack:
        kids = nodes[stack.pop()].children
        order += kids
        stack += reversed(kids)
    return order


@packer("bvh", "BVH traversal")
def pack(bvh: BVH) -> PackedBVH:
    """The arrays of a built 3D :class:`~raycaster.structures.bvh.BVH` (either ordering), from its ``nodes()``."""
    nodes = bvh.nodes()
    order = layout(nodes)                       # packed position -> node id
    position = np.empty(len(nodes), dtype=np.int64)
    position[order] = np.arange(len(nodes))
    laid = [nodes[k] for k in order]
    child_start = offsets([len(n.children) for n in laid])
    prim_start = offsets([len(n.primitives) for n in laid])
    info = np.empty((len(laid), 6), dtype=np.int64)
    info[:, 0], info[:, 1] = child_start[:-1], child_start[1:]
    info[:, 2], info[:, 3] = prim_start[:-1], prim_start[1:]
    info[:, 4] = [n.bounds.is_empty for n in laid]
    info[:, 5] = order                          # the node's own id: ties in bv_t go to the smaller
    children = np.fromiter((position[c] for n in laid for c in n.children), dtype=np.int64,
                           count=int(child_start[-1]))
    shapes = np.fromiter((p for n in laid for p in n.primitives), dtype=np.int64, count=int(prim_start[-1]))
    dim = bvh.scene.dim
    return PackedBVH(info, np.array([n.bounds.lo for n in laid], dtype=np.float64).reshape(len(laid), dim),
                     np.array([n.bounds.hi for n in laid], dtype=np.float64).reshape(len(laid), dim), children,
                     rows_of(bvh.scene, shapes), shapes, depth=max((n.depth for n in nodes), default=0),
                     max_children=max(int(np.diff(child_start).max(initial=0)), 1))


@njit(inline="always")
def _test_shapes(node: int, pk: tuple, ray: tuple, parallel: float, inside: float,
                 fused: bool) -> tuple[float, int, int]:
    """``foreach shape in node``: the nearest of the node's own shapes
    ``(t, shape, tests)``, ``(NaN, -1, tests)`` if none is hit."""
    info, tris, shapes = pk[0], pk[4], pk[5]
    best_t, best_p = np.nan, -1
    first, last = info[node, 2], info[node, 3]
    for k in range(first, last):
        shape = shapes[k]
        t = test_triangle(tris, k, ray, parallel, inside, fused)
        if t == t and compiled_closer(t, shape, best_t, best_p):
            best_t, best_p = t, shape
    return best_t, best_p, last - first


@njit
def trace_ordered(pk: tuple, ray: tuple, parallel: float, inside: float, fused: bool, f_t: np.ndarray,
                  f_p: np.ndarray, f_k: np.ndarray, f_n: np.ndarray, c_t: np.ndarray,
                  c_node: np.ndarray) -> tuple[float, int, int, int, int, int]:
    """Ordering: test the root's box, then the slide's second FindIntersection.

    ``ray`` is ``(ox, oy, oz, dx, dy, dz, ix, iy, iz, t_min, t_max, pad)``; the
    ``f_*`` arrays are the frames (a call's own ``min_t``, shape, next child,
    children hit), ``c_*`` each frame's children sorted by ``bv_t``
    (``max_children`` slots a frame).  Returns ``(t, primitive, node_visits,
    box_tests, primitive_tests, early_exits)``; ``(inf, -1, ...)`` on a miss."""
    info, lo, hi, children = pk[0], pk[1], pk[2], pk[3]
    width = c_t.shape[0] // f_t.shape[0]
    visits, box_tests, tests, exits = 0, 1, 0, 0
    ok, _ = slab3(lo, hi, info, 0, ray)
    if not ok:
        return np.inf, -1, visits, box_tests, tests, exits
    top, node = 0, 0
    while True:
        if node >= 0:                       # enter `node`: a new call of FindIntersection
            visits += 1
            t, p, n = _test_shapes(node, pk, ray, parallel, inside, fused)
            f_t[top], f_p[top] = t, p
            tests += n
            base, n = top * width, 0
            for k in range(info[node, 0], info[node, 1]):
                child = children[k]
                box_tests += 1
                ok, t_box = slab3(lo, hi, info, child, ray)
                if ok:                      # insert, keeping (bv_t, child) sorted front to back
                    m = n
                    while m > 0 and (c_t[base + m - 1] > t_box
                                     or (c_t[base + m - 1] == t_box and info[c_node[base + m - 1], 5] > info[child, 5])):
                        c_t[base + m], c_node[base + m] = c_t[base + m - 1], c_node[base + m - 1]
                        m -= 1
                    c_t[base + m], c_node[base + m] = t_box, child
                    n += 1
            f_k[top], f_n[top] = 0, n
            node = -1
        k, n, base = f_k[top], f_n[top], top * width
        if k < n:
            if f_p[top] >= 0 and f_t[top] < c_t[base + k]:   # if( min_t < bv_t[child] ) break
                exits += n - k
                f_k[top] = n
            else:                                           # FindIntersection( ray , child )
                f_k[top] = k + 1
                node = c_node[base + k]
                top += 1
                continue
        t, p = f_t[top], f_p[top]                           # return { min_t , min_shape }
        if top == 0:
            return (t if p >= 0 else np.inf), p, visits, box_tests, tests, exits
        top -= 1
        if p >= 0 and compiled_closer(t, p, f_t[top], f_p[top]):
            f_t[top], f_p[top] = t, p


@njit
def trace_rejection(pk: tuple, ray: tuple, parallel: float, inside: float, fused: bool, f_node: np.ndarray,
                    f_t: np.ndarray, f_p: np.ndarray, f_k: np.ndarray) -> tuple[float, int, int, int, int, int]:
    """Trivial rejection: the slide's first FindIntersection (a box test first in every call)."""
    info, lo, hi, children = pk[0], pk[1], pk[2], pk[3]
    visits, box_tests, tests = 0, 0, 0
    top, node = -1, 0
    while True:
        if node >= 0:                       # a call of FindIntersection( ray , node )
            visits += 1
            box_tests += 1
            ok, _ = slab3(lo, hi, info, node, ray)
            if ok:
                top += 1
                f_node[top] = node
                t, p, n = _test_shapes(node, pk, ray, parallel, inside, fused)
                f_t[top], f_p[top] = t, p
                tests += n
                f_k[top] = info[node, 0]
            elif top < 0:                   # the root's box was missed
                return np.inf, -1, visits, box_tests, tests, 0
            node = -1
        k = f_k[top]
        if k < info[f_node[top], 1]:    # for each child_node of node
            f_k[top] = k + 1
            node = children[k]
            continue
        t, p = f_t[top], f_p[top]
        if top == 0:
            return (t if p >= 0 else np.inf), p, visits, box_tests, tests, 0
        top -= 1
        if p >= 0 and compiled_closer(t, p, f_t[top], f_p[top]):
            f_t[top], f_p[top] = t, p


@njit(parallel=True)
def trace_many(pk: tuple, origins: np.ndarray, directions: np.ndarray, inverses: np.ndarray,
               t_mins: np.ndarray, t_maxs: np.ndarray, tolerance: float, pad: float, inside: float,
               fused: bool, ordering: bool, depth: int, max_children: int, t_out: np.ndarray, p_out: np.ndarray,
               counts: np.ndarray) -> None:
    """Trace every ray (rows of ``origins``/``directions``), in chunks across threads.

    ``pk`` is :meth:`PackedBVH.arrays`; ``tolerance``, ``pad``, ``inside`` and ``fused``
    are :func:`~raycaster.batch.kernels.triangle_constants`.  Writes ``t_out`` (inf
    on a miss), ``p_out`` (-1 on a miss) and ``counts`` (a row of counters a ray)."""
    count = origins.shape[0]
    chunk = 256
    frames = depth + 2
    for c in prange((count + chunk - 1) // chunk):
        f_node = np.empty(frames, dtype=np.int64)
        f_t = np.empty(frames)
        f_p = np.empty(frames, dtype=np.int64)
        f_k = np.empty(frames, dtype=np.int64)
        f_n = np.empty(frames, dtype=np.int64)
        c_t = np.empty(frames * max_children)
        c_node = np.empty(frames * max_children, dtype=np.int64)
        for r in range(c * chunk, min(count, (c + 1) * chunk)):
            ray = ray_of(r, origins, directions, inverses, t_mins, t_maxs, pad)
            parallel = parallel_of(ray, tolerance, fused)
            if ordering:
                t, p, visits, box_tests, tests, exits = trace_ordered(pk, ray, parallel, inside, fused, f_t, f_p, f_k,
                                                                      f_n, c_t, c_node)
            else:
                t, p, visits, box_tests, tests, exits = trace_rejection(pk, ray, parallel, inside, fused, f_node,
                                                                        f_t, f_p, f_k)
            t_out[r], p_out[r] = t, p
            counts[r, NODE_VISITS], counts[r, BOX_TESTS] = visits, box_tests
            counts[r, PRIMITIVE_TESTS], counts[r, EARLY_EXITS] = tests, exits
