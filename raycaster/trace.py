"""A trace: one query, the structure that answered it, and every step it took.

Traces round-trip through a versioned JSON format.  They are data: loading one
never evaluates anything.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from raycaster import trace_fields as F
from raycaster.events import Counters, Event, EventKind
from raycaster.geometry import Ray
from raycaster.hit import Hit

TRACE_FORMAT = "rayviz-trace"
TRACE_VERSION = 1


@dataclass
class Trace:
    """What one query did.

    Attributes
    ----------
    structure : str
        The structure kind (``"bsp"``...).
    params : dict
        Its build parameters.
    events : list of Event
    hit : Hit or None
        The answer (for a point query, the primitive containing the point).
    counters : Counters
    ray : Ray or None
        The query ray (``None`` for a point query).
    point : list of float or None
        The query point of a point query.
    pseudocode : tuple of str
        The pseudocode the events' ``line`` numbers refer to.
    added_lines : frozenset of int
        The 1-based pseudocode lines that are not the slide's own (added to make
        the code complete); JSON: the optional field ``added_lines``.
    """

    structure: str
    params: dict[str, Any]
    events: list[Event]
    hit: Hit | None
    counters: Counters
    ray: Ray | None = None
    point: list[float] | None = None
    pseudocode: tuple[str, ...] = field(default_factory=tuple)
    added_lines: frozenset[int] = frozenset()

    @property
    def narration(self) -> list[str]:
        """The narration of each step, in order."""
        return [event.narration for event in self.events]

    @property
    def key_narration(self) -> list[str]:
        """The narration of the key steps only: the slide's walkthrough (without
        the setup frame, step 0)."""
        return [event.narration for event in self.events if event.key and event.kind is not EventKind.SETUP]

    @property
    def key_steps(self) -> list[int]:
        """The event index of each key step, numbered as ``rayviz trace`` numbers them:
        ``key_steps[0]`` is the setup frame (step 0) where the trace has one, so
        ``key_steps[k]`` is key step ``k``; without a setup frame the list starts
        with ``None`` (there is no step 0)."""
        keys: list[int | None] = [k for k, event in enumerate(self.events) if event.key]
        if not keys or self.events[keys[0]].kind is not EventKind.SETUP:  # type: ignore[index]
            keys.insert(0, None)
        return keys  # type: ignore[return-value]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form, with format name and version."""
        return {
            "format": TRACE_FORMAT, "version": TRACE_VERSION,
            "structure": self.structure, "params": _plain(self.params),
            "query": "point" if self.point is not None else "ray",
            "ray": self.ray.to_dict() if self.ray is not None else None,
            "point": self.point, "pseudocode": list(self.pseudocode),
            **({"added_lines": sorted(self.added_lines)} if self.added_lines else {}),
            "hit": self.hit.to_dict() if self.hit is not None else None,
            "counters": self.counters.to_dict(),
            "events": [event.to_dict() for event in self.events],
        }

    def to_json(self, indent: int | None = None) -> str:
        """The trace as JSON text (strict JSON: no NaN or Infinity literals)."""
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)

    @classmethod
    def from_dict(cls, data: Any) -> "Trace":
        """Rebuild a trace; raises one ``ValueError`` naming the bad field.

        Every field is checked against its declared type (:mod:`raycaster.trace_fields`):
        a malformed trace never reaches a ``TypeError`` or ``IndexError``, and
        NaN is refused wherever a number is expected."""
        if not isinstance(data, dict):
            raise ValueError("trace: expected a JSON object")
        if data.get("format") != TRACE_FORMAT:
            raise ValueError(f"format: expected {TRACE_FORMAT!r}, got {F._shown(data.get('format'))}")
        if data.get("version") != TRACE_VERSION or isinstance(data.get("version"), bool):
            raise ValueError(f"version: unsupported trace version {F._shown(data.get('version'))} "
                             f"(this rayviz reads version {TRACE_VERSION})")
        for name in ("structure", "events", "counters"):
            if name not in data:
                raise ValueError(f"{name}: missing")
        ray = _ray(data["ray"]) if data.get("ray") else None
        events = []
        for index, item in enumerate(F.array(data["events"], "events")):
            try:
                events.append(Event.from_dict(item))
            except ValueError as error:
                raise ValueError(f"events[{index}].{error}" if isinstance(error, F.FieldError) and error.field
                                 else f"events[{index}]: {error}") from None
        counts = F.table(data["counters"], "counters")
        known = {name for name in Counters().to_dict()}
        for name, value in counts.items():
            if name not in known:
                raise ValueError(f"counters.{name}: unknown counter (expected: {', '.join(sorted(known))})")
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f"counters.{name}: expected a count, got {F._shown(value)}")
        point = data.get("point")
        return cls(structure=F.text(data["structure"], "structure"),  # type: ignore[arg-type]
                   params=dict(F.table(F.plain(data.get("params") or {}, "params"), "params")),
                   events=events, hit=_hit(data["hit"]) if data.get("hit") else None,
                   counters=Counters(**counts), ray=ray,
                   point=F.vector(point, "point") if point is not None else None,
                   pseudocode=tuple(F.text(line, f"pseudocode[{k}]")  # type: ignore[misc]
                                    for k, line in enumerate(F.array(data.get("pseudocode") or [], "pseudocode"))),
                   added_lines=frozenset(F.integers(data.get("added_lines") or [], "added_lines")))

    @classmethod
    def from_json(cls, text: str) -> "Trace":
        """Parse JSON text made by :meth:`to_json` (strict JSON: no NaN or Infinity)."""
        try:
            data = json.loads(text, parse_constant=_no_constant)
        except json.JSONDecodeError as error:
            raise ValueError(f"line {error.lineno}: invalid JSON: {error.msg}") from None
        except RecursionError:
            raise ValueError(f"invalid JSON: nested deeper than Python can read "
                             f"(a trace nests at most {F.MAX_DEPTH} levels)") from None
        return cls.from_dict(data)


def _no_constant(name: str) -> None:
    raise ValueError(f"invalid JSON: {name} is not allowed (a trace writes infinity as \"inf\")")


def _ray(data: Any) -> Ray:
    """The query ray, every field checked; ``ValueError`` naming ``ray.<field>``."""
    data = F.table(data, "ray")
    for name in ("origin", "direction"):
        if name not in data:
            raise ValueError(f"ray.{name}: missing")
    try:
        return Ray(F.vector(data["origin"], "ray.origin"), F.vector(data["direction"], "ray.direction"),
                   F.number(data.get("t_min", 0.0), "ray.t_min"),  # type: ignore[arg-type]
                   F.number(data.get("t_max", "inf"), "ray.t_max", infinite=True))  # type: ignore[arg-type]
    except F.FieldError:
        raise
    except ValueError as error:
        raise ValueError(f"ray: {error}") from None


def _hit(data: Any) -> Hit:
    """The answer, every field checked: ``t`` a finite number >= 0 (never NaN)."""
    data = F.table(data, "hit")
    for name in ("t", "primitive", "point", "normal"):
        if name not in data:
            raise ValueError(f"hit.{name}: missing")
    t = F.number(data["t"], "hit.t")
    if t < 0:  # type: ignore[operator]
        raise ValueError(f"hit.t: expected a number >= 0, got {t}")
    bary = data.get("barycentric")
    if bary is not None:
        bary = tuple(F.number(b, f"hit.barycentric[{k}]") for k, b in enumerate(F.array(bary, "hit.barycentric", 3)))
    return Hit(t, F.integer(data["primitive"], "hit.primitive", low=0),  # type: ignore[arg-type]
               np.asarray(F.vector(data["point"], "hit.point")), np.asarray(F.vector(data["normal"], "hit.normal")),
               bary or None, F.text(data.get("label"), "hit.label", optional=True))


def _plain(value: Any) -> Any:
    """Parameters as JSON-ready values (arrays to lists, objects to dicts)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if hasattr(value, "to_dict"):
        return value.to_dict()
    if isinstance(value, float) and not np.isfinite(value):
        return "inf" if value > 0 else "-inf"
    return value
