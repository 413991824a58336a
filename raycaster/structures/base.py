"""What every acceleration structure offers, and ``build(kind, scene, **params)``."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, Callable, ClassVar, Mapping, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from raycaster.events import NO_RECORDER, NullRecorder, Recorder
from raycaster.geometry import AABB, Plane, Ray
from raycaster.hit import Hit
from raycaster.narration import Words, fmt  # noqa: F401  (fmt: for the structures' words)
from raycaster.scene import Scene
from raycaster.structures.params import Param, validate
from raycaster.structures.preorder import Preorder
from raycaster.trace import Trace

if TYPE_CHECKING:
    from raycaster.batch.packing import Packed
    from raycaster.batch.result import BatchResult


#: What the narration calls each kind of structure.
NOUNS: dict[str, str] = {"bsp": "BSP tree", "bvh": "BVH", "grid": "uniform grid",
                         "kdtree": "k-d tree", "octree": "octree", "naive": "list of shapes"}


@dataclass(frozen=True)
class NodeView:
    """One node (or cell) of a structure, as a viewer draws it.

    Attributes
    ----------
    id : int
        Index in ``structure.nodes()``; events refer to nodes by this id.
    name : str
        The name shown on the slides ("1", "2"...).
    depth : int
        0 for the root.
    bounds : AABB or None
        The node's box or region (``None`` for an unbounded BSP region).
    children : tuple of int
    primitives : tuple of int
        The primitives stored in this node.
    parent : int or None
    plane : Plane or None
        The splitting plane of a k-d or BSP node.
    """

    id: int
    name: str
    depth: int
    bounds: AABB | None
    children: tuple[int, ...]
    primitives: tuple[int, ...]
    parent: int | None = None
    plane: Plane | None = None

    @property
    def is_leaf(self) -> bool:
        """True when the node has no children."""
        return not self.children


#: The words of the steps every traversal shares (a structure's ``WORDS`` may add more).
SHARED_WORDS: dict[str, Words] = {
    "shape_hit": "Test shape {name}: hit at t = {t}",
    "shape_missed": "Test shape {name}: missed",
    "closest": "{label} is the closest so far (t = {t})",
    "done_hit": "Intersection with {label}. Done!",
    "done_missed": "No intersection!",
}


def tree_sah_cost(nodes: list[NodeView]) -> float | None:
    """:meth:`Structure.sah_cost` of ``nodes``; ``None`` unless they form one tree of boxes."""
    roots = [n for n in nodes if n.parent is None]
    if len(roots) != 1 or any(n.bounds is None for n in nodes):
        return None
    root_area = roots[0].bounds.surface_area() if not roots[0].bounds.is_empty else 0.0
    if not root_area:
        return 0.0
    total = 0.0
    for n in nodes:
        area = n.bounds.surface_area() if not n.bounds.is_empty else 0.0
        total += area * (len(n.primitives) if n.is_leaf else 1)
    return total / root_area


class Structure(ABC):
    """An acceleration structure over a :class:`Scene`.

    Subclasses set ``kind``, ``pseudocode`` (the slide's, one string a line)
    and ``parameters`` (every build parameter, declared once: see
    :mod:`raycaster.structures.params`); ``defaults`` (each parameter's
    default value) is derived from ``parameters``.
    """

    kind: ClassVar[str]
    pseudocode: ClassVar[tuple[str, ...]] = ()
    #: The pseudocode lines (1-based) that are not the slide's own: added to make the code complete.
    added_lines: ClassVar[frozenset[int]] = frozenset()
    parameters: ClassVar[tuple[Param, ...]] = ()
    defaults: ClassVar[dict[str, Any]] = {}
    #: True if the traversal tests primitives stored in interior nodes too (a
    #: BVH given by hand); otherwise an interior node's list is only its build's.
    interior_primitives: ClassVar[bool] = False
    #: Build options worth exercising (tests run every structure with each).
    variants: ClassVar[tuple[dict[str, Any], ...]] = ({},)

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls.defaults = {p.name: p.default for p in cls.parameters}

    def __init__(self, scene: Scene, **params: Any) -> None:
        self.scene = scene
        self.params: dict[str, Any] = validate(self.kind, params, self.parameters)

    @classmethod
    def parameter(cls, name: str) -> Param:
        """The declaration of the build parameter ``name`` (``KeyError`` if there is none)."""
        for param in cls.parameters:
            if param.name == name:
                return param
        raise KeyError(name)

    @abstractmethod
    def intersect(self, ray: Ray, recorder: NullRecorder = NO_RECORDER) -> Hit | None:
        """The closest hit of ``ray`` (ties to the smaller primitive index), or ``None``;
        each step told to ``recorder`` (a :class:`~raycaster.events.Recorder` to keep them)."""

    def nodes(self) -> list[NodeView]:
        """The nodes or cells, for drawing; ``[]`` for structures without any."""
        return []

    def stats(self) -> dict[str, Any]:
        """Size figures: nodes, leaves, depth, references per primitive."""
        nodes = self.nodes()
        leaves = [n for n in nodes if n.is_leaf]
        refs = sum(len(n.primitives) for n in (nodes if self.interior_primitives else leaves))
        return {"nodes": len(nodes), "leaves": len(leaves),
                "depth": max((n.depth for n in nodes), default=0),
                "empty_leaves": sum(1 for n in leaves if not n.primitives),
                "references_per_primitive": refs / len(self.scene) if len(self.scene) else 0.0}

    def sah_cost(self) -> float | None:
        """The SAH cost of a tree of boxes (traversal and intersection cost 1):
        ``(sum of SA(interior) + sum of SA(leaf) x primitives(leaf)) / SA(root)``,
        over the nodes' own boxes (a k-d tree's or octree's cells).  ``None``
        for structures that are not one tree of bounded nodes (naive, grid, BSP)."""
        return tree_sah_cost(self.nodes())

    def check_ray(self, ray: Ray) -> None:
        """Raise ``ValueError`` if the ray's dimension is not the scene's."""
        if not isinstance(ray, Ray):
            raise TypeError(f"expected a Ray, got {type(ray).__name__}")
        if len(self.scene) and ray.dim != self.scene.dim:
            raise ValueError(f"a {ray.dim}D ray cannot be cast into a {self.scene.dim}D scene")

    @property
    def noun(self) -> str:
        """What the narration calls this structure ("BSP tree", "quadtree"...)."""
        if self.kind == "octree" and self.scene.dim == 2:
            return "quadtree"
        return NOUNS.get(self.kind, self.kind)

    def setup_narration(self, build: bool = False) -> str:
        """The words of the setup frame, step 0 of every trace: "The scene and its
        BSP tree, before any test" (a build: "The scene, before the first split")."""
        if build:
            first = {"bvh": "volume", "octree": "refinement", "grid": "cell"}.get(self.kind, "split")
            return f"The scene, before the first {first}"
        if self.kind == "naive":
            return "The scene, before any test"
        return f"The scene and its {self.noun}, before any test"

    def trace(self, ray: Ray) -> Trace:
        """Run :meth:`intersect` with a recorder and return the whole trace
        (step 0 the setup frame: the scene and the structure, nothing tested)."""
        recorder = Recorder()
        recorder.setup(self.setup_narration())
        hit = self.intersect(ray, recorder)
        return Trace(self.kind, dict(self.params), recorder.events, hit, recorder.counters,
                     ray=ray, pseudocode=self.pseudocode, added_lines=self.added_lines)

    # Helpers the traversals share --------------------------------------

    def test_primitive(self, ray: Ray, index: int, rec: NullRecorder, line: str,
                       node: int | None = None, t_range: tuple[float, float] | None = None,
                       cell: tuple[int, ...] | None = None, words: str | None = None,
                       say: Mapping[str, Any] | None = None) -> Hit | None:
        """``t = Intersect( ray , shape )``, recorded as a primitive test (``words``
        and ``say``: the step's words and their values, if not the usual
        "Test shape A: hit at t = 1")."""
        primitive = self.scene[index]
        found = primitive.intersect(ray)
        hit = Hit.of(found, index, primitive.label) if found is not None else None
        t = hit.t if hit is not None else None
        rec.prim_test(words or ("shape_hit" if hit else "shape_missed"), say, line=line, node=node, cell=cell,
                      primitive=index, t_range=t_range, t=t)
        return hit

    def record_best(self, hit: Hit, rec: NullRecorder, line: str, node: int | None = None,
                    cell: tuple[int, ...] | None = None, key: bool = True, words: str = "closest") -> None:
        """Record that ``hit`` is the closest so far (the recorder ignores it if it
        already knows a closer one: a local best of a sub-tree is no news)."""
        rec.hit(words, line=line, node=node, cell=cell, primitive=hit.primitive, key=key, t=hit.t)

    def finish(self, hit: Hit | None, rec: NullRecorder, line: str, words: str | None = None,
               say: Mapping[str, Any] | None = None) -> Hit | None:
        """Record the ``done`` event and return ``hit`` (``say``: more values for the words)."""
        rec.done(words or ("done_hit" if hit else "done_missed"), say, line=line, hit=hit)
        return hit

    # --- Computed once, on first use: a structure does not change once built (the viewer and exporter read these) ---

    @cached_property
    def node_list(self) -> list[NodeView]:
        """:meth:`nodes`, computed once (a big tree's takes a while)."""
        return self.nodes()

    @cached_property
    def summary(self) -> dict[str, Any]:
        """:meth:`stats`, computed once."""
        return self.stats()

    @cached_property
    def root_ids(self) -> list[int]:
        """The ids of the nodes without a parent, in order."""
        return [node.id for node in self.node_list if node.parent is None]

    @cached_property
    def node_depths(self) -> np.ndarray:
        """Every node's depth, by node id."""
        return np.array([n.depth for n in self.node_list], dtype=np.int64)

    @cached_property
    def node_names(self) -> list[str]:
        """Every node's name, by node id."""
        return [node.name for node in self.node_list]

    @cached_property
    def node_leaves(self) -> np.ndarray:
        """A mask over node ids: the nodes without children."""
        return np.array([node.is_leaf for node in self.node_list], dtype=bool)

    @cached_property
    def node_boxes(self) -> dict[int, tuple[tuple[float, ...], tuple[float, ...], list[tuple[float, float]] | None]]:
        """Each node with a non-empty box: ``(lo, hi, region)`` as plain floats, by node id.

        ``region`` is a 2D BSP cell's polygon (``None`` elsewhere).
        """
        region = getattr(self, "region", None) if self.scene.dim == 2 else None
        boxes = {}
        for node in self.node_list:
            if node.bounds is None or node.bounds.is_empty:
                continue
            polygon = [(float(p[0]), float(p[1])) for p in region(node.id)] if region else None
            boxes[node.id] = (tuple(map(float, node.bounds.lo)), tuple(map(float, node.bounds.hi)), polygon)
        return boxes

    @cached_property
    def node_has_box(self) -> np.ndarray:
        """A mask over node ids: the nodes in :attr:`node_boxes`."""
        mask = np.zeros(len(self.node_list), dtype=bool)
        mask[np.fromiter(self.node_boxes, dtype=np.int64, count=len(self.node_boxes))] = True
        return mask

    @cached_property
    def preorder(self) -> Preorder:
        """The nodes in depth-first preorder (see :class:`Preorder`)."""
        return Preorder.of(self.node_list)

    @cached_property
    def drawn_items(self) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """Room for the draw items a viewer made of this structure's nodes, to give again (they are frozen)."""
        return {}


    # The batch path (raycaster.batch) ------------------------------------

    @cached_property
    def packed(self) -> Packed:
        """The flat arrays the compiled kernel reads, packed on first use by the packer
        registered for ``kind`` (:mod:`raycaster.batch.packing`), then kept.

        Keeping them is safe: a built tree does not change (moving a shape builds a
        new scene and a new structure, and so a new pack), and traversal options
        such as the BVH's ``ordering`` are read from ``params`` at each call, never packed.

        Raises
        ------
        KeyError
            If ``kind`` has no packer.
        """
        from raycaster.batch.packing import pack

        return pack(self)

    def intersect_many(self, origins: ArrayLike, directions: ArrayLike, t_min: ArrayLike = 0.0,
                       t_max: ArrayLike = np.inf, method: str = "auto") -> BatchResult:
        """Trace many rays at once: per ray, what ``intersect(ray, CountingRecorder())``
        returns and counts, the same hit and the very same counters, ray for ray.

        Two paths give those answers (:func:`raycaster.batch.driver.intersect_many`):

        - compiled (numba, the optional extra ``fast``) for scenes of 3D
          triangles: the structure's kernel (its module in :mod:`raycaster.batch`),
          each ray on its own, across all cores;
        - otherwise the reference itself, one ray at a time (no numba, 2D
          scenes, other shapes, or a BLAS whose rounding the kernels do not reproduce).

        Parameters
        ----------
        origins, directions : (n, dim) array_like
            One ray a row; directions need not be unit length, and must not be zero.
        t_min, t_max : float or (n,) array_like
            Each ray's parameter interval (default ``[0, inf]``).
        method : {"auto", "compiled", "reference"}
            ``"auto"`` takes the compiled kernel where it applies
            (:func:`raycaster.batch.compiled_path`); ``"reference"`` loops over the rays in Python.

        Returns
        -------
        BatchResult
            ``t`` (inf on a miss), ``primitive`` (-1 on a miss) and every counter
            (zero where the structure has no such step: a BVH visits no cells, a BSP
            tests no boxes).

        Raises
        ------
        ValueError
            On a malformed ray (NaN, infinite, zero direction, ``t_max <= t_min``,
            wrong dimension), naming the first bad row; an unknown ``method``; or
            ``"compiled"`` where the kernel does not apply.
        """
        from raycaster.batch.driver import intersect_many

        return intersect_many(self, origins, directions, t_min, t_max, method)


S = TypeVar("S", bound=type[Structure])
_REGISTRY: dict[str, type[Structure]] = {}


def register(cls: S) -> S:
    """Class decorator: make ``cls`` available to :func:`build` under ``cls.kind``."""
    _REGISTRY[cls.kind] = cls
    return cls


def kinds() -> list[str]:
    """The registered structure kinds, in lecture order."""
    order = ["naive", "bvh", "grid", "octree", "kdtree", "bsp"]
    return sorted(_REGISTRY, key=lambda k: order.index(k) if k in order else len(order))


def structure_class(kind: str) -> type[Structure]:
    """The class registered for ``kind``; ``ValueError`` listing the kinds if unknown."""
    if kind not in _REGISTRY:
        raise ValueError(f"unknown structure {kind!r} (expected: {', '.join(kinds())})")
    return _REGISTRY[kind]


def build(kind: str, scene: Scene, **params: Any) -> Structure:
    """Build the structure ``kind`` over ``scene``.

    Parameters
    ----------
    kind : {"naive", "bvh", "grid", "octree", "kdtree", "bsp"}
    scene : Scene
    **params
        Build parameters of that structure (see its ``parameters``).

    Raises
    ------
    ValueError
        On an unknown kind; a :class:`~raycaster.structures.params.ParamError`
        (a ``ValueError``) on an unknown parameter or a value its declaration
        refuses, naming the field, before any work starts.
    """
    cls = structure_class(kind)
    return cls(scene, **validate(kind, params, cls.parameters))


def thickness(scene: Scene) -> float:
    """How much the slide's WARNING thickens a singular box: a tiny fraction of
    the scene's size, far above rounding error and far below any feature."""
    return 1e-9 * scene.scale()


Builder = Callable[..., Structure]
