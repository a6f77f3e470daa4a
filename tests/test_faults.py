"""Injected faults (issue 24 item 1): each kind does what docs/faults.md says at exactly the
frames it says (the Plant API against a twin without the fault, and a compiled in-process
flight), the truth stays true and records fault_mask, the parser's refusals are one line
(exit 2 on the command lines), a faulty two-process flight equals the in-process one, the
summaries list the faults, the campaign key reaches the flights."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tomllib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from autopilot.reference import PaperScenario
from gcs_tools.experiments import CampaignSpec, Scenario, flights, spec_from_mapping, spec_to_toml
from gcs_tools.experiments.campaign import fly_all, grid_rows
from gcs_tools.experiments.campaign_spec import PlantOptions, flight_key
from gcs_tools.flight import FlightSpec, fly, merged_series
from seaskim.records import read_records
from sitl_plant.altimeter import AltimeterParams
from sitl_plant.faults import KINDS, SPIKE_RATE_HZ, Fault, kind_bit, parse_fault, parse_faults
from sitl_plant.honest import preset_honest
from sitl_plant.plant import Plant, PlantConfig, random_streams
from sitl_plant.readings import Measurement, Truth
from sitl_plant.waves import sea_state

PY = sys.executable
RATE_HZ = 100.0
N = 600  # 6 s
AT, DUR = 2.0, 1.5  # the faults below: frames 200..349
ON = np.zeros(N, bool)
ON[200:350] = True
PAPER = PlantConfig(seed=1)
REALISTIC = PlantConfig(sea=sea_state(5, "realistic"), encounter="head", seed=1,
                        honest=preset_honest("realistic", 5))


def _command(k: int, p: Plant, square: bool = False) -> tuple[float, float]:
    """A command that changes every frame and depends on the frame only (so the truth of a
    plant with a sensor fault is its twin's); ``square``: +-0.1 rad elevator steps every
    0.5 s."""
    if square:
        return p.trim.thrust_n, p.trim.elevator_rad + (0.1 if (k // 50) % 2 else -0.1)
    return (p.trim.thrust_n + 3.0 * math.sin(0.013 * k),
            p.trim.elevator_rad - 0.02 * math.cos(0.07 * k))


def _fly(config: PlantConfig, faults: list[str], n: int = N, square: bool = False
         ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], Plant]:
    """The Plant API frame by frame: the measurements and the truths by field."""
    plant = Plant(replace(config, faults=parse_faults(faults)))
    ms, ts = [], []
    for k in range(n):
        ms.append(plant.measure())
        plant.set_actuators(*_command(k, plant, square))
        ts.append(plant.truth())
        plant.advance()
    m = {f: np.array([getattr(r, f) for r in ms]) for f in Measurement._fields}
    t = {f: np.array([getattr(r, f) for r in ts]) for f in Truth._fields}
    return m, t, plant


def _same_truth(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> bool:
    return all(np.array_equal(a[f], b[f]) for f in Truth._fields if f != "fault_mask")


@pytest.fixture(scope="module")
def clean() -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    m, t, _ = _fly(PAPER, [])
    return m, t


K = np.arange(N)


@pytest.mark.parametrize(("fault", "field", "offset"), [
    ("radar-bias:2:1.5:0.7", "radar_h_m", np.where(ON, 0.7, 0.0)),
    ("radar-drift:2:1.5:0.4", "radar_h_m", np.where(ON, 0.4 * ((K - 200) * 0.01), 0.0)),
    ("ins-jump:2:1.5:-3", "h_cal_m", np.where(ON, -3.0, 0.0)),
    ("ins-drift:2:1.5:0.25", "h_cal_m", np.where(ON, 0.25 * ((K - 200) * 0.01), 0.0)),
])
def test_offsets_on_a_reading_at_their_frames(clean, fault: str, field: str,
                                              offset: np.ndarray) -> None:
    """Given a bias, a drift or a jump from 2 s for 1.5 s, the reading is the clean one plus
    the offset on frames 200-349 exactly (to the bit), the other readings and the truth are
    untouched, and fault_mask has the kind's bit on exactly those frames."""
    m0, t0 = clean
    m, t, plant = _fly(PAPER, [fault])
    assert np.array_equal(m[field], m0[field] + offset)
    assert np.array_equal(m[field][~ON], m0[field][~ON])
    for other in Measurement._fields:
        if other != field:
            assert np.array_equal(m[other], m0[other], equal_nan=True), other
    assert _same_truth(t, t0)
    bit = kind_bit(fault.split(":")[0])
    assert np.array_equal(t["fault_mask"], np.where(ON, bit, 0))
    (s,) = plant.faults_summary()
    assert (s["first_frame"], s["last_frame"], s["first_s"], s["last_s"]) == (200, 349, 2.0,
                                                                              3.49)


def test_radar_loss_and_stuck_at_their_frames(clean) -> None:
    """radar-loss: no return on frames 200-349, the clean one around; radar-stuck: the
    reading of frame 200 (height and rate) all along, or its VALUE with a rate of 0."""
    m0, t0 = clean
    m, t, _ = _fly(PAPER, ["radar-loss:2:1.5"])
    assert np.all(np.isnan(m["radar_h_m"][ON]) & np.isnan(m["radar_hdot_m_s"][ON]))
    assert np.array_equal(m["radar_h_m"][~ON], m0["radar_h_m"][~ON])
    assert _same_truth(t, t0)
    m, t, _ = _fly(PAPER, ["radar-stuck:2:1.5"])
    assert np.all(m["radar_h_m"][ON] == m0["radar_h_m"][200])
    assert np.all(m["radar_hdot_m_s"][ON] == m0["radar_hdot_m_s"][200])
    assert m0["radar_h_m"][349] != m0["radar_h_m"][200]  # the clean radar moved meanwhile
    assert np.array_equal(m["radar_h_m"][~ON], m0["radar_h_m"][~ON])
    assert _same_truth(t, t0) and np.array_equal(t["fault_mask"], np.where(ON, 1, 0))
    m, _, _ = _fly(PAPER, ["radar-stuck:2:1.5:12.5"])
    assert np.all(m["radar_h_m"][ON] == 12.5) and np.all(m["radar_hdot_m_s"][ON] == 0.0)


def test_a_stuck_radar_holds_its_last_finite_reading() -> None:
    """Given dropouts, a radar that sticks on a frame without a return holds the last return
    before it (the dropouts' draws are the twin's: the fault draws from its own stream)."""
    config = replace(PAPER, altimeter=AltimeterParams(dropout_prob=0.5))
    m0, _, _ = _fly(config, [])
    onset = 200 + int(np.flatnonzero(np.isnan(m0["radar_h_m"][200:]))[0])
    last = int(np.flatnonzero(np.isfinite(m0["radar_h_m"][:onset]))[-1])
    m, _, _ = _fly(config, [f"radar-stuck:{onset / RATE_HZ!r}:1"])
    held = m["radar_h_m"][onset:onset + 100]
    assert np.all(held == m0["radar_h_m"][last])
    assert np.array_equal(m["radar_h_m"][:onset], m0["radar_h_m"][:onset], equal_nan=True)


def test_radar_spikes_are_seeded_outliers_of_the_value() -> None:
    """Outliers of exactly +-VALUE on the fault's frames only, about SPIKE_RATE_HZ a second,
    both signs; the same seed gives the same spikes, another seed other ones."""
    n = 3300
    on = np.zeros(n, bool)
    on[100:3100] = True
    m0, _, _ = _fly(PAPER, [], n)
    m, _, _ = _fly(PAPER, ["radar-spikes:1:30:4"], n)
    d = m["radar_h_m"] - m0["radar_h_m"]
    assert np.all(d[~on] == 0.0)
    spikes = d[on] != 0.0
    assert set(np.round(d[on][spikes], 9)) == {4.0, -4.0}
    assert 0.4 * SPIKE_RATE_HZ * 30 < spikes.sum() < 1.8 * SPIKE_RATE_HZ * 30
    again, _, _ = _fly(PAPER, ["radar-spikes:1:30:4"], n)
    assert np.array_equal(again["radar_h_m"], m["radar_h_m"])
    other0, _, _ = _fly(replace(PAPER, seed=2), [], n)
    other, _, _ = _fly(replace(PAPER, seed=2), ["radar-spikes:1:30:4"], n)
    assert not np.array_equal(other["radar_h_m"] - other0["radar_h_m"] != 0, d != 0)


def test_a_stuck_elevator_stays_where_it_was_or_at_its_value(clean) -> None:
    """The ideal elevator of frame 199 (the command then) is where it stays on frames
    200-349, whatever the command (recorded as it was); then it follows the command again.
    The flight is the twin's until the fault."""
    _, t0 = clean
    _, t, _ = _fly(PAPER, ["elevator-stuck:2:1.5"])
    assert np.all(t["elevator_rad"][ON] == t0["elevator_rad"][199])
    assert np.array_equal(t["elevator_cmd_rad"], t0["elevator_cmd_rad"])
    assert np.array_equal(t["elevator_rad"][350:], t["elevator_cmd_rad"][350:])
    assert np.array_equal(t["h_m"][:201], t0["h_m"][:201]) and t["h_m"][-1] != t0["h_m"][-1]
    _, t, _ = _fly(PAPER, ["elevator-stuck:2:1.5:-5"])
    assert np.all(t["elevator_rad"][ON] == math.radians(-5.0))
    _, t, _ = _fly(REALISTIC, ["elevator-stuck:2:1.5:-5"])  # a servo too: it stops there
    assert np.all(t["elevator_rad"][ON] == math.radians(-5.0))


@pytest.mark.parametrize("config", [PAPER, REALISTIC], ids=["ideal-elevator", "servo"])
def test_a_slow_elevator_keeps_to_its_rate(config: PlantConfig) -> None:
    """Under +-0.1 rad command steps the elevator moves at most VALUE deg/s from frame 200
    to 349 (an ideal elevator and the realistic servo alike), faster before and after."""
    _, t, _ = _fly(config, ["elevator-slow:2:1.5:20"], square=True)
    rate_deg_s = np.degrees(np.abs(np.diff(t["elevator_rad"]))) * RATE_HZ
    assert np.max(rate_deg_s[200:349]) <= 20.0 * (1 + 1e-9)
    assert np.max(rate_deg_s[200:349]) > 19.0  # it slews at the limit
    assert np.max(rate_deg_s[:199]) > 100.0 and np.max(rate_deg_s[350:]) > 100.0


@pytest.mark.parametrize("config", [PAPER, REALISTIC], ids=["ideal-engine", "lagging-engine"])
def test_engine_out_gives_no_thrust_on_its_frames(config: PlantConfig) -> None:
    _, t0, _ = _fly(config, [])
    _, t, _ = _fly(config, ["engine-out:2:1.5"])
    assert np.all(t["thrust_n"][ON] == 0.0) and np.all(t0["thrust_n"][ON] > 1.0)
    assert np.array_equal(t["thrust_n"][:200], t0["thrust_n"][:200])
    assert np.array_equal(t["thrust_cmd_n"], t0["thrust_cmd_n"])  # what was asked
    if config.honest.thrust_tau_s > 0:  # it spools up from 0 through its lag
        assert t["thrust_n"][350] == 0.0 and 0.0 < t["thrust_n"][351] < 0.5 * (
            t["thrust_cmd_n"][351])
    else:  # at once
        assert t["thrust_n"][350] == t["thrust_cmd_n"][350] > 0.0


def test_several_faults_or_their_bits_and_no_duration_lasts_to_the_end() -> None:
    _, t, plant = _fly(PAPER, ["radar-bias:2:1.5", "engine-out:2.5", "ins-jump:9"])
    want = np.where(ON, kind_bit("radar-bias"), 0) | np.where(K >= 250, kind_bit("engine-out"),
                                                              0)
    assert np.array_equal(t["fault_mask"], want)
    bias, out, jump = plant.faults_summary()
    assert (out["first_frame"], out["last_frame"]) == (250, N)  # (_fly advanced to frame N)
    assert jump["first_frame"] is None and jump["last_frame"] is None  # after the flight
    assert bias["value"] == KINDS["radar-bias"].default == 3.0 and bias["unit"] == "m"


def test_the_bits_are_the_kinds_in_order() -> None:
    assert [kind_bit(k) for k in KINDS] == [1 << i for i in range(10)]
    assert list(KINDS)[:5] == ["radar-stuck", "radar-bias", "radar-drift", "radar-spikes",
                               "radar-loss"]
    assert list(KINDS)[5:] == ["ins-jump", "ins-drift", "elevator-stuck", "elevator-slow",
                               "engine-out"]


def test_a_random_onset_is_seeded_in_the_hold_and_moves_no_other_stream() -> None:
    """An onset drawn in [hold_from, duration) from the seventh stream: the same for a seed,
    another for another seed; the six streams of before are SeedSequence's first children,
    so the sea and the sensors of a faulty flight are the clean ones until the onset."""
    def onset(seed: int) -> float:
        p = Plant(PlantConfig(seed=seed, faults=(Fault("radar-loss", None, 1.0),),
                              hold_from_s=2.0, duration_s=5.0))
        return p.faults[0].at_s

    assert 2.0 <= onset(1) < 5.0 and onset(1) == onset(1) != onset(2)
    old = [np.random.default_rng(s).random() for s in np.random.SeedSequence(4).spawn(6)]
    assert [g.random() for g in random_streams(4)[:6]] == old
    m0, _, _ = _fly(PAPER, [])
    plant = Plant(replace(PAPER, faults=(Fault("radar-loss", None),), hold_from_s=2.0,
                          duration_s=5.0))
    first = plant.faults[0].at_frame
    m, _, _ = _fly(replace(PAPER, hold_from_s=2.0, duration_s=5.0), ["radar-loss:r"])
    assert np.array_equal(m["radar_h_m"][:first], m0["radar_h_m"][:first])
    assert np.all(np.isnan(m["radar_h_m"][first:]))
    with pytest.raises(ValueError, match="random fault onset"):
        PlantConfig(faults=(Fault("radar-loss", None),), hold_from_s=2.0, duration_s=2.0)


# --- the compiled in-process flight ---------------------------------------------------------
SHORT = PaperScenario(duration_s=40.0, cruise_s=5.0, descent_s=15.0)


def test_a_compiled_flight_flies_the_faults_at_their_frames() -> None:
    spec = FlightSpec(scenario=SHORT, faults=parse_faults(
        ["radar-loss:25:5", "engine-out:30:2", "elevator-stuck:32:3:-2"]))
    r = fly(spec)
    s, t = r.series, r.series["t_s"]
    loss = (t >= 25.0 - 1e-9) & (t < 30.0 - 1e-9)
    out = (t >= 30.0 - 1e-9) & (t < 32.0 - 1e-9)
    stuck = (t >= 32.0 - 1e-9) & (t < 35.0 - 1e-9)
    assert loss.sum() == 500 and out.sum() == 200 and stuck.sum() == 300
    want = (np.where(loss, kind_bit("radar-loss"), 0) | np.where(out, kind_bit("engine-out"), 0)
            | np.where(stuck, kind_bit("elevator-stuck"), 0))
    assert np.array_equal(s["fault_mask"], want)
    assert np.all(s["radar_valid"][loss] == 0.0) and np.all(s["radar_valid"][~loss] == 1.0)
    assert np.all(s["thrust_n"][out] == 0.0)
    assert np.all(s["elevator_rad"][stuck] == math.radians(-2.0))
    assert [(f["kind"], f["first_frame"], f["last_frame"]) for f in r.faults] == [
        ("radar-loss", 2500, 2999), ("engine-out", 3000, 3199), ("elevator-stuck", 3200, 3499)]
    clean = fly(spec.with_(faults=())).series
    before = t < 25.0 - 1e-9
    assert np.array_equal(clean["h_m"][before], s["h_m"][before])
    assert np.count_nonzero(clean["thrust_n"][out] > 0.0) > 150  # the fault zeroed them
    assert np.all(clean["fault_mask"] == 0.0)


# --- the two processes ----------------------------------------------------------------------
SIM_FAULTS = ["radar-stuck:50:10", "ins-jump:r:5:2", "engine-out:130:3"]
SIM_DURATION_S = 150.0


@pytest.fixture(scope="module")
def fault_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("faults")
    argv = [PY, "-m", "gcs_tools", "sim", "--quiet", "--out", str(out), "--duration",
            str(SIM_DURATION_S)]
    for f in SIM_FAULTS:
        argv += ["--fault", f]
    r = subprocess.run(argv, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return out


def test_a_faulty_two_process_flight_equals_in_process(fault_run: Path) -> None:
    sim = merged_series(fault_run)
    ref = fly(FlightSpec(scenario=PaperScenario(duration_s=SIM_DURATION_S),
                         faults=parse_faults(SIM_FAULTS)))
    assert len(sim["h_m"]) == len(ref.series["h_m"]) == int(SIM_DURATION_S * RATE_HZ) + 1
    for name in ("h_m", "h_cal_m", "thrust_n", "elevator_rad", "theta_rad"):
        assert np.max(np.abs(sim[name] - ref.series[name])) <= 1e-9, name
    assert np.array_equal(sim["fault_mask"], ref.series["fault_mask"])
    assert np.array_equal(sim["radar_valid"], ref.series["radar_valid"])
    # the faults acted: the stuck radar took the flight far off its reference
    assert ref.metrics()["max_error_m"] > 5.0
    plant = json.loads((fault_run / "plant_summary.json").read_text())["faults"]
    assert plant == json.loads(json.dumps(ref.faults))  # the random onset drawn alike


def test_the_summaries_list_the_faults(fault_run: Path) -> None:
    faults = json.loads((fault_run / "plant_summary.json").read_text())["faults"]
    assert [f["kind"] for f in faults] == ["radar-stuck", "ins-jump", "engine-out"]
    stuck, jump, out = faults
    assert (stuck["at_s"], stuck["duration_s"], stuck["value"], stuck["random_onset"]) == (
        50.0, 10.0, None, False)
    assert (stuck["first_frame"], stuck["last_frame"]) == (5000, 5999)
    assert jump["random_onset"] and 120.0 <= jump["at_s"] < SIM_DURATION_S
    assert jump["value"] == 2.0 and jump["first_frame"] == round(jump["at_s"] * RATE_HZ)
    assert out["last_frame"] == 13299 and out["unit"] is None
    assert json.loads((fault_run / "summary.json").read_text())["faults"] == faults
    mask = read_records(fault_run / "plant_truth")["fault_mask"]
    assert int(np.count_nonzero(mask == kind_bit("radar-stuck"))) == 1000
    assert int(np.count_nonzero(mask == kind_bit("engine-out"))) == 300


# --- the parser and the command lines -------------------------------------------------------
@pytest.mark.parametrize(("text", "match"), [
    ("bogus", "unknown kind 'bogus'"),
    ("radar-bias:1:2:3:4", "expected KIND"),
    ("radar-bias:x", "AT_S 'x' is not a number"),
    ("radar-bias:1:-2", "DURATION_S must be >= 0"),
    ("radar-bias:1:2:nan", "VALUE must be finite"),
    ("radar-loss:1:2:3", "takes no VALUE"),
    ("engine-out:0:0:1", "takes no VALUE"),
    ("elevator-slow:1:1:0", "must be > 0"),
    ("elevator-stuck:1:1:95", "within"),
    ("ins-jump:-1", "AT_S must be >= 0"),
])
def test_bad_faults_are_refused_in_one_line(text: str, match: str) -> None:
    with pytest.raises(ValueError, match=match) as e:
        parse_fault(text)
    assert "\n" not in str(e.value) and repr(text) in str(e.value)


def test_a_fault_reads_as_its_flag_says() -> None:
    assert parse_fault("radar-stuck:200:30") == Fault("radar-stuck", 200.0, 30.0, None)
    assert parse_fault("ins-drift") == Fault("ins-drift", 0.0, 0.0, 0.1)
    assert parse_fault("elevator-slow:r::5").at_s is None
    assert parse_fault("radar-bias:rand:0:1.5").value == 1.5
    assert parse_fault("radar-spikes::10") == Fault("radar-spikes", 0.0, 10.0, 5.0)
    with pytest.raises(ValueError, match="at most 8"):
        parse_faults(["radar-loss"] * 9)


@given(kind=st.sampled_from(sorted(KINDS)),
       at=st.one_of(st.none(), st.floats(0.0, 1e6)), duration=st.floats(0.0, 1e6),
       value=st.floats(0.01, 90.0))
def test_the_flag_form_reads_back(kind: str, at: float | None, duration: float,
                                  value: float) -> None:
    f = Fault(kind, at, duration, value if KINDS[kind].unit else None)
    assert parse_fault(f.text()) == f


@pytest.mark.parametrize("argv", [
    ["-m", "gcs_tools", "fly", "--duration", "5", "--fault", "radar-bias:soon"],
    ["-m", "gcs_tools", "sim", "--duration", "5", "--fault", "engine-out:1:1:3"],
    ["-m", "gcs_tools", "fly", "--duration", "100", "--fault", "radar-loss:r"],
    ["-m", "sitl_plant", "--autopilot", "127.0.0.1:9", "--fault", "rudder-stuck"],
])
def test_the_command_lines_refuse_a_bad_fault_with_exit_2_and_one_line(
        argv: list[str], tmp_path: Path) -> None:
    if "sim" in argv:
        argv = [*argv, "--out", str(tmp_path / "never")]
    r = subprocess.run([PY, *argv], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2, r.stdout + r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and ("fault" in lines[0]), r.stderr
    assert not (tmp_path / "never").exists()


# --- the campaign key -----------------------------------------------------------------------
def test_the_campaign_key_reaches_the_flights_and_keeps_the_keys_of_before() -> None:
    doc = tomllib.loads("""
[grid]
controllers = ["ndoab"]
sea_states = [7]
seeds = 1

[plant]
faults = ["radar-stuck:200:30"]

[[scenario]]
name = "stuck"

[[scenario]]
name = "two"
faults = ["engine-out:r", "elevator-slow:300:10:15"]

[[scenario]]
name = "none"
faults = []
""")
    spec = spec_from_mapping(doc)
    stuck, two, none = (f.spec for f in flights(spec))
    assert stuck.faults == (Fault("radar-stuck", 200.0, 30.0),)
    assert two.faults == (Fault("engine-out", None), Fault("elevator-slow", 300.0, 10.0, 15.0))
    assert none.faults == ()
    assert two.plant_config().faults == two.faults
    assert spec_from_mapping(tomllib.loads(spec_to_toml(spec))) == spec
    # a flight without faults keeps the key it had before issue 24 (main 0cf2fae)
    assert flight_key(FlightSpec(), "x") == "ndoab-L7-paper-fixed-s0-x-a81511ee6d"
    # the honest plant's flights: their key also covers the non-default parameters as
    # resolved since issue 22's retuning (gcs_tools/experiments/campaign_spec.flight_key);
    # paper-notes 44 gave ndoab HGT_CLR_K 6 there (its key before: ...-x-8b33d151d1 with
    # paper-notes 42's 5, ...-x-3e017f4c84 before that)
    assert flight_key(FlightSpec(preset="realistic", encounter="head", sea_level=5), "x") == (
        "ndoab-L5-realistic-head-s0-x-0e0d3155ff")
    assert flight_key(stuck, "x") != flight_key(none, "x") != flight_key(two, "x")
    for bad, match in ((["radar-stuck:soon"], "faults: fault"), ("radar-loss", "list of"),
                       ([3], "list of")):
        with pytest.raises(ValueError, match=match):
            spec_from_mapping({"plant": {"faults": bad}})


def test_a_campaign_flies_its_faults_and_names_them_in_its_rows(tmp_path: Path) -> None:
    short = PaperScenario(duration_s=12.0, initial_h_m=20.0, final_h_m=15.0, cruise_s=1.0,
                          descent_s=2.0)
    spec = CampaignSpec(controllers=("ndoab",), sea_levels=(7,), seeds=(0,), scenarios=(
        Scenario(name="out", profile=short, plant=PlantOptions(faults=("engine-out:r:2",))),))
    run = fly_all(spec, tmp_path, lambda: ThreadPoolExecutor(1))
    assert run.flown == 1 and run.errors == 0
    (row,) = grid_rows(spec, tmp_path)
    assert row["faults"] == "engine-out:r:2.0"
    direct = fly(flights(spec)[0].spec)
    assert row["rmse_m"] == direct.metrics()["rmse_m"]
    (f,) = direct.faults
    assert f["random_onset"] and 3.0 <= f["at_s"] < 12.0
    n_out = np.count_nonzero(direct.series["fault_mask"] == kind_bit("engine-out"))
    assert n_out == min(200, 1201 - f["first_frame"]) > 0
    assert np.all(direct.series["thrust_n"][direct.series["fault_mask"] > 0] == 0.0)
