"""Running a lesson: its scene, its structure, a trace per query, and the
checks of its ``expect`` tables."""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np

from lessons.evidence import EvidenceError, evidence_step
from lessons.loader import Lesson, LessonError
from lessons.schema import QuerySpec
from raycaster import Circle, Polygon, Ray, Scene, Segment, Sphere, Triangle, build, meshes
from raycaster.build_trace import build_trace
from raycaster.ray_cast_trace import trace_ray_cast
from raycaster.structures import Structure, kinds
from raycaster.structures.params import ParamError
from raycaster.trace import Trace


@dataclass
class QueryRun:
    """One query of a lesson and its trace."""

    number: int          # 1-based, as in the lesson's sections
    spec: QuerySpec
    trace: Trace
    #: The query's own build where its ``params`` differ from the lesson's (else ``None``:
    #: the lesson's structure); draw the query's steps with :meth:`structure_of`.
    structure: Structure | None = None
    #: The lesson's structure, which answers this query where ``structure`` is ``None``
    #: (set by :func:`run_lesson`, so a query's steps can be read without its lesson run).
    lesson_structure: Structure | None = field(default=None, repr=False, compare=False)

    def structure_of(self, run: "LessonRun") -> Structure:
        """The structure this query was traced in."""
        return self.structure if self.structure is not None else run.structure

    @property
    def title(self) -> str:
        if self.spec.name:
            return self.spec.name
        if self.spec.build:
            return "the build"
        return "point query" if self.spec.point is not None else "ray query"


@dataclass
class LessonRun:
    """Everything a lesson shows: the scene, the structure and the traces."""

    lesson: Lesson
    scene: Scene
    structure: Structure
    queries: list[QueryRun]
    comparisons: dict[str, list[Trace]] = field(default_factory=dict)
    after_moves: "LessonRun | None" = None


def make_scene(lesson: Lesson) -> Scene:
    """The lesson's scene; bad geometry is a one-line error naming the field."""
    spec = lesson.spec.scene
    if spec.shapes is not None:
        shapes = []
        for i, s in enumerate(spec.shapes):
            where = f"scene.shapes[{i}]"
            try:
                if s.kind == "segment":
                    shape = Segment(s.a, s.b, s.label)
                elif s.kind == "circle":
                    shape = Circle(s.center, s.radius, s.label)
                elif s.kind == "polygon":
                    shape = Polygon(s.points, s.label)
                elif s.kind == "triangle":
                    shape = Triangle(s.a, s.b, s.c, s.label)
                else:
                    shape = Sphere(s.center, s.radius, s.label)
            except ValueError as error:
                raise lesson.error(where, str(error)) from None
            if shape.is_degenerate:
                raise lesson.error(where, f"degenerate {s.kind} (no ray can hit it)")
            shapes.append(shape)
        scene = Scene(shapes)
        labels = scene.labels
        for i, label in enumerate(labels):
            if labels.index(label) != i:
                raise lesson.error(f"scene.shapes[{i}].label", f"label {label!r} is used twice")
        return scene
    if spec.mesh is not None:
        return load_mesh(lesson, spec.mesh)
    g = spec.generator
    assert g is not None
    if g.kind == "icosphere":
        mesh = meshes.icosphere(g.subdivisions, g.radius)
    elif g.kind == "displaced-icosphere":
        mesh = meshes.displaced_icosphere(g.subdivisions, g.radius, g.noise, g.seed)
    elif g.kind == "torus":
        mesh = meshes.torus(g.radius, g.sections)
    elif g.kind == "box":
        mesh = meshes.box(g.radius)
    else:
        mesh = meshes.soup(g.count, g.size, g.seed)
    return Scene.from_trimesh(mesh)


def load_mesh(lesson: Lesson, name: str) -> Scene:
    """A mesh file, resolved relative to the lesson file, as a scene.

    The file must lie inside the lesson's folder or one of ``lesson.mesh_dirs``
    (after following ``..`` and symbolic links); any other path is refused with
    the same words whether or not it exists."""
    folders = [lesson.path.parent, *lesson.mesh_dirs]
    path = (lesson.path.parent / name).resolve()
    if not any(path.is_relative_to(folder.resolve()) for folder in folders):
        allowed = "the lesson's folder" + (" or --mesh-dir" if lesson.mesh_dirs else "")
        raise lesson.error("scene.mesh", f"{name!r} is outside {allowed} (mesh paths are relative to the "
                                         "lesson; use --mesh-dir to allow another folder)")
    try:
        return meshes.load_scene(lesson.path.parent / name)
    except ValueError as error:
        raise lesson.error("scene.mesh", str(error)) from None


def make_structure(lesson: Lesson, scene: Scene, kind: str | None = None,
                   query: int | None = None) -> Structure:
    """The lesson's structure (or ``kind`` with default parameters; or the
    structure of query ``query``, 1-based, with its own ``params`` over the lesson's)."""
    spec = lesson.spec.structure
    if query is not None:
        own = lesson.spec.queries[query - 1].params
        spec = spec.model_copy(update={"params": {**spec.params, **own}})
    if kind is None and spec.kind not in kinds():
        raise lesson.error("structure.kind", f"unknown structure {spec.kind!r} (expected: {', '.join(kinds())})")
    try:
        if kind is not None and kind != spec.kind:
            return build(kind, scene)
        return build(spec.kind, scene, **spec.params)
    except (ValueError, TypeError, KeyError) as error:
        if isinstance(error, ParamError) and error.kind == spec.kind:
            where = f"structure.params.{error.field}" if error.field else "structure.params"
            raise lesson.error(where, error.rule) from None
        message = str(error).removeprefix(f"{spec.kind}: ")
        field_name = "structure.params"
        head = message.split(":", 1)[0]
        if head.startswith(("planes[", "groups")) or head in spec.params:
            field_name += "." + head
            message = message.split(":", 1)[1].strip() if ":" in message else message
        raise lesson.error(field_name, message) from None


def run_query(lesson: Lesson, structure: Structure, spec: QuerySpec, number: int) -> Trace:
    """The trace of one query."""
    where = f"queries[{number - 1}]"
    if spec.build:
        return build_trace(structure)
    if spec.image is not None:
        return _run_image(lesson, structure, spec, where)
    if spec.point is not None:
        if structure.kind != "bsp":
            raise lesson.error(f"{where}.point", "point queries need the bsp structure")
        if len(spec.point) != structure.scene.dim:
            raise lesson.error(f"{where}.point", f"a {len(spec.point)}D point in a {structure.scene.dim}D scene")
        return structure.trace_point(spec.point)  # type: ignore[attr-defined]
    assert spec.ray is not None
    try:
        ray = Ray(spec.ray.origin, spec.ray.direction, spec.ray.t_min, spec.ray.t_max)
        structure.check_ray(ray)
    except ValueError as error:
        raise lesson.error(f"{where}.ray", str(error)) from None
    return structure.trace(ray)


def _run_image(lesson: Lesson, structure: Structure, spec: QuerySpec, where: str) -> Trace:
    """The first slide's RayCast over the query's small image, step by step."""
    assert spec.image is not None
    camera = spec.image.camera or lesson.spec.camera
    if camera is None:
        raise lesson.error(f"{where}.image.camera", "an image query needs a camera (here or the lesson's [camera])")
    if structure.scene.dim != 3:
        raise lesson.error(f"{where}.image", "an image query needs a 3D scene")
    try:
        return trace_ray_cast(camera.to_camera(), structure, spec.image.width, spec.image.height)
    except ValueError as error:
        raise lesson.error(f"{where}.image.camera", str(error)) from None


def _run_queries(lesson: Lesson, scene: Scene, structure: Structure) -> list[QueryRun]:
    """Trace every query, each in the lesson's structure or, where it gives ``params``, its own."""
    runs = []
    for n, q in enumerate(lesson.spec.queries, start=1):
        own = None
        if q.params:
            for name in q.params:
                if name not in structure.defaults:
                    raise lesson.error(f"queries[{n - 1}].params.{name}",
                                       f"{structure.kind} has no build parameter {name!r} "
                                       f"(expected: {', '.join(structure.defaults)})")
            try:
                own = make_structure(lesson, scene, query=n)
            except LessonError as error:
                raise LessonError(str(error).replace("structure.params", f"queries[{n - 1}].params")) from None
        runs.append(QueryRun(n, q, run_query(lesson, own or structure, q, n), own, structure))
    return runs


def check_sections(lesson: Lesson, structure: Structure, queries: list[QueryRun],
                   comparisons: dict[str, list[Trace]] | None = None) -> None:
    """Each section names a query there is; a step past the end of its query is
    clamped to the last step (a one-line warning on stderr: a copied lesson whose
    ray was moved still runs); and no section starts before its evidence.

    A query compared side by side (``comparisons``: each structure's traces of the
    ray queries) has as many steps as its longest trace.
    """
    rays = [q.number for q in queries if not q.spec.build]
    for k, section in enumerate(lesson.spec.sections):
        if section.query > max(len(queries), 1):
            raise lesson.error(f"sections[{k}].query", f"there is no query {section.query}")
        if not queries:
            continue
        trace = queries[section.query - 1].trace
        steps = len(trace.key_narration)
        if comparisons and section.query in rays:   # compared side by side: the longest trace's steps
            steps = max([steps] + [len(t[rays.index(section.query)].key_narration) for t in comparisons.values()])
        if section.step > steps:
            warning = lesson.error(f"sections[{k}].step", f"query {section.query} has only {steps} steps; "
                                                          f"the section starts at step {steps}")
            print(f"warning: {warning}", file=sys.stderr)
            section.step = steps
        for j, phrase in enumerate(section.evidence):
            try:
                at = evidence_step(phrase, trace, queries[section.query - 1].structure or structure)
            except EvidenceError as error:
                raise lesson.error(f"sections[{k}].evidence[{j}]", f"{error} (query {section.query})") from None
            if section.step < at:
                raise lesson.error(f"sections[{k}].step", f"step {section.step} shows the caption before its "
                                                          f"evidence: {phrase!r} happens at step {at}")


def run_lesson(lesson: Lesson) -> LessonRun:
    """Build the scene and structure, trace every query, compare and move as asked."""
    scene = make_scene(lesson)
    structure = make_structure(lesson, scene)
    queries = _run_queries(lesson, scene, structure)
    run = LessonRun(lesson, scene, structure, queries)
    for k, kind in enumerate(lesson.spec.compare):
        if kind not in kinds():
            raise lesson.error(f"compare[{k}]", f"unknown structure {kind!r} (expected: {', '.join(kinds())})")
        other = make_structure(lesson, scene, kind)
        run.comparisons[kind] = [run_query(lesson, other, q.spec, q.number) for q in queries if not q.spec.build]
    check_sections(lesson, structure, queries, run.comparisons)
    if lesson.spec.moves:
        run.after_moves = _run_moved(lesson, scene)
    return run


def _run_moved(lesson: Lesson, scene: Scene) -> LessonRun:
    """Move shapes, rebuild every structure, and trace the same queries again."""
    moved = []
    by_label = {move.shape: np.asarray(move.by, dtype=float) for move in lesson.spec.moves}
    for k, move in enumerate(lesson.spec.moves):
        if move.shape not in scene.labels:
            raise lesson.error(f"moves[{k}].shape", f"no shape labelled {move.shape!r}")
        if len(move.by) != scene.dim:
            raise lesson.error(f"moves[{k}].by", f"a {len(move.by)}D offset in a {scene.dim}D scene")
    for primitive in scene.primitives:
        data = primitive.to_dict()
        offset = by_label.get(primitive.label or "")
        if offset is not None:
            for name in ("a", "b", "center"):
                if name in data:
                    data[name] = (np.asarray(data[name]) + offset).tolist()
            for name in ("points", "vertices"):
                if name in data:
                    data[name] = (np.asarray(data[name]) + offset).tolist()
        from raycaster.primitives import primitive_from_dict
        moved.append(primitive_from_dict(data))
    new_scene = Scene(moved)
    structure = make_structure(lesson, new_scene)
    queries = _run_queries(lesson, new_scene, structure)
    run = LessonRun(lesson, new_scene, structure, queries)
    for kind in lesson.spec.compare:
        other = make_structure(lesson, new_scene, kind)
        run.comparisons[kind] = [run_query(lesson, other, q.spec, q.number) for q in queries if not q.spec.build]
    return run
