"""Everything a law module needs, in one import (docs/adding-a-law.md).

    from autopilot.laws.kit import AttitudeLaw, Param, njit, register, ...

- the interface and the families: :class:`Law`, :class:`ThrustLaw` (the paper's structure:
  height through thrust, pitch by Eq. 13 to the trim pitch), :class:`AttitudeLaw` (height
  through attitude, speed through thrust); :func:`register`; :class:`Param`;
- the families' compiled frames: :func:`thrust_frame`, :func:`thrust_applied`,
  :func:`thrust_finish`; :func:`attitude_frame`, :func:`speed_hold`,
  :func:`envelope_pitch`, :func:`alpha_for_lift`, :func:`attitude_finish`;
- the shared compiled formulas: :func:`backstepping_u` (Eq. 12 / 21), :func:`ndo_gain`
  (Eq. 20), :func:`ndo_estimate` and :func:`ndo_advance` (Eq. 15, on ``s.ndo``),
  :func:`pitch_law` (Eq. 13), :func:`clip`, :func:`sat_thrust`, :func:`sat_elevator`;
- the rows the families read: :data:`SHARED_PARAMS` (``c.bs``, ``c.ndo``),
  :data:`ATTITUDE_PARAMS` (``c.att``, ``c.spd``); :func:`njit` (numba's, to compile a step
  with ``cache=True``, its cache stamped with the kit's files) and ``Rec`` (the type hint of
  a record).
"""

from __future__ import annotations

from typing import Any

import numba

from autopilot.laws import _attitude, _shared, _thrust, register
from autopilot.laws._attitude import (
    ATTITUDE_PARAMS,
    AttitudeLaw,
    alpha_for_lift,
    attitude_finish,
    attitude_frame,
    envelope_pitch,
    speed_hold,
)
from autopilot.laws._shared import (
    Rec,
    backstepping_u,
    clip,
    ndo_advance,
    ndo_estimate,
    ndo_gain,
    pitch_law,
    sat_elevator,
    sat_thrust,
)
from autopilot.laws._thrust import thrust_applied, thrust_finish, thrust_frame
from autopilot.laws.base import SHARED_PARAMS, Law, ThrustLaw
from autopilot.paramdef import Param
from seaskim import _kernels
from seaskim._jit import cache_depends_on

FAMILY_FILES: tuple[str, ...] = (_attitude.__file__, _shared.__file__, _thrust.__file__,
                                 _kernels.__file__)
"""The source files whose compiled functions a law's step links in (the families' frames,
the shared formulas, the airframe kernels)."""


def njit(*args: Any, **kwargs: Any) -> Any:
    """numba's ``njit``; with ``cache=True`` the decorated function's module's cached
    functions also go stale when one of :data:`FAMILY_FILES` changes (numba stamps a cached
    function with its own file only, though it has the kit's compiled callees built in: an
    edit of, say, ``speed_hold`` would otherwise leave every law's cached step flying the old
    one; ``seaskim._jit.cache_depends_on``)."""
    if not kwargs.get("cache"):
        return numba.njit(*args, **kwargs)

    def decorate(func: Any) -> Any:
        cache_depends_on(func.__code__.co_filename, *FAMILY_FILES)
        return numba.njit(*args, **kwargs)(func)

    return decorate

__all__ = ["ATTITUDE_PARAMS", "SHARED_PARAMS", "AttitudeLaw", "Law", "Param", "Rec",
           "ThrustLaw", "alpha_for_lift", "attitude_finish", "attitude_frame",
           "backstepping_u", "clip", "envelope_pitch", "ndo_advance", "ndo_estimate",
           "ndo_gain", "njit", "pitch_law", "register", "sat_elevator", "sat_thrust",
           "speed_hold", "thrust_applied", "thrust_finish", "thrust_frame"]
