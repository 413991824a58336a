"""The direct (naive) approach: test every primitive, keep the closest.  O(N) per ray."""

from __future__ import annotations

from raycaster.events import Recorder
from raycaster.geometry import Ray
from raycaster.hit import Hit, closer
from raycaster.structures.base import Structure, register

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
    """The slide's loop over every primitive in the scene."""

    kind = "naive"
    pseudocode = PSEUDOCODE
    defaults = {}

    def intersect(self, ray: Ray, recorder: Recorder | None = None) -> Hit | None:
        self.check_ray(ray)
        rec = recorder
        best: Hit | None = None                                  # { min_t , first_shape } = { inf , NULL }
        for index in range(len(self.scene)):                     # for each primitive in scene
            hit = self.test_primitive(ray, index, rec, line=6)   # t = Intersect( ray , primitive )
            if hit is not None and closer(hit.t, index, best):   # if( t < min_t )
                best = hit
                self.record_best(best, rec, line=9)
        return self.finish(best, rec, line=13)                   # return { min_t , first_shape }
