"""Deterministic sea-wave prediction (issue 23): the surface along the track, estimated from
the forward-looking sensor's scans and propagated by linear wave theory to the aircraft's
future positions. Sans-I/O and compiled (numba), on named records.

The model (:data:`MODEL`) is a bank of linear long-crested components along the track x,
each of both directions of travel, with the deep-water dispersion omega^2 = g k:

    eta(x, t) = mean + sum_j [a_j cos(p_j) + b_j sin(p_j)],
    p_j = omega_j (t - t_fit) + kx_j (x - x_fit),  kx_j = +k_j (travelling to -x: a head sea
    for an aircraft flying +x, the plant's kappa = +1) or -k_j (to +x: following),

k_j equally spaced in [k_lo, k_hi]. The amplitudes are fitted by regularised least squares
(ridge, Cholesky on the normal equations, in plain loops: the same bits in every process)
on the samples of the last ``window_scans`` scans, placed with the inertial height and the
along-track position of the frame each was taken at; a fit every ``fit_every`` scans. The
ground speed is the along-track distance between the newest and the oldest scan of the
window over their time.

The predictable zone (Naaijen, Trulsen and Blondel-Couprie 2014, "Limits to the extent of
the spatio-temporal domain for deterministic wave prediction", Int. Shipbuilding Progress
61): information travels at the group speeds cg = g / (2 omega) of the bank, [cg_min,
cg_max]. For an aircraft at ground speed U whose newest scan covered ranges [r0, r1]
ahead, waves met head-on are known at its position for a time after the scan up to
r1 / (U + cg_max), waves from behind up to r1 / (U - cg_min) (U > cg_min); the model keeps
the smaller as ``horizon_s`` (after ``t_last_s``) and :func:`surface_along` says whether a
time is inside it. The lower bound (the present) is covered when the window is older than
r0 / (U + cg_min) (a few tenths of a second at the defaults).

:func:`surface_jets` (and :func:`surface_along`) evaluates the model along a straight path
at the ground speed, with an
optional zero-phase low-pass on the encounter frequency r_j = omega_j + kx_j U (each
component scaled by 1 / (1 + (r_j / wc)^4): the reference of a law cannot follow what the
airframe cannot; a preview is non-causal, so the shaping costs no phase).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from seaskim.layout import Record, Records

G_M_S2 = 9.80665  # the same g as seaskim.airframe (not imported: the model is the sea's)
MAX_FREQ = 24
"""Most wavenumbers of the bank (each of both directions)."""
N_COMP = 2 * MAX_FREQ
MAX_SCANS = 16
MAX_POINTS = 56
_F8, _I8, _B = np.float64, np.int64, np.bool_

MODEL = np.dtype([
    ("valid", _B),  # a fit exists
    ("fits", _I8),  # fits made so far
    ("t_fit_s", _F8), ("x_fit_m", _F8),  # the phase origin
    ("t_last_s", _F8),  # the newest scan's time
    ("u_m_s", _F8),  # the ground speed along the track
    ("horizon_s", _F8),  # the predictable zone's end after t_last_s (module doc)
    ("mean_m", _F8),  # the mean level (INS frame)
    ("resid_rms_m", _F8),  # the fit's residual RMS
    ("n", _I8),  # components used (2 n_freq)
    ("omega_rad_s", _F8, (N_COMP,)), ("kx_rad_m", _F8, (N_COMP,)),
    ("a_m", _F8, (N_COMP,)), ("b_m", _F8, (N_COMP,)),
    # the fit before, in this fit's phase origin, faded out over blend_s from blend_t0_s
    ("mean_old_m", _F8), ("a_old_m", _F8, (N_COMP,)), ("b_old_m", _F8, (N_COMP,)),
    ("blend_t0_s", _F8), ("blend_s", _F8),
], align=True)
"""The fitted sea (module doc); in the controller's state as ``s.pv``."""

CONFIG = np.dtype([
    ("n_freq", _I8), ("k_lo_rad_m", _F8), ("k_hi_rad_m", _F8), ("window_scans", _I8),
    ("fit_every", _I8), ("ridge", _F8), ("min_points", _I8), ("blend_s", _F8)], align=True)
"""The predictor's settings (:class:`PredictorParams`)."""

STATE = np.dtype([
    ("count", _I8), ("head", _I8), ("since_fit", _I8), ("scans", _I8),
    ("t_s", _F8, (MAX_SCANS,)), ("x_m", _F8, (MAX_SCANS,)), ("r0_m", _F8, (MAX_SCANS,)),
    ("dr_m", _F8, (MAX_SCANS,)), ("n", _I8, (MAX_SCANS,)),
    ("z_m", _F8, (MAX_SCANS, MAX_POINTS)),  # the surface, INS frame (h_cal + sample)
], align=True)
"""The scans of the window, a ring (``head`` the next slot)."""


@dataclass(frozen=True)
class PredictorParams:
    """The predictor's settings: the bank k in [k_lo, k_hi] (rad/m) with n_freq wavenumbers
    of each direction, the window (scans), a fit every ``fit_every`` scans, the ridge (per
    sample: lambda = ridge x samples)."""

    n_freq: int = 16
    k_lo_rad_m: float = 0.02
    k_hi_rad_m: float = 0.6
    window_scans: int = 8
    fit_every: int = 2
    ridge: float = 0.01
    min_points: int = 60
    blend_s: float = 0.0
    """A new fit fades in over this long (s; 0: at once), so the surface flown has no jump."""

    def __post_init__(self) -> None:
        if not 1 <= self.n_freq <= MAX_FREQ:
            raise ValueError(f"n_freq must be in [1, {MAX_FREQ}], got {self.n_freq}")
        if not 0.0 < self.k_lo_rad_m < self.k_hi_rad_m:
            raise ValueError("the bank needs 0 < k_lo < k_hi")
        if not 2 <= self.window_scans <= MAX_SCANS:
            raise ValueError(f"window_scans must be in [2, {MAX_SCANS}]")
        if self.fit_every < 1 or not self.ridge > 0.0:
            raise ValueError("fit_every must be >= 1 and ridge > 0")

    def config(self) -> Records:
        c = np.zeros(1, CONFIG)
        r = c[0]
        r["n_freq"], r["k_lo_rad_m"], r["k_hi_rad_m"] = self.n_freq, self.k_lo_rad_m, \
            self.k_hi_rad_m
        r["window_scans"], r["fit_every"], r["ridge"] = self.window_scans, self.fit_every, \
            self.ridge
        r["min_points"] = self.min_points
        r["blend_s"] = self.blend_s
        return c


def new_state() -> Records:
    return np.zeros(1, STATE)


def new_model() -> Records:
    return np.zeros(1, MODEL)


@njit(cache=True)
def _cholesky_solve(a: NDArray[np.float64], b: NDArray[np.float64], n: int) -> bool:
    """Solve a x = b (a symmetric positive definite, its lower triangle used) in place: b
    gets x. False (b untouched beyond use) if a is not positive definite."""
    for j in range(n):
        d = a[j, j]
        for k in range(j):
            d -= a[j, k] * a[j, k]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        a[j, j] = d
        for i in range(j + 1, n):
            s = a[i, j]
            for k in range(j):
                s -= a[i, k] * a[j, k]
            a[i, j] = s / d
    for i in range(n):  # L y = b
        s = b[i]
        for k in range(i):
            s -= a[i, k] * b[k]
        b[i] = s / a[i, i]
    for i in range(n - 1, -1, -1):  # L^T x = y
        s = b[i]
        for k in range(i + 1, n):
            s -= a[k, i] * b[k]
        b[i] = s / a[i, i]
    return True


@njit(cache=True)
def predictor_reset(st: Records, model: Records) -> None:
    """Forget the scans and the fit."""
    s, m = st[0], model[0]
    s.count, s.head, s.since_fit, s.scans = 0, 0, 0, 0
    m.valid, m.fits, m.n = False, 0, 0


@njit(cache=True)
def predictor_scan(cfg: Records, st: Records, model: Records, t_s: float, x_m: float,
                   h_cal_m: float, r0_m: float, dr_m: float,
                   z_rel_m: NDArray[np.float64]) -> bool:
    """Add a scan taken at ``t_s`` by an aircraft at ``x_m`` (along track) and ``h_cal_m``
    (INS): sample j is the surface ``z_rel_m[j]`` (m, relative to the sensor; NaN: none) at
    range ``r0_m + j dr_m``. Refits every ``fit_every`` scans; True if it did."""
    c, s = cfg[0], st[0]
    if not (math.isfinite(t_s) and math.isfinite(x_m) and math.isfinite(h_cal_m)):
        return False
    if s.count > 0:  # time going backwards (a reset): start again
        last = (s.head - 1) % MAX_SCANS
        if t_s <= s.t_s[last]:
            predictor_reset(st, model)
    i = s.head
    n = min(z_rel_m.shape[0], MAX_POINTS)
    s.t_s[i], s.x_m[i], s.r0_m[i], s.dr_m[i], s.n[i] = t_s, x_m, r0_m, dr_m, n
    for j in range(n):
        s.z_m[i, j] = h_cal_m + z_rel_m[j]
    s.head = (i + 1) % MAX_SCANS
    s.count = min(s.count + 1, c.window_scans)
    s.scans += 1
    s.since_fit += 1
    if s.since_fit < c.fit_every or s.count < 2:
        model[0].t_last_s = t_s if model[0].valid else model[0].t_last_s
        return False
    s.since_fit = 0
    return predictor_fit(cfg, st, model)


@njit(cache=True)
def _fade(m: Record, t_s: float) -> tuple[float, float, float]:
    """The weight of the newest fit at ``t_s`` while fading in from the one before (a
    smoothstep over ``blend_s``: 1 after it, or without a fade) and its two rates."""
    if m.blend_s <= 0.0:
        return 1.0, 0.0, 0.0
    tau = (t_s - m.blend_t0_s) / m.blend_s
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    d = m.blend_s
    return tau * tau * (3.0 - 2.0 * tau), 6.0 * tau * (1.0 - tau) / d, (6.0 - 12.0 * tau) / (
        d * d)


@njit(cache=True)
def _blended_coeffs(m: Record, p: int, t_s: float) -> tuple[float, float]:
    """Component p's (a, b) at ``t_s`` in the current phase origin, faded."""
    w = _fade(m, t_s)[0]
    return (w * m.a_m[p] + (1.0 - w) * m.a_old_m[p],
            w * m.b_m[p] + (1.0 - w) * m.b_old_m[p])


@njit(cache=True)
def _blended_at(m: Record, t_s: float) -> float:
    """The faded mean level at ``t_s``."""
    w = _fade(m, t_s)[0]
    return w * m.mean_m + (1.0 - w) * m.mean_old_m


@njit(cache=True)
def _normal_sums(phi: NDArray[np.float64], zs: NDArray[np.float64], n_pts: int,
                 gram: NDArray[np.float64], rhs: NDArray[np.float64]) -> None:
    """The least-squares normal equations of the samples: the lower triangle of gram +=
    phi^T phi and rhs += phi^T z (phi (n_pts, nu), a sample's basis a row), each element's
    terms added in the samples' order. Four samples a pass: each element is loaded once for
    the four products, added one after the other (the same roundings, so the same bits, as a
    sample at a time), the Gram's rows streamed a quarter as often."""
    nu = phi.shape[1]
    r = 0
    while r + 4 <= n_pts:
        p0, p1, p2, p3 = phi[r], phi[r + 1], phi[r + 2], phi[r + 3]
        z0, z1, z2, z3 = zs[r], zs[r + 1], zs[r + 2], zs[r + 3]
        for a in range(nu):
            f0, f1, f2, f3 = p0[a], p1[a], p2[a], p3[a]
            rhs[a] = (((rhs[a] + f0 * z0) + f1 * z1) + f2 * z2) + f3 * z3
            g = gram[a]
            for b in range(a + 1):
                g[b] = (((g[b] + f0 * p0[b]) + f1 * p1[b]) + f2 * p2[b]) + f3 * p3[b]
        r += 4
    while r < n_pts:  # the last few
        p0 = phi[r]
        for a in range(nu):
            f0 = p0[a]
            rhs[a] += f0 * zs[r]
            g = gram[a]
            for b in range(a + 1):
                g[b] += f0 * p0[b]
        r += 1


@njit(cache=True)
def predictor_fit(cfg: Records, st: Records, model: Records) -> bool:
    """Fit the bank to the window's samples (module doc); False if too few samples or the
    system is singular (the model is then left as it was)."""
    c, s, m = cfg[0], st[0], model[0]
    nf = c.n_freq
    nc = 2 * nf
    nu = 1 + 2 * nc  # the mean, then (a_j, b_j)
    newest = (s.head - 1) % MAX_SCANS
    oldest = (s.head - s.count) % MAX_SCANS
    t0, x0 = s.t_s[newest], s.x_m[newest]
    omega = np.empty(nc)
    kx = np.empty(nc)
    for j in range(nf):
        k = c.k_lo_rad_m + (c.k_hi_rad_m - c.k_lo_rad_m) * j / max(nf - 1, 1)
        w = math.sqrt(G_M_S2 * k)
        omega[2 * j], kx[2 * j] = w, k
        omega[2 * j + 1], kx[2 * j + 1] = w, -k
    # the samples (oldest scan first), each placed relative to the phase origin
    dts = np.empty(MAX_SCANS * MAX_POINTS)
    dxs = np.empty(MAX_SCANS * MAX_POINTS)
    zs = np.empty(MAX_SCANS * MAX_POINTS)
    n_pts = 0
    zz = 0.0
    for q in range(s.count):
        i = (oldest + q) % MAX_SCANS
        dt = s.t_s[i] - t0
        for j in range(s.n[i]):
            z = s.z_m[i, j]
            if not math.isfinite(z):
                continue
            dts[n_pts] = dt
            dxs[n_pts] = s.x_m[i] + s.r0_m[i] + j * s.dr_m[i] - x0
            zs[n_pts] = z
            zz += z * z
            n_pts += 1
    if n_pts < c.min_points:
        return False
    # the basis at each sample, a row each: (1, cos p_0, sin p_0, cos p_1, ...), taken a
    # component at a time (neighbouring samples' phases close: libm's branches predictable)
    phi = np.empty((n_pts, nu))
    for r in range(n_pts):
        phi[r, 0] = 1.0
    for p in range(nc):
        for r in range(n_pts):
            ph = omega[p] * dts[r] + kx[p] * dxs[r]
            phi[r, 1 + 2 * p] = math.cos(ph)
            phi[r, 2 + 2 * p] = math.sin(ph)
    gram = np.zeros((nu, nu))
    rhs = np.zeros(nu)
    _normal_sums(phi, zs, n_pts, gram, rhs)
    lam = c.ridge * n_pts
    for a in range(1, nu):
        gram[a, a] += lam
    gram[0, 0] += 1e-9 * n_pts
    x = rhs.copy()
    if not _cholesky_solve(gram, x, nu):
        return False
    # residual: z'z - 2 x'rhs + x'G0 x, with G0 the unregularised Gram: from the normal
    # equations (G0 + L) x = rhs, z'z - x'rhs - x'L x
    reg = 1e-9 * n_pts * x[0] * x[0]
    for a in range(1, nu):
        reg += lam * x[a] * x[a]
    ss = 0.0
    for a in range(nu):
        ss += x[a] * rhs[a]
    res = zz - ss - reg
    m.resid_rms_m = math.sqrt(max(res, 0.0) / n_pts)
    blend = m.valid and m.n == nc and c.blend_s > 0.0
    if blend:  # the sea as flown until now, in the new phase origin, to fade from
        eta_old = _blended_at(m, t0)  # where the fade before had got to
        m.mean_old_m = eta_old
        for p in range(nc):
            a_now, b_now = _blended_coeffs(m, p, t0)
            shift = omega[p] * (t0 - m.t_fit_s) + kx[p] * (x0 - m.x_fit_m)
            cs, sn = math.cos(shift), math.sin(shift)
            # a cos(q + shift) + b sin(q + shift) = (a cs + b sn) cos q + (b cs - a sn) sin q
            m.a_old_m[p] = a_now * cs + b_now * sn
            m.b_old_m[p] = b_now * cs - a_now * sn
        m.blend_t0_s, m.blend_s = t0, c.blend_s
    else:
        m.blend_s = 0.0
    m.mean_m = x[0]
    m.n = nc
    for p in range(nc):
        m.omega_rad_s[p], m.kx_rad_m[p] = omega[p], kx[p]
        m.a_m[p], m.b_m[p] = x[1 + 2 * p], x[2 + 2 * p]
    m.t_fit_s, m.x_fit_m, m.t_last_s = t0, x0, t0
    span = s.t_s[newest] - s.t_s[oldest]
    u = (s.x_m[newest] - s.x_m[oldest]) / span if span > 0.0 else 0.0
    m.u_m_s = u
    cg_max = 0.5 * G_M_S2 / math.sqrt(G_M_S2 * c.k_lo_rad_m)
    cg_min = 0.5 * G_M_S2 / math.sqrt(G_M_S2 * c.k_hi_rad_m)
    r1 = s.r0_m[newest] + (s.n[newest] - 1) * s.dr_m[newest]
    head = r1 / (u + cg_max) if u + cg_max > 0.0 else 0.0
    follow = r1 / (u - cg_min) if u > cg_min else head
    m.horizon_s = min(head, follow)
    m.valid = True
    m.fits += 1
    return True


@njit(cache=True)
def surface_jets(model: Records, t_s: float, x_m: float, u_m_s: float, wc_rad_s: float
                 ) -> tuple[float, float, float, float, float, bool]:
    """:func:`surface_jets_rec` of a one-element :data:`MODEL` array."""
    return surface_jets_rec(model[0], t_s, x_m, u_m_s, wc_rad_s)


@njit(cache=True)
def inside_zone(m: Record, t_s: float) -> bool:
    """Whether ``t_s`` is inside the predictable zone of the fit ``m`` (module doc; False
    without a fit)."""
    return m.valid and t_s - m.t_last_s <= m.horizon_s


@njit(cache=True)
def surface_jets_rec(m: Record, t_s: float, x_m: float, u_m_s: float, wc_rad_s: float
                     ) -> tuple[float, float, float, float, float, bool]:
    """The model's surface (INS frame) at ``x_m`` at ``t_s`` seen moving along the track at
    ``u_m_s`` and its first four time derivatives along that path: (eta, its rate,
    acceleration, jerk and snap, inside the predictable zone); each component shaped by the
    zero-phase 1 / (1 + (r / wc)^4), r its encounter frequency, when ``wc_rad_s`` > 0
    (module doc). Outside the zone the values are the model's all the same; NaN without a
    fit. ``m`` a :data:`MODEL` record (the controller's ``s.pv``)."""
    _, d0, d1, d2, d3, d4, inside = surface_jets_both_rec(m, t_s, x_m, u_m_s, wc_rad_s)
    return d0, d1, d2, d3, d4, inside


@njit(cache=True)
def surface_jets_both_rec(m: Record, t_s: float, x_m: float, u_m_s: float, wc_rad_s: float
                          ) -> tuple[float, float, float, float, float, float, bool]:
    """(eta unshaped, then :func:`surface_jets_rec`'s six): the surface as fitted and as
    shaped by ``wc_rad_s``, from one evaluation of each component's phase (the unshaped eta
    is bit for bit :func:`surface_jets_rec`'s with ``wc_rad_s`` 0)."""
    if not m.valid:
        return math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, False
    dt = t_s - m.t_fit_s
    dx = x_m - m.x_fit_m
    # the fade itself is left out of the rates: a correction of a few cm over blend_s, not a
    # motion of the sea (its rates would put the fits' differences into the feed-forward)
    w = _fade(m, t_s)[0]
    d0 = w * m.mean_m + (1.0 - w) * m.mean_old_m
    raw0 = d0
    d1 = d2 = d3 = d4 = 0.0
    for p in range(m.n):
        r = m.omega_rad_s[p] + m.kx_rad_m[p] * u_m_s
        g = 1.0
        if wc_rad_s > 0.0:
            q = r / wc_rad_s
            q2 = q * q
            g = 1.0 / (1.0 + q2 * q2)
        ph = m.omega_rad_s[p] * dt + m.kx_rad_m[p] * dx
        cs, sn = math.cos(ph), math.sin(ph)
        a = w * m.a_m[p] + (1.0 - w) * m.a_old_m[p]
        b = w * m.b_m[p] + (1.0 - w) * m.b_old_m[p]
        raw = a * cs + b * sn
        e = g * raw
        e1 = g * r * (b * cs - a * sn)
        r2 = r * r
        raw0 += raw
        d0 += e
        d1 += e1
        d2 -= r2 * e
        d3 -= r2 * e1
        d4 += r2 * r2 * e
    return raw0, d0, d1, d2, d3, d4, inside_zone(m, t_s)


@njit(cache=True)
def mean_level_rec(m: Record, t_s: float) -> float:
    """The model's mean surface level (INS frame) at ``t_s``, faded like its components (m;
    NaN without a fit)."""
    return _blended_at(m, t_s) if m.valid else math.nan


@njit(cache=True)
def residual_hs_rec(m: Record, t_s: float, u_m_s: float, wc_rad_s: float) -> float:
    """4 sigma of the part of the model's surface that the shaping by ``wc_rad_s`` leaves out
    (m; NaN without a fit): each component's (1 - g) a over the track at ``u_m_s``, g =
    1 / (1 + (r / wc)^4) as in :func:`surface_jets_rec`, summed in variance ((1 - g)^2 (a^2 +
    b^2) / 2). The significant height of the waves a path above the shaped surface does not
    follow: 0 with ``wc_rad_s`` <= 0 (nothing shaped), the model's whole Hs as wc -> 0."""
    if not m.valid:
        return math.nan
    if wc_rad_s <= 0.0:
        return 0.0
    var = 0.0
    for p in range(m.n):
        q = (m.omega_rad_s[p] + m.kx_rad_m[p] * u_m_s) / wc_rad_s
        q2 = q * q
        lo = 1.0 - 1.0 / (1.0 + q2 * q2)
        a, b = _blended_coeffs(m, p, t_s)
        var += 0.5 * lo * lo * (a * a + b * b)
    return 4.0 * math.sqrt(var)


@njit(cache=True)
def surface_along(model: Records, t_s: float, x_m: float, u_m_s: float, wc_rad_s: float
                  ) -> tuple[float, float, float, bool]:
    """(eta, its rate, its acceleration, inside) of :func:`surface_jets`."""
    d0, d1, d2, _, _, inside = surface_jets(model, t_s, x_m, u_m_s, wc_rad_s)
    return d0, d1, d2, inside


class Predictor:
    """The predictor on its own arrays (tests, tools): :func:`predictor_scan` and
    :func:`surface_along` wrapped."""

    def __init__(self, params: PredictorParams | None = None,
                 model: Records | None = None) -> None:
        self.params = params or PredictorParams()
        self.cfg = self.params.config()
        self.state = new_state()
        self.model = new_model() if model is None else model

    def scan(self, t_s: float, x_m: float, h_cal_m: float, r0_m: float, dr_m: float,
             z_rel_m: NDArray[np.float64]) -> bool:
        return bool(predictor_scan(self.cfg, self.state, self.model, t_s, x_m, h_cal_m, r0_m,
                                   dr_m, np.ascontiguousarray(z_rel_m, np.float64)))

    def reset(self) -> None:
        predictor_reset(self.state, self.model)

    def at(self, t_s: float, x_m: float, u_m_s: float | None = None, wc_rad_s: float = 0.0
           ) -> tuple[float, float, float, bool]:
        u = float(self.model[0]["u_m_s"]) if u_m_s is None else u_m_s
        e, r, a, ok = surface_along(self.model, t_s, x_m, u, wc_rad_s)
        return float(e), float(r), float(a), bool(ok)


def warm_predictor() -> None:
    """Compile (or load from numba's cache) the predictor's entry points: a scan arriving
    mid-flight must not wait for the compiler."""
    pred = Predictor(PredictorParams(fit_every=1, min_points=2))
    z = np.full(4, -15.0)
    pred.scan(0.0, 0.0, 15.0, 10.0, 2.0, z)
    pred.scan(0.2, 5.0, 15.0, 10.0, 2.0, z)
    pred.at(0.3, 7.5)
    pred.reset()
