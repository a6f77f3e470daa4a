"""The radar failsafe (issue 24 item 2, its first part; docs/failsafes.md): off by default
(every flight as before), armed it judges each radar sample, flies on the INS and climbs
when the radar has been unhealthy for FS_RADAR_TIMEOUT, and says so in the debug record,
HEARTBEAT system_status, SYS_STATUS health, STATUSTEXT and the summaries."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.gcs_link import GcsLink
from autopilot.laws import _core
from autopilot.params import ParamSet
from autopilot.reference import PaperScenario
from autopilot.vehicle import Vehicle, failsafe_changes, failsafe_summary
from gcs_tools.flight import FlightSpec, fly, merged_series
from seaskim.wire import DecodedSensors
from sitl_plant.altimeter import AltimeterParams
from sitl_plant.faults import parse_faults

M = mavlink
PY = sys.executable
# the radar failsafe alone: the envelope protection, which the honest gains of the lift
# laws arm (docs/paper-notes.md 49), off
ENVL_OFF = (("FS_ENVL_ENABLE", 0.0),)
ARMED = (("FS_RADAR_ENABLE", 1.0), *ENVL_OFF)
SC = PaperScenario(duration_s=300.0)
REALISTIC = FlightSpec(controller="ndoab-lift", preset="realistic", encounter="head",
                       sea_level=5, scenario=SC, params=ENVL_OFF)


def _onset(series: dict[str, np.ndarray]) -> float | None:
    on = np.flatnonzero(series["failsafe"] > 0)
    return float(series["t_s"][on[0]]) if len(on) else None


@pytest.mark.parametrize("kind", ["radar-loss", "radar-stuck"])
def test_a_silent_or_stuck_radar_is_flown_on_the_ins_up_to_the_failsafe_height(
        kind: str) -> None:
    """Given the realistic head sea and a radar lost or stuck from 200 s for 30 s, unarmed
    and following the whole radar height (HGT_FOLLOW_K = 1: the honest gains' 0.37 flies
    most of the height on the INS, and may survive it) the flight ends (impact, or the
    envelope); armed, the failsafe begins FS_RADAR_TIMEOUT
    after the onset, the aircraft climbs on the INS to FS_CLIMB_HGT and completes, never
    below its clearance before the fault."""
    spec = REALISTIC.with_(faults=parse_faults([f"{kind}:200:30"]))
    off = fly(spec.with_(params=(("HGT_FOLLOW_K", 1.0), *ENVL_OFF)))
    assert off.outcome.value in ("impact", "envelope")
    r = fly(spec.with_(params=ARMED))
    s, m = r.series, r.metrics()
    assert m["outcome"] == "completed"
    assert _onset(s) == pytest.approx(200.5, abs=0.011)
    assert (m["failsafe_events"], m["failsafe_first_s"]) == (1, _onset(s))
    hold = s["t_s"] > 230.0  # latched: at 20 m above the mean surface, on the INS
    assert np.all(s["failsafe"][hold] == 1)
    assert abs(np.median(s["h_cal_m"][hold]) - 20.0) < 2.0
    assert m["min_clearance_m"] > 5.0
    assert np.all(s["radar_healthy"][(s["t_s"] > 200.005) & (s["t_s"] < 230.0)] == 0.0)


def test_armed_changes_nothing_in_a_clean_flight_and_unarmed_nothing_at_all() -> None:
    """No fault: armed, no sample is judged unhealthy and the flight is the unarmed one to
    the bit; unarmed (the default) the failsafe columns are 0 and 1 throughout."""
    clean = fly(REALISTIC.with_(scenario=PaperScenario(duration_s=200.0)))
    armed = fly(REALISTIC.with_(scenario=PaperScenario(duration_s=200.0), params=ARMED))
    for name in ("h_m", "thrust_n", "elevator_rad"):
        assert np.array_equal(clean.series[name], armed.series[name]), name
    assert np.all(armed.series["radar_healthy"] == 1.0) and np.all(armed.series["failsafe"] == 0)
    assert np.all(clean.series["failsafe"] == 0) and np.all(clean.series["radar_healthy"] == 1)
    assert armed.metrics()["failsafe_events"] == 0 and armed.metrics()["failsafe_first_s"] is None


def test_the_issues_dropout_flight_ends_on_the_ins_not_twenty_km_away() -> None:
    """`--radar-dropout 0.99` (issue 24): armed, the failsafe takes it at once and the
    flight completes near its height; unarmed it leaves the envelope."""
    spec = FlightSpec(controller="ndoab-lift", preset="realistic", encounter="head",
                      sea_level=5, altimeter=AltimeterParams(dropout_prob=0.99),
                      params=ENVL_OFF)
    assert fly(spec).outcome.value != "completed"
    r = fly(spec.with_(params=ARMED))
    m = r.metrics()
    assert m["outcome"] == "completed" and m["failsafe_events"] == 1
    assert m["failsafe_first_s"] < 5.0
    assert 40.0 < float(np.median(r.series["h_cal_m"])) < 60.0  # held from the 50 m cruise


def test_spikes_are_not_flown_when_armed() -> None:
    """Outliers of 8 m: armed, the samples beyond the gate are not used (radar_healthy 0
    on them, the law flies the hold), and no failsafe begins."""
    spec = REALISTIC.with_(faults=parse_faults(["radar-spikes:150:100:8"]))
    r = fly(spec.with_(params=ARMED))
    s = r.series
    spikes = np.count_nonzero(s["radar_healthy"] == 0.0)
    assert 30 < spikes < 200 and r.metrics()["failsafe_events"] == 0
    assert np.all(s["radar_healthy"][s["fault_mask"] == 0] == 1.0)


# --- the step's rules, on the controller's own record ---------------------------------------
def _vehicle(scenario: PaperScenario | None = None, **params: float) -> Vehicle:
    return Vehicle(ParamSet({"FS_RADAR_ENABLE": 1.0, "HGT_MEAN_TAU": 1.0} | params),
                   scenario or PaperScenario(), 0.01)


def _fly(v: Vehicle, frames: int, h: float | None = None, t0: float = 0.0,
         h_cal: float = 15.0) -> list[Any]:
    out = []
    for k in range(frames):
        t = t0 + 0.01 * k
        radar = 15.0 + 0.3 * math.sin(1.3 * t) if h is None else h
        hdot = 0.39 * math.cos(1.3 * t) if h is None else (0.0 if math.isfinite(h) else h)
        out.append(v.step(DecodedSensors(t, radar, hdot, 25.0, 0.0, 0.0697, 0.0, 25.0 * t,
                                         h_cal))[1])
    return out


def test_the_timeout_and_the_latch() -> None:
    """Unhealthy one frame short of FS_RADAR_TIMEOUT: no failsafe (the timer restarts on a
    healthy sample); unhealthy for it: the failsafe, latched when the radar comes back,
    cleared when disarmed; frozen samples count as unhealthy."""
    v = _vehicle(FS_RADAR_TIMEOUT=0.2)
    _fly(v, 300)
    d = _fly(v, 19, math.nan, 3.0)
    assert d[-1].failsafe == 0 and not d[-1].radar_healthy
    _fly(v, 10, None, 3.19)
    d = _fly(v, 21, 14.0, 3.29)  # the same reading 21 times: frozen from the second
    assert [x.failsafe for x in d][-2:] == [0, 1] and not d[-1].radar_healthy
    assert d[0].radar_healthy and not d[1].radar_healthy
    d = _fly(v, 50, None, 3.5)
    assert all(x.failsafe == 1 for x in d) and d[-1].radar_healthy  # latched
    assert v.failsafe == 1 and v.events[-1].severity == M.MAV_SEVERITY_CRITICAL
    assert "FAILSAFE radar" in v.events[-1].text
    v.params.set("FS_RADAR_ENABLE", 0.0)
    d = _fly(v, 2, None, 4.0)
    assert d[-1].failsafe == 0 and v.events[-1].text == "radar failsafe cleared"
    assert failsafe_summary(v.failsafe_log) == {"failsafe_events": 1,
                                                "failsafe_first_s": pytest.approx(3.49),
                                                "failsafe_kinds": "radar:3.49"}


def test_the_failsafe_climbs_from_where_it_was_at_its_rate_or_follows_a_higher_reference(
        ) -> None:
    low = PaperScenario(initial_h_m=12.0, final_h_m=10.0, cruise_s=100.0)  # h_d 12 m
    v = _vehicle(low, FS_RADAR_TIMEOUT=0.05, FS_CLIMB_HGT=20.0, FS_CLIMB_RATE=2.0)
    _fly(v, 200, None, 0.0, h_cal=15.0)
    d = _fly(v, 400, math.nan, 2.0, h_cal=15.0)
    s = v.controller.core()["s"][0]["fs"]
    t0, h0 = float(s["t0_s"]), float(s["h0_m"])
    assert t0 == pytest.approx(2.04) and h0 == pytest.approx(15.0, abs=0.5)
    k = 100  # 1 s after the onset
    assert d[k].h_d_m == pytest.approx(h0 + 2.0 * (2.0 + 0.01 * k - t0)) and d[k].hdot_d_m_s == 2.0
    assert d[-1].h_d_m == 20.0 and d[-1].hdot_d_m_s == 0.0
    # the paper scenario's reference starts at 50 m: above the climb height, it is flown
    v = _vehicle(FS_RADAR_TIMEOUT=0.05, FS_CLIMB_HGT=20.0)
    d = _fly(v, 20, math.nan, 0.0, h_cal=50.0)
    assert d[-1].failsafe == 1 and d[-1].h_d_m == pytest.approx(50.0)


def test_no_ins_no_failsafe() -> None:
    """Without an inertial height the failsafe has nothing to fly on: it never begins (the
    hold flies, as unarmed)."""
    v = _vehicle(FS_RADAR_TIMEOUT=0.05)
    d = _fly(v, 100, math.nan, 0.0, h_cal=math.nan)
    assert all(x.failsafe == 0 for x in d)


def test_a_reset_clears_the_failsafe() -> None:
    v = _vehicle(FS_RADAR_TIMEOUT=0.05)
    _fly(v, 20, math.nan, 0.0)
    assert v.failsafe == 1
    v.reset()
    assert v.failsafe == 0 and not bool(v.controller.core()["s"][0]["fs"]["active"])


# --- what a ground station sees -------------------------------------------------------------
def _telemetry(link: GcsLink, now: float) -> list[Any]:
    rx = M.MAVLink(None)
    out: list[Any] = []
    for f in link.telemetry(now):
        out += rx.parse_buffer(f) or []
    return out


def test_heartbeat_sys_status_and_statustext_say_it() -> None:
    v = _vehicle(FS_RADAR_TIMEOUT=0.05)
    _fly(v, 300)
    link = GcsLink(v)
    msgs = _telemetry(link, 0.0)
    (hb,) = [m for m in msgs if m.get_type() == "HEARTBEAT"]
    (st,) = [m for m in msgs if m.get_type() == "SYS_STATUS"]
    laser = M.MAV_SYS_STATUS_SENSOR_LASER_POSITION
    assert hb.system_status == M.MAV_STATE_ACTIVE and st.onboard_control_sensors_health & laser
    _fly(v, 20, math.nan, 3.0)
    msgs = _telemetry(link, 10.0)
    (hb,) = [m for m in msgs if m.get_type() == "HEARTBEAT"]
    (st,) = [m for m in msgs if m.get_type() == "SYS_STATUS"]
    texts = [m for m in msgs if m.get_type() == "STATUSTEXT"]
    assert hb.system_status == M.MAV_STATE_CRITICAL
    assert st.onboard_control_sensors_present & laser
    assert not st.onboard_control_sensors_health & laser
    assert [t.severity for t in texts if "FAILSAFE" in t.text] == [M.MAV_SEVERITY_CRITICAL]


def test_failsafe_changes_of_a_record_column() -> None:
    t = (np.arange(6) * 0.01).astype(np.float64)
    f = np.array([0.0, 0.0, 1.0, np.nan, 0.0, 1.0])
    changes = failsafe_changes(t, f)
    assert [(c.t_s, c.failsafe) for c in changes] == [(0.02, 1), (0.04, 0), (0.05, 1)]
    assert failsafe_summary(changes) == {"failsafe_events": 2, "failsafe_first_s": 0.02,
                                         "failsafe_kinds": "radar:0.02"}


def test_the_parameters_are_in_the_table_off_by_default() -> None:
    p = ParamSet()
    assert p["FS_RADAR_ENABLE"] == 0.0 and p["FS_RADAR_TIMEOUT"] == 0.5
    assert p["FS_CLIMB_HGT"] == 20.0 and p["FS_CLIMB_RATE"] == 1.0 and p["FS_RADAR_GATE"] == 2.0
    assert {"radar_enable", "radar_timeout", "radar_gate", "climb_hgt", "climb_rate"} <= set(
        _core.CONFIG["fs"].names or ())


# --- two processes --------------------------------------------------------------------------
def test_two_process_failsafe_equals_in_process_and_reaches_the_summary(tmp_path: Path) -> None:
    argv = [PY, "-m", "gcs_tools", "sim", "--quiet", "--out", str(tmp_path), "--duration",
            "80", "--fault", "radar-loss:50:10", "--param", "FS_RADAR_ENABLE=1"]
    r = subprocess.run(argv, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    sim = merged_series(tmp_path)
    ref = fly(FlightSpec(scenario=PaperScenario(duration_s=80.0), params=ARMED,
                         faults=parse_faults(["radar-loss:50:10"])))
    for name in ("h_m", "thrust_n", "elevator_rad"):
        assert np.max(np.abs(sim[name] - ref.series[name])) <= 1e-9, name
    assert np.array_equal(sim["failsafe"], ref.series["failsafe"])
    assert np.array_equal(sim["radar_healthy"], ref.series["radar_healthy"])
    summary = json.loads((tmp_path / "summary.json").read_text())
    m = ref.metrics()
    assert m["failsafe_events"] == 1
    assert (summary["failsafe_events"], summary["failsafe_first_s"]) == (
        m["failsafe_events"], pytest.approx(m["failsafe_first_s"], abs=1e-9))
    assert summary["failsafe_kinds"] == m["failsafe_kinds"] == "radar:50.49"
    assert (summary["radar_rejected"], summary["radar_rejected_first_s"]) == (
        m["radar_rejected"], m["radar_rejected_first_s"])
