"""`gcs campaign` on small grids (30 s flights): rows and keys, equality with a direct fly(),
resume after a kill -9, a failing flight recorded with its error, Dask gives the same rows as
the local process pool; the statistics (order-statistic CI of the median) by hand."""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import signal
import subprocess
import sys
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq
import pytest
from scipy.stats import binom

from autopilot.reference import PaperScenario
from gcs_tools.__main__ import main
from gcs_tools.experiments import (
    ROW_KEYS,
    CampaignSpec,
    FlightStore,
    Scenario,
    flights,
    median_ci_ranks,
    progress_line,
    spec_from_mapping,
    spec_to_toml,
    stats,
)
from gcs_tools.flight import FlightSpec, fly

# sea state 5: the realistic preset's level-7 wind (51.5 kt) is refused in head seas (no
# headway: the honest plant, issue 21)
GRID_ARGS = ["--controllers", "ndoab", "bs", "--sea-states", "5", "--seeds", "3",
             "--conditions", "paper:fixed", "realistic:head", "--duration", "30"]
GRID = CampaignSpec(controllers=("ndoab", "bs"), sea_levels=(5,),
                    conditions=(("paper", "fixed"), ("realistic", "head")), seeds=(0, 1, 2),
                    scenarios=(Scenario(profile=PaperScenario(duration_s=30.0)),))
N_GRID = 12
# What may differ between two runs of the same flight: timing and bookkeeping.
VOLATILE = {"wall_time_s", "session", "worker", "code_revision"}


def _gcs(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def _rows(folder: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in (folder / "flights.jsonl").read_text().splitlines()]


def _stable(row: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in row.items() if k not in VOLATILE}


@pytest.fixture(scope="module")
def clean(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """The 12-flight grid on the local pool (2 processes), in one go."""
    out = tmp_path_factory.mktemp("clean")
    rc, stdout, stderr = _gcs(["campaign", *GRID_ARGS, "--jobs", "2", "--out", str(out)])
    return {"rc": rc, "stdout": stdout, "stderr": stderr, "out": out, "rows": _rows(out)}


# ---- the grid, rows and files ------------------------------------------------------------

def test_grid_spec_matches_the_command_line_and_keys_are_unique() -> None:
    fl = flights(GRID)
    assert GRID.n_flights == len(fl) == N_GRID
    assert len({f.key for f in fl}) == N_GRID
    # Seeds outermost: the first 4 flights cover every (controller, condition) of seed 0.
    assert {(f.spec.controller, f.spec.preset, f.spec.seed) for f in fl[:4]} == {
        ("ndoab", "paper", 0), ("bs", "paper", 0), ("ndoab", "realistic", 0),
        ("bs", "realistic", 0)}
    # A different duration is a different flight, even under the same scenario name.
    other = CampaignSpec(controllers=("ndoab",), sea_levels=(7,), seeds=(0,),
                         scenarios=(Scenario(profile=PaperScenario(duration_s=31.0)),))
    assert flights(other)[0].key not in {f.key for f in fl}
    assert flights(other)[0].key.startswith("ndoab-L7-paper-fixed-s0-paper-")


def test_spec_toml_round_trip_and_strict_keys(tmp_path: Path) -> None:
    import tomllib

    text = spec_to_toml(GRID)
    assert spec_from_mapping(tomllib.loads(text)) == GRID
    with pytest.raises(ValueError, match="unknown"):
        spec_from_mapping({"grid": {"seed": 3}})
    with pytest.raises(ValueError, match="unknown scenario keys"):
        spec_from_mapping({"scenario": [{"duration": 30}]})
    with pytest.raises(ValueError, match="controller"):
        spec_from_mapping({"grid": {"controllers": ["lqr"]}})
    full = spec_from_mapping({"grid": {"presets": ["paper", "realistic"],
                                       "encounters": ["fixed", "head"], "seeds": [3, 5]}})
    assert len(full.conditions) == 4 and full.seeds == (3, 5)


def test_one_row_per_flight_with_the_metrics(clean: dict[str, Any]) -> None:
    assert clean["rc"] == 0, clean["stderr"]
    rows = clean["rows"]
    assert len(rows) == N_GRID
    assert [r["key"] for r in rows] != []  # order: as they finished
    assert {r["key"] for r in rows} == {f.key for f in flights(GRID)}
    for r in rows:
        assert set(ROW_KEYS) <= set(r)
        assert r["error"] is None and r["outcome"] == "completed" and r["diverged"] is False
        assert r["sea_state"] == 5 and r["duration_s"] == 30.0 and r["session"] == 1
        assert 0.0 <= r["accuracy"] <= 1.0
        assert 0.0 < r["rmse_m"] <= r["max_error_m"] < 100.0  # realistic L5 head
        assert 0.0 <= r["thrust_saturated_frac"] <= 1.0
        assert 0.0 <= r["elevator_saturated_frac"] <= 1.0
        assert r["steps"] == 3001 and r["sim_time_s"] == pytest.approx(30.0)
        assert 0.5 < r["measured_hs_m"] < 20.0
        assert 0.0 < r["wall_time_s"] < 60.0
    # Progress on stderr: done/total, rate and ETA.
    assert f"{N_GRID}/{N_GRID} 100.0 %" in clean["stderr"]
    assert "flights/h" in clean["stderr"] and "ETA" in clean["stderr"]


def test_table_summary_and_plots_are_written(clean: dict[str, Any]) -> None:
    out: Path = clean["out"]
    table = pq.read_table(out / "flights.parquet").to_pylist()
    assert [r["key"] for r in table] == [f.key for f in flights(GRID)]  # grid order
    by_key = {r["key"]: r for r in clean["rows"]}
    for r in table:
        assert r["rmse_m"] == by_key[r["key"]]["rmse_m"]
        assert r["accuracy"] == by_key[r["key"]]["accuracy"]
    csv_lines = (out / "flights.csv").read_text().splitlines()
    assert csv_lines[0].split(",")[:3] == ["key", "controller", "sea_state"]
    assert len(csv_lines) == 1 + N_GRID
    md = (out / "summary.md").read_text()
    assert md.strip() in clean["stdout"]
    for title in ("paper preset, fixed encounter, scenario paper, sea level 5",
                  "realistic preset, head encounter, scenario paper, sea level 5",
                  "RMSE median 95 % CI m"):
        assert title in md
    assert "The paper's Table 7 ordering" not in md  # a level-7 section only (below)
    # The NDOAB median in the table is the median of its three rows.
    nd = sorted(r["rmse_m"] for r in clean["rows"]
                if r["controller"] == "ndoab" and r["preset"] == "paper")
    assert re.search(rf"\| NDOAB +\| 3 +\| 0 +\| {nd[1]:.4f} +\|", md)
    summary = json.loads((out / "summary.json").read_text())
    case = next(c for c in summary["cases"]
                if c["controller"] == "ndoab" and c["preset"] == "paper")
    assert case["rmse_m"]["median"] == nd[1] and case["rmse_m"]["ci_low"] is None  # n = 3
    for name in ("boxplot_rmse_paper_fixed_paper.png", "boxplot_rmse_realistic_head_paper.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


# ---- cross-test: a campaign flight is the single in-process flight -----------------------

def test_campaign_metrics_equal_a_direct_flight(clean: dict[str, Any]) -> None:
    for controller, preset, encounter, seed in (("ndoab", "paper", "fixed", 1),
                                                ("bs", "realistic", "head", 2)):
        row = next(r for r in clean["rows"] if (r["controller"], r["preset"], r["seed"])
                   == (controller, preset, seed))
        result = fly(FlightSpec(controller=controller, sea_level=5, preset=preset,
                                encounter=encounter, seed=seed,
                                scenario=PaperScenario(duration_s=30.0)))
        for key, value in result.metrics().items():
            if isinstance(value, float) and math.isnan(value):
                # the metrics after the descent (at 120 s) of a 30 s flight
                assert key in ("level_flight_rmse_m", "min_clearance_m",
                               "below_clearance_frac", "mean_surface_rmse_m",
                               "cmd_error_max_m", "cmd_error_over_10m_s") and math.isnan(
                                   row[key]), key
            elif key != "wall_time_s":
                assert row[key] == value, key
        assert row["measured_hs_m"] == float(4.0 * np.std(result.series["eta_m"]))


def test_stored_series_equal_a_direct_flight(tmp_path: Path) -> None:
    rc, _, err = _gcs(["campaign", "--controllers", "smc", "--sea-states", "6", "--seeds", "1",
                       "--conditions", "paper:head", "--duration", "30", "--series",
                       "--jobs", "1", "--no-report", "--out", str(tmp_path)])
    assert rc == 0, err
    (row,) = _rows(tmp_path)
    stored = np.load(tmp_path / "series" / f"{row['key']}.npz")
    direct = fly(FlightSpec(controller="smc", sea_level=6, encounter="head", seed=0,
                            scenario=PaperScenario(duration_s=30.0)))
    assert len(stored["h_m"]) == len(direct.series["h_m"]) == 3001
    assert np.max(np.abs(stored["h_m"] - direct.series["h_m"])) <= 1e-9
    assert np.array_equal(stored["h_d_m"], direct.series["h_d_m"])
    assert row["rmse_m"] == direct.metrics()["rmse_m"]


# ---- resume ------------------------------------------------------------------------------

def test_store_skips_a_torn_last_line_and_cuts_it_before_appending(tmp_path: Path) -> None:
    store = FlightStore(tmp_path)
    good = {"key": "a", "session": 1, "outcome": "completed"}
    (tmp_path / "flights.jsonl").write_text(json.dumps(good) + "\n" + '{"key": "b", "ses')
    assert list(store.rows()) == ["a"]
    store.open()
    store.append({"key": "c", "session": 2, "outcome": "completed"})
    store.close()
    lines = (tmp_path / "flights.jsonl").read_text().splitlines()
    assert [json.loads(s)["key"] for s in lines] == ["a", "c"]


def test_resume_after_kill_flies_only_what_is_missing(tmp_path: Path,
                                                      clean: dict[str, Any]) -> None:
    out = tmp_path / "killed"
    argv = [sys.executable, "-m", "gcs_tools", "campaign", *GRID_ARGS, "--jobs", "1",
            "--no-report", "--out", str(out)]
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)
    store = out / "flights.jsonl"
    # the kill waits on an event, not a poll: the second progress line, printed once the
    # second row is stored (one worker: it is flying the third, which takes seconds)
    guard = threading.Timer(120.0, os.killpg, (proc.pid, signal.SIGKILL))
    guard.start()
    try:
        assert proc.stderr is not None
        stored = 0
        for line in proc.stderr:
            stored += line.startswith("[")
            if stored >= 2:
                break
        os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its pool worker, no clean-up
    finally:
        guard.cancel()
        proc.wait(timeout=30)
        if proc.stderr is not None:
            proc.stderr.close()
    before = [json.loads(s) for s in store.read_bytes().split(b"\n")[:-1]]
    assert 2 <= len(before) < N_GRID, "the campaign finished before it could be killed"
    assert all(r["session"] == 1 for r in before)

    rc, _, err = _gcs(["campaign", *GRID_ARGS, "--jobs", "2", "--out", str(out)])
    assert rc == 0, err
    after = _rows(out)
    keys = [r["key"] for r in after]
    assert len(keys) == len(set(keys)) == N_GRID  # nothing flown twice
    assert after[:len(before)] == before  # the stored rows are untouched
    assert all(r["session"] == 2 for r in after[len(before):])
    log = (out / "campaign.log").read_text()
    assert f"session 2: {N_GRID - len(before)} to fly, {len(before)} already stored" in log
    # flights.jsonl is the record; the log is for people. A kill -9 can land between a row's
    # fsync and its log line, so session 1 may have logged one row fewer than it stored.
    logged_1 = len(re.findall(r" stored \S+ session 1 ", log))
    assert len(before) - 1 <= logged_1 <= len(before)
    assert len(re.findall(r" stored \S+ session 2 ", log)) == N_GRID - len(before)
    # The final set equals a clean run's.
    clean_rows = {r["key"]: _stable(r) for r in clean["rows"]}
    assert {r["key"]: _stable(r) for r in after} == clean_rows


# ---- failures ----------------------------------------------------------------------------

def test_a_failing_flight_is_recorded_and_the_others_complete(tmp_path: Path) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_text('[grid]\ncontrollers = ["ndoab"]\nsea_states = [5]\nseeds = 2\n\n'
                    '[[scenario]]\nname = "ok"\nduration_s = 30.0\n\n'
                    '[[scenario]]\nname = "fast"\nduration_s = 30.0\ncruise_speed_m_s = 40.0\n')
    rc, stdout, err = _gcs(["campaign", str(spec), "--jobs", "2", "--out",
                            str(tmp_path / "out")])
    assert rc == 0, err
    rows = _rows(tmp_path / "out")
    assert len(rows) == 4
    fast = [r for r in rows if r["scenario"] == "fast"]
    ok = [r for r in rows if r["scenario"] == "ok"]
    assert len(fast) == len(ok) == 2
    for r in fast:
        assert r["outcome"] == "error" and r["cruise_speed_m_s"] == 40.0
        assert r["error"].startswith("ValueError: cruise speed") and "34 m/s" in r["error"]
        assert r["rmse_m"] is None and r["accuracy"] is None
    for r in ok:
        assert r["outcome"] == "completed" and r["error"] is None and r["rmse_m"] > 0.0
    assert "## Flights that raised" in stdout and "ValueError: cruise speed" in stdout
    assert re.search(r"\| NDOAB +\| 4 +\| 2 \(error 2\) +\|", stdout) is None
    assert re.search(r"\| NDOAB +\| 2 +\| 2 \(error 2\) +\| - ", stdout)
    # A rerun does not fly the failed flights again (they are stored), unless asked.
    rc, _, err = _gcs(["campaign", str(spec), "--jobs", "1", "--no-report", "--out",
                       str(tmp_path / "out")])
    assert rc == 0 and "0 flown this session" in err
    rc, _, err = _gcs(["campaign", str(spec), "--jobs", "1", "--no-report", "--retry-errors",
                       "--out", str(tmp_path / "out")])
    assert rc == 0 and "2 flown this session (2 raised)" in err


def test_bad_spec_is_refused(tmp_path: Path) -> None:
    spec = tmp_path / "bad.toml"
    spec.write_text("[grid]\nsea_state = [5]\n")
    rc, _, err = _gcs(["campaign", str(spec), "--out", str(tmp_path / "o")])
    assert rc == 2 and "unknown [grid] keys ['sea_state']" in err


# ---- statistics --------------------------------------------------------------------------

def test_order_statistic_ci_of_the_median() -> None:
    assert median_ci_ranks(5) is None  # 2 * 0.5**5 = 0.0625 > 0.05: no 95 % interval
    assert median_ci_ranks(6) == (0, 5)
    assert median_ci_ranks(32) == (9, 22)  # the 10th and 23rd smallest
    for n in range(6, 80):
        ranks = median_ci_ranks(n)
        assert ranks is not None
        j, k = ranks
        assert k == n - 1 - j
        assert 1.0 - 2.0 * binom.cdf(j, n, 0.5) >= 0.95  # covers
        assert 1.0 - 2.0 * binom.cdf(j + 1, n, 0.5) < 0.95  # and is the narrowest such
    v = list(range(32, 0, -1)) + [None, math.inf]  # non-finite values are left out
    st = stats(v)
    assert st is not None
    assert st["n"] == 32 and st["median"] == 16.5 and (st["ci_low"], st["ci_high"]) == (10, 23)
    assert st["q1"] == 8.75 and st["q3"] == 24.25 and st["iqr"] == 15.5
    assert st["ci_coverage"] == pytest.approx(0.97994, abs=1e-5)
    assert stats([None, math.nan]) is None


def test_scipy_quantile_test_gives_the_same_median_ci() -> None:
    """The hand-written ranks give scipy.stats.quantile_test's interval (kept for the ranks and
    the exact coverage the summaries report)."""
    from scipy.stats import quantile_test

    rng = np.random.default_rng(0)
    for n in range(1, 81):
        v = np.sort(rng.normal(size=n))
        ci = quantile_test(v, q=float(np.median(v)), p=0.5).confidence_interval(0.95)
        ranks = median_ci_ranks(n)
        if ranks is None:
            assert not (np.isfinite(ci.low) and np.isfinite(ci.high)), n
        else:
            assert (ci.low, ci.high) == (v[ranks[0]], v[ranks[1]]), n


def test_progress_line_counts_rate_and_eta() -> None:
    line = progress_line(done=30, total=100, new_done=20, elapsed_s=10.0, last="k: completed")
    assert "30/100  30.0 %" in line and "7200 flights/h" in line
    assert "ETA 35s" in line and line.endswith("k: completed")
    assert "ETA ?" in progress_line(5, 100, 0, 0.0)


# ---- Dask (kept last: its threads outlive the cluster, and the pool above forks) ---------

def test_dask_scheduler_gives_the_same_rows_as_the_local_pool(tmp_path: Path,
                                                              clean: dict[str, Any]) -> None:
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp",
                      host="127.0.0.1", dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        rc, _, err = _gcs(["campaign", *GRID_ARGS, "--dask", cluster.scheduler_address,
                           "--no-report", "--out", str(tmp_path)])
    assert rc == 0, err
    assert "on dask tcp://" in err
    rows = {r["key"]: _stable(r) for r in _rows(tmp_path)}
    assert rows == {r["key"]: _stable(r) for r in clean["rows"]}


def test_dask_local_cluster_cli(tmp_path: Path, clean: dict[str, Any]) -> None:
    rc, _, err = _gcs(["campaign", "--controllers", "bs", "--sea-states", "5", "--seeds", "1",
                       "--conditions", "realistic:head", "--duration", "30", "--dask", "local",
                       "--jobs", "1", "--no-report", "--out", str(tmp_path)])
    assert rc == 0, err
    (row,) = _rows(tmp_path)
    assert _stable(row) == next(_stable(r) for r in clean["rows"] if r["key"] == row["key"])
    assert row["worker"].split(":")[1] != str(os.getpid())  # flown in a worker process


def test_the_table7_ordering_section_is_written_at_level_7() -> None:
    from gcs_tools.experiments.campaign import summarise
    from gcs_tools.experiments.campaign_report import summary_markdown
    from tests.test_campaign_sea import ROWS

    rows = [dict(r, preset="paper", encounter="fixed", key=f"k{i}", error=None,
                 wall_time_s=1.0, session=1, height_mode="follow")
            for i, r in enumerate(ROWS)]
    md = summary_markdown("gcs campaign", GRID, rows, summarise(rows), [])
    assert "## The paper's Table 7 ordering" in md and "Paper (sea level 7, RMSE m)" in md
