"""Build parameters, declared once: what each structure accepts and its limits.

A structure class lists its build parameters as ``parameters = (Param(...), ...)``.
Everything else reads that one declaration: the class's ``defaults``, the
checks of :func:`validate` (every build goes through it), the lesson loader's
one-line errors, the viewer's Build window (a checkbox, a drop-down or a number
field) and the docs (a test checks each docstring's "Parameters" section
against the declarations).

The limits are what a lesson is for, with room to spare: a tree deeper than
the declared ``maximum``, or more bins, cells or planes than that, shows
nothing a student could see, and only costs time and memory.  They are checked
before any work starts, and each refusal is one :class:`ParamError` naming the
structure, the field and the rule.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal, Mapping, Sequence

import numpy as np

from raycaster.geometry import Plane

#: What a parameter holds: ``"bool"``, ``"int"``, ``"number"`` (a finite float),
#: ``"choice"`` (one of ``choices``), ``"resolution"`` (an int, or one per axis),
#: ``"planes"`` (BSP planes given by hand), ``"groups"`` (a BVH given by hand),
#: ``"splits"`` (a k-d tree's splits given by hand).
ParamType = Literal["bool", "int", "number", "choice", "resolution", "planes", "groups", "splits"]

#: The largest coordinate a plane given by hand may use: a lesson's scenes are
#: a few units across, and beyond this, products of coordinates lose all precision.
MAX_COORDINATE = 1e9
#: The most planes given by hand (a lesson numbers and draws every one).
MAX_PLANES = 64
#: The deepest nesting of a BVH given by hand.
MAX_GROUP_DEPTH = 32
#: The keys a plane given by hand may have (see ``bsp_build.parse_planes``).
PLANE_KEYS = ("through", "normal", "d", "point", "parent", "side")
#: The keys a k-d split given by hand may have (see ``KdTree``'s ``splits``).
SPLIT_KEYS = ("axis", "at", "parent", "side")


class ParamError(ValueError):
    """A build parameter that is refused.

    ``str(error)`` is one line, ``"<kind>: <field> <rule>"``, for example
    ``"octree: max_depth must be an integer from 0 to 16, got 17"``.

    Attributes
    ----------
    kind : str
        The structure (``"octree"``).
    field : str
        The parameter, with the path inside it (``"planes[1].d"``); ``""`` for
        an unknown parameter (the rule names it).
    rule : str
        What is wrong (``"must be an integer from 0 to 16, got 17"``).
    """

    def __init__(self, kind: str, field: str, rule: str) -> None:
        super().__init__(f"{kind}: {field} {rule}" if field else f"{kind}: {rule}")
        self.kind, self.field, self.rule = kind, field, rule


@dataclass(frozen=True)
class Param:
    """One build parameter of a structure.

    Attributes
    ----------
    name : str
    type : ParamType
    default : Any
        The value a build uses when the parameter is not given.
    doc : str
        One sentence for the docs and the viewer's tooltip.
    choices : tuple
        The legal values of a ``"choice"`` parameter.
    minimum, maximum : float or None
        The range of an ``"int"``, ``"number"`` or ``"resolution"`` value (inclusive).
    above : float or None
        An exclusive lower bound of a ``"number"`` (``above=0``: positive).
    auto : bool
        ``None`` is legal too, and means "chosen by the build".
    """

    name: str
    type: ParamType
    default: Any
    doc: str
    choices: tuple[Any, ...] = ()
    minimum: float | None = None
    maximum: float | None = None
    above: float | None = None
    auto: bool = False

    def check(self, kind: str, value: Any) -> None:
        """Raise :class:`ParamError` unless ``value`` is legal for this parameter."""
        if value is None and (self.auto or self.type in ("planes", "groups", "splits")):
            return
        if self.type == "bool":
            if not isinstance(value, (bool, np.bool_)):
                raise ParamError(kind, self.name, f"must be true or false, got {value!r}")
        elif self.type == "choice":
            if not isinstance(value, str) or value not in self.choices:
                raise ParamError(kind, self.name, f"must be one of {', '.join(map(str, self.choices))}, "
                                                  f"got {value!r}")
        elif self.type == "int":
            check_integer(kind, self.name, value, self.minimum, self.maximum, self.auto)
        elif self.type == "number":
            check_number(kind, self.name, value, self.minimum, self.maximum, self.above)
        elif self.type == "resolution":
            check_resolution(kind, self.name, value, self.minimum, self.maximum)
        elif self.type == "planes":
            check_planes(kind, self.name, value)
        elif self.type == "splits":
            check_splits(kind, self.name, value)
        else:
            check_groups(kind, self.name, value, 0)


def validate(kind: str, params: Mapping[str, Any], parameters: Sequence[Param]) -> dict[str, Any]:
    """Check ``params`` against the declarations and fill in the defaults.

    Parameters
    ----------
    kind : str
        The structure, for the error messages.
    params : mapping
        The parameters given (any subset of the declared ones).
    parameters : sequence of Param
        The structure's declarations (``cls.parameters``).

    Returns
    -------
    dict
        Every declared parameter, in declaration order: the given value
        (unchanged) or the default.

    Raises
    ------
    ParamError
        On an unknown parameter or a value its declaration refuses; the first
        problem only, naming the structure and the field.
    """
    declared = {p.name: p for p in parameters}
    unknown = sorted(str(name) for name in set(params) - set(declared))
    if unknown:
        raise ParamError(kind, "", f"unknown parameter {unknown[0]!r} (expected: {', '.join(declared) or 'none'})")
    for name, value in params.items():
        declared[name].check(kind, value)
    return {name: params.get(name, p.default) for name, p in declared.items()}


# The rules -------------------------------------------------------------------

def _num(x: float) -> str:
    """A bound as a message shows it: ``16``, ``1000000``, ``1e+09``."""
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e7 else f"{x:g}"


def _range(minimum: float | None, maximum: float | None) -> str:
    if minimum is not None and maximum is not None:
        return f" from {_num(minimum)} to {_num(maximum)}"
    if minimum is not None:
        return f" >= {_num(minimum)}"
    return f" <= {_num(maximum)}" if maximum is not None else ""


def check_integer(kind: str, field: str, value: Any, minimum: float | None, maximum: float | None,
                  auto: bool = False) -> int:
    """``value`` as an int within ``[minimum, maximum]`` (bools refused); else :class:`ParamError`."""
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if ok and (minimum is None or value >= minimum) and (maximum is None or value <= maximum):
        return int(value)
    either = " (or None: chosen by the build)" if auto else ""
    raise ParamError(kind, field, f"must be an integer{_range(minimum, maximum)}{either}, got {value!r}")


def check_number(kind: str, field: str, value: Any, minimum: float | None = None,
                 maximum: float | None = None, above: float | None = None) -> float:
    """``value`` as a finite float within its bounds (bools, NaN and inf refused); else :class:`ParamError`."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
    if ok and math.isfinite(value) and (minimum is None or value >= minimum) \
            and (maximum is None or value <= maximum) and (above is None or value > above):
        return float(value)
    if above == 0 and minimum is None:
        rule = "a positive finite number" + (f" <= {_num(maximum)}" if maximum is not None else "")
    else:
        rule = "a finite number" + _range(minimum, maximum) + (f" > {_num(above)}" if above is not None else "")
    raise ParamError(kind, field, f"must be {rule}, got {value!r}")


def check_vector(kind: str, field: str, value: Any, sizes: tuple[int, ...] = (2, 3)) -> None:
    """A list of ``sizes`` finite coordinates, each at most :data:`MAX_COORDINATE` in size."""
    if not isinstance(value, (list, tuple, np.ndarray)) or len(value) not in sizes:
        raise ParamError(kind, field, f"must be a list of {' or '.join(map(str, sizes))} numbers, got {value!r}")
    for i, x in enumerate(value):
        check_number(kind, f"{field}[{i}]", x, -MAX_COORDINATE, MAX_COORDINATE)


def check_resolution(kind: str, field: str, value: Any, minimum: float | None, maximum: float | None) -> None:
    """One int, or a list of 2 or 3 (one per axis), each within ``[minimum, maximum]``."""
    if isinstance(value, (list, tuple)):
        if len(value) not in (2, 3):
            raise ParamError(kind, field, f"must have 2 or 3 values (one per axis), got {value!r}")
        for i, v in enumerate(value):
            check_integer(kind, f"{field}[{i}]", v, minimum, maximum)
    else:
        check_integer(kind, field, value, minimum, maximum, auto=True)


def check_planes(kind: str, field: str, value: Any) -> None:
    """A non-empty list of at most :data:`MAX_PLANES` planes, each a ``Plane`` or a
    table of :data:`PLANE_KEYS` with finite numbers.  How the planes hang together
    (``parent``, ``side``) is checked by ``bsp_build.parse_planes``."""
    if not isinstance(value, (list, tuple)) or not value:
        raise ParamError(kind, field, f"must be a non-empty list of planes, got {value!r}")
    if len(value) > MAX_PLANES:
        raise ParamError(kind, field, f"must have at most {MAX_PLANES} planes, got {len(value)}")
    for k, spec in enumerate(value):
        where = f"{field}[{k}]"
        if isinstance(spec, Plane):
            spec = {"normal": list(spec.normal), "d": spec.d}
        if not isinstance(spec, dict):
            raise ParamError(kind, where, "must be a table with 'through' or 'normal'")
        extra = [key for key in spec if key not in PLANE_KEYS]
        if extra:
            raise ParamError(kind, f"{where}.{extra[0]}", f"is not a plane field (expected: {', '.join(PLANE_KEYS)})")
        if "through" in spec:
            through = spec["through"]
            if not isinstance(through, (list, tuple)) or len(through) != 2:
                raise ParamError(kind, f"{where}.through", f"must be two 2D points, got {through!r}")
            for i, point in enumerate(through):
                check_vector(kind, f"{where}.through[{i}]", point, (2,))
        for key in ("normal", "point"):
            if key in spec:
                check_vector(kind, f"{where}.{key}", spec[key])
        if "d" in spec:
            check_number(kind, f"{where}.d", spec["d"], -MAX_COORDINATE, MAX_COORDINATE)
        if isinstance(spec.get("parent"), bool):
            raise ParamError(kind, f"{where}.parent", f"must be the number of an earlier plane, got {spec['parent']!r}")


def check_splits(kind: str, field: str, value: Any) -> None:
    """A list (empty: the root alone) of at most :data:`MAX_PLANES` tables of
    :data:`SPLIT_KEYS`: ``axis`` ``"x"``, ``"y"`` or ``"z"``, ``at`` a finite number.
    How the splits hang together (``parent``, ``side``) is checked by the k-d tree's build."""
    if not isinstance(value, (list, tuple)):
        raise ParamError(kind, field, f"must be a list of splits, got {value!r}")
    if len(value) > MAX_PLANES:
        raise ParamError(kind, field, f"must have at most {MAX_PLANES} splits, got {len(value)}")
    for k, spec in enumerate(value):
        where = f"{field}[{k}]"
        if not isinstance(spec, dict) or "axis" not in spec or "at" not in spec:
            raise ParamError(kind, where, f"must be a table with 'axis' and 'at', got {spec!r}")
        extra = [key for key in spec if key not in SPLIT_KEYS]
        if extra:
            raise ParamError(kind, f"{where}.{extra[0]}", f"is not a split field (expected: {', '.join(SPLIT_KEYS)})")
        if spec["axis"] not in ("x", "y", "z"):
            raise ParamError(kind, f"{where}.axis", f"must be one of x, y, z, got {spec['axis']!r}")
        check_number(kind, f"{where}.at", spec["at"], -MAX_COORDINATE, MAX_COORDINATE)
        if isinstance(spec.get("parent"), bool):
            raise ParamError(kind, f"{where}.parent", f"must be the number of an earlier split, got {spec['parent']!r}")


def check_groups(kind: str, field: str, value: Any, depth: int) -> None:
    """A list of shape labels and (nested) lists, at most :data:`MAX_GROUP_DEPTH` deep."""
    if not isinstance(value, (list, tuple)):
        raise ParamError(kind, field, f"must be a list of labels and lists, got {value!r}")
    if depth >= MAX_GROUP_DEPTH:
        raise ParamError(kind, field, f"must be nested at most {MAX_GROUP_DEPTH} deep")
    for k, entry in enumerate(value):
        if isinstance(entry, (list, tuple)):
            check_groups(kind, f"{field}[{k}]", entry, depth + 1)
        elif not isinstance(entry, str):
            raise ParamError(kind, f"{field}[{k}]", f"must be a shape label or a list, got {entry!r}")
