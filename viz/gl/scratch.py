"""GL buffers for what a frame makes again each time: written over, not made and freed.

A 3D frame's ray, its arrowhead and its markers face the camera, so their
vertices are computed again for every frame.  Making a buffer and a vertex
array for them, and freeing both after the frame, costs a software renderer
(llvmpipe) a little every frame; :class:`Scratch` keeps one buffer and one
vertex array per use ("ray", "markers", ...) and writes the new vertices
into it, orphaning the old storage first (so a frame still being drawn keeps
its own).  A buffer grows when the data outgrows it and is never shrunk.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import moderngl

#: The smallest buffer made (bytes): room for a ray and its markers without growing.
MIN_BYTES = 4096


class Scratch:
    """Reused vertex buffers of one GL context, one per named use.

    Parameters
    ----------
    ctx : moderngl.Context
        The context the buffers belong to.
    """

    def __init__(self, ctx: moderngl.Context) -> None:
        self.ctx = ctx
        self._slots: dict[str, tuple[Any, Any, Any, tuple]] = {}   # use -> (buffer, vao, program, format)
        self.made = 0   # buffers made so far (tests: reuse means this stays put)

    def vertex_array(self, use: str, program: moderngl.Program, data: np.ndarray,
                     layout: tuple[str, ...]) -> tuple[moderngl.VertexArray, int]:
        """A vertex array of ``program`` over ``data`` (rows of float32), and how many rows to draw.

        ``layout`` is moderngl's buffer format and attribute names, e.g.
        ``("2f 4f", "in_pos", "in_color")``.  The array and its buffer are
        those of the last call with the same ``use`` (and program and layout)
        when the data fits; its vertex count is the buffer's, so draw with
        ``vao.render(mode, vertices=rows)``.
        """
        raw = np.ascontiguousarray(data, dtype=np.float32)
        size = max(raw.nbytes, 1)
        slot = self._slots.get(use)
        if slot is None or slot[0].size < size or slot[2] is not program or slot[3] != layout:
            self._free(use)
            buffer = self.ctx.buffer(reserve=max(MIN_BYTES, 2 * size))
            vao = self.ctx.vertex_array(program, [(buffer, *layout)])
            slot = self._slots[use] = (buffer, vao, program, layout)
            self.made += 1
        else:
            slot[0].orphan()
        if raw.nbytes:
            slot[0].write(raw.tobytes())
        return slot[1], len(raw)

    def _free(self, use: str) -> None:
        slot = self._slots.pop(use, None)
        if slot is not None:
            slot[1].release()
            slot[0].release()

    def release(self) -> None:
        """Free every buffer and vertex array."""
        for use in list(self._slots):
            self._free(use)
