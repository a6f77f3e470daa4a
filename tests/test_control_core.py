"""The compiled controller core (autopilot/laws/_core.py): callable from compiled code on the
facade's own record, and parameters changed in flight take effect at the next step."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from autopilot.control import Controller, Sensors
from autopilot.laws import _core
from autopilot.laws._core import control_step
from autopilot.params import CONTROLLERS, ParamSet, for_paper
from autopilot.reference import RefPoint
from seaskim.wire import DecodedSensors

DT = 0.01
N = 400


@njit  # no cache: numba would not see a change of _core.py (its module doc)
def _fly_core(core: np.ndarray, rows: np.ndarray, dt_s: float, result: np.ndarray) -> None:
    """A compiled loop calling control_step, as a whole-flight runner does."""
    inp = core[0].inp
    for i in range(rows.shape[0]):
        r = rows[i]
        inp.t_s, inp.h_m, inp.hdot_m_s, inp.v_m_s, inp.gamma_rad = r[0], r[1], r[2], r[3], r[4]
        inp.theta_rad, inp.q_rad_s, inp.h_cal_m = r[5], r[6], r[7]
        inp.h_d_m, inp.hdot_d_m_s, inp.hddot_d_m_s2, inp.dt_s = r[8], r[9], r[10], dt_s
        control_step(core)
        result[i] = core[0].out


def _rows() -> np.ndarray:
    """t, h, hdot, V, gamma, theta, q, h_cal, h_d, hdot_d, hddot_d: a wavy sea under a
    descending reference, with radar dropouts (NaN) including the first frame."""
    rng = np.random.default_rng(3)
    t = np.arange(N) * DT
    eta = 1.5 * np.sin(0.9 * t) + 0.4 * np.sin(2.3 * t + 1.0)
    h_cal = 20.0 - 0.5 * t
    h = h_cal - eta
    hdot = -0.5 - 1.5 * 0.9 * np.cos(0.9 * t) - 0.4 * 2.3 * np.cos(2.3 * t + 1.0)
    drop = rng.random(N) < 0.1
    drop[0] = True
    h[drop] = np.nan
    hdot[drop] = np.nan
    v = 25.0 + 0.3 * np.sin(0.5 * t)
    gamma = 0.02 * np.sin(0.7 * t)
    theta = 0.07 + 0.03 * np.sin(1.1 * t)
    q = 0.033 * np.cos(1.1 * t)
    h_d = np.full(N, 18.0)
    return np.column_stack([t, h, hdot, v, gamma, theta, q, h_cal, h_d, np.zeros(N),
                            np.zeros(N)])


@pytest.mark.parametrize("mode", [0, 2])
@pytest.mark.parametrize("law", CONTROLLERS)
def test_control_step_called_from_njit_code_equals_the_facade(law: str, mode: int) -> None:
    """Given two controllers with the same parameters, when one is stepped by
    ``Controller.update`` and the other by a compiled (@njit) loop calling
    ``_core.control_step`` on its ``core()``, then every command and debug value is
    identical (bit for bit) at every step, the radar counters agree and the output record is
    the Debug record's."""
    params = for_paper(law, 7) | {"HGT_MODE": float(mode)}
    rows = _rows()
    py = Controller(ParamSet(params))
    expected = []
    for r in rows:
        s = DecodedSensors(r[0], r[1], r[2], r[3], r[4], r[5], r[6], 25.0 * r[0], r[7])
        cmd, dbg = py.update(s, RefPoint(r[8], r[9], r[10]), DT)
        expected.append((cmd, dbg))
    compiled = Controller(ParamSet(params))
    result = np.zeros(N, _core.OUT)
    _fly_core(compiled.core(), rows, DT, result)
    for i, (cmd, dbg) in enumerate(expected):
        got = result[i]
        assert (got["thrust_n"], got["elevator_rad"]) == tuple(cmd), f"step {i}"
        for name in dbg._fields:
            if name == "extra":
                assert np.array_equal(got["extra"][:got["n_extra"]], np.array(dbg.extra),
                                      equal_nan=True), f"step {i}"  # NaN: no value
            else:
                assert got[name] == getattr(dbg, name) or (
                    math.isnan(got[name]) and math.isnan(getattr(dbg, name))), (i, name)
    assert compiled.radar.counts() == py.radar.counts()
    assert py.radar.counts()["no_sample_frames"] == 1
    assert result[-1]["height_mode"] == mode
    assert result[-1]["n_extra"] == len(py.debug_fields)


def test_a_parameter_changed_in_flight_takes_effect_at_the_next_step() -> None:
    """Given the NDOAB controller in flight, when NDO_L0 is set to 3 between two steps, then
    the next step's observer gain is Eq. 20 with L0 = 3 (and core() shows the new value);
    when CTRL_TYPE then selects pid, the next step flies pid (no NDO: d_hat = 0,
    gain 0) with the trim-centred thrust of its PID."""
    params = ParamSet(for_paper("ndoab", 7))
    ctrl = Controller(params)
    s = Sensors(0.0, 48.0, -1.5, 25.0, 0.0, math.radians(4.0), 0.0)
    ref = RefPoint(50.0, 0.0, 0.0)
    _, dbg = ctrl.update(s, ref, DT)
    lever = (1 + 0.3 * 2.0) * (1 + 0.05 * 1.5)
    assert dbg.ndo_gain == pytest.approx(2.0 / lever, rel=1e-15)
    params.set("NDO_L0", 3.0)
    assert ctrl.core()["c"]["ndo"]["l0"][0] == 3.0
    _, dbg = ctrl.update(s._replace(t_s=0.01), ref, DT)
    assert dbg.ndo_gain == pytest.approx(3.0 / lever, rel=1e-15)
    assert dbg.d_hat_m_s2 != 0.0  # the observer kept running through the change
    params.set("CTRL_TYPE", float(CONTROLLERS.index("pid")))
    cmd, dbg = ctrl.update(s._replace(t_s=0.02), ref, DT)
    assert ctrl.law.name == "pid"
    assert dbg.d_hat_m_s2 == 0.0 and dbg.ndo_gain == 0.0
    # pid's first step: T = T_trim + (Kp e_h + Ki e_h dt + Kd edot) m / sin(theta_trim)
    trim_theta, trim_thrust = ctrl._theta_d, ctrl._thrust_trim
    want = trim_thrust + (4.0 * 2.0 + 0.5 * 2.0 * DT + 4.0 * 1.5) / (math.sin(trim_theta)
                                                                      / 13.0)
    assert dbg.thrust_unsat_n == pytest.approx(want, rel=1e-12)
    assert cmd.thrust_n == pytest.approx(min(want, 800.0), rel=1e-12)


def test_law_switching_keeps_each_law_state_and_a_first_selection_resets_it() -> None:
    """Given NDOAB in flight, when switched to pid and back, then the NDO resumes (d_hat of
    the resumed step is not the fresh observer's 0); when switched to ndoab-lift for the first
    time, its shared NDO restarts (d_hat = 0 at its first step)."""
    params = ParamSet(for_paper("ndoab", 7))
    ctrl = Controller(params)
    ref = RefPoint(50.0, 0.0, 0.0)
    for k in range(5):
        _, dbg = ctrl.update(Sensors(k * DT, 48.0, -1.5, 25.0, 0.0, 0.07, 0.0), ref, DT)
    params.set("CTRL_TYPE", float(CONTROLLERS.index("pid")))
    ctrl.update(Sensors(5 * DT, 48.0, -1.5, 25.0, 0.0, 0.07, 0.0), ref, DT)
    params.set("CTRL_TYPE", 0.0)
    _, dbg = ctrl.update(Sensors(6 * DT, 48.0, -1.5, 25.0, 0.0, 0.07, 0.0), ref, DT)
    assert dbg.d_hat_m_s2 != 0.0
    params.set("CTRL_TYPE", float(CONTROLLERS.index("ndoab-lift")))
    _, dbg = ctrl.update(Sensors(7 * DT, 48.0, -1.5, 25.0, 0.0, 0.07, 0.0), ref, DT)
    assert dbg.d_hat_m_s2 == 0.0 and dbg.ndo_gain > 0.0


def test_entering_a_height_mode_restarts_the_sea_estimator() -> None:
    """Given mode mean in flight, when HGT_MODE goes to follow and back to mean, then the
    estimator starts afresh: the first mean-surface estimate is the first sample's wave
    h_cal - h (expanding mean of one sample)."""
    params = ParamSet(for_paper("ndoab-lift") | {"HGT_MODE": 1.0})
    ctrl = Controller(params)
    ref = RefPoint(8.0, 0.0, 0.0)
    for k in range(50):
        _, dbg = ctrl.update(DecodedSensors(k * DT, 20.0 - 0.1 * k, 0.0, 25.0, 0.0, 0.07, 0.0,
                                            0.0, 20.0), ref, DT)
    assert dbg.eta_mean_m == pytest.approx(0.1 * 49 / 2, rel=1e-12)  # mean of 0 .. 4.9
    params.set("HGT_MODE", 0.0)
    _, dbg = ctrl.update(DecodedSensors(0.5, 19.0, 0.0, 25.0, 0.0, 0.07, 0.0, 0.0, 20.0), ref,
                         DT)
    assert dbg.height_mode == 0 and math.isnan(dbg.eta_mean_m)
    params.set("HGT_MODE", 1.0)
    _, dbg = ctrl.update(DecodedSensors(0.51, 17.25, 0.0, 25.0, 0.0, 0.07, 0.0, 0.0, 20.0),
                         ref, DT)
    assert dbg.height_mode == 1 and dbg.eta_mean_m == 2.75 and dbg.eta_est_m == 2.75


def test_the_cache_stamp_covers_the_kernels_and_every_law_it_links() -> None:
    """A cached core function is stale when seaskim/_kernels.py or a law's file changes
    (numba itself stamps a cached function with its own file only;
    seaskim._jit.cache_depends_on adds their source hashes), so a law edited, added or
    removed recompiles the dispatch."""
    import hashlib

    stamp = _core.control_step._cache._impl.locator.get_source_stamp()  # type: ignore[attr-defined]
    for path in (_core._kernels.__file__, *_core.LAW_FILES):
        with open(path, "rb") as f:
            assert hashlib.sha256(f.read()).digest() in stamp, path
    assert len(_core.LAW_FILES) >= 7  # ndoab (and ldo), bs, pid, smc, ndi, eso, the lift laws


def test_each_laws_cached_step_goes_stale_with_the_kit_it_links() -> None:
    """A law's own cached step has the families' compiled frames built in, so its stamp
    covers the kit's files (autopilot.laws.kit.njit), and ndoab-preview's also the law and
    the predictor it calls: an edit of, say, the airspeed loop recompiles every law."""
    import hashlib

    from autopilot import preview
    from autopilot.laws import LAWS, kit, ndoab_lift

    def digest(path: str) -> bytes:
        with open(path, "rb") as f:
            return hashlib.sha256(f.read()).digest()

    for name, cls in LAWS.items():
        stamp = cls.step._cache._impl.locator.get_source_stamp()
        for path in kit.FAMILY_FILES:
            assert digest(path) in stamp, (name, path)
    stamp = LAWS["ndoab-preview"].step._cache._impl.locator.get_source_stamp()
    assert digest(ndoab_lift.__file__) in stamp and digest(preview.__file__) in stamp
