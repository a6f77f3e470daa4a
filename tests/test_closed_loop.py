"""Closed loop: plant + controller through the wire's rounding (gcs_tools.flight.fly).

Full 708 s flights take ~2 s each, so this file flies few of them: NDOAB at level 7 once, each
comparison controller once at level 4, and short 150 s flights for determinism.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from autopilot.control import Controller, Sensors
from autopilot.params import CONTROLLERS, ParamSet, for_paper
from autopilot.reference import PaperScenario, RefPoint
from gcs_tools.flight import FlightResult, FlightSpec, fly

SKIP_S = 20.0  # initial transient excluded from the band check
SHORT = PaperScenario(duration_s=150.0)


@pytest.fixture(scope="module")
def ndoab_level7() -> FlightResult:
    return fly(FlightSpec(controller="ndoab", sea_level=7, seed=0))


def test_ndoab_flies_the_paper_scenario_inside_the_band(ndoab_level7: FlightResult) -> None:
    """Given NDOAB over the level-7 paper sea (seed 0), when the full 708 s scenario is flown,
    then it completes and every sample after 20 s is inside the 3 % band of h_d, with thrust
    and elevator within their limits."""
    r = ndoab_level7
    m = r.metrics(skip_s=SKIP_S)
    assert r.outcome == "completed"
    assert m["sim_time_s"] == pytest.approx(708.0)
    assert m["accuracy"] == 1.0
    s = r.series
    late = s["t_s"] >= SKIP_S
    assert np.all(np.abs(s["h_m"][late] - s["h_d_m"][late]) <= 0.03 * s["h_d_m"][late])
    assert float(np.min(s["thrust_n"])) >= 0.0 and float(np.max(s["thrust_n"])) <= 800.0
    assert float(np.max(np.abs(s["elevator_rad"]))) <= math.radians(30.0)
    assert s["h_d_m"][-1] == pytest.approx(15.0)
    assert float(np.ptp(s["eta_m"])) > 4.0  # there really was a sea


def test_ndoab_in_flight_estimate_is_inside_eq19_bound(ndoab_level7: FlightResult) -> None:
    """Given the level-7 flight, when d~ = d - d_hat is compared with Eq. 19's delta =
    (psi + rho M) / L_min computed from the flight's own signals (psi = max |d_dot|, rho =
    max |L_dot|, M = max |hdot|), then |d~| stays inside delta after 20 s, and d_hat tracks d
    (rms d~ under half of rms d)."""
    s = ndoab_level7.series
    t = s["t_s"]
    dt = np.diff(t)
    psi = float(np.max(np.abs(np.diff(s["d_m_s2"]) / dt)))
    rho = float(np.max(np.abs(np.diff(s["ndo_gain"]) / dt)))
    big_m = float(np.max(np.abs(np.gradient(s["h_m"], t))))
    l_min = float(np.min(s["ndo_gain"]))
    delta = (psi + rho * big_m) / l_min
    d_tilde = s["d_m_s2"] - s["d_hat_m_s2"]
    late = t >= SKIP_S
    assert 0.0 < l_min <= 2.0
    assert float(np.max(np.abs(d_tilde[late]))) <= delta
    assert float(np.sqrt(np.mean(d_tilde[late] ** 2))) < 0.5 * float(
        np.sqrt(np.mean(s["d_m_s2"][late] ** 2)))


@pytest.mark.parametrize("controller", ["bs", "pid", "smc", "ndi", "eso", "ldo"])
def test_comparison_controller_completes_level_4(controller: str) -> None:
    """Given a comparison controller over the level-4 paper sea, when the full scenario is
    flown, then it completes all 708 s and stays in the 3 % band after 20 s (>= 99 %)."""
    r = fly(FlightSpec(controller=controller, sea_level=4, seed=0))
    m = r.metrics(skip_s=SKIP_S)
    assert r.outcome == "completed", (controller, r.outcome, m["sim_time_s"])
    assert m["sim_time_s"] == pytest.approx(708.0)
    assert m["accuracy"] >= 0.99, (controller, m["accuracy"])
    assert math.isfinite(m["rmse_m"]) and m["rmse_m"] < 0.45


def test_same_seed_same_trajectory_other_seed_different(ndoab_level7: FlightResult) -> None:
    """Given a 150 s flight, when flown twice with the same seed, then every recorded signal is
    bit-identical (and equals the first 150 s of the full flight); with another seed the sea
    and the trajectory differ."""
    spec = FlightSpec(controller="ndoab", sea_level=7, seed=0, scenario=SHORT)
    a, b = fly(spec), fly(spec)
    c = fly(spec.with_(seed=1))
    assert a.series.keys() == b.series.keys()
    for name in a.series:
        # (equal_nan: the debug columns a paper law has no value for are NaN in both)
        assert np.array_equal(a.series[name], b.series[name], equal_nan=True), name
        n = len(a.series[name])
        assert np.array_equal(a.series[name], ndoab_level7.series[name][:n],
                              equal_nan=True), name
    assert float(np.max(np.abs(a.series["eta_m"] - c.series["eta_m"]))) > 0.5
    assert float(np.max(np.abs(a.series["h_cal_m"] - c.series["h_cal_m"]))) > 1e-3
    assert not np.array_equal(a.series["thrust_n"], c.series["thrust_n"])


# ---- saturation limits as properties ---------------------------------------------------

any_finite = st.floats(allow_nan=False, allow_infinity=False)
sensor_sample = st.tuples(any_finite, any_finite, any_finite, any_finite, any_finite,
                          any_finite, any_finite)
reference = st.builds(RefPoint, any_finite, any_finite, any_finite)


@pytest.mark.parametrize("controller", CONTROLLERS)
@settings(max_examples=150, deadline=None)
@given(samples=st.lists(st.tuples(sensor_sample, reference), min_size=1, max_size=8),
       dt=st.floats(1e-4, 1.0), thr=st.tuples(st.floats(0.0, 799.0), st.floats(1.0, 800.0)),
       elev_max_deg=st.floats(1.0, 30.0))
def test_commands_never_exceed_limits(controller: str,
                                      samples: list[tuple[tuple[float, ...], RefPoint]],
                                      dt: float, thr: tuple[float, float],
                                      elev_max_deg: float) -> None:
    """Given any controller, any thrust/elevator limits and any sequence of finite sensor
    samples and references, when the controller updates, then it returns a finite thrust in
    [THR_MIN, THR_MAX] and an elevator within +-ELEV_MAX, never raising."""
    thr_min, thr_max = min(thr), max(thr)
    if thr_min >= thr_max:
        thr_max = thr_min + 1.0
    overrides = for_paper(controller, 7) | {"THR_MIN": thr_min, "THR_MAX": thr_max,
                                            "ELEV_MAX": elev_max_deg}
    ctrl = Controller(ParamSet(overrides))
    de_max = math.radians(elev_max_deg)
    for k, (raw, ref) in enumerate(samples):
        s = Sensors(k * dt, *raw[1:])
        cmd, _ = ctrl.update(s, ref, dt)
        assert thr_min <= cmd.thrust_n <= thr_max, (controller, s, cmd)
        assert -de_max <= cmd.elevator_rad <= de_max, (controller, s, cmd)


@pytest.mark.parametrize("controller", CONTROLLERS)
@settings(max_examples=100, deadline=None)
@given(samples=st.lists(st.tuples(st.floats(0.5, 300.0), st.floats(-30.0, 30.0),
                                  st.floats(5.0, 60.0), st.floats(-0.5, 0.5),
                                  st.floats(-0.6, 0.6), st.floats(-3.0, 3.0)),
                        min_size=1, max_size=20),
       h_d=st.floats(3.0, 150.0))
def test_commands_within_default_limits_for_plausible_flight(
        controller: str, samples: list[tuple[float, ...]], h_d: float) -> None:
    """Given any controller with the default limits and plausible flight states, when it updates
    at 100 Hz, then thrust is in [0, 800] N and the elevator within +-30 deg."""
    ctrl = Controller(ParamSet(for_paper(controller, 4)))
    for k, raw in enumerate(samples):
        cmd, _ = ctrl.update(Sensors(0.01 * k, *raw), RefPoint(h_d, 0.0, 0.0), 0.01)
        assert 0.0 <= cmd.thrust_n <= 800.0
        assert abs(cmd.elevator_rad) <= math.radians(30.0)
