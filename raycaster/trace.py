"""A trace: one query, the structure that answered it, and every step it took.

Traces round-trip through a versioned JSON format.  They are data: loading one
never evaluates anything.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from raycaster.events import Counters, Event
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
    """

    structure: str
    params: dict[str, Any]
    events: list[Event]
    hit: Hit | None
    counters: Counters
    ray: Ray | None = None
    point: list[float] | None = None
    pseudocode: tuple[str, ...] = field(default_factory=tuple)

    @property
    def narration(self) -> list[str]:
        """The narration of each step, in order."""
        return [event.narration for event in self.events]

    @property
    def key_narration(self) -> list[str]:
        """The narration of the key steps only: the slide's walkthrough."""
        return [event.narration for event in self.events if event.key]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form, with format name and version."""
        return {
            "format": TRACE_FORMAT, "version": TRACE_VERSION,
            "structure": self.structure, "params": _plain(self.params),
            "query": "point" if self.point is not None else "ray",
            "ray": self.ray.to_dict() if self.ray is not None else None,
            "point": self.point, "pseudocode": list(self.pseudocode),
            "hit": self.hit.to_dict() if self.hit is not None else None,
            "counters": self.counters.to_dict(),
            "events": [event.to_dict() for event in self.events],
        }

    def to_json(self, indent: int | None = None) -> str:
        """The trace as JSON text (strict JSON: no NaN or Infinity literals)."""
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)

    @classmethod
    def from_dict(cls, data: Any) -> "Trace":
        """Rebuild a trace; raises ``ValueError`` naming the bad field."""
        if not isinstance(data, dict):
            raise ValueError("trace: expected a JSON object")
        if data.get("format") != TRACE_FORMAT:
            raise ValueError(f"format: expected {TRACE_FORMAT!r}, got {data.get('format')!r}")
        if data.get("version") != TRACE_VERSION:
            raise ValueError(f"version: unsupported trace version {data.get('version')!r} "
                             f"(this rayviz reads version {TRACE_VERSION})")
        for name in ("structure", "events", "counters"):
            if name not in data:
                raise ValueError(f"{name}: missing")
        try:
            ray = Ray.from_dict(data["ray"]) if data.get("ray") else None
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f"ray: {error}") from None
        events = []
        for index, item in enumerate(data["events"]):
            try:
                events.append(Event.from_dict(item))
            except (KeyError, TypeError, ValueError, AttributeError) as error:
                raise ValueError(f"events[{index}]: {error}") from None
        if not isinstance(data["counters"], dict):
            raise ValueError("counters: expected a table of counts")
        for name, value in data["counters"].items():
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise ValueError(f"counters.{name}: expected a count, got {value!r}")
        try:
            counters = Counters(**data["counters"])
        except TypeError as error:
            raise ValueError(f"counters: {error}") from None
        try:
            hit = Hit.from_dict(data["hit"]) if data.get("hit") else None
        except (KeyError, TypeError, ValueError) as error:
            raise ValueError(f"hit: {error}") from None
        return cls(structure=str(data["structure"]), params=dict(data.get("params") or {}),
                   events=events, hit=hit, counters=counters, ray=ray, point=data.get("point"),
                   pseudocode=tuple(data.get("pseudocode") or ()))

    @classmethod
    def from_json(cls, text: str) -> "Trace":
        """Parse JSON text made by :meth:`to_json`."""
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise ValueError(f"line {error.lineno}: invalid JSON: {error.msg}") from None
        return cls.from_dict(data)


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
