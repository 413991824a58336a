"""The projection of a 3D frame: world to clip space, and to the frame's pixels.

The camera itself is a :class:`raycaster.camera.Camera` (``DrawList.camera``);
:func:`camera_3d` derives from it, for one frame, the :class:`Projection` the
GL painters draw with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from raycaster.camera import Camera
from raycaster.primitives.base import cross3
from viz.drawlist.items import DrawList
from viz.drawlist.layout import Layout


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """The ``(4, 4)`` view matrix of a camera at ``eye`` looking at ``target`` (``up`` fixed if parallel)."""
    f = target - eye
    f = f / (np.linalg.norm(f) or 1.0)
    if np.linalg.norm(cross3(f, up)) < 1e-6:
        up = np.array([0.0, 0.0, 1.0]) if abs(f[2]) < 0.9 else np.array([0.0, 1.0, 0.0])
    s = cross3(f, up)
    s /= np.linalg.norm(s)
    t = cross3(s, f)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3] = s, t, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


def perspective(fov: float, aspect: float, near: float, far: float) -> np.ndarray:
    """The ``(4, 4)`` OpenGL projection of a vertical field of view of ``fov`` degrees."""
    f = 1.0 / math.tan(math.radians(fov) / 2)
    m = np.zeros((4, 4))
    m[0, 0], m[1, 1] = f / aspect, f
    m[2, 2], m[2, 3] = (far + near) / (near - far), 2 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


@dataclass
class Projection:
    """A :class:`~raycaster.camera.Camera` as one 3D frame draws it: its matrix, its axes in the world,
    and where it draws (derived by :func:`camera_3d`, not a camera of its own)."""

    mvp: np.ndarray
    eye: np.ndarray
    forward: np.ndarray
    right: np.ndarray
    up: np.ndarray
    viewport: tuple[int, int, int, int]     # GL: x, y (from the bottom), width, height
    rect: tuple[float, float, float, float]  # pixels, y down
    fov: float

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World ``(n, 3)`` to pixel ``(n, 2)`` (y down) and a mask of points in front."""
        p = np.asarray(points, float).reshape(-1, 3)
        clip = np.hstack([p, np.ones((len(p), 1))]) @ self.mvp.T
        w = clip[:, 3]
        front = w > 1e-9
        ndc = clip[:, :2] / np.where(front, w, 1.0)[:, None]
        x0, y0, x1, y1 = self.rect
        return np.column_stack([x0 + (ndc[:, 0] + 1) / 2 * (x1 - x0), y0 + (1 - ndc[:, 1]) / 2 * (y1 - y0)]), front

    def pixels_per_unit(self, point: np.ndarray) -> float:
        """About how many pixels one world unit spans at ``point`` (for sizes given in pixels)."""
        depth = max(float(np.dot(np.asarray(point, float) - self.eye, self.forward)), 1e-9)
        return (self.rect[3] - self.rect[1]) / (2 * depth * math.tan(math.radians(self.fov) / 2))


def camera_3d(dl: DrawList, lay: Layout) -> Projection:
    """The projection of the 3D ``dl``'s camera (its own, or one looking down -z at the view), drawing into ``lay.draw``.

    Near and far planes are fitted to the view box and the mesh.
    """
    lo, hi = np.asarray(dl.view.lo, float), np.asarray(dl.view.hi, float)
    center = (lo + hi) / 2
    cam = dl.camera or Camera(center + np.array([0.0, 0.0, 3.0 * float(np.max(hi - lo)) + 1.0]), center,
                              (0.0, 1.0, 0.0), 40.0)
    eye, target, up = cam.eye, cam.target, cam.up
    view = look_at(eye, target, up)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    points = corners if dl.triangle_extremes is None else np.vstack([corners, dl.triangle_extremes])
    depth = -(points @ view[:3, :3].T + view[:3, 3])[:, 2]
    far = max(float(depth.max()) * 1.5, 1e-3)
    near = max(float(depth.min()) * 0.5, far * 1e-4)
    x0, y0, x1, y1 = lay.draw
    vx0, vy0, vx1, vy1 = round(x0), round(y0), round(x1), round(y1)
    fov = cam.fov
    proj = perspective(fov, (vx1 - vx0) / max(vy1 - vy0, 1), near, far)
    return Projection(proj @ view, eye, -view[2, :3], view[0, :3], view[1, :3],
                    (vx0, lay.height - vy1, vx1 - vx0, vy1 - vy0), (vx0, vy0, vx1, vy1), fov)
