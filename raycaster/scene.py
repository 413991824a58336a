"""A scene: labelled primitives, all 2D or all 3D, and their bounds."""

from __future__ import annotations

import string
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Iterable, Sequence

import numpy as np

from raycaster.geometry import AABB
from raycaster.primitives import Primitive, Triangle


def default_label(index: int) -> str:
    """``A``, ``B``, ... ``Z``, ``AA``, ``AB``, ... as on the slides."""
    letters = string.ascii_uppercase
    label = ""
    index += 1
    while index > 0:
        index, rest = divmod(index - 1, 26)
        label = letters[rest] + label
    return label


#: The array-backed scene of a triangle mesh, :class:`raycaster.mesh_scene.MeshScene`: it
#: builds on :class:`Scene`, so it puts itself here when imported (``raycaster`` imports it).
MESH_SCENE: list[type["Scene"]] = []


@dataclass(frozen=True)
class Dropped:
    """A primitive the scene left out, and why."""

    index: int
    reason: str


class Scene:
    """Labelled primitives and their bounds.

    Degenerate primitives (zero-area triangles, zero-length segments) can
    never be hit; they are dropped, and ``scene.dropped`` says which and why.

    Parameters
    ----------
    primitives : sequence of Primitive
        All 2D or all 3D.  Primitives without a label get ``A``, ``B``, ...
        by position (in the input, so labels survive dropping).

    Raises
    ------
    ValueError
        If the primitives mix 2D and 3D.
    """

    def __init__(self, primitives: Iterable[Primitive]) -> None:
        given = list(primitives)
        dims = {p.dim for p in given}
        if len(dims) > 1:
            raise ValueError("a scene's primitives must be all 2D or all 3D, got both")
        self.dim: int = dims.pop() if dims else 3
        self.primitives: list[Primitive] = []
        self.dropped: list[Dropped] = []
        for index, primitive in enumerate(given):
            if primitive.label is None:
                primitive.label = default_label(index)
            if primitive.is_degenerate:
                self.dropped.append(Dropped(index, f"degenerate {primitive.kind} {primitive.label}"))
            else:
                self.primitives.append(primitive)
        self._bounds = [p.bounds() for p in self.primitives]
        self.bounds: AABB = AABB.union_of(self._bounds, self.dim)

    def __len__(self) -> int:
        return len(self.primitives)

    def __getitem__(self, index: int) -> Primitive:
        return self.primitives[index]

    @property
    def labels(self) -> list[str]:
        """The label of each primitive, by index."""
        return [p.label or "" for p in self.primitives]

    def primitive_bounds(self, index: int) -> AABB:
        """The bounding box of primitive ``index`` (cached)."""
        return self._bounds[index]

    def index_of(self, label: str) -> int:
        """The index of the primitive labelled ``label``."""
        for index, primitive in enumerate(self.primitives):
            if primitive.label == label:
                return index
        raise KeyError(f"no primitive labelled {label!r}")

    def scale(self) -> float:
        """A length typical of the scene: its largest extent, or the size of
        its coordinates when it is flat, never zero."""
        if not self.primitives:
            return 1.0
        extent = float(np.max(self.bounds.extent))
        if extent > 0:
            return extent
        magnitude = float(np.max(np.abs(np.concatenate([self.bounds.lo, self.bounds.hi]))))
        return magnitude if magnitude > 0 else 1.0

    @classmethod
    def from_trimesh(cls, mesh: Any, label_prefix: str | None = None) -> "Scene":
        """A scene of the triangles of a ``trimesh.Trimesh`` (or anything with
        ``vertices`` and ``faces``); zero-area faces are dropped and counted.

        The scene is a :class:`~raycaster.mesh_scene.MeshScene`: arrays, with each
        ``Triangle`` (labelled ``T0``, ``T1``, ... by face) made when first asked for."""
        vertices = np.asarray(mesh.vertices, dtype=np.float64)
        faces = np.asarray(mesh.faces, dtype=np.int64)
        if vertices.ndim != 2 or vertices.shape[1] != 3:
            raise ValueError("mesh vertices must be an (n, 3) array")
        if faces.size and (faces.ndim != 2 or faces.shape[1] != 3):
            raise ValueError("mesh faces must be an (m, 3) array of triangles")
        if not np.all(np.isfinite(vertices)):
            raise ValueError("mesh has NaN or infinite vertex coordinates")
        if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
            raise ValueError("mesh faces refer to vertices that do not exist")
        return MESH_SCENE[0](vertices[faces.reshape(-1, 3)], label_prefix or "T")

    @classmethod
    def from_triangles(cls, triangles: Sequence[Sequence[Sequence[float]]] | np.ndarray) -> "Scene":
        """A scene from an ``(m, 3, 3)`` array of triangle vertices (labelled ``T0``, ``T1``, ...)."""
        corners = np.asarray(triangles, float)
        if corners.ndim == 3 and corners.shape[1:] == (3, 3) and np.all(np.isfinite(corners)):
            return MESH_SCENE[0](corners, "T")
        return cls(Triangle(*tri, label=f"T{i}") for i, tri in enumerate(corners))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: the primitives' own descriptions."""
        return {"dim": self.dim, "primitives": [p.to_dict() for p in self.primitives]}

    # --- Computed once, on first use: a scene does not change once made (the viewer and exporter read these) ---

    @cached_property
    def box_lo(self) -> np.ndarray:
        """The primitives' bounding boxes' low corners, one ``(n, dim)`` array in primitive order."""
        return np.array([b.lo for b in self._bounds], dtype=np.float64).reshape(len(self), self.dim)

    @cached_property
    def box_hi(self) -> np.ndarray:
        """The primitives' bounding boxes' high corners, one ``(n, dim)`` array in primitive order."""
        return np.array([b.hi for b in self._bounds], dtype=np.float64).reshape(len(self), self.dim)

    @cached_property
    def centroids(self) -> np.ndarray:
        """Each primitive's :meth:`~raycaster.primitives.Primitive.centroid`, one ``(n, dim)`` array."""
        return np.array([p.centroid() for p in self.primitives], dtype=np.float64).reshape(len(self), self.dim)

    @cached_property
    def is_triangle(self) -> np.ndarray:
        """A mask over the primitives: the triangles."""
        return np.array([p.kind == "triangle" for p in self.primitives], dtype=bool)

    @cached_property
    def triangles(self) -> np.ndarray:
        """The triangles' vertices as one ``(m, 3, 3)`` array, in primitive order."""
        return np.array([p.vertices for p in self.primitives if p.kind == "triangle"],
                        dtype=np.float64).reshape(-1, 3, 3)
