"""The slab test, axis by axis: how a ray meets a box, and how a flat box breaks it.

A box is the intersection of one slab per axis, ``lo_i <= p_i <= hi_i``.  The
ray ``o + t d`` is inside slab ``i`` for ``t`` between ``(lo_i - o_i) / d_i`` and
``(hi_i - o_i) / d_i``; it is inside the box where all those intervals overlap.

The **textbook** slab test computes exactly that, with ``1 / d_i`` and no
special case::

    t_near, t_far = t_min, t_max
    for each axis i:
        t0 = (lo_i - o_i) * (1 / d_i);  t1 = (hi_i - o_i) * (1 / d_i)
        t_near = max(t_near, min(t0, t1));  t_far = min(t_far, max(t0, t1))
    hit iff t_near <= t_far

For a ray parallel to slab ``i`` (``d_i = 0``, so ``1 / d_i = inf``) that
starts on its boundary (``lo_i - o_i = 0``), ``0 * inf`` is NaN: max and min
pass the NaN on, and ``NaN <= t_far`` is false, so the box is missed.  A flat
box (``lo_i = hi_i``, the box of axis-aligned geometry) and a ray along it are
exactly that case: the slide's WARNING, and why the BVH thickens its boxes.
The robust test (:meth:`raycaster.geometry.AABB.intersect`) handles ``d_i = 0``
on its own and never makes a NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from raycaster.geometry import AABB, Ray
from raycaster.narration import AXES, fmt


@dataclass(frozen=True)
class SlabStep:
    """One axis of a slab test.

    Attributes
    ----------
    axis : int
    t0, t1 : float
        The ray's t at the slab's two planes, in order (NaN where ``0 * inf``).
    nan : bool
        True where ``0 * inf`` made a NaN.
    parallel : bool
        True where the ray is parallel to the slab (``d_i = 0``).
    """

    axis: int
    t0: float
    t1: float
    nan: bool
    parallel: bool

    def words(self, textbook: bool) -> str:
        """The step in words: "x: t from 3 to 5", "y: 0 × ∞ = NaN: the comparison fails"."""
        name = AXES[self.axis]
        if self.nan:
            return f"{name}: the ray runs along the flat slab, (lo − o) × 1/d = 0 × ∞ = NaN: the comparison fails"
        if self.parallel and (self.t1 == -math.inf or self.t0 == math.inf):
            return f"{name}: 1/d = ∞, the ray runs outside the slab: never inside it"
        if self.parallel:
            return f"{name}: 1/d = ∞, the ray runs inside the slab: t from −∞ to ∞"
        return f"{name}: t from {fmt(self.t0)} to {fmt(self.t1)}"

    def to_data(self) -> dict[str, object]:
        """JSON-ready values for an event's data (NaN as ``None``)."""
        def plain(x: float) -> float | str | None:
            return None if math.isnan(x) else x
        return {"axis": self.axis, "t": [plain(self.t0), plain(self.t1)], "nan": self.nan}


def _times(lo: float, hi: float, o: float, d: float) -> tuple[float, float]:
    """``(lo - o) / d`` and ``(hi - o) / d`` as the textbook computes them, with ``1 / d``."""
    inv = math.copysign(math.inf, d) if d == 0.0 else 1.0 / d
    return (lo - o) * inv, (hi - o) * inv


def slab_steps(box: AABB, ray: Ray) -> list[SlabStep]:
    """The slab test of ``box``, one :class:`SlabStep` per axis, as the textbook computes it."""
    steps = []
    for axis in range(ray.dim):
        o, d = float(ray.origin[axis]), float(ray.direction[axis])
        t0, t1 = _times(float(box.lo[axis]), float(box.hi[axis]), o, d)
        if t0 > t1:
            t0, t1 = t1, t0
        steps.append(SlabStep(axis, t0, t1, math.isnan(t0) or math.isnan(t1), d == 0.0))
    return steps


def _nan_max(a: float, b: float) -> float:
    """``max`` that passes a NaN on (as ``numpy.maximum`` and SIMD max do)."""
    return a if math.isnan(a) or a > b else b if not math.isnan(b) and b >= a else math.nan


def _nan_min(a: float, b: float) -> float:
    """``min`` that passes a NaN on."""
    return a if math.isnan(a) or a < b else b if not math.isnan(b) and b <= a else math.nan


def textbook_intersect(box: AABB, ray: Ray) -> tuple[float, float] | None:
    """The textbook slab test: ``[t_near, t_far]``, or ``None`` if missed (or NaN)."""
    if box.is_empty:
        return None
    t_near, t_far = float(ray.t_min), float(ray.t_max)
    for step in slab_steps(box, ray):
        t_near = _nan_max(t_near, step.t0)
        t_far = _nan_min(t_far, step.t1)
    if not t_near <= t_far:     # False for NaN: the comparison fails
        return None
    return (t_near, t_far)
