"""`gcs reproduce` on a tiny grid (2 controllers x 1 sea level x 2 seeds, 60 s): JSON, tables,
figures, results.md; its metrics equal a direct fly(); summary and tables count failures."""

from __future__ import annotations

import contextlib
import io
import json
import math
from typing import Any

import numpy as np
import pytest

from autopilot.reference import PaperScenario
from gcs_tools.__main__ import main
from gcs_tools.experiments.reproduce import summarise, table5, table7, what_this_shows
from gcs_tools.flight import FlightSpec, fly

RUN_KEYS = {"controller", "sea_state", "preset", "encounter", "seed", "accuracy", "rmse_m",
            "max_error_m", "thrust_saturated_frac", "elevator_saturated_frac", "diverged",
            "outcome", "wall_time_s", "measured_hs_m"}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    tmp = tmp_path_factory.mktemp("reproduce")
    out, err = io.StringIO(), io.StringIO()
    argv = ["reproduce", "--sea-states", "7", "--controllers", "ndoab", "bs", "--seeds", "2",
            "--duration", "60", "--jobs", "2", "--json", str(tmp / "out.json"),
            "--out", str(tmp / "figs")]
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return {"rc": rc, "stdout": out.getvalue(), "stderr": err.getvalue(), "dir": tmp,
            "doc": json.loads((tmp / "out.json").read_text())}


def test_json_has_one_run_per_flight_with_values_in_range(tiny: dict[str, Any]) -> None:
    assert tiny["rc"] == 0
    doc = tiny["doc"]
    assert set(doc) >= {"command", "runs", "summary"}
    assert doc["command"].startswith("gcs reproduce --sea-states 7 --controllers ndoab bs")
    assert "--seeds 2" in doc["command"] and "--duration 60" in doc["command"]
    runs = doc["runs"]
    assert len(runs) == 4
    assert sorted((r["controller"], r["seed"]) for r in runs) == [
        ("bs", 0), ("bs", 1), ("ndoab", 0), ("ndoab", 1)]
    for r in runs:
        assert RUN_KEYS <= set(r)
        assert (r["sea_state"], r["preset"], r["encounter"]) == (7, "paper", "fixed")
        assert 0.0 <= r["accuracy"] <= 1.0
        assert 0.0 < r["rmse_m"] <= r["max_error_m"] < 50.0
        assert 0.0 <= r["thrust_saturated_frac"] <= 1.0
        assert 0.0 <= r["elevator_saturated_frac"] <= 1.0
        assert r["diverged"] is False and r["outcome"] == "completed"
        assert 0.0 < r["wall_time_s"] < 60.0
        assert 0.5 < r["measured_hs_m"] < 20.0  # level 7, nominal 8 m, a 60 s record
    cases = doc["summary"]["cases"]
    assert len(cases) == 2 and all(c["n"] == 2 and c["n_failed"] == 0 for c in cases)
    assert doc["summary"]["n_runs"] == 4


def test_json_metrics_equal_a_direct_flight(tiny: dict[str, Any]) -> None:
    run = next(r for r in tiny["doc"]["runs"] if r["controller"] == "ndoab" and r["seed"] == 1)
    result = fly(FlightSpec(controller="ndoab", sea_level=7, seed=1,
                            scenario=PaperScenario(duration_s=60.0)))
    direct = result.metrics()
    for key, value in direct.items():
        if isinstance(value, float) and math.isnan(value):
            # after the descent (at 120 s) of a 60 s flight; strict JSON writes null
            assert key in ("level_flight_rmse_m", "min_clearance_m",
                           "below_clearance_frac", "mean_surface_rmse_m",
                           "cmd_error_max_m", "cmd_error_over_10m_s") and run[key] is None, key
        elif key != "wall_time_s":
            assert run[key] == value, key
    assert run["measured_hs_m"] == float(4.0 * np.std(result.series["eta_m"]))


def test_tables_printed_with_paper_values_and_our_medians(tiny: dict[str, Any]) -> None:
    out = tiny["stdout"]
    for title in ("Table 5", "Table 6", "Table 7"):
        assert title in out
    for paper_value in ("98.52", "3.1876", "0.2512", "1.2626"):
        assert paper_value in out
    nd = [r for r in tiny["doc"]["runs"] if r["controller"] == "ndoab"]
    median_rmse = float(np.median([r["rmse_m"] for r in nd]))
    assert f"| {median_rmse:.4g} " in out
    assert "failed flights (outcome != completed): 0 of 4" in out
    assert tiny["stderr"].count("completed, RMSE") == 4  # one progress line per flight


def test_figures_and_results_md_written(tiny: dict[str, Any]) -> None:
    figs = tiny["dir"] / "figs"
    expected = ["fig3_no_ndo.png", "fig4_height_tracking.png", "fig5_thrust.png",
                "fig6_elevator.png", "fig7_height_error.png", "fig8_lyapunov.png",
                "fig9_controllers.png", "fig10_ndo_gain.png"]
    for name in expected:
        data = (figs / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
        assert str(figs / name) in tiny["stdout"]
    assert not (figs / "fig10_ldo_vs_ndo.png").exists()  # LDO was not flown
    md = (figs / "results.md").read_text()
    assert tiny["doc"]["command"] in md
    assert "## Table 5" in md and "## Table 7" in md and "## What this shows" in md
    assert "All 4 flights completed." in md
    runs = tiny["doc"]["runs"]
    med = {c: float(np.median([r["rmse_m"] for r in runs if r["controller"] == c]))
           for c in ("ndoab", "bs")}
    assert f"backstepping alone) the median RMSE is {med['bs'] / med['ndoab']:.3g} x" in md


def _run(controller: str, seed: int, outcome: str, rmse_m: float) -> dict[str, Any]:
    return {"controller": controller, "sea_state": 7, "seed": seed, "outcome": outcome,
            "accuracy": 0.5, "rmse_m": rmse_m, "max_error_m": 2 * rmse_m,
            "thrust_saturated_frac": 0.1, "elevator_saturated_frac": 0.0, "measured_hs_m": 7.0}


def test_summary_counts_failures_and_keeps_them_out_of_the_statistics() -> None:
    runs = [_run("ndoab", 0, "completed", 0.1), _run("ndoab", 1, "completed", 0.3),
            _run("ndoab", 2, "impact", math.inf), _run("pid", 0, "diverged", 1e4)]
    cases = summarise(runs)
    nd = next(c for c in cases if c["controller"] == "ndoab")
    pid = next(c for c in cases if c["controller"] == "pid")
    assert (nd["n"], nd["n_failed"], nd["outcomes"]) == (3, 1, {"completed": 2, "impact": 1})
    assert nd["rmse_m"]["median"] == pytest.approx(0.2)
    assert (nd["rmse_m"]["min"], nd["rmse_m"]["max"]) == (0.1, 0.3)
    assert pid["n_failed"] == 1 and pid["rmse_m"] is None
    t7 = "\n".join(table7(cases, ["ndoab", "pid"], [7]))
    assert "all failed" in t7 and "1/1" in t7 and "1/3" in t7 and "25789 (failed)" in t7
    assert "| 0.2 " in t7 and "| 0.1 - 0.3 " in t7
    assert "| 50.00 " in "\n".join(table5(cases, [7]))
    text = what_this_shows(cases, ["ndoab", "pid"], [7], "paper", "fixed")
    assert "2 of 4 flights did not complete" in text
    assert "impact 1" in text and "diverged 1" in text
