"""The controller's per-step maths compiled with numba: the only copy of every step equation.

This module is the interface (it re-exports the other three): the array layouts are in
``_layout.py``, the shared parts in ``_shared.py``, the attitude laws in
``_attitude_core.py``; here are the paper's laws, the dispatch and the facade's step.

Everything the controller computes at each control step lives in these four modules as
``@njit(cache=True)`` functions (no fastmath: IEEE arithmetic, bit-identical to the
plain-Python laws this replaced):
the shared parts (radar validity and hold, the NDO of Eq. 15 / 20, backstepping Eq. 12 / 21,
the pitch law Eq. 13, saturation), every law's step (the paper's seven height-through-thrust
laws and the four height-through-attitude laws with their command filter, airspeed loop and
TECS), the sea estimator, the height modes and the facade's dispatch. The Python classes
(:class:`autopilot.control.Controller`, the :class:`~autopilot.laws.base.Law` subclasses)
only pack the configuration into ``g`` and read the results from ``out``.

Entry point, callable from Python and from other njit code (a whole-flight compiled runner)::

    control_step(g, st, t_s, h_m, hdot_m_s, v_m_s, gamma_rad, theta_rad, q_rad_s, h_cal_m,
                 h_d_m, hdot_d_m_s, hddot_d_m_s2, dt_s, out) -> None

- ``g`` (float64[N_G], read only): the configuration, slots ``G_*``. Packed in Python when
  a parameter changes (``Controller._configure``: the facade writes the shared slots, the
  law class's ``configure`` its own gains); slots a law does not read are NaN.
- ``st`` (float64[N_ST], mutated): all state, slots ``S_*`` (per-law blocks for the laws that
  keep state, so a law switched away from and back resumes where it was, as before).
  :func:`control_state` makes a fresh one, :func:`control_reset` forgets everything but the
  radar counters (``Controller.reset``), :func:`control_enter` applies a configuration's
  entry rules (a law selected for the first time starts from its reset; entering mode mean or
  clearance restarts the sea estimator): call it after every re-pack of ``g``.
- ``out`` (float64[N_OUT], written): ``O_THRUST``, ``O_ELEVATOR`` (the saturated command),
  then every :class:`~autopilot.laws.base.Debug` field in order (``O_H_D`` ...
  ``O_HS_EST``; booleans as 0/1), ``O_N_EXTRA`` and ``O_EXTRA`` .. ``O_EXTRA + 7`` (the law's
  ``Debug.extra``).
- ``h_cal_m`` NaN: no inertial height (a step in mode mean/clearance is flown as follow).

Compile cache: numba keys a cached function on its own file only, yet the compiled code
here has ``seaskim/_kernels.py``'s (``channels``, ``lift_drag``) linked in, so this module
declares that dependency (``seaskim._jit.cache_depends_on``): a change there makes the
cache stale.

Adding a law now: its class (``autopilot/laws/<name>.py``: name, number, summary, params,
debug_fields and a ``configure`` that writes its gains into ``g``), its ``G_*`` slots (and
``S_*`` slots if it keeps state, reset in :func:`law_reset`) here, and a branch for its
number in :func:`thrust_law_step` (the paper's structure: write only the thrust) or
:func:`attitude_law_step` (height through pitch: write the pitch demand, and a thrust if not
the airspeed loop), or a step function of its own called from :func:`law_step`. Add its
number to :data:`LAW_NUMBERS` (the registry refuses a law without a branch).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.laws import _attitude_core, _layout, _shared
from autopilot.laws._attitude_core import *  # noqa: F403 (re-exported: the interface)
from autopilot.laws._layout import *  # noqa: F403 (re-exported: the slot names)
from autopilot.laws._shared import *  # noqa: F403 (re-exported: the shared parts)
from autopilot.laws._shared import _NAN, _k, _radar_store, _write_debug
from seaskim import _kernels
from seaskim._jit import cache_depends_on
from seaskim._kernels import channels

DEPENDENCIES: tuple[str, ...] = (__file__, _layout.__file__, _shared.__file__,
                                 _attitude_core.__file__, _kernels.__file__)
"""The source files compiled into :func:`control_step` (a compiled caller's cache depends on
them: ``seaskim._jit.cache_depends_on``)."""
cache_depends_on(*DEPENDENCIES)


# ---- the paper's structure: height through thrust, pitch by Eq. 13 to the trim pitch -----
@njit(cache=True)
def thrust_law_step(g: np.ndarray, st: np.ndarray, law: int, h: float, hdot: float, v: float,
                    gamma: float, theta: float, q: float, valid: bool, h_d: float,
                    hdot_d: float, hddot_d: float, dt_s: float, out: np.ndarray) -> None:
    """One step of a paper law (ndoab, ldo, bs, smc, ndi, eso, pid).

    The height channel of Eq. 9 with the guard of spec section 4 (|g_hT| m >= sin(PITCH_MIN),
    sign kept; ``singular``), e_h = h_d - h, e_2u = hdot - hdot_d - alpha1 e_h,
    edot = hdot_d - hdot; for ndoab/ldo/smc the shared NDO's d_hat (Eq. 15; gain Eq. 20, or
    L0 for ldo) advanced with the thrust actually applied; the law's thrust; saturation;
    Eq. 13 to the trim pitch; V = (e_h^2 + e_2u^2) / 2 (Eq. 22 without the d~ term).
    """
    k = _k(g)
    f_h, g_h, f_th, g_th = channels(v, gamma, theta, q, k)
    mass, sin_min = g[G_MASS], g[G_SIN_MIN]
    singular = abs(g_h) * mass < sin_min
    if singular:
        g_h = math.copysign(sin_min / mass, g_h if g_h != 0.0 else 1.0)
    a1 = g[G_A1]
    e_h = h_d - h
    e_2u = hdot - hdot_d - a1 * e_h
    edot = hdot_d - hdot
    lo, hi = g[G_THR_MIN], g[G_THR_MAX]
    if law == LAW_NDOAB or law == LAW_LDO or law == LAW_SMC:  # Eq. 15 on height, x2 = hdot
        l0 = g[G_L0]
        gain = l0 if law == LAW_LDO else ndo_gain(l0, g[G_KH], g[G_KHD], e_h, hdot)
        d_hat = ndo_estimate(st, gain, hdot)
        if law == LAW_SMC:
            lam, phi = g[G_SMC_LAM], g[G_SMC_PHI]
            surf = edot + lam * e_h
            switch = math.tanh(surf / phi) if phi > 0.0 else math.copysign(1.0, surf)
            thrust = (hddot_d - f_h - d_hat + lam * edot + g[G_SMC_K] * switch
                      + g[G_SMC_KS] * surf) / g_h
        else:  # Eq. 21
            thrust = backstepping_u(f_h, g_h, e_h, e_2u, hddot_d, d_hat, a1, g[G_A3])
        thrust_cmd = sat_thrust(thrust, lo, hi)
        ndo_advance(st, gain, hdot, f_h, g_h, thrust_cmd, dt_s)  # with the applied thrust
    else:
        d_hat = 0.0
        gain = 0.0
        if law == LAW_BS:  # Eq. 12 with d = 0
            thrust = backstepping_u(f_h, g_h, e_h, e_2u, hddot_d, 0.0, a1, g[G_A3])
        elif law == LAW_PID:  # around the trim thrust, scaled by m / sin(theta_trim)
            imax = g[G_PID_IMAX]
            integral = clip(st[S_PID_I] + e_h * dt_s, -imax, imax)
            st[S_PID_I] = integral
            lever = math.sin(g[G_THETA_D]) / mass
            thrust = g[G_THRUST_TRIM] + (g[G_PID_KP] * e_h + g[G_PID_KI] * integral
                                         + g[G_PID_KD] * edot) / lever
        elif law == LAW_NDI:  # linear desired dynamics
            thrust = (hddot_d - f_h + g[G_NDI_KD] * edot + g[G_NDI_KP] * e_h) / g_h
        elif law == LAW_ESO:  # backstepping with the ESO's x3hat (paper Sec. 6)
            if st[S_ESO_ON] == 0.0:
                st[S_ESO_X1] = h
                st[S_ESO_X2] = hdot
                st[S_ESO_X3] = 0.0
                st[S_ESO_ON] = 1.0
            d_hat = st[S_ESO_X3]
            thrust = backstepping_u(f_h, g_h, e_h, e_2u, hddot_d, d_hat, a1, g[G_A3])
        else:
            thrust = _NAN
        thrust_cmd = sat_thrust(thrust, lo, hi)
        if law == LAW_ESO:  # advanced with the applied thrust
            x1, x2, x3 = st[S_ESO_X1], st[S_ESO_X2], st[S_ESO_X3]
            err = h - x1
            st[S_ESO_X1] = x1 + dt_s * (x2 + g[G_ESO_B1] * math.copysign(math.sqrt(abs(err)),
                                                                          err))
            st[S_ESO_X2] = x2 + dt_s * (x3 + f_h + g_h * thrust_cmd + g[G_ESO_B2] * err)
            st[S_ESO_X3] = x3 + dt_s * (g[G_ESO_B3] * err)
    theta_d = g[G_THETA_D]
    elevator, e_th, e_2d = pitch_law(f_th, g_th, theta_d, theta, q, g[G_A2], g[G_A4], 0.0, 0.0)
    lyap = 0.5 * (e_h * e_h + e_2u * e_2u)
    out[O_THRUST] = thrust_cmd
    out[O_ELEVATOR] = sat_elevator(elevator, g[G_ELEV_MAX])
    _write_debug(out, h_d, hdot_d, theta_d, e_h, e_2u, e_th, e_2d, d_hat, gain, lyap, thrust,
                 elevator, singular, valid)
    out[O_N_EXTRA] = 0.0


@njit(cache=True)
def law_step(g: np.ndarray, st: np.ndarray, h: float, hdot: float, v: float, gamma: float,
             theta: float, q: float, valid: bool, h_d: float, hdot_d: float, hddot_d: float,
             dt_s: float, out: np.ndarray) -> None:
    """The selected law (``g[G_LAW]``) on the held radar values: the dispatch."""
    law = int(g[G_LAW])
    if law >= LAW_NDOAB_LIFT:
        attitude_law_step(g, st, law, h, hdot, v, gamma, theta, q, valid, h_d, hdot_d, hddot_d,
                          dt_s, out)
    else:
        thrust_law_step(g, st, law, h, hdot, v, gamma, theta, q, valid, h_d, hdot_d, hddot_d,
                        dt_s, out)


# ---- the facade's step ---------------------------------------------------------------------
@njit("void(float64[::1], float64[::1], float64, float64, float64, float64, float64, float64,"
      " float64, float64, float64, float64, float64, float64, float64[::1])", cache=True)
def control_step(g: np.ndarray, st: np.ndarray, t_s: float, h_m: float, hdot_m_s: float,
                 v_m_s: float, gamma_rad: float, theta_rad: float, q_rad_s: float,
                 h_cal_m: float, h_d_m: float, hdot_d_m_s: float, hddot_d_m_s2: float,
                 dt_s: float, out: np.ndarray) -> None:
    """One control step (see module doc): the command for the next ``dt_s`` seconds and the
    debug record into ``out``.

    The one radar validity rule (h and hdot finite), the hold of a frame without a valid
    sample, the height mode and the selected law. In mode mean or clearance (with a finite
    inertial height ``h_cal_m``; without one the step is flown in follow mode) the law
    tracks the height above the estimated mean surface, h_cal - eta_mean (rate
    V sin(gamma) - eta_mean'), and in clearance mode h_d = max(h_cmd, H_MIN + HGT_CLR_K
    Hs_est) (held: its rates are those of h_cmd or 0); realistic-sea-skimming section 5.
    """
    valid = math.isfinite(h_m) and math.isfinite(hdot_m_s)
    mode = int(g[G_MODE])
    if mode != 0 and math.isfinite(h_cal_m):
        if valid:
            _radar_store(st, t_s, h_m, hdot_m_s)
            sea_update(st, S_SEA_N, h_cal_m, h_m, dt_s, g[G_MEAN_TAU], g[G_VAR_TAU])
        else:
            radar_hold(st, t_s, h_d_m, hdot_d_m_s)  # counted; the estimate is held
        eta_mean_est, hs_est = st[S_SEA_ETA_MEAN], st[S_SEA_HS]
        eta_mean = eta_mean_est if math.isfinite(eta_mean_est) else 0.0
        h_mean = h_cal_m - eta_mean
        hdot_mean = v_m_s * math.sin(gamma_rad) - st[S_SEA_RATE]
        if mode == 2:
            floor = g[G_H_MIN] + g[G_CLR_K] * (hs_est if math.isfinite(hs_est) else 0.0)
            if floor > h_d_m:
                h_d_m, hdot_d_m_s, hddot_d_m_s2 = floor, 0.0, 0.0
        law_step(g, st, h_mean, hdot_mean, v_m_s, gamma_rad, theta_rad, q_rad_s, valid, h_d_m,
                 hdot_d_m_s, hddot_d_m_s2, dt_s, out)
        out[O_HEIGHT_MODE] = mode
        out[O_ETA_EST] = st[S_SEA_ETA]
        out[O_ETA_MEAN] = eta_mean_est
        out[O_HS_EST] = hs_est
        return
    if valid:
        _radar_store(st, t_s, h_m, hdot_m_s)
        h, hdot = h_m, hdot_m_s
    else:
        h, hdot = radar_hold(st, t_s, h_d_m, hdot_d_m_s)
    law_step(g, st, h, hdot, v_m_s, gamma_rad, theta_rad, q_rad_s, valid, h_d_m, hdot_d_m_s,
             hddot_d_m_s2, dt_s, out)
    out[O_HEIGHT_MODE] = 0.0
    out[O_ETA_EST] = _NAN
    out[O_ETA_MEAN] = _NAN
    out[O_HS_EST] = _NAN
