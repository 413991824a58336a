"""Every function that changes the viewer's state (:class:`~viz.viewer.state.AppState`), in one place.

The state and its parts (:mod:`viz.viewer.state`, :mod:`viz.viewer.compare`,
:mod:`viz.viewer.heatmap_view`, :mod:`viz.viewer.mesh_dialog`) are plain data
and import nothing of these; the panels, the keys and the tests call these.

- :mod:`~viz.viewer.actions.query`: the query: lesson, query number, ray, structure, re-tracing
- :mod:`~viz.viewer.actions.compare`: compare mode's panes and their lockstep timeline
- :mod:`~viz.viewer.actions.image`: the Image window's render and click-to-cast
- :mod:`~viz.viewer.actions.mesh`: opening a mesh file (dialog or typed path)
"""
