"""The BVH for whole images: its packed form, and the driver of its compiled
FindIntersections (:mod:`raycaster.batch.bvh_traversal`) over a batch of rays.

Every node is one row of ``nodes``, one cache line: its box, and where its
children and its shapes are; a node's children lie side by side, so a node
visit tests two neighbouring rows, and the child entered next is already in
the cache.  The rays are traced in chunks, handed to the threads one at a time
as they finish the last (:func:`~raycaster.batch.jit.run_chunks`), so the
answers never depend on how many threads run.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np
from numpy.typing import NDArray

from raycaster.batch.bvh_nearer import chunk_nearer_first
from raycaster.batch.bvh_traversal import MAX_CHILDREN, trace_ordered, trace_rejection
from raycaster.batch.jit import njit, run_chunks
from raycaster.batch.kernels import parallel_of, ray_of, triangle_constants
from raycaster.batch.packing import Answers, Packed, Rays, offsets, packer, rows_of
from raycaster.batch.result import BOX_TESTS, EARLY_EXITS, NODE_VISITS, PRIMITIVE_TESTS

if TYPE_CHECKING:
    from raycaster.structures.base import NodeView
    from raycaster.structures.bvh import BVH

__all__ = ["CHUNK", "PackedBVH", "layout", "pack", "trace_many"]

#: Rays a thread takes at a time.
CHUNK = 128


@dataclass(frozen=True, eq=False)
class PackedBVH(Packed):
    """The arrays the traversal kernels read, laid out so that a node visit
    touches few cache lines and a leaf's triangles lie side by side.

    Attributes
    ----------
    nodes : (nodes, 8) float ndarray
        One row a node, in the order of :func:`layout`, each row one 64-byte cache line:
        its (padded) box ``lo`` (0:3) and ``hi`` (3:6); columns 6 and 7 are integers (``links``).
    links : (nodes, 8) int ndarray
        The same memory as ``nodes`` read as int64; per node, at 6 its children (they are
        the ``count`` rows from ``first``) as ``first << 16 | count << 1 | empty`` (``empty``:
        its box is empty), at 7 its primitives' rows of ``triangles`` as ``first << 32 | count``
        (see :mod:`raycaster.batch.bvh_traversal`).
    ids : (nodes,) int ndarray
        Each row's node id in the structure (ties in ``bv_t`` go to the smaller).
    triangles : (references, 17) float ndarray
        One row per primitive reference, in node order (see :mod:`raycaster.batch.kernels`).
    shapes : (references,) int ndarray
        The scene index of each row's primitive.
    depth : int
        The deepest node's depth (sizes the explicit stack).
    max_children : int
        The most children of one node (two or fewer: :func:`~raycaster.batch.bvh_traversal.trace_nearer_first`).
    """

    nodes: NDArray[np.float64]
    links: NDArray[np.int64]
    ids: NDArray[np.int64]
    triangles: NDArray[np.float64]
    shapes: NDArray[np.int64]
    depth: int
    max_children: int

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The tuple the kernels take: ``(nodes, links, ids, triangles, shapes)``."""
        return (self.nodes, self.links, self.ids, self.triangles, self.shapes)

    @property
    def nbytes(self) -> int:
        """Memory of the arrays (``links`` is ``nodes``' memory: counted once)."""
        return int(self.nodes.nbytes + self.ids.nbytes + self.triangles.nbytes + self.shapes.nbytes)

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


@njit
def layout_rows(first_child: NDArray[np.int64], child_count: NDArray[np.int64]) -> NDArray[np.int64]:
    """:func:`layout` over the hierarchy's arrays (node ``i``'s children are
    ``first_child[i] ..`` ``+ child_count[i]``): packed position -> node id."""
    n = first_child.shape[0]
    order = np.empty(n, dtype=np.int64)
    stack = np.empty(n, dtype=np.int64)
    order[0], stack[0], filled, top = 0, 0, 1, 1
    while top > 0:
        top -= 1
        node = stack[top]
        first, count = first_child[node], child_count[node]
        for k in range(count):
            order[filled + k] = first + k
        filled += count
        for k in range(count - 1, -1, -1):
            stack[top] = first + k
            top += 1
    return order


def aligned_rows(count: int) -> NDArray[np.float64]:
    """A zeroed ``(count, 8)`` float array whose rows start on 64-byte boundaries (a row, a cache line)."""
    raw = np.zeros(count * 8 + 8)
    skip = (-raw.ctypes.data % 64) // 8
    return raw[skip:skip + count * 8].reshape(count, 8)


def node_rows(box: NDArray[np.float64], link: NDArray[np.int64]) -> tuple[NDArray[np.float64], ...]:
    """``(nodes, links, ids)`` of :class:`PackedBVH` from a row a node of ``box`` (lo, hi, empty, id)
    and ``link`` (first child's row or -1, children, first and end row of its shapes)."""
    if len(link) and int(link[:, 1].max()) > MAX_CHILDREN:
        raise ValueError(f"a BVH node has more than {MAX_CHILDREN} children: the compiled traversal cannot pack it")
    nodes = aligned_rows(len(box))
    links = nodes.view(np.int64)
    nodes[:, 0:6] = box[:, 0:6]
    first = np.where(link[:, 1] > 0, link[:, 0], 0)
    links[:, 6] = (first << 16) | (link[:, 1] << 1) | (box[:, 6] != 0.0)
    links[:, 7] = (link[:, 2] << 32) | (link[:, 3] - link[:, 2])
    return nodes, links, box[:, 7].astype(np.int64)


@packer("bvh", "BVH traversal")
def pack(bvh: BVH) -> PackedBVH:
    """The arrays of a built 3D :class:`~raycaster.structures.bvh.BVH` (either ordering),
    straight from its node arrays (``bvh.arrays``), in the order of :func:`layout`."""
    from raycaster.structures.base import thickness

    a = bvh.arrays
    first_child, child_count = a.first_child.astype(np.int64), a.child_count.astype(np.int64)
    order = layout_rows(first_child, child_count)            # packed position -> node id
    position = np.empty(len(order), dtype=np.int64)
    position[order] = np.arange(len(order))
    empty = (a.lo > a.hi).any(axis=1)
    margin = thickness(bvh.scene) if bvh.params["thicken"] else 0.0
    lo = np.where(empty[:, None], a.lo, a.lo - margin) if margin else a.lo
    hi = np.where(empty[:, None], a.hi, a.hi + margin) if margin else a.hi
    box = np.zeros((len(order), 8))
    box[:, 0:3], box[:, 3:6], box[:, 6], box[:, 7] = lo[order], hi[order], empty[order], order
    link = np.empty((len(order), 4), dtype=np.int64)
    kids = child_count[order]
    link[:, 0] = np.where(kids > 0, position[np.clip(first_child[order], 0, len(order) - 1)], -1)
    link[:, 1] = kids
    counts = a.prim_count.astype(np.int64)[order]
    prim_start = offsets(counts.tolist()) if len(counts) < 64 else np.concatenate([[0], np.cumsum(counts)])
    link[:, 2], link[:, 3] = prim_start[:-1], prim_start[1:]
    total = int(prim_start[-1])
    within = np.arange(total) - np.repeat(prim_start[:-1], counts)   # each shape's place in its node's range
    shapes = a.primitives.astype(np.int64)[np.repeat(a.prim_start.astype(np.int64)[order], counts) + within]
    return PackedBVH(*node_rows(box, link), rows_of(bvh.scene, shapes), shapes, depth=int(a.depth.max(initial=0)),
                     max_children=max(int(kids.max(initial=0)), 1))


def pack_from_nodes(bvh: BVH) -> PackedBVH:
    """:func:`pack` read node by node from ``bvh.nodes()`` (the plain form of the same layout; the tests' oracle)."""
    nodes = bvh.nodes()
    order = layout(nodes)                       # packed position -> node id
    position = np.empty(len(nodes), dtype=np.int64)
    position[order] = np.arange(len(nodes))
    laid = [nodes[k] for k in order]
    prim_start = offsets([len(n.primitives) for n in laid])
    box = np.zeros((len(laid), 8))
    if laid:
        box[:, 0:3] = np.array([n.bounds.lo for n in laid], dtype=np.float64).reshape(len(laid), -1)
        box[:, 3:6] = np.array([n.bounds.hi for n in laid], dtype=np.float64).reshape(len(laid), -1)
    box[:, 6] = [n.bounds.is_empty for n in laid]
    box[:, 7] = order                           # the node's own id: ties in bv_t go to the smaller
    link = np.empty((len(laid), 4), dtype=np.int64)
    link[:, 0] = [position[n.children[0]] if n.children else -1 for n in laid]
    link[:, 1] = [len(n.children) for n in laid]
    link[:, 2], link[:, 3] = prim_start[:-1], prim_start[1:]
    shapes = np.fromiter((p for n in laid for p in n.primitives), dtype=np.int64, count=int(prim_start[-1]))
    return PackedBVH(*node_rows(box, link), rows_of(bvh.scene, shapes), shapes,
                     depth=max((n.depth for n in nodes), default=0), max_children=max(int(link[:, 1].max(initial=0)), 1))


def trace_many(pk: tuple, origins: np.ndarray, directions: np.ndarray, inverses: np.ndarray,
               t_mins: np.ndarray, t_maxs: np.ndarray, tolerance: float, pad: float, inside: float,
               fused: bool, ordering: bool, depth: int, max_children: int, t_out: np.ndarray, p_out: np.ndarray,
               counts: np.ndarray) -> None:
    """Trace every ray (rows of ``origins``/``directions``), :data:`CHUNK` rays at a time across threads
    (:func:`~raycaster.batch.jit.run_chunks`), with the traversal ``ordering`` and the tree's ``max_children``
    choose: :func:`~raycaster.batch.bvh_nearer.chunk_nearer_first`, :func:`chunk_ordered` or
    :func:`chunk_rejection`.

    ``pk`` is :meth:`PackedBVH.arrays`; ``tolerance``, ``pad``, ``inside`` and ``fused``
    are :func:`~raycaster.batch.kernels.triangle_constants`.  Writes ``t_out`` (inf
    on a miss), ``p_out`` (-1 on a miss) and ``counts`` (a row of counters a ray)."""
    kernel = chunk_rejection if not ordering else chunk_nearer_first if max_children <= 2 else chunk_ordered
    run_chunks(kernel, origins.shape[0], CHUNK, pk, origins, directions, inverses, t_mins, t_maxs, tolerance, pad,
               inside, fused, depth, max_children, t_out, p_out, counts)


@njit(inline="always")
def store(r: int, answer: tuple, t_out: np.ndarray, p_out: np.ndarray, counts: np.ndarray) -> None:
    """Write ray ``r``'s answer ``(t, primitive, node_visits, box_tests, primitive_tests, early_exits)``."""
    t_out[r], p_out[r] = answer[0], answer[1]
    counts[r, NODE_VISITS], counts[r, BOX_TESTS] = answer[2], answer[3]
    counts[r, PRIMITIVE_TESTS], counts[r, EARLY_EXITS] = answer[4], answer[5]


@njit(nogil=True, error_model="numpy")
def chunk_ordered(pk: tuple, origins: np.ndarray, directions: np.ndarray, inverses: np.ndarray,
                  t_mins: np.ndarray, t_maxs: np.ndarray, tolerance: float, pad: float, inside: float,
                  fused: bool, depth: int, max_children: int, t_out: np.ndarray, p_out: np.ndarray,
                  counts: np.ndarray, first: int, last: int) -> None:
    """Rays ``first:last`` with :func:`~raycaster.batch.bvh_traversal.trace_ordered`, a call a ray."""
    frames = depth + 2
    f_t, f_p = np.empty(frames), np.empty(frames, dtype=np.int64)
    f_k, f_n = np.empty(frames, dtype=np.int64), np.empty(frames, dtype=np.int64)
    c_t, c_node = np.empty(frames * max_children), np.empty(frames * max_children, dtype=np.int64)
    for r in range(first, last):
        ray = ray_of(r, origins, directions, inverses, t_mins, t_maxs, pad)
        store(r, trace_ordered(pk, ray, parallel_of(ray, tolerance, fused), inside, fused, f_t, f_p, f_k, f_n, c_t,
                               c_node), t_out, p_out, counts)


@njit(nogil=True, error_model="numpy")
def chunk_rejection(pk: tuple, origins: np.ndarray, directions: np.ndarray, inverses: np.ndarray,
                    t_mins: np.ndarray, t_maxs: np.ndarray, tolerance: float, pad: float, inside: float,
                    fused: bool, depth: int, max_children: int, t_out: np.ndarray, p_out: np.ndarray,
                    counts: np.ndarray, first: int, last: int) -> None:
    """Rays ``first:last`` with :func:`~raycaster.batch.bvh_traversal.trace_rejection`, a call a ray."""
    frames = depth + 2
    f_node, f_t = np.empty(frames, dtype=np.int64), np.empty(frames)
    f_p, f_k = np.empty(frames, dtype=np.int64), np.empty(frames, dtype=np.int64)
    for r in range(first, last):
        ray = ray_of(r, origins, directions, inverses, t_mins, t_maxs, pad)
        store(r, trace_rejection(pk, ray, parallel_of(ray, tolerance, fused), inside, fused, f_node, f_t, f_p, f_k),
              t_out, p_out, counts)
