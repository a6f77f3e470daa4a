"""The compiled controller's named records, each made from one declaration (numpy record
dtypes; numba compiles ``rec.field`` to a load at a fixed offset, as fast as a slot).

- **Gains** come from the parameter rows, nothing listed again: a row ``PREFIX_REST`` is the
  field ``rest`` (lower case) of the group ``prefix``, read in compiled code as
  ``c.prefix.rest`` (``TECS_TCONST`` -> ``c.tecs.tconst``); a row in degrees becomes the field
  ``rest_rad``, in radians (``ATT_AMIN`` -> ``c.att.amin_rad``). :func:`gain_field`,
  :func:`gains_dtype`, :func:`write_gains`.
- **State** is declared as ``(name, initial value)`` pairs, the initial value giving the type
  (``0.0`` float64, ``0`` int64, ``False`` bool, a tuple of pairs a nested record) and the
  value a reset restores: :func:`state_dtype`, :func:`reset_values`.

Pure numpy: no numba, no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Union

import numpy as np

from autopilot.paramdef import Param

StateDecl = Sequence[tuple[str, Union[float, int, bool, "StateDecl"]]]
"""State fields: (name, initial value) pairs; a value that is itself a sequence of pairs is a
nested record."""


class LayoutError(ValueError):
    """A law's layout cannot be composed (a clash with another law's, or a field missing)."""


def gain_field(row: Param) -> tuple[str, str]:
    """(group, field) of a parameter row in the gains record (module doc)."""
    prefix, sep, rest = row.name.partition("_")
    if not sep or not rest:
        raise LayoutError(f"parameter {row.name!r}: a law's parameter is named PREFIX_NAME")
    field = rest.lower()
    if row.unit == "deg":
        field += "_rad"
    return prefix.lower(), field


def group_rows(rows: Iterable[Param]) -> dict[str, tuple[Param, ...]]:
    """The rows by gain group, in order of first appearance; LayoutError if two rows make
    the same field."""
    groups: dict[str, dict[str, Param]] = {}
    for row in rows:
        group, field = gain_field(row)
        fields = groups.setdefault(group, {})
        if field in fields and fields[field] != row:
            raise LayoutError(f"parameters {fields[field].name} and {row.name} both make the "
                              f"gain {group}.{field}")
        fields[field] = row
    return {g: tuple(f.values()) for g, f in groups.items()}


def gains_dtype(rows: Iterable[Param]) -> np.dtype:
    """The gains record: one nested record of float64 fields per group."""
    return np.dtype([(group, np.dtype([(gain_field(r)[1], np.float64) for r in grp],
                                      align=True))
                     for group, grp in group_rows(rows).items()], align=True)


def gain_value(row: Param, value: float) -> float:
    """The value a row's field holds (degrees to radians)."""
    return math.radians(value) if row.unit == "deg" else float(value)


def write_gains(gains: np.ndarray, rows: Iterable[Param], values: Mapping[str, float]) -> None:
    """Write the parameter ``values`` of ``rows`` into the gains record ``gains`` (a 0-d or
    1-element record array of :func:`gains_dtype`)."""
    for row in rows:
        group, field = gain_field(row)
        gains[group][field] = gain_value(row, values[row.name])


def _field_type(value: object) -> Any:
    if isinstance(value, bool):
        return np.bool_
    if isinstance(value, int):
        return np.int64
    if isinstance(value, float):
        return np.float64
    return state_dtype(value)  # type: ignore[arg-type]


def state_dtype(decl: StateDecl) -> np.dtype:
    """The record of a state declaration (module doc); an empty one has a single unused
    ``_`` field (numba needs one)."""
    fields = [(name, _field_type(v)) for name, v in decl] or [("_", np.float64)]
    names = [n for n, _ in fields]
    if len(set(names)) != len(names):
        raise LayoutError(f"a state field is declared twice in {names}")
    return np.dtype(fields, align=True)


def reset_values(decl: StateDecl) -> tuple[Any, ...]:
    """The initial values of a declaration as a record tuple (assign it to an element)."""
    if not decl:
        return (0.0,)
    return tuple(reset_values(v) if isinstance(v, Sequence) else v for _, v in decl)


def fields_of(dt: np.dtype) -> list[tuple[str, np.dtype]]:
    """A record dtype's (name, dtype) fields, in order (its padding left out)."""
    fields: Mapping[str, Any] = dt.fields or {}
    return [(name, fields[name][0]) for name in dt.names or ()]
