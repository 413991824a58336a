"""Compiled pieces every batch kernel shares: a ray as a tuple, the closer-hit
rule, the slab test and the two triangle tests, written operation for
operation as the reference computes them.

Every expression below mirrors one in :mod:`raycaster.geometry` or
:mod:`raycaster.primitives.shapes3d` (same operands, same order), and every dot
product is :func:`dot3`, which rounds like ``np.dot`` does on this machine
(:func:`raycaster.batch.jit.dot_mode`).  That is what makes a kernel's
``t``, hits and counters equal to the reference's, not merely close.

Triangle rows of the packed table (see :func:`raycaster.batch.packing.pack_triangles`)::

    0:3 v1   3:6 v2   6:9 v3   9:12 (v2 - v1) x (v3 - v1)   12:15 unit normal
    15 |(v2 - v1) x (v3 - v1)|   16 method (AREA or MOLLER)

Edges (``v3 - v2``...) are subtracted on the fly, as the reference does.

A ray is the tuple ``(ox, oy, oz, dx, dy, dz, ix, iy, iz, t_min, t_max, pad)``
(:func:`ray_of`): origin, direction, ``1 / direction``, interval, and the slab
test's rounding bound ``2 gamma(3)``.
"""

from __future__ import annotations

import math

import numpy as np

from raycaster.batch.jit import dot_mode, fma, njit
from raycaster.geometry import gamma
from raycaster.primitives.base import INSIDE_TOLERANCE, PARALLEL_TOLERANCE

#: Kernel codes of the primitive tests.
AREA, MOLLER = 0, 1


def triangle_constants() -> tuple[float, float, float, bool]:
    """What the kernels' triangle and slab tests take from the reference, in the order every
    ``trace_many`` takes them: the parallel tolerance, the slab's rounding bound ``2 gamma(3)``,
    the inside tolerance, and whether dot products are fused (:func:`raycaster.batch.jit.dot_mode`)."""
    return PARALLEL_TOLERANCE, 2.0 * gamma(3), INSIDE_TOLERANCE, dot_mode() == "fma"


@njit
def compiled_closer(t: float, p: int, best_t: float, best_p: int) -> bool:
    """The kernels' :func:`raycaster.hit.closer`: is the hit ``(t, p)`` closer than
    the best so far ``(best_t, best_p)`` (``best_p < 0``: none yet)?  Nearer, or
    as near with a smaller primitive index."""
    return best_p < 0 or t < best_t or (t == best_t and p < best_p)


@njit(inline="always")
def ray_of(r: int, origins: np.ndarray, directions: np.ndarray, inverses: np.ndarray, t_mins: np.ndarray,
           t_maxs: np.ndarray, pad: float) -> tuple:
    """Ray ``r`` of the batch as the tuple every kernel reads (see the module's docstring)."""
    return (origins[r, 0], origins[r, 1], origins[r, 2], directions[r, 0], directions[r, 1], directions[r, 2],
            inverses[r, 0], inverses[r, 1], inverses[r, 2], t_mins[r], t_maxs[r], pad)


@njit(inline="always")
def parallel_of(ray: tuple, tolerance: float, fused: bool) -> float:
    """``PARALLEL_TOLERANCE * sqrt(<v, v>)`` of the ray, as :class:`~raycaster.primitives.Triangle` computes it."""
    return tolerance * math.sqrt(dot3(ray[3], ray[4], ray[5], ray[3], ray[4], ray[5], fused))


@njit
def dot3(ax: float, ay: float, az: float, bx: float, by: float, bz: float, fused: bool) -> float:
    """``np.dot`` of two 3-vectors, rounded as the BLAS here rounds it."""
    if fused:
        return fma(az, bz, fma(ay, by, fma(ax, bx, 0.0)))
    return ((0.0 + ax * bx) + ay * by) + az * bz


@njit
def _slab_axis(o: float, d: float, inv: float, lo: float, hi: float, t_near: float,
               t_far: float, pad: float) -> tuple[float, float]:
    """One axis of the slab test: ``[t_near, t_far]`` clipped to ``lo <= p <= hi``
    (emptied, ``t_far = -inf``, if the ray is parallel to the slab and outside it).

    Without the reference's early returns and swap, but the same numbers: the
    interval only shrinks, so "empty after some axis" is "empty after the last",
    and ``min``/``max`` round nothing."""
    if d == 0.0 or math.isinf(inv):
        return t_near, (-math.inf if (o < lo or o > hi) else t_far)
    t0, t1 = (lo - o) * inv, (hi - o) * inv
    near, far = min(t0, t1), max(t0, t1)
    far += abs(far) * pad
    return max(near, t_near), min(far, t_far)


@njit(inline="always")
def slab3(lo: np.ndarray, hi: np.ndarray, info: np.ndarray, node: int, ray: tuple) -> tuple[bool, float]:
    """The slab test of node ``node`` of a 3D tree (``info[node, 4]`` is 1 for an empty box), the ray given as
    ``(ox, oy, oz, dx, dy, dz, ix, iy, iz, t_min, t_max, pad)``: ``(hit, t_near)``."""
    if info[node, 4]:
        return False, 0.0
    t_near, t_far = _slab_axis(ray[0], ray[3], ray[6], lo[node, 0], hi[node, 0], ray[9], ray[10], ray[11])
    t_near, t_far = _slab_axis(ray[1], ray[4], ray[7], lo[node, 1], hi[node, 1], t_near, t_far, ray[11])
    t_near, t_far = _slab_axis(ray[2], ray[5], ray[8], lo[node, 2], hi[node, 2], t_near, t_far, ray[11])
    return t_near <= t_far, t_near


@njit(inline="always")
def slab3_row(box: np.ndarray, node: int, ray: tuple) -> tuple[bool, float]:
    """:func:`slab3` of a (non-empty) box in a packed node row ``box[node] = (lo, hi, ...)`` (one array,
    one cache line a node; the caller checks for an empty box): ``(hit, t_near)``."""
    t_near, t_far = _slab_axis(ray[0], ray[3], ray[6], box[node, 0], box[node, 3], ray[9], ray[10], ray[11])
    t_near, t_far = _slab_axis(ray[1], ray[4], ray[7], box[node, 1], box[node, 4], t_near, t_far, ray[11])
    t_near, t_far = _slab_axis(ray[2], ray[5], ray[8], box[node, 2], box[node, 5], t_near, t_far, ray[11])
    return t_near <= t_far, t_near


@njit(inline="always")
def slab3_span(lo: np.ndarray, hi: np.ndarray, ray: tuple) -> tuple[bool, float, float]:
    """The slab test of one (non-empty) 3D box ``[lo, hi]``, the ray as for :func:`slab3`:
    ``(hit, t_near, t_far)``, the interval ``AABB.intersect`` returns when it hits."""
    t_near, t_far = _slab_axis(ray[0], ray[3], ray[6], lo[0], hi[0], ray[9], ray[10], ray[11])
    t_near, t_far = _slab_axis(ray[1], ray[4], ray[7], lo[1], hi[1], t_near, t_far, ray[11])
    t_near, t_far = _slab_axis(ray[2], ray[5], ray[8], lo[2], hi[2], t_near, t_far, ray[11])
    return t_near <= t_far, t_near, t_far


#: Below this, a product may have lost relative precision (subnormal): :func:`weight_below` divides.
NORMAL = 2.0 ** -1000


@njit
def weight_below(x: float, area: float, limit: float, low: float) -> bool:
    """Is ``x / area < low`` (``area > 0``, ``low < 0``), as the rounded division compares, and
    false for a NaN ``x``; without dividing unless ``x`` is within about ``2 |low| area`` of 0.

    ``limit`` is ``2 * low * area`` rounded: if ``x <= limit`` (a normal number), then
    ``x / area <= 2 low (1 - u) < low``, by far more than the division's rounding; if
    ``x >= 0`` then ``x / area >= 0 > low``.  Rounding is monotone, so both answers are
    those of the rounded quotient; only between them is it computed."""
    if x <= limit and limit < -NORMAL:
        return True
    if x >= 0.0:
        return False
    return x / area < low


@njit(inline="always")
def area_hit(v1x: float, v1y: float, v1z: float, v2x: float, v2y: float, v2z: float, v3x: float, v3y: float,
             v3z: float, sx: float, sy: float, sz: float, nx: float, ny: float, nz: float, area: float, ox: float,
             oy: float, oz: float, dx: float, dy: float, dz: float, t_min: float, t_max: float, parallel: float,
             inside: float, fused: bool) -> float:
    """``Triangle.intersect_area`` of the triangle ``v1 v2 v3`` (scaled normal ``s``, unit normal
    ``n``, ``area = |s|``) and the ray ``o + t d``, ``t_min <= t <= t_max``: the hit's ``t``, or NaN.

    Every argument is a number, so that a kernel can call it on values it has loaded, with no array
    changing hands (numba counts references on every array passed into an inlined function).
    ``parallel`` is ``PARALLEL_TOLERANCE * sqrt(<d, d>)`` of the ray."""
    denominator = dot3(dx, dy, dz, sx, sy, sz, fused)
    if abs(denominator) <= parallel * area:
        return np.nan
    t = -dot3(ox - v1x, oy - v1y, oz - v1z, sx, sy, sz, fused) / denominator
    if not (t_min <= t <= t_max):
        return np.nan
    px, py, pz = ox + t * dx, oy + t * dy, oz + t * dz
    # alpha = <(v2 - p) x (v3 - v2), n> / whole, and so on round the triangle; the test is
    # min(weights) < -inside, each weight <(v_i - p) x (v_j - v_i), n> / area rounded as the reference
    # divides, but (nearly always) without dividing: see weight_below.
    low = -inside
    limit = 2.0 * low * area
    ax, ay, az = v2x - px, v2y - py, v2z - pz
    bx, by, bz = v3x - v2x, v3y - v2y, v3z - v2z
    alpha = dot3(ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx, nx, ny, nz, fused)
    if alpha != alpha:                      # a NaN weight first stays min(weights): inside
        return t
    if weight_below(alpha, area, limit, low):
        return np.nan
    ax, ay, az = v3x - px, v3y - py, v3z - pz
    bx, by, bz = v1x - v3x, v1y - v3y, v1z - v3z
    beta = dot3(ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx, nx, ny, nz, fused)
    if weight_below(beta, area, limit, low):    # a NaN one later is passed over by min()
        return np.nan
    ax, ay, az = v1x - px, v1y - py, v1z - pz
    bx, by, bz = v2x - v1x, v2y - v1y, v2z - v1z
    gamma = dot3(ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx, nx, ny, nz, fused)
    if weight_below(gamma, area, limit, low):
        return np.nan
    return t


@njit(inline="always")
def moller_hit(v1x: float, v1y: float, v1z: float, v2x: float, v2y: float, v2z: float, v3x: float, v3y: float,
               v3z: float, area: float, ox: float, oy: float, oz: float, dx: float, dy: float, dz: float,
               t_min: float, t_max: float, parallel: float, inside: float, fused: bool) -> float:
    """``Triangle.intersect_moller_trumbore`` of the triangle ``v1 v2 v3`` (``area = |s|``) and the
    ray, numbers only as for :func:`area_hit`: the hit's ``t``, or NaN."""
    e1x, e1y, e1z = v2x - v1x, v2y - v1y, v2z - v1z     # v2 - v1
    e2x, e2y, e2z = v3x - v1x, v3y - v1y, v3z - v1z     # v3 - v1
    px, py, pz = dy * e2z - dz * e2y, dz * e2x - dx * e2z, dx * e2y - dy * e2x     # v x e2
    det = dot3(e1x, e1y, e1z, px, py, pz, fused)
    if abs(det) <= parallel * area:
        return np.nan
    inv_det = 1.0 / det
    tx, ty, tz = ox - v1x, oy - v1y, oz - v1z
    u = dot3(tx, ty, tz, px, py, pz, fused) * inv_det
    if u < -inside or u > 1.0 + inside:
        return np.nan
    qx, qy, qz = ty * e1z - tz * e1y, tz * e1x - tx * e1z, tx * e1y - ty * e1x     # tvec x e1
    w = dot3(dx, dy, dz, qx, qy, qz, fused) * inv_det
    if w < -inside or u + w > 1.0 + inside:
        return np.nan
    t = dot3(e2x, e2y, e2z, qx, qy, qz, fused) * inv_det
    if not (t_min <= t <= t_max):
        return np.nan
    return t


@njit(inline="always")
def triangle_area(tris: np.ndarray, k: int, ray: tuple, parallel: float, inside: float, fused: bool) -> float:
    """:func:`area_hit` of the triangle in row ``k`` (the hit's ``t``, or NaN on a miss)."""
    return area_hit(tris[k, 0], tris[k, 1], tris[k, 2], tris[k, 3], tris[k, 4], tris[k, 5], tris[k, 6], tris[k, 7],
                    tris[k, 8], tris[k, 9], tris[k, 10], tris[k, 11], tris[k, 12], tris[k, 13], tris[k, 14],
                    tris[k, 15], ray[0], ray[1], ray[2], ray[3], ray[4], ray[5], ray[9], ray[10], parallel, inside,
                    fused)


@njit(inline="always")
def triangle_moller(tris: np.ndarray, k: int, ray: tuple, parallel: float, inside: float, fused: bool) -> float:
    """:func:`moller_hit` of the triangle in row ``k`` (the hit's ``t``, or NaN on a miss)."""
    return moller_hit(tris[k, 0], tris[k, 1], tris[k, 2], tris[k, 3], tris[k, 4], tris[k, 5], tris[k, 6],
                      tris[k, 7], tris[k, 8], tris[k, 15], ray[0], ray[1], ray[2], ray[3], ray[4], ray[5], ray[9],
                      ray[10], parallel, inside, fused)


@njit(inline="always")
def test_triangle(tris: np.ndarray, k: int, ray: tuple, parallel: float, inside: float, fused: bool) -> float:
    """``Intersect( ray , shape )`` for the triangle in row ``k``: its ``t`` or NaN."""
    if tris[k, 16] == MOLLER:
        return triangle_moller(tris, k, ray, parallel, inside, fused)
    return triangle_area(tris, k, ray, parallel, inside, fused)
