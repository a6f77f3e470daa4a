"""The paper's structure, shared by its seven laws: height through thrust, pitch by Eq. 13 to
the trim pitch (``ThrustLaw``; each law module has its thrust step).

A law's compiled step reads the frame (:func:`thrust_frame`: the height channel of Eq. 9 at
the measured state with the guard of spec section 4, e_h, e_2u, edot), computes its thrust,
saturates it (:func:`thrust_applied`, which an observer advancing on the applied thrust
needs) and ends with :func:`thrust_finish` (Eq. 13 to the trim pitch, the command and the
debug record). Configured with the shared backstepping and NDO rows (BS_A1..A4, NDO_L0, KH,
KHD: ``c.bs``, ``c.ndo``).
"""

from __future__ import annotations

import math
from collections import namedtuple

from numba import njit

from autopilot.laws import _shared
from autopilot.laws._shared import Rec, airframe, pitch_law, sat_thrust, write_out
from seaskim import _kernels
from seaskim._jit import cache_depends_on
from seaskim._kernels import channels

cache_depends_on(__file__, _kernels.__file__, _shared.__file__)

ThrustFrame = namedtuple("ThrustFrame", ("f_h", "g_h", "f_th", "g_th", "singular", "e_h",
                                         "e_2u", "edot"))
"""The height channel (f_h, g_hT, guarded), the pitch channel (f_th, g_the), whether the
guard acted, e_h = h_d - h, e_2u = hdot - hdot_d - alpha1 e_h and edot = hdot_d - hdot."""


@njit(cache=True)
def thrust_frame(c: Rec, x: Rec) -> ThrustFrame:
    """The frame of a paper law's step (module doc): the height channel of Eq. 9 with the
    guard of spec section 4 (|g_hT| m >= sin(PITCH_MIN), sign kept) and the errors."""
    f_h, g_h, f_th, g_th = channels(x.v_m_s, x.gamma_rad, x.theta_rad, x.q_rad_s, airframe(c))
    mass, sin_min = c.mass_kg, c.sin_min
    singular = abs(g_h) * mass < sin_min
    if singular:
        g_h = math.copysign(sin_min / mass, g_h if g_h != 0.0 else 1.0)
    e_h = x.h_d_m - x.h_m
    e_2u = x.hdot_m_s - x.hdot_d_m_s - c.bs.a1 * e_h
    edot = x.hdot_d_m_s - x.hdot_m_s
    return ThrustFrame(f_h, g_h, f_th, g_th, singular, e_h, e_2u, edot)


@njit(cache=True)
def thrust_applied(c: Rec, thrust_n: float) -> float:
    """The thrust command within [THR_MIN, THR_MAX] (N): what the aircraft gets."""
    return sat_thrust(thrust_n, c.thr_min_n, c.thr_max_n)


@njit(cache=True)
def thrust_finish(c: Rec, x: Rec, fr: ThrustFrame, thrust_n: float, applied_n: float,
                  d_hat: float, gain: float, out: Rec) -> None:
    """Eq. 13 to the trim pitch, V = (e_h^2 + e_2u^2) / 2 (Eq. 22 without the d~ term), the
    command and the debug record (no law values of its own)."""
    theta_d = c.theta_d_rad
    elevator, e_th, e_2d = pitch_law(fr.f_th, fr.g_th, theta_d, x.theta_rad, x.q_rad_s,
                                     c.bs.a2, c.bs.a4, 0.0, 0.0)
    write_out(c, x, out, thrust_n, applied_n, elevator, theta_d, fr.e_h, fr.e_2u, e_th, e_2d,
              d_hat, gain, 0.5 * (fr.e_h * fr.e_h + fr.e_2u * fr.e_2u))
    out.singular = fr.singular
    out.n_extra = 0
