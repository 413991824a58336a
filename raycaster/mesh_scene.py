"""A scene of a mesh's triangles, held as arrays; a ``Triangle`` is made only when asked for.

A mesh of a million triangles would need a million :class:`~raycaster.primitives.Triangle`
objects (seconds, and a kilobyte each) before anything could be built.  A
:class:`MeshScene` keeps the truth in one ``(m, 3, 3)`` array of corners and
computes what the builders and the batch traversal read (boxes, centroids,
normals, the bounds, which faces are degenerate) in numpy, with the very
operations a ``Triangle`` uses, so the numbers are the same bit for bit.
``scene[i]`` and ``scene.primitives`` still give ``Triangle`` objects (labelled
``T0``, ``T1``, ... by face), made on first access and kept: the reference
traversals and the lessons see the scene :meth:`Scene.from_trimesh` always made.
"""

from __future__ import annotations

import operator
from functools import cached_property
from typing import Any, Iterator, Sequence, overload

import numpy as np
from numpy.typing import NDArray

from raycaster.geometry import AABB
from raycaster.primitives import Triangle
from raycaster.primitives.shapes3d import scaled_normals
from raycaster.scene import MESH_SCENE, Dropped, Scene


class LazyTriangles(Sequence[Triangle]):
    """The triangles of a :class:`MeshScene`, as a read-only list: item ``i`` is made on first access."""

    def __init__(self, scene: "MeshScene") -> None:
        self._scene = scene
        self._made: list[Triangle | None] = [None] * len(scene.triangles)

    def __len__(self) -> int:
        return len(self._made)

    @overload
    def __getitem__(self, index: int) -> Triangle: ...

    @overload
    def __getitem__(self, index: slice) -> list[Triangle]: ...

    def __getitem__(self, index: int | slice) -> Triangle | list[Triangle]:
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        i = operator.index(index)
        if i < 0:
            i += len(self._made)
        if not 0 <= i < len(self._made):
            raise IndexError("triangle index out of range")
        made = self._made[i]
        if made is None:
            made = self._made[i] = Triangle(*self._scene.triangles[i], label=self._scene.label(i))
        return made

    def __iter__(self) -> Iterator[Triangle]:
        for i in range(len(self._made)):
            yield self[i]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Sequence) or isinstance(other, (str, bytes)):
            return NotImplemented
        return len(self) == len(other) and all(a is b or a == b for a, b in zip(self, other))

    __hash__ = None  # type: ignore[assignment]  # as a list's

    def __repr__(self) -> str:
        return f"<{len(self)} triangles of a mesh scene, {sum(t is not None for t in self._made)} made>"


class MeshScene(Scene):
    """The non-degenerate triangles of an ``(m, 3, 3)`` array of corners, labelled
    ``{label_prefix}{face}``; a degenerate one (``Triangle.is_degenerate``) is in ``dropped``.

    Parameters
    ----------
    corners : (m, 3, 3) float ndarray
        Each face's three vertices, all finite.
    label_prefix : str
        The labels' prefix (``"T"``: ``T0``, ``T1``, ... by face number, so labels survive dropping).
    """

    def __init__(self, corners: NDArray[np.float64], label_prefix: str = "T") -> None:  # noqa: D107
        # (Scene.__init__ is not called: it would make every Triangle.)
        corners = np.ascontiguousarray(corners, dtype=np.float64).reshape(-1, 3, 3)
        scaled, double_area = scaled_normals(corners)
        keep = (double_area > 0.0) & np.isfinite(double_area)
        self.dim: int = 3
        self.label_prefix = label_prefix
        every = bool(keep.all())
        #: The face number of each primitive (its place in the input, before dropping).
        self.faces: NDArray[np.int64] = np.flatnonzero(keep)
        self._corners = corners if every else np.ascontiguousarray(corners[keep])
        self.scaled_normals: NDArray[np.float64] = scaled if every else np.ascontiguousarray(scaled[keep])
        self.double_areas: NDArray[np.float64] = double_area if every else double_area[keep]
        self.dropped: list[Dropped] = [Dropped(int(i), f"degenerate triangle {label_prefix}{i}")
                                       for i in np.flatnonzero(~keep)]
        self.primitives: LazyTriangles = LazyTriangles(self)  # type: ignore[assignment]
        self.bounds: AABB = (AABB(self.box_lo.min(axis=0), self.box_hi.max(axis=0)) if len(self)
                             else AABB.empty(3))

    def label(self, index: int) -> str:
        """The label of primitive ``index``."""
        return f"{self.label_prefix}{self.faces[index]}"

    @property
    def labels(self) -> list[str]:
        """The label of each primitive, by index."""
        return [f"{self.label_prefix}{face}" for face in self.faces.tolist()]

    def index_of(self, label: str) -> int:
        """The index of the primitive labelled ``label``."""
        digits = label[len(self.label_prefix):] if label.startswith(self.label_prefix) else ""
        if digits.isdecimal() and digits.isascii() and str(int(digits)) == digits:
            at = int(np.searchsorted(self.faces, int(digits)))
            if at < len(self.faces) and self.faces[at] == int(digits):
                return at
        raise KeyError(f"no primitive labelled {label!r}")

    def primitive_bounds(self, index: int) -> AABB:
        """The bounding box of primitive ``index``."""
        return AABB(self.box_lo[index].copy(), self.box_hi[index].copy())

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: the triangles' own descriptions, as ``Triangle.to_dict`` gives them."""
        return {"dim": 3, "primitives": [{"kind": "triangle", "label": label, "vertices": vertices}
                                         for label, vertices in zip(self.labels, self._corners.tolist())]}

    @property
    def triangles(self) -> NDArray[np.float64]:  # type: ignore[override]
        """The triangles' vertices, one ``(m, 3, 3)`` array in primitive order (read it, do not write it)."""
        return self._corners

    @cached_property
    def normals(self) -> NDArray[np.float64]:
        """Each triangle's unit normal ``Triangle.normal``, one ``(m, 3)`` array."""
        return self.scaled_normals / self.double_areas[:, None]

    @cached_property
    def box_lo(self) -> NDArray[np.float64]:
        """The triangles' bounding boxes' low corners, ``(m, 3)``."""
        return self._corners.min(axis=1)

    @cached_property
    def box_hi(self) -> NDArray[np.float64]:
        """The triangles' bounding boxes' high corners, ``(m, 3)``."""
        return self._corners.max(axis=1)

    @cached_property
    def centroids(self) -> NDArray[np.float64]:
        """Each triangle's ``Triangle.centroid()`` (the mean of its corners), ``(m, 3)``."""
        return self._corners.mean(axis=1)

    @cached_property
    def is_triangle(self) -> NDArray[np.bool_]:
        """A mask over the primitives: all triangles."""
        return np.ones(len(self), dtype=bool)


MESH_SCENE[:] = [MeshScene]
