"""The direct (naive) approach: test every primitive, keep the closest.  O(N) per ray."""

from __future__ import annotations

from typing import Any

import numpy as np

from raycaster.events import Recorder
from raycaster.geometry import Ray
from raycaster.hit import Hit, closer
from raycaster.primitives.explain import explain
from raycaster.structures.base import Structure, register
from raycaster.structures.params import Param

PSEUDOCODE = (
    "Intersection FindIntersection( Ray< 3 > ray, Scene scene )",
    "{",
    "    { min_t , first_shape } = { ∞ , NULL }",
    "    for each primitive in scene",
    "    {",
    "        t = Intersect( ray , primitive )",
    "        if( t < min_t )",
    "        {",
    "            first_shape = primitive",
    "            min_t = t",
    "        }",
    "    }",
    "    return { min_t , first_shape }",
    "}",
)


@register
class Naive(Structure):
    """The slide's loop over every primitive in the scene.

    Parameters
    ----------
    scene : Scene
    explain : bool
        Each primitive test narrates its arithmetic (the lessons on ray-plane
        and ray-triangle intersection).
    """

    kind = "naive"
    pseudocode = PSEUDOCODE
    parameters = (
        Param("explain", "bool", False, "Each primitive test narrates its arithmetic."),
    )
    variants = ({}, {"explain": True})

    def intersect_many(self, origins: Any, directions: Any, t_min: Any = 0.0, t_max: Any = np.inf,
                       method: str = "auto") -> Any:
        """Many rays at once, equal ray for ray to :meth:`intersect` (see :mod:`raycaster.batch.naive`)."""
        from raycaster.batch.naive import intersect_many

        return intersect_many(self, origins, directions, t_min, t_max, method)

    def intersect(self, ray: Ray, recorder: Recorder | None = None) -> Hit | None:
        self.check_ray(ray)
        rec = recorder
        best: Hit | None = None                                  # { min_t , first_shape } = { inf , NULL }
        for index in range(len(self.scene)):                     # for each primitive in scene
            words = explain(self.scene[index], ray) if rec and self.params["explain"] else None
            hit = self.test_primitive(ray, index, rec, line=6, narration=words)  # t = Intersect( ray , primitive )
            if hit is not None and closer(hit.t, index, best):   # if( t < min_t )
                best = hit
                self.record_best(best, rec, line=9)
        return self.finish(best, rec, line=13)                   # return { min_t , first_shape }
