"""The gust floor on the attitude laws' airspeed command (SPD_GUST_K; docs/paper-notes.md 40)
and the encounter a command line gets from --heading-deg.

The floor's arithmetic is checked on the compiled law against the formula, fed airspeeds
whose RMS is known; the flights check what it is for (gust stalls at levels 6-7) and that the
paper's and the ideal plant's flights keep CRUISE_SPD exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.control import Controller, Sensors
from autopilot.params import ParamSet, for_paper
from autopilot.reference import RefPoint
from gcs_tools.commands import build_parser
from gcs_tools.commands.fly import spec_from_args
from gcs_tools.flight import FlightSpec, fly
from gcs_tools.flight.honest_gains import HONEST_GAINS
from seaskim import api

DT_S = 0.01


def _v_cmd(params: dict[str, float], speeds: np.ndarray, law: str = "ndoab-lift"
           ) -> np.ndarray:
    """The airspeed command of each step of ``law`` fed the airspeeds ``speeds`` (m/s) in
    level flight at 15 m (V_cmd = V + the debug record's V_cmd - V)."""
    ctrl = Controller(ParamSet(for_paper(law) | params))
    out = np.empty(len(speeds))
    for i, v in enumerate(speeds):
        s = Sensors(i * DT_S, 15.0, 0.0, float(v), 0.0, 0.07, 0.0)
        _, dbg = ctrl.update(s, RefPoint(15.0, 0.0, 0.0), DT_S)
        out[i] = float(v) + dbg.extra[2]
    return out


def _square(mean: float, amp: float, period_s: float, duration_s: float) -> np.ndarray:
    t = np.arange(0.0, duration_s, DT_S)
    return mean + amp * np.where((t % period_s) < period_s / 2.0, 1.0, -1.0)


@pytest.mark.parametrize("law", ["ndoab-lift", "tecs"])
def test_off_is_cruise_speed_exactly(law: str) -> None:
    """Given SPD_GUST_K 0 (the default), when the airspeed swings +-4 m/s, then V_cmd is
    CRUISE_SPD at every step, to the bit."""
    v = _v_cmd({}, _square(25.0, 4.0, 2.0, 60.0), law)
    assert np.all(v == 25.0)


def test_floor_follows_the_rms_of_the_airspeed_error() -> None:
    """Given K 2, VS 20 m/s, tau 10 s, when the airspeed is a +-2.5 m/s square wave (RMS
    about its mean 2.5 m/s) for 8 tau, then V_cmd settles at VS + K 2.5 = 25 -> 25 m/s is
    CRUISE_SPD, so with VS 22 it settles at 27 m/s (within 0.15 m/s: the mean of the error
    moves with V_cmd, the square wave does not); a K of 4 reaches the cap SPD_GUST_VMAX."""
    wave = _square(25.0, 2.5, 2.0, 80.0)
    v = _v_cmd({"SPD_GUST_K": 2.0, "SPD_GUST_VS": 22.0, "SPD_GUST_TAU": 10.0}, wave)
    late = v[-1000:]
    assert float(np.max(np.abs(late - 27.0))) < 0.15, (late.min(), late.max())
    assert v[0] == 25.0  # no gusts yet: the cruise speed
    v = _v_cmd({"SPD_GUST_K": 4.0, "SPD_GUST_VS": 22.0, "SPD_GUST_TAU": 10.0,
                "SPD_GUST_VMAX": 29.0}, wave)
    assert float(np.max(v)) == pytest.approx(29.0, abs=1e-12)
    assert float(v[-1]) == pytest.approx(29.0, abs=1e-12)


def test_a_steady_error_is_not_a_gust() -> None:
    """Given K 5, when the airspeed sits 3 m/s below the command (a climb, a slow engine) with
    no fluctuation, then V_cmd stays CRUISE_SPD: s is the RMS about the running mean."""
    v = _v_cmd({"SPD_GUST_K": 5.0}, np.full(6000, 22.0))
    assert float(np.max(v)) < 25.0 + 5.0 * 0.1  # the mean's own start-up transient only
    assert float(v[-1]) == 25.0


def test_a_flight_starts_at_the_cap_with_s0_and_slows_down_in_calm_air() -> None:
    """Given K 5, VS 16 and SPD_GUST_S0 3 m/s (the honest plant's), when the airspeed follows
    the command exactly (no gust, no lag), then the first command is the 31 m/s cap and it
    comes down as s does, s^2 = 9 exp(-t / tau): to 25 m/s once 5 s < 1.8 m/s, at
    t = tau ln(9 / 1.8^2) = 30.6 s for tau 30 s (within 0.2 s), never rising on the way."""
    p = for_paper("ndoab-lift") | {"SPD_GUST_K": 5.0, "SPD_GUST_S0": 3.0}
    ctrl = Controller(ParamSet(p))
    v, cmds = 31.0, []
    for i in range(6000):
        _, dbg = ctrl.update(Sensors(i * DT_S, 15.0, 0.0, v, 0.0, 0.07, 0.0),
                             RefPoint(15.0, 0.0, 0.0), DT_S)
        v = v + dbg.extra[2]  # the command of this step, flown exactly by the next
        cmds.append(v)
    c = np.array(cmds)
    assert c[0] == pytest.approx(31.0, abs=0.01)
    assert np.all(np.diff(c) <= 1e-9)
    t_back = float(np.argmax(c <= 25.0)) * DT_S
    assert t_back == pytest.approx(30.0 * math.log(9.0 / 1.8**2), abs=0.2), t_back
    assert c[-1] == 25.0


def test_non_finite_and_huge_airspeeds_keep_the_command_finite() -> None:
    """Given K 5, when the airspeed reads NaN, inf or 1e30 among normal values, then every
    V_cmd at every step with a normal reading (V + (V_cmd - V) loses V_cmd at the others) is
    finite and within [CRUISE_SPD, SPD_GUST_VMAX]: the bad readings did not spoil the state."""
    speeds = _square(25.0, 1.0, 2.0, 20.0)
    speeds[100::300] = math.nan
    speeds[150::300] = math.inf
    speeds[200::300] = 1e30
    normal = np.abs(speeds) < 100.0
    v = _v_cmd({"SPD_GUST_K": 5.0}, speeds)[normal]
    assert np.all(np.isfinite(v)) and np.all(v >= 25.0) and np.all(v <= 31.0)


def test_on_for_the_attitude_laws_on_the_honest_plant_only() -> None:
    """Given the honest plant, each attitude law (tecs too, since its TECS_SPDWGHT 0) flies
    SPD_GUST_K 5; the ideal plant and the paper's thrust-channel laws keep 0."""
    for law in ("ndoab-lift", "bs-lift", "pid-lift", "tecs", "ndoab-preview"):
        assert HONEST_GAINS[law]["SPD_GUST_K"] == 5.0
        assert HONEST_GAINS[law]["SPD_GUST_S0"] == 3.0
        assert HONEST_GAINS[law]["SPD_GUST_VS"] == 18.0
        spec = FlightSpec(controller=law, preset="realistic", sea_level=6, encounter="head")
        assert spec.param_set()["SPD_GUST_K"] == 5.0
        assert spec.with_(ideal_plant=True).param_set()["SPD_GUST_K"] == 0.0
    assert FlightSpec(controller="ndoab", preset="realistic",
                      sea_level=6).param_set()["SPD_GUST_K"] == 0.0


def test_the_cap_is_each_lift_laws_own_on_the_honest_plant_only() -> None:
    """Given paper-notes 50's caps, each lift law's honest flight commands at most its own
    SPD_GUST_VMAX (ndoab-lift and pid-lift 32, bs-lift and tecs 33 m/s); ndoab-preview (its
    own study) and the ideal plant keep the default 31 m/s."""
    caps = {"ndoab-lift": 32.0, "bs-lift": 33.0, "pid-lift": 32.0, "tecs": 33.0,
            "ndoab-preview": 31.0}
    for law, cap in caps.items():
        spec = FlightSpec(controller=law, preset="realistic", sea_level=7, encounter="head")
        assert spec.param_set()["SPD_GUST_VMAX"] == cap
        assert spec.with_(ideal_plant=True).param_set()["SPD_GUST_VMAX"] == 31.0


@pytest.mark.parametrize("seed", [1004, 1007])
def test_the_floor_keeps_a_level_7_beam_sea_flight_out_of_a_gust_stall(seed: int) -> None:
    """Given ndoab-lift on the honest plant at level 7, beam seas (the 708 s paper scenario),
    when flown with the gust floor (the honest default) and without (SPD_GUST_K 0), then
    without it the flight ends in a gust stall and with it the flight completes, its airspeed
    command at the law's honest cap (SPD_GUST_VMAX 32 m/s, docs/paper-notes.md 50) for most of
    the hold (of seeds 1000-1011 at this heading, with the gains of docs/paper-notes.md 49, 10
    were lost without the floor and 4 with it; these two are of the 6 it saved)."""
    base = dict(controller="ndoab-lift", preset="realistic", sea_state=7, heading_deg=90,
                seed=seed)
    off = api.fly(**base, param=["SPD_GUST_K=0"])
    on = api.fly(**base)
    assert off.outcome == "envelope"
    assert on.outcome == "completed"
    r = on.records
    v_cmd = (r["v_m_s"] + r["v_err_m_s"]).to_numpy()
    hold = r.index.to_numpy() >= 120.0
    cap = HONEST_GAINS["ndoab-lift"]["SPD_GUST_VMAX"]
    assert float(np.median(v_cmd[hold])) == pytest.approx(cap, abs=0.01)


def test_ideal_plant_flight_keeps_cruise_speed() -> None:
    """Given the realistic preset's sea on the ideal plant (no turbulence, SPD_GUST_K 0), the
    airspeed command is CRUISE_SPD for the whole flight."""
    r = fly(FlightSpec(controller="ndoab-lift", preset="realistic", sea_level=6,
                       encounter="head", ideal_plant=True))
    s = r.series
    assert np.all(s["v_m_s"] + s["v_err_m_s"] == pytest.approx(25.0, abs=1e-4))


@pytest.mark.parametrize(("flags", "encounter"), [
    ([], "fixed"), (["--heading-deg", "90"], "head"),
    (["--heading-deg", "90", "--encounter", "following"], "following"),
    (["--encounter", "fixed", "--heading-deg", "90"], "fixed")])
def test_a_heading_flies_through_the_wave_field(flags: list[str], encounter: str) -> None:
    """Given gcs fly's flags, the encounter is head (moving through the waves) when only
    --heading-deg is given, the paper's fixed point when neither is, and --encounter when
    given."""
    spec = spec_from_args(build_parser().parse_args(
        ["fly", "--preset", "realistic", "--sea-state", "5", *flags]))
    assert spec.encounter == encounter
    assert spec.plant_config().encounter == encounter
