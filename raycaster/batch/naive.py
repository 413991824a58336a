"""The naive loop for whole images: its packed form and its kernel.

For each ray, ``for each primitive in scene``: ``t = Intersect( ray , primitive )``,
keep the closest (ties to the smaller index, :func:`~raycaster.batch.kernels.compiled_closer`).
The same hits as the reference ``naive.intersect``, and its one counter:
``primitive_tests`` is the scene's size for every ray.  The baseline the
structures are measured against.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np
from numpy.typing import NDArray

from raycaster.batch.jit import njit, prange
from raycaster.batch.kernels import compiled_closer, parallel_of, ray_of, test_triangle, triangle_constants
from raycaster.batch.packing import Answers, Packed, Rays, pack_triangles, packer
from raycaster.batch.result import PRIMITIVE_TESTS

if TYPE_CHECKING:
    from raycaster.structures.naive import Naive

__all__ = ["PackedNaive", "pack", "trace_many"]


@dataclass(frozen=True, eq=False)
class PackedNaive(Packed):
    """The scene's triangles, one row each (see :mod:`raycaster.batch.kernels`).

    Attributes
    ----------
    triangles : (primitives, 17) float ndarray
    """

    triangles: NDArray[np.float64]

    def arrays(self) -> tuple[np.ndarray, ...]:
        """``(triangles,)``."""
        return (self.triangles,)

    def trace(self, rays: Rays, answers: Answers, params: Mapping[str, Any]) -> None:
        """:func:`trace_many` of the rays."""
        trace_many(self.triangles, *rays, *triangle_constants(), *answers)


@packer("naive", "naive loop")
def pack(naive: Naive) -> PackedNaive:
    """The triangles of a built :class:`~raycaster.structures.naive.Naive`."""
    return PackedNaive(pack_triangles(naive.scene))


@njit(parallel=True)
def trace_many(tris: np.ndarray, origins: np.ndarray, directions: np.ndarray, inverses: np.ndarray,
               t_mins: np.ndarray, t_maxs: np.ndarray, tolerance: float, pad: float, inside: float,
               fused: bool, t_out: np.ndarray, p_out: np.ndarray, counts: np.ndarray) -> None:
    """Every ray against every triangle row of ``tris``; writes ``t_out`` (inf on a miss), ``p_out`` (-1)
    and ``counts`` (only ``primitive_tests``, the scene's size)."""
    for r in prange(origins.shape[0]):
        ray = ray_of(r, origins, directions, inverses, t_mins, t_maxs, pad)
        parallel = parallel_of(ray, tolerance, fused)
        min_t, first_shape = np.inf, -1                        # { min_t , first_shape } = { inf , NULL }
        for k in range(tris.shape[0]):                          # for each primitive in scene
            t = test_triangle(tris, k, ray, parallel, inside, fused)   # t = Intersect( ray , primitive )
            if t == t and compiled_closer(t, k, min_t, first_shape):    # if( t < min_t )
                min_t, first_shape = t, k
        t_out[r], p_out[r] = min_t, first_shape
        counts[r, PRIMITIVE_TESTS] = tris.shape[0]
