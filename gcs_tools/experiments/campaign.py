"""``gcs campaign``: fly a grid (sea level x preset x encounter x controller x seed x scenario)
in parallel on one executor interface (a local process pool or a Dask cluster), store every
finished flight at once (resumable), and summarise per controller and condition.

Every flight is :func:`gcs_tools.flight.fly`, flown by the grid runner
(:mod:`gcs_tools.experiments.grid`, the same as ``gcs reproduce``'s); nothing here computes
physics or control. The grid is :mod:`~gcs_tools.experiments.campaign_spec`, the statistics
:mod:`~gcs_tools.experiments.stats`, the markdown :mod:`~gcs_tools.experiments.campaign_report`;
:func:`fly_all`, :func:`report` and :func:`run` own the files, the workers and the terminal.

Files in the output folder:

- ``flights.jsonl``: the store, one JSON object per finished flight, appended and flushed as it
  finishes; a rerun skips the keys already there (``session`` says which run flew a row).
- ``campaign.log``: one line per session start and end and per flight stored (for people;
  ``flights.jsonl`` is the record: a kill -9 can cut the log's last line, never a stored row).
- ``flights.parquet`` (pyarrow) and ``flights.csv``: the rows of this grid, in grid order.
- ``summary.md``, ``summary.json``: per controller x condition, the median, interquartile range
  and the distribution-free 95 % confidence interval of the median (order statistics).
- ``boxplot_rmse_*.png``: RMSE box plots per preset/encounter/scenario.
- ``series/KEY.npz`` with ``--series``: time series of every flight.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from gcs_tools.experiments.campaign_report import summary_markdown
from gcs_tools.experiments.campaign_spec import CampaignFlight, CampaignSpec, flights, height_mode
from gcs_tools.experiments.grid import (
    METRIC_KEYS,
    ExecutorFactory,
    GridFlight,
    GridResult,
    fly_grid,
)
from gcs_tools.experiments.stats import summarise as summarise_by
from gcs_tools.experiments.store import FlightStore
from gcs_tools.flight import SEA_METRIC_KEYS, FlightSpec, Series
from gcs_tools.jsonio import json_default
from gcs_tools.terminal import StatusLine, fmt_duration
from seaskim.airframe import AirframeParams
from seaskim.outcomes import Outcome
from sitl_plant.honest import heading_for

Row = dict[str, Any]

PLANT_ROW_KEYS: tuple[str, ...] = (
    "radar_beam_deg", "radar_latency_s", "radar_noise_m", "radar_rate_noise_m_s", "radar_bias_m",
    "radar_dropout", "ins_noise_m", "ins_vz_noise_m_s", "ins_bias_drift_m_sqrt_s",
    "wave_cutoff_fp", "n_wave_components", "wind_u19_5_m_s", "turbulence", "servo_rate_deg_s",
    "thrust_tau_s", "thrust_max_n", "dispersion", "wave_spread_s", "heading_deg",
)
"""The plant options a flight was flown with (the radar beam as flown: the preset's when the
spec left it open)."""

SERIES_SIGNALS: tuple[str, ...] = (
    "t_s", "h_m", "h_d_m", "eta_m", "d_m_s2", "d_hat_m_s2", "thrust_n", "elevator_rad",
)
"""Signals kept per flight with ``--series``."""

ROW_KEYS: tuple[str, ...] = (
    "key", "controller", "sea_state", "preset", "encounter", "seed", "scenario", "height_mode",
    "duration_s", "initial_h_m", "final_h_m", "cruise_s", "descent_s", "cruise_speed_m_s",
    "physics_rate_hz", "sensor_rate_hz", *PLANT_ROW_KEYS, "faults", "params", *METRIC_KEYS,
    "error",
    "session", "worker",
)
"""Columns of the results table, in order."""

CASE_KEYS: tuple[str, ...] = ("preset", "encounter", "scenario", "sea_state", "controller",
                              "height_mode")
"""A campaign's cases: controller (and height mode) x condition."""


def spec_row(flight: CampaignFlight) -> Row:
    """The columns that say what was flown."""
    s, p = flight.spec, flight.spec.scenario
    return {"key": flight.key, "controller": s.controller, "height_mode": height_mode(s),
            "sea_state": s.sea_level,
            "preset": s.preset, "encounter": s.encounter, "seed": s.seed,
            "scenario": flight.scenario, "duration_s": p.duration_s, "initial_h_m": p.initial_h_m,
            "final_h_m": p.final_h_m, "cruise_s": p.cruise_s, "descent_s": p.descent_s,
            "cruise_speed_m_s": s.cruise_speed_m_s, "physics_rate_hz": s.physics_rate_hz,
            "sensor_rate_hz": s.sensor_rate_hz, "radar_beam_deg": s.beam_deg,
            "radar_latency_s": s.altimeter.latency_s, "radar_noise_m": s.altimeter.noise_std_m,
            "radar_rate_noise_m_s": s.altimeter.rate_noise_std_m_s,
            "radar_bias_m": s.altimeter.bias_m, "radar_dropout": s.altimeter.dropout_prob,
            "ins_noise_m": s.ins.h_noise_std_m, "ins_vz_noise_m_s": s.ins.vz_noise_std_m_s,
            "ins_bias_drift_m_sqrt_s": s.ins.h_bias_drift_m_sqrt_s,
            "wave_cutoff_fp": s.wave_cutoff_fp, "n_wave_components": s.n_wave_components,
            **_honest_row(s), "faults": " ".join(f.text() for f in s.faults),
            "params": " ".join(f"{k}={v:g}" for k, v in s.params if k != "HGT_MODE")}


def _honest_row(spec: FlightSpec) -> Row:
    """The honest plant a flight flew, as resolved (its thrust limit: the airframe's if None;
    its heading: the encounter's)."""
    hp = spec.honest_plant()
    t_max = AirframeParams().thrust_max_n if hp.thrust_max_n is None else hp.thrust_max_n
    return {"wind_u19_5_m_s": hp.wind_u19_5_m_s, "turbulence": hp.turbulence,
            "servo_rate_deg_s": hp.servo_rate_deg_s, "thrust_tau_s": hp.thrust_tau_s,
            "thrust_max_n": t_max, "dispersion": hp.dispersion,
            "wave_spread_s": hp.wave_spread_s,
            "heading_deg": heading_for(spec.encounter, hp.heading_deg)}


def summarise(rows: Sequence[Row]) -> list[dict[str, Any]]:
    """Per controller x condition: counts, outcomes and statistics over completed flights
    (rows stored before height modes existed were flown in follow mode)."""
    return summarise_by([r if "height_mode" in r else {**r, "height_mode": "follow"}
                         for r in rows], CASE_KEYS)


def progress_line(done: int, total: int, new_done: int, elapsed_s: float,
                  last: str = "") -> str:
    """`[done/total] pct | rate flights/h | elapsed | ETA | last` (rate from this session)."""
    rate_per_s = new_done / elapsed_s if elapsed_s > 0 and new_done else 0.0
    eta = (total - done) / rate_per_s if rate_per_s > 0 else math.inf
    width = 24
    fill = int(width * done / total) if total else width
    bar = "#" * fill + "." * (width - fill)
    return (f"[{bar}] {done}/{total} {100.0 * done / max(total, 1):5.1f} % | "
            f"{3600.0 * rate_per_s:7.0f} flights/h | elapsed {fmt_duration(elapsed_s)} | "
            f"ETA {fmt_duration(eta)}" + (f" | {last}" if last else ""))


class Progress:
    """A campaign's progress line per stored flight (:class:`gcs_tools.terminal.StatusLine`)."""

    def __init__(self, total: int, done: int, stream: TextIO | None = None) -> None:
        self.total, self.done, self.new = total, done, 0
        self.status = StatusLine(stream)
        self.t0 = time.perf_counter()

    def step(self, last: str) -> None:
        self.done += 1
        self.new += 1
        self.status.show(progress_line(self.done, self.total, self.new,
                                       time.perf_counter() - self.t0, last))

    def close(self) -> None:
        self.status.close()


@dataclass
class CampaignRun:
    """What :func:`fly_all` did in this session."""

    flown: int = 0
    skipped: int = 0
    errors: int = 0
    lost: list[str] = field(default_factory=list)
    """Keys whose worker failed (not the flight): not stored, flown again on a rerun."""
    elapsed_s: float = 0.0


def _write_series(folder: Path, key: str, series: Series) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    tmp = folder / f"{key}.tmp.npz"
    np.savez(tmp, **series)  # type: ignore[arg-type]
    tmp.replace(folder / f"{key}.npz")


def fly_all(spec: CampaignSpec, out: Path, executor: ExecutorFactory,
            series_every: int = 0, retry_errors: bool = False,
            stream: TextIO | None = None, revision: str = "unknown") -> CampaignRun:
    """Fly the flights of ``spec`` not yet stored in ``out``, storing each as it finishes."""
    store = FlightStore(out)
    todo_all = flights(spec)
    stored = store.rows()
    done_keys = {k for k, r in stored.items() if not (retry_errors and r.get("error"))}
    todo = [f for f in todo_all if f.key not in done_keys]
    run = CampaignRun(skipped=len(todo_all) - len(todo))
    session = store.sessions() + 1
    store.open()
    store.log(f"start {time.strftime('%Y-%m-%dT%H:%M:%S')} session {session}: "
              f"{len(todo)} to fly, {run.skipped} already stored, pid {os.getpid()}, "
              f"code {revision}")
    progress = Progress(len(todo_all), run.skipped, stream)

    def stored_one(flight: GridFlight, result: GridResult) -> None:
        key = flight.row["key"]
        row = result.row | {"session": session, "code_revision": revision}
        if result.series is not None:
            _write_series(out / "series", key, result.series)
        store.append(row)
        run.flown += 1
        run.errors += row["outcome"] == Outcome.ERROR
        progress.step(f"{key}: {row['outcome']}")

    def lost_one(flight: GridFlight, exc: BaseException) -> None:
        key = flight.row["key"]
        run.lost.append(key)
        store.log(f"lost {key}: {type(exc).__name__}: {exc}")
        progress.step(f"{key}: worker failed ({exc})")

    tasks = [GridFlight(f.spec, spec_row(f), SERIES_SIGNALS, series_every) for f in todo]
    try:
        run.elapsed_s = fly_grid(tasks, executor, stored_one, lost_one).elapsed_s
    finally:
        progress.close()
        store.log(f"end session {session}: {run.flown} flown, {len(run.lost)} lost, "
                  f"{run.elapsed_s:.1f} s")
        store.close()
    return run


def grid_rows(spec: CampaignSpec, out: Path) -> list[Row]:
    """The stored rows of ``spec``'s flights, in grid order (missing flights left out)."""
    stored = FlightStore(out).rows()
    return [stored[f.key] for f in flights(spec) if f.key in stored]


def write_table(rows: Sequence[Row], out: Path) -> list[Path]:
    """flights.csv and, with pyarrow, flights.parquet (columns :data:`ROW_KEYS`)."""
    import csv

    written = []
    csv_path = out / "flights.csv"
    with csv_path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(ROW_KEYS), extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in ROW_KEYS})
    written.append(csv_path)
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return written
    types = {"accuracy": pa.float64(), "rmse_m": pa.float64(), "max_error_m": pa.float64(),
             "thrust_saturated_frac": pa.float64(), "elevator_saturated_frac": pa.float64(),
             "sim_time_s": pa.float64(), "wall_time_s": pa.float64(),
             "measured_hs_m": pa.float64(), "diverged": pa.bool_(), "steps": pa.int64(),
             "sea_state": pa.int64(), "seed": pa.int64(), "session": pa.int64(),
             "duration_s": pa.float64(), "initial_h_m": pa.float64(),
             "final_h_m": pa.float64(), "cruise_s": pa.float64(), "descent_s": pa.float64(),
             "cruise_speed_m_s": pa.float64(), "physics_rate_hz": pa.float64(),
             "sensor_rate_hz": pa.float64(), "n_wave_components": pa.int64(),
             "turbulence": pa.string(), "failsafe_events": pa.int64(),
             "failsafe_first_s": pa.float64(), "failsafe_kinds": pa.string(),
             "radar_rejected": pa.int64(), "radar_rejected_first_s": pa.float64(),
             "cmd_error_max_m": pa.float64(), "cmd_error_over_10m_s": pa.float64()}
    types |= {k: pa.float64() for k in (*PLANT_ROW_KEYS, *SEA_METRIC_KEYS)
              if k not in types}
    schema = pa.schema([(k, types.get(k, pa.string())) for k in ROW_KEYS])
    table = pa.Table.from_pylist([{k: r.get(k) for k in ROW_KEYS} for r in rows],
                                 schema=schema)
    pq_path = out / "flights.parquet"
    pq.write_table(table, pq_path)
    written.append(pq_path)
    return written


def report(spec: CampaignSpec, out: Path, command: str, revision: str = "unknown",
           elapsed_s: float | None = None) -> tuple[list[Row], list[dict[str, Any]], str]:
    """Write the table, the box plots, summary.md and summary.json from the store."""
    rows = grid_rows(spec, out)
    cases = summarise(rows)
    written = write_table(rows, out) if rows else []
    figures = _boxplots(rows, spec, out) if rows else []
    md = summary_markdown(command, spec, rows, cases, [p.name for p in figures], revision,
                          elapsed_s)
    (out / "summary.md").write_text(md)
    doc = {"command": command, "code_revision": revision, "n_flights": spec.n_flights,
           "n_stored": len(rows), "ci": "order-statistic (sign test) 95 % CI of the median",
           "stats_over": "completed flights", "cases": cases,
           "files": [p.name for p in written + figures]}
    (out / "summary.json").write_text(json.dumps(doc, indent=1, default=json_default) + "\n")
    return rows, cases, md


def _boxplots(rows: Sequence[Row], spec: CampaignSpec, out: Path) -> list[Path]:
    from gcs_tools.figures.boxplots import draw_boxplots  # matplotlib only when drawing

    return draw_boxplots(rows, spec.scenarios, spec.conditions, spec.sea_levels,
                         spec.controllers, out, spec.height_modes)
