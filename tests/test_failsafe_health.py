"""The rest of issue 24 item 2 (docs/failsafes.md): the radar judged on its own rate and the
INS on its own, so that a biased, drifting, spiking or stuck radar and a jumping or drifting
INS are detected, not only a silent radar; the hold's limit; the envelope protection; the
GCS-link-loss action; each reported (record, HEARTBEAT, SYS_STATUS, STATUSTEXT, the summary,
the review's event lane)."""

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

from autopilot.failsafes import FAILSAFES_ON, GcsLoss, change_texts, failsafe_summary
from autopilot.gcs_link import GcsLink
from autopilot.laws._failsafe import (
    FS_ENVELOPE,
    FS_GCS,
    FS_HOLD,
    FS_INS,
    FS_RADAR,
    envelope_elevator,
)
from autopilot.params import BY_NAME, ParamSet
from autopilot.reference import PaperScenario
from autopilot.vehicle import Vehicle
from gcs_tools.flight import FlightSpec, fly
from gcs_tools.review.events import failsafe_events
from seaskim.wire import DecodedSensors
from sitl_plant.faults import parse_faults

M = mavlink
# the radar failsafe alone: the envelope protection, which the honest gains of the lift
# laws arm (docs/paper-notes.md 49), off
ENVL_OFF = (("FS_ENVL_ENABLE", 0.0),)
ARMED = (("FS_RADAR_ENABLE", 1.0), *ENVL_OFF)
PAPER = FlightSpec(scenario=PaperScenario(duration_s=260.0))
REALISTIC = FlightSpec(controller="ndoab-lift", preset="realistic", encounter="head",
                       sea_level=5, scenario=PaperScenario(duration_s=260.0),
                       params=ENVL_OFF)


# --- each fault kind, in a flight ----------------------------------------------------------
@pytest.mark.parametrize(("fault", "kind", "after_s"), [
    ("radar-bias:200:30", "radar", 0.5),  # a 3 m step: off its own rate at once
    ("radar-stuck:200:30", "radar", 0.5),  # frozen
    ("radar-loss:200:30", "radar", 0.5),  # silent
    ("radar-drift:200:30", "radar", 12.7),  # 0.1 m/s: 1 m (FS_RADAR_JUMP) from its rate
    ("ins-jump:200:30", "ins", 0.5),  # 5 m, against its own vertical speed
    ("ins-drift:200:30", "ins", 12.7),
])
def test_each_sensor_fault_is_detected_in_its_time(fault: str, kind: str, after_s: float
                                                   ) -> None:
    """Given one fault at 200 s in the paper flight, armed: the failsafe of its sensor
    begins within the fault's detection time (FS_RADAR_TIMEOUT after the onset for a step;
    FS_RADAR_JUMP / the drift's rate, 10 s at the defaults plus the correction's lag, for a
    drift), and nothing begins before the onset; the flight completes above its clearance."""
    r = fly(PAPER.with_(params=ARMED, faults=parse_faults([fault])))
    m = r.metrics()
    assert m["outcome"] == "completed" and m["min_clearance_m"] > 12.0
    assert m["failsafe_kinds"].startswith(f"{kind}:")
    first = float(m["failsafe_kinds"].split(":")[1].split(";")[0])
    assert 200.0 < first <= 200.0 + after_s + 0.02, first
    assert m["failsafe_first_s"] == pytest.approx(first, abs=0.01)


def test_spikes_are_rejected_one_by_one_and_start_no_failsafe() -> None:
    """Outliers of 5 m: every one is judged off its rate and not flown (radar_rejected
    counts them, the first just after the onset); the law's errors are those of the clean
    flight, where unarmed the spikes are flown."""
    spec = PAPER.with_(faults=parse_faults(["radar-spikes:200:30"]))
    off, on = fly(spec), fly(spec.with_(params=ARMED))
    clean = fly(PAPER)
    m = on.metrics()
    assert m["failsafe_events"] == 0 and 10 <= m["radar_rejected"] <= 80
    assert 200.0 <= m["radar_rejected_first_s"] < 230.0
    assert off.metrics()["max_error_m"] > 0.3
    assert m["max_error_m"] == pytest.approx(clean.metrics()["max_error_m"], abs=0.01)


def test_an_ins_jump_in_mean_mode_is_flown_on_the_radar() -> None:
    """HGT_MODE mean flies the INS above the mean surface: unarmed, a 5 m INS jump takes the
    aircraft down until the mean-surface estimate catches up (at seed 0 its lowest clearance
    is 9.9 m against the clean flight's 12.7 m with ndoab-lift's honest gains of
    paper-notes 41; 6.6 m with the gains before); armed, the INS failsafe begins within
    FS_RADAR_TIMEOUT and the height loop flies the radar: the clearance stays well above the
    unarmed flight's (12.35 m at seed 0)."""
    mean = REALISTIC.with_(params=(("HGT_MODE", 1.0), *ENVL_OFF))
    spec = mean.with_(faults=parse_faults(["ins-jump:200:0"]))
    off = fly(spec).metrics()
    on = fly(spec.with_(params=(("HGT_MODE", 1.0), *ARMED))).metrics()
    clean = fly(mean).metrics()
    assert off["min_clearance_m"] < clean["min_clearance_m"] - 2.0
    assert on["failsafe_kinds"].startswith("ins:") and on["failsafe_first_s"] < 200.6
    assert on["min_clearance_m"] > off["min_clearance_m"] + 2.0


def test_clean_flights_armed_are_the_unarmed_ones() -> None:
    """No fault, every failsafe armed but the envelope's: no sample is rejected, no failsafe
    begins, the flight is the unarmed one to the bit (paper and realistic)."""
    for base in (PAPER, REALISTIC):
        off, on = fly(base), fly(base.with_(params=ARMED))
        for name in ("h_m", "thrust_n", "elevator_rad"):
            assert np.array_equal(off.series[name], on.series[name]), name
        m = on.metrics()
        assert (m["failsafe_events"], m["radar_rejected"]) == (0, 0)


# --- the step's rules, on a vehicle ---------------------------------------------------------
def _vehicle(**params: float) -> Vehicle:
    return Vehicle(ParamSet({"FS_RADAR_ENABLE": 1.0, "HGT_MEAN_TAU": 1.0} | params),
                   PaperScenario(), 0.01)


def _fly(v: Vehicle, frames: int, t0: float = 0.0, h: float | None = None,
         h_cal: float = 15.0, v_m_s: float = 25.0, theta: float = 0.0697) -> list[Any]:
    out = []
    for k in range(frames):
        t = t0 + 0.01 * k
        radar = 15.0 + 0.3 * math.sin(1.3 * t) if h is None else h
        hdot = 0.39 * math.cos(1.3 * t) if h is None else 0.0
        out.append(v.step(DecodedSensors(t, radar, hdot, v_m_s, 0.0, theta, 0.0, 25.0 * t,
                                         h_cal))[1])
    return out


def test_the_hold_stops_extrapolating_after_fs_hold_max() -> None:
    """No INS (the failsafe cannot fly), the radar lost while climbing at 1 m/s: the hold
    extrapolates for FS_HOLD_MAX, then holds that height (FS_HOLD, a WARNING); unarmed it
    extrapolates for ever."""
    for armed in (1.0, 0.0):
        v = _vehicle(FS_RADAR_ENABLE=armed, FS_HOLD_MAX=1.0)
        for k in range(100):  # a radar climbing at 1 m/s
            v.step(DecodedSensors(0.01 * k, 15.0 + 0.01 * k, 1.0, 25.0, 0.0, 0.0697, 0.0,
                                  0.25 * k, math.nan))
        d = [v.step(DecodedSensors(1.0 + 0.01 * k, math.nan, math.nan, 25.0, 0.0, 0.0697,
                                   0.0, 25.0, math.nan))[1] for k in range(300)]
        held = [x.h_d_m - x.e_h_m for x in d]  # the height the law flew
        if armed:
            assert held[-1] == pytest.approx(15.99 + 1.0, abs=0.02)
            assert d[50].failsafe == 0 and d[-1].failsafe == FS_HOLD
            assert "radar hold at its limit" in v.events[-1].text
            assert v.events[-1].severity == M.MAV_SEVERITY_WARNING
        else:
            assert held[-1] == pytest.approx(15.99 + 2.99, abs=0.02) and d[-1].failsafe == 0


def test_envelope_protection_acts_after_its_time_and_holds_for_a_second() -> None:
    """FS_ENVL_ENABLE: an airspeed below FS_ASPD_MIN for FS_ENVL_TIME gives full thrust
    (FS_ENVELOPE, CRITICAL); it stays a second after the airspeed is back, then clears; an
    excursion shorter than FS_ENVL_TIME does nothing; unarmed nothing at all."""
    v = _vehicle(FS_ENVL_ENABLE=1.0, FS_ENVL_TIME=0.25)
    _fly(v, 100)
    d = _fly(v, 20, 1.0, v_m_s=17.0)  # 0.2 s: shorter than FS_ENVL_TIME
    assert all(x.failsafe == 0 for x in d)
    _fly(v, 10, 1.2)
    d = _fly(v, 30, 1.3, v_m_s=17.0)
    assert d[23].failsafe == 0 and d[-1].failsafe == FS_ENVELOPE
    cmd, _ = v.controller.result()
    assert cmd.thrust_n == v.params["THR_MAX"]
    assert "FAILSAFE envelope" in v.events[-1].text
    d = _fly(v, 150, 1.6)
    assert d[90].failsafe == FS_ENVELOPE and d[-1].failsafe == 0
    assert v.events[-1].text == "envelope failsafe cleared"
    v = _vehicle(FS_ENVL_ENABLE=0.0)
    assert all(x.failsafe == 0 for x in _fly(v, 100, 0.0, v_m_s=17.0))


def test_a_high_angle_of_attack_takes_the_more_nose_down_elevator() -> None:
    """Theta - gamma above FS_AOA_MAX: full thrust, and the elevator whichever of the law's
    and Eq. 13's to gamma + FS_AOA_MAX - 2 deg pitches the nose down more (the pitch
    acceleration g_the x elevator smaller, whatever the sign convention)."""
    assert envelope_elevator(0.1, -0.2, 5.0) == -0.2 and envelope_elevator(0.1, 0.3, 5.0) == 0.1
    assert envelope_elevator(0.1, 0.3, -5.0) == 0.3 and envelope_elevator(math.nan, 0.3, 1) == 0.3
    assert envelope_elevator(0.1, math.nan, 5.0) == 0.1
    v = _vehicle(FS_ENVL_ENABLE=1.0, FS_ENVL_TIME=0.0)
    _fly(v, 100)
    d = _fly(v, 5, 1.0, theta=math.radians(16.0))  # the paper's law pitches down itself
    assert d[-1].failsafe == FS_ENVELOPE
    cmd, dbg = v.controller.result()
    assert cmd.thrust_n == v.params["THR_MAX"] and cmd.elevator_rad == dbg.elevator_unsat_rad


# --- the GCS link ---------------------------------------------------------------------------
def _telemetry(link: GcsLink, now: float) -> list[Any]:
    rx = M.MAVLink(None)
    out: list[Any] = []
    for f in link.telemetry(now):
        out += rx.parse_buffer(f) or []
    return out


def _heartbeat(link: GcsLink, now: float) -> None:
    gcs = M.MAVLink(None, srcSystem=255, srcComponent=190)
    msg = M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)
    link.on_datagram(msg.pack(gcs), now)


@pytest.mark.parametrize(("action", "mode", "target"), [
    (0, "AUTO", 15.0), (1, "GUIDED", 50.0), (2, "GUIDED", 20.0)])
def test_gcs_link_loss_continues_holds_or_climbs(action: int, mode: str, target: float
                                                ) -> None:
    """A station heard, then silent for FS_LONG_TIMEOUT (wall time, as the link counts it):
    FS_GCS, HEARTBEAT CRITICAL, a STATUSTEXT naming the action, and the action (continue:
    AUTO's descent to 15 m goes on; hold: GUIDED at the height commanded now, 50 m in the
    cruise; climb: to FS_CLIMB_HGT); its next heartbeat clears
    the bit. No station ever heard: nothing."""
    v = _vehicle(FS_RADAR_ENABLE=0.0, FS_LONG_ACTN=float(action), FS_LONG_TIMEOUT=5.0)
    _fly(v, 10)
    link = GcsLink(v)
    _telemetry(link, 100.0)
    assert v.failsafe == 0  # never heard: no loss
    _heartbeat(link, 101.0)
    _telemetry(link, 105.0)
    assert v.failsafe == 0
    msgs = _telemetry(link, 106.5)
    assert v.failsafe == FS_GCS and v.mode == mode and v.target_h_m == pytest.approx(target)
    _fly(v, 2, 0.1)
    assert v.failsafe == FS_GCS  # the controller's steps keep the vehicle's bit
    (hb,) = [m for m in _telemetry(link, 108.0) if m.get_type() == "HEARTBEAT"]
    assert hb.system_status == M.MAV_STATE_CRITICAL
    texts = [m.text for m in msgs if m.get_type() == "STATUSTEXT"]
    assert any(t.startswith("FAILSAFE GCS") and ("continue", "hold", "climb")[action] in t
               for t in texts), texts
    _heartbeat(link, 110.0)
    assert v.failsafe == 0 and v.events[-1].text == "gcs failsafe cleared"
    assert failsafe_summary(v.failsafe_log)["failsafe_kinds"].startswith("gcs:")


def test_the_loss_clock_is_the_stations() -> None:
    p = ParamSet({"FS_LONG_TIMEOUT": 3.0})
    g = GcsLoss()
    assert g.update(50.0, p) is None  # nothing heard yet
    g.heard(10.0)
    assert g.update(13.0, p) is None and g.update(13.01, p) == "continue"
    assert g.update(20.0, p) is None  # once
    assert g.heard(21.0) and not g.heard(22.0)


# --- reporting ------------------------------------------------------------------------------
def test_every_bit_has_its_texts_and_the_lane_shows_them() -> None:
    p = ParamSet()
    for bit in (FS_RADAR, FS_ENVELOPE, FS_GCS, FS_HOLD, FS_INS):
        ((sev, text),) = change_texts(0, bit, p)
        assert sev in (M.MAV_SEVERITY_CRITICAL, M.MAV_SEVERITY_WARNING) and text
        ((sev, text),) = change_texts(bit, 0, p)
        assert sev == M.MAV_SEVERITY_NOTICE and text.endswith("failsafe cleared")
    series = {"t_s": np.array([0.0, 1.0, 2.0, 3.0]),
              "failsafe": np.array([0.0, 1.0, 17.0, 16.0])}
    lane = failsafe_events(series, p)
    assert [(t, lvl) for t, lvl, _ in lane] == [(1.0, "CRITICAL"), (2.0, "CRITICAL"),
                                                (3.0, "NOTICE")]
    assert "FAILSAFE INS" in lane[1][2]
    assert failsafe_events(series, p, [(1.0, "CRITICAL", "FAILSAFE radar: x")]) == []


def test_the_sys_status_health_bits() -> None:
    """LASER_POSITION (the radar) cleared on a sample not used; AHRS (the INS) cleared while
    the INS is suspect."""
    v = _vehicle(FS_RADAR_TIMEOUT=0.05)
    _fly(v, 300)
    link = GcsLink(v)
    (st,) = [m for m in _telemetry(link, 0.0) if m.get_type() == "SYS_STATUS"]
    ahrs = M.MAV_SYS_STATUS_AHRS
    assert st.onboard_control_sensors_present & ahrs and st.onboard_control_sensors_health & ahrs
    _fly(v, 50, 3.0, h_cal=25.0)  # the INS jumps 10 m
    (st,) = [m for m in _telemetry(link, 10.0) if m.get_type() == "SYS_STATUS"]
    assert v.failsafe & FS_INS and not st.onboard_control_sensors_health & ahrs


def test_the_parameters_are_settable_in_flight_and_off_by_default() -> None:
    p = ParamSet()
    for name in ("FS_RADAR_ENABLE", "FS_ENVL_ENABLE", "FS_LONG_ACTN"):
        assert p[name] == 0.0 and BY_NAME[name].integer
    for name in ("FS_RADAR_JUMP", "FS_RADAR_TAU", "FS_HOLD_MAX", "FS_ASPD_MIN", "FS_AOA_MAX",
                 "FS_ENVL_TIME", "FS_LONG_TIMEOUT"):
        assert len(name) <= 16 and BY_NAME[name].min <= p[name] <= BY_NAME[name].max
    assert dict(FAILSAFES_ON) == {"FS_RADAR_ENABLE": 1.0}  # not the envelope protection
    v = _vehicle(FS_RADAR_TIMEOUT=0.05)  # a jump gate set in flight is the next step's
    _fly(v, 100)
    v.params.set("FS_RADAR_JUMP", 0.05)
    d = _fly(v, 3, 1.0, h=15.5)
    assert not d[0].radar_healthy


# --- the command line -----------------------------------------------------------------------
def test_gcs_fly_arms_them_and_names_what_began(tmp_path: Path) -> None:
    """`gcs fly --failsafes` on the issue's --radar-dropout 0.99 flight: the radar failsafe
    at 0.49 s, the flight near its command; a bad --param is a usage error, no traceback."""
    base = [sys.executable, "-m", "gcs_tools", "fly", "--preset", "realistic", "--controller",
            "ndoab-lift", "--encounter", "head", "--sea-state", "5", "--duration", "200",
            "--radar-dropout", "0.99"]
    r = subprocess.run([*base, "--failsafes", "--json", str(tmp_path / "m.json")],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "failsafe: " in r.stdout and "radar:0.49" in r.stdout
    m = json.loads((tmp_path / "m.json").read_text())
    assert m["outcome"] == "completed" and m["failsafe_kinds"].startswith("radar:0.49")
    assert m["cmd_error_max_m"] < 5.0 and m["cmd_error_over_10m_s"] == 0.0
    for bad in (["--param", "FS_NOPE=1"], ["--param", "FS_RADAR_ENABLE=3"],
                ["--param", "FS_HOLD_MAX"]):
        r = subprocess.run([*base, *bad], capture_output=True, text=True, timeout=600)
        assert r.returncode == 2 and "Traceback" not in r.stderr and "error" in r.stderr, bad


def test_a_failsafe_parameter_set_over_the_link_acts_in_flight() -> None:
    """PARAM_SET FS_LONG_ACTN 2 from a station: PARAM_VALUE 2 back, and the loss that
    follows climbs; PARAM_SET FS_RADAR_ENABLE 1 in flight arms the radar's judgement at the
    next step."""
    v = _vehicle(FS_RADAR_ENABLE=0.0, FS_LONG_TIMEOUT=5.0)
    _fly(v, 10)
    link = GcsLink(v)
    gcs = M.MAVLink(None, srcSystem=255, srcComponent=190)
    rx = M.MAVLink(None)
    for name, value in (("FS_LONG_ACTN", 2.0), ("FS_RADAR_ENABLE", 1.0)):
        msg = M.MAVLink_param_set_message(1, 1, name.encode(), value,
                                          M.MAV_PARAM_TYPE_REAL32)
        replies = [m for f in link.on_datagram(msg.pack(gcs), 1.0)
                   for m in rx.parse_buffer(f) or []]
        (pv,) = [m for m in replies if m.get_type() == "PARAM_VALUE"]
        assert pv.param_id == name and pv.param_value == value
    d = _fly(v, 3, 0.1, h=15.0)  # the same sample again: frozen, judged only when armed
    assert d[0].radar_healthy and not d[-1].radar_healthy
    _heartbeat(link, 2.0)
    _telemetry(link, 7.5)
    assert v.failsafe & FS_GCS and v.target_h_m == pytest.approx(20.0)
