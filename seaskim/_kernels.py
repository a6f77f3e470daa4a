"""The equations of motion compiled with numba: the only copy of spec section 1.

``derivative`` is the state derivative; ``rk4`` one classical Runge-Kutta 4 step of it. Both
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
def derivative(v: float, gamma: float, theta: float, q: float, thrust_n: float,
               elevator_rad: float, k: tuple[float, ...]
               ) -> tuple[float, float, float, float, float, float]:
    """(xdot, h_caldot, Vdot, gammadot, thetadot, qdot) of spec section 1, height up.

    xdot = V cos(gamma), h_caldot = V sin(gamma),
    Vdot = (T cos(alpha) - D)/m - g sin(gamma),
    gammadot = (T sin(alpha) + L)/(m V) - g cos(gamma)/V,  thetadot = q,
    qdot = qbar S c (Cm0 + Cma alpha + Cmq c q/(2V) + Cmde de)/Jy,
    L = qbar S (CL0 + CLa alpha), D = qbar S (CD0 + CDa alpha), alpha = theta - gamma.
    """
    half_rho_s, k_q, inv_m, g, cl0, cla, cd0, cda, cm0, cma, cmq_c_2, cmde = k
    alpha = theta - gamma
    v2 = v * v
    qs = half_rho_s * v2
    sg = math.sin(gamma)
    cg = math.cos(gamma)
    return (v * cg, v * sg,
            (thrust_n * math.cos(alpha) - qs * (cd0 + cda * alpha)) * inv_m - g * sg,
            ((thrust_n * math.sin(alpha) + qs * (cl0 + cla * alpha)) * inv_m - g * cg) / v,
            q,
            k_q * v2 * (cm0 + cma * alpha + cmq_c_2 * q / v + cmde * elevator_rad))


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
