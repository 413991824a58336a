"""A tree built by hand: the splits a student places, one at a time, and undone.

The viewer's "Build it yourself" mode (:mod:`viz.viewer.build_yourself`) keeps
one :class:`HandTree` for the 2D lessons of the k-d tree, the BSP tree and the
BVH.  Each placement is one *step* of :attr:`HandTree.steps`; the tree is
what the structure's own build makes of those steps as the parameter it gives
by hand (a k-d tree's ``splits``, a BSP's ``planes``, a BVH's ``groups``), so
the hand tree is drawn, traversed and saved exactly as a lesson's tree is.

- k-d tree: a click at a point splits the region under it, through the point,
  along the next axis (alternating with depth, as the lecture's build does) or
  a chosen one.
- BSP: a drag from ``a`` to ``b`` splits the region under the drag's middle by
  the line through ``a`` and ``b`` (its right side on your right walking from ``a``).
- BVH: a dragged box groups the shapes wholly inside it into a new volume,
  inside the smallest volume that holds them all.

Undo drops the last step: a later step never changes an earlier one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from raycaster.geometry import AABB, Plane
from raycaster.scene import Scene
from raycaster.structures import Structure, build
from raycaster.structures.bsp_build import point_side
from raycaster.structures.params import MAX_PLANES
from raycaster.structures.base import thickness

#: The structures a student can build by hand.
HAND_KINDS = ("kdtree", "bsp", "bvh")
#: The shortest drag (in scene units, relative to the scene's size) that makes a BSP line.
MIN_DRAG = 1e-3

#: A BVH group, nested: shape labels and groups.
Group = list[Any]


class HandError(ValueError):
    """A placement that is refused; ``str(error)`` is one line the viewer shows."""


@dataclass
class HandTree:
    """The steps of a tree built by hand, and the tree they make.

    Parameters
    ----------
    kind : {"kdtree", "bsp", "bvh"}
    scene : Scene
        A 2D scene.
    base_params : dict
        The other build parameters kept as the lesson has them (a BVH's
        ``ordering``); the hand-given one is replaced.

    Attributes
    ----------
    steps : list
        k-d: ``{"axis", "at", "parent", "side"}`` splits; BSP: ``{"through",
        "parent", "side"}`` planes; BVH: the label sets of the groups, in the order placed.
    axis : {"alternate", "x", "y"}
        The axis of the next k-d split.
    """

    kind: str
    scene: Scene
    base_params: dict[str, Any] = field(default_factory=dict)
    steps: list[Any] = field(default_factory=list)
    axis: str = "alternate"

    def __post_init__(self) -> None:
        if self.kind not in HAND_KINDS:
            raise HandError(f"a {self.kind} cannot be built by hand (only {', '.join(HAND_KINDS)})")
        if self.scene.dim != 2:
            raise HandError("trees are built by hand in 2D scenes only")
        if self.kind == "bvh" and any(not p.label for p in self.scene):
            raise HandError("a BVH is grouped by the shapes' labels: every shape needs one")
        given = {"kdtree": "splits", "bsp": "planes", "bvh": "groups"}[self.kind]
        self.base_params = {k: v for k, v in self.base_params.items() if k != given}

    # What the steps make ---------------------------------------------------

    def params(self) -> dict[str, Any]:
        """The build parameters of the hand tree (for :func:`raycaster.structures.build` and a lesson file)."""
        if self.kind == "kdtree":
            return {"splits": [dict(s) for s in self.steps]}
        if self.kind == "bsp":
            return {**self.base_params, "planes": [dict(p) for p in self.steps]}
        return {**self.base_params, "groups": self.groups()}

    def structure(self) -> Structure:
        """The hand tree, built; a BSP without planes yet is the list of shapes (one region, every shape)."""
        if self.kind == "bsp" and not self.steps:
            return build("naive", self.scene)
        return build(self.kind, self.scene, **self.params())

    def groups(self) -> Group:
        """The BVH's nested groups: the root lists every shape; each step's group nests in the smallest holding it."""
        root: Group = list(self.scene.labels)
        for labels in self.steps:
            _insert(root, set(labels))
        return root

    # Placing ------------------------------------------------------------------

    def split_at(self, point: Sequence[float]) -> dict[str, Any]:
        """k-d: split the region under ``point`` through it; the split added."""
        self._need("kdtree")
        p = np.asarray(point, dtype=float)
        root = self.scene.bounds.padded(thickness(self.scene))
        if not root.contains(p):
            raise HandError("click inside the scene's box to split a region")
        parent, side, depth = self._leaf_of(p, lambda s: "left" if p["xy".index(s["axis"])] <= s["at"] else "right")
        axis = depth % 2 if self.axis == "alternate" else "xy".index(self.axis)
        split: dict[str, Any] = {"axis": "xy"[axis], "at": round(float(p[axis]), 4)}
        if parent is not None:
            split.update(parent=parent, side=side)
        return self._add(split)

    def plane_through(self, a: Sequence[float], b: Sequence[float]) -> dict[str, Any]:
        """BSP: split the region under the middle of ``a``-``b`` by the line through them; the plane added."""
        self._need("bsp")
        a_, b_ = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if np.linalg.norm(b_ - a_) <= MIN_DRAG * self.scene.scale():
            raise HandError("drag a line (press, move, release) to place a plane")
        middle = (a_ + b_) / 2
        parent, side, _ = self._leaf_of(middle, lambda s: point_side(Plane.line_through(*s["through"]), middle))
        plane: dict[str, Any] = {"through": [[round(float(x), 4) for x in a_], [round(float(x), 4) for x in b_]]}
        if parent is not None:
            plane.update(parent=parent, side=side)
        return self._add(plane)

    def group_box(self, lo: Sequence[float], hi: Sequence[float]) -> list[str]:
        """BVH: group the shapes wholly inside the box ``lo``-``hi``; their labels."""
        self._need("bvh")
        box = AABB(np.minimum(lo, hi), np.maximum(lo, hi))
        inside = np.all((self.scene.box_lo >= box.lo) & (self.scene.box_hi <= box.hi), axis=1)
        labels = [self.scene[int(i)].label for i in np.flatnonzero(inside)]
        if not labels:
            raise HandError("drag a box around whole shapes to group them")
        root: Group = list(self.scene.labels)
        for earlier in self.steps:
            _insert(root, set(earlier))
        _insert(root, set(labels))   # raises if the box cuts a group or repeats one
        return self._add(sorted(labels))

    def undo(self) -> Any:
        """Drop the last step; it is returned (None when there was none)."""
        return self.steps.pop() if self.steps else None

    # Helpers ------------------------------------------------------------------

    def _need(self, kind: str) -> None:
        if self.kind != kind:
            raise HandError(f"this is a {self.kind}, not a {kind}")

    def _add(self, step: Any) -> Any:
        if len(self.steps) >= MAX_PLANES:
            raise HandError(f"a tree built by hand has at most {MAX_PLANES} splits")
        self.steps.append(step)
        try:
            self.structure()
        except ValueError as error:
            self.steps.pop()
            raise HandError(str(error)) from None
        return step

    def _leaf_of(self, point: np.ndarray, side_of: Any) -> tuple[int | None, str | None, int]:
        """Walk the given splits down to the empty slot holding ``point``: (parent number, side, depth)."""
        if not self.steps:
            return None, None, 0
        number, depth = 1, 1
        while True:
            side = side_of(self.steps[number - 1])
            child = next((k + 1 for k, s in enumerate(self.steps) if s.get("parent") == number
                          and s.get("side") == side), None)
            if child is None:
                return number, side, depth
            number, depth = child, depth + 1


def _labels_under(entry: Any) -> set[str]:
    if isinstance(entry, str):
        return {entry}
    return set().union(*(_labels_under(e) for e in entry)) if entry else set()


def _insert(group: Group, labels: set[str]) -> None:
    """Nest a new group of ``labels`` in the smallest group of ``group`` holding them all."""
    for entry in group:
        if isinstance(entry, list) and labels <= _labels_under(entry):
            if labels == _labels_under(entry):
                raise HandError(f"those shapes ({', '.join(sorted(labels))}) are a group already")
            _insert(entry, labels)
            return
    if labels == _labels_under(group):
        raise HandError(f"those shapes ({', '.join(sorted(labels))}) are a group already")
    taken = []
    for entry in group:
        under = _labels_under(entry)
        if under & labels and not under <= labels:
            raise HandError("the box cuts a group: take all of its shapes or none")
        if under <= labels:
            taken.append(entry)
    for entry in taken:
        group.remove(entry)
    group.append(taken)
