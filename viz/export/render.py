"""``rayviz render``: a whole image of a scene, and a heatmap of what each pixel cost.

The image is the first slide's RayCast over a pinhole camera.  A structure
with a batch traversal (``intersect_many``: the BVH) traces all pixels at
once; any other goes through the reference loop of :mod:`raycaster.camera`,
one ray at a time.  Either way the counters are the reference's, and the
heatmap shows one of them per pixel with a colour bar and its scale.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from raycaster.camera import COUNTER_NAMES, Camera, RenderResult, primary_rays, ray_cast
from raycaster import meshes
from raycaster.scene import Scene
from raycaster.shading import hit_normals, shade
from raycaster.structures import Structure, build, structure_class
from viz.export.stages import stage, structure_words
from viz.export.atomic import commit, staged_name
from viz.export import options

#: File endings read as meshes (through trimesh).
MESH_SUFFIXES = (".obj", ".ply", ".stl", ".glb", ".gltf", ".off")
#: The largest image ``rayviz render`` makes.
MAX_SIZE = 4096
#: Rays per batch call (one progress-bar step).
CHUNK = 16384


class RenderError(ValueError):
    """A bad render request; ``str(error)`` is the one line to show."""


@dataclass
class Source:
    """What to render: a scene, the structure parameters it comes with, a camera if it has one."""

    scene: Scene
    name: str
    camera: Camera | None = None
    kind: str | None = None
    params: dict[str, Any] | None = None


def parse_size(text: str) -> tuple[int, int]:
    """``"512x512"`` -> ``(512, 512)``, each side 1 .. :data:`MAX_SIZE`."""
    return options.parse_size(text, (1, 1), (MAX_SIZE, MAX_SIZE), "512x512", RenderError)


def load_source(name: str, mesh_dirs: tuple[Path, ...] = ()) -> Source:
    """A mesh file, or a lesson (id or ``.toml`` path) with its scene, structure and camera
    (its mesh file, if any, inside the lesson's folder or ``mesh_dirs``)."""
    path = Path(name)
    if meshes.is_mesh_file(path):
        return Source(_load_mesh(path), path.name)
    from lessons.loader import find_lesson
    from lessons.runner import make_scene

    lesson = find_lesson(name, mesh_dirs)
    scene = make_scene(lesson)
    spec = lesson.spec
    camera = None
    if spec.camera is not None and scene.dim == 3:
        camera = spec.camera.to_camera()
    elif scene.dim == 2:
        rays = [q.ray for q in spec.queries if q.ray is not None]
        if rays:  # the lesson's first ray is the centre of the fan
            origin, direction = np.asarray(rays[0].origin, float), np.asarray(rays[0].direction, float)
            camera = Camera(origin, origin + direction, fov=90.0)
    return Source(scene, lesson.id, camera, spec.structure.kind, dict(spec.structure.params))


def _load_mesh(path: Path) -> Scene:
    try:
        return meshes.load_scene(path)
    except ValueError as error:
        raise RenderError(str(error)) from None


def make_structure(source: Source, kind: str) -> Structure:
    """``kind`` over the source's scene, with the lesson's parameters if the lesson uses that kind."""
    try:
        structure_class(kind)
    except ValueError as error:
        raise RenderError(f"--structure: {error}") from None
    params = source.params if source.kind == kind and source.params else {}
    return build(kind, source.scene, **params)


def render(structure: Structure, camera: Camera, width: int, height: int, shading: str = "normals",
           progress: bool = True) -> RenderResult:
    """Every pixel's ray through ``structure``: the batch traversal if it has one, else the reference loop.

    A 2D camera sees one scan line: it is traced once and repeated down the image."""
    rows = 1 if camera.dim == 2 else height
    with _bar(width * rows, progress) as tick:
        if hasattr(structure, "intersect_many"):
            result = _render_batch(structure, camera, width, rows, shading, tick)
        else:
            result = ray_cast(camera, structure, width, rows, shading, progress=tick)
    if rows != height:
        result = RenderResult(np.repeat(result.image, height, axis=0), np.repeat(result.t, height, axis=0),
                              np.repeat(result.primitive, height, axis=0),
                              {k: np.repeat(v, height, axis=0) for k, v in result.counters.items()})
    return result


def _render_batch(structure: Any, camera: Camera, width: int, height: int, shading: str,
                  tick: Callable[[int], None]) -> RenderResult:
    origins, directions = primary_rays(camera, width, height)
    parts = []
    for start in range(0, len(origins), CHUNK):
        parts.append(structure.intersect_many(origins[start:start + CHUNK], directions[start:start + CHUNK]))
        tick(len(parts[-1]))
    t = np.concatenate([p.t for p in parts])
    primitive = np.concatenate([p.primitive for p in parts])
    counters = {name: np.concatenate([getattr(p, name) for p in parts]).reshape(height, width)
                for name in COUNTER_NAMES}
    normals = hit_normals(structure.scene, primitive, origins, directions, t)
    shape = (height, width)
    image = shade(t.reshape(shape), normals.reshape(shape + (-1,)), directions.reshape(shape + (-1,)), shading)
    return RenderResult(image, t.reshape(shape), primitive.reshape(shape), counters)


class _bar:
    """A tqdm bar on stderr, counting rays (shown only on a terminal, for long renders)."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.bar = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="ray", unit_scale=True, file=sys.stderr, leave=False,
                            disable=None, mininterval=0.5, delay=1.0)

    def __enter__(self) -> Callable[[int], None]:
        return (lambda n: self.bar.update(n)) if self.bar is not None else (lambda n: None)

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.close()


def write_image(path: Path, image: np.ndarray, suffix: str | None = None) -> None:
    """The shaded image as PNG (or any format Pillow knows by ``suffix``, by default the file's ending)."""
    from PIL import Image

    fmt = Image.registered_extensions().get((suffix or path.suffix).lower())
    Image.fromarray(image).save(path, format=fmt)


def write_heatmap(path: Path, values: np.ndarray, metric: str, title: str, dpi: int = 100,
                  suffix: str | None = None) -> None:
    """``values`` (one count per pixel) in a perceptual colour map, with a colour bar and its scale.

    Drawn with matplotlib's object API (no pyplot, no global state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    height, width = values.shape
    scale = max(1.0, 512 / max(width, height))
    figure = Figure(figsize=(width * scale / dpi + 1.8, max(height * scale / dpi, 2.0) + 0.9), dpi=dpi,
                    layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    top = max(int(values.max()), 1)
    shown = axes.imshow(values, cmap="inferno", vmin=0, vmax=top, interpolation="nearest")
    axes.set_axis_off()
    axes.set_title(f"{title}\nmean {values.mean():.2f}, max {int(values.max())} {metric.replace('_', ' ')} per pixel",
                   fontsize=9)
    bar = figure.colorbar(shown, ax=axes, fraction=0.08, pad=0.02)
    bar.set_label(f"{metric.replace('_', ' ')} per pixel (linear, 0 .. {top})")
    figure.savefig(path, dpi=dpi, format=(suffix or path.suffix).lstrip(".").lower() or None)


def check_out(path: Path, force: bool, option: str) -> None:
    """Refuse to overwrite ``path`` without ``force``; the folder must exist, and the
    file's ending must name a format that can be written (an image; for
    ``--heatmap`` also PDF, SVG...)."""
    options.check_new_file(path, force, option, RenderError)
    if not path.parent.is_dir():
        raise RenderError(f"{option}: no such folder {str(path.parent)!r}")
    suffix = path.suffix.lower()
    if option == "--heatmap":
        from matplotlib.backend_bases import FigureCanvasBase

        known = FigureCanvasBase.get_supported_filetypes()
        if suffix.lstrip(".") not in known:
            raise RenderError(f"--heatmap: cannot write a {suffix or 'file without an ending'!s} "
                              f"(use one of: {', '.join('.' + k for k in sorted(known))})")
        return
    from PIL import Image

    Image.init()
    if Image.registered_extensions().get(suffix) not in Image.SAVE:
        writable = sorted(ext for ext, fmt in Image.registered_extensions().items() if fmt in Image.SAVE)
        shown = ", ".join(e for e in (".png", ".jpg", ".bmp", ".tif", ".webp") if e in writable)
        raise RenderError(f"{option}: cannot write an image named {path.name!r} (use {shown or '.png'})")


def run_render(source: str, kind: str, size: str, out: str, heatmap: str | None = None,
               metric: str = "primitive_tests", shading: str = "normals", force: bool = False,
               progress: bool = True, mesh_dirs: tuple[Path, ...] = ()) -> str:
    """The whole command: check everything, render, write both files or neither;
    returns the summary line."""
    width, height = parse_size(size)
    if metric not in COUNTER_NAMES:
        raise RenderError(f"--metric: unknown counter {metric!r} (expected: {', '.join(COUNTER_NAMES)})")
    targets = [(Path(out), "--out")] + ([(Path(heatmap), "--heatmap")] if heatmap else [])
    if heatmap and Path(heatmap).resolve() == Path(out).resolve():
        raise RenderError("--heatmap: the same file as --out")
    for path, option in targets:
        check_out(path, force, option)
    try:
        structure_class(kind)
    except ValueError as error:
        raise RenderError(f"--structure: {error}") from None
    with stage(f"reading {Path(source).name}", progress):
        loaded = load_source(source, mesh_dirs)
    with stage(structure_words(kind, len(loaded.scene)), progress):
        structure = make_structure(loaded, kind)
    camera = loaded.camera or Camera.fit(loaded.scene.bounds)
    start = time.perf_counter()
    result = render(structure, camera, width, height, shading, progress)
    seconds = time.perf_counter() - start
    staged = [(staged_name(path), path) for path, _ in targets]
    try:
        write_image(staged[0][0], result.image, Path(out).suffix)
        if heatmap:
            write_heatmap(staged[1][0], result.counters[metric], metric,
                          f"{loaded.name}: {kind}, {width}x{height}", suffix=Path(heatmap).suffix)
        commit(staged)
    finally:
        for part, _ in staged:
            part.unlink(missing_ok=True)
    path_name = "batch" if hasattr(structure, "intersect_many") else "reference loop"
    summary = (f"{out}: {width}x{height}, {kind} over {len(loaded.scene)} primitives ({loaded.name}), "
               f"{path_name} in {seconds:.2f} s; per pixel: "
               + ", ".join(f"{result.counters[m].mean():.2f} {m.replace('_', ' ')}"
                           for m in ("node_visits", "box_tests", "cell_visits", "primitive_tests")
                           if result.counters[m].any() or m == "primitive_tests"))
    if heatmap:
        summary += f"; heatmap of {metric.replace('_', ' ')} in {heatmap}"
    return summary
