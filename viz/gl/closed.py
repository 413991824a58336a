"""When the live view may cull back faces: a closed, consistently wound mesh seen from outside.

The exporter draws every triangle, front or back.  Of a closed mesh whose
triangles are all wound the same way, seen from outside, every back face lies
behind a front face: not drawing them changes no pixel and halves the
triangles the rasterizer fills (on llvmpipe about a third of a live frame's
time).  :func:`winding` finds out once per mesh whether that holds, and
which way its triangles face; :func:`outside` tells whether a camera is safely
outside it (outside its bounding box by a margin, the box wholly beyond the
near plane).
"""

from __future__ import annotations

import numpy as np

from viz.gl.camera import Projection

#: How far outside the mesh's bounding box the eye must be, in box diagonals.
MARGIN = 0.01


def winding(triangles: np.ndarray, faces: np.ndarray | None = None) -> int:
    """+1 if ``triangles`` ``(m, 3, 3)`` close a volume with their corners counter-clockwise seen
    from outside, -1 if clockwise, 0 if the mesh is open, not consistently wound, or degenerate.

    Closed and consistent: every directed edge ``a -> b`` of a triangle is
    used once, and its reverse ``b -> a`` once, by the triangle next to it.
    ``faces`` ``(m, 3)``: each triangle's corners as indices of the distinct
    points (:func:`viz.gl.proxy.shared_corners`), if known already.
    """
    tri = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
    if not len(tri):
        return 0
    if faces is None:
        from viz.gl.proxy import shared_corners

        faces = shared_corners(tri)[1]
    index = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if np.any(index[:, 0] == index[:, 1]) or np.any(index[:, 1] == index[:, 2]) or np.any(index[:, 0] == index[:, 2]):
        return 0
    start, end = index.reshape(-1), np.roll(index, -1, axis=1).reshape(-1)
    count = int(index.max()) + 1
    edges = np.sort(start * count + end)
    if np.any(edges[1:] == edges[:-1]):   # an edge used twice the same way: not consistently wound
        return 0
    reverse = end * count + start
    found = np.minimum(np.searchsorted(edges, reverse), len(edges) - 1)
    if not np.all(edges[found] == reverse):   # an edge without its reverse: open
        return 0
    volume = float(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum())
    return 0 if volume == 0.0 else (1 if volume > 0 else -1)


def outside(cam: Projection, extremes: np.ndarray) -> bool:
    """Whether the eye of ``cam`` is outside the box of ``extremes`` ``(2, 3)`` by ``MARGIN`` diagonals
    and the whole box lies beyond the camera's near plane (no front face is clipped away)."""
    lo, hi = np.asarray(extremes, float).reshape(2, 3)
    margin = MARGIN * float(np.linalg.norm(hi - lo))
    if np.all(cam.eye >= lo - margin) and np.all(cam.eye <= hi + margin):
        return False
    corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    clip = corners @ cam.mvp.T
    return bool(np.all(clip[:, 3] > 0) and np.all(clip[:, 2] > -clip[:, 3]))
