"""The direct (naive) approach: test every primitive, keep the closest.  O(N) per ray."""

from __future__ import annotations

from typing import Any

from raycaster.events import NO_RECORDER, Counters, NullRecorder
from raycaster.geometry import Ray
from raycaster.hit import Hit, closer
from raycaster.narration import Script, Words, fmt
from raycaster.primitives import Primitive
from raycaster.primitives.explain import explain
from raycaster.structures.base import SHARED_WORDS, Structure, register
from raycaster.structures.params import Param

LABELED_PSEUDOCODE = (
    "Intersection FindIntersection( Ray< 3 > ray, Scene scene )",
    "{",
    "    { min_t , first_shape } = { ∞ , NULL }",
    "    for each primitive in scene",
    "    {",
    ("intersect", "        t = Intersect( ray , primitive )"),
    "        if( t < min_t )",
    "        {",
    ("closer", "            first_shape = primitive"),
    "            min_t = t",
    "        }",
    "    }",
    ("return", "    return { min_t , first_shape }"),
    "}",
)

def _explained(shape: Primitive, ray: Ray, t: float | None, **_: Any) -> str:
    """The arithmetic of a primitive test, or the usual words where it has none to show."""
    usual: str = SHARED_WORDS["shape_hit" if t is not None else "shape_missed"]  # type: ignore[assignment]
    return explain(shape, ray) or usual.format(name=shape.name(), t=fmt(t) if t is not None else None)


#: The words of the naive loop's own step: a primitive test explained.
WORDS: dict[str, Words] = {
    "explain": _explained,
}

SCRIPT = Script.of(LABELED_PSEUDOCODE, SHARED_WORDS, WORDS)
PSEUDOCODE = SCRIPT.pseudocode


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
    added_lines = SCRIPT.added
    parameters = (
        Param("explain", "bool", False, "Each primitive test narrates its arithmetic."),
    )
    variants = ({}, {"explain": True})

    def intersect(self, ray: Ray, recorder: NullRecorder = NO_RECORDER) -> Hit | None:
        self.check_ray(ray)
        rec = recorder.follow(SCRIPT, self)
        words, say = ("explain", {"ray": ray}) if self.params["explain"] else (None, None)  # the arithmetic
        best: Hit | None = None                                  # { min_t , first_shape } = { inf , NULL }
        for index in range(len(self.scene)):                     # for each primitive in scene
            hit = self.test_primitive(ray, index, rec, line="intersect", words=words, say=say)  # t = Intersect(...)
            if hit is not None and closer(hit.t, index, best):   # if( t < min_t )
                best = hit
                self.record_best(best, rec, line="closer")
        return self.finish(best, rec, line="return")             # return { min_t , first_shape }

    def counters_for(self, ray: Ray) -> Counters:
        """What :meth:`intersect` counts for ``ray``, without running it: the loop tests
        every primitive once and does nothing else (no nodes, boxes or cells, no early exit)."""
        self.check_ray(ray)
        return Counters(primitive_tests=len(self.scene))
