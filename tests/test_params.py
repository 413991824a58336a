"""Build parameters are declared once (raycaster.structures.params) and every
use reads the declarations: validation, defaults, the docs, the lesson loader.

Every bad value is one ValueError naming the structure and the field, before
any work; the limits hold against "resource bombs" (issue 15), run under a
time and memory guard so that a regression fails instead of hanging.
"""

from __future__ import annotations

import math
import re
import signal
import subprocess
import sys
import textwrap
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import numpy as np
import pytest

from raycaster import Scene, Segment, build, meshes
from raycaster.geometry import Plane
from raycaster.structures import kinds, structure_class
from raycaster.structures.params import MAX_PLANES, Param, ParamError, validate
from viz.cli import main

NAN, INF = math.nan, math.inf


def scene_2d() -> Scene:
    return Scene([Segment((0, 0), (1, 1), "A"), Segment((2, 0), (3, 1), "B")])


# The declarations ----------------------------------------------------------------

@pytest.mark.parametrize("kind", kinds())
def test_defaults_and_variants_come_from_the_declarations(kind: str) -> None:
    cls = structure_class(kind)
    assert cls.parameters and all(isinstance(p, Param) for p in cls.parameters)
    assert cls.defaults == {p.name: p.default for p in cls.parameters}
    assert validate(kind, {}, cls.parameters) == cls.defaults
    for variant in cls.variants:
        assert validate(kind, variant, cls.parameters) == {**cls.defaults, **variant}
    for p in cls.parameters:
        assert p.doc.strip() and cls.parameter(p.name) is p
        assert (p.type == "choice") == bool(p.choices)
        if p.default is None:
            assert p.auto or p.type in ("planes", "groups", "splits")
        if p.type in ("int", "number", "resolution"):
            assert p.maximum is not None, f"{kind}.{p.name} needs a limit"


def docstring_parameters(cls: type) -> dict[str, str]:
    """The numpydoc "Parameters" section of ``cls``: name -> type line."""
    doc = textwrap.dedent("\n".join((cls.__doc__ or "").splitlines()[1:]))
    section = re.search(r"^Parameters\n-+\n(.*?)(?:\n\n[A-Z][a-z]+\n-+\n|\Z)", doc, re.S | re.M)
    assert section, f"{cls.__name__} has no Parameters section"
    return dict(re.findall(r"^(\w+) : (.*)$", section.group(1), re.M))


@pytest.mark.parametrize("kind", kinds())
def test_every_declared_parameter_is_documented_and_vice_versa(kind: str) -> None:
    cls = structure_class(kind)
    documented = docstring_parameters(cls)
    assert list(documented)[0] == "scene"
    assert set(documented) - {"scene"} == {p.name for p in cls.parameters}
    for p in cls.parameters:
        line = documented[p.name]
        if p.type == "choice":
            assert line == "{" + ", ".join(f'"{c}"' for c in p.choices) + "}", (p.name, line)
        elif p.type in ("bool", "int"):
            assert line.startswith(p.type), (p.name, line)
        if p.auto:
            assert "None" in line, (p.name, line)


# One ValueError naming the field ---------------------------------------------------

BAD = [
    # issue 15's examples
    ("bsp", {"planes": [{"normal": [1.0, 0.0], "d": NAN}]}, "planes[0].d"),
    ("bsp", {"planes": []}, "planes"),
    ("grid", {"density": 1e308}, "density"),
    ("bvh", {"bins": 10**12}, "bins"),
    ("octree", {"max_depth": 17}, "max_depth"),
    # bools are not numbers, numbers are not bools
    ("naive", {"explain": 1}, "explain"),
    ("naive", {"explain": "yes"}, "explain"),
    ("bvh", {"ordering": 0}, "ordering"),
    ("bvh", {"leaf_size": True}, "leaf_size"),
    ("grid", {"density": True}, "density"),
    ("grid", {"resolution": [2, True]}, "resolution[1]"),
    ("kdtree", {"max_prims": np.True_}, "max_prims"),
    ("bsp", {"planes": [{"normal": [True, 0.0], "d": 0.0}]}, "planes[0].normal[0]"),
    # NaN, inf, huge
    ("grid", {"density": NAN}, "density"),
    ("grid", {"density": INF}, "density"),
    ("grid", {"density": -INF}, "density"),
    ("grid", {"resolution": 10**12}, "resolution"),
    ("grid", {"resolution": [2, 1e308]}, "resolution[1]"),
    ("bsp", {"planes": [{"normal": [INF, 0.0], "d": 0.0}]}, "planes[0].normal[0]"),
    ("bsp", {"planes": [{"normal": [1.0, 0.0], "d": 1e308}]}, "planes[0].d"),
    ("bsp", {"planes": [{"through": [[0.0, NAN], [1.0, 1.0]]}]}, "planes[0].through[0][1]"),
    ("bsp", {"planes": [{"normal": [1.0, 0.0], "point": [1e308, 0.0]}]}, "planes[0].point[0]"),
    ("bsp", {"planes": [Plane([1.0, 0.0], NAN)]}, "planes[0].d"),
    ("bvh", {"leaf_size": 10**12}, "leaf_size"),
    ("kdtree", {"max_prims": 10**12}, "max_prims"),
    ("bsp", {"max_depth": 10**12}, "max_depth"),
    # ranges
    ("bvh", {"bins": 1}, "bins"),
    ("bvh", {"leaf_size": 0}, "leaf_size"),
    ("kdtree", {"max_depth": 33}, "max_depth"),
    ("kdtree", {"max_depth": -1}, "max_depth"),
    ("bsp", {"max_depth": 33}, "max_depth"),
    ("octree", {"max_prims": 0}, "max_prims"),
    ("grid", {"resolution": 0}, "resolution"),
    ("grid", {"resolution": 257}, "resolution"),
    ("grid", {"density": 0.0}, "density"),
    # types and choices
    ("octree", {"max_depth": 2.0}, "max_depth"),
    ("octree", {"max_depth": "3"}, "max_depth"),
    ("bvh", {"split": "middle"}, "split"),
    ("bvh", {"split": None}, "split"),
    ("bvh", {"stop": ["sah"]}, "stop"),
    ("kdtree", {"split": 1}, "split"),
    ("grid", {"resolution": "3"}, "resolution"),
    ("grid", {"resolution": [2]}, "resolution"),
    ("grid", {"resolution": {"x": 2}}, "resolution"),
    # hand-given planes and groups: shape
    ("bsp", {"planes": "x = 0"}, "planes"),
    ("bsp", {"planes": [[1.0, 0.0]]}, "planes[0]"),
    ("bsp", {"planes": [{"normal": [1.0, 0.0], "d": 0.0, "sid": "left"}]}, "planes[0].sid"),
    ("bsp", {"planes": [{"normal": [1.0], "d": 0.0}]}, "planes[0].normal"),
    ("bsp", {"planes": [{"through": [[0.0, 0.0]]}]}, "planes[0].through"),
    ("bsp", {"planes": [{"normal": [1.0, 0.0], "d": "0"}]}, "planes[0].d"),
    ("bsp", {"planes": [{"normal": [1.0, 0.0]}, {"normal": [0.0, 1.0], "parent": True, "side": "left"}]},
     "planes[1].parent"),
    ("bsp", {"planes": [{"normal": [1.0, 0.0], "d": float(k)} for k in range(MAX_PLANES + 1)]}, "planes"),
    ("bvh", {"groups": "A"}, "groups"),
    ("bvh", {"groups": ["A", [1]]}, "groups[1][0]"),
    ("bvh", {"groups": ["A", ["B", None]]}, "groups[1][1]"),
]


@pytest.mark.parametrize("kind,params,field", BAD, ids=[f"{k}-{f}-{i}" for i, (k, _, f) in enumerate(BAD)])
def test_a_bad_value_is_one_value_error_naming_the_field(kind: str, params: dict, field: str) -> None:
    with pytest.raises(ParamError) as info:
        build(kind, scene_2d(), **params)
    error = info.value
    assert isinstance(error, ValueError) and error.kind == kind and error.field == field
    assert str(error).startswith(f"{kind}: {field} ") and "\n" not in str(error)


def test_deep_groups_are_refused_not_recursed() -> None:
    groups: list = ["A"]
    for _ in range(200):
        groups = [groups]
    with pytest.raises(ParamError, match="bvh: groups.* must be nested at most"):
        build("bvh", scene_2d(), groups=groups)


@pytest.mark.parametrize("kind,params", [
    ("grid", {"density": np.float64(0.5)}), ("grid", {"density": 3}), ("grid", {"resolution": np.int64(3)}),
    ("grid", {"resolution": [2, 3]}), ("grid", {"resolution": (2, 3, 4)}), ("octree", {"max_depth": None}),
    ("octree", {"max_depth": np.int32(3)}), ("kdtree", {"max_depth": 0}), ("bvh", {"bins": 256}),
    ("bsp", {"planes": [Plane([1.0, 0.0], 0.5)]}), ("bsp", {"max_depth": 32}), ("naive", {"explain": np.True_}),
    ("bsp", {"planes": [{"through": [[0.5, -1], [0.5, 1]]}, {"normal": [0, 1], "point": [0, 0.5],
                                                               "parent": 1, "side": "left"}]}),
])
def test_good_values_pass_unchanged(kind: str, params: dict) -> None:
    structure = build(kind, scene_2d(), **params)
    for name, value in params.items():
        if kind == "octree" and name == "max_depth":    # the depth the build used
            assert structure.params[name] == (8 if value is None else value)
        else:
            assert structure.params[name] is value


def test_unknown_parameter_names_it_and_the_expected_ones() -> None:
    with pytest.raises(ParamError, match=r"^kdtree: unknown parameter 'leaf_size' \(expected: max_prims, max_depth, split, splits\)$"):
        build("kdtree", scene_2d(), leaf_size=1)
    with pytest.raises(ParamError, match="unknown parameter"):     # constructing the class checks too
        structure_class("kdtree")(scene_2d(), leaf_size=1)


def test_the_class_checks_like_build() -> None:
    with pytest.raises(ParamError, match="grid: density"):
        structure_class("grid")(scene_2d(), density=NAN)


# Limits: fail fast ------------------------------------------------------------------

GUARDED = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))      # 3 GiB of address space
resource.setrlimit(resource.RLIMIT_CPU, (60, 60))                # a minute of CPU: a hang is killed
from raycaster import Scene, build, meshes
scene = Scene.from_trimesh(meshes.icosphere(1))                  # 80 triangles
try:
    build({kind!r}, scene, **{params!r})
except MemoryError:
    print("MemoryError")
except ValueError as error:
    print("ValueError", error)
else:
    print("built")
print("CPU seconds:", round(resource.getrusage(resource.RUSAGE_SELF).ru_utime, 1), file=sys.stderr)
"""


@pytest.mark.parametrize("kind,params,field", [
    ("octree", {"max_depth": 16}, "max_depth"),              # issue 15: > 40 s and > 1 GB before
    ("bvh", {"bins": 10**12}, "bins"),                       # a 21.8 TiB MemoryError before
])
def test_resource_bombs_fail_fast_within_a_memory_limit(kind: str, params: dict, field: str) -> None:
    """In a child process with 3 GiB of address space and a minute of CPU (the
    wall clock of a busy machine says little): one ValueError naming the field,
    not a MemoryError, a hang or a built tree."""
    code = GUARDED.format(kind=kind, params=params)
    env = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1",
           "PATH": "/usr/bin:/bin"}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=900, env=env,
                         cwd=Path(__file__).parent.parent)
    assert run.returncode == 0, run.stderr
    assert run.stdout.startswith(f"ValueError {kind}: {field} "), run.stdout + run.stderr


class Timeout(Exception):
    pass


@contextmanager
def time_limit(seconds: int) -> Iterator[None]:
    """Raise :class:`Timeout` in the block after ``seconds`` (a regression fails, not hangs)."""
    def expire(signum: int, frame: object) -> None:
        raise Timeout(f"still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


@pytest.mark.parametrize("kind,params,field", [
    ("octree", {"max_depth": 10**12}, "max_depth"), ("kdtree", {"max_depth": 10**6}, "max_depth"),
    ("bsp", {"max_depth": 10**6}, "max_depth"), ("grid", {"resolution": (256, 256, 256)}, "resolution"),
    ("grid", {"resolution": 10**12}, "resolution"), ("grid", {"density": 1e308}, "density"),
    ("bvh", {"bins": 10**12}, "bins"), ("bvh", {"leaf_size": 10**100}, "leaf_size"),
    ("bsp", {"planes": [{"normal": [1.0, 0.0, 0.0], "d": 0.0}] * 10**5}, "planes"),
])
def test_limits_are_checked_before_any_work(kind: str, params: dict, field: str) -> None:
    scene = Scene.from_trimesh(meshes.icosphere(1))
    with time_limit(20), pytest.raises(ParamError) as info:
        build(kind, scene, **params)
    assert info.value.field == field


def test_the_default_octree_fits_the_node_cap() -> None:
    """The limit leaves every default build alone: a 3D tree of the default depth
    is at most a full one (37,449 nodes), below the cap."""
    from raycaster.structures.octree import MAX_NODES

    assert sum(8 ** d for d in range(6)) < MAX_NODES
    assert len(build("octree", Scene.from_trimesh(meshes.icosphere(1))).nodes()) < MAX_NODES


# Through a lesson file and the CLI ------------------------------------------------------

LESSON_2D = """\
id = "bad"
title = "A bad build parameter"
slides = ["x"]

[[scene.shapes]]
kind = "segment"
a = [0.0, 0.0]
b = [1.0, 1.0]

[structure]
kind = "{kind}"
{params}
"""

LESSON_3D = """\
id = "bad"
title = "A bad build parameter"
slides = ["x"]

[scene.generator]
kind = "icosphere"
subdivisions = 1

[structure]
kind = "{kind}"
{params}
"""

CLI_CASES = [
    ("bsp", "\n[[structure.params.planes]]\nnormal = [1.0, 0.0]\nd = nan", LESSON_2D,
     ":15: structure.params.planes[0].d: must be a finite number"),
    ("bsp", "params = { planes = [] }", LESSON_2D, ":12: structure.params.planes: must be a non-empty list"),
    ("bsp", "\n[[structure.params.planes]]\nthrough = [[0.0, 0.0], [inf, 1.0]]", LESSON_2D,
     ":14: structure.params.planes[0].through[1][0]: must be a finite number"),
    ("grid", "params = { density = 1e308 }", LESSON_2D, ":12: structure.params.density: must be a positive"),
    ("grid", "params = { density = true }", LESSON_2D, ":12: structure.params.density: must be a positive"),
    ("grid", "params = { resolution = [2, 0] }", LESSON_2D, ":12: structure.params.resolution[1]: must be an integer"),
    ("grid", "params = { resolution = [2, 2] }", LESSON_3D, ":11: structure.params.resolution: needs one value per axis"),
    ("bvh", "params = { bins = 1000000000000 }", LESSON_2D, ":12: structure.params.bins: must be an integer from 2 to 256"),
    ("bvh", "params = { leaf_size = true }", LESSON_2D, ":12: structure.params.leaf_size: must be an integer"),
    ("bvh", "params = { leafsize = 2 }", LESSON_2D, ":12: structure.params: unknown parameter 'leafsize'"),
    ("naive", "params = { explain = 1 }", LESSON_2D, ":12: structure.params.explain: must be true or false"),
    ("octree", "params = { max_depth = 17 }", LESSON_3D, ":11: structure.params.max_depth: must be an integer from 0 to 16"),
    ("kdtree", "params = { split = \"middle\" }", LESSON_2D, ":12: structure.params.split: must be one of median, sah"),
]


@pytest.mark.parametrize("kind,params,template,expected", CLI_CASES,
                         ids=[f"{c[0]}-{i}" for i, c in enumerate(CLI_CASES)])
def test_bad_parameter_in_a_lesson_is_one_line_and_exit_1(kind: str, params: str, template: str, expected: str,
                                                          tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(template.format(kind=kind, params=params), encoding="utf-8")
    assert main(["trace", str(path)]) == 1
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert out == "" and len(lines) == 1 and "Traceback" not in err, err
    assert str(path) in lines[0] and expected in lines[0], lines[0]


LESSON_CIRCLE = """\
id = "bad"
title = "A bad radius"
slides = ["x"]

[[scene.shapes]]
kind = "circle"
center = [0.0, {y}]
radius = {radius}

[structure]
kind = "naive"
"""


@pytest.mark.parametrize("y,radius,expected", [
    ("0.0", "true", ":8: scene.shapes[0].radius: must be a number, got true"),        # issue 15
    ("0.0", "1e308", ":8: scene.shapes[0].radius: input should be less than or equal to"),  # issue 15
    ("1e300", "1.0", ":7: scene.shapes[0].center[1]: input should be less than or equal to"),
    ("false", "1.0", ":7: scene.shapes[0].center[1]: must be a number, got false"),
])
def test_a_bad_number_in_a_scene_is_one_line_too(y: str, radius: str, expected: str, tmp_path: Path,
                                                 capsys: pytest.CaptureFixture) -> None:
    """Not a build parameter, but issue 15's other numbers: bools and huge sizes are refused."""
    path = tmp_path / "bad.toml"
    path.write_text(LESSON_CIRCLE.format(y=y, radius=radius), encoding="utf-8")
    assert main(["trace", str(path)]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err and expected in err, err
