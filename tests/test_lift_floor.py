"""The lift-margin floor on the attitude laws' airspeed command (SPD_LIFT_ON; docs/paper-notes.md
45): V_cmd x sqrt(r / (1 + SPD_LIFT_DB)) while the measured lift ratio r is above 1 + the dead
band. The arithmetic is checked on the compiled law against the formula, fed an angle of attack
whose lift ratio is known; a flight checks what it is for (an airframe with 27 % less lift than
the model, in strong gusts)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.control import Controller, Sensors
from autopilot.params import ParamSet, for_paper
from autopilot.reference import RefPoint
from gcs_tools.flight import FlightSpec, fly
from seaskim.airframe import G_M_S2, AirframeParams

DT_S = 0.01
V_M_S = 25.0


def _theta_for_ratio(ratio: float, v_m_s: float = V_M_S) -> float:
    """The pitch (rad, level flight: alpha = theta) at which the model's lift is ``ratio``
    times its weight at ``v_m_s``."""
    a = AirframeParams()
    qs = 0.5 * a.air_density_kg_m3 * a.wing_area_m2 * v_m_s * v_m_s
    return (ratio * a.mass_kg * G_M_S2 / qs - a.cl0) / a.cl_alpha


def _v_cmd(params: dict[str, float], theta_rad: float, speeds: np.ndarray,
           law: str = "ndoab-lift") -> np.ndarray:
    """The airspeed command of each step of ``law`` fed the airspeeds ``speeds`` (m/s) at pitch
    ``theta_rad`` in level flight at 15 m (V_cmd = V + the debug record's V_cmd - V)."""
    ctrl = Controller(ParamSet(for_paper(law) | params))
    out = np.empty(len(speeds))
    for i, v in enumerate(speeds):
        s = Sensors(i * DT_S, 15.0, 0.0, float(v), 0.0, theta_rad, 0.0)
        _, dbg = ctrl.update(s, RefPoint(15.0, 0.0, 0.0), DT_S)
        out[i] = float(v) + dbg.extra[2]
    return out


@pytest.mark.parametrize("law", ["ndoab-lift", "tecs"])
def test_the_command_settles_at_the_square_root_of_the_ratio(law: str) -> None:
    """Given SPD_LIFT_ON 1, dead band 0.1, tau 5 s, when the model's lift at the measured
    alpha is 1.4 times the weight for 10 tau, then V_cmd settles at 25 sqrt(1.4 / 1.1) =
    28.20 m/s (r = 1.4 (1 - exp(-t / tau)) + exp(-t / tau): within 0.01 m/s)."""
    p = {"SPD_LIFT_ON": 1.0, "SPD_LIFT_TAU": 5.0}
    v = _v_cmd(p, _theta_for_ratio(1.4), np.full(5000, V_M_S), law)
    assert v[0] == pytest.approx(V_M_S, abs=1e-9)  # r starts at 1
    assert float(v[-1]) == pytest.approx(V_M_S * math.sqrt(1.4 / 1.1), abs=0.01)
    assert np.all(np.diff(v) >= -1e-9)


def test_inside_the_dead_band_and_off_it_is_the_cruise_speed_exactly() -> None:
    """Given a lift ratio of 1.08 (inside the 0.1 dead band), or 1.4 with SPD_LIFT_ON 0 (the
    default), V_cmd is CRUISE_SPD at every step, to the bit."""
    speeds = np.full(3000, V_M_S)
    inside = _v_cmd({"SPD_LIFT_ON": 1.0, "SPD_LIFT_TAU": 5.0}, _theta_for_ratio(1.08), speeds)
    off = _v_cmd({"SPD_LIFT_TAU": 5.0}, _theta_for_ratio(1.4), speeds)
    assert np.all(inside == V_M_S) and np.all(off == V_M_S)


def test_the_command_stops_at_its_cap() -> None:
    """Given a lift ratio of 2.5 (sqrt(2.5 / 1.1) x 25 = 37.7 m/s), the command stops at
    SPD_LIFT_VMAX (35 m/s by default; 30 here)."""
    p = {"SPD_LIFT_ON": 1.0, "SPD_LIFT_TAU": 2.0}
    v = _v_cmd(p, _theta_for_ratio(2.5), np.full(3000, V_M_S))
    assert float(v[-1]) == pytest.approx(35.0, abs=1e-9)
    v = _v_cmd(p | {"SPD_LIFT_VMAX": 30.0}, _theta_for_ratio(2.5), np.full(3000, V_M_S))
    assert float(np.max(v)) == pytest.approx(30.0, abs=1e-9)


def test_non_finite_and_huge_airspeeds_keep_the_command_finite() -> None:
    """Given SPD_LIFT_ON 1, when the airspeed reads NaN, inf or 1e30 among normal values,
    then every V_cmd at a normal reading is finite and within [CRUISE_SPD, SPD_LIFT_VMAX],
    and the bad readings are left out of r (it settles as without them)."""
    speeds = np.full(3000, V_M_S)
    speeds[100::300] = math.nan
    speeds[150::300] = math.inf
    speeds[200::300] = 1e30
    normal = np.abs(speeds) < 100.0
    v = _v_cmd({"SPD_LIFT_ON": 1.0, "SPD_LIFT_TAU": 2.0}, _theta_for_ratio(1.3),
               speeds)[normal]
    assert np.all(np.isfinite(v)) and np.all(v >= V_M_S) and np.all(v <= 35.0)
    assert float(v[-1]) == pytest.approx(V_M_S * math.sqrt(1.3 / 1.1), abs=0.01)  # r unspoilt


def test_a_weak_airframe_in_strong_gusts_keeps_its_clearance_with_the_floor() -> None:
    """Given ndoab-lift in clearance mode (h_cmd = H_MIN 5 m) at level 5, head seas, on seed
    1048, whose airframe has 27 % less lift for its weight than the model (docs/honest-seas.md),
    when flown without the floor and with it, both at the gust floor's cap of 31 m/s the floor
    was chosen with (docs/paper-notes.md 45), then without it the flight comes below H_MIN
    (measured 4.90 m with paper-notes 49's gains) and with it stays above (7.77 m). The honest
    set's cap of 32 m/s (paper-notes 50) alone keeps this flight at 6.65 m."""
    from autopilot.reference import PaperScenario

    def min_clearance(on: float) -> float:
        spec = FlightSpec(controller="ndoab-lift", preset="realistic", sea_level=5,
                          encounter="head", seed=1048, honest=(("heading_deg", 180.0),),
                          params=(("HGT_MODE", 2.0), ("SPD_LIFT_ON", on),
                                  ("SPD_GUST_VMAX", 31.0)),
                          scenario=PaperScenario(duration_s=300.0, final_h_m=5.0))
        m = fly(spec).metrics()
        assert m["outcome"].value == "completed"
        return float(m["min_clearance_m"])

    assert min_clearance(0.0) < 5.0
    assert min_clearance(1.0) > 6.0
