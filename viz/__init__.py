"""rayviz viewer and exporter (reads raycaster traces; never changes the model).

Packages, lowest first (each imports only those above it in this list):

- :mod:`viz.drawlist`: the draw list, renderer-independent: items, states, style, layout, labels
- :mod:`viz.gl`: the OpenGL renderer of a draw list (PNG frames, the live 3D view)
- :mod:`viz.vector`: the SVG/PDF renderer of a draw list
- :mod:`viz.export`: the frame exporter (lesson frames to PNG/SVG/PDF/GIF/MP4) and ``rayviz render``
- :mod:`viz.bench`: the ``rayviz bench`` engine
- :mod:`viz.viewer`: the interactive viewer (``rayviz show``)
- :mod:`viz.cli`: the ``rayviz`` command
"""
