"""The equations of motion compiled with numba: the only copy of spec sections 1 and 3.

``aero`` is the aerodynamics (lift, drag, pitching moment, the V = 0 rule); ``derivative``
the state derivative; ``rk4`` one classical Runge-Kutta 4 step of it; ``channels`` the
control-affine height and pitch channels the autopilot's laws use. All
take the airframe constants as a tuple ``k`` built by ``AirframeParams`` (see airframe.py):

    (rho S / 2, rho S c / (2 Jy), 1 / m, g, CL0, CLa, CD0, CDa, Cm0, Cma, Cmq c / 2, Cmde)

numba because the plant's RK4 is the hot path of every flight: 0.6 us a step against ~5.5 us
in plain Python (benchmarks/inprocess.py, docs/benchmarks.md). No fastmath: IEEE arithmetic,
so the in-process runner, the SITL plant and campaigns get bit-identical trajectories.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def lift_drag(qs: float, alpha: float, k: tuple[float, ...]) -> tuple[float, float]:
    """Lift, drag (N) at qs = qbar S: L = qs (CL0 + CLa alpha), D = qs (CD0 + CDa alpha)."""
    return qs * (k[4] + k[5] * alpha), qs * (k[6] + k[7] * alpha)


@njit(cache=True)
def aero(v: float, alpha: float, q: float, k: tuple[float, ...]
         ) -> tuple[float, float, float, float]:
    """The aerodynamics of spec section 1, once: (L, D, qbar S c / Jy, Cm without elevator).

    L and D in N; the pitch acceleration is ``qbar S c / Jy * (Cm + Cmde de)`` (rad/s^2) with
    Cm = Cm0 + Cma alpha + Cmq c q / (2V).

    V = 0 rule: qbar = 0 there, so lift, drag and moment vanish; the damping term
    Cmq c q / (2V) is taken as 0 at V = 0 (the moment it makes, qbar S c Cmq c q / (2V), goes
    to 0 with V) instead of dividing by zero.
    """
    v2 = v * v
    damping = k[10] * q / v if v != 0.0 else 0.0
    lift, drag = lift_drag(k[0] * v2, alpha, k)
    return lift, drag, k[1] * v2, k[8] + k[9] * alpha + damping


@njit(cache=True)
def derivative(v: float, gamma: float, theta: float, q: float, thrust_n: float,
               elevator_rad: float, k: tuple[float, ...]
               ) -> tuple[float, float, float, float, float, float]:
    """(xdot, h_caldot, Vdot, gammadot, thetadot, qdot) of spec section 1, height up.

    xdot = V cos(gamma), h_caldot = V sin(gamma),
    Vdot = (T cos(alpha) - D)/m - g sin(gamma),
    gammadot = (T sin(alpha) + L)/(m V) - g cos(gamma)/V,  thetadot = q,
    qdot = qbar S c (Cm0 + Cma alpha + Cmq c q/(2V) + Cmde de)/Jy,
    L, D and the moment from :func:`aero`, alpha = theta - gamma. The flight-path rate has no
    meaning at V = 0: there it raises ZeroDivisionError.
    """
    inv_m, g = k[2], k[3]
    alpha = theta - gamma
    lift, drag, k_pitch, cm = aero(v, alpha, q, k)
    sg = math.sin(gamma)
    cg = math.cos(gamma)
    return (v * cg, v * sg,
            (thrust_n * math.cos(alpha) - drag) * inv_m - g * sg,
            ((thrust_n * math.sin(alpha) + lift) * inv_m - g * cg) / v,
            q,
            k_pitch * (cm + k[11] * elevator_rad))


@njit(cache=True)
def channels(v: float, gamma: float, theta: float, q: float, k: tuple[float, ...]
             ) -> tuple[float, float, float, float]:
    """(f_h, g_hT, f_th, g_the) of spec section 3 from :func:`aero`.

    f_h = (L cos(gamma) - D sin(gamma))/m - g, g_hT = sin(theta)/m,
    f_th = qbar S c Cm / Jy (Cm without elevator), g_the = qbar S c Cmde / Jy.
    """
    inv_m = k[2]
    lift, drag, k_pitch, cm = aero(v, theta - gamma, q, k)
    return ((lift * math.cos(gamma) - drag * math.sin(gamma)) * inv_m - k[3],
            math.sin(theta) * inv_m, k_pitch * cm, k_pitch * k[11])


@njit(cache=True)
def rk4(x0: float, x1: float, x2: float, x3: float, x4: float, x5: float, thrust_n: float,
        elevator_rad: float, dt_s: float, k: tuple[float, ...]
        ) -> tuple[float, float, float, float, float, float]:
    """One RK4 step of :func:`derivative` with the inputs held (x and h_cal do not enter it)."""
    T, de, h = thrust_n, elevator_rad, 0.5 * dt_s
    a0, a1, a2, a3, a4, a5 = derivative(x2, x3, x4, x5, T, de, k)
    b0, b1, b2, b3, b4, b5 = derivative(x2 + h * a2, x3 + h * a3, x4 + h * a4, x5 + h * a5,
                                        T, de, k)
    c0, c1, c2, c3, c4, c5 = derivative(x2 + h * b2, x3 + h * b3, x4 + h * b4, x5 + h * b5,
                                        T, de, k)
    d0, d1, d2, d3, d4, d5 = derivative(x2 + dt_s * c2, x3 + dt_s * c3, x4 + dt_s * c4,
                                        x5 + dt_s * c5, T, de, k)
    s = dt_s / 6.0
    return (x0 + s * (a0 + 2.0 * (b0 + c0) + d0), x1 + s * (a1 + 2.0 * (b1 + c1) + d1),
            x2 + s * (a2 + 2.0 * (b2 + c2) + d2), x3 + s * (a3 + 2.0 * (b3 + c3) + d3),
            x4 + s * (a4 + 2.0 * (b4 + c4) + d4), x5 + s * (a5 + 2.0 * (b5 + c5) + d5))


@njit(cache=True)
def _two_product(x: float, y: float) -> tuple[float, float]:
    """x y = hi + lo exactly (Veltkamp-Dekker splitting; no fma)."""
    p = x * y
    t = 134217729.0 * x
    xh = t - (t - x)
    xl = x - xh
    t = 134217729.0 * y
    yh = t - (t - y)
    yl = y - yh
    return p, ((xh * yh - p) + xh * yl + xl * yh) + xl * yl


@njit(cache=True)
def hypot(x: float, y: float) -> float:
    """sqrt(x^2 + y^2) with CPython's ``math.hypot`` algorithm (``vector_norm``: scaled,
    exact squares, compensated sum, one differential correction of the root), its bits."""
    x = abs(x)
    y = abs(y)
    if math.isinf(x) or math.isinf(y):
        return math.inf
    if math.isnan(x) or math.isnan(y):
        return math.nan
    mx = y if y > x else x
    if mx == 0.0:
        return mx
    e = math.frexp(mx)[1]
    if e < -1023:  # subnormal inputs: never a flight's speed
        return math.hypot(x, y)
    scale = math.ldexp(1.0, -e)
    csum, frac1, frac2 = 1.0, 0.0, 0.0
    for v in (x, y):
        hi, lo = _two_product(v * scale, v * scale)
        s = csum + hi
        frac2 += (csum - s) + hi
        csum = s
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _two_product(-h, h)
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    h += (csum - 1.0 + (frac1 + frac2)) / (2.0 * h)
    return h / scale
