"""Issue 15, family 5 (CLI options and trace files): every bad value is one line
and exit status 1 naming the option (CLI), or one ValueError naming the field
(``Trace.from_json``) -- never a TypeError, IndexError or RecursionError."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Callable

import pytest

from hardening import assert_one_line_error, rayviz, snapshot
from lessons.loader import find_lesson
from lessons.runner import run_lesson
from raycaster.trace import Trace


@pytest.mark.parametrize("args,option", [
    (["export", "bsp-example-1", "--dpi", "-5"], "--dpi"),
    (["export", "bsp-example-1", "--dpi", "0"], "--dpi"),
    (["export", "bsp-example-1", "--dpi", "abc"], "--dpi"),
    (["export", "bsp-example-1", "--frame-ms", "0"], "--frame-ms"),
    (["export", "bsp-example-1", "--size", "10x10"], "--size"),
    (["export", "bsp-example-1", "--size", "big"], "--size"),
    (["export", "bsp-example-1", "--steps", "0-99"], "--steps"),
    (["export", "bsp-example-1", "--query", "0"], "--query"),
    (["export", "bsp-example-1", "--format", "bmp"], "--format"),
    (["render", "bvh-3d", "--out", "OUT/x.fits"], "--out"),
    (["render", "bvh-3d", "--out", "OUT/x"], "--out"),
    (["render", "bvh-3d", "--out", "OUT/x.png", "--size", "0x0"], "--size"),
    (["render", "bvh-3d", "--out", "OUT/x.png", "--size", "99999x2"], "--size"),
    (["render", "bvh-3d", "--out", "OUT/x.png", "--metric", "speed"], "--metric"),
    (["render", "bvh-3d", "--out", "OUT/x.png", "--structure", "rtree"], "--structure"),
    (["render", "bvh-3d", "--out", "OUT/x.png", "--shading", "toon"], "--shading"),
    (["bench", "--repeats", "0", "--plot", "OUT/p.png"], "--repeats"),
    (["bench", "--repeats", "-1", "--plot", "OUT/p.png"], "--repeats"),
    (["bench", "--size", "0", "--plot", "OUT/p.png"], "--size"),
    (["bench", "--max-triangles", "-3", "--plot", "OUT/p.png"], "--max-triangles"),
    (["bench", "--brute-rays", "-1", "--plot", "OUT/p.png"], "--brute-rays"),
    (["trace", "bsp-example-1", "--query", "0"], "--query"),
    (["trace", "bsp-example-1", "--query", "one"], "--query"),
    (["trace", "bsp-example-1", "--colour"], "--colour"),
    (["frobnicate"], "frobnicate"),
])
def test_bad_option_is_one_line_naming_it(tmp_path: Path, args: list[str], option: str) -> None:
    args = [a.replace("OUT", str(tmp_path)) for a in args]
    if args[0] == "export":
        args += ["--out", str(tmp_path / "ex")]
    assert_one_line_error(rayviz(args), option)
    assert snapshot(tmp_path) == {}


# Trace files ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def trace_text() -> str:
    return run_lesson(find_lesson("bvh-3d")).queries[0].trace.to_json()


Change = Callable[[dict[str, Any]], Any]
CHANGES: dict[str, tuple[Change, str]] = {
    "hit-t-nan": (lambda d: d["hit"].update(t=float("nan")), "hit.t"),
    "hit-t-negative": (lambda d: d["hit"].update(t=-1.0), "hit.t"),
    "hit-t-bool": (lambda d: d["hit"].update(t=True), "hit.t"),
    "hit-is-a-list": (lambda d: d.update(hit=[1, 2]), "hit"),
    "hit-point-short": (lambda d: d["hit"].update(point=[1.0]), "hit.point"),
    "hit-label-number": (lambda d: d["hit"].update(label=5), "hit.label"),
    "events-not-a-list": (lambda d: d.update(events={"a": 1}), "events"),
    "visited-a-string": (lambda d: d["events"][0].update(visited="abc"), "events[0].visited"),
    "visited-floats": (lambda d: d["events"][0].update(visited=[1.5]), "events[0].visited[0]"),
    "cells-not-lists": (lambda d: d["events"][0].update(cells=[3]), "events[0].cells[0]"),
    "t-range-one-number": (lambda d: d["events"][0].update(t_range=[0.0]), "events[0].t_range"),
    "t-range-nan": (lambda d: d["events"][0].update(t_range=[float("nan"), 1.0]), "events[0].t_range[0]"),
    "best-huge-integer": (lambda d: d["events"][0].update(best=[10 ** 400, 0]), "events[0].best[0]"),
    "narration-a-list": (lambda d: d["events"][0].update(narration=["x"]), "events[0].narration"),
    "key-a-string": (lambda d: d["events"][0].update(key="yes"), "events[0].key"),
    "data-deep": (lambda d: d["events"][0].update(data={"x": json.loads("[" * 50 + "]" * 50)}), "events[0].data"),
    "data-nan": (lambda d: d["events"][0].update(data={"t": float("nan")}), "events[0].data.t"),
    "step-negative": (lambda d: d["events"][0].update(step=-1), "events[0].step"),
    "counters-a-list": (lambda d: d.update(counters=[1]), "counters"),
    "params-a-list": (lambda d: d.update(params=[1]), "params"),
    "point-one-number": (lambda d: d.update(point=[1.0]), "point"),
    "pseudocode-numbers": (lambda d: d.update(pseudocode=[1]), "pseudocode[0]"),
    "structure-a-number": (lambda d: d.update(structure=3), "structure"),
    "ray-a-list": (lambda d: d.update(ray=[0, 1]), "ray"),
    "ray-t-min-nan": (lambda d: d["ray"].update(t_min=float("nan")), "ray.t_min"),
    "version-true": (lambda d: d.update(version=True), "version"),
}


@pytest.mark.parametrize("name", sorted(CHANGES))
def test_malformed_trace_is_one_value_error_naming_the_field(trace_text: str, name: str) -> None:
    change, field = CHANGES[name]
    data = json.loads(trace_text)
    assert data["hit"] is not None and data["ray"] is not None
    change(data)
    with pytest.raises(ValueError) as info:
        Trace.from_dict(data)
    assert type(info.value).__name__ in ("ValueError", "FieldError")
    assert str(info.value).startswith(field), str(info.value)
    if "nan" not in name:  # (strict JSON has no NaN: from_json refuses it as JSON)
        with pytest.raises(ValueError):
            Trace.from_json(json.dumps(data))


@pytest.mark.parametrize("text", ["[" * 100_000, '{"a": ' * 100_000, '{"t": NaN}', '{"t": -Infinity}'])
def test_trace_json_too_deep_or_with_nan_is_a_value_error(text: str) -> None:
    with pytest.raises(ValueError, match="JSON"):
        Trace.from_json(text)


def test_valid_traces_still_round_trip(trace_text: str) -> None:
    assert Trace.from_json(trace_text).to_json() == trace_text
