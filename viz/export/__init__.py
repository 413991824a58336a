"""Whole images to files.

- :mod:`~viz.export.frames`: ``rayviz export``: a lesson's frames as PNG/SVG/PDF/GIF/MP4
- :mod:`~viz.export.render`: ``rayviz render``: a full ray-cast image or heatmap of a mesh
- :mod:`~viz.export.options`: what their options share (``--size``)
"""
