"""Invariants of every trace, for every structure and build variant, and the trace JSON format."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from raycaster import Counters, EventKind, Ray, Scene, Segment, Trace, Triangle, build
from raycaster.structures import kinds, structure_class
from raycaster.structures.bsp import POINT_PSEUDOCODE
from raycaster.trace import TRACE_FORMAT, TRACE_VERSION

from strategies import lattice, points, rays, scenes

CASES = [(k, p) for k in kinds() for p in structure_class(k).variants]
IDS = [f"{k}-{'-'.join(f'{n}={v}' for n, v in p.items()) or 'default'}" for k, p in CASES]
SETTINGS = settings(max_examples=25, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def hit_key(hit) -> tuple[float, int] | None:
    return None if hit is None else (hit.t, hit.primitive)


def check_invariants(trace: Trace, hit_returned, where: str) -> None:
    """Everything a viewer relies on when it scrubs through ``trace``."""
    events = trace.events
    assert events, f"{where}: empty trace"
    # The last event is done, and only the last.
    assert events[-1].kind is EventKind.DONE, f"{where}: last event is {events[-1].kind}"
    assert all(e.kind is not EventKind.DONE for e in events[:-1]), f"{where}: done before the end"
    # The done event's hit is the returned hit.
    done_hit = events[-1].data.get("hit")
    if hit_returned is None:
        assert done_hit is None, f"{where}: done says {done_hit}, the query returned no hit"
    else:
        assert done_hit is not None, f"{where}: done says no hit, the query returned {hit_returned.label}"
        assert done_hit["primitive"] == hit_returned.primitive, f"{where}: done names another primitive"
        assert done_hit["t"] == hit_returned.t, f"{where}: done has t={done_hit['t']}, hit has {hit_returned.t}"
    assert hit_key(trace.hit) == hit_key(hit_returned)
    # The best t never increases; once there is a best, it stays.
    best = None
    for event in events:
        if best is not None:
            assert event.best is not None, f"{where}: step {event.step} forgot the best hit"
            assert event.best[0] <= best[0], (
                f"{where}: best t rose from {best[0]} to {event.best[0]} at step {event.step}")
        best = event.best if event.best is not None else best
    # Counters are the events counted; steps are indices; lines are in the pseudocode.
    assert Counters.of_events(events) == trace.counters, f"{where}: counters differ from the events"
    for index, event in enumerate(events):
        assert event.step == index, f"{where}: event {index} has step {event.step}"
        assert event.line is None or 1 <= event.line <= len(trace.pseudocode), (
            f"{where}: step {index} ({event.kind.value}) is on line {event.line} of "
            f"{len(trace.pseudocode)}-line pseudocode")


def check_final_best(trace: Trace, where: str) -> None:
    """The last step shows the answer as the best hit (what the viewer draws last)."""
    best = trace.events[-1].best
    if trace.hit is None:
        assert best is None, f"{where}: no hit, but the last step shows best {best}"
    else:
        assert best == (trace.hit.t, trace.hit.primitive), (
            f"{where}: the answer is {trace.hit.label} at t={trace.hit.t} but the last step shows best {best}")


def draw_case(data: st.DataObject, dim: int) -> tuple[Scene, list[Ray]]:
    scene = data.draw(scenes(dim, max_size=10), label="scene")
    ray_list = data.draw(st.lists(rays(dim), min_size=1, max_size=3), label="rays")
    return scene, ray_list


def where_of(kind, params, ray) -> str:
    return f"{kind} {params} ray {ray.to_dict()}"


parametrize_structures = pytest.mark.parametrize("kind,params", CASES, ids=IDS)
parametrize_dims = pytest.mark.parametrize("dim", [2, 3])


def check_json_round_trip(trace: Trace, where: str) -> None:
    text = trace.to_json()
    json.loads(text)  # strict JSON: no NaN / Infinity literals
    again = Trace.from_json(text)
    assert again.to_dict() == trace.to_dict(), f"{where}: the JSON round trip changed the trace"
    assert Trace.from_json(again.to_json()).to_json() == text
    assert [e.kind for e in again.events] == [e.kind for e in trace.events]
    assert hit_key(again.hit) == hit_key(trace.hit)


@parametrize_structures
@parametrize_dims
@SETTINGS
@given(data=st.data())
def test_trace_invariants(kind, params, dim, data):
    """One build per example, every invariant checked on every ray's trace (each
    assertion message names the invariant that broke):

    - the last event is ``done``, and only the last; its ``data["hit"]`` is the
      returned hit (primitive and t);
    - the best t never increases; counters equal the events counted;
      ``event.step`` is the index; every line is in the pseudocode;
    - the trace's hit equals ``intersect()``'s without a recorder;
    - ``Trace.from_json(trace.to_json())`` gives back the same trace;
    - the last step shows the answer as the best hit.
    """
    scene, ray_list = draw_case(data, dim)
    structure = build(kind, scene, **params)
    for ray in ray_list:
        where = where_of(kind, params, ray)
        trace = structure.trace(ray)
        check_invariants(trace, trace.hit, where)
        assert trace.structure == kind and trace.ray is ray
        plain = structure.intersect(ray)
        assert hit_key(trace.hit) == hit_key(plain), f"{where}: traced hit differs from untraced"
        if plain is not None:
            assert np.array_equal(trace.hit.point, plain.point)
        check_json_round_trip(trace, where)
        check_final_best(trace, where)


# Malformed trace JSON ---------------------------------------------------------

def sample_trace_dict() -> dict:
    scene = Scene([Segment((1, -1), (1, 1)), Segment((2, -1), (2, 1))])
    return build("bvh", scene).trace(Ray((0, 0), (1, 0))).to_dict()


def test_sample_trace_is_valid():
    data = sample_trace_dict()
    assert data["format"] == TRACE_FORMAT and data["version"] == TRACE_VERSION
    assert Trace.from_dict(data).to_dict() == data


@pytest.mark.parametrize("change,fragment", [
    (lambda d: d.update(format="rayviz-scene"), "format"),
    (lambda d: d.pop("format"), "format"),
    (lambda d: d.update(version=TRACE_VERSION + 1), "version"),
    (lambda d: d.update(version="1"), "version"),
    (lambda d: d.pop("version"), "version"),
    (lambda d: d["events"][0].update(kind="teleport"), "kind"),
    (lambda d: d["events"][-1].pop("kind"), "kind"),
    (lambda d: d.pop("events"), "events"),
    (lambda d: d.pop("counters"), "counters"),
    (lambda d: d.pop("structure"), "structure"),
    (lambda d: d["counters"].update(warp_jumps=3), "counters"),
    (lambda d: d["events"].__setitem__(1, 42), "events[1]"),
    (lambda d: d["events"][0].update(t_range=["soon", 1.0]), "events[0]"),
    (lambda d: d["events"][0].update(best=["x", 0]), "events[0]"),
    (lambda d: d.update(ray={"origin": [0, 0]}), "ray"),
    (lambda d: d.update(ray={"origin": [0, "nan"], "direction": [1, 0]}), "ray"),
    (lambda d: d.update(ray={"origin": [0, 0], "direction": [0, 0]}), "ray"),
    (lambda d: d.update(hit={"t": "far"}), "hit"),
    (lambda d: d.update(hit={"t": 1.0, "primitive": 0}), "hit"),
], ids=["wrong-format", "no-format", "future-version", "string-version", "no-version", "bad-event-kind",
        "no-event-kind", "no-events", "no-counters", "no-structure", "unknown-counter", "event-not-object",
        "bad-t-range", "bad-best", "ray-without-direction", "ray-bad-number", "ray-zero-direction",
        "bad-hit-t", "hit-without-point"])
def test_malformed_trace_raises_naming_the_field(change, fragment):
    data = sample_trace_dict()
    change(data)
    with pytest.raises(ValueError) as info:
        Trace.from_json(json.dumps(data))
    assert fragment in str(info.value), str(info.value)


@pytest.mark.parametrize("change,fragment", [
    (lambda d: d["counters"].update(box_tests="many"), "counters"),
    (lambda d: d["events"][0].update(step="first"), "events[0]"),
    (lambda d: d["events"][0].update(line="three"), "events[0]"),
], ids=["counter-not-a-number", "step-not-a-number", "line-not-a-number"])
def test_malformed_trace_values_raise_naming_the_field(change, fragment):
    data = sample_trace_dict()
    change(data)
    with pytest.raises(ValueError) as info:
        Trace.from_json(json.dumps(data))
    assert fragment in str(info.value), str(info.value)


@pytest.mark.parametrize("text", ["", "not json", "{", '{"format": "rayviz-trace",', "[1, 2", "NaN"])
def test_not_json_raises(text):
    with pytest.raises(ValueError, match="JSON"):
        Trace.from_json(text)


@pytest.mark.parametrize("value", ["[]", "42", '"trace"', "null"])
def test_json_that_is_not_an_object_raises(value):
    with pytest.raises(ValueError, match="trace"):
        Trace.from_json(value)


# The BSP point query ------------------------------------------------------------

@parametrize_dims
@pytest.mark.parametrize("params", structure_class("bsp").variants,
                         ids=[str(p) or "default" for p in structure_class("bsp").variants])
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_bsp_point_query_trace(params, dim, data):
    scene = data.draw(scenes(dim, max_size=10), label="scene")
    bsp = build("bsp", scene, **params)
    queries = data.draw(st.lists(points(dim, lattice), min_size=1, max_size=4), label="points")
    tol = 1e-9 * max(1.0, scene.scale())
    for p in queries:
        trace = bsp.trace_point(p)
        where = f"bsp {params} point {p}"
        assert trace.ray is None and trace.point == list(map(float, p))
        assert trace.pseudocode == POINT_PSEUDOCODE
        check_invariants(trace, bsp.locate(p), where)
        assert trace.events[-1].kind is EventKind.DONE
        # The located shape contains the point; if a shape contains it, one is found.
        containing = [i for i in range(len(scene)) if scene[i].contains_point(np.array(p, float), tolerance=tol)]
        if trace.hit is not None:
            assert trace.hit.primitive in containing, f"{where}: {trace.hit.label} does not contain it"
        else:
            assert not containing, f"{where}: missed {[scene[i].label for i in containing]}"
        again = Trace.from_json(trace.to_json())
        assert again.to_dict() == trace.to_dict()
        assert again.point == trace.point and again.ray is None


def test_bsp_point_query_known_case():
    scene = Scene([Segment((0, 0), (2, 0)), Segment((3, -1), (3, 1))])
    bsp = build("bsp", scene)
    trace = bsp.trace_point((1, 0))
    assert trace.events[-1].kind is EventKind.DONE and trace.hit is not None and trace.hit.label == "A"
    assert any(e.kind is EventKind.SIDE_TEST for e in trace.events) or len(bsp.nodes()) == 1
    empty = bsp.trace_point((5, 5))
    assert empty.events[-1].kind is EventKind.DONE and empty.hit is None
    tri = build("bsp", Scene([Triangle((0, 0, 0), (1, 0, 0), (0, 1, 0))])).trace_point((0.25, 0.25, 0))
    assert tri.events[-1].kind is EventKind.DONE and tri.hit is not None


def test_bsp_point_query_validates_the_point():
    bsp = build("bsp", Scene([Segment((0, 0), (2, 0))]))
    with pytest.raises(ValueError, match="NaN or infinite"):
        bsp.trace_point((math.nan, 0))
    with pytest.raises(ValueError, match="cannot be located"):
        bsp.trace_point((0, 0, 0))
