"""The first slide's loop: cast one ray through every pixel of an image.

::

    Image RayCast( Camera camera , Scene scene , int width , int height )
    {
        Image image( width , height );
        for( int j=0 ; j<height ; j++ ) for( int i=0 ; i<width ; i++ )
        {
            Ray< 3 > ray = ConstructRayThroughPixel( camera , i , j );
            Intersection hit = FindIntersection( ray , scene );
            image[i][j] = GetColor( hit );
        }
        return image;
    }

(the slide's code: rows ``j`` outer, columns ``i`` inner, as :func:`ray_cast` loops;
:mod:`raycaster.ray_cast_trace` records the same loop step by step for the
``ray-cast`` lesson).  This is the readable reference, one :class:`Ray` and one
``structure.intersect`` per pixel, for small images.  The same rays, as
arrays, feed the vectorised traversal (:mod:`raycaster.batch`) for whole
images.  In 2D a camera is a point with a fan of ``width`` rays: every row of
the image shows the same scan line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from raycaster.events import Counters, CountingRecorder
from raycaster.geometry import AABB, Ray, Vector, as_point
from raycaster.hit import Hit
from raycaster.shading import SHADINGS, shade

#: The counters kept per pixel, in :class:`~raycaster.events.Counters` order.
COUNTER_NAMES: tuple[str, ...] = tuple(Counters().to_dict())


@dataclass(frozen=True, eq=False)
class Camera:
    """A pinhole camera: the one camera type of rayviz (the viewer's 3D view,
    a lesson's ``[camera]``, the exporter's, the renderer's and the bench's).

    It is a value: frozen, compared and hashed by its fields; a camera
    "moved" (:mod:`viz.viewer.orbit`) is a new one.

    Parameters
    ----------
    eye : (dim,) array_like
        The centre of projection (the pinhole); ``dim`` is 2 or 3.
    target : (dim,) array_like
        The point the camera looks at (the centre of the image).
    up : (3,) array_like
        Which way is up in the image (ignored in 2D); need not be
        perpendicular to the view direction, only not parallel to it.
    fov : float
        The vertical field of view in degrees (the fan's opening in 2D).

    Raises
    ------
    ValueError
        On a NaN or infinite coordinate, ``eye == target``, ``up`` parallel to
        the view direction, or a field of view outside (0, 180).
    """

    eye: Vector
    target: Vector
    up: Vector = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))
    fov: float = 45.0

    def __post_init__(self) -> None:
        eye, target = as_point(self.eye, "camera eye"), as_point(self.target, "camera target")
        if eye.shape != target.shape:
            raise ValueError("camera eye and target must have the same dimension")
        up = as_point(self.up, "camera up") if eye.shape[0] == 3 else np.zeros(2)
        fov = float(self.fov)
        if not 0.0 < fov < 180.0:
            raise ValueError(f"camera fov must be between 0 and 180 degrees, got {self.fov}")
        forward = target - eye
        if not np.any(forward != 0.0):
            raise ValueError("camera eye and target coincide")
        if eye.shape[0] == 3 and not np.any(np.cross(forward, up) != 0.0):
            raise ValueError("camera up is parallel to the view direction")
        object.__setattr__(self, "eye", eye)
        object.__setattr__(self, "target", target)
        object.__setattr__(self, "up", up)
        object.__setattr__(self, "fov", fov)

    def __eq__(self, other: object) -> bool:
        """The same eye, target, up and field of view (a camera is a value)."""
        if not isinstance(other, Camera):
            return NotImplemented
        return all(np.array_equal(getattr(self, name), getattr(other, name)) for name in ("eye", "target", "up")) \
            and self.fov == other.fov

    def __hash__(self) -> int:
        return hash((tuple(self.eye.tolist()), tuple(self.target.tolist()), tuple(self.up.tolist()), self.fov))

    @property
    def dim(self) -> int:
        """2 or 3."""
        return int(self.eye.shape[0])

    def frame(self) -> tuple[Vector, Vector, Vector]:
        """The unit vectors ``(forward, right, up)`` of the image plane (``up`` is zero in 2D)."""
        forward = _unit(self.target - self.eye)
        if self.dim == 2:
            return forward, np.array([forward[1], -forward[0]]), np.zeros(2)
        right = _unit(np.cross(forward, self.up))
        return forward, right, np.cross(right, forward)

    @classmethod
    def fit(cls, bounds: AABB, fov: float = 40.0, direction: ArrayLike | None = None) -> "Camera":
        """A camera that sees the whole box: it looks at the box's centre from
        ``direction`` (default: from the front, a little above and to the right),
        far enough that the box's bounding sphere fills the field of view."""
        dim = bounds.dim
        if bounds.is_empty:
            bounds = AABB(np.full(dim, -1.0), np.full(dim, 1.0))
        center = bounds.center
        radius = max(float(np.linalg.norm(bounds.hi - bounds.lo)) / 2, 1e-9)
        view = np.asarray(direction if direction is not None else ((0.5, 0.4, 1.0) if dim == 3 else (0.0, 1.0)),
                          dtype=float)
        distance = radius / math.sin(math.radians(fov) / 2)
        return cls(center + distance * _unit(view), center, fov=fov)


def _unit(v: Vector) -> Vector:
    """``v / |v|`` with the length written out (the same rounding for one pixel and many)."""
    return v / np.sqrt(sum(v[k] * v[k] for k in range(len(v))))


def pixel_directions(camera: Camera, i: ArrayLike, j: ArrayLike, width: int, height: int) -> NDArray[np.float64]:
    """Unit directions of the rays through the centres of pixels ``(i, j)``.

    Parameters
    ----------
    camera : Camera
    i, j : (n,) array_like of int
        Column (0 on the left) and row (0 at the top) of each pixel.
    width, height : int
        The image size in pixels.

    Returns
    -------
    (n, dim) ndarray
        One unit direction per pixel.  Elementwise arithmetic only, so one
        pixel gets exactly the direction it gets among all the others.
    """
    forward, right, up = camera.frame()
    columns = np.asarray(i, dtype=np.float64).reshape(-1)
    rows = np.asarray(j, dtype=np.float64).reshape(-1)
    tan_half = math.tan(math.radians(camera.fov) / 2)
    aspect = width / height if camera.dim == 3 else 1.0
    x = (2.0 * (columns + 0.5) / width - 1.0) * tan_half * aspect      # left -1 .. right +1
    y = (1.0 - 2.0 * (rows + 0.5) / height) * tan_half                 # top +1 .. bottom -1
    directions = forward[None, :] + x[:, None] * right[None, :]
    if camera.dim == 3:
        directions = directions + y[:, None] * up[None, :]
    length = np.sqrt(sum(directions[:, k] * directions[:, k] for k in range(camera.dim)))
    return directions / length[:, None]


def primary_rays(camera: Camera, width: int, height: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Every pixel's ray as arrays, row by row (pixel ``(i, j)`` is row ``j * width + i``).

    Returns
    -------
    origins, directions : (width * height, dim) ndarray
    """
    _check_size(width, height)
    j, i = np.divmod(np.arange(width * height), width)
    directions = pixel_directions(camera, i, j, width, height)
    return np.broadcast_to(camera.eye, directions.shape).copy(), directions


def construct_ray_through_pixel(camera: Camera, i: int, j: int, width: int, height: int) -> Ray:
    """``ConstructRayThroughPixel( camera , i , j )``: from the eye through the
    centre of pixel ``(i, j)`` (column ``i`` from the left, row ``j`` from the top)."""
    _check_size(width, height)
    if not (0 <= i < width and 0 <= j < height):
        raise ValueError(f"pixel ({i}, {j}) is outside the {width}x{height} image")
    return Ray(camera.eye, pixel_directions(camera, [i], [j], width, height)[0])


@dataclass
class RenderResult:
    """A cast image and what it cost, pixel by pixel.

    Attributes
    ----------
    image : (height, width, 3) uint8 ndarray
        The shaded image.
    t : (height, width) float ndarray
        The hit's ray parameter (the distance: directions are unit), ``inf`` on a miss.
    primitive : (height, width) int ndarray
        The primitive hit, -1 on a miss.
    counters : dict of str to (height, width) int ndarray
        ``node_visits``, ``box_tests``, ``cell_visits``, ``primitive_tests``, ``early_exits``.
    """

    image: NDArray[np.uint8]
    t: NDArray[np.float64]
    primitive: NDArray[np.int64]
    counters: dict[str, NDArray[np.int64]]


def ray_cast(camera: Camera, structure: object, width: int, height: int, shading: str = "normals",
             progress: Callable[[int], None] | None = None) -> RenderResult:
    """``RayCast( camera , scene , width , height )``: the reference loop over pixels.

    Parameters
    ----------
    camera : Camera
    structure : Structure
        Any structure (its ``intersect`` is FindIntersection).
    width, height : int
        The image size; this is pure Python, so keep it small (64x64 takes seconds).
    shading : {"normals", "depth"}
        GetColor: the surface normal as a colour, or grey by distance.
    progress : callable, optional
        Called with the number of pixels done after each row.

    Returns
    -------
    RenderResult
    """
    _check_size(width, height)
    if shading not in SHADINGS:
        raise ValueError(f"unknown shading {shading!r} (expected: {', '.join(SHADINGS)})")
    scene = structure.scene  # type: ignore[attr-defined]
    if len(scene) and scene.dim != camera.dim:
        raise ValueError(f"a {camera.dim}D camera cannot look into a {scene.dim}D scene")
    t = np.full((height, width), np.inf)
    primitive = np.full((height, width), -1, dtype=np.int64)
    normals = np.zeros((height, width, camera.dim))
    counters = {name: np.zeros((height, width), dtype=np.int64) for name in COUNTER_NAMES}
    for j in range(height):
        for i in range(width):
            ray = construct_ray_through_pixel(camera, i, j, width, height)
            recorder = CountingRecorder()
            hit: Hit | None = structure.intersect(ray, recorder)  # type: ignore[attr-defined]
            if hit is not None:                                   # GetColor( hit ), below, for all at once
                t[j, i], primitive[j, i], normals[j, i] = hit.t, hit.primitive, hit.normal
            for name, value in recorder.counters.to_dict().items():
                counters[name][j, i] = value
        if progress is not None:
            progress(width)
    directions = pixel_directions(camera, *np.divmod(np.arange(width * height), width)[::-1], width, height)
    image = shade(t, normals, directions.reshape(height, width, camera.dim), shading)
    return RenderResult(image, t, primitive, counters)


def _check_size(width: int, height: int) -> None:
    if isinstance(width, bool) or isinstance(height, bool) or int(width) != width or int(height) != height \
            or width < 1 or height < 1:
        raise ValueError(f"image size must be positive integers, got {width}x{height}")
