"""Control laws as plug-ins: the registry.

Each module of this package declares one or more :class:`~autopilot.laws.base.Law`
subclasses and registers them with :func:`register`; the modules are found by listing the
package. A law's step is compiled: it is a branch for its number in ``_core`` (all the
per-step maths, ``autopilot/laws/_core.py``; its docstring says how a law is added), and its
class here declares it and packs its gains into the core's configuration array. ``CTRL_TYPE``
is the law's declared ``number``; the numbers must run 0..n-1 without gaps and each must have
a branch in the core (both checked here). ``base`` holds the interface.

    @register
    class Mine(ThrustLaw):          # or AttitudeLaw, or Law
        name, number, summary = "mine", 11, "what it does"
        params = (Param("MINE_K", "1/s", 0.0, 10.0, 1.0, "its gain"),)
        slots = MappingProxyType({"MINE_K": _core.G_MINE_K})   # where configure writes it
        k: float                    # MINE_K (Law.configure sets it too, for inspection)
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Mapping
from types import MappingProxyType
from typing import TYPE_CHECKING, TypeVar

if TYPE_CHECKING:
    from autopilot.laws.base import Law
    from autopilot.paramdef import Param

_L = TypeVar("_L", bound="type[Law]")
_REGISTRY: dict[str, type[Law]] = {}


def register(cls: _L) -> _L:
    """Class decorator: make a law selectable by its ``name`` (CTRL_TYPE = its ``number``)."""
    if cls.name in _REGISTRY and _REGISTRY[cls.name] is not cls:
        raise ValueError(f"two control laws are named {cls.name!r}")
    _REGISTRY[cls.name] = cls
    return cls


def _discover() -> Mapping[str, type[Law]]:
    for info in pkgutil.iter_modules(__path__):
        if info.name != "base" and not info.name.startswith("_"):
            importlib.import_module(f"{__name__}.{info.name}")
    ordered = sorted(_REGISTRY.values(), key=lambda c: c.number)
    numbers = [c.number for c in ordered]
    if numbers != list(range(len(ordered))):
        raise ValueError(f"control-law numbers must be 0..{len(ordered) - 1}, got {numbers}")
    from autopilot.laws import _core

    missing = [c.name for c in ordered if c.number not in _core.LAW_NUMBERS]
    if missing:
        raise ValueError(f"control laws without a step in autopilot.laws._core: {missing}")
    return MappingProxyType({c.name: c for c in ordered})


LAWS: Mapping[str, type[Law]] = _discover()
"""Every registered law by name, in CTRL_TYPE order."""


def law_params() -> tuple[Param, ...]:
    """The laws' own parameter rows, in CTRL_TYPE order (autopilot.params collects them)."""
    return tuple(p for cls in LAWS.values() for p in cls.params)


__all__ = ["LAWS", "law_params", "register"]
