"""What both sides share, with no I/O of its own: the airframe equations, the plant-link wire
contract, the outcome and exit-code tables, the flight modes, the signing-key file, and small
helpers (CLI parsing, link faults, per-frame records, .tlog writing). Imports neither
``autopilot`` nor ``sitl_plant``.

It is also where users start from Python (docs/api.md): ``seaskim.fly``, ``seaskim.sim``,
``seaskim.campaign``, ``seaskim.load`` (:mod:`seaskim.api`) and ``seaskim.gym``, loaded only
when first used: ``import seaskim`` itself imports nothing more.

>>> import seaskim
>>> r = seaskim.fly(controller="ndoab-lift", preset="realistic", sea_state=5, duration=10.0)
>>> r.outcome, r.records.shape[0], "h_m" in r.records
('completed', 1001, True)
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # for type checkers only; at run time __getattr__ loads them
    from seaskim import gym
    from seaskim.api import Flight, campaign, fly, load, sim

__all__ = ["Flight", "campaign", "fly", "gym", "load", "sim"]
_API = ("Flight", "campaign", "fly", "load", "sim")


def __getattr__(name: str) -> Any:
    """The Python API's names, imported on first use (PEP 562)."""
    if name in _API:
        value = getattr(importlib.import_module("seaskim.api"), name)
    elif name == "gym":
        value = importlib.import_module("seaskim.gym")
    else:
        raise AttributeError(f"module 'seaskim' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
