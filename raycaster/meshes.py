"""Procedural meshes the project makes itself (tests, lessons, benchmarks)."""

from __future__ import annotations

import io
import re
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import trimesh

from raycaster.files import COMPRESSED, inner_suffix, read_bytes
from raycaster.plain_obj import read_plain_obj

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


#: File endings read as meshes (through trimesh), each optionally compressed (see :data:`MESH_COMPRESSED`).
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".glb", ".gltf", ".off")
#: The compressed endings a mesh file may also have (``cube.obj.bz2``).
MESH_COMPRESSED = COMPRESSED
#: The most bytes of mesh data read (after decompression): a 2-million-triangle binary STL is 100 MB.
MAX_MESH_BYTES = 128 * 1024 * 1024
#: The most triangles a mesh file may hold (a lesson's mesh is for looking at, not for stress tests).
MAX_MESH_TRIANGLES = 2_000_000


def is_mesh_file(name: str | Path) -> bool:
    """Does ``name`` end like a mesh file (``.obj``, ``.stl.gz`` ...)?"""
    return inner_suffix(Path(name)) in MESH_SUFFIXES


def load_scene(path: str | Path) -> Scene:
    """A mesh file (OBJ, PLY, STL, GLB, OFF ... anything trimesh reads, optionally
    ``.gz``/``.bz2``/``.xz``-compressed) as a scene of triangles.

    The file is read by :func:`read_mesh` (limits checked before the mesh is
    parsed), then made a scene by :meth:`Scene.from_trimesh`.

    Raises
    ------
    ValueError
        One line naming the file: missing, unreadable, over a limit, or without usable triangles.
    """
    from raycaster.scene import Scene  # (scene imports nothing from here; kept local for clarity)

    path = Path(path)
    mesh = read_mesh(path)
    try:
        scene = Scene.from_trimesh(mesh)
    except ValueError as error:
        raise ValueError(f"mesh {str(path)!r}: {error}") from None
    if not len(scene):
        raise ValueError(f"mesh {str(path)!r} has no usable triangles")
    return scene


def read_mesh(path: str | Path) -> trimesh.Trimesh:
    """The mesh in file ``path``, read with limits checked before it is parsed: at most
    :data:`MAX_MESH_BYTES` bytes after decompression and :data:`MAX_MESH_TRIANGLES`
    triangles.  Only the file itself is read (no material or texture files beside it).
    A plain OBJ (``v`` and ``f`` lines) is read by :func:`~raycaster.plain_obj.read_plain_obj`,
    anything else by trimesh; both give the same mesh.

    Raises
    ------
    ValueError
        One line naming the file: missing, unreadable, over a limit, or without triangles.
    """
    path = Path(path)
    try:
        data = read_bytes(path, MAX_MESH_BYTES, "mesh")
    except FileNotFoundError:
        raise ValueError(f"no such mesh file {str(path)!r}") from None
    suffix = inner_suffix(path)
    data = data.removeprefix(b"\xef\xbb\xbf")  # a UTF-8 byte-order mark before a text format
    counted = count_triangles(data, suffix)
    if counted is not None and counted > MAX_MESH_TRIANGLES:
        raise ValueError(f"mesh {str(path)!r}: {counted:,} triangles is over the limit of {MAX_MESH_TRIANGLES:,}")
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            plain = read_plain_obj(data) if suffix == ".obj" else None
            if plain is not None:  # the mesh trimesh would make of it, without its reader's per-line work
                mesh = trimesh.Trimesh(*plain, process=True)
            else:
                mesh = trimesh.load(io.BytesIO(data), file_type=suffix.lstrip("."), force="mesh")
    except Exception as error:  # trimesh raises many kinds; all mean "unreadable"
        raise ValueError(f"cannot read mesh {str(path)!r}: {_one_line(error)}") from None
    if not hasattr(mesh, "faces") or len(mesh.faces) == 0:
        raise ValueError(f"mesh {str(path)!r} has no triangles")
    if len(mesh.faces) > MAX_MESH_TRIANGLES:
        raise ValueError(f"mesh {str(path)!r}: {len(mesh.faces):,} triangles is over the limit of "
                         f"{MAX_MESH_TRIANGLES:,}")
    return mesh


def count_triangles(data: bytes, suffix: str) -> int | None:
    """A lower bound on the triangles in mesh file ``data``, read without parsing
    the mesh (``None`` where the format gives no cheap count)."""
    if suffix == ".obj":
        return data.count(b"\nf ") + int(data.startswith(b"f "))
    if suffix == ".stl":
        if len(data) >= 84 and not data[:5].lower() == b"solid":
            return int.from_bytes(data[80:84], "little")
        return data.count(b"facet normal")
    if suffix == ".ply":
        header = data[:4096].split(b"end_header", 1)[0]
        match = re.search(rb"element\s+face\s+(\d+)", header)
        return int(match.group(1)) if match else None
    if suffix == ".off":
        lines = [ln for ln in data[:4096].splitlines() if ln.strip() and not ln.lstrip().startswith(b"#")]
        head = lines[1].split() if len(lines) > 1 and lines[0].strip().upper() == b"OFF" else []
        return int(head[1]) if len(head) >= 2 and head[1].isdigit() else None
    return None


def _one_line(error: Exception) -> str:
    """An exception's message on one line, at most 200 characters."""
    text = " ".join(str(error).split()) or type(error).__name__
    return text if len(text) <= 200 else text[:197] + "..."
