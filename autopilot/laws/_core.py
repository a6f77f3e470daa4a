"""The controller's per-step maths compiled with numba: the only copy of every step equation.

Everything the controller computes at each control step lives here as ``@njit(cache=True)``
functions (no fastmath: IEEE arithmetic, bit-identical to the plain-Python laws this replaced):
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

from seaskim import _kernels
from seaskim._jit import cache_depends_on
from seaskim._kernels import channels, lift_drag
from seaskim.airframe import G_M_S2

cache_depends_on(__file__, _kernels.__file__)

# ---- law numbers (CTRL_TYPE, fixed for ever: ground stations store them) -----------------
LAW_NDOAB = 0
LAW_BS = 1
LAW_PID = 2
LAW_SMC = 3
LAW_NDI = 4
LAW_ESO = 5
LAW_LDO = 6
LAW_NDOAB_LIFT = 7
LAW_BS_LIFT = 8
LAW_TECS = 9
LAW_PID_LIFT = 10
LAW_NUMBERS: tuple[int, ...] = tuple(range(11))
"""The CTRL_TYPE numbers :func:`law_step` has a branch for."""

# ---- g: the configuration ------------------------------------------------------------------
G_LAW = 0  # CTRL_TYPE
G_MODE = 1  # HGT_MODE (0 follow, 1 mean, 2 clearance)
G_THETA_D = 2  # trim pitch at CRUISE_SPD (rad)
G_THRUST_TRIM = 3  # trim thrust (N)
G_THR_MIN = 4  # THR_MIN (N)
G_THR_MAX = 5  # THR_MAX (N)
G_ELEV_MAX = 6  # ELEV_MAX (rad)
G_SIN_MIN = 7  # sin(PITCH_MIN_DEG)
G_MASS = 8  # model mass (kg)
G_RHO = 9  # model air density (kg/m^3)
G_AREA = 10  # model wing area (m^2)
G_CL0 = 11
G_CLA = 12  # CL_alpha (1/rad)
G_H_MIN = 13  # H_MIN (m)
G_CLR_K = 14  # HGT_CLR_K
G_MEAN_TAU = 15  # HGT_MEAN_TAU (s)
G_VAR_TAU = 16  # HGT_VAR_TAU (s)
G_K = 17  # 12 slots: AirframeParams.kernel_constants (seaskim/_kernels.py gives the order)
N_K = 12
# shared gains of the paper's laws (ThrustLaw)
G_A1 = 29
G_A3 = 30
G_A2 = 31
G_A4 = 32
G_L0 = 33
G_KH = 34
G_KHD = 35
# the laws' own gains
G_PID_KP = 36
G_PID_KI = 37
G_PID_KD = 38
G_PID_IMAX = 39
G_SMC_LAM = 40
G_SMC_K = 41
G_SMC_KS = 42
G_SMC_PHI = 43
G_NDI_KP = 44
G_NDI_KD = 45
G_ESO_B1 = 46
G_ESO_B2 = 47
G_ESO_B3 = 48
# the attitude laws' shared rows (ATTITUDE_PARAMS) and V0
G_ATT_W = 49
G_ATT_Z = 50
G_ATT_A2 = 51
G_ATT_A4 = 52
G_ATT_AMIN = 53  # rad
G_ATT_AMAX = 54  # rad
G_SPD_KV = 55
G_SPD_KI = 56
G_SPD_IMAX = 57
G_V0 = 58  # CRUISE_SPD (m/s)
G_LIFT_K1 = 59
G_LIFT_K3 = 60
G_LIFT_L0 = 61
G_LIFT_KH = 62
G_LIFT_KHD = 63
G_TECS_TCONST = 64
G_TECS_THR_DAMP = 65
G_TECS_THR_I = 66
G_TECS_PTCH_DAMP = 67
G_TECS_PTCH_I = 68
G_TECS_SPDWGHT = 69
G_TECS_SPD_K = 70
G_TECS_VACC = 71
G_TECS_IMAX = 72
G_PIDL_KP = 73
G_PIDL_KI = 74
G_PIDL_KD = 75
G_PIDL_IMAX = 76
N_G = 77

# ---- st: the state -------------------------------------------------------------------------
S_RADAR_T = 0  # last valid radar sample: t (s), h (m), hdot (m/s)
S_RADAR_H = 1
S_RADAR_HDOT = 2
S_RADAR_HAS = 3  # 1: a valid sample was seen since the last reset
S_INVALID_FRAMES = 4  # frames without a valid sample (never reset)
S_NO_SAMPLE_FRAMES = 5  # of them, flown before any valid sample (never reset)
S_NDO_Z = 6  # the NDO of Eq. 15 (one per controller, shared by the laws that use it)
S_NDO_ON = 7  # 1: started
S_PID_I = 8  # pid: int e_h dt
S_ESO_X1 = 9  # eso: x1hat, x2hat, x3hat, started
S_ESO_X2 = 10
S_ESO_X3 = 11
S_ESO_ON = 12
S_SEA_N = 13  # sea estimator: samples, mean, variance, then its last estimate
S_SEA_MEAN = 14
S_SEA_VAR = 15
S_SEA_ETA = 16
S_SEA_ETA_MEAN = 17
S_SEA_RATE = 18
S_SEA_HS = 19
S_MODE_PREV = 20  # HGT_MODE of the last configuration (never reset)
S_CREATED = 21  # 11 slots: 1 once a law has been selected (never reset)
S_ATT = 32  # 4 blocks of N_ATT slots, one per attitude law (number - LAW_NDOAB_LIFT)
N_ATT = 6
A_FILT_V = 0  # command filter theta_f (rad), theta_f' (rad/s), started
A_FILT_R = 1
A_FILT_ON = 2
A_SPD_I = 3  # airspeed loop int (V0 - V) dt (m)
A_TPREV = 4  # thrust applied over the last step (N), known
A_TPREV_ON = 5
S_TECS_I_THR = 56
S_TECS_I_PITCH = 57
S_PIDL_I = 58
N_ST = 59
SEA_N_ST = 7
"""Slots of one sea estimator (from S_SEA_N: count, mean, var, eta, eta_mean, rate, hs)."""

# ---- out: the command and the debug record ------------------------------------------------
O_THRUST = 0
O_ELEVATOR = 1
O_H_D = 2
O_HDOT_D = 3
O_THETA_D = 4
O_E_H = 5
O_E_2U = 6
O_E_TH = 7
O_E_2D = 8
O_D_HAT = 9
O_NDO_GAIN = 10
O_LYAP = 11
O_THRUST_UNSAT = 12
O_ELEVATOR_UNSAT = 13
O_SINGULAR = 14
O_RADAR_VALID = 15
O_HEIGHT_MODE = 16
O_ETA_EST = 17
O_ETA_MEAN = 18
O_HS_EST = 19
O_N_EXTRA = 20
O_EXTRA = 21
N_EXTRA_MAX = 8
N_OUT = 29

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


# ---- the paper's structure: height through thrust, pitch by Eq. 13 to the trim pitch -----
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


# ---- height through attitude, speed through thrust ---------------------------------------
@njit(cache=True)
def lever_cos(cos_alpha: float) -> float:
    """cos(alpha) for the 1 / cos(alpha) of a thrust law, at least 0.1 (|alpha| < 84 deg)."""
    return cos_alpha if cos_alpha > _COS_MIN else _COS_MIN


@njit(cache=True)
def command_filter(st: np.ndarray, b: int, command: float, w: float, zeta: float,
                   theta: float, q: float, dt_s: float) -> tuple[float, float, float]:
    """Second-order command filter theta_f'' = w^2 (theta_c - theta_f) - 2 zeta w theta_f'
    (state at ``st[b + A_FILT_*]``): semi-implicit Euler at the control period, started at
    the measured pitch and rate; (theta_f, theta_f', theta_f'') of this step."""
    if st[b + A_FILT_ON] == 0.0 or not math.isfinite(st[b + A_FILT_V] + st[b + A_FILT_R]):
        st[b + A_FILT_V] = theta
        st[b + A_FILT_R] = q
        st[b + A_FILT_ON] = 1.0
    value, rate = st[b + A_FILT_V], st[b + A_FILT_R]
    accel = w * w * (command - value) - 2.0 * zeta * w * rate
    rate_new = rate + dt_s * accel
    st[b + A_FILT_R] = rate_new
    st[b + A_FILT_V] = value + dt_s * rate_new
    return value, rate, accel


@njit(cache=True)
def speed_hold(g: np.ndarray, st: np.ndarray, b: int, v: float, gamma: float, cos_alpha: float,
               drag: float, dt_s: float) -> float:
    """The airspeed loop (realistic-sea-skimming section 4 item 5), unsaturated thrust (N):

        T = (m (kV (V0 - V) + kI int(V0 - V) + g sin(gamma)) + D) / cos(alpha)

    the integral (``st[b + A_SPD_I]``) clamped to +-SPD_IMAX and frozen while the thrust is
    saturated in the direction of the error (anti-windup)."""
    m = g[G_MASS]
    err = g[G_V0] - v
    cos_a = lever_cos(cos_alpha)
    base = m * (g[G_SPD_KV] * err + G_M_S2 * math.sin(gamma)) + drag
    thrust = (base + m * g[G_SPD_KI] * st[b + A_SPD_I]) / cos_a
    pushing = ((thrust >= g[G_THR_MAX] and err > 0.0)
               or (thrust <= g[G_THR_MIN] and err < 0.0))
    if not pushing:
        imax = g[G_SPD_IMAX]
        st[b + A_SPD_I] = clip(st[b + A_SPD_I] + err * dt_s, -imax, imax)
    return thrust


@njit(cache=True)
def alpha_for_lift(g: np.ndarray, accel_m_s2: float, v: float, gamma: float) -> float:
    """Lift inverted to attitude (section 4 item 2): the angle of attack (rad) whose lift gives
    the vertical acceleration ``accel_m_s2`` = L cos(gamma) / m at the measured V and gamma,
    alpha_c = sat((m u_c / (qbar S cos(gamma)) - CL0) / CLa) within [ATT_AMIN, ATT_AMAX].
    Without lift authority (qbar S cos(gamma) ~ 0) the upper limit if lift is wanted, else the
    lower one."""
    a_min, a_max = g[G_ATT_AMIN], g[G_ATT_AMAX]
    qs_cos = 0.5 * g[G_RHO] * g[G_AREA] * v * v * math.cos(gamma)
    if qs_cos > 1e-6:
        raw = (g[G_MASS] * accel_m_s2 / qs_cos - g[G_CL0]) / g[G_CLA]
    else:
        raw = a_max if accel_m_s2 > 0.0 else a_min
    return clip(raw, a_min, a_max)


@njit(cache=True)
def attitude_law_step(g: np.ndarray, st: np.ndarray, law: int, h: float, hdot: float,
                      v: float, gamma: float, theta: float, q: float, valid: bool, h_d: float,
                      hdot_d: float, hddot_d: float, dt_s: float, out: np.ndarray) -> None:
    """One step of an attitude law (ndoab-lift, bs-lift, tecs, pid-lift).

    The model at the measured state (lift, drag, pitch channel), the law's pitch demand
    theta_c (kept inside the angle-of-attack envelope around gamma), the command filter,
    Eq. 13 tracking theta_f with its rates, the thrust (airspeed loop, or TECS's), saturation
    and the debug record (theta_d = theta_f; extra: theta_c, theta_f, V0 - V, then the law's
    own values).
    """
    k = _k(g)
    _, _, f_th, g_th = channels(v, gamma, theta, q, k)
    alpha = theta - gamma
    if not math.isfinite(alpha):
        alpha = _NAN
    lift, drag = lift_drag(k[0] * v * v, alpha, k)
    b = S_ATT + N_ATT * (law - LAW_NDOAB_LIFT)
    thrust_prev = st[b + A_TPREV] if st[b + A_TPREV_ON] != 0.0 else g[G_THRUST_TRIM]
    cos_alpha = math.cos(alpha)  # NaN for a non-finite alpha
    mass, v0, a_min, a_max = g[G_MASS], g[G_V0], g[G_ATT_AMIN], g[G_ATT_AMAX]
    d_hat = 0.0
    gain = 0.0
    n_own = 0
    own0 = own1 = own2 = own3 = 0.0
    # TECS's rates for its thrust (STE'_dem, STE', STE_err, V)
    stedot_dem = stedot = ste_err = v_safe = 0.0
    if law == LAW_NDOAB_LIFT or law == LAW_BS_LIFT:
        # backstepping on hddot = f0 + u + d with u = L cos(gamma) / m (G = 1 in Eq. 21)
        inv_m = 1.0 / mass
        f0 = (thrust_prev * math.sin(theta) - drag * math.sin(gamma)) * inv_m - G_M_S2
        u_applied = lift * math.cos(gamma) * inv_m
        k1 = g[G_LIFT_K1]
        e_h = h_d - h
        e_2u = hdot - hdot_d - k1 * e_h
        if law == LAW_NDOAB_LIFT:  # d_hat = z + L hdot, d_hat(0) = 0
            if st[S_NDO_ON] != 0.0 and not math.isfinite(st[S_NDO_Z]):
                st[S_NDO_ON] = 0.0  # a non-finite state (absurd inputs) restarts the observer
            gain = ndo_gain(g[G_LIFT_L0], g[G_LIFT_KH], g[G_LIFT_KHD], e_h, hdot)
            d_hat = ndo_estimate(st, gain, hdot)
            # Eq. 15, one Euler step with the lift acceleration applied over this step
            ndo_advance(st, gain, hdot, f0, 1.0, u_applied, dt_s)
        u_c = backstepping_u(f0, 1.0, e_h, e_2u, hddot_d, d_hat, k1, g[G_LIFT_K3])
        alpha_c = alpha_for_lift(g, u_c, v, gamma)
        lyap = 0.5 * (e_h * e_h + e_2u * e_2u)
        n_own = 4
        own0, own1, own2, own3 = u_c, u_applied, f0, alpha_c
        theta_c = alpha_c + gamma
    elif law == LAW_TECS:
        gr = G_M_S2
        v_safe = v if v > _V_MIN else _V_MIN
        vdot = (thrust_prev * cos_alpha - drag) / mass - gr * math.sin(gamma)
        vacc = g[G_TECS_VACC]
        vdot_dem = clip(g[G_TECS_SPD_K] * (v0 - v), -vacc, vacc)
        e_h = h_d - h
        e_2u = hdot - hdot_d
        spe_err, ske_err = gr * e_h, 0.5 * (v0 * v0 - v * v)
        spedot_dem, skedot_dem = gr * hdot_d, v * vdot_dem
        spedot, skedot = gr * hdot, v * vdot
        w = g[G_TECS_SPDWGHT]
        w_k, w_p = _min(w, 1.0), _min(2.0 - w, 1.0)
        seb_err = w_p * spe_err - w_k * ske_err
        sebdot_dem = w_p * spedot_dem - w_k * skedot_dem
        sebdot = w_p * spedot - w_k * skedot
        tau, imax = g[G_TECS_TCONST], g[G_TECS_IMAX]
        i_pitch = clip(st[S_TECS_I_PITCH] + dt_s * g[G_TECS_PTCH_I] * seb_err, -imax, imax)
        st[S_TECS_I_PITCH] = i_pitch
        theta_t = g[G_THETA_D] + (seb_err + tau * sebdot_dem
                                  + g[G_TECS_PTCH_DAMP] * (sebdot_dem - sebdot)
                                  + i_pitch) / (v_safe * tau * gr)
        ste_err = spe_err + ske_err
        stedot_dem, stedot = spedot_dem + skedot_dem, spedot + skedot
        lyap = 0.5 * (e_h * e_h + e_2u * e_2u)
        n_own = 4
        own0, own1, own2, own3 = ste_err, seb_err, st[S_TECS_I_THR], i_pitch
        theta_c = clip(theta_t, gamma + a_min, gamma + a_max)
    elif law == LAW_PID_LIFT:
        e_h = h_d - h
        edot = hdot_d - hdot
        e_2u = -edot
        imax = g[G_PIDL_IMAX]
        integral = clip(st[S_PIDL_I] + e_h * dt_s, -imax, imax)
        st[S_PIDL_I] = integral
        lyap = 0.5 * (e_h * e_h + edot * edot)
        n_own = 1
        own0 = integral
        theta_p = (g[G_THETA_D] + g[G_PIDL_KP] * e_h + g[G_PIDL_KI] * integral
                   + g[G_PIDL_KD] * edot)
        theta_c = clip(theta_p, gamma + a_min, gamma + a_max)
    else:
        e_h = e_2u = lyap = theta_c = _NAN
    theta_f, thd_f, thdd_f = command_filter(st, b, theta_c, g[G_ATT_W], g[G_ATT_Z], theta, q,
                                            dt_s)
    elevator, e_th, e_2d = pitch_law(f_th, g_th, theta_f, theta, q, g[G_ATT_A2], g[G_ATT_A4],
                                     thd_f, thdd_f)
    if law == LAW_TECS:
        cos_a = lever_cos(cos_alpha)
        tconst = g[G_TECS_TCONST]
        i_thr = st[S_TECS_I_THR]
        thrust = (drag + mass / v_safe * (stedot_dem + ste_err / tconst
                                          + g[G_TECS_THR_DAMP] * (stedot_dem - stedot)
                                          + i_thr)) / cos_a
        pushing = ((thrust >= g[G_THR_MAX] and ste_err > 0.0)
                   or (thrust <= g[G_THR_MIN] and ste_err < 0.0))
        if not pushing:
            imax = g[G_TECS_IMAX]
            st[S_TECS_I_THR] = clip(i_thr + dt_s * g[G_TECS_THR_I] * ste_err, -imax, imax)
    else:
        thrust = speed_hold(g, st, b, v, gamma, cos_alpha, drag, dt_s)
    thrust_cmd = sat_thrust(thrust, g[G_THR_MIN], g[G_THR_MAX])
    st[b + A_TPREV] = thrust_cmd
    st[b + A_TPREV_ON] = 1.0
    out[O_THRUST] = thrust_cmd
    out[O_ELEVATOR] = sat_elevator(elevator, g[G_ELEV_MAX])
    _write_debug(out, h_d, hdot_d, theta_f, e_h, e_2u, e_th, e_2d, d_hat, gain, lyap, thrust,
                 elevator, False, valid)
    out[O_N_EXTRA] = 3.0 + n_own
    out[O_EXTRA] = theta_c
    out[O_EXTRA + 1] = theta_f
    out[O_EXTRA + 2] = v0 - v
    out[O_EXTRA + 3] = own0
    out[O_EXTRA + 4] = own1
    out[O_EXTRA + 5] = own2
    out[O_EXTRA + 6] = own3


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
