"""A simpler stand-in for a big mesh while the 3D camera moves (level of detail).

A software renderer (Mesa's llvmpipe, on the CPU) pays per triangle: about
18 ms a frame for a 100k-triangle mesh on two cores, whatever the size of
the canvas, so the view cannot follow the mouse smoothly.  While the camera
moves, the live view (:class:`~viz.gl.live.LivePainter`) can draw instead a
version of the mesh simplified by quadric edge collapse
(`fast-simplification <https://github.com/pyvista/fast-simplification>`_) to
a budget of triangles; once the camera rests the exporter's frame, with
every triangle, comes back.

Every triangle of the simplified mesh is one of the original triangles whose
corners moved (an edge collapse removes triangles, it never makes new ones),
so :attr:`Proxy.source` says which: each one is painted in the state of the
triangle it stands for, and the tested ones are drawn exactly on top.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

#: Renderer names (``GL_RENDERER``) of the CPU implementations of OpenGL.
SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "swiftshader", "software rasterizer")


@dataclass(frozen=True)
class Proxy:
    """A simplified mesh: its triangles, and the original triangle each of them stands for.

    Attributes
    ----------
    triangles : (k, 3, 3) float32 ndarray
        The simplified triangles, wound as their originals.
    source : (k,) int64 ndarray
        ``source[j]``: the index in the original mesh of the triangle that became triangle ``j``.
    """

    triangles: np.ndarray
    source: np.ndarray


def shared_corners(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct corners of ``triangles`` ``(m, 3, 3)`` and each triangle's three of them.

    Returns ``points`` ``(n, 3)`` float64 and ``faces`` ``(m, 3)`` int64 with
    ``points[faces] == triangles``: corners with equal coordinates are one point
    (-0.0 and 0.0 alike).  The corners are sorted by their three coordinates
    (one ``lexsort``) and each run of equal ones becomes a point.
    """
    corners = np.ascontiguousarray(np.asarray(triangles, dtype=np.float64).reshape(-1, 3)) + 0.0   # no -0.0
    if not len(corners):
        return corners, np.zeros((0, 3), dtype=np.int64)
    order = np.lexsort(corners.T[::-1])
    ranked = corners[order]
    new = np.ones(len(ranked), dtype=bool)
    new[1:] = np.any(ranked[1:] != ranked[:-1], axis=1)
    index = np.empty(len(corners), dtype=np.int64)
    index[order] = np.cumsum(new) - 1
    return ranked[new], index.reshape(-1, 3)


def simplify(triangles: np.ndarray, budget: int,
             shared: tuple[np.ndarray, np.ndarray] | None = None) -> Proxy | None:
    """The mesh ``triangles`` ``(m, 3, 3)`` simplified to about ``budget`` triangles.

    Corners are shared where their coordinates are equal (``shared``: what
    :func:`shared_corners` gave for them, if known already).  Returns None when
    the mesh has no more than ``budget`` triangles, or when the
    simplification is not installed or fails (then the full mesh is drawn).
    """
    count = len(triangles)
    if budget < 1 or count <= budget:
        return None
    try:
        import fast_simplification
    except ImportError:
        return None
    points, index = shared if shared is not None else shared_corners(triangles)
    faces = index.astype(np.int32)
    try:
        _, _, collapses = fast_simplification.simplify(points, faces, target_count=int(budget),
                                                       return_collapses=True)
        moved, _, mapping = fast_simplification.replay_simplification(points.astype(np.float32), faces, collapses)
    except (RuntimeError, ValueError, MemoryError):
        return None
    mapped = np.asarray(mapping, dtype=np.int64)[faces]
    kept = (mapped[:, 0] != mapped[:, 1]) & (mapped[:, 1] != mapped[:, 2]) & (mapped[:, 0] != mapped[:, 2])
    if not kept.any():
        return None
    moved = np.asarray(moved, dtype=np.float32)
    return Proxy(triangles=moved[mapped[kept]], source=np.flatnonzero(kept))


def software_renderer(ctx: Any) -> bool:
    """Whether ``ctx`` (a moderngl context) renders on the CPU (llvmpipe and the like)."""
    try:
        name = str(ctx.info.get("GL_RENDERER", ""))
    except Exception:  # a context without info: assume hardware
        return False
    return any(s in name.lower() for s in SOFTWARE_RENDERERS)
