"""Opening a mesh without freezing the window: read, build and trace in a background thread.

``rayviz show bunny.obj`` (and the Build window's open-mesh controls) start a
:class:`MeshLoad`; the window opens at once and shows the stages with a
progress bar (:mod:`viz.viewer.panels_loading`).  As soon as the mesh is read,
the canvas shows it (:attr:`MeshLoad.preview`: the scene, nothing built yet, one
step); when the structure is built and the ray traced, the finished
:class:`~viz.viewer.state.AppState` (:attr:`MeshLoad.result`) replaces it and can
be stepped.  :func:`viz.viewer.actions.mesh.poll_load`, called once a frame,
does the swapping, so the worker thread never touches the window's state.

``rayviz show MESH`` makes its load before the window exists but starts it
only once the window has drawn its first frame (:meth:`MeshLoad.start`, from
the app's ``after_swap``): the window is up, showing "reading", before the
read begins, whatever the machine's load.

Plain data and one worker function here: no imgui, no GL.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from raycaster import meshes
from raycaster.scene import Scene
from raycaster.structures import build, structure_class
from viz.export.stages import structure_words

#: The stages of a load, each with the share of the bar it fills when done.
STAGES: tuple[tuple[str, float], ...] = (("reading", 0.15), ("building", 0.85), ("tracing", 1.0))


@dataclass
class MeshLoad:
    """One mesh being opened in the background.

    Attributes
    ----------
    path : Path
    kind : str
        The structure built over it.
    stage : str
        What the worker is doing: ``"reading"``, ``"building"``, ``"tracing"``, then ``"done"``
        or ``"failed"``.
    message : str
        The stage in words, for the progress bar ("building the BVH over 69,451 triangles").
    started : float
        ``time.monotonic()`` when the load was made, then when its thread started (for the elapsed time shown).
    preview : AppState or None
        The scene alone, once read (nothing built, one step), until ``result`` is ready.
    result : AppState or None
        The finished state: scene, structure, traced ray.
    error : str or None
        One line when the load failed (the window keeps what it showed).
    previewed : bool
        Set by the poller once ``preview`` is on screen.
    thread : threading.Thread or None
        The worker (None: the load ran in the caller's thread); it may not be started yet (:attr:`pending`).
    times : dict
        ``time.time()`` when the thread started (``"started"``) and when each stage began
        (``"building"``, ``"tracing"``, ``"done"``): what ``benchmarks/show_launch.py`` reports.
    wake : callable or None
        Called (from the worker) at each new stage: the window, idling at a few frames a
        second while it waits, draws its next frame at once (the app sets
        ``hello_imgui.request_refresh``).
    """

    path: Path
    kind: str = "bvh"
    stage: str = "reading"
    message: str = ""
    started: float = field(default_factory=time.monotonic)
    preview: object | None = None
    result: object | None = None
    error: str | None = None
    previewed: bool = False
    thread: threading.Thread | None = None
    times: dict[str, float] = field(default_factory=dict)
    wake: Callable[[], None] | None = None

    def enter(self, stage: str) -> None:
        """Go on to ``stage``, noting when, and wake the window."""
        self.times[stage] = time.time()
        self.stage = stage
        wake = self.wake
        if wake is not None:
            try:
                wake()
            except Exception:  # only a nudge: the window polls the stage anyway, a few times a second
                pass

    @property
    def pending(self) -> bool:
        """True while the worker thread is made but not started (see :meth:`start`)."""
        return self.thread is not None and self.thread.ident is None

    def start(self) -> None:
        """Start the worker thread if it is pending (a started load is left alone)."""
        if self.thread is not None and self.thread.ident is None:
            self.started = time.monotonic()
            self.times["started"] = time.time()
            self.thread.start()

    @property
    def fraction(self) -> float:
        """How much of the bar is filled: the stages done so far."""
        done = 0.0
        for name, upto in STAGES:
            if name == self.stage:
                return done
            done = upto
        return 1.0

    @property
    def elapsed(self) -> float:
        """Seconds since the load started."""
        return time.monotonic() - self.started

    @property
    def finished(self) -> bool:
        """True once the worker has stopped (done or failed)."""
        return self.stage in ("done", "failed")


def run_load(load: MeshLoad, preview: Callable[[Scene, str], object],
             finish: Callable[[Scene, object], object]) -> None:
    """The worker: read ``load.path``, show it, build ``load.kind``, trace; every outcome is recorded on ``load``.

    ``preview(scene, words)`` makes the state showing the scene alone and
    ``finish(scene, structure)`` the finished one (the viewer's
    :func:`viz.viewer.sources.scene_only` and :func:`~viz.viewer.sources.mesh_state`).  A mesh that cannot be read, or a
    build that is refused, ends in ``stage == "failed"`` with one line in ``error``.
    """
    name = load.path.name
    try:
        load.message = f"reading {name}"
        scene = meshes.load_scene(load.path)
        count = f"{len(scene):,} triangle{'s' if len(scene) != 1 else ''}"
        load.message = structure_words(load.kind, len(scene), "triangle")
        load.preview = preview(scene, f"{name}: {load.message}…")
        load.enter("building")
        structure = build(load.kind, scene, **structure_class(load.kind).defaults)
        load.message = "tracing the ray, laying out step 1"
        load.enter("tracing")
        load.result = finish(scene, structure)
        load.message = f"{name}: {count}"
        load.enter("done")
    except (ValueError, OSError, MemoryError) as error:
        load.error = " ".join(str(error).split()) or type(error).__name__
        load.enter("failed")
    except Exception as error:  # a bug must not leave the window waiting for ever: say it in one line
        load.error = f"{name}: {type(error).__name__}: {' '.join(str(error).split())}"
        load.enter("failed")


#: The small mesh :func:`warm_up` builds over (the size ``raycaster.warmup`` takes the compiled paths with).
WARM_UP_SUBDIVISIONS = 3


def warm_up(kind: str) -> threading.Thread:
    """Build ``kind`` once over a small made-up mesh, in a daemon thread; returns the started thread.

    The first build in a process loads its numba kernels from the disk cache
    (about a second); done while the window opens, the load's own build finds
    them loaded.  It reads no file and touches no load: a failure here is the
    real build's to report.
    """
    def run() -> None:
        try:
            scene = Scene.from_trimesh(meshes.displaced_icosphere(WARM_UP_SUBDIVISIONS))
            build(kind, scene, **structure_class(kind).defaults)
        except Exception:  # only a head start: the load's own build says what is wrong
            pass

    thread = threading.Thread(target=run, name=f"warm up {kind}", daemon=True)
    thread.start()
    return thread


def start_load(path: str | Path, kind: str, preview: Callable[[Scene, str], object],
               finish: Callable[[Scene, object], object], background: bool = True,
               deferred: bool = False) -> MeshLoad:
    """Start opening ``path`` (in a daemon thread unless ``background`` is False); returns at once.

    With ``deferred`` the thread is made but not started: :meth:`MeshLoad.start` starts it.
    """
    load = MeshLoad(Path(path), kind)
    if background:
        load.thread = threading.Thread(target=run_load, args=(load, preview, finish), name=f"load {load.path.name}",
                                       daemon=True)
        if not deferred:
            load.thread.start()
    else:
        run_load(load, preview, finish)
    return load
