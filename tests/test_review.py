"""Rerun review (gcs_tools.review): what is logged reads back exactly, the blueprint is in the
file, `rerun rrd verify` passes, a tlog keeps every altitude sample with its time, and a
killed flight still leaves a readable flight.rrd and .tlog.

Analytics are off: every rerun process here runs with RERUN_ANALYTICS=0 and a temporary
XDG_CONFIG_HOME whose rerun/analytics.json says analytics_enabled = false.
"""

from __future__ import annotations

import functools
import json
import math
import os
import signal
import struct
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest

_CFG = Path(tempfile.mkdtemp(prefix="rerun-cfg-"))
(_CFG / "rerun").mkdir()
(_CFG / "rerun" / "analytics.json").write_text(json.dumps({"analytics_enabled": False}))
ENV = os.environ | {"RERUN_ANALYTICS": "0", "XDG_CONFIG_HOME": str(_CFG)}
PY = sys.executable


@pytest.fixture(autouse=True, scope="module")
def _analytics_off() -> Iterator[None]:
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("RERUN_ANALYTICS", "0")
        mp.setenv("XDG_CONFIG_HOME", str(_CFG))
        yield


from rerun.chunk import RrdReader  # noqa: E402
from rerun.error_utils import RerunWarning  # noqa: E402

from autopilot.reference import PaperScenario  # noqa: E402
from autopilot.vehicle import DEBUG_COLUMNS  # noqa: E402
from gcs_tools.flight import (  # noqa: E402
    FlightResult,
    FlightSpec,
    fly,
    merged_series,  # noqa: E402
)
from gcs_tools.review.blueprint import PANELS  # noqa: E402
from gcs_tools.review.compare import reproduce_rrd  # noqa: E402
from gcs_tools.review.events import mode_changes  # noqa: E402
from gcs_tools.review.live import parse_sink  # noqa: E402
from gcs_tools.review.logger import log_result, new_recording  # noqa: E402
from gcs_tools.review.plots import PLOTS  # noqa: E402
from gcs_tools.review.scene import flight_waves, surface_eta_m  # noqa: E402
from gcs_tools.review.server import _listening, _wait_port, rerun_cli, stop_server  # noqa: E402
from gcs_tools.review.simfiles import SimRecordTail  # noqa: E402
from gcs_tools.review.simlive import FILE_BATCH_S, FILE_MAX_WAIT_S  # noqa: E402
from gcs_tools.review.tlog import tlog_to_rrd  # noqa: E402
from seaskim.records import RecordWriter  # noqa: E402
from sitl_plant.plant import Plant  # noqa: E402
from sitl_plant.process import TRUTH_COLUMNS  # noqa: E402
from tests.simtime import wait_growth, wait_settled, wait_sim_time  # noqa: E402

# ---- helpers ---------------------------------------------------------------------------------


def read_scalars(path: Path, entity: str, timeline: str = "sim_time"
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(times as int64 ns, values (n, k)) of a Scalars entity, in time order."""
    ts, vs = [], []
    for c in RrdReader(path).stream().filter(content=entity, is_static=False):
        b = c.to_record_batch()
        ts.append(b.column(timeline).cast(pa.int64()).to_numpy())
        vs.append(np.stack(b.column("Scalars:scalars").to_numpy(zero_copy_only=False)))
    assert ts, f"{entity} not in {path}"
    t, v = np.concatenate(ts), np.concatenate(vs)
    order = np.argsort(t, kind="stable")
    return t[order], v[order]


def read_strings(path: Path, entity: str, component: str) -> list[str]:
    out: list[str] = []
    for c in RrdReader(path).stream().filter(content=entity, is_static=False):
        for row in c.to_record_batch().column(component).to_pylist():
            out.extend(row)
    return out


def column(plot_entity: str, name: str) -> int:
    p = next(p for p in PLOTS if p.entity == plot_entity)
    return p.names.index(name)


def ns(t_s: np.ndarray) -> np.ndarray:
    return np.rint(t_s * 1e9).astype(np.int64)


def assert_series_equal(rrd: Path, series: dict[str, np.ndarray]) -> None:
    """h, h_d, d_hat, thrust, elevator (deg) of the file equal ``series`` exactly (NaN where
    both have it: an autopilot value of a frame its record did not reach, after a kill)."""
    eq = functools.partial(np.array_equal, equal_nan=True)
    t, v = read_scalars(rrd, "/height/tracking_m")
    assert np.array_equal(t, ns(series["t_s"]))
    assert eq(v[:, column("height/tracking_m", "h_m")], series["h_m"])
    assert eq(v[:, column("height/tracking_m", "h_d_m")], series["h_d_m"])
    assert eq(v[:, column("height/tracking_m", "h_d_m + 3 %")],
                          series["h_d_m"] * 1.03)
    _, d = read_scalars(rrd, "/disturbance/d_m_s2")
    assert eq(d[:, 1], series["d_hat_m_s2"])
    assert eq(d[:, 0], series["d_m_s2"])
    _, thrust = read_scalars(rrd, "/controls/thrust_n")
    assert eq(thrust[:, 0], series["thrust_n"])
    _, elev = read_scalars(rrd, "/controls/elevator_deg")
    assert eq(elev[:, 0], np.degrees(series["elevator_rad"]))
    t_lim, lim = read_scalars(rrd, "/controls/thrust_limits_n")
    assert t_lim[0] == 0 and t_lim[-1] == t[-1] and np.all(lim == [800.0, 0.0])
    _, lim = read_scalars(rrd, "/controls/elevator_limits_deg")
    assert np.all(lim == [30.0, -30.0])


def verify(rrd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([rerun_cli(), "rrd", "verify", str(rrd)], capture_output=True,
                          text=True, env=ENV, timeout=60)


def gcs(*args: str, timeout_s: float = 120.0) -> subprocess.CompletedProcess[str]:
    return subprocess.run([PY, "-m", "gcs_tools", *args], capture_output=True, text=True,
                          env=ENV, timeout=timeout_s)


# ---- an in-process flight ----------------------------------------------------------------------

@pytest.fixture(scope="module")
def flight() -> FlightResult:
    return fly(FlightSpec(scenario=PaperScenario(duration_s=45.0)))


@pytest.fixture(scope="module")
def flight_rrd(flight: FlightResult, tmp_path_factory: pytest.TempPathFactory) -> Path:
    p = tmp_path_factory.mktemp("inproc") / "flight.rrd"
    rec = new_recording("test")
    rec.save(p)
    log_result(rec, flight, batch_s=10.0)  # several batches
    rec.flush()
    rec.disconnect()
    return p


def test_logged_series_equal_the_simulation_exactly(flight: FlightResult,
                                                    flight_rrd: Path) -> None:
    assert flight.outcome == "completed" and len(flight.series["t_s"]) == 4501
    assert_series_equal(flight_rrd, flight.series)
    _, lyap = read_scalars(flight_rrd, "/stability/sqrt_lyapunov")
    assert np.array_equal(lyap[:, 0], np.sqrt(flight.series["lyapunov"]))
    _, pitch = read_scalars(flight_rrd, "/attitude/pitch_deg")
    assert np.array_equal(pitch[:, 1], np.degrees(flight.series["theta_d_rad"]))


def test_blueprint_with_the_review_panels_is_in_the_file(flight_rrd: Path) -> None:
    reader = RrdReader(flight_rrd)
    blueprints = reader.blueprints()
    assert len(blueprints) == 1
    names: set[str] = set()
    kinds: set[str] = set()
    for c in reader.stream(store=blueprints[0]):
        b = c.to_record_batch()
        for col in ("ContainerBlueprint:display_name", "ViewBlueprint:display_name"):
            if col in b.schema.names:
                names.update(x for row in b.column(col).to_pylist() if row for x in row)
        if "ViewBlueprint:class_identifier" in b.schema.names:
            kinds.update(x for row in b.column("ViewBlueprint:class_identifier").to_pylist()
                         if row for x in row)
    assert set(PANELS) <= names, names
    assert {"TimeSeries", "3D", "TextLog", "StateTimeline"} <= kinds, kinds


def test_rrd_verify_passes(flight_rrd: Path) -> None:
    r = verify(flight_rrd)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "verified without error" in r.stdout + r.stderr


def test_events_modes_and_properties(flight_rrd: Path) -> None:
    text = read_strings(flight_rrd, "/events", "TextLog:text")
    assert text[0].startswith("flight start: ndoab over sea level 7")
    assert text[1].startswith("descent start: h_d 50 m -> 15 m")
    assert text[-1].startswith("end: COMPLETED after 45.00 s")
    assert read_strings(flight_rrd, "/mode", "StateChange:state") == ["AUTO: cruise",
                                                                      "AUTO: descent"]
    b = next(iter(RrdReader(flight_rrd).stream().filter(content="/__properties/run")))
    batch = b.to_record_batch()
    run = next(c for c in batch.schema.names if c.endswith("run"))  # one struct a group
    [[props]] = batch.column(run).to_pylist()
    assert props["seed"] == 0.0 and props["controller"] == "ndoab"


def test_3d_view_is_logged(flight_rrd: Path) -> None:
    """The sea sheet a few times per second, the aircraft's pose, its trail."""
    n_sheets = n_poses = 0
    for c in RrdReader(flight_rrd).stream().filter(content="/world/sea", is_static=False):
        n_sheets += c.to_record_batch().num_rows
    for c in RrdReader(flight_rrd).stream().filter(content="/world/aircraft", is_static=False):
        n_poses += c.to_record_batch().num_rows
    assert n_sheets == 4 * 45 + 1  # 4 Hz over 45 s, from t = 0
    assert n_poses == 25 * 45 + 1


def test_wave_sheet_is_the_plant_sea() -> None:
    """Under the aircraft the sheet is the plant's eta; head seas: eta(t, x) at every xi."""
    spec = FlightSpec(encounter="head", preset="realistic", sea_level=5)
    waves = Plant(spec.plant_config()).waves
    xi = np.array([-150.0, -3.0, 0.0, 7.5, 300.0])
    t, x = np.array([3.0, 12.34]), np.array([10.0, 320.0])
    got = surface_eta_m(waves, t, x, xi)
    want = np.array([[waves.at(tj, xj + d)[0] for d in xi] for tj, xj in zip(t, x, strict=True)])
    assert np.allclose(got, want, rtol=0, atol=1e-9)
    fixed = Plant(FlightSpec().plant_config()).waves
    ts = np.arange(0.0, 20.0, 0.25)
    sheet = surface_eta_m(fixed, ts, 25.0 * ts, np.zeros(1))[:, 0]
    assert np.allclose(sheet, fixed.fixed_series(ts)[0], rtol=0, atol=1e-9)


@pytest.mark.parametrize("spec", [FlightSpec(), FlightSpec(encounter="head", seed=5,
                                                            preset="realistic", sea_level=4)])
def test_flight_waves_are_the_plant_waves(spec: FlightSpec) -> None:
    got, want = flight_waves(spec), Plant(spec.plant_config()).waves
    assert got.encounter == want.encounter
    for k in ("amplitude_m", "omega_rad_s", "phase_rad"):
        assert np.array_equal(getattr(got, k), getattr(want, k)), k


def test_mode_lane_follows_mode_events() -> None:
    sc = PaperScenario()
    ev = [(50.0, "INFO", "mode GUIDED"), (130.0, "INFO", "mode AUTO")]
    assert mode_changes(sc, 300.0, "completed", ev) == [
        (0.0, "AUTO: cruise"), (40.0, "AUTO: descent"), (50.0, "GUIDED"), (130.0, "AUTO: hold")]
    assert mode_changes(sc, 20.0, "impact")[-1] == (20.0, "IMPACT")


def test_parse_sink() -> None:
    assert parse_sink([]).kind == "file"
    assert parse_sink(["connect"]).url == "rerun+http://127.0.0.1:9876/proxy"
    assert parse_sink(["connect", "rerun+http://h:1/proxy"]).url == "rerun+http://h:1/proxy"
    s = parse_sink(["serve", "9100", "9200"])
    assert (s.web_port, s.grpc_port) == (9100, 9200)
    for bad in (["file", "x"], ["serve", "a"], ["tcp"]):
        with pytest.raises(ValueError):
            parse_sink(bad)


@pytest.mark.parametrize("max_rows", [None, 7])
def test_record_tail_joins_like_merged_series(tmp_path: Path, max_rows: int | None) -> None:
    """Truth and debug rows reach the disk in any order and in torn pieces: the rows read so
    far, joined batch by batch, are merged_series of the whole files; read ``max_rows`` at a
    time (what gcs sim --rerun file does), no read gives more, and the rest stays on disk
    until the final reads (until ``more`` is false)."""
    rng = np.random.default_rng(1)
    n = 500
    stamps = np.arange(n) * 10_000.0
    truth = np.column_stack([stamps] + [rng.normal(size=n) for _ in TRUTH_COLUMNS[1:]])
    truth[:, 1] = stamps * 1e-6
    keep = np.ones(n, bool)
    keep[[7, 250, 251]] = False  # frames the autopilot never answered
    dbg = np.column_stack([stamps] + [rng.normal(size=n) for _ in DEBUG_COLUMNS[1:]])[keep]
    tw = RecordWriter(tmp_path / "plant_truth", TRUTH_COLUMNS, flush_every_s=1e9)
    dw = RecordWriter(tmp_path / "autopilot_debug", DEBUG_COLUMNS, flush_every_s=1e9)
    tail = SimRecordTail(tmp_path)
    got = []
    ti = di = 0
    for step in range(40):
        nt, nd = rng.integers(0, 30, 2)
        for row in truth[ti:ti + nt]:
            tw.append(row)
        for row in dbg[di:di + nd]:
            dw.append(row)
        ti, di = ti + nt, di + nd
        tw.flush()
        dw.flush()
        if step % 5 == 0:  # half a row on disk
            with open(tmp_path / "plant_truth.f64", "ab") as f:
                f.write(struct.pack("<3d", 1.0, 2.0, 3.0))
            s = tail.read(max_rows=max_rows)
            with open(tmp_path / "plant_truth.f64", "r+b") as f:
                f.truncate(f.seek(0, 2) - 24)
        else:
            s = tail.read(max_rows=max_rows)
        if s is not None:
            got.append(s)
    for row in truth[ti:]:
        tw.append(row)
    for row in dbg[di:]:
        dw.append(row)
    tw.close()
    dw.close()
    while True:
        s = tail.read(final=True, max_rows=max_rows)
        if s is not None:
            got.append(s)
        if not tail.more:
            break
    want = merged_series(tmp_path)
    assert len(got) > 5
    if max_rows is not None:
        assert max(len(g["t_s"]) for g in got) <= max_rows
        assert len(got) >= n // max_rows
    for k in want:
        joined = np.concatenate([g[k] for g in got])
        assert np.array_equal(joined, want[k], equal_nan=True), k
    assert np.isnan(want["d_hat_m_s2"][[7, 250, 251]]).all()


# ---- gcs sim -----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def sim20(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sim20")
    r = gcs("sim", "--quiet", "--out", str(out), "--duration", "20", "--seed", "2")
    assert r.returncode == 0, r.stdout + r.stderr
    return out


def test_gcs_sim_writes_flight_rrd_equal_to_its_records(sim20: Path) -> None:
    rrd = sim20 / "flight.rrd"
    r = verify(rrd)
    assert r.returncode == 0, r.stdout + r.stderr
    series = merged_series(sim20)
    assert len(series["t_s"]) == 2001
    assert_series_equal(rrd, series)
    assert RrdReader(rrd).blueprints()
    text = read_strings(rrd, "/events", "TextLog:text")
    assert text[-1].startswith("end: COMPLETED after 20.00 s")


def _tlog_frames(path: Path) -> list[tuple[int, int]]:
    """(log time us, message id) of every frame, parsed without pymavlink."""
    raw = path.read_bytes()
    out, i = [], 0
    while i + 8 < len(raw):
        (t_us,) = struct.unpack_from(">Q", raw, i)
        i += 8
        stx, ln = raw[i], raw[i + 1]
        assert stx == 0xFD
        total = 12 + ln + (13 if raw[i + 2] & 1 else 0)
        msgid = raw[i + 7] | raw[i + 8] << 8 | raw[i + 9] << 16
        out.append((t_us, msgid))
        i += total
    return out


def test_tlog_review_keeps_every_altitude_sample_with_its_time(sim20: Path,
                                                               tmp_path: Path) -> None:
    rrd = tmp_path / "tlog.rrd"
    r = gcs("review", str(sim20 / "flight.tlog"), "-o", str(rrd))
    assert r.returncode == 0, r.stdout + r.stderr
    frames = _tlog_frames(sim20 / "flight.tlog")
    for msgid, entity in ((331, "/height/odometry_m"), (32, "/height/local_position_m")):
        want = np.sort(np.array([t for t, m in frames if m == msgid], np.int64) * 1000)
        got, _ = read_scalars(rrd, entity, "log_time")
        assert len(want) >= 2001  # every frame, and its retransmits
        assert np.array_equal(got, want), entity
    # radar height of ODOMETRY is h to float32 (the wire); vehicle_time is the frame stamp
    t_v, h = read_scalars(rrd, "/height/odometry_m", "vehicle_time")
    series = merged_series(sim20)
    first = np.unique(t_v, return_index=True)[1]
    assert np.array_equal(t_v[first], ns(series["t_s"]))
    assert np.max(np.abs(h[first, 0] - series["h_m"])) < 0.05  # radar noise + float32
    assert verify(rrd).returncode == 0


def test_tlog_of_another_vehicle(tmp_path: Path) -> None:
    """ALTITUDE, GLOBAL_POSITION_INT, VFR_HUD, ATTITUDE, DISTANCE_SENSOR, NAMED_VALUE_FLOAT,
    STATUSTEXT and HEARTBEAT modes of a vehicle that is not ours."""
    from pymavlink.dialects.v20 import common as mavlink

    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    t0 = 1_700_000_000_000_000
    msgs = []
    for k in range(50):
        t_ms = 100 * k
        msgs += [
            mavlink.MAVLink_heartbeat_message(mavlink.MAV_TYPE_FIXED_WING,
                                              mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 1,
                                              10 if k < 25 else 15, 4, 3),
            mavlink.MAVLink_altitude_message(
                time_usec=t_ms * 1000, altitude_monotonic=101.0, altitude_amsl=100.0 + k,
                altitude_local=20.0 + k, altitude_relative=19.0, altitude_terrain=18.0,
                bottom_clearance=17.0),
            mavlink.MAVLink_global_position_int_message(t_ms, 0, 0, 120_000 + k, 20_000 + k,
                                                        0, 0, 0, 0),
            mavlink.MAVLink_vfr_hud_message(22.0, 23.0, 0, 55, 120.0 + k, 0.5),
            mavlink.MAVLink_attitude_message(t_ms, 0.0, 0.05, 1.0, 0.0, 0.01, 0.0),
            mavlink.MAVLink_distance_sensor_message(t_ms, 20, 4000, 1500 + k, 0, 0, 25, 0),
            mavlink.MAVLink_named_value_float_message(t_ms, b"wave_h", 0.1 * k),
        ]
    msgs.append(mavlink.MAVLink_statustext_message(4, b"low battery"))
    with open(tmp_path / "other.tlog", "wb") as f:
        for i, m in enumerate(msgs):
            f.write(struct.pack(">Q", t0 + 10_000 * i) + m.pack(mav))
    rrd = tmp_path / "other.rrd"
    data = tlog_to_rrd(tmp_path / "other.tlog", rrd)
    assert data.counts["ALTITUDE"] == 50
    t, alt = read_scalars(rrd, "/height/altitude_m", "log_time")
    assert len(t) == 50 and t[0] == (t0 + 10_000) * 1000
    assert np.array_equal(alt[:, 0], 100.0 + np.arange(50))
    _, gpi = read_scalars(rrd, "/height/global_alt_m", "log_time")
    assert np.allclose(gpi[:, 0], 120.0 + np.arange(50) / 1000)
    _, dist = read_scalars(rrd, "/height/distance_sensor_m/0", "log_time")
    assert np.allclose(dist[:, 0], 15.0 + np.arange(50) / 100)
    _, vfr = read_scalars(rrd, "/height/vfr_alt_m", "log_time")
    assert len(vfr) == 50
    _, att = read_scalars(rrd, "/attitude/attitude_deg", "log_time")
    assert np.allclose(att[:, 1], math.degrees(0.05))
    _, named = read_scalars(rrd, "/named/wave_h", "log_time")
    assert np.allclose(named[:, 0], 0.1 * np.arange(50))
    assert "low battery" in read_strings(rrd, "/events", "TextLog:text")
    assert read_strings(rrd, "/mode", "StateChange:state") == ["AUTO", "GUIDED"]


def test_compare_overlays_runs_under_their_labels(sim20: Path, tmp_path: Path) -> None:
    rrd = tmp_path / "cmp.rrd"
    r = gcs("compare", str(sim20), str(sim20), "-o", str(rrd))
    assert r.returncode == 0, r.stdout + r.stderr
    series = merged_series(sim20)
    for label in ("ndoab-L7-paper-fixed-s2", "ndoab-L7-paper-fixed-s2_2"):
        _, v = read_scalars(rrd, f"/{label}/height/tracking_m")
        assert np.array_equal(v[:, column("height/tracking_m", "h_m")], series["h_m"])
    assert verify(rrd).returncode == 0


# ---- killed flights -------------------------------------------------------------------------

def _start(out: Path) -> subprocess.Popen[str]:
    return subprocess.Popen([PY, "-m", "gcs_tools", "sim", "--quiet", "--out", str(out),
                             "--speed", "5", "--duration", "900"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=ENV, start_new_session=True)


def _children(pid: int) -> list[int]:
    r = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True)
    return [int(x) for x in r.stdout.split()]


def test_killed_plant_still_leaves_a_complete_flight_rrd(tmp_path: Path) -> None:
    proc = _start(tmp_path)
    try:
        wait_sim_time(tmp_path, 15.0)
        plant = next(k for k in _children(proc.pid)
                     if b"sitl_plant" in Path(f"/proc/{k}/cmdline").read_bytes())
        os.kill(plant, signal.SIGKILL)
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode != 0
    rrd = tmp_path / "flight.rrd"
    r = verify(rrd)
    assert r.returncode == 0, r.stdout + r.stderr
    series = merged_series(tmp_path)
    assert series["t_s"][-1] >= 15.0
    assert_series_equal(rrd, series)  # every frame the records kept
    text = read_strings(rrd, "/events", "TextLog:text")
    assert text[-1].startswith("end: PLANT_DIED"), text[-1]
    assert (tmp_path / "flight.tlog").stat().st_size > 0


def test_killed_gcs_leaves_a_readable_flight_rrd_up_to_the_last_flush(tmp_path: Path) -> None:
    """kill -9 of the whole process group (gcs and both children): the rrd written so far
    reads back (no footer: `gcs review OUT` rebuilds a complete one from the records)."""
    proc = _start(tmp_path)
    try:
        wait_sim_time(tmp_path, 20.0)
        # at least one more batch after the records got there, and that batch written out
        # whole (a kill -9 in the middle of a batch's write leaves a torn last message, which
        # rerun's reader refuses: then `gcs review OUT` rebuilds the file, checked below)
        wait_growth(tmp_path / "flight.rrd", (tmp_path / "flight.rrd").stat().st_size,
                    timeout_s=600.0)
        wait_settled(tmp_path / "flight.rrd")
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate(timeout=30)
    series = merged_series(tmp_path)
    t_last_s = series["t_s"][-1]
    with pytest.warns(RerunWarning, match="no footer"):  # the gcs could not close it
        t, v = read_scalars(tmp_path / "flight.rrd", "/height/tracking_m")
    n = len(t)
    # file batches go out every FILE_BATCH_S simulated s or FILE_MAX_WAIT_S wall (x5 at 5x),
    # the records flush every 0.5 s
    assert t[-1] / 1e9 >= t_last_s - min(FILE_BATCH_S, 5 * FILE_MAX_WAIT_S) - 5.0, \
        (t[-1] / 1e9, t_last_s)
    assert n >= 1500
    assert np.array_equal(t, ns(series["t_s"][:n]))
    assert np.array_equal(v[:, column("height/tracking_m", "h_m")], series["h_m"][:n])
    with pytest.warns(RerunWarning, match="no footer"):  # logged while flying
        assert read_strings(tmp_path / "flight.rrd", "/events", "TextLog:text")[0].startswith(
            "flight start")
    with pytest.warns(RerunWarning, match="no footer"):
        assert read_strings(tmp_path / "flight.rrd", "/mode", "StateChange:state")[0] == \
            "AUTO: cruise"
    assert (tmp_path / "flight.tlog").stat().st_size > 0
    r = gcs("review", str(tmp_path), "-o", str(tmp_path / "rebuilt.rrd"))
    assert r.returncode == 0, r.stdout + r.stderr
    assert verify(tmp_path / "rebuilt.rrd").returncode == 0
    assert_series_equal(tmp_path / "rebuilt.rrd", series)


# ---- live sinks -------------------------------------------------------------------------------

def _free_tcp_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_connect_streams_the_flight_to_a_running_server(tmp_path: Path) -> None:
    """--rerun connect URL: a saving gRPC server (rerun --serve-grpc --save) gets the same
    rows as the file sink."""
    port = _free_tcp_port()
    got = tmp_path / "received.rrd"
    server = subprocess.Popen([rerun_cli(), "--serve-grpc", "--bind", "127.0.0.1",
                               "--port", str(port), "--save", str(got)], env=ENV,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        _wait_port(server, port)
        r = gcs("sim", "--quiet", "--out", str(tmp_path / "run"), "--duration", "20",
                "--rerun", "connect", f"rerun+http://127.0.0.1:{port}/proxy")
        assert r.returncode == 0, r.stdout + r.stderr
        # the server writes what it received on its own time: until the file stops growing
        deadline, last, stable_since = time.monotonic() + 15.0, -1, time.monotonic()
        while time.monotonic() < deadline and time.monotonic() - stable_since < 1.0:
            size = got.stat().st_size if got.exists() else 0
            if size != last:
                last, stable_since = size, time.monotonic()
            time.sleep(0.1)
    finally:
        stop_server(server)
    series = merged_series(tmp_path / "run")
    with pytest.warns(RerunWarning, match="no footer"):  # the server was stopped, not closed
        assert_series_equal(got, series)
    assert_series_equal(tmp_path / "run" / "flight.rrd", series)


def test_serve_starts_and_stops_a_local_web_viewer(tmp_path: Path) -> None:
    web, grpc = _free_tcp_port(), _free_tcp_port()
    r = gcs("sim", "--quiet", "--out", str(tmp_path), "--duration", "5", "--rerun", "serve",
            str(web), str(grpc), "--rerun-hold", "0")
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"http://127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}" in r.stderr
    assert verify(tmp_path / "flight.rrd").returncode == 0
    assert not _listening(web) and not _listening(grpc)


def test_reproduce_rrd_overlays_the_kept_flights(tmp_path: Path) -> None:
    """gcs reproduce --rrd: the seed-0 series it keeps (every 10th frame), one prefix per key."""
    from gcs_tools.experiments import fly_one
    from gcs_tools.experiments.reproduce import grid_flight, run_record

    flights = [grid_flight(FlightSpec(controller=c, scenario=PaperScenario(duration_s=20.0)))
               for c in ("ndoab", "bs")]
    results = [fly_one(f) for f in flights]
    recs = [(run_record(f, res), res.series) for f, res in zip(flights, results, strict=True)]
    labels = reproduce_rrd([(r, s) for r, s in recs if s is not None], tmp_path / "grid.rrd")
    assert labels == ["ndoab-L7-paper-fixed-s0", "bs-L7-paper-fixed-s0"]
    for label, (_, series) in zip(labels, recs, strict=True):
        assert series is not None
        t, v = read_scalars(tmp_path / "grid.rrd", f"/{label}/height/tracking_m")
        assert np.array_equal(t, ns(series["t_s"]))
        assert np.array_equal(v[:, column("height/tracking_m", "h_m")], series["h_m"])
    assert verify(tmp_path / "grid.rrd").returncode == 0


def test_review_serve_serves_the_file_on_localhost(flight_rrd: Path) -> None:
    import urllib.request

    web, grpc = _free_tcp_port(), _free_tcp_port()
    proc = subprocess.Popen([PY, "-m", "gcs_tools", "review", str(flight_rrd), "--serve",
                             "--web-port", str(web), "--grpc-port", str(grpc), "--hold", "30"],
                            env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stderr is not None
        line = proc.stderr.readline()  # printed once it serves
        assert f"open http://127.0.0.1:{web}/?url=" in line, line
        with urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=5) as r:
            assert b"rerun" in r.read().lower()
    finally:
        proc.send_signal(signal.SIGINT)  # Ctrl-C: stop serving
        _, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
    assert not _listening(web) and not _listening(grpc)


def test_ctrl_c_while_the_server_starts_leaves_no_server(flight_rrd: Path) -> None:
    web, grpc = _free_tcp_port(), _free_tcp_port()
    proc = subprocess.Popen([PY, "-m", "gcs_tools", "review", str(flight_rrd), "--serve",
                             "--web-port", str(web), "--grpc-port", str(grpc)], env=ENV,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    kids: list[int] = []
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline and not kids:
        kids = _children(proc.pid)
        time.sleep(0.005)
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=20)
    assert kids, "the server never started"
    for k in kids:
        assert not Path(f"/proc/{k}").exists() or \
            Path(f"/proc/{k}/stat").read_text().split()[2] == "Z", f"server {k} left behind"
