"""The slide: one composition of a frame — picture, tree diagram, pseudocode, narration — for every output.

:func:`~viz.slide.compose.compose` lays out a draw list in one of the layouts
of :mod:`viz.drawlist.layout` and builds every panel round the picture as
:mod:`~viz.drawlist.glyphs`: the pseudocode (:mod:`~viz.slide.code`), the
title, step counter, counters, legend, narration and caption
(:mod:`~viz.slide.words`) and the tree diagram (:mod:`viz.drawlist.tree`,
where it is built).  The PNG renderer and the SVG/PDF painter draw the
picture into ``Slide.picture`` and then paint ``Slide.glyphs``.
"""
