"""What a tree costs: an SAH cost of the whole tree, and the work of rays through it.

The same figures for a tree built by hand and for the automatic builder's, so
a student can set them side by side:

- :func:`sah_cost`: the surface area heuristic with traversal and intersection
  cost 1, ``(sum of SA(interior) + sum of SA(leaf) x shapes(leaf)) / SA(root)``.
  For a BVH over its volumes' boxes (:meth:`BVH.sah_cost`); for a k-d tree and
  a BSP tree, defined the same way over their *regions* (a k-d cell is a box;
  a BSP region is the polygon its half-planes cut from the scene's box, and its
  "surface area" is that polygon's perimeter, as a 2D box's is).  A tree that
  is one leaf costs the number of shapes: every ray tests every shape.
- :func:`ray_costs`: node visits, box tests and shape tests, counted by the
  structure's own traversal (:meth:`Structure.intersect_many`, the counters of
  a :class:`~raycaster.events.CountingRecorder`), for the lesson's ray and for
  a few hundred random rays (:func:`random_rays`, the same rays for both trees).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from raycaster.geometry import Ray
from raycaster.scene import Scene
from raycaster.structures import Structure

#: How many random rays the cost is averaged over.
RANDOM_RAYS = 300
#: The counters shown, in order.
COUNTERS = ("node_visits", "box_tests", "primitive_tests")


@dataclass(frozen=True)
class TreeCost:
    """One tree's figures.

    Attributes
    ----------
    sah : float
        :func:`sah_cost`.
    nodes, leaves : int
    ray : dict or None
        The lesson's ray: each of :data:`COUNTERS`, and ``hit`` (the label hit, or None).
    random : dict
        The mean of each of :data:`COUNTERS` over the random rays.
    """

    sah: float
    nodes: int
    leaves: int
    ray: dict[str, int | str | None] | None
    random: dict[str, float]


def perimeter(polygon: np.ndarray) -> float:
    """The perimeter of a closed 2D polygon given by its corners (0 for fewer than 2)."""
    if len(polygon) < 2:
        return 0.0
    return float(np.linalg.norm(np.roll(polygon, -1, axis=0) - polygon, axis=1).sum())


def sah_cost(structure: Structure) -> float:
    """The SAH cost of a BVH, k-d tree or BSP tree (see the module's notes); the
    number of shapes for a structure without nodes (the list of shapes)."""
    nodes = structure.nodes()
    if not nodes:
        return float(len(structure.scene))
    if structure.kind == "bvh":   # BVH.sah_cost, with the shapes a hand-built volume holds itself
        return _bvh_cost(structure)
    if structure.kind == "bsp":
        areas = [perimeter(structure.region(n.id)) for n in nodes]   # type: ignore[attr-defined]
    else:
        areas = [n.bounds.surface_area() if n.bounds is not None and not n.bounds.is_empty else 0.0
                 for n in nodes]
    root = areas[[n.parent for n in nodes].index(None)]
    if not root:
        return 0.0
    return sum(a * (len(n.primitives) if n.is_leaf else 1) for a, n in zip(areas, nodes)) / root


def _bvh_cost(bvh: Structure) -> float:
    """:meth:`BVH.sah_cost` (over the tight boxes), counting too the shapes of a volume
    given by hand that has children and shapes of its own (they are tested when it is entered)."""
    areas = [b.surface_area() if not b.is_empty else 0.0 for b in bvh.tight_boxes]   # type: ignore[attr-defined]
    if not areas[0]:
        return 0.0
    given = bvh.params.get("groups") is not None
    total = sum(a * ((1 + (len(n.primitives) if given else 0)) if n.children else len(n.primitives))
                for a, n in zip(areas, bvh.nodes()))
    return total / areas[0]


def random_rays(scene: Scene, count: int = RANDOM_RAYS, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``count`` rays from a circle around the scene towards random points of its box:
    ``(origins, directions)``, the same for the same scene and seed."""
    rng = np.random.default_rng(seed)
    lo, hi = scene.bounds.lo, scene.bounds.hi
    centre, radius = (lo + hi) / 2, 0.75 * float(np.linalg.norm(hi - lo)) + 1e-9
    angles = rng.uniform(0.0, 2 * np.pi, count)
    origins = centre + radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    targets = lo + rng.uniform(0.0, 1.0, (count, scene.dim)) * (hi - lo)
    directions = targets - origins
    return origins, directions


def ray_costs(structure: Structure, ray: Ray | None = None, rays: tuple[np.ndarray, np.ndarray] | None = None
              ) -> tuple[dict[str, int | str | None] | None, dict[str, float]]:
    """The counters of ``ray`` (with its hit's label) and the mean counters over ``rays``
    (default: :func:`random_rays` of the scene)."""
    scene = structure.scene
    one = None
    if ray is not None:
        result = structure.intersect_many(ray.origin[None, :], ray.direction[None, :])
        one = {name: int(getattr(result, name)[0]) for name in COUNTERS}
        one["hit"] = scene[int(result.primitive[0])].name() if result.primitive[0] >= 0 else None
    origins, directions = random_rays(scene) if rays is None else rays
    if not len(scene) or not len(origins):
        return one, {name: 0.0 for name in COUNTERS}
    many = structure.intersect_many(origins, directions)
    return one, {name: float(np.mean(getattr(many, name))) for name in COUNTERS}


def tree_cost(structure: Structure, ray: Ray | None = None,
              rays: tuple[np.ndarray, np.ndarray] | None = None) -> TreeCost:
    """All the figures of one tree (see :class:`TreeCost`)."""
    nodes = structure.nodes()
    one, many = ray_costs(structure, ray, rays)
    leaves = sum(1 for n in nodes if n.is_leaf) if nodes else 1
    return TreeCost(sah_cost(structure), max(len(nodes), 1), leaves, one, many)
