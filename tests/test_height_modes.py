"""Height modes (HGT_MODE: follow / mean / clearance) and the sea estimator
(autopilot/sea_estimator.py; realistic-sea-skimming section 5)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as M  # noqa: N812 (as tests/test_gcs_link.py)

from autopilot.control import Controller
from autopilot.gcs_link import GcsLink
from autopilot.params import ParamSet, for_paper
from autopilot.reference import PaperScenario, RefPoint
from autopilot.sea_estimator import SeaEstimator, SeaEstimatorParams
from autopilot.vehicle import DEBUG_EXTRA_COLUMNS
from gcs_tools.commands import build_parser
from gcs_tools.commands.fly import spec_from_args
from gcs_tools.flight import FlightSpec, fly, merged_series
from gcs_tools.review.simfiles import write_sim_rrd
from seaskim.wire import DecodedSensors
from sitl_plant.waves import sea_state, synthesize
from tests.test_gcs_link import _Gcs, _of, _vehicle
from tests.test_review import ENV, read_scalars
from tests.test_review_sea import blueprint_names

DT = 0.01


def test_estimator_on_a_sinusoid_gives_its_mean_and_hs() -> None:
    """Given eta = 0.7 + 2 sin(0.8 t) seen from h_cal = 20 m, when the estimator runs 600 s
    at 100 Hz, then the mean surface is 0.7 m within 0.1 m (a first-order window of 30 s
    leaves a ripple of 2 / (0.8 * 30) = 0.083 m) and Hs_est = 4 std = 4 * 2/sqrt(2) within 3 %;
    its mean-surface rate is small (|rate| < 0.1 m/s, the ripple's 0.067 m/s)."""
    est, p = SeaEstimator(), SeaEstimatorParams(mean_tau_s=30.0, var_tau_s=120.0)
    for k in range(60_001):
        eta = 0.7 + 2.0 * math.sin(0.8 * k * DT)
        e = est.update(20.0, 20.0 - eta, DT, p)
    assert e.eta_mean_m == pytest.approx(0.7, abs=0.1)
    assert e.hs_m == pytest.approx(8.0 / math.sqrt(2.0), rel=0.03)
    assert abs(e.eta_mean_rate_m_s) < 0.1
    assert e.eta_m == pytest.approx(0.7 + 2.0 * math.sin(0.8 * 600.0), abs=1e-9)


@pytest.mark.parametrize("level", [5, 7])
def test_estimator_on_a_jonswap_sea_gives_its_measured_hs(level: int) -> None:
    """Given a realistic JONSWAP sea at a fixed point (seed 11), when the estimator is fed its
    708 s record, then the final Hs_est is within 15 % of the record's 4 std(eta) and the mean
    surface within 0.1 Hs of the record's mean."""
    sea = synthesize(sea_state(level, "realistic"), np.random.default_rng(11))
    t = np.arange(0.0, 708.0, DT)
    eta = np.asarray(sea.elevation(t)[0])
    est, p = SeaEstimator(), SeaEstimatorParams()
    for x in eta:
        e = est.update(30.0 + float(x), 30.0, DT, p)
    hs_true = 4.0 * float(np.std(eta))
    assert e.hs_m == pytest.approx(hs_true, rel=0.15)
    assert abs(e.eta_mean_m - float(np.mean(eta))) < 0.1 * hs_true


def test_follow_mode_is_the_paper_behaviour() -> None:
    """Given the paper's law, when flown 60 s with HGT_MODE = 0 explicitly and without it,
    then every recorded signal is bit-identical."""
    spec = FlightSpec(controller="ndoab", sea_level=7, seed=0,
                      scenario=PaperScenario(duration_s=60.0))
    a, b = fly(spec).series, fly(spec.with_(params=(("HGT_MODE", 0.0),))).series
    for name in a:
        assert np.array_equal(a[name], b[name], equal_nan=True), name


def _sensors(t: float, eta: float, h_cal: float = 20.0) -> DecodedSensors:
    return DecodedSensors(t, h_cal - eta, 0.0, 25.0, 0.0, 0.07, 0.0, 25.0 * t, h_cal)


def test_clearance_raises_h_d_with_the_estimated_sea() -> None:
    """Given ndoab-lift in clearance mode (H_MIN 5 m, HGT_CLR_K at its default) over a
    2 m-amplitude sinusoid (Hs ~ 5.66 m) and h_cmd = 8 m, when 300 s of samples are fed, then
    the debug record shows mode 2, Hs_est ~ 5.66 m and h_d = H_MIN + k Hs_est (> h_cmd); in
    mean mode h_d stays h_cmd and the law sees h_cal - eta_mean."""
    clr_k = ParamSet()["HGT_CLR_K"]
    assert 1.0 <= clr_k <= 2.0  # the chosen default (docs/paper-notes.md section 29)
    for mode in (2, 1):
        ctrl = Controller(ParamSet(for_paper("ndoab-lift") | {"HGT_MODE": mode}))
        for k in range(30_001):
            s = _sensors(k * DT, 2.0 * math.sin(0.8 * k * DT))
            _, dbg = ctrl.update(s, RefPoint(8.0, 0.0, 0.0), DT)
        assert dbg.height_mode == mode
        assert dbg.hs_est_m == pytest.approx(8.0 / math.sqrt(2.0), rel=0.05)
        if mode == 2:
            assert dbg.h_d_m == pytest.approx(5.0 + clr_k * dbg.hs_est_m, rel=1e-12)
        else:
            assert dbg.h_d_m == 8.0
            assert dbg.e_h_m == pytest.approx(8.0 - (20.0 - dbg.eta_mean_m), rel=1e-12)


@pytest.mark.parametrize("follow_k", [0.0, 0.4, 1.0])
def test_follow_fraction_blends_the_radar_height_with_the_mean_surface(follow_k: float
                                                                       ) -> None:
    """Given ndoab-lift in follow mode with HGT_FOLLOW_K = k over a 2 m sinusoid seen from
    h_cal = 20 m (the radar h = 20 - eta, rate 0), when 60 s of samples are fed, then the law
    sees k h_radar + (1 - k) (h_cal - eta_mean): e_h = h_cmd minus that, to rounding, and
    the debug record stays mode 0; k = 1 is the plain follow mode (the estimator off)."""
    ctrl = Controller(ParamSet(for_paper("ndoab-lift") | {"HGT_FOLLOW_K": follow_k}))
    for k in range(6_001):
        eta = 2.0 * math.sin(0.8 * k * DT)
        _, dbg = ctrl.update(_sensors(k * DT, eta), RefPoint(8.0, 0.0, 0.0), DT)
    assert dbg.height_mode == 0
    if follow_k == 1.0:
        assert math.isnan(dbg.eta_mean_m)
        assert dbg.e_h_m == pytest.approx(8.0 - (20.0 - eta), rel=1e-12)
    else:
        seen = follow_k * (20.0 - eta) + (1.0 - follow_k) * (20.0 - dbg.eta_mean_m)
        assert dbg.e_h_m == pytest.approx(8.0 - seen, rel=1e-12, abs=1e-12)
        assert abs(dbg.eta_mean_m) < 0.2  # the mean of the sinusoid, not the wave


def test_follow_fraction_zero_flies_the_mean_mode() -> None:
    """Given ndoab-lift on the honest plant (level 5 head seas, seed 3, 200 s), when flown in
    follow mode with HGT_FOLLOW_K = 0 and in mean mode, then the trajectories are identical
    (the law's inputs are the same numbers), and at k = 0.5 it is neither."""
    spec = FlightSpec(controller="ndoab-lift", sea_level=5, preset="realistic",
                      encounter="head", seed=3, honest=(("heading_deg", 180.0),),
                      scenario=PaperScenario(duration_s=200.0))
    zero = fly(spec.with_(params=(("HGT_FOLLOW_K", 0.0),))).series
    mean = fly(spec.with_(params=(("HGT_MODE", 1.0),))).series
    half = fly(spec.with_(params=(("HGT_FOLLOW_K", 0.5),))).series
    assert np.array_equal(zero["h_cal_m"], mean["h_cal_m"])
    assert np.array_equal(zero["elevator_cmd_rad"], mean["elevator_cmd_rad"])
    assert not np.array_equal(half["h_cal_m"], mean["h_cal_m"])


def test_mode_switched_in_flight_over_the_gcs_link() -> None:
    """Given a vehicle in follow mode, when a ground station sets HGT_MODE = 1 with
    PARAM_SET, then the set is acknowledged, the next control step runs in mean mode (sea
    estimator on: finite eta_mean) and NAMED_VALUE_FLOAT reports HGT_MODE 1; setting 0
    returns to follow (estimator off: NaN)."""
    v = _vehicle()
    link, g = GcsLink(v), _Gcs()
    _, dbg = v.step(_sensors(1.0, 0.5, 50.0))
    assert dbg.height_mode == 0 and math.isnan(dbg.hs_est_m)
    r = g.decode(link.on_datagram(g.pack(M.MAVLink_param_set_message(
        1, 1, b"HGT_MODE", 1.0, M.MAV_PARAM_TYPE_REAL32)), 0.0))
    assert _of(r, "PARAM_VALUE")[0].param_value == 1.0
    _, dbg = v.step(_sensors(1.01, 0.5, 50.0))
    assert dbg.height_mode == 1 and dbg.eta_mean_m == pytest.approx(0.5)
    nvf = {m.name: m.value for t in range(40)
           for m in _of(g.decode(link.telemetry(now=1.0 + t / 10)), "NAMED_VALUE_FLOAT")}
    assert nvf["HGT_MODE"] == 1.0 and nvf["ETA_MEAN"] == pytest.approx(0.5, abs=1e-6)
    g.decode(link.on_datagram(g.pack(M.MAVLink_param_set_message(
        1, 1, b"HGT_MODE", 0.0, M.MAV_PARAM_TYPE_REAL32)), 0.0))
    _, dbg = v.step(_sensors(1.02, 0.5, 50.0))
    assert dbg.height_mode == 0 and math.isnan(dbg.eta_mean_m)


def test_mean_mode_flies_level_over_the_waves() -> None:
    """Given ndoab-lift over realistic level-5 head seas (seed 100), when flown 300 s in
    mean mode, then it completes, the inertial height after the descent varies far less than
    in follow mode following the whole wave (HGT_FOLLOW_K = 1: std(h_cal) < 0.5 x follow's),
    the honest gains' follow fraction (0.37) lies between the two, and min clearance stays
    above 5 m."""
    spec = FlightSpec(controller="ndoab-lift", sea_level=5, preset="realistic",
                      encounter="head", seed=100, scenario=PaperScenario(duration_s=300.0))
    follow = fly(spec.with_(params=(("HGT_FOLLOW_K", 1.0),)))
    part = fly(spec)
    mean = fly(spec.with_(params=(("HGT_MODE", 1.0),)))
    assert mean.outcome == "completed"
    hold = mean.series["t_s"] >= 150.0
    sd_mean = float(np.std(mean.series["h_cal_m"][hold]))
    sd_follow = float(np.std(follow.series["h_cal_m"][hold]))
    sd_part = float(np.std(part.series["h_cal_m"][hold]))
    assert sd_mean < 0.5 * sd_follow, (sd_mean, sd_follow)
    assert sd_mean < sd_part < sd_follow, (sd_mean, sd_part, sd_follow)
    assert mean.metrics()["min_clearance_m"] > 5.0


def test_height_mode_flag_two_process_equals_in_process(tmp_path: Path) -> None:
    """Given ``gcs sim --height-mode mean`` and ``gcs fly --height-mode mean`` (ndoab-lift,
    realistic level-6 head seas, seed 5, 30 s), when both are flown, then the flag sets
    HGT_MODE = 1 and the two-process radar heights equal the in-process ones to 1e-9 m, and
    differ from a follow-mode flight (the mode did something)."""
    flags = ["--duration", "30", "--seed", "5", "--preset", "realistic", "--encounter", "head",
             "--sea-state", "6", "--controller", "ndoab-lift", "--height-mode", "mean"]
    r = subprocess.run([sys.executable, "-m", "gcs_tools", "sim", "--quiet", "--out",
                        str(tmp_path / "sim"), *flags], capture_output=True, text=True,
                       timeout=180, env=ENV)
    assert r.returncode in (0, 4), r.stdout + r.stderr
    sim = merged_series(tmp_path / "sim")
    args = build_parser().parse_args(["fly", *flags])
    spec = spec_from_args(args)
    assert dict(spec.params) == {"HGT_MODE": 1.0}
    ref = fly(spec).series
    follow = fly(spec.with_(params=(("HGT_FOLLOW_K", 1.0),))).series  # no estimator at all
    assert len(sim["h_m"]) == len(ref["h_m"]) > 100
    assert np.max(np.abs(sim["h_m"] - ref["h_m"])) <= 1e-9
    assert np.max(np.abs(follow["h_m"] - ref["h_m"])) > 0.1
    # the debug record's new columns (issue 11): the same in both, filled where they should be
    for name in DEBUG_EXTRA_COLUMNS:
        np.testing.assert_allclose(sim[name], ref[name], rtol=0.0, atol=1e-9, err_msg=name)
    assert np.all(sim["height_mode"] == 1.0) and np.all(follow["height_mode"] == 0.0)
    for name in ("eta_est_m", "eta_mean_m", "hs_est_m", "theta_c_rad", "alpha_c_rad"):
        assert np.isfinite(sim[name][1:]).all(), name
    assert np.isnan(follow["eta_mean_m"]).all() and np.isnan(sim["ste_err_m2_s2"]).all()
    assert 0.9 < np.mean(sim["radar_valid"]) <= 1.0
    # and the live review of the two-process flight (flight.rrd, fed while it flew) has the
    # lift-loop and estimator entities, equal to the merged records, and their panels
    rrd = tmp_path / "sim" / "flight.rrd"
    _, eta = read_scalars(rrd, "/estimator/eta_m")
    np.testing.assert_array_equal(eta[:, 3], sim["eta_mean_m"])
    _, pitch = read_scalars(rrd, "/lift/pitch_deg")
    np.testing.assert_array_equal(pitch[:, 0], np.degrees(sim["theta_c_rad"]))
    assert {"Lift loop", "Sea estimator"} <= blueprint_names(rrd)
    # and so does `gcs review` of the finished folder (rebuilt from the records)
    again = write_sim_rrd(tmp_path / "sim", None, tmp_path / "review.rrd", view=None)
    _, hs = read_scalars(again, "/estimator/hs_m")
    np.testing.assert_array_equal(hs[:, 0], sim["hs_est_m"])
    assert {"Lift loop", "Sea estimator"} <= blueprint_names(again)
