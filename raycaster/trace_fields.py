"""The declared types of a trace file's fields, and their checks.

A trace read from JSON is data from outside: each field is checked against
its declared type here before anything is built from it, and every mismatch
is one ``ValueError`` naming the field (``events[3].t_range[0]: expected a
number, got 'soon'``) instead of whatever Python error the mismatch would
raise further in.  NaN is never a number here; infinity only where a
trace writes one (as the string ``"inf"``).
"""

from __future__ import annotations

import math
from typing import Any

#: The deepest nesting accepted in an event's ``data`` or a trace's ``params``.
MAX_DEPTH = 16
#: The most items of one list field (visited nodes, tested primitives ...).
MAX_ITEMS = 10_000_000


class FieldError(ValueError):
    """A trace field that does not have its declared type; ``str(error)`` names it."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}" if field else message)
        self.field = field


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def table(value: Any, field: str) -> dict[str, Any]:
    """A JSON object."""
    if not isinstance(value, dict):
        raise FieldError(field, f"expected a JSON object, got {_shown(value)}")
    return value


def array(value: Any, field: str, length: int | None = None) -> list[Any]:
    """A JSON array (of ``length`` items, if given)."""
    if not isinstance(value, (list, tuple)):
        raise FieldError(field, f"expected a list, got {_shown(value)}")
    if length is not None and len(value) != length:
        raise FieldError(field, f"expected {length} items, got {len(value)}")
    if len(value) > MAX_ITEMS:
        raise FieldError(field, f"more than {MAX_ITEMS:,} items")
    return list(value)


def text(value: Any, field: str, optional: bool = False) -> str | None:
    """A string (or ``None`` where ``optional``)."""
    if value is None and optional:
        return None
    if not isinstance(value, str):
        raise FieldError(field, f"expected a string, got {_shown(value)}")
    return value


def integer(value: Any, field: str, optional: bool = False, low: int | None = None) -> int | None:
    """A whole number (not a bool), at least ``low`` if given."""
    if value is None and optional:
        return None
    if isinstance(value, bool) or not isinstance(value, int):
        raise FieldError(field, f"expected an integer, got {_shown(value)}")
    if low is not None and value < low:
        raise FieldError(field, f"expected an integer of at least {low}, got {value}")
    return value


def integers(value: Any, field: str) -> tuple[int, ...]:
    """A list of whole numbers."""
    return tuple(integer(item, f"{field}[{k}]") for k, item in enumerate(array(value, field)))  # type: ignore[misc]


def number(value: Any, field: str, optional: bool = False, infinite: bool = False) -> float | None:
    """A finite number; also ``"inf"``/``"-inf"`` (or a float infinity) where ``infinite``."""
    if value is None and optional:
        return None
    if infinite and value in ("inf", "-inf"):
        return math.inf if value == "inf" else -math.inf
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise FieldError(field, f"expected a number, got {_shown(value)}")
    try:
        result = float(value)
    except OverflowError:  # an integer beyond float's range
        raise FieldError(field, f"expected a number within float range, got {_shown(value)}") from None
    if math.isnan(result) or (math.isinf(result) and not infinite):
        raise FieldError(field, f"expected a finite number, got {result}")
    return result


def vector(value: Any, field: str) -> list[float]:
    """A point or direction: 2 or 3 finite numbers."""
    items = array(value, field)
    if len(items) not in (2, 3):
        raise FieldError(field, f"expected 2 or 3 numbers, got {len(items)}")
    return [number(item, f"{field}[{k}]") for k, item in enumerate(items)]  # type: ignore[misc]


def flag(value: Any, field: str) -> bool:
    """``true`` or ``false``."""
    if not isinstance(value, bool):
        raise FieldError(field, f"expected true or false, got {_shown(value)}")
    return value


def plain(value: Any, field: str) -> Any:
    """Free-form JSON (an event's ``data``, a trace's ``params``): nested at most
    :data:`MAX_DEPTH` deep, numbers finite or ``"inf"``; checked without recursion."""
    stack: list[tuple[Any, str, int]] = [(value, field, 0)]
    while stack:
        item, where, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise FieldError(where, f"nested deeper than {MAX_DEPTH} levels")
        if isinstance(item, dict):
            stack.extend((v, f"{where}.{text(k, where)}", depth + 1) for k, v in item.items())
        elif isinstance(item, (list, tuple)):
            stack.extend((v, f"{where}[{k}]", depth + 1) for k, v in enumerate(item))
        elif isinstance(item, float) and math.isnan(item):
            raise FieldError(where, "expected a number, got NaN")
        elif item is not None and not isinstance(item, (str, int, float, bool)):
            raise FieldError(where, f"expected a JSON value, got {_shown(item)}")
    return value
