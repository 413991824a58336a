"""The interactive viewer (``rayviz show``): Dear ImGui over the OpenGL renderer.

- :mod:`~viz.viewer.app`: the window and its frame loop; :mod:`~viz.viewer.display`: is there a display
- :mod:`~viz.viewer.state`: :class:`~viz.viewer.state.AppState` (its query, view and window), plain data
- :mod:`~viz.viewer.actions`: every function that changes the state
- :mod:`~viz.viewer.sources`: what to open (a lesson, a mesh); :mod:`~viz.viewer.mesh_dialog`: the file dialog
- :mod:`~viz.viewer.timeline`: the step player; :mod:`~viz.viewer.compare`: structures side by side
- :mod:`~viz.viewer.canvas`: the drawing area; :mod:`~viz.viewer.view3d`, :mod:`~viz.viewer.orbit`: the 3D camera
- :mod:`~viz.viewer.heatmap_view`: the full-image render window
- :mod:`~viz.viewer.panels` and ``panels_*``: the ImGui panels; :mod:`~viz.viewer.app_export`: the export buttons
"""
