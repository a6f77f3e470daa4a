"""Control laws as plug-ins: the registry.

A law is one module: a :class:`~autopilot.laws.base.Law` subclass that declares its name,
parameter rows, state and debug values and names its compiled step, registered with
:func:`register` (docs/adding-a-law.md). The registry finds them in this package (every
module not starting with ``_``) and in installed packages through the entry-point group
``seaskim.laws`` (an entry point names a module; importing it registers its laws), so nobody
forks seaskim to fly a law of their own. ``autopilot/laws/_core.py`` composes the compiled
controller's records and its dispatch from what is registered here.

Refused, with a :class:`LawError` naming the law: a taken name or number, CTRL_TYPE numbers
that leave a gap, a step that is not a compiled (numba) function, too many debug values,
a parameter group declared by two laws, a row read but declared nowhere, a state name that
clashes with the shared state.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import pkgutil
from collections.abc import Mapping
from types import MappingProxyType
from typing import TYPE_CHECKING, TypeVar

if TYPE_CHECKING:
    from autopilot.laws.base import Law
    from autopilot.paramdef import Param

ENTRY_POINT_GROUP = "seaskim.laws"
"""The entry-point group of installed packages' laws (each entry point names a module)."""
N_EXTRA_MAX = 8
"""At most this many debug values a law (``out.extra``)."""


class LawError(ValueError):
    """A law the registry refuses (the message names it and says why)."""


_L = TypeVar("_L", bound="type[Law]")
_REGISTRY: dict[str, type[Law]] = {}


def register(cls: _L) -> _L:
    """Class decorator: make a law selectable by its ``name``."""
    if cls.name in _REGISTRY and _REGISTRY[cls.name] is not cls:
        raise LawError(f"two control laws are named {cls.name!r}")
    _REGISTRY[cls.name] = cls
    return cls


def _load_plugins() -> None:
    for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        try:
            importlib.import_module(ep.value.split(":")[0])
        except LawError:
            raise
        except Exception as e:  # a broken plug-in: say which, do not hide it
            raise LawError(f"the law module {ep.value!r} (entry point {ep.name!r} of "
                           f"{getattr(ep.dist, 'name', '?')}) failed to import: "
                           f"{type(e).__name__}: {e}") from e


def _numbered(classes: list[type[Law]]) -> list[type[Law]]:
    """Give the laws without a ``number`` the next free ones (in name order); check them."""
    taken: dict[int, str] = {}
    for cls in classes:
        if cls.number is not None:
            if cls.number in taken:
                raise LawError(f"laws {taken[cls.number]!r} and {cls.name!r} both declare "
                               f"CTRL_TYPE {cls.number}")
            taken[cls.number] = cls.name
    free = (n for n in range(10_000) if n not in taken)
    for cls in sorted((c for c in classes if c.number is None), key=lambda c: c.name):
        cls.number = next(free)
    ordered = sorted(classes, key=lambda c: c.number or 0)
    numbers = [c.number for c in ordered]
    if numbers != list(range(len(ordered))):
        raise LawError(f"CTRL_TYPE numbers must run 0..{len(ordered) - 1} without a gap, got "
                       f"{numbers} ({', '.join(c.name for c in ordered)})")
    return ordered


def _check(ordered: list[type[Law]]) -> None:
    from autopilot.laws import layout
    from autopilot.laws._shared import SHARED_STATE
    from autopilot.laws.base import SHARED_PARAMS
    shared_state = {name for name, _ in SHARED_STATE} | {
        "invalid_frames", "no_sample_frames", "mode_prev", "created"}
    owner: dict[str, str] = {layout.gain_field(r)[0]: "the shared rows" for r in SHARED_PARAMS}
    declared = {r.name: r for r in SHARED_PARAMS}
    keys: dict[str, str] = {}
    for cls in ordered:
        where = f"law {cls.name!r} ({cls.__module__})"
        if not hasattr(cls.step, "py_func"):
            raise LawError(f"{where}: its step must be an @njit(cache=True) function, "
                           f"got {cls.step!r}")
        if len(cls.debug_fields) > N_EXTRA_MAX:
            raise LawError(f"{where}: at most {N_EXTRA_MAX} debug fields, got "
                           f"{len(cls.debug_fields)}")
        key = cls.key()
        if key in keys or key in shared_state:
            raise LawError(f"{where}: its state name {key!r} is taken by "
                           f"{keys.get(key, 'the shared state')}")
        keys[key] = cls.name
        try:
            layout.state_dtype(cls.state)
        except (layout.LayoutError, TypeError) as e:
            raise LawError(f"{where}: bad state declaration: {e}") from None
        for row in cls.params:
            group = layout.gain_field(row)[0]
            if owner.setdefault(group, cls.name) != cls.name:
                raise LawError(f"{where}: its parameter {row.name} is in the group "
                               f"{group!r} of {owner[group]}; a law's parameters need a "
                               "prefix of their own")
            if row.name in declared and declared[row.name] != row:
                raise LawError(f"{where}: parameter {row.name} is declared differently "
                               "by another law")
            declared[row.name] = row
    for cls in ordered:
        missing = [r.name for r in cls.reads if r.name not in declared]
        if missing:
            raise LawError(f"law {cls.name!r} ({cls.__module__}) reads {missing}, which no "
                           "registered law declares")


def _discover() -> Mapping[str, type[Law]]:
    for info in pkgutil.iter_modules(__path__):
        if info.name not in ("base", "kit", "layout") and not info.name.startswith("_"):
            importlib.import_module(f"{__name__}.{info.name}")
    _load_plugins()
    ordered = _numbered(list(_REGISTRY.values()))
    _check(ordered)
    return MappingProxyType({c.name: c for c in ordered})


LAWS: Mapping[str, type[Law]] = _discover()
"""Every registered law by name, in CTRL_TYPE order."""


def law_params() -> tuple[Param, ...]:
    """The laws' own parameter rows, in CTRL_TYPE order, each once (autopilot.params
    collects them)."""
    return tuple(dict.fromkeys(p for cls in LAWS.values() for p in cls.params))


__all__ = ["ENTRY_POINT_GROUP", "LAWS", "N_EXTRA_MAX", "LawError", "law_params", "register"]
