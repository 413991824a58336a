"""The live view's mesh on the GPU: uploaded once per scene, recoloured per step, simpler while moving.

:class:`LiveMesh` keeps what the live 3D view (:mod:`viz.gl.live`) draws of a
draw list's triangle mesh between frames: its corners (uploaded once, as long
as the draw list keeps the same ``triangles`` array), their colours (written
again only when the step's triangle states change), its extreme corners (for
the camera's near and far planes) and whether its back faces may be culled.

With a triangle ``budget`` a bigger mesh is drawn simplified
(:mod:`viz.gl.proxy`): each simplified triangle in the state of the original
it stands for, and the triangles the trace has tested (being tested, missed,
hit) — the few a student watches — exactly, on top, pulled a little towards
the camera so they win over the simplified surface near them.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

import numpy as np

from viz.drawlist.items import STATE_CODES, DrawList, State
from viz.gl.closed import winding
from viz.gl.proxy import Proxy, shared_corners, simplify
from viz.gl.solid import SolidPainter, mesh_data, triangle_colors

#: The states whose triangles are drawn exactly over a simplified mesh.
EXACT_STATES = (State.TESTING, State.MISSED, State.HIT, State.CLOSEST)
#: Depth bias (clip z per w) of the exact triangles over a simplified mesh.
EXACT_BIAS = 1.5e-3
_EXACT_CODES = np.array([STATE_CODES.index(s) for s in EXACT_STATES], dtype=np.int64)
_UNSET = object()   # no colours written yet


@dataclass(frozen=True)
class MeshPrep:
    """What the live view keeps of a mesh that needs no GL (see :class:`LiveMesh`'s attributes).

    Attributes
    ----------
    triangles : (m, 3, 3) ndarray
        The mesh it was made for (the object itself: see :meth:`matches`).
    budget : int or None
    cull : bool
    extremes : (1, 2, 3) ndarray
    winding : int
    proxy : Proxy or None
    """

    triangles: np.ndarray
    budget: int | None
    cull: bool
    extremes: np.ndarray
    winding: int
    proxy: Proxy | None

    def matches(self, triangles: np.ndarray, budget: int | None, cull: bool) -> bool:
        """Whether it was made for ``triangles`` (the same array) with ``budget`` and ``cull``."""
        return self.triangles is triangles and self.budget == budget and self.cull == cull


def prepare_mesh(triangles: np.ndarray, cull: bool, budget: int | None) -> MeshPrep:
    """The extreme corners, the winding (if ``cull``) and the simplified mesh (if over ``budget``) of ``triangles``.

    Plain numpy (and fast-simplification): safe to call in any thread.  The
    corners are made shared once, for both the winding and the simplification.
    """
    corners = np.asarray(triangles, dtype=np.float64).reshape(-1, 3)
    extremes = np.stack([corners.min(axis=0), corners.max(axis=0)])[None]
    big = bool(budget) and len(triangles) > int(budget or 0)
    shared = shared_corners(triangles) if cull or big else None
    turn = winding(triangles, shared[1]) if cull and shared is not None else 0
    proxy = simplify(triangles, int(budget), shared) if big and budget else None
    return MeshPrep(triangles, budget, cull, extremes, turn, proxy)


class MeshPrepper:
    """At most one :func:`prepare_mesh` at a time, in a daemon thread.

    :meth:`start` begins preparing a mesh (if it is not prepared or being
    prepared already); :meth:`get` returns its :class:`MeshPrep`, waiting for
    the thread if it is still at work, or making it here if it was never started.
    """

    def __init__(self) -> None:
        self._key: tuple | None = None          # (triangles, budget, cull) being, or last, prepared
        self._thread: threading.Thread | None = None
        self._done: MeshPrep | None = None
        self._error: BaseException | None = None

    def _is(self, triangles: np.ndarray, budget: int | None, cull: bool) -> bool:
        return self._key is not None and self._key[0] is triangles and self._key[1:] == (budget, cull)

    def start(self, triangles: np.ndarray, cull: bool, budget: int | None) -> None:
        """Prepare ``triangles`` in the background, unless it is prepared (or being prepared) already."""
        if self._is(triangles, budget, cull):
            return
        self._wait()   # one at a time: a thread never outlives the mesh it was started for
        self._key, self._done, self._error = (triangles, budget, cull), None, None

        def run() -> None:
            try:
                self._done = prepare_mesh(triangles, cull, budget)
            except BaseException as error:  # raised again by get(), in the caller's thread
                self._error = error

        self._thread = threading.Thread(target=run, name="prepare mesh", daemon=True)
        self._thread.start()

    def ready(self) -> bool:
        """Whether the mesh last started is prepared (or failed)."""
        return self._thread is None or not self._thread.is_alive()

    def _wait(self) -> None:
        if self._thread is not None:
            self._thread.join()
            self._thread = None

    def get(self, triangles: np.ndarray, cull: bool, budget: int | None) -> MeshPrep:
        """The :class:`MeshPrep` of ``triangles``: the background one (waited for) if it was started, else made now."""
        if not self._is(triangles, budget, cull):
            self._wait()
            self._key, self._done, self._error = (triangles, budget, cull), prepare_mesh(triangles, cull, budget), None
        self._wait()
        if self._error is not None:
            error, self._key, self._error = self._error, None, None
            raise error
        assert self._done is not None
        return self._done


class LiveMesh:
    """A draw list's triangles on the GPU, as the live view draws them.

    Parameters
    ----------
    solid : SolidPainter
        The painter whose programs draw it (and whose cache holds the full mesh's corners).
    triangles : (m, 3, 3) ndarray
        The mesh; the object is kept, so a draw list with the same array reuses this upload.
    cull : bool
        Whether its back faces may be culled (when it is closed and consistently wound).
    budget : int or None
        The most triangles drawn (None: all of them); more are drawn simplified.
    prep : MeshPrep, optional
        What :func:`prepare_mesh` gave for them (made here if not given).

    Attributes
    ----------
    extremes : (1, 2, 3) ndarray
        The least and greatest corner coordinates.
    winding : int
        +1 / -1: closed, front faces counter-clockwise / clockwise; 0: draw both sides.
    proxy : Proxy or None
        The simplified mesh drawn in place of the full one, if any.
    exact : int
        How many triangles were last drawn exactly over the proxy.
    """

    def __init__(self, solid: SolidPainter, triangles: np.ndarray, cull: bool, budget: int | None,
                 prep: MeshPrep | None = None) -> None:
        ctx = solid.ctx
        self.solid, self.triangles, self.budget = solid, triangles, budget
        if prep is None or not prep.matches(triangles, budget, cull):
            prep = prepare_mesh(triangles, cull, budget)
        self.extremes = prep.extremes
        self.winding = prep.winding
        self.proxy: Proxy | None = prep.proxy
        if self.proxy is None:
            self._own_vbo = None
            vbo = solid.mesh_vbo(triangles)
            count = len(triangles)
        else:
            self._own_vbo = vbo = ctx.buffer(mesh_data(self.proxy.triangles).tobytes())
            count = len(self.proxy.triangles)
        self.colors = ctx.buffer(reserve=9 * 4 * count)
        self.vao = solid.mesh_vao(vbo, self.colors)
        self.states: Any = _UNSET
        self._exact: tuple | None = None   # (vao, vbo, colours) of the exact triangles over the proxy
        self.exact = 0

    def matches(self, triangles: np.ndarray, budget: int | None) -> bool:
        """Whether this upload is of ``triangles`` with ``budget``."""
        return self.triangles is triangles and self.budget == budget

    def recolor(self, dl: DrawList) -> bool:
        """Write the colours of ``dl``'s triangle states if they changed; whether they were written."""
        if self.states is dl.triangle_states:
            return False
        colours = triangle_colors(dl)
        if self.proxy is not None:
            self._set_exact(dl, colours)
            colours = colours[self.proxy.source]
        self.colors.write(np.repeat(colours, 3, axis=0).tobytes())
        self.states = dl.triangle_states
        return True

    def _set_exact(self, dl: DrawList, colours: np.ndarray) -> None:
        self._release_exact()
        if dl.triangle_states is None:
            return
        chosen = np.flatnonzero(np.isin(np.asarray(dl.triangle_states, dtype=np.int64), _EXACT_CODES))
        self.exact = len(chosen)
        if not len(chosen):
            return
        ctx = self.solid.ctx
        vbo = ctx.buffer(mesh_data(np.asarray(self.triangles)[chosen]).tobytes())
        cbo = ctx.buffer(np.repeat(colours[chosen], 3, axis=0).tobytes())
        self._exact = (self.solid.mesh_vao(vbo, cbo), vbo, cbo)

    def draws(self, front: str | None) -> list[tuple[Any, str | None, float]]:
        """What :meth:`SolidPainter.draw_scene` draws of the mesh, culling to ``front`` (or not: None)."""
        draws = [(self.vao, front, 0.0)]
        if self._exact is not None:
            draws.append((self._exact[0], front, EXACT_BIAS))
        return draws

    def _release_exact(self) -> None:
        if self._exact is not None:
            for obj in self._exact:
                obj.release()
        self._exact, self.exact = None, 0

    def release(self) -> None:
        """Free its GL objects (the full mesh's corners stay in the painter's cache)."""
        self._release_exact()
        self.vao.release()
        self.colors.release()
        if self._own_vbo is not None:
            self._own_vbo.release()
