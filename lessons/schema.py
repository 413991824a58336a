"""The lesson file format: what a lesson may say, checked field by field.

A lesson is data (TOML), never code.  Every table forbids unknown fields, so a
typo is an error that names the field instead of a silently ignored setting.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, field_validator, model_validator

from lessons.quiz_spec import QuizSpec
from raycaster.camera import Camera
from raycaster.structures import kinds, structure_class
from raycaster.structures.params import validate

#: The largest coordinate or size a lesson may give: its scenes are a few units
#: across, and beyond this, squares and products of coordinates lose all precision
#: (a radius of 1e308 narrated "hit at t = inf").
MAX_COORDINATE = 1e9


def _not_a_bool(value: Any) -> Any:
    """TOML's ``true`` is not the number 1."""
    if isinstance(value, bool):
        raise ValueError(f"must be a number, got {str(value).lower()}")
    return value


FiniteFloat = Annotated[float, BeforeValidator(_not_a_bool),
                        Field(allow_inf_nan=False, ge=-MAX_COORDINATE, le=MAX_COORDINATE)]
Size = Annotated[float, BeforeValidator(_not_a_bool), Field(gt=0, le=MAX_COORDINATE, allow_inf_nan=False)]
Vector = Annotated[list[FiniteFloat], Field(min_length=2, max_length=3)]
Point2 = Annotated[list[FiniteFloat], Field(min_length=2, max_length=2)]
Point3 = Annotated[list[FiniteFloat], Field(min_length=3, max_length=3)]


class Strict(BaseModel):
    """A table that refuses unknown fields and NaN/inf numbers."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class SegmentSpec(Strict):
    kind: Literal["segment"]
    label: str | None = None
    a: Point2
    b: Point2


class CircleSpec(Strict):
    kind: Literal["circle"]
    label: str | None = None
    center: Point2
    radius: Size


class PolygonSpec(Strict):
    kind: Literal["polygon"]
    label: str | None = None
    points: Annotated[list[Point2], Field(min_length=3)]


class TriangleSpec(Strict):
    kind: Literal["triangle"]
    label: str | None = None
    a: Point3
    b: Point3
    c: Point3


class SphereSpec(Strict):
    kind: Literal["sphere"]
    label: str | None = None
    center: Point3
    radius: Size


ShapeSpec = Annotated[Union[SegmentSpec, CircleSpec, PolygonSpec, TriangleSpec, SphereSpec],
                      Field(discriminator="kind")]
SHAPES_2D = ("segment", "circle", "polygon")
SHAPES_3D = ("triangle", "sphere")


class GeneratorSpec(Strict):
    """A procedural mesh the project makes itself."""

    kind: Literal["icosphere", "displaced-icosphere", "torus", "box", "soup"]
    subdivisions: Annotated[int, Field(ge=0, le=7)] = 2
    radius: Size = 1.0
    count: Annotated[int, Field(ge=1, le=400_000)] = 1000
    size: Size = 0.02
    noise: Annotated[FiniteFloat, Field(ge=0)] = 0.03
    seed: int = 0
    sections: Annotated[int, Field(ge=3, le=1024)] = 24   # torus: segments around the ring


class SceneSpec(Strict):
    """Exactly one of: 2D/3D shapes, a mesh file (relative to the lesson), a generator."""

    shapes: list[ShapeSpec] | None = None
    mesh: str | None = None
    generator: GeneratorSpec | None = None

    @model_validator(mode="after")
    def _one_source(self) -> "SceneSpec":
        given = [name for name in ("shapes", "mesh", "generator") if getattr(self, name) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of 'shapes', 'mesh' or 'generator'"
                             + (f" (got {', '.join(given)})" if given else ""))
        if self.shapes is not None:
            dims = {2 if s.kind in SHAPES_2D else 3 for s in self.shapes}
            if len(dims) > 1:
                raise ValueError("shapes mix 2D (segment, circle, polygon) and 3D (triangle, sphere)")
        return self


class StructureSpec(Strict):
    """The structure and its build parameters, checked against the structure's
    declarations (:mod:`raycaster.structures.params`); an unknown kind is
    reported when the lesson runs, with the kinds there are."""

    kind: str
    params: dict[str, Any] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _declared_params(self) -> "StructureSpec":
        if self.kind in kinds():
            validate(self.kind, self.params, structure_class(self.kind).parameters)
        return self


class RaySpec(Strict):
    origin: Vector
    direction: Vector
    t_min: FiniteFloat = 0.0
    t_max: float = math.inf

    @field_validator("t_max")
    @classmethod
    def _not_nan(cls, value: float) -> float:
        if math.isnan(value):
            raise ValueError("must be a number, not NaN")
        return value


class ExpectSpec(Strict):
    """What the tests check about one query's trace."""

    narration: list[str] | None = None        # the key steps' narration, exactly, in order
    hit: str | None = None                    # the label hit, or "none"
    tested_shapes: list[str] | None = None    # exactly these shapes are tested
    skipped_shapes: list[str] | None = None   # none of these is tested
    tested_volumes: list[str] | None = None   # exactly these boxes are tested (by name)
    hit_volumes: list[str] | None = None      # exactly these boxes are hit: their contents need testing
    pruned_volumes: list[str] | None = None   # exactly these are pruned by early exit
    visited_cells: list[str] | None = None    # exactly these cells/leaves, in this order
    image: list[str] | None = None            # an image query: per row, the label hit by each pixel ("." a miss)


class ImageSpec(Strict):
    """The first slide's RayCast: a small image, one ray per pixel, cast from ``camera`` (default: the lesson's)."""

    width: Annotated[int, Field(ge=1, le=16)]
    height: Annotated[int, Field(ge=1, le=16)]
    camera: "CameraSpec | None" = None


class QuerySpec(Strict):
    """A ray, a point (BSP point query), an image (RayCast), or the build itself, step by step."""

    name: str | None = None
    ray: RaySpec | None = None
    point: Vector | None = None
    image: ImageSpec | None = None
    build: bool = False
    # Build parameters of this query's own structure, over the lesson's (``{ thicken = false }``).
    params: dict[str, Any] = Field(default_factory=dict)
    expect: ExpectSpec | None = None
    expect_after_moves: ExpectSpec | None = None
    quiz: QuizSpec | None = None    # predict mode: kinds switched off, the lesson's own questions

    @model_validator(mode="after")
    def _one_kind(self) -> "QuerySpec":
        given = [n for n, v in (("ray", self.ray), ("point", self.point), ("image", self.image),
                                ("build", self.build or None)) if v is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of 'ray', 'point', 'image' or 'build = true'")
        return self


class SectionSpec(Strict):
    """A part of the walkthrough and what the teacher says during it."""

    title: str
    caption: str
    query: Annotated[int, Field(ge=1)] = 1    # which query (1-based)
    step: Annotated[int, Field(ge=0)] = 0     # first key step of the section (0: the setup frame)
    # What the caption concludes from ("tested D", "missed volume 4", "pruned volume 3", "done";
    # see lessons/evidence.py): the section may not start before the step where each happens.
    evidence: list[str] = Field(default_factory=list)


class CameraSpec(Strict):
    eye: Point3
    target: Point3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    up: Point3 = Field(default_factory=lambda: [0.0, 1.0, 0.0])
    fov: Annotated[float, Field(gt=0, lt=180)] = 45.0

    def to_camera(self) -> Camera:
        """This ``[camera]`` as a :class:`raycaster.camera.Camera` (ValueError when it sees nothing)."""
        return Camera(self.eye, self.target, self.up, self.fov)


class MoveSpec(Strict):
    """Move a shape and rebuild: "all need to be adapted if the geometry changes"."""

    shape: str
    by: Vector


class LessonSpec(Strict):
    id: Annotated[str, Field(pattern=r"^[a-z0-9][a-z0-9-]*$")]
    title: str
    slides: Annotated[list[str], Field(min_length=1)]
    order: int = 100
    summary: str = ""
    scene: SceneSpec
    structure: StructureSpec
    compare: list[str] = Field(default_factory=list)
    queries: list[QuerySpec] = Field(default_factory=list)
    sections: list[SectionSpec] = Field(default_factory=list)
    camera: CameraSpec | None = None
    moves: list[MoveSpec] = Field(default_factory=list)
