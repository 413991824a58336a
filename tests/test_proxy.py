"""The live view's simpler mesh while the camera moves (viz.gl.proxy, viz.gl.live_mesh), offscreen.

A simplified mesh must keep the shape and the winding of the original, every
one of its triangles must stand for an original triangle (whose state it is
painted in), the tested triangles must be drawn exactly on top, and a frame
drawn with it must look like the frame drawn with every triangle.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from raycaster import meshes

RADIUS, TUBE = 1.0, 0.3   # meshes.torus(1.0, ...): major radius 1, minor 0.3


@pytest.fixture(scope="module")
def gl_context():
    import moderngl

    ctx = moderngl.create_standalone_context(backend="egl", require=330)
    yield ctx
    ctx.release()


def _torus_triangles(sections: int) -> np.ndarray:
    mesh = meshes.torus(RADIUS, sections)
    return np.asarray(mesh.vertices)[np.asarray(mesh.faces)]


def _normals(triangles: np.ndarray) -> np.ndarray:
    t = np.asarray(triangles, dtype=np.float64)
    return np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])


def test_a_mesh_within_the_budget_is_not_simplified():
    from viz.gl.proxy import simplify

    triangles = _torus_triangles(24)
    assert simplify(triangles, len(triangles)) is None
    assert simplify(triangles, 10 * len(triangles)) is None
    assert simplify(triangles, 0) is None


def test_the_simplified_torus_keeps_its_shape_its_winding_and_its_sources():
    from viz.gl.proxy import simplify

    triangles = _torus_triangles(80)   # 80 x 40 x 2 = 6,400 triangles
    proxy = simplify(triangles, 1000)
    assert proxy is not None
    assert 900 <= len(proxy.triangles) <= 1000 and proxy.triangles.shape[1:] == (3, 3)
    source = proxy.source
    assert len(source) == len(proxy.triangles) and len(np.unique(source)) == len(source)
    assert source.min() >= 0 and source.max() < len(triangles)
    # every corner still lies on the torus (within a small part of its tube's radius)
    p = proxy.triangles.reshape(-1, 3).astype(np.float64)
    off = np.abs(np.hypot(np.hypot(p[:, 0], p[:, 1]) - RADIUS, p[:, 2]) - TUBE)
    assert off.max() < 0.15 * TUBE
    # and each simplified triangle faces the way the triangle it stands for faced
    agree = np.einsum("ij,ij->i", _normals(proxy.triangles), _normals(triangles[source])) > 0
    assert agree.mean() > 0.99


def test_a_light_simplification_leaves_most_triangles_where_they_were():
    from viz.gl.proxy import simplify

    triangles = _torus_triangles(40)
    proxy = simplify(triangles, len(triangles) - 40)
    assert proxy is not None
    same = np.all(np.isclose(proxy.triangles, triangles[proxy.source], atol=1e-5), axis=(1, 2))
    assert same.mean() > 0.8   # only the triangles round the collapsed edges moved


def test_without_the_simplification_library_the_full_mesh_is_drawn(monkeypatch):
    from viz.gl.proxy import simplify

    monkeypatch.setitem(sys.modules, "fast_simplification", None)   # import fails
    assert simplify(_torus_triangles(80), 1000) is None


def test_software_renderers_are_told_from_gpus(gl_context):
    from viz.gl.proxy import software_renderer

    class Fake:
        def __init__(self, info):
            self.info = info

    assert software_renderer(gl_context) == ("llvmpipe" in gl_context.info["GL_RENDERER"].lower())
    assert software_renderer(Fake({"GL_RENDERER": "llvmpipe (LLVM 15.0.6, 256 bits)"}))
    assert not software_renderer(Fake({"GL_RENDERER": "NVIDIA H100 80GB HBM3/PCIe/SSE2"}))
    assert not software_renderer(Fake({}))


@pytest.fixture(scope="module")
def torus_state(tmp_path_factory):
    """``rayviz show torus.ply`` on a 6,400-triangle torus, at a step where triangles were tested."""
    from raycaster.events import EventKind
    from viz.viewer.actions.query import set_ray
    from viz.viewer.sources import from_mesh

    path = tmp_path_factory.mktemp("proxy") / "torus.ply"
    meshes.torus(RADIUS, 80).export(path)
    state = from_mesh(path)
    set_ray(state, [1.0, -3.0, 0.05], [0.0, 1.0, 0.0])   # into the tube, not through the hole
    trace = state.query.trace
    tested = [e for e in trace.events if e.kind is EventKind.PRIM_TEST]
    assert tested, "the torus's default ray should test triangles"
    state.query.player.last()
    return state


def test_the_live_painter_draws_a_big_mesh_simplified_and_the_tested_triangles_exactly(gl_context, torus_state):
    from viz.drawlist.items import STATE_CODES
    from viz.gl.live import LivePainter
    from viz.gl.live_mesh import EXACT_STATES

    dl = torus_state.drawlist()
    whole, simpler = LivePainter(gl_context), LivePainter(gl_context, budget=1000)
    whole.render(dl, (480, 360))
    simpler.render(dl, (480, 360))
    assert whole.simplified is None and 900 <= simpler.simplified <= 1000
    codes = [STATE_CODES.index(s) for s in EXACT_STATES]
    exact = int(np.isin(dl.triangle_states, codes).sum())
    assert exact > 0 and simpler._mesh.exact == exact
    a, b = whole.read().astype(int), simpler.read().astype(int)
    assert (a[..., :3] < 250).any(axis=2).mean() > 0.05   # the torus is there: not the same for being blank
    assert np.abs(a - b).mean() < 4.0   # the same picture, near enough while it moves
    assert ((a[..., :3] < 250).any(axis=2) != (b[..., :3] < 250).any(axis=2)).mean() < 0.01   # same outline
    simpler.budget = None   # switched off: the full mesh again, uploaded once more
    simpler.render(dl, (480, 360))
    assert simpler.simplified is None and simpler.uploads["mesh"] == 2
    assert np.abs(simpler.read().astype(int) - a).max() <= 1
    whole.close()
    simpler.close()


def test_the_simplified_mesh_is_recoloured_by_the_states_of_the_triangles_it_stands_for(gl_context, torus_state):
    from viz.gl.live import LivePainter
    from viz.gl.solid import triangle_colors

    dl = torus_state.drawlist()
    live = LivePainter(gl_context, budget=1000)
    live.render(dl, (320, 240))
    mesh = live._mesh
    written = np.frombuffer(mesh.colors.read(), np.float32).reshape(-1, 3, 3)
    expected = triangle_colors(dl)[mesh.proxy.source]
    assert np.array_equal(written[:, 0], expected) and np.array_equal(written[:, 2], expected)
    torus_state.query.player.first()   # another step: new colours, the same simplified mesh
    live.render(torus_state.drawlist(), (320, 240))
    assert live.uploads["mesh"] == 1 and live.uploads["colors"] == 2
    torus_state.query.player.last()
    live.close()


def test_the_canvas_simplifies_only_on_a_software_renderer_unless_told(gl_context):
    from viz.viewer.canvas import LIVE_BUDGET, Canvas
    from viz.gl.proxy import software_renderer

    canvases = [Canvas(gl_context), Canvas(gl_context, live_budget=None), Canvas(gl_context, live_budget=500)]
    assert canvases[0].live.budget == (LIVE_BUDGET if software_renderer(gl_context) else None)
    assert canvases[1].live.budget is None and canvases[2].live.budget == 500
    for canvas in canvases:
        canvas.close()


def test_shared_corners_makes_equal_corners_one_point():
    from viz.gl.closed import winding
    from viz.gl.proxy import shared_corners

    triangles = _torus_triangles(24)
    points, faces = shared_corners(triangles)
    assert len(points) == 24 * 12 and np.array_equal(points[faces], triangles)   # the torus's own vertices
    signed = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                       [[-0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]])
    assert len(shared_corners(signed)[0]) == 3   # -0.0 and 0.0 are one corner
    assert winding(triangles, faces) == winding(triangles) == 1
    assert winding(triangles[:, ::-1], shared_corners(triangles[:, ::-1])[1]) == -1


def test_the_live_painter_prepares_a_big_mesh_in_the_background(gl_context, torus_state):
    from viz.gl.live import LivePainter
    from viz.gl.live_mesh import prepare_mesh

    dl = torus_state.drawlist()
    live = LivePainter(gl_context, budget=1000)
    live.prepare(dl)   # returns at once: nothing on the GPU yet
    assert live.uploads["mesh"] == 0 and live._mesh is None
    live._prepper._wait()
    assert live._prepper.ready() and live._prepper._done is not None   # made in its thread
    made = live._prepper._done
    live.render(dl, (320, 240))   # the first live frame uploads what the thread made
    assert live.uploads["mesh"] == 1 and live._mesh.proxy is made.proxy
    here = prepare_mesh(dl.triangles, True, 1000)   # the same as made in this thread
    assert here.winding == made.winding == 1 and np.array_equal(here.proxy.triangles, made.proxy.triangles)
    live.prepare(dl)   # uploaded already: nothing started again
    assert live._prepper._thread is None
    live.close()
