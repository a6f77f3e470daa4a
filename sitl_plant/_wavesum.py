"""The sea's wave sum compiled with numba: the only copy of spec section 2's sum at a point
(``sitl_plant._core`` calls it each frame; ``WaveField.elevation``/``at`` call it directly).

Bit-identity with the numpy code it replaced: ``eta`` is added in numpy's pairwise order
(:func:`_pairwise_sum`), its rates by ``np.dot``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray


# --- waves: the sea's components -----------------------------------------------------------
class WaveComponents(NamedTuple):
    """The sea's components as the compiled wave sum takes them (each a contiguous (N,)
    array; ``WaveField.components`` makes them, rows of one (5, N) block)."""

    amplitude_m: NDArray[np.float64]
    omega_rad_s: NDArray[np.float64]
    phase_rad: NDArray[np.float64]
    k_rad_m: NDArray[np.float64]
    """The wavenumber w^2 / g."""
    kappa_k_rad_m: NDArray[np.float64]
    """kappa_i k_i: each component's kappa_i = -cos(beta_i) (+1 head, -1 following, 0 beam or
    the fixed point; ``WaveField.kappa``) times its wavenumber."""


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
def wave_point(waves: WaveComponents, t_s: float, x_m: float, xdot_m_s: float,
               xddot_m_s2: float) -> tuple[float, float, float]:
    """The wave sum of spec section 2, once: (eta, eta_dot, eta_ddot) seen at time ``t_s`` by
    a point at ``x_m`` moving at ``xdot_m_s`` with acceleration ``xddot_m_s2`` (m, m/s, m/s^2).

    eta = sum a_i cos(p_i), p_i = w_i t + kappa_i k_i x + phi_i (Eq. 6 with encounter, each
    component at its own direction: sitl_plant/waves.py), and along the path
    eta_dot = -sum a_i r_i sin(p_i), r_i = w_i + kappa_i k_i xdot,
    eta_ddot = -sum a_i r_i^2 cos(p_i) - xddot sum a_i kappa_i k_i sin(p_i).
    For kappa_i all +1 or all -1 this is bit for bit the sum with one kappa outside,
    ``kappa xddot sum a_i k_i sin(p_i)`` (kappa k is then exactly +-k, and a dot product with a
    negated vector is the exact negation); the term is skipped when xddot = 0.
    """
    a, w, ph, kk = waves.amplitude_m, waves.omega_rad_s, waves.phase_rad, waves.kappa_k_rad_m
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
    if xddot_m_s2 != 0.0:
        eta_ddot = eta_ddot - xddot_m_s2 * np.dot(as_, kk)
    return eta, eta_dot, eta_ddot


@njit(cache=True)
def wave_points(waves: WaveComponents, t_s: NDArray[np.float64], x_m: NDArray[np.float64],
                xdot_m_s: NDArray[np.float64], xddot_m_s2: NDArray[np.float64],
                out: NDArray[np.float64]) -> None:
    """:func:`wave_point` at each of the (1-D, equally long) points; ``out`` is (n, 3)."""
    for j in range(t_s.shape[0]):
        out[j, 0], out[j, 1], out[j, 2] = wave_point(waves, t_s[j], x_m[j], xdot_m_s[j],
                                                     xddot_m_s2[j])


@njit(cache=True)
def wave_elevation(waves: WaveComponents, t_s: float, x_m: float,
                   scratch: NDArray[np.float64]) -> float:
    """:func:`wave_point`'s eta alone (the same terms, the same pairwise order: the same
    bits), at time ``t_s`` and along-track ``x_m``; ``scratch`` has one slot per component
    (a caller evaluating many points allocates it once)."""
    a, w, ph, kk = waves.amplitude_m, waves.omega_rad_s, waves.phase_rad, waves.kappa_k_rad_m
    n = a.shape[0]
    for i in range(n):
        scratch[i] = a[i] * math.cos(w[i] * t_s + kk[i] * x_m + ph[i])
    return _pairwise_sum(scratch, 0, n)


@njit(cache=True)
def wave_elevations(waves: WaveComponents, t_s: float, x_m: NDArray[np.float64],
                    terms: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """:func:`wave_elevation` at each along-track ``x_m[j]`` at time ``t_s`` into ``out[j]``,
    the same bits: each term ``a_i cos(p_i)`` computed as there and each point's terms added
    in the same pairwise order; only the order in which the terms are computed differs (a
    component at a time over the points: neighbouring points' phases are close, libm's
    branches predictable). ``terms`` is (len(x_m), components), scratch."""
    a, w, ph, kk = waves.amplitude_m, waves.omega_rad_s, waves.phase_rad, waves.kappa_k_rad_m
    n = a.shape[0]
    for i in range(n):
        for j in range(x_m.shape[0]):
            terms[j, i] = a[i] * math.cos(w[i] * t_s + kk[i] * x_m[j] + ph[i])
    for j in range(x_m.shape[0]):
        out[j] = _pairwise_sum(terms[j], 0, n)
