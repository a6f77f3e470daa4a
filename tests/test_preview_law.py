"""``ndoab-preview`` (issue 23 item 3): registered like any law, ``ndoab-lift`` without a
preview, a preview flight the same in-process and through ``gcs sim``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from autopilot import preview
from autopilot.laws import LAWS
from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec, fly, merged_series
from gcs_tools.flight.honest_gains import HONEST_GAINS
from sitl_plant.preview import PreviewParams

_SHORT = PaperScenario(cruise_s=5.0, descent_s=15.0, duration_s=40.0)


def _spec(law: str, preview: PreviewParams | None, **kw: object) -> FlightSpec:
    return FlightSpec(controller=law, sea_level=5, preset="realistic", encounter="head",
                      seed=1, scenario=_SHORT, honest=(("heading_deg", 180.0),),
                      preview=preview).with_(**kw)


def test_registered_with_its_rows_and_the_lift_laws_gains() -> None:
    cls = LAWS["ndoab-preview"]
    assert cls.number == 11
    assert {p.name for p in cls.params} == {"PV_WC", "PV_LEAD", "PV_ACC_MAX", "PV_INV",
                                            "PV_CLR", "PV_CLR_WC", "PV_CLR_K"}
    # every gain of ndoab-lift's tuned set, but its height-mode parameters (issue 22): the
    # preview law was tuned flying the whole radar height (HGT_FOLLOW_K at its default 1)
    # and not in clearance mode (HGT_CLR_K at its default)
    # and not the gust fade and ATT_AMAX of paper-notes 41, the lift-margin floor of 46, the
    # pitch limit of 49 nor the gust floor's cap of 50, chosen for ndoab-lift after the
    # preview law's tuning (the preview law flies the fade, the floor and the limit off and
    # ATT_AMAX's and SPD_GUST_VMAX's defaults)
    modes = {"HGT_FOLLOW_K", "HGT_CLR_K"}
    later = {"LIFT_GUST_LO", "LIFT_GUST_HI", "ATT_AMAX", "SPD_LIFT_ON", "ATT_PMAX",
             "SPD_GUST_VMAX"}
    assert (set(HONEST_GAINS["ndoab-lift"]) - modes - later
            <= set(HONEST_GAINS["ndoab-preview"]))
    assert not later & set(HONEST_GAINS["ndoab-preview"])
    assert not modes & set(HONEST_GAINS["ndoab-preview"])
    assert cls.debug_fields[-1] == "preview_on"


def test_without_a_preview_it_flies_ndoab_lift_bit_for_bit() -> None:
    """With the same gains (on the honest plant each has its own tuned set: here both fly
    ndoab-lift's)."""
    same = tuple((HONEST_GAINS["ndoab-lift"] | {"LIFT_L0": 20.0}).items())
    a = fly(_spec("ndoab-preview", None, params=same)).series
    b = fly(_spec("ndoab-lift", None, params=same)).series
    assert np.array_equal(a["h_m"], b["h_m"]) and np.array_equal(a["elevator_rad"],
                                                                   b["elevator_rad"])
    assert np.all(a["preview_on"] == 0.0)


def test_with_a_preview_it_follows_the_predicted_surface() -> None:
    """Ideal plant, head sea level 5: the preview is on once fitted, the predicted surface
    is within 0.3 m of the truth, and the height above the surface beats ndoab-lift's."""
    long = PaperScenario(duration_s=200.0)
    r = fly(_spec("ndoab-preview", PreviewParams(), scenario=long, ideal_plant=True))
    s = r.series
    hold = s["t_s"] >= long.descent_end_s
    assert np.mean(s["preview_on"][hold]) == 1.0
    err = s["eta_pred_m"][hold] - s["eta_m"][hold]
    assert np.std(err) < 0.3
    lift = fly(_spec("ndoab-lift", None, scenario=long, ideal_plant=True)).metrics()
    m = r.metrics()
    assert m["outcome"] == "completed"
    assert m["rmse_m"] < 0.8 * lift["rmse_m"] and m["rmse_m"] < m["level_flight_rmse_m"]


def _model(omega: list[float], kx: list[float], a: list[float], b: list[float]) -> np.ndarray:
    m = preview.new_model()
    r = m[0]
    r["valid"], r["n"], r["u_m_s"], r["horizon_s"] = True, len(omega), 25.0, 1e9
    for name, v in (("omega_rad_s", omega), ("kx_rad_m", kx), ("a_m", a), ("b_m", b)):
        r[name][:len(v)] = v
    return m


def test_the_residual_hs_is_what_the_shaping_leaves_of_the_surface() -> None:
    """4 sigma of (as fitted - as shaped) along the track, sampled over 2,000 s, against
    residual_hs_rec; 0 unshaped, the model's Hs as wc -> 0, ~0 for a wc far above the
    encounter frequencies."""
    m = _model([0.6, 0.9, 1.4], [0.037, 0.083, 0.2], [0.8, -0.3, 0.2], [0.5, 0.4, -0.1])
    rec = m[0]
    u = 25.0
    wc = 2.0
    t = np.arange(0.0, 2000.0, 0.05)
    diff = np.array([(lambda j: j[0] - j[1])(preview.surface_jets_both_rec(
        rec, ti, u * ti, u, wc)) for ti in t])
    hs = preview.residual_hs_rec(rec, 0.0, u, wc)
    assert 0.05 < hs and abs(4.0 * np.std(diff) - hs) < 0.02 * hs
    whole = 4.0 * np.sqrt(0.5 * np.sum(rec["a_m"] ** 2 + rec["b_m"] ** 2))
    assert preview.residual_hs_rec(rec, 0.0, u, 1e-4) == pytest.approx(whole, rel=1e-6)
    assert preview.residual_hs_rec(rec, 0.0, u, 0.0) == 0.0
    assert preview.residual_hs_rec(rec, 0.0, u, 1e3) < 1e-6
    rec["valid"] = False
    assert np.isnan(preview.residual_hs_rec(rec, 0.0, u, wc))


def _clearance(law: str, preview_on: bool, **params: float) -> dict[str, object]:
    long = PaperScenario(initial_h_m=15.0, final_h_m=1.0, duration_s=240.0)
    r = fly(_spec(law, PreviewParams() if preview_on else None, scenario=long, seed=2,
                  params=(("HGT_MODE", 2.0), ("H_MIN", 1.0), *params.items())))
    s = r.series
    hold = s["t_s"] >= long.descent_end_s
    return {"m": r.metrics(), "on": float(np.mean(s["preview_on"][hold])),
            "above_mean_m": float(np.mean((s["h_m"] + s["eta_m"])[hold]))}


def test_clearance_mode_keeps_the_floor_above_the_predicted_surface_lower_down() -> None:
    """Level 5 head sea, honest plant, h_cmd = H_MIN = 1 m: with the preview the clearance
    mode flies above the followable surface, keeping more than H_MIN to the sea and at least
    2 m lower above the mean than ndoab-lift's floor (H_MIN + HGT_CLR_K Hs_est); with PV_CLR
    0 it is ndoab-lift's clearance step (no preview flown)."""
    pv = _clearance("ndoab-preview", True)
    lift = _clearance("ndoab-lift", False)
    off = _clearance("ndoab-preview", True, PV_CLR=0.0)
    for r in (pv, lift, off):
        assert r["m"]["outcome"] == "completed", r
    assert pv["on"] == 1.0 and off["on"] == 0.0
    assert pv["m"]["min_clearance_m"] > 1.0
    assert pv["above_mean_m"] < lift["above_mean_m"] - 2.0, (pv, lift)
    assert off["above_mean_m"] > pv["above_mean_m"] + 2.0, (pv, off)


def test_sim_with_preview_matches_inprocess(tmp_path: Path) -> None:
    """The PREVIEW messages through two processes (signed link): h(t) to 1e-9 m."""
    r = subprocess.run(
        [sys.executable, "-m", "gcs_tools", "sim", "--quiet", "--out", str(tmp_path),
         "--preset", "realistic", "--encounter", "head", "--heading-deg", "180",
         "--sea-state", "5", "--seed", "1", "--controller", "ndoab-preview", "--preview",
         "--duration", "40"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    sim = merged_series(tmp_path)
    ref = fly(_spec("ndoab-preview", PreviewParams(), scenario=PaperScenario(duration_s=40.0)))
    assert len(sim["h_m"]) == len(ref.series["h_m"]) == 4001
    assert np.max(np.abs(sim["h_m"] - ref.series["h_m"])) <= 1e-9
    assert np.nanmax(np.abs(sim["eta_pred_m"] - ref.series["eta_pred_m"])) <= 1e-9
    assert np.any(ref.series["preview_on"] == 1.0)
    ap_summary = json.loads((tmp_path / "autopilot_summary.json").read_text())
    counters = ap_summary["preview_counters"]
    assert counters == {"scans": 201, "refused": 0, "bad_samples": 0, "unused": 0}
    plant_summary = json.loads((tmp_path / "plant_summary.json").read_text())
    assert plant_summary["preview"]["scans"] == 201
    # each loop's CPU time (benchmarks/lockstep.py): spent, and no more than the run took
    for summary, wall_s in ((plant_summary, plant_summary["wall_time_s"]), (ap_summary, 600.0)):
        assert 0.0 < summary["cpu_time_s"] <= wall_s + 1.0


def test_the_endpoint_counts_bad_scans_and_never_raises() -> None:
    """Garbage that looks like a PREVIEW frame, a NaN range, an unsigned scan on a signed
    link: each dropped and counted, no reply, no exception; a good scan for a frame never
    flown is counted unused when the next one replaces it."""
    from autopilot.params import ParamSet, for_paper
    from autopilot.vehicle import PlantLinkEndpoint, Vehicle
    from seaskim.preview_wire import PreviewCodec
    from seaskim.wire import LinkSigning
    key = bytes(range(32))
    ep = PlantLinkEndpoint(Vehicle(ParamSet(for_paper("ndoab-preview", 5)), PaperScenario(),
                                   0.01), 1, 1, 10_000, LinkSigning(key))
    z = np.full(10, -15.0)
    good = PreviewCodec(1, 25, key)
    for data in (b"\xfd" + bytes([20, 0, 0, 0, 1, 25, 0x5E, 0x01, 0]) + bytes(30),
                 good.encode(0, 0, float("nan"), 2.0, z),
                 PreviewCodec(1, 25).encode(0, 0, 10.0, 2.0, z)):
        assert ep.on_datagram(data) is None
    assert ep.preview.counters.refused == 3
    assert ep.on_datagram(good.encode(10_000, 1, 10.0, 2.0, z)) is None
    assert ep.on_datagram(good.encode(20_000, 2, 10.0, 2.0, z)) is None
    assert ep.preview.counters.scans == 2 and ep.preview.counters.unused == 1


def test_a_scan_counts_the_same_after_or_before_its_frame() -> None:
    """The plant sends a frame's scan just after the frame's sensors (docs/protocol.md): the
    autopilot, which has stepped the frame by then, puts it into the predictor at once; a
    scan that came before its frame waits for it. Both orders leave the same fitted sea; a
    scan for a frame gone by is dropped."""
    from autopilot.params import ParamSet, for_paper
    from autopilot.vehicle import PlantLinkEndpoint, Vehicle
    from seaskim import wire
    from seaskim.preview_wire import PreviewCodec

    def endpoint() -> PlantLinkEndpoint:
        return PlantLinkEndpoint(Vehicle(ParamSet(for_paper("ndoab-preview", 5)),
                                         PaperScenario(), 0.01), 1, 1, 10_000)

    def sensors(k: int) -> bytes:
        w = wire.sensor_wire(k * 10_000, 15.0, 0.0, 0.25 * k, 15.0, 25.0, 0.0, 0.05, 0.0)
        return wire.encode_sensors(w._replace(session=3), k, 1, 25)

    codec = PreviewCodec(1, 25)
    r = 10.0 + 2.3 * np.arange(40)
    scans = {k: codec.encode(k * 10_000, k // 20, 10.0, 2.3,
                             0.5 * np.cos(0.1 * (0.25 * k + r) + 0.01 * k) - 15.0)
             for k in range(0, 200, 20)}
    after, before = endpoint(), endpoint()
    for k in range(200):
        assert after.on_datagram(sensors(k)) is not None
        if k in scans:
            assert after.on_datagram(scans[k]) is None
            assert before.on_datagram(scans[k]) is None
        assert before.on_datagram(sensors(k)) is not None
    pv_after = after.vehicle.controller.core()["s"]["pv"][0]
    pv_before = before.vehicle.controller.core()["s"]["pv"][0]
    assert pv_after["fits"] == 5 and pv_after["valid"]
    for name in pv_after.dtype.names:
        np.testing.assert_array_equal(pv_after[name], pv_before[name], err_msg=name)
    for ep in (after, before):
        assert ep.preview.counters.scans == 10 and ep.preview.counters.unused == 0
    late = endpoint()
    for k in range(2):
        assert late.on_datagram(sensors(k)) is not None
    assert late.on_datagram(scans[0]) is None
    assert late.preview.counters.unused == 1
    assert late.vehicle.controller.core()["s"]["pv"][0]["fits"] == 0
