"""The plant's per-frame maths compiled with numba: the only copy (issue 14).

Every equation a frame needs lives here as an ``@njit(cache=True)`` function (IEEE arithmetic,
no fastmath), callable from Python and from other compiled code (a whole-flight runner calls
them in a loop on the very arrays :meth:`sitl_plant.plant.Plant.core_arrays` returns; the
``Plant`` methods are thin wrappers over them):

- :func:`wave_point` the wave sum of spec section 2 at one (t, x) with its rates along a path
  (``WaveField.elevation``/``at`` call it); :func:`wave_points` the same over many points;
- :func:`radar_reading` Eq. 8 and the radar's errors (``rng_sensors``);
- :func:`plant_init` frame 0 (``Plant.reset``); :func:`plant_measure` (``Plant.measure``:
  radar with latency as a ring buffer in ``st``, INS errors with ``rng_ins``);
  :func:`plant_set_actuators`; :func:`plant_advance` (RK4 frame, the surface under the
  aircraft, envelope step, INS bias drift); :func:`plant_truth`; :func:`plant_status`
  (0 flying, 1 impact, 2 diverged, 3 envelope stall, checked in that order) and its parts
  :func:`impacted`, :func:`diverged`, :func:`stalled`.

Signatures (all arrays float64, C-contiguous)::

    plant_init(P, st, waves, airy, fixed) -> None
    plant_measure(P, st, rng_sensors, rng_ins, out9) -> None      # out9[M_*]
    plant_set_actuators(P, st, thrust_n, elevator_rad) -> (thrust_n, elevator_rad) applied
    plant_advance(P, st, waves, airy, fixed, rng_ins) -> None
    plant_truth(P, st, out12) -> None                              # out12[T_*]
    plant_status(P, st) -> int
    wave_point(waves, kappa, t_s, x_m, xdot_m_s, xddot_m_s2) -> (eta, eta_dot, eta_ddot)

- ``P`` (``P_SIZE``): the configuration, indices ``P_*`` below (built by ``Plant``);
- ``st`` (``S_RING + 2 (latency + 1)``): the state, indices ``S_*``: the state vector
  ``S_X..S_Q`` (spec section 1), the held actuators, the frame number, the surface under the
  aircraft and the one the radar sees, load factor and envelope timers, the INS bias, the
  radar's ring buffer;
- ``waves`` (5, N): rows ``W_A`` amplitude (m), ``W_OMEGA`` (rad/s), ``W_PHASE`` (rad),
  ``W_K`` wavenumber w^2/g (rad/m), ``W_KK`` kappa k (``WaveField.components``);
- ``airy``: ``footprint.airy_table`` (a dummy (2, 4) table for a point radar);
- ``fixed`` (n, 3): eta, eta_dot, eta_ddot of the fixed-point encounter at frames
  ``P[P_FIXED_BASE]`` .. + n - 1, precomputed by ``WaveField.fixed_block`` (the phasor fast
  path) in 1024-frame chunks (``Plant.ensure_frames``: the whole flight, or a window that
  slides along it); empty for moving encounters or a beam > 0;
- ``rng_sensors``, ``rng_ins``: numpy Generators (numba draws their very streams).

Bit-identity with the numpy code it replaces: the wave sum adds ``eta`` in numpy's pairwise
order (:func:`_pairwise_sum`) and forms its rates with ``np.dot`` (BLAS, as numpy's ``@``);
the INS speed uses CPython's ``math.hypot`` algorithm (``seaskim._kernels.hypot``: libm's
hypot differs in the last bit in ~0.2 % of cases). ``np.dot`` in compiled code calls
scipy's BLAS, numpy's ``@`` numpy's: both OpenBLAS ddot kernels, which agree bit for bit
on this machine (tests/test_plant_core.py, tests/test_waves.py and the golden traces check it).

The Generator arguments are slow to pass from Python (numba unboxes each through ctypes, ~15-30
us a call), so the Python wrappers call :func:`core_measure` / :func:`core_advance` on a
:class:`PlantCore` struct (:func:`make_core`) that holds the arrays and the Generators, unboxed
once; compiled callers pass the arrays and Generators directly.

numba's cache stamps a function with its own file only; :func:`cache_depends_on` makes this
module's cache stale when a module whose functions it compiles in changes.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types
from numba.experimental import structref
from numpy.typing import NDArray

import seaskim._kernels
import seaskim.envelope
import sitl_plant.footprint
from seaskim._jit import cache_depends_on
from seaskim._kernels import derivative, hypot, lift_drag, rk4
from seaskim.envelope import excursion_mask, stall_step
from sitl_plant.footprint import surface_kernel

cache_depends_on(__file__, seaskim._kernels.__file__, seaskim.envelope.__file__,
                 sitl_plant.footprint.__file__)

# --- P: the configuration -------------------------------------------------------------------
P_K = 0  # P[0:12]: the airframe constants tuple of seaskim._kernels (its docstring)
P_NSUB = 12  # RK4 sub-steps per frame
P_SUB_DT = 13  # s, one sub-step
P_FRAME_DT = 14  # s, one frame (1 / sensor rate)
P_WEIGHT = 15  # N, m g
P_T_MIN, P_T_MAX, P_DE_MAX = 16, 17, 18  # N, N, rad: actuator limits
P_R_IDEAL = 19  # 1: the ideal radar (Eq. 8 and the range limit only)
P_R_NOISE, P_R_RATE_NOISE, P_R_BIAS, P_R_DROPOUT, P_R_RANGE = 20, 21, 22, 23, 24
P_R_LATENCY = 25  # frames
P_BEAM = 26  # 1: footprint radar (beam > 0)
P_TAN_HALF, P_R_MAX = 27, 28  # tan(beam / 2); footprint radius at the maximum range (m)
P_I_IDEAL, P_I_H_NOISE, P_I_VZ_NOISE, P_I_DRIFT = 29, 30, 31, 32  # INS (sitl_plant/ins.py)
P_SQRT_DT = 33  # sqrt(frame dt), the bias random walk's step
P_A_MIN, P_A_MAX, P_V_MIN, P_V_MAX, P_L_MIN, P_L_MAX = 34, 35, 36, 37, 38, 39  # envelope
P_HOLD = 40  # stall_hold_s / frame dt
P_FIXED = 41  # 1: fixed-point encounter (the wave from ``fixed``)
P_KAPPA = 42  # +1 head, -1 following, 0 fixed
P_V0, P_H0, P_SURFACE = 43, 44, 45  # cruise speed, initial height, 1: above the surface
P_THETA0, P_T0, P_DE0 = 46, 47, 48  # trim pitch, thrust, elevator
P_FIXED_BASE = 49  # the frame of ``fixed``'s first row (the table is a window of the flight)
P_SIZE = 50

# --- st: the state --------------------------------------------------------------------------
S_X, S_H, S_V, S_GAMMA, S_THETA, S_Q = 0, 1, 2, 3, 4, 5  # State (spec section 1)
S_THRUST, S_ELEV = 6, 7  # the held actuators (N, rad)
S_FRAME = 8
S_ETA, S_ETA_DOT, S_ETA_DDOT = 9, 10, 11  # the point surface under the aircraft
S_RETA, S_RETA_DOT, S_RETA_DDOT = 12, 13, 14  # the surface the radar sees
S_LOAD, S_MASK = 15, 16  # load factor, excursion bits of this frame
S_STALL_FRAMES, S_EXCURSION_FRAMES, S_STALLED = 17, 18, 19
S_INS_BIAS = 20  # m
S_MEASURED = 21  # frame of the last radar reading put in the ring (-1: none)
S_RING_N, S_RING_HEAD = 22, 23  # readings in the ring, next slot
S_RING = 24  # (h, hdot) pairs, latency + 1 of them


def state_size(latency_frames: int) -> int:
    """Length of ``st`` for a radar latency (frames)."""
    return S_RING + 2 * (latency_frames + 1)


# --- out: Measurement and Truth fields ------------------------------------------------------
M_T, M_RADAR_H, M_RADAR_HDOT, M_X, M_H_CAL, M_V, M_GAMMA, M_THETA, M_Q = range(9)
M_SIZE = 9
(T_T, T_H, T_H_CAL, T_ETA, T_ETA_DOT, T_ETA_DDOT, T_D, T_THRUST, T_ELEV, T_ETA_RADAR, T_LOAD,
 T_MASK) = range(12)
T_SIZE = 12

# --- waves rows -----------------------------------------------------------------------------
W_A, W_OMEGA, W_PHASE, W_K, W_KK = 0, 1, 2, 3, 4
W_ROWS = 5

_PW_BLOCK = 128  # numpy's PW_BLOCKSIZE


@njit(cache=True)
def _pairwise_block(a: NDArray[np.float64], lo: int, n: int) -> float:
    """numpy's ``pairwise_sum`` of a[lo:lo+n] for n <= 128: 8 partial sums (n >= 8)."""
    if n < 8:
        res = -0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - (n % 8):
        j = lo + i
        r0 += a[j]
        r1 += a[j + 1]
        r2 += a[j + 2]
        r3 += a[j + 3]
        r4 += a[j + 4]
        r5 += a[j + 5]
        r6 += a[j + 6]
        r7 += a[j + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True)
def _pairwise_sum(a: NDArray[np.float64], lo: int, n: int) -> float:
    """sum(a[lo:lo+n]) in numpy's order, so ``np.sum``'s bits: above 128 elements numpy
    halves (the first half a multiple of 8) and adds the two halves' sums, recursively.

    The recursion runs on an explicit stack: numba cannot cache recursive functions.
    """
    if n <= _PW_BLOCK:
        return _pairwise_block(a, lo, n)
    depth = 64
    f_lo = np.empty(depth, np.int64)
    f_n = np.empty(depth, np.int64)
    f_phase = np.zeros(depth, np.int64)  # 0 new, 1 left half pending, 2 right half pending
    f_left = np.empty(depth)
    sp = 0
    f_lo[0], f_n[0], f_phase[0] = lo, n, 0
    while True:
        m = f_n[sp]
        if f_phase[sp] == 0 and m > _PW_BLOCK:
            n2 = m // 2
            n2 -= n2 % 8
            f_phase[sp] = 1
            sp += 1
            f_lo[sp], f_n[sp], f_phase[sp] = f_lo[sp - 1], n2, 0
            continue
        value = _pairwise_block(a, f_lo[sp], m)  # a leaf
        sp -= 1
        while sp >= 0 and f_phase[sp] == 2:  # both halves done: add them
            value = f_left[sp] + value
            sp -= 1
        if sp < 0:
            return value
        f_left[sp] = value  # the left half: now the right one
        f_phase[sp] = 2
        n2 = f_n[sp] // 2
        n2 -= n2 % 8
        sp += 1
        f_lo[sp], f_n[sp], f_phase[sp] = f_lo[sp - 1] + n2, f_n[sp - 1] - n2, 0


@njit(cache=True)
def wave_point(waves: NDArray[np.float64], kappa: float, t_s: float, x_m: float,
               xdot_m_s: float, xddot_m_s2: float) -> tuple[float, float, float]:
    """The wave sum of spec section 2, once: (eta, eta_dot, eta_ddot) seen at time ``t_s`` by
    a point at ``x_m`` moving at ``xdot_m_s`` with acceleration ``xddot_m_s2`` (m, m/s, m/s^2).

    eta = sum a_i cos(p_i), p_i = w_i t + kappa k_i x + phi_i (Eq. 6 with encounter), and along
    the path eta_dot = -sum a_i r_i sin(p_i), r_i = w_i + kappa k_i xdot,
    eta_ddot = -sum a_i r_i^2 cos(p_i) - kappa xddot sum a_i k_i sin(p_i).
    """
    a, w, ph, kk = waves[W_A], waves[W_OMEGA], waves[W_PHASE], waves[W_KK]
    n = a.shape[0]
    ac = np.empty(n)
    as_ = np.empty(n)
    rate = np.empty(n)
    rate2 = np.empty(n)
    for i in range(n):
        p = w[i] * t_s + kk[i] * x_m + ph[i]
        r = w[i] + kk[i] * xdot_m_s
        ac[i] = a[i] * math.cos(p)
        as_[i] = a[i] * math.sin(p)
        rate[i] = r
        rate2[i] = r * r
    eta = _pairwise_sum(ac, 0, n)
    eta_dot = -np.dot(as_, rate)
    eta_ddot = -np.dot(ac, rate2)
    accel = kappa * xddot_m_s2
    if accel != 0.0:
        eta_ddot = eta_ddot - accel * np.dot(as_, waves[W_K])
    return eta, eta_dot, eta_ddot


@njit(cache=True)
def wave_points(waves: NDArray[np.float64], kappa: float, t_s: NDArray[np.float64],
                x_m: NDArray[np.float64], xdot_m_s: NDArray[np.float64],
                xddot_m_s2: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """:func:`wave_point` at each of the (1-D, equally long) points; ``out`` is (n, 3)."""
    for j in range(t_s.shape[0]):
        out[j, 0], out[j, 1], out[j, 2] = wave_point(waves, kappa, t_s[j], x_m[j],
                                                     xdot_m_s[j], xddot_m_s2[j])


@njit(cache=True)
def _kernel_constants(P: NDArray[np.float64]) -> tuple[float, ...]:
    return (P[0], P[1], P[2], P[3], P[4], P[5], P[6], P[7], P[8], P[9], P[10], P[11])


@njit(cache=True)
def radar_reading(P: NDArray[np.float64], h_cal_m: float, vertical_speed_m_s: float,
                  eta_m: float, eta_dot_m_s: float, rng: np.random.Generator
                  ) -> tuple[float, float]:
    """Radar height (m) and rate (m/s) above the local surface; (NaN, NaN) when no return.

    h = h_cal - eta, hdot = V sin(gamma) - eta_dot (Eq. 8), plus the configured errors (in
    this order, each drawn only when configured: dropout ``rng.random() < p``, bias and
    height noise, rate noise), then the range limit. The ideal radar draws nothing.
    """
    h = h_cal_m - eta_m
    hdot = vertical_speed_m_s - eta_dot_m_s
    max_range = P[P_R_RANGE]
    if P[P_R_IDEAL] != 0.0:
        if h <= max_range:
            return h, hdot
        return math.nan, math.nan
    dropout = P[P_R_DROPOUT]
    if dropout > 0.0 and rng.random() < dropout:
        return math.nan, math.nan
    noise = P[P_R_NOISE]
    h += P[P_R_BIAS] + (noise * rng.standard_normal() if noise != 0.0 else 0.0)
    rate_noise = P[P_R_RATE_NOISE]
    if rate_noise != 0.0:
        hdot += rate_noise * rng.standard_normal()
    if h > max_range:
        return math.nan, math.nan
    return h, hdot


@njit(cache=True)
def _surface(P: NDArray[np.float64], st: NDArray[np.float64], waves: NDArray[np.float64],
             airy: NDArray[np.float64], fixed: NDArray[np.float64]) -> None:
    """The surface under the aircraft at this frame (``S_ETA..``) and the one the radar sees
    (``S_RETA..``: the footprint average, sitl_plant/footprint.py, or the same point)."""
    frame = st[S_FRAME]
    if P[P_BEAM] == 0.0 and P[P_FIXED] != 0.0:
        j = int(frame) - int(P[P_FIXED_BASE])
        if j < 0 or j >= fixed.shape[0]:
            raise IndexError("fixed-encounter wave not precomputed for this frame "
                             "(Plant.ensure_frames)")
        e0, e1, e2 = fixed[j, 0], fixed[j, 1], fixed[j, 2]
        st[S_ETA], st[S_ETA_DOT], st[S_ETA_DDOT] = e0, e1, e2
        st[S_RETA], st[S_RETA_DOT], st[S_RETA_DDOT] = e0, e1, e2
        return
    t = frame * P[P_FRAME_DT]
    v, gamma = st[S_V], st[S_GAMMA]
    d = derivative(v, gamma, st[S_THETA], st[S_Q], st[S_THRUST], st[S_ELEV],
                   _kernel_constants(P))
    cg, sg = math.cos(gamma), math.sin(gamma)
    xdot = v * cg
    xddot = d[2] * cg - v * sg * d[3]
    if P[P_BEAM] == 0.0:  # a point radar on a moving encounter
        e0, e1, e2 = wave_point(waves, P[P_KAPPA], t, st[S_X], xdot, xddot)
        st[S_ETA], st[S_ETA_DOT], st[S_ETA_DDOT] = e0, e1, e2
        st[S_RETA], st[S_RETA_DOT], st[S_RETA_DDOT] = e0, e1, e2
        return
    # the footprint's radius r = h_cal tan(beta/2) moves with the height above mean sea level
    vdot_sin = d[2] * sg + v * cg * d[3]  # d/dt (V sin(gamma))
    tan_half, r_max = P[P_TAN_HALF], P[P_R_MAX]
    r = st[S_H] * tan_half
    if 0.0 < r < r_max:
        rdot, rddot = tan_half * v * sg, tan_half * vdot_sin
    else:
        if 0.0 > r:
            r = 0.0
        if r_max < r:
            r = r_max
        rdot, rddot = 0.0, 0.0
    e = surface_kernel(waves[W_A], waves[W_OMEGA], waves[W_PHASE], waves[W_K], P[P_KAPPA], t,
                       st[S_X], xdot, xddot, r, rdot, rddot, airy)
    st[S_ETA], st[S_ETA_DOT], st[S_ETA_DDOT] = e[0], e[1], e[2]
    st[S_RETA], st[S_RETA_DOT], st[S_RETA_DDOT] = e[3], e[4], e[5]


@njit(cache=True)
def _envelope(P: NDArray[np.float64], st: NDArray[np.float64]) -> None:
    """Load factor n = L / (m g) and the envelope's bits and stall timer of this frame."""
    k = _kernel_constants(P)
    v = st[S_V]
    alpha = st[S_THETA] - st[S_GAMMA]
    load = lift_drag(k[0] * (v * v), alpha, k)[0] / P[P_WEIGHT]  # k[0]: rho S / 2
    m = excursion_mask(alpha, v, load, P[P_A_MIN], P[P_A_MAX], P[P_V_MIN], P[P_V_MAX],
                       P[P_L_MIN], P[P_L_MAX])
    if m:
        st[S_EXCURSION_FRAMES] += 1.0
    n, stall = stall_step(m, int(st[S_STALL_FRAMES]), P[P_HOLD])
    st[S_STALL_FRAMES] = n
    if stall:
        st[S_STALLED] = 1.0
    st[S_LOAD] = load
    st[S_MASK] = m


@njit(cache=True)
def plant_init(P: NDArray[np.float64], st: NDArray[np.float64], waves: NDArray[np.float64],
               airy: NDArray[np.float64], fixed: NDArray[np.float64]) -> None:
    """Frame 0: trimmed level flight at the initial height (above the local surface if
    ``P_SURFACE``: the radar then reads the initial height), timers and ring cleared."""
    st[:] = 0.0
    st[S_H] = P[P_H0]
    st[S_V] = P[P_V0]
    st[S_THETA] = P[P_THETA0]
    st[S_THRUST] = P[P_T0]
    st[S_ELEV] = P[P_DE0]
    _surface(P, st, waves, airy, fixed)
    if P[P_SURFACE] != 0.0:
        st[S_H] = P[P_H0] + st[S_ETA]
        if P[P_BEAM] != 0.0:  # the footprint's radius moved with h_cal
            _surface(P, st, waves, airy, fixed)
    st[S_MEASURED] = -1.0
    _envelope(P, st)


@njit(cache=True)
def plant_set_actuators(P: NDArray[np.float64], st: NDArray[np.float64], thrust_n: float,
                        elevator_rad: float) -> tuple[float, float]:
    """Clip to the actuator limits and hold; returns what is applied (N, rad). Non-finite
    commands are refused (the previous values are kept)."""
    if not (math.isfinite(thrust_n) and math.isfinite(elevator_rad)):
        return st[S_THRUST], st[S_ELEV]
    t = P[P_T_MIN] if P[P_T_MIN] > thrust_n else thrust_n
    t = P[P_T_MAX] if P[P_T_MAX] < t else t
    lim = P[P_DE_MAX]
    e = -lim if -lim > elevator_rad else elevator_rad
    e = lim if lim < e else e
    st[S_THRUST] = t
    st[S_ELEV] = e
    return t, e


@njit(cache=True)
def plant_advance(P: NDArray[np.float64], st: NDArray[np.float64], waves: NDArray[np.float64],
                  airy: NDArray[np.float64], fixed: NDArray[np.float64],
                  rng_ins: np.random.Generator) -> None:
    """Integrate one frame (``P_NSUB`` RK4 steps, actuators held) and move to the next frame:
    its surface, envelope step and INS bias step (``b += sigma_drift sqrt(dt) N(0, 1)``)."""
    k = _kernel_constants(P)
    x0, x1, x2, x3, x4, x5 = st[0], st[1], st[2], st[3], st[4], st[5]
    thrust, elevator, dt = st[S_THRUST], st[S_ELEV], P[P_SUB_DT]
    for _ in range(int(P[P_NSUB])):
        x0, x1, x2, x3, x4, x5 = rk4(x0, x1, x2, x3, x4, x5, thrust, elevator, dt, k)
    st[0], st[1], st[2], st[3], st[4], st[5] = x0, x1, x2, x3, x4, x5
    st[S_FRAME] += 1.0
    _surface(P, st, waves, airy, fixed)
    _envelope(P, st)
    drift = P[P_I_DRIFT]
    if drift != 0.0:
        st[S_INS_BIAS] += drift * P[P_SQRT_DT] * rng_ins.standard_normal()


@njit(cache=True)
def plant_measure(P: NDArray[np.float64], st: NDArray[np.float64],
                  rng_sensors: np.random.Generator, rng_ins: np.random.Generator,
                  out: NDArray[np.float64]) -> None:
    """Sensor readings at the current frame into ``out[M_*]`` (the Measurement fields).

    The radar (:func:`radar_reading` on the radar-seen surface) with latency: each frame's
    reading goes into the ring once and is reported ``latency`` frames later (NaN before the
    first is old enough). The INS: h_cal + bias + noise; vertical-speed noise moves V, gamma.
    """
    v, gamma = st[S_V], st[S_GAMMA]
    vz = v * math.sin(gamma)
    latency = int(P[P_R_LATENCY])
    if latency > 0:
        cap = latency + 1
        head = int(st[S_RING_HEAD])
        if st[S_MEASURED] != st[S_FRAME]:
            h, hdot = radar_reading(P, st[S_H], vz, st[S_RETA], st[S_RETA_DOT], rng_sensors)
            st[S_RING + 2 * head] = h
            st[S_RING + 2 * head + 1] = hdot
            head = (head + 1) % cap
            st[S_RING_HEAD] = head
            st[S_RING_N] = min(st[S_RING_N] + 1.0, float(cap))
            st[S_MEASURED] = st[S_FRAME]
        if st[S_RING_N] < cap:
            h, hdot = math.nan, math.nan
        else:  # full: the next slot holds the oldest reading
            h, hdot = st[S_RING + 2 * head], st[S_RING + 2 * head + 1]
    else:
        h, hdot = radar_reading(P, st[S_H], vz, st[S_RETA], st[S_RETA_DOT], rng_sensors)
    h_cal = st[S_H]
    if P[P_I_IDEAL] == 0.0:
        h_noise = P[P_I_H_NOISE]
        h_cal += st[S_INS_BIAS] + (h_noise * rng_ins.standard_normal()
                                   if h_noise != 0.0 else 0.0)
        vz_noise = P[P_I_VZ_NOISE]
        if vz_noise != 0.0:
            vx = v * math.cos(gamma)
            vz_meas = vz + vz_noise * rng_ins.standard_normal()
            v, gamma = hypot(vx, vz_meas), math.atan2(vz_meas, vx)
    out[M_T] = st[S_FRAME] * P[P_FRAME_DT]
    out[M_RADAR_H] = h
    out[M_RADAR_HDOT] = hdot
    out[M_X] = st[S_X]
    out[M_H_CAL] = h_cal
    out[M_V] = v
    out[M_GAMMA] = gamma
    out[M_THETA] = st[S_THETA]
    out[M_Q] = st[S_Q]


@njit(cache=True)
def plant_truth(P: NDArray[np.float64], st: NDArray[np.float64],
                out: NDArray[np.float64]) -> None:
    """Ground truth at the current frame into ``out[T_*]`` (the Truth fields): h = h_cal - eta
    of the surface under the aircraft, d = -eta_ddot of the surface the radar sees (Eq. 9)."""
    out[T_T] = st[S_FRAME] * P[P_FRAME_DT]
    out[T_H] = st[S_H] - st[S_ETA]
    out[T_H_CAL] = st[S_H]
    out[T_ETA] = st[S_ETA]
    out[T_ETA_DOT] = st[S_ETA_DOT]
    out[T_ETA_DDOT] = st[S_ETA_DDOT]
    out[T_D] = -st[S_RETA_DDOT]
    out[T_THRUST] = st[S_THRUST]
    out[T_ELEV] = st[S_ELEV]
    out[T_ETA_RADAR] = st[S_RETA]
    out[T_LOAD] = st[S_LOAD]
    out[T_MASK] = st[S_MASK]


@njit(cache=True)
def impacted(st: NDArray[np.float64]) -> bool:
    """At or below the local surface (h <= 0), or a non-finite height."""
    h_cal = st[S_H]
    return h_cal - st[S_ETA] <= 0.0 or not math.isfinite(h_cal)


@njit(cache=True)
def diverged(st: NDArray[np.float64]) -> bool:
    """The airspeed is not finite or outside (1, 500) m/s: out of the model's domain."""
    v = st[S_V]
    return not (math.isfinite(v) and 1.0 < v < 500.0)


@njit(cache=True)
def stalled(st: NDArray[np.float64]) -> bool:
    """Alpha above or V below its limit for longer than the stall time (latched)."""
    return st[S_STALLED] != 0.0


@njit(cache=True)
def plant_status(P: NDArray[np.float64], st: NDArray[np.float64]) -> int:
    """0 flying, 1 impact, 2 diverged, 3 envelope stall (checked in this order)."""
    if impacted(st):
        return 1
    if diverged(st):
        return 2
    if stalled(st):
        return 3
    return 0


# --- the struct the Python wrappers pass (the Generators unboxed once) ----------------------
@structref.register
class PlantCoreType(types.StructRef):
    """numba type of :class:`PlantCore`."""

    def preprocess_fields(self, fields: tuple[tuple[str, types.Type], ...]
                          ) -> tuple[tuple[str, types.Type], ...]:
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class PlantCore(structref.StructRefProxy):
    """The arrays and Generators of one plant, held by numba (see module doc)."""

    P: NDArray[np.float64]
    state: NDArray[np.float64]
    waves: NDArray[np.float64]
    airy: NDArray[np.float64]
    fixed: NDArray[np.float64]
    rng_sensors: np.random.Generator
    rng_ins: np.random.Generator
    out_m: NDArray[np.float64]
    out_t: NDArray[np.float64]


_CORE_FIELDS = ("P", "state", "waves", "airy", "fixed", "rng_sensors", "rng_ins", "out_m",
                "out_t")
structref.define_proxy(PlantCore, PlantCoreType, list(_CORE_FIELDS))


@njit(cache=True)
def make_core(P: NDArray[np.float64], st: NDArray[np.float64], waves: NDArray[np.float64],
              airy: NDArray[np.float64], fixed: NDArray[np.float64],
              rng_sensors: np.random.Generator, rng_ins: np.random.Generator,
              out_m: NDArray[np.float64], out_t: NDArray[np.float64]) -> PlantCore:
    """A :class:`PlantCore` on these very arrays and Generators (no copies)."""
    return PlantCore(P, st, waves, airy, fixed, rng_sensors, rng_ins, out_m, out_t)


@njit(cache=True)
def core_set_fixed(c: PlantCore, fixed: NDArray[np.float64]) -> None:
    """Point the core at a longer ``fixed`` table."""
    c.fixed = fixed


@njit(cache=True)
def core_measure(c: PlantCore) -> None:
    """:func:`plant_measure` into ``c.out_m``."""
    plant_measure(c.P, c.state, c.rng_sensors, c.rng_ins, c.out_m)


@njit(cache=True)
def core_advance(c: PlantCore) -> None:
    """:func:`plant_advance`."""
    plant_advance(c.P, c.state, c.waves, c.airy, c.fixed, c.rng_ins)
