"""Procedural meshes the project makes itself (tests, lessons, benchmarks)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import trimesh

if TYPE_CHECKING:
    from raycaster.scene import Scene


def icosphere(subdivisions: int = 2, radius: float = 1.0) -> trimesh.Trimesh:
    """A geodesic sphere: 20 * 4**subdivisions triangles."""
    return trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)


def displaced_icosphere(subdivisions: int = 6, radius: float = 1.0, noise: float = 0.03,
                        seed: int = 0) -> trimesh.Trimesh:
    """An icosphere whose vertices are scaled by ``1 + noise * N(0, 1)``
    (subdivision 6 gives the benchmark's 81,920 triangles)."""
    mesh = icosphere(subdivisions, radius)
    rng = np.random.default_rng(seed)
    scale = 1.0 + noise * rng.standard_normal(len(mesh.vertices))
    return trimesh.Trimesh(mesh.vertices * scale[:, None], mesh.faces, process=False)


def torus(radius: float = 1.0, sections: int = 24) -> trimesh.Trimesh:
    """A torus of major radius ``radius`` and minor radius ``0.3 radius``."""
    return trimesh.creation.torus(major_radius=radius, minor_radius=0.3 * radius,
                                  major_sections=sections, minor_sections=max(3, sections // 2))


def box(radius: float = 1.0) -> trimesh.Trimesh:
    """An axis-aligned cube of half-size ``radius``: flat, axis-aligned faces."""
    return trimesh.creation.box(extents=[2 * radius] * 3)


def soup(count: int = 1000, size: float = 0.01, seed: int = 0) -> trimesh.Trimesh:
    """``count`` random small triangles in the unit cube, edges about ``size``."""
    rng = np.random.default_rng(seed)
    centers = rng.uniform(0.0, 1.0, (count, 1, 3))
    corners = centers + size * rng.uniform(-0.5, 0.5, (count, 3, 3))
    return trimesh.Trimesh(corners.reshape(-1, 3), np.arange(3 * count).reshape(-1, 3), process=False)


def load_scene(path: str | Path) -> Scene:
    """A mesh file (OBJ, PLY, STL, GLB, OFF ... anything trimesh reads) as a scene of triangles.

    Raises
    ------
    ValueError
        One line naming the file: missing, unreadable, or without usable triangles.
    """
    from raycaster.scene import Scene  # (scene imports nothing from here; kept local for clarity)

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no such mesh file {str(path)!r}")
    try:
        mesh = trimesh.load(path, force="mesh")
    except Exception as error:  # trimesh raises many kinds; all mean "unreadable"
        raise ValueError(f"cannot read mesh {str(path)!r}: {error}") from None
    if not hasattr(mesh, "faces") or len(mesh.faces) == 0:
        raise ValueError(f"mesh {str(path)!r} has no triangles")
    try:
        scene = Scene.from_trimesh(mesh)
    except ValueError as error:
        raise ValueError(f"mesh {str(path)!r}: {error}") from None
    if not len(scene):
        raise ValueError(f"mesh {str(path)!r} has no usable triangles")
    return scene
