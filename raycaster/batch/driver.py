"""The one batch driver: check the rays, choose the compiled kernel or the
reference, run it, and build the :class:`~raycaster.batch.result.BatchResult`.

:meth:`raycaster.structures.base.Structure.intersect_many` calls
:func:`intersect_many` for every structure; each structure's own part is only
its packed form and kernel (:mod:`raycaster.batch.packing`), so their
answers, their counters and their errors agree.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from raycaster.batch.jit import HAVE_NUMBA, dot_mode
from raycaster.batch.packing import Answers, Rays, packer_of, triangles_only
from raycaster.batch.result import COUNTERS, BatchResult, check_rays
from raycaster.events import CountingRecorder
from raycaster.geometry import Ray

if TYPE_CHECKING:
    from raycaster.structures.base import Structure

#: The values of ``method``.
METHODS = ("auto", "compiled", "reference")


def compiled_path(structure: Structure) -> bool:
    """True if ``structure.intersect_many`` traces with its compiled kernel: numba is
    there, its rounding is reproduced, the kind has a packer, and the scene is 3D triangles
    (and a BVH's boxes are thickened: without, its box test is the textbook slab test,
    which only the reference has)."""
    return (HAVE_NUMBA and dot_mode() is not None and packer_of(structure.kind) is not None
            and structure.scene.dim == 3 and triangles_only(structure.scene)
            and structure.params.get("thicken", True) is not False)


def inverses_of(d: np.ndarray) -> np.ndarray:
    """``1 / d`` per component as :class:`~raycaster.geometry.Ray` computes it (inf where ``d`` is 0)."""
    with np.errstate(divide="ignore", over="ignore"):  # 1/d of a subnormal d is inf
        return np.where(d != 0.0, 1.0 / np.where(d != 0.0, d, 1.0), np.inf)


def writable(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """The arrays as writable C arrays (a read-only one, as ``broadcast_to`` gives
    for a single ray, would be one more compiled specialisation of a kernel)."""
    return tuple(np.require(a, requirements="CW") for a in arrays)


def intersect_many(structure: Structure, origins: ArrayLike, directions: ArrayLike, t_min: ArrayLike = 0.0,
                   t_max: ArrayLike = np.inf, method: str = "auto") -> BatchResult:
    """Trace many rays through ``structure``: what
    :meth:`~raycaster.structures.base.Structure.intersect_many` does (parameters,
    results and errors are documented there)."""
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r} (expected: {', '.join(METHODS)})")
    scene = structure.scene
    o, d, lo, hi = check_rays(origins, directions, t_min, t_max, scene.dim if len(scene) else None)
    compiled = compiled_path(structure)
    if method == "compiled" and not compiled:
        entry = packer_of(structure.kind)
        traversal = entry.traversal if entry is not None else f"{structure.kind} traversal"
        raise ValueError(f"the compiled {traversal} needs numba and a scene of 3D triangles")
    if method == "reference" or not compiled or o.shape[1] != 3:   # 2D rays into an empty scene
        return reference_many(structure, o, d, lo, hi)
    o, d, lo, hi = writable(o, d, lo, hi)
    count = len(o)
    answers = Answers(np.full(count, np.inf), np.full(count, -1, dtype=np.int64),
                      np.zeros((count, len(COUNTERS)), dtype=np.int64))
    if count:
        structure.packed.trace(Rays(o, d, inverses_of(d), lo, hi), answers, structure.params)
    return BatchResult.of_counts(*answers, method="compiled")


def reference_many(structure: Structure, origins: np.ndarray, directions: np.ndarray, t_min: np.ndarray,
                   t_max: np.ndarray) -> BatchResult:
    """The reference ``intersect`` with a :class:`CountingRecorder`, ray after ray
    (any structure; checked arrays as :func:`~raycaster.batch.result.check_rays` returns)."""
    count = len(origins)
    t = np.full(count, np.inf)
    primitive = np.full(count, -1, dtype=np.int64)
    counts = np.zeros((count, len(COUNTERS)), dtype=np.int64)
    for r in range(count):
        recorder = CountingRecorder()
        hit = structure.intersect(Ray(origins[r], directions[r], float(t_min[r]), float(t_max[r])), recorder)
        if hit is not None:
            t[r], primitive[r] = hit.t, hit.primitive
        counts[r] = [getattr(recorder.counters, name) for name in COUNTERS]
    return BatchResult.of_counts(t, primitive, counts, method="reference")
