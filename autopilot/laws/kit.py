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
  :data:`ATTITUDE_PARAMS` (``c.att``, ``c.spd``); ``njit`` (numba's, to compile a step with
  ``cache=True``) and ``Rec`` (the type hint of a record).
"""

from __future__ import annotations

from numba import njit

from autopilot.laws import register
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

__all__ = ["ATTITUDE_PARAMS", "SHARED_PARAMS", "AttitudeLaw", "Law", "Param", "Rec",
           "ThrustLaw", "alpha_for_lift", "attitude_finish", "attitude_frame",
           "backstepping_u", "clip", "envelope_pitch", "ndo_advance", "ndo_estimate",
           "ndo_gain", "njit", "pitch_law", "register", "sat_elevator", "sat_thrust",
           "speed_hold", "thrust_applied", "thrust_finish", "thrust_frame"]
