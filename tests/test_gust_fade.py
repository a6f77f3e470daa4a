"""The lift laws' NDO gust fade (LIFT_GUST_LO / LIFT_GUST_HI; docs/paper-notes.md 41): the
fraction of the NDO's estimate ``ndoab-lift`` feeds forward, from the airspeed gusts' RMS
its speed loop measures.

The fade is checked on the compiled law against the formula, with s recomputed here from the
airspeeds fed in; a level-7 flight checks what it is for.
"""

from __future__ import annotations

import numpy as np
import pytest

from autopilot.control import Controller, Sensors
from autopilot.params import ParamSet, for_paper
from autopilot.reference import RefPoint
from seaskim import api

DT_S = 0.01
TAU_S = 30.0  # SPD_GUST_TAU's default


def _d_hat(params: dict[str, float], speeds: np.ndarray) -> np.ndarray:
    """The fed-forward d_hat of each step of ``ndoab-lift`` fed the airspeeds ``speeds`` (a
    slow climb at 15 m, so the observer has something to estimate)."""
    ctrl = Controller(ParamSet(for_paper("ndoab-lift") | params))
    out = np.empty(len(speeds))
    for i, v in enumerate(speeds):
        t = i * DT_S
        s = Sensors(t, 15.0 + 0.5 * np.sin(0.7 * t), 0.35 * np.cos(0.7 * t), float(v), 0.0,
                    0.07, 0.0)
        _, dbg = ctrl.update(s, RefPoint(15.0, 0.0, 0.0), DT_S)
        out[i] = dbg.d_hat_m_s2
    return out


def _gust_rms(speeds: np.ndarray, v_cmd: float = 25.0) -> np.ndarray:
    """s after each step: the RMS of V_cmd - V about its running mean (airspeed_command's
    filters, SPD_GUST_S0 0), with the floor off (V_cmd = CRUISE_SPD)."""
    a = DT_S / TAU_S
    m = ms = 0.0
    out = np.empty(len(speeds))
    for i, v in enumerate(speeds):
        e = v_cmd - v
        m += a * (e - m)
        ms += a * ((e - m) ** 2 - ms)
        out[i] = np.sqrt(ms)
    return out


def _gusty(amp_m_s: float, duration_s: float = 120.0) -> np.ndarray:
    t = np.arange(0.0, duration_s, DT_S)
    return 25.0 + amp_m_s * np.where((t % 2.0) < 1.0, 1.0, -1.0)


def test_no_fade_in_calm_air_and_none_by_default() -> None:
    """Given the fade 1-2 m/s, when the airspeed is steady (s 0), then d_hat is the no-fade
    law's to the bit; and LIFT_GUST_HI 0 (the default) feeds the whole estimate in gusts."""
    calm = np.full(3000, 25.0)
    full = _d_hat({}, calm)
    assert np.any(full != 0.0)
    assert np.array_equal(_d_hat({"LIFT_GUST_LO": 1.0, "LIFT_GUST_HI": 2.0}, calm), full)
    gusty = _gusty(3.0, 30.0)
    assert np.array_equal(_d_hat({"LIFT_GUST_LO": 0.0, "LIFT_GUST_HI": 0.0}, gusty),
                          _d_hat({}, gusty))


def test_fade_follows_the_ramp_on_the_measured_gust_rms() -> None:
    """Given the fade 1-3 m/s and a +-2 m/s square-wave airspeed (s rising to ~2 m/s), then
    at every step d_hat = the no-fade estimate x clip((3 - s) / 2, 0, 1), s of the step
    before (the observer runs on unchanged: the same estimate, scaled)."""
    v = _gusty(2.0)
    full = _d_hat({}, v)
    faded = _d_hat({"LIFT_GUST_LO": 1.0, "LIFT_GUST_HI": 3.0}, v)
    s_prev = np.concatenate(([0.0], _gust_rms(v)[:-1]))
    factor = np.clip((3.0 - s_prev) / 2.0, 0.0, 1.0)
    assert factor[-1] == pytest.approx(0.5, abs=0.05)  # the test reaches the ramp's middle
    np.testing.assert_allclose(faded, full * factor, rtol=1e-9, atol=1e-12)


def test_no_feed_forward_above_the_ramp_and_finite_on_absurd_airspeeds() -> None:
    """Given the fade 0.5-1 m/s, when the gusts are +-3 m/s, then nothing is fed forward once
    s passes 1 m/s; NaN / inf / 1e30 airspeeds leave d_hat finite or the law's own NaN."""
    v = _gusty(3.0)
    faded = _d_hat({"LIFT_GUST_LO": 0.5, "LIFT_GUST_HI": 1.0}, v)
    s = _gust_rms(v)
    after = np.nonzero(s > 1.0)[0][0] + 1
    assert after < len(v) - 100
    assert np.all(faded[after:] == 0.0)
    assert np.any(_d_hat({}, v)[after:] != 0.0)
    v_bad = v.copy()
    v_bad[500:510] = [np.nan, np.inf, -np.inf, 1e30, -1e30, 0.0, np.nan, 1e30, 25.0, 25.0]
    out = _d_hat({"LIFT_GUST_LO": 0.5, "LIFT_GUST_HI": 1.0}, v_bad)
    assert np.all(np.isfinite(out[600:]))


def test_fade_cuts_the_level7_height_error() -> None:
    """Given the honest plant at level 7, beam seas, seed 0 (a study seed: this checks, it did
    not choose), when ndoab-lift flies with its honest gains, then it completes and its
    rmse is lower than with the fade off (LIFT_GUST_HI 0) by more than 0.1 m."""
    kw = dict(controller="ndoab-lift", preset="realistic", sea_state=7, heading_deg=90.0,
              seed=0, duration=300.0)
    on = api.fly(**kw)
    off = api.fly(**kw, param=["LIFT_GUST_HI=0"])
    assert on.outcome == "completed" and off.outcome == "completed"
    assert on.metrics["rmse_m"] < off.metrics["rmse_m"] - 0.1, (
        on.metrics["rmse_m"], off.metrics["rmse_m"])
