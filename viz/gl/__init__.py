"""The OpenGL renderer of a draw list: moderngl, offscreen through EGL.

``FrameRenderer().render(drawlist, size)`` draws one frame into a 4x MSAA
framebuffer, resolves it and reads it back as a Pillow RGBA image; text
(labels, legend, title, narration, caption, step counter) is drawn with
Pillow on top.  Nothing relies on ``glLineWidth``: strokes are tessellated on
the CPU into triangles (2D), or widened into screen-space quads by a geometry
shader (3D), so widths are exact at any size up to 3840x2160.

Modules, one concept each:

- :mod:`~viz.gl.renderer`: :class:`FrameRenderer`, :func:`render_png`, size checks, alpha
- :mod:`~viz.gl.flat`: the 2D painter (volumes, split lines, shapes, the ray)
- :mod:`~viz.gl.solid`: the 3D painter (shaded mesh, wireframe boxes, wide lines)
- :mod:`~viz.gl.camera`: the 3D camera; :mod:`~viz.gl.shaders`: the GLSL programs
- :mod:`~viz.gl.glyphs`: the slide's panels (tree, pseudocode, legend, words) as triangles and text
- :mod:`~viz.gl.text`: text with Pillow, label placement, pending-name boxes
- :mod:`~viz.gl.tessellate`: strokes, dashes, discs, fills and arrows as triangles

Importing this package does not load moderngl: a context is made by
:class:`FrameRenderer`.
"""

from viz.gl.renderer import MAX_SIZE, MIN_SIZE, FrameRenderer, check_size, render_png

__all__ = ["FrameRenderer", "render_png", "check_size", "MIN_SIZE", "MAX_SIZE"]
