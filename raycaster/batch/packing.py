"""The contract between a structure and the batch driver: its packed form.

A structure's batch module (:mod:`raycaster.batch.bvh`, ``grid``, ``octree``,
``kdtree``, ``bsp``, ``naive``) supplies two things:

- a *packer*, registered here under the structure's kind with :func:`packer`:
  the built structure in, a :class:`Packed` out (a small frozen dataclass of
  the flat arrays its kernel reads, taken from the structure's public views,
  never recomputed differently, so they describe exactly what the reference
  traverses);
- the packed form's :meth:`Packed.trace`, which hands those arrays and the
  rays to its compiled kernel.

The driver (:mod:`raycaster.batch.driver`) does the rest, the same way for all
of them.  A structure packs itself once: ``structure.packed``
(:attr:`raycaster.structures.base.Structure.packed`) calls :func:`pack`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Mapping, NamedTuple, TypeVar
from weakref import WeakKeyDictionary

import numpy as np
from numpy.typing import NDArray

from raycaster.batch.kernels import AREA, MOLLER
from raycaster.primitives import Triangle

if TYPE_CHECKING:
    from raycaster.scene import Scene
    from raycaster.structures.base import Structure


class Rays(NamedTuple):
    """One batch of checked rays, as C-contiguous writable arrays (what every kernel takes first)."""

    origins: NDArray[np.float64]
    directions: NDArray[np.float64]
    inverses: NDArray[np.float64]
    t_min: NDArray[np.float64]
    t_max: NDArray[np.float64]


class Answers(NamedTuple):
    """Where every kernel writes, one row a ray: ``t`` (inf on a miss), ``primitive`` (-1 on a miss)
    and ``counts``, one column a counter of :data:`raycaster.batch.result.COUNTERS` (zero to start)."""

    t: NDArray[np.float64]
    primitive: NDArray[np.int64]
    counts: NDArray[np.int64]


@dataclass(frozen=True, eq=False)
class Packed(ABC):
    """A built structure as the flat arrays its compiled kernel reads."""

    @abstractmethod
    def arrays(self) -> tuple[np.ndarray, ...]:
        """The arrays, as the kernel takes them."""

    @property
    def nbytes(self) -> int:
        """Memory of the arrays: what :func:`raycaster.batch.memory.packed_bytes` reports."""
        return int(sum(a.nbytes for a in self.arrays()))

    @abstractmethod
    def trace(self, rays: Rays, answers: Answers, params: Mapping[str, Any]) -> None:
        """Trace ``rays`` with the compiled kernel, writing into ``answers`` (at least one ray).

        ``params`` are the structure's, read at each call: a traversal option
        (the BVH's ``ordering``) is never packed, so a copy of a structure with
        another option (as ``rayviz bench`` makes) cannot run a stale one."""


P = TypeVar("P", bound=Packed)


class Packer(NamedTuple):
    """A registered packer: the function, and what its kernel is called in errors."""

    pack: Callable[..., Packed]
    traversal: str


_PACKERS: dict[str, Packer] = {}


def packer(kind: str, traversal: str) -> Callable[[Callable[..., P]], Callable[..., P]]:
    """Decorator: register ``pack(structure) -> Packed`` for the structures of ``kind``.

    ``traversal`` names the kernel in errors ("k-d tree traversal")."""

    def register(pack_function: Callable[..., P]) -> Callable[..., P]:
        _PACKERS[kind] = Packer(pack_function, traversal)
        return pack_function

    return register


def packer_of(kind: str) -> Packer | None:
    """The packer registered for ``kind``, or ``None`` (no compiled kernel)."""
    return _PACKERS.get(kind)


def pack(structure: Structure) -> Packed:
    """``structure`` packed by the packer of its kind (``structure.packed`` keeps the result).

    Raises
    ------
    KeyError
        If no packer is registered for ``structure.kind``.
    """
    return _PACKERS[structure.kind].pack(structure)


def offsets(counts: list[int] | NDArray[np.int64]) -> NDArray[np.int64]:
    """``[0, c0, c0 + c1, ...]``: item ``k``'s rows are ``offsets[k]:offsets[k + 1]``."""
    return np.concatenate([[0], np.cumsum(np.asarray(counts, dtype=np.int64))]).astype(np.int64)


#: :func:`triangles_only` of each scene seen (a scene does not change; every batch call asks).
_TRIANGLES_ONLY: WeakKeyDictionary[Scene, bool] = WeakKeyDictionary()


def triangles_only(scene: Scene) -> bool:
    """True if every primitive of ``scene`` is a (non-degenerate) :class:`Triangle` (found once a scene)."""
    if getattr(scene, "scaled_normals", None) is not None:  # a MeshScene: nothing else, by construction
        return True
    known = _TRIANGLES_ONLY.get(scene)
    if known is None:
        known = _TRIANGLES_ONLY[scene] = all(type(p) is Triangle and not p.is_degenerate for p in scene.primitives)
    return known


def pack_triangles(scene: Scene) -> NDArray[np.float64]:
    """One row of 17 per triangle of a triangle scene: vertices, scaled and unit
    normals, twice the area and the method code, taken from the triangles themselves."""
    count = len(scene)
    table = np.zeros((count, 17))
    if not count:
        return table
    if getattr(scene, "scaled_normals", None) is not None:  # a MeshScene's arrays: the same numbers, no objects
        return _mesh_rows(scene, slice(None))
    prims: list[Triangle] = scene.primitives  # type: ignore[assignment]
    table[:, 0:9] = np.array([p.vertices for p in prims]).reshape(count, 9)
    table[:, 9:12] = [p.scaled_normal for p in prims]
    table[:, 12:15] = [p.normal for p in prims]
    table[:, 15] = [p.double_area for p in prims]
    table[:, 16] = [MOLLER if p.method == "moller" else AREA for p in prims]
    return table


def rows_of(scene: Scene, shapes: NDArray[np.int64]) -> NDArray[np.float64]:
    """The triangle rows of ``shapes`` (scene indices), in that order: a structure's references."""
    if getattr(scene, "scaled_normals", None) is not None:  # a MeshScene: only the rows asked for
        return _mesh_rows(scene, shapes)
    return np.ascontiguousarray(pack_triangles(scene)[shapes])


def _mesh_rows(scene: Scene, rows: slice | NDArray[np.int64]) -> NDArray[np.float64]:
    """:func:`pack_triangles`' rows ``rows`` of a :class:`~raycaster.mesh_scene.MeshScene`, from its arrays
    (its triangles are all ``method="area"``, as ``Scene.from_trimesh`` makes them)."""
    corners = scene.triangles[rows]
    table = np.empty((len(corners), 17))
    table[:, 0:9] = corners.reshape(-1, 9)
    table[:, 9:12] = scene.scaled_normals[rows]  # type: ignore[attr-defined]
    table[:, 12:15] = scene.normals[rows]  # type: ignore[attr-defined]
    table[:, 15] = scene.double_areas[rows]  # type: ignore[attr-defined]
    table[:, 16] = AREA
    return table
