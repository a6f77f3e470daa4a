"""The forward-looking sensor, its message and the deterministic sea-wave prediction
(issue 23; docs/preview.md)."""

from __future__ import annotations

import argparse
import math

import numpy as np
import pytest

from autopilot.preview import Predictor, PredictorParams
from seaskim.preview_wire import PreviewCodec, checked, wire_values
from sitl_plant._wavesum import wave_elevation, wave_elevations, wave_point
from sitl_plant.plant import Plant, PlantConfig, random_streams
from sitl_plant.preview import PreviewParams, add_preview_options, preview_settings, scan
from sitl_plant.waves import sea_state, synthesize


def _waves(level: int = 5, heading_deg: float = 180.0, spread_s: float = 0.0, seed: int = 1):
    enc = "head" if heading_deg > 90.0 else "following"
    return synthesize(sea_state(level, "realistic"), np.random.default_rng(seed), 128, enc,
                      heading_rad=math.radians(heading_deg), spread_s=spread_s,
                      direction_rng=np.random.default_rng(seed + 7)).components()


# ---- the sensor ----------------------------------------------------------------------------
def test_scan_is_the_wave_sum_without_errors() -> None:
    waves = _waves()
    p = PreviewParams(noise_std_m=0.0, dropout_prob=0.0, shadowing=False)
    out = np.zeros(p.points)
    assert scan(waves, p, np.random.default_rng(0), 12.3, 300.0, 15.0, out) == 0
    for j in (0, 7, p.points - 1):
        r = p.range_min_m + j * p.spacing_m
        assert out[j] == wave_point(waves, 12.3, 300.0 + r, 0.0, 0.0)[0] - 15.0


def test_the_batched_wave_sum_is_the_pointwise_one_bit_for_bit() -> None:
    """``wave_elevations`` (the scan's: the terms taken a component at a time) gives
    ``wave_elevation``'s bits at every point, head, following and spread seas, late in a
    long flight (phases of tens of thousands of radians)."""
    rng = np.random.default_rng(3)
    for waves in (_waves(), _waves(6, 0.0), _waves(5, 180.0, 10.0, seed=4)):
        scratch = np.empty(waves.amplitude_m.shape[0])
        for t_s in (0.0, 12.3, 707.99):
            x = 25.0 * t_s + rng.uniform(-5.0, 150.0, 57)
            got = np.empty(x.shape[0])
            wave_elevations(waves, t_s, x, np.empty((x.shape[0], scratch.shape[0])), got)
            want = np.array([wave_elevation(waves, t_s, xj, scratch) for xj in x])
            assert np.array_equal(got, want)


def test_shadowing_hides_points_behind_a_crest_at_grazing_angles() -> None:
    waves = _waves(level=7)
    on = PreviewParams(noise_std_m=0.0, dropout_prob=0.0, shadowing=True)
    off = PreviewParams(noise_std_m=0.0, dropout_prob=0.0, shadowing=False)
    a, b = np.zeros(on.points), np.zeros(on.points)
    hidden = 0
    for k in range(50):
        hidden += scan(waves, on, np.random.default_rng(0), 0.2 * k, 5.0 * k, 4.0, a)
        scan(waves, off, np.random.default_rng(0), 0.2 * k, 5.0 * k, 4.0, b)
        seen = ~np.isnan(a)
        assert np.array_equal(a[seen], b[seen])
        for j in np.flatnonzero(~seen):  # a nearer point above the line of sight
            r = on.range_min_m + np.arange(j) * on.spacing_m
            assert np.any(b[:j] > b[j] * r / (on.range_min_m + j * on.spacing_m))
    assert hidden > 0
    high = sum(scan(waves, on, np.random.default_rng(0), 0.2 * k, 5.0 * k, 60.0, a)
               for k in range(50))
    assert high < hidden  # from higher up, less is hidden


def test_scan_dropouts_and_noise_are_seeded() -> None:
    waves = _waves()
    p = PreviewParams(dropout_prob=0.3, shadowing=False)
    a, b = np.zeros(p.points), np.zeros(p.points)
    scan(waves, p, np.random.default_rng(4), 1.0, 0.0, 15.0, a)
    scan(waves, p, np.random.default_rng(4), 1.0, 0.0, 15.0, b)
    assert np.array_equal(a, b, equal_nan=True)
    assert 0 < int(np.isnan(a).sum()) < p.points


def test_the_preview_stream_leaves_the_other_streams_as_they_were() -> None:
    streams = random_streams(3)
    old = [np.random.default_rng(s) for s in np.random.SeedSequence(3).spawn(7)]
    for new, before in zip(streams[:7], old, strict=True):
        assert new.random() == before.random()
    assert streams.preview.random() != old[-1].random()


def test_plant_scan_at_its_frame() -> None:
    cfg = PlantConfig(sea=sea_state(5, "realistic"), encounter="head", seed=2,
                      initial_height_m=15.0,
                      preview=PreviewParams(noise_std_m=0.0, dropout_prob=0.0,
                                            shadowing=False))
    plant = Plant(cfg)
    for _ in range(7):
        plant.advance()
    out = np.zeros(40)
    plant.preview_scan(out)
    s = plant.state
    assert out[0] == wave_point(plant.waves.components(), plant.t_s, s.x_m + 10.0, 0.0,
                                0.0)[0] - s.h_cal_m
    with pytest.raises(ValueError, match="no forward-looking sensor"):
        Plant(PlantConfig()).preview_scan(out)


@pytest.mark.parametrize("bad", [
    {"range_min_m": -1.0}, {"range_max_m": 5.0}, {"points": 1}, {"points": 57},
    {"rate_hz": 0.0}, {"rate_hz": math.inf}, {"noise_std_m": math.nan},
    {"dropout_prob": 1.0}])
def test_bad_sensor_settings_are_refused(bad: dict[str, float]) -> None:
    with pytest.raises(ValueError):
        PreviewParams(**bad)  # type: ignore[arg-type]


def test_flags() -> None:
    p = argparse.ArgumentParser()
    add_preview_options(p)
    assert preview_settings(p.parse_args([])) is None
    assert preview_settings(p.parse_args(["--preview"])) == PreviewParams()
    got = preview_settings(p.parse_args(["--preview", "--preview-points", "20",
                                         "--preview-no-shadowing"]))
    assert got == PreviewParams(points=20, shadowing=False)
    with pytest.raises(ValueError, match="need --preview"):
        preview_settings(p.parse_args(["--preview-rate", "10"]))
    with pytest.raises(ValueError):
        preview_settings(p.parse_args(["--preview", "--preview-range-max", "nan"]))


# ---- the message ---------------------------------------------------------------------------
def test_message_round_trip_signed_and_refusals() -> None:
    key = bytes(range(32))
    tx, rx = PreviewCodec(1, 25, key), PreviewCodec(1, 1, key, accept_sysid=1)
    z = np.array([-15.2, math.nan, -14.9, -16.0, math.nan])
    data = tx.encode(2_000_000, 7, 10.0, 2.5, z)
    assert PreviewCodec.is_preview(data)
    t_us, r0, dr, got = rx.decode(data)  # type: ignore[misc]
    assert (t_us, r0, dr) == (2_000_000, 10.0, 2.5)
    assert np.array_equal(got, wire_values(10.0, 2.5, z[:4])[2], equal_nan=True)
    assert rx.decode(PreviewCodec(1, 25).encode(0, 0, 10.0, 2.5, z)) is None  # unsigned
    assert rx.decode(PreviewCodec(1, 25, bytes(32)).encode(0, 0, 10.0, 2.5, z)) is None
    assert rx.decode(data[:-3]) is None and rx.decode(b"") is None
    for r0, dr in ((math.nan, 2.5), (10.0, math.inf), (-1.0, 2.5), (10.0, 0.0),
                   (10.0, 1000.0)):
        assert rx.decode(tx.encode(3_000_000, 8, r0, dr, z)) is None
    bad = tx.encode(4_000_000, 9, 10.0, 2.5, np.array([-15.0, math.inf, 5000.0, -14.0]))
    got = rx.decode(bad)
    assert got is not None and np.isnan(got[3][1]) and np.isnan(got[3][2])
    assert rx.counters.scans == 2 and rx.counters.refused == 9
    assert rx.counters.bad_samples == 2
    with pytest.raises(ValueError):
        tx.encode(0, 0, 10.0, 1.0, np.zeros(57))


def test_checked_is_the_decoders_rule() -> None:
    h = np.array([1.0, math.inf, -3.0e3, math.nan])
    assert checked(0.0, 1.0, h) == (True, 2)
    assert np.isnan(h[1]) and np.isnan(h[2]) and h[0] == 1.0
    assert checked(0.0, -1.0, h) == (False, 0)


# ---- the prediction ------------------------------------------------------------------------
def _prediction_error(level: int, heading_deg: float, spread_s: float,
                      taus: tuple[float, ...]) -> np.ndarray:
    from scripts.preview_error import error_by_horizon
    rel, sd, zone = error_by_horizon(level, heading_deg, spread_s, n_scans=250, taus=taus)
    assert sd > 0.5 and zone > 2.0
    return np.array(rel)


def test_prediction_error_against_the_truth_head_sea() -> None:
    """Level 5 head sea, long-crested: within the predictable zone the error is a tenth of
    the surface's standard deviation; past it (3 s > the 2.8 s zone) it grows."""
    rel = _prediction_error(5, 180.0, 0.0, (0.0, 0.5, 1.0, 1.5, 3.0))
    assert np.all(rel[:4] < 0.2), rel
    assert rel[4] > 2.0 * rel[1], rel


def test_prediction_error_following_and_spread_seas() -> None:
    rel = _prediction_error(5, 0.0, 0.0, (0.0, 1.0))
    assert np.all(rel < 0.25), rel
    rel = _prediction_error(5, 180.0, 10.0, (0.0, 1.0))  # the realistic preset's spread
    assert np.all(rel < 0.25), rel


def test_a_frozen_surface_would_be_wrong() -> None:
    """The dispersion matters: the same fit with the waves not moving (the measured heights
    taken as they were, at the aircraft's arrival) is several times worse at 1 s."""
    waves = _waves()
    p = PreviewParams(noise_std_m=0.0, dropout_prob=0.0, shadowing=False)
    out = np.zeros(p.points)
    frozen, truth = [], []
    for k in range(100):
        t = 0.2 * k
        x = 25.0 * t
        scan(waves, p, np.random.default_rng(0), t, x, 15.0, out)
        # the sample at 25 m ahead, met 1 s later
        frozen.append(out[int(round((25.0 - p.range_min_m) / p.spacing_m))] + 15.0
                      if abs(((25.0 - p.range_min_m) / p.spacing_m) % 1) < 1e-9 else
                      np.interp(25.0, p.range_min_m + p.spacing_m * np.arange(p.points),
                                out) + 15.0)
        truth.append(wave_point(waves, t + 1.0, x + 25.0, 0.0, 0.0)[0])
    frozen_rel = np.sqrt(np.mean(np.square(np.subtract(frozen, truth)))) / np.std(truth)
    rel = _prediction_error(5, 180.0, 0.0, (1.0,))
    assert frozen_rel > 3.0 * rel[0], (frozen_rel, rel)


def test_the_normal_sums_are_a_sample_at_a_time_bit_for_bit() -> None:
    """``_normal_sums`` (four samples a pass) adds each element's terms in the samples'
    order: the same bits as the plain loop, for counts that are and are not multiples of 4."""
    from autopilot.preview import _normal_sums
    rng = np.random.default_rng(5)
    for n in (1, 3, 4, 7, 322):
        phi = rng.standard_normal((n, 65))
        zs = rng.standard_normal(n)
        gram, rhs = np.zeros((65, 65)), np.zeros(65)
        _normal_sums(phi, zs, n, gram, rhs)
        want_g, want_r = np.zeros((65, 65)), np.zeros(65)
        for r in range(n):
            for a in range(65):
                want_r[a] += phi[r, a] * zs[r]
                want_g[a, :a + 1] += phi[r, a] * phi[r, :a + 1]
        assert np.array_equal(np.tril(gram), np.tril(want_g)) and np.array_equal(rhs, want_r)


def test_predictor_refuses_bad_input_and_resets_on_time_going_back() -> None:
    pred = Predictor(PredictorParams(fit_every=1, min_points=10))
    z = np.full(40, -15.0)
    assert not pred.scan(math.nan, 0.0, 15.0, 10.0, 2.0, z)
    assert not pred.scan(0.0, 0.0, 15.0, 10.0, 2.0, z)  # one scan: no fit yet
    assert pred.scan(0.2, 5.0, 15.0, 10.0, 2.0, z)
    eta, rate, acc, inside = pred.at(0.3, 7.5)
    assert abs(eta) < 0.01 and inside  # a flat sea at 0 m
    assert pred.model[0]["u_m_s"] == pytest.approx(25.0)
    pred.scan(0.1, 2.5, 15.0, 10.0, 2.0, z)  # back in time: a reset, one scan again
    assert not pred.model[0]["valid"] and pred.state[0]["count"] == 1
    assert pred.at(0.3, 7.5)[3] is False
    with pytest.raises(ValueError):
        PredictorParams(n_freq=0)


def test_the_fade_makes_the_surface_continuous_across_fits() -> None:
    """With ``blend_s`` a new fit fades in: the surface just after a fit is the one flown
    just before it (to the rounding), where without it jumps by the fits' difference."""
    waves = _waves()
    p = PreviewParams()
    jumps = {}
    for blend in (0.0, 0.4):
        pred = Predictor(PredictorParams(blend_s=blend))
        rng = np.random.default_rng(3)
        out = np.zeros(p.points)
        worst = 0.0
        for k in range(80):
            t, x = 0.2 * k, 5.0 * k
            scan(waves, p, rng, t, x, 15.0, out)
            before = pred.at(t + 1e-6, x + 25e-6, 25.0)[0] if pred.model[0]["valid"] else None
            if pred.scan(t, x, 15.0, p.range_min_m, p.spacing_m, out) and before is not None:
                worst = max(worst, abs(pred.at(t + 1e-6, x + 25e-6, 25.0)[0] - before))
        jumps[blend] = worst
    assert jumps[0.4] < 1e-3 < jumps[0.0]


def test_campaign_key_and_flight_keys() -> None:
    """``preview = true`` in a campaign's plant table sets the sensor; a flight without it
    keeps the key it had before the field existed."""
    from gcs_tools.experiments.campaign_spec import flight_key, plant_options
    from gcs_tools.flight import FlightSpec
    spec = plant_options({"preview": True}).apply(FlightSpec())
    assert spec.preview == PreviewParams()
    assert plant_options({}).apply(FlightSpec()).preview is None
    with pytest.raises(ValueError, match="preview must be a bool"):
        plant_options({"preview": 1})
    plain = FlightSpec()
    assert "preview" not in flight_key(plain, "s").split("-")[-2]
    assert flight_key(plain, "s") != flight_key(spec, "s")
    assert repr(plain).endswith(", preview=None)")
