"""Wireframe boxes, all of them in one instanced draw call.

A unit cube's twelve edges are one line list of 24 corners (0 or 1 on each
axis); each box is one instance row — its ``lo``, ``hi``, colour, width,
dash code and depth bias — and the vertex shader (``VERTEX_BOX``) stretches
the cube to it.  The lines are widened by the same geometry shader as every
other 3D line, so a box looks exactly as it did when its edges were listed
one by one.

:func:`shown_volumes` is which boxes a 3D frame draws (the depth filter is
already applied to the draw list); :func:`box_instances` is their instance
rows, grouped by state in the order the legend lists them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from viz.drawlist import style
from viz.drawlist.items import DrawList, State, VolumeItem
from viz.gl.shaders import DASH_CODES, FRAGMENT_LINE, GEOMETRY_LINE, VERTEX_BOX
from viz.gl.tessellate import rgba

if TYPE_CHECKING:
    import moderngl

#: The edges of a box by corner number: corner k has x, y, z from bits 2, 1, 0 of k.
BOX_EDGES = np.array([[0, 1], [2, 3], [4, 5], [6, 7], [0, 2], [1, 3], [4, 6], [5, 7],
                      [0, 4], [1, 5], [2, 6], [3, 7]])
#: The unit cube's corners, ``(8, 3)``, in corner-number order.
CUBE_CORNERS = np.array([[(k >> 2) & 1, (k >> 1) & 1, k & 1] for k in range(8)], dtype=np.float32)
#: The unit cube as a line list, ``(24, 3)`` float32: both ends of each of ``BOX_EDGES``.
UNIT_CUBE_LINES = CUBE_CORNERS[BOX_EDGES.reshape(-1)]
#: One instance row: lo (3), hi (3), rgba (4), width in pixels, dash code, depth bias.
INSTANCE_FORMAT = "3f 3f 4f 1f 1f 1f/i"
INSTANCE_ATTRIBUTES = ("in_lo", "in_hi", "in_color", "in_width", "in_dash", "in_bias")
INSTANCE_FLOATS = 13


def row_bias(row: int) -> float:
    """The depth bias of the ``row``-th batch of 3D lines: later batches win over coincident earlier ones."""
    return 2e-4 + 2e-5 * row


def shown_volumes(dl: DrawList) -> list[VolumeItem]:
    """The boxes a 3D frame draws: all of ``dl.volumes``, or, for a big tree, those the ray touched and the root.

    ``dl.volumes`` already holds only the boxes within the structure tree's
    depth filter (``AppState.drawlist``).  Computed once per draw list
    (:attr:`~viz.drawlist.items.DrawList.shown_volumes`): the still frame and the live one ask in turn.
    """
    return dl.shown_volumes


def box_instances(volumes: list[VolumeItem], unit: float, first_row: int = 0) -> tuple[np.ndarray, int]:
    """The instance rows of ``volumes``, one per box, grouped by state (in ``State`` order).

    Parameters
    ----------
    volumes : list of VolumeItem
        The boxes to draw (3D: ``lo`` and ``hi`` of length 3).
    unit : float
        Pixels per style point (``Layout.unit``): widths scale with it.
    first_row : int
        The line batch number of the first state's boxes; each state is one
        batch, with its own :func:`row_bias`.

    Returns
    -------
    instances : (n, 13) float32
        lo, hi, rgba, width, dash code, depth bias of each box.
    batches : int
        How many states had boxes (line batches used).
    """
    groups = []
    for state in State:
        group = [v for v in volumes if v.state is state]
        if not group:
            continue
        look = style.FAINT_BOX if state in style.QUIET_STATES else style.look(state)   # off the ray's way: faint
        rows = np.zeros((len(group), INSTANCE_FLOATS), dtype=np.float64)
        rows[:, 0:3] = [v.lo for v in group]
        rows[:, 3:6] = [v.hi for v in group]
        rows[:, 6:10] = rgba(look.color)
        rows[:, 10] = look.width * unit
        rows[:, 11] = DASH_CODES[look.dash]
        rows[:, 12] = row_bias(first_row + len(groups))
        groups.append(rows)
    if not groups:
        return np.zeros((0, INSTANCE_FLOATS), dtype=np.float32), 0
    return np.concatenate(groups).astype(np.float32), len(groups)


class BoxBatch:
    """Instance rows uploaded to a GL buffer, ready to draw in one call by a :class:`BoxPainter`."""

    def __init__(self, painter: BoxPainter, instances: np.ndarray) -> None:
        self.count = len(instances)
        self.buffer: Any = None
        self.vao: Any = None
        if self.count:
            ctx = painter.ctx
            self.buffer = ctx.buffer(np.ascontiguousarray(instances, dtype=np.float32).tobytes())
            self.vao = ctx.vertex_array(painter.program, [(painter.cube, "3f", "in_corner"),
                                                          (self.buffer, INSTANCE_FORMAT, *INSTANCE_ATTRIBUTES)])

    def release(self) -> None:
        """Free the buffers (the painter's program and cube stay)."""
        for obj in (self.vao, self.buffer):
            if obj is not None:
                obj.release()
        self.vao = self.buffer = None
        self.count = 0


class BoxPainter:
    """The instanced-box program of a GL context and its unit cube.

    ``draw_calls`` counts the draw calls it has made (one per :meth:`draw` of
    a non-empty batch, however many boxes it holds).
    """

    def __init__(self, ctx: moderngl.Context) -> None:
        import moderngl

        self._gl, self.ctx = moderngl, ctx
        self.program = ctx.program(vertex_shader=VERTEX_BOX, geometry_shader=GEOMETRY_LINE,
                                   fragment_shader=FRAGMENT_LINE)
        self.cube = ctx.buffer(UNIT_CUBE_LINES.tobytes())
        self.draw_calls = 0

    def batch(self, instances: np.ndarray) -> BoxBatch:
        """``instances`` (from :func:`box_instances`) in a GL buffer."""
        return BoxBatch(self, instances)

    def draw(self, batch: BoxBatch, mvp: bytes, viewport: tuple[int, int, int, int], bias: float = 0.0) -> None:
        """Draw every box of ``batch`` into the bound framebuffer, in one instanced call.

        ``mvp`` is the column-major matrix as bytes; ``viewport`` the GL
        viewport the lines are widened for; ``bias`` a depth bias added to every box's.
        """
        if not batch.count:
            return
        self.program["u_mvp"].write(mvp)
        self.program["u_viewport"].value = (float(viewport[2]), float(viewport[3]))
        self.program["u_bias"].value = bias
        batch.vao.render(self._gl.LINES, instances=batch.count)
        self.draw_calls += 1

    def release(self) -> None:
        """Free the program and the cube."""
        self.cube.release()
        self.program.release()
