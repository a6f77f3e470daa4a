"""The controller's shared per-step parts, compiled: saturation, the NDO of Eq. 15 / 20,
backstepping, the pitch law of Eq. 13, the radar hold and the sea estimator, and the shared
state's declaration (:data:`SHARED_STATE`).

Every function works on named records (``autopilot.laws.layout``): ``c`` the configuration,
``s`` the state, ``x`` the step's inputs as the law flies them, ``out`` the command and debug
record (``autopilot/laws/_core.py`` composes them). No fastmath: IEEE arithmetic, the same
operations in the same order as the slot-array code this replaced (bit-identical traces).
"""

from __future__ import annotations

import math

from numba import njit

from autopilot.laws._failsafe import FAILSAFE_STATE
from autopilot.laws.layout import StateDecl
from seaskim import _kernels
from seaskim._jit import cache_depends_on
from seaskim.layout import Record

cache_depends_on(__file__, _kernels.__file__)

_NAN = math.nan
_COS_MIN = 0.1  # lever_cos: |alpha| < 84 deg
_V_MIN = 1.0  # m/s: guard of TECS's 1 / V

Rec = Record
"""A numba record (``rec.field`` in compiled code; ``seaskim.layout.Record``)."""

RADAR_STATE: StateDecl = (("t_s", _NAN), ("h_m", _NAN), ("hdot_m_s", _NAN), ("has", False))
"""The last valid radar sample (``has``: one was seen since the last reset)."""
NDO_STATE: StateDecl = (("z", 0.0), ("on", False))
"""The NDO of Eq. 15 (one per controller, shared by the laws that use it): z, started."""
SEA_STATE: StateDecl = (("n", 0.0), ("mean_m", 0.0), ("var_m2", 0.0), ("eta_m", _NAN),
                        ("eta_mean_m", _NAN), ("rate_m_s", 0.0), ("hs_m", _NAN))
"""The sea estimator (autopilot/sea_estimator.py): samples, mean, variance, then its last
estimate (eta, mean surface, the mean's rate, Hs)."""
SHARED_STATE: StateDecl = (("radar", RADAR_STATE), ("ndo", NDO_STATE), ("sea", SEA_STATE),
                           ("fs", FAILSAFE_STATE))
"""The state every law may read (a reset restores these values)."""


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
def fmax(a: float, b: float) -> float:
    """Python's max(a, b) (b only if b > a: the same answer with NaN)."""
    return b if b > a else a


@njit(cache=True)
def fmin(a: float, b: float) -> float:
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
def airframe(c: Rec) -> tuple[float, float, float, float, float, float, float, float, float,
                              float, float, float]:
    """The airframe constants tuple of seaskim._kernels (its docstring gives the order)."""
    k = c.k
    return (k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8], k[9], k[10], k[11])


@njit(cache=True)
def write_out(c: Rec, x: Rec, out: Rec, thrust_n: float, applied_n: float, elevator_rad: float,
              theta_d_rad: float, e_h: float, e_2u: float, e_th: float, e_2d: float,
              d_hat: float, gain: float, lyap: float) -> None:
    """The command (the applied thrust, the elevator saturated) and the debug record's
    shared fields (the caller sets ``singular`` and the law's ``extra``)."""
    out.thrust_n = applied_n
    out.elevator_rad = sat_elevator(elevator_rad, c.elev_max_rad)
    out.h_d_m = x.h_d_m
    out.hdot_d_m_s = x.hdot_d_m_s
    out.theta_d_rad = theta_d_rad
    out.e_h_m = e_h
    out.e_2u_m_s = e_2u
    out.e_th_rad = e_th
    out.e_2d_rad_s = e_2d
    out.d_hat_m_s2 = d_hat
    out.ndo_gain = gain
    out.lyap_ctrl = lyap
    out.thrust_unsat_n = thrust_n
    out.elevator_unsat_rad = elevator_rad
    out.radar_valid = x.valid


# ---- shared state: radar hold, NDO, sea estimator ---------------------------------------
@njit(cache=True)
def radar_hold(s: Rec, t_s: float, h_d_m: float, hdot_d_m_s: float) -> tuple[float, float]:
    """(h, hdot) for a frame without a valid sample (counted; spec section 3, issue 12).

    The last valid sample extrapolated at its rate, h0 + hdot0 (t - t0); before any valid
    sample (at start or after a reset) the reference itself (zero errors: the law gives its
    feed-forward command until the radar answers).
    """
    s.invalid_frames += 1
    r = s.radar
    if not r.has:
        s.no_sample_frames += 1
        return h_d_m, hdot_d_m_s
    hd0 = r.hdot_m_s
    return r.h_m + hd0 * (t_s - r.t_s), hd0


@njit(cache=True)
def radar_store(r: Rec, t_s: float, h_m: float, hdot_m_s: float) -> None:
    """Keep a valid sample (the radar record of :data:`RADAR_STATE`)."""
    r.t_s = t_s
    r.h_m = h_m
    r.hdot_m_s = hdot_m_s
    r.has = True


@njit(cache=True)
def ndo_estimate(ndo: Rec, gain: float, x2: float) -> float:
    """d_hat = z + L x2 (Eq. 15); a new observer starts at z = -L x2, so d_hat(0) = 0."""
    if not ndo.on:
        ndo.z = -gain * x2
        ndo.on = True
    return ndo.z + gain * x2


@njit(cache=True)
def ndo_advance(ndo: Rec, gain: float, x2: float, f: float, g: float, u: float,
                dt_s: float) -> None:
    """One Euler step of Eq. 15 with the input U actually applied (a started observer)."""
    if ndo.on:
        z = ndo.z
        ndo.z = z + dt_s * ndo_z_rate(z, gain, x2, f, g, u)


@njit(cache=True)
def sea_update(sea: Rec, h_cal_m: float, h_m: float, dt_s: float, mean_tau_s: float,
               var_tau_s: float) -> None:
    """One radar/INS pair (both finite) into the sea estimator ``sea`` (:data:`SEA_STATE`;
    autopilot/sea_estimator.py explains it): eta = h_cal - h, the expanding-then-exponential
    means of eta (window mean_tau_s) and of its squared deviation (var_tau_s), the mean's rate
    and Hs = 4 sqrt(var)."""
    eta = h_cal_m - h_m
    sea.n += 1.0
    n = sea.n
    w_mean = fmax(dt_s / mean_tau_s, 1.0 / n)
    w_var = fmax(dt_s / var_tau_s, 1.0 / n)
    mean = sea.mean_m
    dev = eta - mean
    mean += w_mean * dev
    sea.mean_m = mean
    dev_new = eta - mean
    var = sea.var_m2
    var += w_var * (dev_new * dev_new - var)
    sea.var_m2 = var
    sea.eta_m = eta
    sea.eta_mean_m = mean
    sea.rate_m_s = (eta - mean) * w_mean / dt_s if dt_s > 0.0 else 0.0
    sea.hs_m = 4.0 * math.sqrt(var)
