"""GetColor: the colour of a pixel from what its ray hit.

Two teaching shadings, both without lights: ``normals`` (the surface normal,
turned toward the viewer, as RGB) and ``depth`` (grey by distance, near is
bright).  Pixels whose ray missed get the background colour.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: The shadings :func:`shade` knows.
SHADINGS: tuple[str, ...] = ("normals", "depth")

#: The colour of a pixel whose ray hit nothing.
BACKGROUND: tuple[int, int, int] = (28, 30, 38)


def shade(t: NDArray[np.float64], normals: NDArray[np.float64], directions: NDArray[np.float64],
          shading: str = "normals") -> NDArray[np.uint8]:
    """Colour every pixel.

    Parameters
    ----------
    t : (h, w) float ndarray
        Distance to the hit, ``inf`` on a miss.
    normals : (h, w, dim) float ndarray
        Unit surface normal at the hit (ignored on a miss).
    directions : (h, w, dim) float ndarray
        The rays' directions (the normal is turned to face against them).
    shading : {"normals", "depth"}

    Returns
    -------
    (h, w, 3) uint8 ndarray
    """
    if shading not in SHADINGS:
        raise ValueError(f"unknown shading {shading!r} (expected: {', '.join(SHADINGS)})")
    hit = np.isfinite(t)
    image = np.empty(t.shape + (3,), dtype=np.uint8)
    image[...] = BACKGROUND
    if not hit.any():
        return image
    if shading == "normals":
        facing = np.sum(normals * directions, axis=-1) > 0
        n = np.where(facing[..., None], -normals, normals)
        rgb = np.full(t.shape + (3,), 0.5)
        rgb[..., : n.shape[-1]] = 0.5 + 0.5 * n
        image[hit] = np.clip(rgb[hit] * 255 + 0.5, 0, 255).astype(np.uint8)
    else:
        near, far = float(t[hit].min()), float(t[hit].max())
        span = far - near if far > near else 1.0
        grey = 1.0 - 0.8 * (t[hit] - near) / span
        image[hit] = np.clip(grey * 255 + 0.5, 0, 255).astype(np.uint8)[:, None]
    return image


def hit_normals(scene: object, primitive: NDArray[np.int64], origins: NDArray[np.float64],
                directions: NDArray[np.float64], t: NDArray[np.float64]) -> NDArray[np.float64]:
    """The unit normal where each ray hit its primitive.

    Triangles have one normal each and balls ``(p - c) / r``, both vectorised;
    other shapes (segments, polygons) are asked again, one ray a hit.

    Parameters
    ----------
    scene : Scene
    primitive : (n,) int ndarray
        The primitive each ray hit (-1 on a miss: normal zero).
    origins, directions : (n, dim) float ndarray
        The rays.
    t : (n,) float ndarray
        Where they hit.

    Returns
    -------
    (n, dim) float ndarray
    """
    from raycaster.geometry import Ray

    prims = scene.primitives  # type: ignore[attr-defined]
    out = np.zeros(origins.shape)
    hit = primitive >= 0
    if not hit.any():
        return out
    if getattr(scene, "scaled_normals", None) is not None:  # a MeshScene: every normal in one array
        out[hit] = scene.normals[primitive[hit]]  # type: ignore[attr-defined]
        return out
    kinds = np.array([0 if hasattr(p, "vertices") else 1 if hasattr(p, "radius") else 2 for p in prims])
    per_prim = np.zeros((len(prims), origins.shape[1]))
    centers = np.zeros((len(prims), origins.shape[1]))
    radii = np.ones(len(prims))
    for k, p in enumerate(prims):
        if kinds[k] == 0:
            per_prim[k] = p.normal
        elif kinds[k] == 1:
            centers[k], radii[k] = p.center, p.radius
    kind = np.where(hit, kinds[np.maximum(primitive, 0)], -1)
    tri, ball = kind == 0, kind == 1
    out[tri] = per_prim[primitive[tri]]
    points = origins[ball] + t[ball][:, None] * directions[ball]
    out[ball] = (points - centers[primitive[ball]]) / radii[primitive[ball]][:, None]
    for k in np.flatnonzero(kind == 2):
        found = prims[int(primitive[k])].intersect(Ray(origins[k], directions[k]))
        if found is not None:
            out[k] = found.normal
    return out
