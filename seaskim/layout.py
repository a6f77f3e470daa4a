"""Named records for compiled code (style rule 12): numba record dtypes made from one
declaration.

A compiled step reads and writes a few named bundles (``s.theta_rad``, ``c.radar.noise_std_m``)
instead of hand-numbered slots of a float array. Each bundle is a numpy structured dtype,
which numba compiles as a record (``rec.field`` is a load or a store at a fixed offset, as an
array slot was; records cache like any other argument type). Its layout is written once:
either an explicit ``np.dtype([...])`` beside the code that owns it, or derived here from the
declaration it mirrors, a NamedTuple's or a (frozen) dataclass's fields, so that the record
and the Python type cannot disagree on names or order.

Compiled entry points take a 1-element record array (``st``) and index its record
(``s = st[0]``): the array is what Python keeps and numba writes through.
"""

from __future__ import annotations

import dataclasses
import typing
from typing import Any

import numpy as np
from numpy.typing import NDArray

Record = Any
"""The type hint of a record in compiled code (``c.radar.noise_std_m``: numba checks the fields,
mypy cannot see them)."""

Records = NDArray[Any]
"""The type hint of a record array (a compiled entry point's 1-element bundle)."""

_SCALARS: dict[object, type[np.generic]] = {float: np.float64, int: np.int64,
                                            bool: np.bool_}


def field_names(decl: type) -> tuple[str, ...]:
    """The fields of a NamedTuple or dataclass class, in order."""
    if dataclasses.is_dataclass(decl):
        return tuple(f.name for f in dataclasses.fields(decl))
    names = getattr(decl, "_fields", None)
    if names is None:
        raise TypeError(f"{decl!r} is neither a NamedTuple nor a dataclass")
    return tuple(names)


def record_fields(decl: type, skip: tuple[str, ...] = ()) -> list[tuple[str, type[np.generic]]]:
    """The (name, numpy scalar type) of each field of a NamedTuple or dataclass class, in
    order (less those in ``skip``): ``float`` -> float64, ``int`` -> int64, ``bool`` -> bool_
    (the only annotations accepted); to compose into a larger record."""
    hints = typing.get_type_hints(decl)
    out = []
    for name in (n for n in field_names(decl) if n not in skip):
        scalar = _SCALARS.get(hints[name])
        if scalar is None:
            raise TypeError(f"{decl.__name__}.{name}: {hints[name]!r} is not float, int or bool")
        out.append((name, scalar))
    return out


def record_dtype(decl: type) -> np.dtype[Any]:
    """The aligned record dtype of a NamedTuple or dataclass class (:func:`record_fields`)."""
    return np.dtype(record_fields(decl), align=True)


def record_values(obj: Any) -> tuple[Any, ...]:
    """A NamedTuple's or dataclass's values in field order (to assign to a record)."""
    return tuple(getattr(obj, name) for name in field_names(type(obj)))
