"""The attitude laws (ndoab-lift, bs-lift, tecs, pid-lift): closed-loop steps in calm water,
their debug records, and in-process == two-process SITL to 1e-9 m.

The bounds are the measured responses (branch ``lift``) with a margin; each can fail.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from autopilot.control import Controller, Sensors
from autopilot.laws import LAWS
from autopilot.params import ParamSet, for_paper
from autopilot.reference import PaperScenario, RefPoint
from autopilot.vehicle import DEBUG_EXTRA_COLUMNS
from gcs_tools.flight import FlightSpec, fly, merged_series
from gcs_tools.flight.honest_gains import HONEST_GAINS

LIFT_LAWS = ("ndoab-lift", "bs-lift", "tecs", "pid-lift")
STEP = PaperScenario(initial_h_m=15.0, final_h_m=20.0, cruise_s=5.0, descent_s=1.0,
                     duration_s=40.0)
# law: (max overshoot above 20 m (m), settling time to +-0.1 m after the step starts (s))
STEP_BOUNDS = {"ndoab-lift": (0.1, 4.0), "bs-lift": (0.1, 4.0), "tecs": (1.0, 12.0),
               "pid-lift": (0.75, 16.0)}


@pytest.mark.parametrize("law", LIFT_LAWS)
def test_step_15_to_20_m_in_calm_water(law: str) -> None:
    """Given a lift-channel law over a calm sea (realistic level 1, Hs ~ 0.03 m), when the
    height command steps from 15 to 20 m (a 1 s quintic at t = 5 s), then the flight
    completes, the overshoot and the settling time to +-0.1 m are within the law's bounds,
    the height ends within 0.05 m of 20 m and the airspeed stays within 25 +- 1.5 m/s."""
    r = fly(FlightSpec(controller=law, sea_level=1, preset="realistic", seed=0,
                       scenario=STEP, ideal_plant=True))  # the law's own response
    s = r.series
    t, h = s["t_s"], s["h_m"]
    after = t >= STEP.cruise_s
    outside = after & (np.abs(h - 20.0) > 0.1)
    settle_s = float(t[outside][-1] - STEP.cruise_s) if np.any(outside) else 0.0
    overshoot_m = float(np.max(h[after]) - 20.0)
    max_over, max_settle = STEP_BOUNDS[law]
    assert r.outcome == "completed"
    assert float(np.ptp(s["eta_m"])) < 0.1  # calm water indeed
    assert overshoot_m <= max_over, overshoot_m
    assert 0.5 < settle_s <= max_settle, settle_s  # > 0.5: the step really had to be flown
    assert abs(float(h[-1]) - 20.0) <= 0.05
    assert float(np.max(np.abs(s["v_m_s"] - 25.0))) <= 1.5


@pytest.mark.parametrize("law", LIFT_LAWS)
def test_debug_extra_named_by_debug_fields(law: str) -> None:
    """Given a lift-channel law, when it updates, then ``Debug.extra`` has one finite value
    per name of its ``debug_fields`` (theta_c, theta_f, V0 - V first) and theta_f is what
    Eq. 13 tracks (``Debug.theta_d_rad``)."""
    ctrl = Controller(ParamSet(for_paper(law)))
    s = Sensors(0.0, 15.0, 0.0, 24.0, 0.0, 0.07, 0.0)
    _, dbg = ctrl.update(s, RefPoint(16.0, 0.0, 0.0), 0.01)
    fields = LAWS[law].debug_fields
    assert fields[:3] == ("theta_c_rad", "theta_f_rad", "v_err_m_s")
    assert len(dbg.extra) == len(fields) and all(math.isfinite(x) for x in dbg.extra)
    assert dbg.extra[1] == dbg.theta_d_rad
    assert dbg.extra[2] == pytest.approx(1.0)


def test_ndo_of_the_lift_law_estimates_the_wave_term() -> None:
    """Given ndoab-lift over realistic level-7 following seas (seed 100), when flown for
    200 s, then after 20 s d_hat tracks the disturbance the radar sees (d = -eta_ddot):
    rms(d - d_hat) < 0.5 rms(d) (measured 0.36); bs-lift (no NDO) reports d_hat = 0."""
    spec = FlightSpec(controller="ndoab-lift", sea_level=7, preset="realistic",
                      encounter="following", seed=100, scenario=PaperScenario(duration_s=200.0),
                      ideal_plant=True)  # the wave term alone (the honest plant: test_honest)
    s = fly(spec).series
    late = s["t_s"] >= 20.0
    d, d_hat = s["d_m_s2"][late], s["d_hat_m_s2"][late]
    assert float(np.sqrt(np.mean((d - d_hat) ** 2))) < 0.5 * float(np.sqrt(np.mean(d**2)))
    s_bs = fly(spec.with_(controller="bs-lift", scenario=PaperScenario(duration_s=20.0))).series
    assert float(np.max(np.abs(s_bs["d_hat_m_s2"]))) == 0.0


@pytest.mark.parametrize("law", LIFT_LAWS)
def test_sim_matches_inprocess(law: str, tmp_path: Path) -> None:
    """Given a lift-channel law, when the same 30 s realistic level-6 head-sea flight (seed
    5, footprint radar) is flown through ``gcs sim`` (two processes, UDP lockstep) and
    in-process, then the radar heights agree to 1e-9 m frame by frame."""
    r = subprocess.run([sys.executable, "-m", "gcs_tools", "sim", "--quiet", "--out",
                        str(tmp_path), "--duration", "30", "--seed", "5", "--preset",
                        "realistic", "--encounter", "head", "--sea-state", "6",
                        "--controller", law], capture_output=True, text=True, timeout=180)
    assert r.returncode in (0, 4), r.stdout + r.stderr
    sim = merged_series(tmp_path)
    ref = fly(FlightSpec(controller=law, sea_level=6, preset="realistic", encounter="head",
                         seed=5, scenario=PaperScenario(duration_s=30.0))).series
    assert len(sim["h_m"]) == len(ref["h_m"]) > 100
    assert np.max(np.abs(sim["h_m"] - ref["h_m"])) <= 1e-9
    assert np.max(np.abs(sim["theta_d_rad"] - ref["theta_d_rad"])) <= 1e-9
    # the law's own Debug.extra, by name in both (the others NaN in both); the sea
    # estimator's columns are finite where the law follows a fraction of the wave only
    # (HGT_FOLLOW_K < 1 in its honest gains: the estimator runs beside the follow mode)
    fields = LAWS[law].debug_fields
    always = ("radar_valid", "height_mode", "failsafe", "radar_healthy")
    if HONEST_GAINS[law].get("HGT_FOLLOW_K", 1.0) != 1.0:
        always += ("eta_est_m", "eta_mean_m", "hs_est_m")
    for name in DEBUG_EXTRA_COLUMNS:
        np.testing.assert_allclose(sim[name], ref[name], rtol=0.0, atol=1e-9, err_msg=name)
        assert np.isfinite(sim[name]).all() == (name in fields or name in always), name
