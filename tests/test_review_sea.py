"""Rerun review of issue 10's signals: the true vs radar-seen surface, the inertial height,
the envelope (alpha, V, load factor) beside its limits from ``EnvelopeLimits``, the
excursion lanes and events; read back from the .rrd with ``rerun.chunk.RrdReader``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightResult, FlightSpec, fly
from gcs_tools.review.logger import (
    MAX_EXCURSION_EVENTS,
    FlightLogger,
    log_result,
    new_recording,
)
from seaskim.envelope import (
    ALPHA_HIGH,
    LOAD_LOW,
    SPEED_HIGH,
    SPEED_LOW,
    EnvelopeLimits,
)
from tests.test_review import _analytics_off, ns, read_scalars, read_strings  # noqa: F401


@pytest.fixture(scope="module")
def sea_flight() -> FlightResult:
    """Realistic head seas through the 40 deg footprint: the radar-seen sea differs."""
    return fly(FlightSpec(controller="pid", preset="realistic", encounter="head", sea_level=5,
                          scenario=PaperScenario(duration_s=40.0)))


@pytest.fixture(scope="module")
def sea_rrd(sea_flight: FlightResult, tmp_path_factory: pytest.TempPathFactory) -> Path:
    p = tmp_path_factory.mktemp("sea") / "flight.rrd"
    rec = new_recording("sea")
    rec.save(p)
    log_result(rec, sea_flight, batch_s=7.0, view=None)
    rec.flush()
    rec.disconnect()
    return p


def test_true_and_radar_seen_surface_and_inertial_height_read_back_exactly(
        sea_flight: FlightResult, sea_rrd: Path) -> None:
    s = sea_flight.series
    assert sea_flight.spec.beam_deg == 40.0
    t, v = read_scalars(sea_rrd, "/sensors/surface_m")
    assert np.array_equal(t, ns(s["t_s"]))
    assert np.array_equal(v[:, 0], s["eta_m"]) and np.array_equal(v[:, 1], s["eta_radar_m"])
    assert np.max(np.abs(v[:, 0] - v[:, 1])) > 0.01  # the footprint smooths the sea
    _, h = read_scalars(sea_rrd, "/sensors/inertial_height_m")
    assert np.array_equal(h[:, 0], s["h_cal_m"])


def test_envelope_signals_and_their_limits_read_back(sea_flight: FlightResult,
                                                     sea_rrd: Path) -> None:
    s = sea_flight.series
    lim = sea_flight.spec.plant_config().envelope
    _, alpha = read_scalars(sea_rrd, "/envelope/alpha_deg")
    assert np.array_equal(alpha[:, 0], np.degrees(s["alpha_rad"]))
    _, v = read_scalars(sea_rrd, "/envelope/v_m_s")
    assert np.array_equal(v[:, 0], s["v_m_s"])
    _, n = read_scalars(sea_rrd, "/envelope/load_factor")
    assert np.array_equal(n[:, 0], s["load_factor"])
    t_lim, a_lim = read_scalars(sea_rrd, "/envelope/alpha_limits_deg")
    assert t_lim[0] == 0 and t_lim[-1] == ns(s["t_s"][-1:])[0]
    assert np.allclose(a_lim, [math.degrees(lim.alpha_max_rad),
                               math.degrees(lim.alpha_min_rad)], rtol=0, atol=1e-9)
    assert np.allclose(a_lim, [12.0, -4.0], rtol=0, atol=1e-9)
    _, v_lim = read_scalars(sea_rrd, "/envelope/v_limits_m_s")
    assert np.all(v_lim == [lim.v_max_m_s, lim.v_min_m_s]) and np.all(v_lim == [34.0, 18.0])
    _, n_lim = read_scalars(sea_rrd, "/envelope/load_factor_limits")
    assert np.all(n_lim == [lim.load_max, lim.load_min]) and np.all(n_lim == [3.0, -1.0])
    _, lanes = read_scalars(sea_rrd, "/envelope/excursions")
    m = s["envelope_mask"].astype(int)
    assert np.array_equal(lanes[:, 0], np.where(m & 0b11, 1.0, 0.0))
    assert np.array_equal(lanes[:, 1], np.where(m & 0b1100, 2.0, 0.0))
    assert np.array_equal(lanes[:, 2], np.where(m & 0b110000, 3.0, 0.0))


def blueprint_names(rrd: Path, which: int = -1) -> set[str]:
    """Container and view names of the file's blueprint (the last one sent by default)."""
    reader = RrdReader(rrd)
    names: set[str] = set()
    for c in reader.stream(store=reader.blueprints()[which]):
        b = c.to_record_batch()
        for col in ("ContainerBlueprint:display_name", "ViewBlueprint:display_name"):
            if col in b.schema.names:
                names.update(x for row in b.column(col).to_pylist() if row for x in row)
    return names


def test_blueprint_has_the_sea_and_envelope_views(sea_rrd: Path) -> None:
    names = blueprint_names(sea_rrd, 0)
    assert {"Sea and sensors", "Envelope",
            "Sea and sensors: true vs radar-seen surface eta, eta_radar (m)",
            "Sea and sensors: inertial height h_cal (m)",
            "Envelope: angle of attack alpha (deg) and its limits",
            "Envelope: airspeed V (m/s) and its limits",
            "Envelope: load factor n and its limits",
            "Envelope: excursions: alpha (1), V (2), n (3) outside"} <= names, names


def _envelope_series(t: np.ndarray, mask: np.ndarray) -> dict[str, np.ndarray]:
    return {"t_s": t, "alpha_rad": np.full(len(t), 0.05), "v_m_s": np.full(len(t), 25.0),
            "load_factor": np.ones(len(t)), "envelope_mask": mask.astype(float)}


def test_excursion_events_one_per_stretch_across_batches_and_custom_limits(
        tmp_path: Path) -> None:
    """Given a mask with three stretches (one across the batch boundary) and limits of our
    own, the log has one WARN per stretch in words with those limits, and the limit lines are
    the limits given (not the defaults)."""
    limits = EnvelopeLimits(alpha_max_rad=math.radians(10.0), v_max_m_s=30.0, load_min=-0.5)
    t = np.arange(0, 100) * 0.01
    mask = np.zeros(100, int)
    mask[10:20] = ALPHA_HIGH
    mask[45:55] = SPEED_HIGH  # across the batch boundary at 50
    mask[52:60] |= LOAD_LOW
    mask[80:81] = SPEED_LOW
    p = tmp_path / "env.rrd"
    rec = new_recording("env")
    rec.save(p)
    log = FlightLogger(rec, view=None, envelope=limits)
    log.log_series(_envelope_series(t[:50], mask[:50]))
    log.log_series(_envelope_series(t[50:], mask[50:]))
    rec.flush()
    rec.disconnect()
    assert log.excursions == 3
    text = read_strings(p, "/events", "TextLog:text")
    assert text == ["envelope excursion: alpha above 10 deg",
                    "envelope excursion: V above 30 m/s",
                    "envelope excursion: V below 18 m/s"]
    levels = read_strings(p, "/events", "TextLog:level")
    assert levels == ["WARN"] * 3
    _, a_lim = read_scalars(p, "/envelope/alpha_limits_deg")
    assert np.allclose(a_lim, [10.0, -4.0], rtol=0, atol=1e-9)
    _, v_lim = read_scalars(p, "/envelope/v_limits_m_s")
    assert np.all(v_lim == [30.0, 18.0])
    _, n_lim = read_scalars(p, "/envelope/load_factor_limits")
    assert np.all(n_lim == [3.0, -0.5])


def test_excursion_events_stop_after_the_cap(tmp_path: Path) -> None:
    n = 2 * (MAX_EXCURSION_EVENTS + 5)
    t = np.arange(n) * 0.01
    mask = np.where(np.arange(n) % 2 == 0, SPEED_LOW, 0)  # a new stretch every other frame
    p = tmp_path / "cap.rrd"
    rec = new_recording("cap")
    rec.save(p)
    log = FlightLogger(rec, view=None)
    log.log_series(_envelope_series(t, mask))
    rec.flush()
    rec.disconnect()
    assert log.excursions == MAX_EXCURSION_EVENTS + 5
    text = read_strings(p, "/events", "TextLog:text")
    assert len(text) == MAX_EXCURSION_EVENTS + 1
    assert text[-1].startswith(f"more than {MAX_EXCURSION_EVENTS} envelope excursions")
