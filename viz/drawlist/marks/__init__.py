"""Marks: what the picture says about the step's formula.

The picture of a step draws the scene, the structure and the ray; marks
annotate it with the quantities the slide's formula speaks of: the plane's
normal ``n`` and offset ``d``, the ray's origin ``p0`` and direction ``v``
and the hit's ``t`` (ray-plane); the corners ``v1, v2, v3`` and the
signed-area sub-triangles of ``α, β, γ`` (ray-triangle); each child's
``bv_t`` and ``min_t`` on the ray (BVH ordering); the thickening of a flat
box (the WARNING); the eye, the image plane and the image so far (RayCast).

- :mod:`~viz.drawlist.marks.kinds`: the marks, in world space (size independent).
- :mod:`~viz.drawlist.marks.build`: :func:`marks_for` ``(scene, structure, trace, step)``,
  the marks of one step, from the events up to it only (no spoilers).
- :mod:`~viz.drawlist.marks.place`: :func:`mark_glyphs` ``(drawlist, layout)``, the marks as
  pixel glyphs (groups ``mark-...``), labels placed clear of the shapes' labels, the hit
  marker and each other.
- :mod:`~viz.drawlist.marks.image`: the RayCast image panel, a grid of pixels beside the scene.
"""

from viz.drawlist.marks.build import marks_for
from viz.drawlist.marks.kinds import (AreaMark, BandMark, DimensionMark, GridMark, ImageMark, Mark, PointMark,
                                      TickMark, VectorMark)
from viz.drawlist.marks.place import mark_glyphs

__all__ = ["marks_for", "mark_glyphs", "Mark", "PointMark", "VectorMark", "TickMark", "AreaMark", "DimensionMark",
           "BandMark", "GridMark", "ImageMark"]
