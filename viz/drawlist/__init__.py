"""The draw list: what one step of a trace looks like, as plain data, for every renderer.

- :mod:`~viz.drawlist.items`: :class:`~viz.drawlist.items.DrawList`, its items and ``draw_list()``
- :mod:`~viz.drawlist.states`: the state of each primitive and node at one event
- :mod:`~viz.drawlist.volume_rows`: a frame's boxes as rows of arrays, each item made when read
- :mod:`~viz.drawlist.style`: colours, widths, sizes, fonts
- :mod:`~viz.drawlist.layout`: where the scene, legend, title and captions go on a frame
- :mod:`~viz.drawlist.labels`: where a label goes, in pixels (both 2D renderers place them so)
"""
