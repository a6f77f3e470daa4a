"""The controller's shared per-step parts, compiled (``autopilot/laws/_core.py`` is the
interface): saturation, the NDO of Eq. 15 / 20, backstepping, the pitch law of Eq. 13, the
radar hold, the sea estimator, the reset and entry rules, the debug record."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from autopilot.laws import _layout
from autopilot.laws._layout import *  # noqa: F403 (the slot names)
from seaskim import _kernels
from seaskim._jit import cache_depends_on

cache_depends_on(__file__, _kernels.__file__, _layout.__file__)

_NAN = math.nan
_COS_MIN = 0.1  # lever_cos: |alpha| < 84 deg
_V_MIN = 1.0  # m/s: guard of TECS's 1 / V


# ---- shared formulas -----------------------------------------------------------------------
@njit(cache=True)
def clip(x: float, lo: float, hi: float) -> float:
    """x limited to [lo, hi] (NaN passes through)."""
    return lo if x < lo else hi if x > hi else x


@njit(cache=True)
def sat_thrust(x: float, lo: float, hi: float) -> float:
    """The thrust command within [THR_MIN, THR_MAX] (N); a non-finite one becomes THR_MIN."""
    return (lo if x < lo else hi if x > hi else x) if math.isfinite(x) else lo


@njit(cache=True)
def sat_elevator(x: float, hi: float) -> float:
    """The elevator command within +-ELEV_MAX (rad); a non-finite one becomes 0."""
    return (-hi if x < -hi else hi if x > hi else x) if math.isfinite(x) else 0.0


@njit(cache=True)
def _max(a: float, b: float) -> float:
    """Python's max(a, b) (b only if b > a: the same answer with NaN)."""
    return b if b > a else a


@njit(cache=True)
def _min(a: float, b: float) -> float:
    """Python's min(a, b) (b only if b < a)."""
    return b if b < a else a


@njit(cache=True)
def ndo_gain(l0: float, kh: float, khd: float, e_h_m: float, hdot_m_s: float) -> float:
    """Quasi-adaptive NDO gain L = L0 / ((1 + Kh |e_h|)(1 + Khd |hdot|)), Eq. 20."""
    return l0 / ((1.0 + kh * abs(e_h_m)) * (1.0 + khd * abs(hdot_m_s)))


@njit(cache=True)
def ndo_z_rate(z: float, gain: float, x2: float, f: float, g: float, u: float) -> float:
    """NDO internal-state rate, Eq. 15: zdot = -L z - L (L x2 + f) - L g U."""
    return -gain * z - gain * (gain * x2 + f) - gain * g * u


@njit(cache=True)
def backstepping_u(f: float, g: float, e1: float, e2: float, xddot_d: float, d_hat: float,
                   k1: float, k2: float) -> float:
    """Backstepping law, Eq. 12/13/21.

    U = [-F + X1d_ddot - d_hat - K1 (K1 e1 + e2) + e1 - K2 e2] / G
    """
    return (-f + xddot_d - d_hat - k1 * (k1 * e1 + e2) + e1 - k2 * e2) / g


@njit(cache=True)
def pitch_law(f_th: float, g_th: float, theta_d: float, theta: float, q: float, a2: float,
              a4: float, thetadot_d: float, thetaddot_d: float) -> tuple[float, float, float]:
    """Eq. 13: elevator (rad, unsaturated) tracking theta_d, with e_th and e_2d.

    e_th = theta_d - theta, e_2d = q - thetadot_d - alpha2 e_th, elevator from
    :func:`backstepping_u` on the pitch channel (no disturbance estimate). NaN when the model
    has no pitch authority (V = 0 or qbar underflow: g_the = 0).
    """
    e_th = theta_d - theta
    e_2d = q - thetadot_d - a2 * e_th
    if g_th == 0.0:
        elevator = _NAN
    else:
        elevator = backstepping_u(f_th, g_th, e_th, e_2d, thetaddot_d, 0.0, a2, a4)
    return elevator, e_th, e_2d


@njit(cache=True)
def _k(g: np.ndarray) -> tuple[float, float, float, float, float, float, float, float, float,
                               float, float, float]:
    """The airframe constants tuple of seaskim._kernels from g."""
    return (g[G_K], g[G_K + 1], g[G_K + 2], g[G_K + 3], g[G_K + 4], g[G_K + 5], g[G_K + 6],
            g[G_K + 7], g[G_K + 8], g[G_K + 9], g[G_K + 10], g[G_K + 11])


# ---- shared state: radar hold, NDO, sea estimator ---------------------------------------
@njit(cache=True)
def radar_hold(st: np.ndarray, t_s: float, h_d_m: float, hdot_d_m_s: float
               ) -> tuple[float, float]:
    """(h, hdot) for a frame without a valid sample (counted; spec section 3, issue 12).

    The last valid sample extrapolated at its rate, h0 + hdot0 (t - t0); before any valid
    sample (at start or after a reset) the reference itself (zero errors: the law gives its
    feed-forward command until the radar answers).
    """
    st[S_INVALID_FRAMES] += 1.0
    if st[S_RADAR_HAS] == 0.0:
        st[S_NO_SAMPLE_FRAMES] += 1.0
        return h_d_m, hdot_d_m_s
    hd0 = st[S_RADAR_HDOT]
    return st[S_RADAR_H] + hd0 * (t_s - st[S_RADAR_T]), hd0


@njit(cache=True)
def _radar_store(st: np.ndarray, t_s: float, h_m: float, hdot_m_s: float) -> None:
    st[S_RADAR_T] = t_s
    st[S_RADAR_H] = h_m
    st[S_RADAR_HDOT] = hdot_m_s
    st[S_RADAR_HAS] = 1.0


@njit(cache=True)
def ndo_estimate(st: np.ndarray, gain: float, x2: float) -> float:
    """d_hat = z + L x2 (Eq. 15); a new observer starts at z = -L x2, so d_hat(0) = 0."""
    if st[S_NDO_ON] == 0.0:
        st[S_NDO_Z] = -gain * x2
        st[S_NDO_ON] = 1.0
    return st[S_NDO_Z] + gain * x2


@njit(cache=True)
def ndo_advance(st: np.ndarray, gain: float, x2: float, f: float, g: float, u: float,
                dt_s: float) -> None:
    """One Euler step of Eq. 15 with the input U actually applied (a started observer)."""
    if st[S_NDO_ON] != 0.0:
        z = st[S_NDO_Z]
        st[S_NDO_Z] = z + dt_s * ndo_z_rate(z, gain, x2, f, g, u)


@njit(cache=True)
def sea_reset(st: np.ndarray, i: int) -> None:
    """Forget the sea estimator whose SEA_N_ST slots start at ``st[i]``."""
    st[i] = 0.0
    st[i + 1] = 0.0
    st[i + 2] = 0.0
    st[i + 3] = _NAN
    st[i + 4] = _NAN
    st[i + 5] = 0.0
    st[i + 6] = _NAN


@njit(cache=True)
def sea_update(st: np.ndarray, i: int, h_cal_m: float, h_m: float, dt_s: float,
               mean_tau_s: float, var_tau_s: float) -> None:
    """One radar/INS pair (both finite) into the sea estimator at ``st[i]``
    (autopilot/sea_estimator.py explains it): eta = h_cal - h, the expanding-then-exponential
    means of eta (window mean_tau_s) and of its squared deviation (var_tau_s), the mean's rate
    and Hs = 4 sqrt(var). The estimate is left in ``st[i + 3 .. i + 6]``."""
    eta = h_cal_m - h_m
    st[i] += 1.0
    n = st[i]
    w_mean = _max(dt_s / mean_tau_s, 1.0 / n)
    w_var = _max(dt_s / var_tau_s, 1.0 / n)
    mean = st[i + 1]
    dev = eta - mean
    mean += w_mean * dev
    st[i + 1] = mean
    dev_new = eta - mean
    var = st[i + 2]
    var += w_var * (dev_new * dev_new - var)
    st[i + 2] = var
    st[i + 3] = eta
    st[i + 4] = mean
    st[i + 5] = (eta - mean) * w_mean / dt_s if dt_s > 0.0 else 0.0
    st[i + 6] = 4.0 * math.sqrt(var)


# ---- reset and entry rules -----------------------------------------------------------------
@njit(cache=True)
def law_reset(st: np.ndarray, law: int) -> None:
    """Forget one law's own state (a lift law also restarts the shared NDO)."""
    if law == LAW_PID:
        st[S_PID_I] = 0.0
    elif law == LAW_ESO:
        st[S_ESO_ON] = 0.0
    elif law >= LAW_NDOAB_LIFT:
        b = S_ATT + N_ATT * (law - LAW_NDOAB_LIFT)
        st[b + A_FILT_ON] = 0.0
        st[b + A_SPD_I] = 0.0
        st[b + A_TPREV_ON] = 0.0
        if law == LAW_NDOAB_LIFT or law == LAW_BS_LIFT:
            st[S_NDO_ON] = 0.0
        elif law == LAW_TECS:
            st[S_TECS_I_THR] = 0.0
            st[S_TECS_I_PITCH] = 0.0
        elif law == LAW_PID_LIFT:
            st[S_PIDL_I] = 0.0


@njit(cache=True)
def control_reset(st: np.ndarray) -> None:
    """Forget all internal state (observers, integrators, filters, the last valid radar
    sample, the sea estimate); the radar counters, the laws selected so far and the last
    height mode are kept (``Controller.reset``)."""
    st[S_RADAR_HAS] = 0.0
    st[S_NDO_ON] = 0.0
    sea_reset(st, S_SEA_N)
    for law in LAW_NUMBERS:
        law_reset(st, law)


def control_state() -> np.ndarray:
    """A fresh state array (nothing selected yet, counters at 0)."""
    st = np.zeros(N_ST)
    st[S_RADAR_T] = st[S_RADAR_H] = st[S_RADAR_HDOT] = math.nan
    control_reset(st)
    return st


@njit(cache=True)
def control_enter(g: np.ndarray, st: np.ndarray) -> None:
    """The entry rules of a (re-)configuration ``g``: a law selected for the first time starts
    from its reset; entering mode mean or clearance from follow restarts the sea estimator."""
    law = int(g[G_LAW])
    if st[S_CREATED + law] == 0.0:
        st[S_CREATED + law] = 1.0
        law_reset(st, law)
    mode = g[G_MODE]
    if mode != 0.0 and st[S_MODE_PREV] == 0.0:
        sea_reset(st, S_SEA_N)
    st[S_MODE_PREV] = mode


@njit(cache=True)
def _write_debug(out: np.ndarray, h_d: float, hdot_d: float, theta_d: float, e_h: float,
                 e_2u: float, e_th: float, e_2d: float, d_hat: float, gain: float, lyap: float,
                 thrust: float, elevator: float, singular: bool, valid: bool) -> None:
    out[O_H_D] = h_d
    out[O_HDOT_D] = hdot_d
    out[O_THETA_D] = theta_d
    out[O_E_H] = e_h
    out[O_E_2U] = e_2u
    out[O_E_TH] = e_th
    out[O_E_2D] = e_2d
    out[O_D_HAT] = d_hat
    out[O_NDO_GAIN] = gain
    out[O_LYAP] = lyap
    out[O_THRUST_UNSAT] = thrust
    out[O_ELEVATOR_UNSAT] = elevator
    out[O_SINGULAR] = 1.0 if singular else 0.0
    out[O_RADAR_VALID] = 1.0 if valid else 0.0
