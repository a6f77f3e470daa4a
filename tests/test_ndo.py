"""NDO (Eq. 15, 19, 20) and backstepping (Eq. 12/21, 22) on synthetic second-order systems.

The system is the paper's Eq. 14, x1dot = x2, x2dot = f(x) + g u + d(t), with a nonlinear f and
the height channel's g = sin(theta_trim)/m; it is integrated with RK4 (inputs and observer
re-evaluated at every stage, so the observer is continuous-time, as in the proofs).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from autopilot.control import Controller, Sensors, backstepping_u, ndo_gain, ndo_z_rate
from autopilot.params import ParamSet, for_paper
from autopilot.reference import RefPoint

G_IN = math.sin(math.radians(4.0)) / 13.0  # height channel thrust lever (m/s^2 per N)
K1, K2 = 6.0, 2.0  # height gains alpha1, alpha3
Signal = Callable[[float], float]


def f_nl(x1: float, x2: float) -> float:
    """A smooth nonlinear drift (m/s^2)."""
    return -0.2 * x2 - 0.05 * math.sin(x1) - 9.81 + 0.3 * math.cos(0.1 * x1)


@dataclass
class Run:
    t: np.ndarray
    d: np.ndarray
    d_hat: np.ndarray
    gain: np.ndarray
    x2: np.ndarray
    e1: np.ndarray
    e2: np.ndarray

    @property
    def d_tilde(self) -> np.ndarray:
        return self.d - self.d_hat


def simulate(d: Signal, ref: Callable[[float], RefPoint], l0: float = 2.0, kh: float = 0.3,
             khd: float = 0.05, x0: tuple[float, float] = (1.0, 0.0), use_d_hat: bool = True,
             duration: float = 30.0, dt: float = 2e-3) -> Run:
    """NDO-backstepping on Eq. 14: u = backstepping_u(..., d_hat), observer Eq. 15 / 20."""

    def gain_at(t: float, y: np.ndarray) -> float:
        return ndo_gain(l0, kh, khd, ref(t).h_m - y[0], y[1])

    def control(t: float, y: np.ndarray) -> tuple[float, float, float, float, float]:
        x1, x2, z = y
        r = ref(t)
        e1 = r.h_m - x1
        e2 = x2 - r.hdot_m_s - K1 * e1
        gain = gain_at(t, y)
        d_hat = z + gain * x2
        u = backstepping_u(f_nl(x1, x2), G_IN, e1, e2, r.hddot_m_s2,
                           d_hat if use_d_hat else 0.0, K1, K2)
        return u, gain, d_hat, e1, e2

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        x1, x2, z = y
        u, gain, *_ = control(t, y)
        f = f_nl(x1, x2)
        return np.array([x2, f + G_IN * u + d(t), ndo_z_rate(z, gain, x2, f, G_IN, u)])

    y = np.array([x0[0], x0[1], 0.0])
    y[2] = -gain_at(0.0, y) * y[1]  # d_hat(0) = 0
    n = int(round(duration / dt))
    rows = []
    for k in range(n + 1):
        t = k * dt
        _, gain, d_hat, e1, e2 = control(t, y)
        rows.append((t, d(t), d_hat, gain, y[1], e1, e2))
        k1 = rhs(t, y)
        k2 = rhs(t + dt / 2, y + dt / 2 * k1)
        k3 = rhs(t + dt / 2, y + dt / 2 * k2)
        k4 = rhs(t + dt, y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    a = np.array(rows)
    return Run(*(a[:, i] for i in range(7)))


def eq19_delta(run: Run) -> tuple[float, float]:
    """delta = (psi + rho M) / L_min from the simulated signals (Eq. 19), and L_min."""
    dt = np.diff(run.t)
    psi = float(np.max(np.abs(np.diff(run.d) / dt)))
    rho = float(np.max(np.abs(np.diff(run.gain) / dt)))
    big_m = float(np.max(np.abs(run.x2)))
    l_min = float(np.min(run.gain))
    return (psi + rho * big_m) / l_min, l_min


def hold(h: float) -> Callable[[float], RefPoint]:
    return lambda _t: RefPoint(h, 0.0, 0.0)


def wave_ref(t: float) -> RefPoint:
    a, w = 5.0, 0.2
    return RefPoint(a * math.sin(w * t), a * w * math.cos(w * t), -a * w * w * math.sin(w * t))


def sine_d(t: float) -> float:
    return 1.5 * math.sin(0.5 * t)


def const_d(_t: float) -> float:
    return 0.8


# ---- the observer ----------------------------------------------------------------------


@pytest.mark.parametrize("name, d, ref", [
    ("constant d, moving reference", const_d, wave_ref),
    ("sinusoidal d, moving reference", sine_d, wave_ref),
    ("sinusoidal d, held reference", sine_d, hold(0.0)),
])
def test_estimation_error_ends_inside_eq19_bound(name: str, d: Signal,
                                                 ref: Callable[[float], RefPoint]) -> None:
    """Given Eq. 14 with a known disturbance and the quasi-adaptive NDO (L0 2, Kh 0.3,
    Khd 0.05), when flown with the NDO-backstepping law, then |d - d_hat| stays under the
    comparison envelope |d~(0)| exp(-L_min t) + delta and, after 20 s, inside Eq. 19's delta =
    (psi + rho M) / L_min computed from the simulated signals; and d_hat follows d."""
    run = simulate(d, ref)
    delta, l_min = eq19_delta(run)
    d_tilde = np.abs(run.d_tilde)
    envelope = d_tilde[0] * np.exp(-l_min * run.t) + delta
    assert np.all(d_tilde <= envelope + 1e-9), name
    late = run.t >= 20.0
    assert float(np.max(d_tilde[late])) <= delta, name
    assert float(np.max(d_tilde[late])) < 0.6 * delta, name  # the bound is not tight here
    if np.ptp(run.d) > 0:
        rms = float(np.sqrt(np.mean(run.d_tilde[late] ** 2) / np.mean(run.d[late] ** 2)))
        assert rms < 0.4, name  # the estimate follows a 0.5 rad/s disturbance


def test_constant_disturbance_is_estimated_exactly_once_settled() -> None:
    """Given a constant d = 0.8 m/s^2 and a held reference, when the loop settles, then
    d_hat -> d (|d~| < 1e-6 after 30 s) and the height error -> 0."""
    run = simulate(const_d, hold(0.0), duration=30.0)
    assert abs(run.d_tilde[-1]) < 1e-6
    assert abs(run.e1[-1]) < 1e-6
    assert abs(run.d_tilde[0]) == pytest.approx(0.8)


def test_constant_gain_error_decays_exactly_as_eq16() -> None:
    """Given a constant gain (Kh = Khd = 0: L = L0, the LDO) and constant d, when simulated,
    then Eq. 16 reduces to d~dot = -L0 d~, so d~(t) = d~(0) exp(-L0 t) (rel. 1e-6)."""
    run = simulate(const_d, wave_ref, l0=1.5, kh=0.0, khd=0.0, duration=5.0)
    np.testing.assert_allclose(run.d_tilde, 0.8 * np.exp(-1.5 * run.t), rtol=1e-6, atol=1e-12)


def test_constant_gain_sinusoid_lag_matches_first_order_filter() -> None:
    """Given L = L0 and d = A sin(w t), when settled, then d~ is the first-order response to
    d_dot = A w cos(w t): amplitude A w / sqrt(L0^2 + w^2) (within 1 %)."""
    l0, a, w = 2.0, 1.5, 0.5
    run = simulate(sine_d, wave_ref, l0=l0, kh=0.0, khd=0.0, duration=40.0)
    late = run.t >= 20.0
    amplitude = math.sqrt(2.0 * float(np.mean(run.d_tilde[late] ** 2)))
    assert amplitude == pytest.approx(a * w / math.hypot(l0, w), rel=0.01)


@settings(max_examples=200, deadline=None)
@given(l0=st.floats(0.01, 50.0), kh=st.floats(0.0, 10.0), khd=st.floats(0.0, 10.0),
       e=st.floats(-1e3, 1e3), hdot=st.floats(-1e3, 1e3))
def test_ndo_gain_is_eq20(l0: float, kh: float, khd: float, e: float, hdot: float) -> None:
    """Given any gains and state, when L is computed, then it is Eq. 20: in (0, L0], equal to
    L0 at zero error and rate, and not larger for a larger |e| or |hdot|."""
    gain = ndo_gain(l0, kh, khd, e, hdot)
    assert gain == pytest.approx(l0 / ((1 + kh * abs(e)) * (1 + khd * abs(hdot))), rel=1e-12)
    assert 0.0 < gain <= l0
    assert ndo_gain(l0, kh, khd, 0.0, 0.0) == l0
    assert ndo_gain(l0, kh, khd, 2 * e, hdot) <= gain
    assert ndo_gain(l0, kh, khd, e, -2 * hdot) <= gain


@settings(max_examples=200, deadline=None)
@given(z=st.floats(-100, 100), gain=st.floats(0.01, 10), x2=st.floats(-50, 50),
       f=st.floats(-50, 50), g=st.floats(-1, 1), u=st.floats(0, 800), d=st.floats(-10, 10),
       d_dot=st.floats(-10, 10))
def test_ndo_error_dynamics_are_eq16(z: float, gain: float, x2: float, f: float, g: float,
                                     u: float, d: float, d_dot: float) -> None:
    """Given any observer state and a constant L, when d_hat = z + L x2 is differentiated with
    x2dot = f + g u + d, then d~dot = d_dot - L d~ (Eq. 16 with Ldot = 0)."""
    d_hat_dot = ndo_z_rate(z, gain, x2, f, g, u) + gain * (f + g * u + d)
    d_tilde = d - (z + gain * x2)
    scale = 1.0 + gain * (abs(z) + gain * abs(x2) + abs(f) + abs(g * u) + abs(d))
    assert d_dot - d_hat_dot == pytest.approx(d_dot - gain * d_tilde, abs=1e-12 * scale)


def test_controller_ndo_starts_at_zero_and_uses_eq20() -> None:
    """Given the NDOAB controller, when it first updates, then d_hat = 0 (spec: d_hat(0) = 0)
    and its gain is Eq. 20 with the Table 4 level-7 Kh / Khd."""
    ctrl = Controller(ParamSet(for_paper("ndoab", 7)))
    s = Sensors(0.0, 48.0, -1.5, 25.0, 0.0, math.radians(4.0), 0.0)
    _, dbg = ctrl.update(s, RefPoint(50.0, 0.0, 0.0), 0.01)
    assert dbg.d_hat_m_s2 == 0.0
    assert dbg.ndo_gain == pytest.approx(2.0 / ((1 + 0.3 * 2.0) * (1 + 0.05 * 1.5)), rel=1e-12)
    _, dbg2 = ctrl.update(s._replace(t_s=0.01), RefPoint(50.0, 0.0, 0.0), 0.01)
    assert dbg2.d_hat_m_s2 != 0.0


# ---- backstepping ----------------------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(x1=st.floats(-100, 100), x2=st.floats(-20, 20), r=st.floats(-100, 100),
       rd=st.floats(-20, 20), rdd=st.floats(-10, 10), k1=st.floats(0.1, 20),
       k2=st.floats(0.1, 20), f=st.floats(-50, 50),
       g=st.floats(0.001, 2.0) | st.floats(-2.0, -0.001))
def test_backstepping_lyapunov_identity(x1: float, x2: float, r: float, rd: float, rdd: float,
                                        k1: float, k2: float, f: float, g: float) -> None:
    """Given any state, reference and gains, when u = backstepping_u (d = d_hat = 0) drives
    x2dot = f + g u, then Vdot = e1 e1dot + e2 e2dot equals -K1 e1^2 - K2 e2^2 exactly
    (rounding only), with e1 = r - x1, e2 = x2 - rdot - K1 e1."""
    e1 = r - x1
    e2 = x2 - rd - k1 * e1
    u = backstepping_u(f, g, e1, e2, rdd, 0.0, k1, k2)
    x2dot = f + g * u
    e1dot = rd - x2
    e2dot = x2dot - rdd - k1 * e1dot
    vdot = e1 * e1dot + e2 * e2dot
    scale = (1.0 + abs(e1) + abs(e2)) * (1.0 + abs(f) + abs(rdd) + k1 * k1 * abs(e1)
                                         + (k1 + k2) * abs(e2) + abs(x2) + abs(rd) + abs(e1))
    assert vdot == pytest.approx(-k1 * e1 * e1 - k2 * e2 * e2, abs=1e-12 * scale)


def test_backstepping_lyapunov_decreases_monotonically_without_disturbance() -> None:
    """Given the exact double-integrator model (nonlinear f, d = 0) tracking a sinusoid from a
    1 m error, when the backstepping law is closed (no estimate), then V = (e1^2 + e2^2) / 2
    never increases and stays under V(0) exp(-2 min(K1, K2) t)."""
    run = simulate(lambda _t: 0.0, wave_ref, use_d_hat=False, duration=8.0, dt=1e-3)
    v = 0.5 * (run.e1**2 + run.e2**2)
    assert v[0] > 0.1
    assert np.all(np.diff(v) <= 1e-15)
    assert np.all(v <= v[0] * np.exp(-2 * min(K1, K2) * run.t) * (1 + 1e-6) + 1e-18)
    assert v[-1] < 1e-12 * v[0]


def test_without_estimate_a_disturbance_leaves_a_steady_error() -> None:
    """Given a constant d and the plain backstepping law (d_hat = 0), when settled, then the
    error is the static offset e1 = -d / (1 + K1 K2) (the NDO is what removes it)."""
    run = simulate(const_d, hold(0.0), use_d_hat=False, duration=20.0)
    assert run.e1[-1] == pytest.approx(-0.8 / (1 + K1 * K2), rel=1e-6)
