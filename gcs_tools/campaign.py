"""`gcs campaign`: fly a grid (sea level x preset x encounter x controller x seed x scenario)
in parallel on one executor interface (a local process pool or a Dask cluster), store every
finished flight at once (resumable), and summarise per controller and condition.

Every flight is :func:`gcs_tools.flight.fly`; nothing here computes physics or control. The
computation (the grid, a flight's row, statistics, the order-statistic confidence interval of
the median, the markdown) is plain functions; :class:`FlightStore`, :func:`make_executor`,
:func:`fly_all` and :func:`run` own the files, the workers and the terminal.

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

import argparse
import contextlib
import hashlib
import json
import math
import multiprocessing
import os
import shlex
import socket
import sys
import time
import tomllib
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, TextIO, cast

import numpy as np
from numpy.typing import NDArray

from autopilot.params import CONTROLLERS
from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec, fly
from gcs_tools.reproduce import (
    CONTROLLER_NAMES,
    PAPER_TABLE7_FAILED,
    PAPER_TABLE7_LEVEL,
    PAPER_TABLE7_RMSE_M,
    code_revision,
    measured_hs_m,
)
from sitl_plant.waves import ENCOUNTERS, PRESETS, Encounter, Preset

Series = dict[str, NDArray[np.float64]]
Row = dict[str, Any]

STORE_NAME = "flights.jsonl"
LOG_NAME = "campaign.log"

SERIES_SIGNALS: tuple[str, ...] = (
    "t_s", "h_m", "h_d_m", "eta_m", "d_m_s2", "d_hat_m_s2", "thrust_n", "elevator_rad",
)
"""Signals kept per flight with ``--series``."""

METRIC_KEYS: tuple[str, ...] = (
    "accuracy", "rmse_m", "max_error_m", "thrust_saturated_frac", "elevator_saturated_frac",
    "sim_time_s", "diverged", "outcome", "wall_time_s", "steps", "measured_hs_m",
)
"""What a flight adds to its row (FlightResult.metrics plus the measured Hs)."""

ROW_KEYS: tuple[str, ...] = (
    "key", "controller", "sea_state", "preset", "encounter", "seed", "scenario", "duration_s",
    "initial_h_m", "final_h_m", "cruise_s", "descent_s", "cruise_speed_m_s", "physics_rate_hz",
    "sensor_rate_hz", *METRIC_KEYS, "error", "session", "worker",
)
"""Columns of the results table, in order."""

STAT_KEYS: tuple[str, ...] = (
    "rmse_m", "accuracy", "max_error_m", "thrust_saturated_frac", "elevator_saturated_frac",
    "measured_hs_m",
)
"""Per-flight numbers summarised per controller x condition."""

CI_LEVEL = 0.95


# ---- the grid ----------------------------------------------------------------------------

@dataclass(frozen=True)
class Scenario:
    """One scenario of the grid: the height profile and the flight's rates and speed."""

    name: str = "paper"
    profile: PaperScenario = field(default_factory=PaperScenario)
    cruise_speed_m_s: float = 25.0
    physics_rate_hz: float = 100.0
    sensor_rate_hz: float = 100.0


@dataclass(frozen=True)
class CampaignSpec:
    """The grid: every combination of its axes is one flight."""

    controllers: tuple[str, ...] = CONTROLLERS
    sea_levels: tuple[int, ...] = (7, 5, 4)
    conditions: tuple[tuple[Preset, Encounter], ...] = (("paper", "fixed"),)
    seeds: tuple[int, ...] = tuple(range(8))
    scenarios: tuple[Scenario, ...] = (Scenario(),)

    def __post_init__(self) -> None:
        for c in self.controllers:
            if c not in CONTROLLERS:
                raise ValueError(f"controller must be one of {CONTROLLERS}, got {c!r}")
        for level in self.sea_levels:
            if isinstance(level, bool) or not isinstance(level, int) or not 1 <= level <= 8:
                raise ValueError(f"sea level must be an integer 1-8, got {level!r}")
        for preset, encounter in self.conditions:
            if preset not in PRESETS:
                raise ValueError(f"preset must be one of {PRESETS}, got {preset!r}")
            if encounter not in ENCOUNTERS:
                raise ValueError(f"encounter must be one of {ENCOUNTERS}, got {encounter!r}")
        names = [s.name for s in self.scenarios]
        if len(set(names)) != len(names):
            raise ValueError(f"scenario names must be unique, got {names}")
        for axis in ("controllers", "sea_levels", "conditions", "seeds", "scenarios"):
            values = getattr(self, axis)
            if not values:
                raise ValueError(f"the grid needs at least one of {axis}")
            if len(set(values)) != len(values):
                raise ValueError(f"{axis} has duplicates: {values}")

    @property
    def n_flights(self) -> int:
        return (len(self.controllers) * len(self.sea_levels) * len(self.conditions)
                * len(self.seeds) * len(self.scenarios))


@dataclass(frozen=True)
class CampaignFlight:
    """One flight of a campaign: its key, its scenario's name and what fly() gets."""

    key: str
    scenario: str
    spec: FlightSpec


def flight_key(spec: FlightSpec, scenario: str) -> str:
    """Readable, unique key: FlightSpec.key(), the scenario name and a digest of the spec.

    The digest (of the frozen spec's repr: every field, floats exactly) makes a changed
    duration or speed a different flight even under the same scenario name.
    """
    digest = hashlib.sha1(repr(spec).encode()).hexdigest()[:10]
    return f"{spec.key()}-{scenario}-{digest}"


def flights(spec: CampaignSpec) -> list[CampaignFlight]:
    """Every flight of ``spec``; seeds outermost so that a partial campaign covers every cell."""
    out = []
    for seed in spec.seeds:
        for sc in spec.scenarios:
            for preset, encounter in spec.conditions:
                for level in spec.sea_levels:
                    for controller in spec.controllers:
                        fs = FlightSpec(controller=controller, sea_level=level, preset=preset,
                                        encounter=encounter, seed=seed, scenario=sc.profile,
                                        cruise_speed_m_s=sc.cruise_speed_m_s,
                                        physics_rate_hz=sc.physics_rate_hz,
                                        sensor_rate_hz=sc.sensor_rate_hz)
                        out.append(CampaignFlight(flight_key(fs, sc.name), sc.name, fs))
    return out


_SCENARIO_FIELDS = {f.name for f in fields(PaperScenario)}
_FLIGHT_FIELDS = {"cruise_speed_m_s", "physics_rate_hz", "sensor_rate_hz"}
_GRID_FIELDS = {"controllers", "sea_states", "presets", "encounters", "conditions", "seeds"}


def _seeds(value: Any) -> tuple[int, ...]:
    """An int N means seeds 0..N-1; a list means those seeds."""
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise ValueError(f"seeds must be >= 1, got {value}")
        return tuple(range(value))
    return tuple(int(s) for s in value)


def _scenario(table: Mapping[str, Any], default_name: str) -> Scenario:
    unknown = set(table) - _SCENARIO_FIELDS - _FLIGHT_FIELDS - {"name"}
    if unknown:
        raise ValueError(f"unknown scenario keys {sorted(unknown)}; known: "
                         f"{sorted(_SCENARIO_FIELDS | _FLIGHT_FIELDS | {'name'})}")
    profile = PaperScenario(**{k: float(v) for k, v in table.items() if k in _SCENARIO_FIELDS})
    flight = {k: float(v) for k, v in table.items() if k in _FLIGHT_FIELDS}
    return Scenario(name=str(table.get("name", default_name)), profile=profile, **flight)


def spec_from_mapping(doc: Mapping[str, Any]) -> CampaignSpec:
    """A campaign spec from a parsed TOML document (see docs/campaign.md for the format).

    ``[grid]``: controllers, sea_states, seeds (N or a list), and either presets x encounters
    (every combination) or conditions = [{preset=..., encounter=...}, ...]. ``[[scenario]]``
    (zero or more): name, PaperScenario's fields (duration_s, initial_h_m, final_h_m,
    cruise_s, descent_s) and cruise_speed_m_s, physics_rate_hz, sensor_rate_hz.
    """
    unknown = set(doc) - {"grid", "scenario"}
    if unknown:
        raise ValueError(f"unknown top-level keys {sorted(unknown)}; known: grid, scenario")
    grid = dict(doc.get("grid", {}))
    bad = set(grid) - _GRID_FIELDS
    if bad:
        raise ValueError(f"unknown [grid] keys {sorted(bad)}; known: {sorted(_GRID_FIELDS)}")
    kw: dict[str, Any] = {}
    if "controllers" in grid:
        kw["controllers"] = tuple(str(c) for c in grid["controllers"])
    if "sea_states" in grid:
        kw["sea_levels"] = tuple(grid["sea_states"])
    if "seeds" in grid:
        kw["seeds"] = _seeds(grid["seeds"])
    if "conditions" in grid:
        if "presets" in grid or "encounters" in grid:
            raise ValueError("give either conditions or presets/encounters, not both")
        kw["conditions"] = tuple((c["preset"], c["encounter"]) for c in grid["conditions"])
    elif "presets" in grid or "encounters" in grid:
        kw["conditions"] = tuple((p, e) for p in grid.get("presets", ["paper"])
                                 for e in grid.get("encounters", ["fixed"]))
    scen = doc.get("scenario", [])
    if isinstance(scen, Mapping):
        scen = [scen]
    if scen:
        kw["scenarios"] = tuple(_scenario(t, "paper" if i == 0 else f"scenario{i}")
                                for i, t in enumerate(scen))
    return CampaignSpec(**kw)


def spec_to_toml(spec: CampaignSpec) -> str:
    """The TOML text of ``spec`` (read back by :func:`spec_from_mapping`)."""
    def lst(xs: Iterable[Any]) -> str:
        return "[" + ", ".join(json.dumps(x) for x in xs) + "]"
    lines = ["[grid]", f"controllers = {lst(spec.controllers)}",
             f"sea_states = {lst(spec.sea_levels)}", f"seeds = {lst(spec.seeds)}",
             "conditions = [" + ", ".join(f'{{preset = "{p}", encounter = "{e}"}}'
                                          for p, e in spec.conditions) + "]"]
    for sc in spec.scenarios:
        lines += ["", "[[scenario]]", f'name = "{sc.name}"']
        lines += [f"{f.name} = {getattr(sc.profile, f.name)!r}" for f in fields(PaperScenario)]
        lines += [f"{k} = {getattr(sc, k)!r}" for k in sorted(_FLIGHT_FIELDS)]
    return "\n".join(lines) + "\n"


# ---- one flight (runs in a worker) -------------------------------------------------------

@dataclass(frozen=True)
class FlightOutcome:
    """What a worker sends back: the row and, if asked, the series."""

    row: Row
    series: Series | None


def spec_row(flight: CampaignFlight) -> Row:
    """The columns that say what was flown."""
    s, p = flight.spec, flight.spec.scenario
    return {"key": flight.key, "controller": s.controller, "sea_state": s.sea_level,
            "preset": s.preset, "encounter": s.encounter, "seed": s.seed,
            "scenario": flight.scenario, "duration_s": p.duration_s, "initial_h_m": p.initial_h_m,
            "final_h_m": p.final_h_m, "cruise_s": p.cruise_s, "descent_s": p.descent_s,
            "cruise_speed_m_s": s.cruise_speed_m_s, "physics_rate_hz": s.physics_rate_hz,
            "sensor_rate_hz": s.sensor_rate_hz}


def fly_flight(flight: CampaignFlight, series_every: int = 0) -> FlightOutcome:
    """Fly one campaign flight with :func:`fly`; an exception becomes the row's ``error``.

    ``series_every`` > 0 sends back every n-th frame of :data:`SERIES_SIGNALS`.
    """
    t0 = time.perf_counter()
    row = spec_row(flight) | {"worker": f"{socket.gethostname()}:{os.getpid()}"}
    try:
        result = fly(flight.spec)
    except Exception as exc:  # recorded, so that one bad spec does not stop a campaign
        row |= {k: None for k in METRIC_KEYS} | {
            "outcome": "error", "wall_time_s": time.perf_counter() - t0,
            "error": f"{type(exc).__name__}: {exc}"}
        return FlightOutcome(row, None)
    row |= result.metrics() | {"measured_hs_m": measured_hs_m(result.series["eta_m"]),
                               "error": None}
    series = ({k: result.series[k][::series_every].copy() for k in SERIES_SIGNALS}
              if series_every > 0 else None)
    return FlightOutcome(row, series)


# ---- statistics and the summary ----------------------------------------------------------

def median_ci_ranks(n: int, level: float = CI_LEVEL) -> tuple[int, int] | None:
    """0-based ranks (j, k) of the distribution-free CI of the median: [x_(j), x_(k)].

    The sorted sample's j-th and k-th values bracket the true median with probability
    1 - 2 P(B <= j), B ~ Binomial(n, 1/2) (the order-statistic / sign-test interval); j is the
    largest rank with coverage >= ``level``, k = n - 1 - j. None if n is too small (n < 6 for
    95 %).
    """
    from scipy.stats import binom  # here: workers need not import scipy.stats

    if n < 1:
        return None
    alpha = 1.0 - level
    j = int(binom.ppf(alpha / 2.0, n, 0.5))  # smallest j with P(B <= j) >= alpha/2
    while j >= 0 and binom.cdf(j, n, 0.5) > alpha / 2.0:
        j -= 1
    # Now P(B <= j) <= alpha/2, so P(x_(j) <= m <= x_(n-1-j)) >= 1 - alpha (0-based ranks).
    if j < 0:
        return None
    return j, n - 1 - j


def median_ci_coverage(n: int, ranks: tuple[int, int]) -> float:
    """Exact coverage of [x_(j), x_(n-1-j)] for the median of a continuous distribution."""
    from scipy.stats import binom

    return float(1.0 - 2.0 * binom.cdf(ranks[0], n, 0.5))


def stats(values: Iterable[float | None]) -> dict[str, Any] | None:
    """n, median, quartiles (numpy linear), min, max and the 95 % CI of the median."""
    v = np.sort(np.array([x for x in values if x is not None and math.isfinite(x)],
                         dtype=float))
    if not len(v):
        return None
    q1, med, q3 = np.percentile(v, [25.0, 50.0, 75.0])
    out: dict[str, Any] = {"n": len(v), "median": float(med), "q1": float(q1),
                           "q3": float(q3), "iqr": float(q3 - q1), "min": float(v[0]),
                           "max": float(v[-1]), "ci_low": None, "ci_high": None,
                           "ci_coverage": None}
    ranks = median_ci_ranks(len(v))
    if ranks is not None:
        out |= {"ci_low": float(v[ranks[0]]), "ci_high": float(v[ranks[1]]),
                "ci_coverage": median_ci_coverage(len(v), ranks)}
    return out


Condition = tuple[str, str, str, int]
"""(preset, encounter, scenario, sea level)."""


def condition_of(row: Row) -> Condition:
    return (row["preset"], row["encounter"], row["scenario"], row["sea_state"])


def summarise(rows: Sequence[Row]) -> list[dict[str, Any]]:
    """Per controller x condition: counts, outcomes and :func:`stats` over completed flights."""
    groups: dict[tuple[Condition, str], list[Row]] = {}
    for r in rows:
        groups.setdefault((condition_of(r), r["controller"]), []).append(r)
    cases = []
    for (cond, controller), rs in groups.items():
        outcomes: dict[str, int] = {}
        for r in rs:
            outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
        done = [r for r in rs if r["outcome"] == "completed"]
        cases.append({"preset": cond[0], "encounter": cond[1], "scenario": cond[2],
                      "sea_state": cond[3], "controller": controller, "n": len(rs),
                      "n_completed": len(done), "outcomes": outcomes,
                      "errors": sorted({r["error"] for r in rs if r.get("error")})}
                     | {k: stats(r[k] for r in done) for k in STAT_KEYS})
    return cases


def _num(x: float | None, digits: int = 4) -> str:
    if x is None or not math.isfinite(x):
        return "-"
    if x != 0.0 and (abs(x) >= 1e4 or abs(x) < 10.0 ** -digits):
        return f"{x:.{max(digits - 1, 1)}e}"
    return f"{x:.{digits}f}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    widths = [max(len(header[i]), *(len(r[i]) for r in rows)) if rows else len(header[i])
              for i in range(len(header))]

    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"
    return [line(header), "|" + "|".join("-" * (w + 2) for w in widths) + "|",
            *(line(r) for r in rows)]


def _name(controller: str) -> str:
    return CONTROLLER_NAMES.get(controller, controller)


def _cell(st: dict[str, Any] | None, key: str, digits: int = 4, scale: float = 1.0) -> str:
    if st is None:
        return "-"
    x = st[key]
    return "-" if x is None else _num(scale * x, digits)


def _interval(st: dict[str, Any] | None, lo: str, hi: str, digits: int = 4,
              scale: float = 1.0) -> str:
    if st is None or st[lo] is None:
        return "-"
    return f"{_num(scale * st[lo], digits)} - {_num(scale * st[hi], digits)}"


def _failed(case: dict[str, Any]) -> str:
    bad = {k: v for k, v in sorted(case["outcomes"].items()) if k != "completed"}
    if not bad:
        return "0"
    return f"{case['n'] - case['n_completed']} (" + ", ".join(
        f"{k} {v}" for k, v in bad.items()) + ")"


def condition_table(cases: Sequence[dict[str, Any]], controllers: Sequence[str]) -> list[str]:
    """One condition's rows: RMSE median, IQR, 95 % CI; accuracy, max error, saturation."""
    order = {c: i for i, c in enumerate(controllers)}
    rows = []
    for c in sorted(cases, key=lambda c: order.get(c["controller"], len(order))):
        r, a = c["rmse_m"], c["accuracy"]
        rows.append([_name(c["controller"]), str(c["n"]), _failed(c), _cell(r, "median"),
                     _interval(r, "q1", "q3"), _interval(r, "ci_low", "ci_high"),
                     _cell(a, "median", 2, 100.0), _interval(a, "q1", "q3", 2, 100.0),
                     _cell(c["max_error_m"], "median"),
                     _cell(c["thrust_saturated_frac"], "median", 2, 100.0),
                     _cell(c["elevator_saturated_frac"], "median", 2, 100.0),
                     _cell(c["measured_hs_m"], "median", 2)])
    return _table(["controller", "n", "failed", "RMSE median m", "RMSE IQR m",
                   "RMSE median 95 % CI m", "accuracy median %", "accuracy IQR %",
                   "max err median m", "thrust sat. %", "elev. sat. %", "Hs median m"], rows)


def ranking(cases: Sequence[dict[str, Any]]) -> str:
    """Controllers by median RMSE, smallest first; '<' where the 95 % CIs do not overlap.

    '~' marks neighbours whose CIs overlap (the data do not separate them); controllers with
    no completed flight are listed last as failed.
    """
    ok = sorted((c for c in cases if c["rmse_m"] is not None),
                key=lambda c: c["rmse_m"]["median"])
    parts: list[str] = []
    for i, c in enumerate(ok):
        if i:
            prev = ok[i - 1]["rmse_m"]
            cur = c["rmse_m"]
            sep = (" < " if prev["ci_high"] is not None and cur["ci_low"] is not None
                   and prev["ci_high"] < cur["ci_low"] else " ~ ")
            parts.append(sep)
        failed = c["n"] - c["n_completed"]
        parts.append(f"{_name(c['controller'])} {_num(c['rmse_m']['median'], 4)}"
                     + (f" ({failed}/{c['n']} failed)" if failed else ""))
    dead = [f"{_name(c['controller'])} (all {c['n']} failed)" for c in cases
            if c["rmse_m"] is None]
    return "".join(parts) + ("; " + ", ".join(dead) if dead else "")


def paper_table7_order() -> str:
    """The paper's Table 7 ordering at sea level 7 (RMSE, m)."""
    items = sorted(PAPER_TABLE7_RMSE_M.items(), key=lambda kv: kv[1])
    return " < ".join(f"{_name(c)} {v:g}" + (" (failed)" if c in PAPER_TABLE7_FAILED else "")
                      for c, v in items)


def _rank_value(case: dict[str, Any]) -> float:
    """Median RMSE, or inf when more than half of the flights failed."""
    st = case["rmse_m"]
    if st is None or case["n_completed"] < case["n"] / 2:
        return math.inf
    return float(st["median"])


def table7_comparison(cases: Sequence[dict[str, Any]]) -> list[str]:
    """Per (preset, encounter, scenario) at level 7: does our median-RMSE order match?"""
    out = []
    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for c in cases:
        if c["sea_state"] == PAPER_TABLE7_LEVEL and c["controller"] in PAPER_TABLE7_RMSE_M:
            groups.setdefault((c["preset"], c["encounter"], c["scenario"]), []).append(c)
    paper = [c for c, _ in sorted(PAPER_TABLE7_RMSE_M.items(), key=lambda kv: kv[1])]
    for (preset, encounter, scenario), cs in sorted(groups.items()):
        by = {c["controller"]: c for c in cs}
        present = [c for c in paper if c in by]

        value = {c: _rank_value(by[c]) for c in present}
        ours = sorted(present, key=value.__getitem__)
        pairs = [(a, b) for i, a in enumerate(present) for b in present[i + 1:]]
        agree = sum(value[a] < value[b] for a, b in pairs)
        out.append(f"- {preset}/{encounter}/{scenario}, level {PAPER_TABLE7_LEVEL}: our order "
                   f"(median RMSE; a controller with more than half its flights failed "
                   f"counts as failed) is {' < '.join(_name(c) for c in ours)}; "
                   f"{agree} of {len(pairs)} pairs are in the paper's order"
                   + (" (the same order)." if ours == present else "."))
    return out


def summary_markdown(command: str, spec: CampaignSpec, rows: Sequence[Row],
                     cases: Sequence[dict[str, Any]], figures: Sequence[str],
                     revision: str = "unknown", elapsed_s: float | None = None) -> str:
    """summary.md: the command, one table per condition, rankings, errors, the figures."""
    n_err = sum(r["outcome"] == "error" for r in rows)
    wall = sum(r["wall_time_s"] or 0.0 for r in rows)
    lines = ["# Campaign summary", "", "Command:", "", f"    {command}", "",
             f"Code revision: `{revision}`.", "",
             f"{len(rows)} of {spec.n_flights} flights stored ({len(spec.controllers)} "
             f"controllers x {len(spec.sea_levels)} sea levels x {len(spec.conditions)} "
             f"conditions x {len(spec.seeds)} seeds x {len(spec.scenarios)} scenarios); "
             f"{n_err} raised an error; flight wall time summed over workers {wall:.0f} s"
             + (f", this session's elapsed time {elapsed_s:.0f} s." if elapsed_s else "."), "",
             "Statistics are over the flights that completed (`failed` counts the others: "
             "impact, divergence or an error). IQR: 25th - 75th percentile (numpy linear "
             "interpolation). 95 % CI of the median: the distribution-free order-statistic "
             "interval [x_(j), x_(n+1-j)] from the Binomial(n, 1/2) sign test (for n = 32: "
             "the 10th and 23rd smallest values, coverage 98.0 %; the 11th/22nd would "
             "cover only 94.9 %), no resampling.", "",
             "In the rankings `<` means the two neighbours' 95 % CIs do not overlap and `~` "
             "that they do (the seeds do not separate them).", ""]
    groups: dict[Condition, list[dict[str, Any]]] = {}
    for c in cases:
        groups.setdefault((c["preset"], c["encounter"], c["scenario"], c["sea_state"]),
                          []).append(c)
    level_order = {lv: i for i, lv in enumerate(spec.sea_levels)}
    for cond in sorted(groups, key=lambda k: (k[0], k[1], k[2], level_order.get(k[3], 99))):
        preset, encounter, scenario, level = cond
        lines += [f"## {preset} preset, {encounter} encounter, scenario {scenario}, "
                  f"sea level {level}", "", *condition_table(groups[cond], spec.controllers),
                  "", f"Median RMSE, smallest first: {ranking(groups[cond])}.", ""]
    t7 = table7_comparison(cases)
    if t7:
        lines += ["## The paper's Table 7 ordering", "",
                  f"Paper (sea level 7, RMSE m): {paper_table7_order()}.", "", *t7, ""]
    errors = sorted({(r["error"], r["key"]) for r in rows if r.get("error")})
    if errors:
        lines += ["## Flights that raised", ""]
        lines += [f"- `{key}`: {err}" for err, key in errors[:50]]
        if len(errors) > 50:
            lines.append(f"- ... and {len(errors) - 50} more (see flights.csv)")
        lines.append("")
    if figures:
        lines += ["## Box plots (RMSE of h - h_d, completed flights, log scale)", ""]
        lines += [f"![{name}]({name})" for name in figures]
        lines.append("")
    return "\n".join(lines)


# ---- progress ----------------------------------------------------------------------------

def _fmt_s(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    h, rem = divmod(int(round(seconds)), 3600)
    m, s = divmod(rem, 60)
    return f"{h}h{m:02d}m{s:02d}s" if h else (f"{m}m{s:02d}s" if m else f"{s}s")


def progress_line(done: int, total: int, new_done: int, elapsed_s: float,
                  last: str = "") -> str:
    """`[done/total] pct | rate flights/h | elapsed | ETA | last` (rate from this session)."""
    rate_per_s = new_done / elapsed_s if elapsed_s > 0 and new_done else 0.0
    eta = (total - done) / rate_per_s if rate_per_s > 0 else math.inf
    width = 24
    fill = int(width * done / total) if total else width
    bar = "#" * fill + "." * (width - fill)
    return (f"[{bar}] {done}/{total} {100.0 * done / max(total, 1):5.1f} % | "
            f"{3600.0 * rate_per_s:7.0f} flights/h | elapsed {_fmt_s(elapsed_s)} | "
            f"ETA {_fmt_s(eta)}" + (f" | {last}" if last else ""))


class Progress:
    """Progress on a stream: rewritten in place on a terminal, one line per flight else."""

    def __init__(self, total: int, done: int, stream: TextIO | None = None) -> None:
        self.total, self.done, self.new = total, done, 0
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()

    def step(self, last: str) -> None:
        self.done += 1
        self.new += 1
        line = progress_line(self.done, self.total, self.new, time.perf_counter() - self.t0,
                             last)
        if self.tty:
            self.stream.write("\r\x1b[2K" + line[:200])
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


# ---- I/O: the store, the executors, the loop ---------------------------------------------

def _jsonable(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


class FlightStore:
    """``flights.jsonl``: append-only, one row per line, flushed and fsynced per flight.

    Reading skips a torn last line (a crash in the middle of a write); opening for append
    first cuts such a line off so that the next row starts on a line of its own. A key stored
    twice keeps its last row.
    """

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.path = folder / STORE_NAME
        self.log_path = folder / LOG_NAME
        self._fh: TextIO | None = None
        self._log: TextIO | None = None

    def rows(self) -> dict[str, Row]:
        out: dict[str, Row] = {}
        if not self.path.exists():
            return out
        with self.path.open("rb") as fh:
            for raw in fh:
                if not raw.endswith(b"\n"):
                    break  # torn last line
                try:
                    row = json.loads(raw)
                except ValueError:
                    continue
                out[row["key"]] = row
        return out

    def sessions(self) -> int:
        """How many sessions have started on this folder."""
        if not self.log_path.exists():
            return 0
        return sum(line.startswith("start ") for line in self.log_path.read_text().splitlines())

    def open(self) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        if self.path.exists():
            data = self.path.read_bytes()
            if data and not data.endswith(b"\n"):
                with self.path.open("r+b") as fh:
                    fh.truncate(data.rfind(b"\n") + 1)
        self._fh = self.path.open("a", encoding="utf-8")
        self._log = self.log_path.open("a", encoding="utf-8")

    def log(self, text: str) -> None:
        assert self._log is not None
        self._log.write(f"{time.strftime('%Y-%m-%dT%H:%M:%S')} {text}\n"
                        if not text.startswith("start ") else text + "\n")
        self._log.flush()

    def append(self, row: Row) -> None:
        assert self._fh is not None
        self._fh.write(json.dumps(row, default=_jsonable) + "\n")
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self.log(f"stored {row['key']} session {row['session']} {row['outcome']}")

    def close(self) -> None:
        for fh in (self._fh, self._log):
            if fh is not None:
                fh.close()
        self._fh = self._log = None


ExecutorFactory = Callable[[], contextlib.AbstractContextManager[Executor]]


SINGLE_THREAD_ENV: Mapping[str, str] = {
    "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
    "VECLIB_MAXIMUM_THREADS": "1", "NUMEXPR_NUM_THREADS": "1"}
"""Native thread pools of a worker: one thread, as Dask's nanny sets for its workers.

With one worker process per core, a multi-threaded BLAS in each (the waves' block matrix
product) oversubscribes the cores; its spinning threads doubled the CPU time per flight.
"""


@contextlib.contextmanager
def _environment(values: Mapping[str, str]) -> Iterator[None]:
    """Set environment variables for the duration (restored after)."""
    saved = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@contextlib.contextmanager
def local_pool(jobs: int | None = None) -> Iterator[Executor]:
    """A ProcessPoolExecutor on ``jobs`` processes (all cores by default).

    Workers are spawned (fresh interpreters, not forks of this one) with
    :data:`SINGLE_THREAD_ENV`, so that their BLAS loads with one thread; a forked worker
    would keep this process's thread pool.
    """
    ctx = multiprocessing.get_context("spawn")
    with (_environment(SINGLE_THREAD_ENV),
          ProcessPoolExecutor(max_workers=jobs or os.cpu_count() or 1, mp_context=ctx) as pool):
        yield pool


@contextlib.contextmanager
def dask_executor(address: str = "local", jobs: int | None = None,
                  processes: bool = True) -> Iterator[Executor]:
    """``Client.get_executor()`` on a new LocalCluster ("local") or a scheduler's address.

    A LocalCluster gets ``jobs`` single-threaded workers (all cores by default), processes
    unless ``processes`` is False (threads in this process: light, for tests).
    """
    from distributed import Client, LocalCluster

    if address == "local":
        n = jobs or os.cpu_count() or 1
        with (LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                           dashboard_address=None) as cluster,
              Client(cluster) as client):
            yield cast(Executor, client.get_executor())
    else:
        with Client(address) as client:
            yield cast(Executor, client.get_executor())


def make_executor(kind: str = "local", dask: str | None = None,
                  jobs: int | None = None) -> ExecutorFactory:
    """The executor the CLI asked for: "local" (process pool) or "dask" (``dask`` address)."""
    if kind == "dask" or dask is not None:
        address = dask or "local"
        return lambda: dask_executor(address, jobs)
    return lambda: local_pool(jobs)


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
    t0 = time.perf_counter()
    try:
        if todo:
            with executor() as pool:
                futures: dict[Future[FlightOutcome], CampaignFlight] = {
                    pool.submit(fly_flight, f, series_every): f for f in todo}
                try:
                    for fut in as_completed(futures):
                        flight = futures[fut]
                        try:
                            result = fut.result()
                        except Exception as exc:  # the worker, not the flight, failed
                            run.lost.append(flight.key)
                            store.log(f"lost {flight.key}: {type(exc).__name__}: {exc}")
                            progress.step(f"{flight.key}: worker failed ({exc})")
                            continue
                        row = result.row | {"session": session, "code_revision": revision}
                        if result.series is not None:
                            _write_series(out / "series", flight.key, result.series)
                        store.append(row)
                        run.flown += 1
                        run.errors += row["outcome"] == "error"
                        progress.step(f"{flight.key}: {row['outcome']}")
                except BaseException:
                    for f in futures:
                        f.cancel()
                    raise
    finally:
        run.elapsed_s = time.perf_counter() - t0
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
             "sensor_rate_hz": pa.float64()}
    schema = pa.schema([(k, types.get(k, pa.string())) for k in ROW_KEYS])
    table = pa.Table.from_pylist([{k: r.get(k) for k in ROW_KEYS} for r in rows],
                                 schema=schema)
    pq_path = out / "flights.parquet"
    pq.write_table(table, pq_path)
    written.append(pq_path)
    return written


def draw_boxplots(rows: Sequence[Row], spec: CampaignSpec, out: Path) -> list[Path]:
    """One PNG per (preset, encounter, scenario): RMSE per controller, a panel per level."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    for sc in spec.scenarios:
        for preset, encounter in spec.conditions:
            sel = [r for r in rows if (r["preset"], r["encounter"], r["scenario"])
                   == (preset, encounter, sc.name)]
            if not sel:
                continue
            levels = list(spec.sea_levels)
            fig, axes = plt.subplots(1, len(levels), figsize=(3.2 * len(levels) + 1, 4.2),
                                     sharey=True, squeeze=False)
            for ax, level in zip(axes[0], levels, strict=True):
                data, labels = [], []
                for c in spec.controllers:
                    v = [r["rmse_m"] for r in sel if r["sea_state"] == level
                         and r["controller"] == c and r["outcome"] == "completed"
                         and r["rmse_m"] is not None and math.isfinite(r["rmse_m"])]
                    n = sum(r["sea_state"] == level and r["controller"] == c for r in sel)
                    data.append(v if v else [math.nan])
                    labels.append(f"{c}\n{len(v)}/{n}")
                ax.boxplot(data, tick_labels=labels)
                ax.set_yscale("log")
                ax.set_title(f"sea level {level}")
                ax.tick_params(axis="x", labelsize=7)
                ax.grid(True, axis="y", alpha=0.3)
            axes[0][0].set_ylabel("RMSE of h - h_d (m)")
            fig.suptitle(f"{preset} preset, {encounter} encounter, scenario {sc.name}: RMSE "
                         "per controller (completed/flown under each)", fontsize=9)
            fig.tight_layout()
            path = out / f"boxplot_rmse_{preset}_{encounter}_{sc.name}.png"
            fig.savefig(path, dpi=110)
            plt.close(fig)
            written.append(path)
    return written


def report(spec: CampaignSpec, out: Path, command: str, revision: str = "unknown",
           elapsed_s: float | None = None) -> tuple[list[Row], list[dict[str, Any]], str]:
    """Write the table, the box plots, summary.md and summary.json from the store."""
    rows = grid_rows(spec, out)
    cases = summarise(rows)
    written = write_table(rows, out) if rows else []
    figures = draw_boxplots(rows, spec, out) if rows else []
    md = summary_markdown(command, spec, rows, cases, [p.name for p in figures], revision,
                          elapsed_s)
    (out / "summary.md").write_text(md)
    doc = {"command": command, "code_revision": revision, "n_flights": spec.n_flights,
           "n_stored": len(rows), "ci": "order-statistic (sign test) 95 % CI of the median",
           "stats_over": "completed flights", "cases": cases,
           "files": [p.name for p in written + figures]}
    (out / "summary.json").write_text(json.dumps(doc, indent=1, default=_jsonable) + "\n")
    return rows, cases, md


# ---- the command -------------------------------------------------------------------------

def register(sub: Any) -> None:
    """Add the ``campaign`` sub-command to the gcs parser."""
    p = sub.add_parser(
        "campaign", help="fly a grid of flights in parallel (local pool or Dask), resumable",
        description="Fly every (sea level, preset/encounter, controller, seed, scenario) of a "
                    "grid with the in-process flight, on a local process pool or a Dask "
                    "cluster. Each finished flight is stored at once in DIR/flights.jsonl, "
                    "so a rerun with the same DIR continues where it stopped. Writes "
                    "flights.parquet/.csv, summary.md/.json and RMSE box plots.")
    p.add_argument("spec", type=Path, nargs="?", metavar="SPEC.toml",
                   help="campaign spec (TOML; see docs/campaign.md); flags below override it")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="results folder (default: runs/campaign-<SPEC name>)")
    p.add_argument("--executor", choices=("local", "dask"), default="local",
                   help="local: a process pool on this machine; dask: see --dask "
                        "(default: local)")
    p.add_argument("--dask", default=None, metavar="local|tcp://HOST:PORT",
                   help="Dask: 'local' starts a LocalCluster, an address uses that scheduler "
                        "(implies --executor dask)")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="local pool / LocalCluster workers (default: all cores)")
    g = p.add_argument_group("grid (overrides the spec file)")
    g.add_argument("--sea-states", type=int, nargs="+", metavar="N", choices=range(1, 9))
    g.add_argument("--presets", nargs="+", choices=PRESETS, metavar="P")
    g.add_argument("--encounters", nargs="+", choices=ENCOUNTERS, metavar="E")
    g.add_argument("--conditions", nargs="+", metavar="PRESET:ENCOUNTER",
                   help="preset/encounter pairs instead of presets x encounters, e.g. "
                        "paper:fixed realistic:head")
    g.add_argument("--controllers", nargs="+", choices=CONTROLLERS, metavar="NAME")
    g.add_argument("--seeds", type=int, nargs="+", metavar="N",
                   help="one number N: seeds 0..N-1; several: those seeds")
    s = p.add_argument_group("scenario (overrides every scenario of the spec file)")
    s.add_argument("--duration", type=float, metavar="S", help="flight duration (s)")
    s.add_argument("--initial-height", type=float, metavar="M", help="start height (m)")
    s.add_argument("--final-height", type=float, metavar="M", help="height after descent (m)")
    s.add_argument("--cruise-time", type=float, metavar="S", help="cruise before descent (s)")
    s.add_argument("--descent-time", type=float, metavar="S", help="descent duration (s)")
    s.add_argument("--cruise-speed", type=float, metavar="M_S", help="airspeed (m/s)")
    s.add_argument("--physics-rate", type=float, metavar="HZ", help="RK4 rate (Hz)")
    p.add_argument("--series", type=int, nargs="?", const=1, default=0, metavar="EVERY",
                   help="also store series/KEY.npz (every EVERY-th frame, default 1)")
    p.add_argument("--retry-errors", action="store_true",
                   help="fly again the stored flights that raised")
    p.add_argument("--no-report", action="store_true",
                   help="only fly and store; no table, summary or plots")
    p.set_defaults(func=run)


_SCENARIO_FLAGS = {"duration": "duration_s", "initial_height": "initial_h_m",
                   "final_height": "final_h_m", "cruise_time": "cruise_s",
                   "descent_time": "descent_s"}
_FLIGHT_FLAGS = {"cruise_speed": "cruise_speed_m_s", "physics_rate": "physics_rate_hz"}


def spec_from_args(args: argparse.Namespace) -> CampaignSpec:
    """The spec file (if any) with the command-line flags applied over it."""
    doc: dict[str, Any] = {}
    if args.spec is not None:
        with args.spec.open("rb") as fh:
            doc = tomllib.load(fh)
    grid = dict(doc.get("grid", {}))
    if args.sea_states:
        grid["sea_states"] = args.sea_states
    if args.controllers:
        grid["controllers"] = args.controllers
    if args.seeds:
        grid["seeds"] = args.seeds[0] if len(args.seeds) == 1 else args.seeds
    if args.conditions:
        pairs = [c.split(":") for c in args.conditions]
        if any(len(p) != 2 for p in pairs):
            raise ValueError("--conditions takes PRESET:ENCOUNTER pairs")
        grid.pop("presets", None)
        grid.pop("encounters", None)
        grid["conditions"] = [{"preset": p, "encounter": e} for p, e in pairs]
    elif args.presets or args.encounters:
        grid.pop("conditions", None)
        if args.presets:
            grid["presets"] = args.presets
        if args.encounters:
            grid["encounters"] = args.encounters
    scen = doc.get("scenario", [])
    scen = [dict(scen)] if isinstance(scen, Mapping) else [dict(t) for t in scen]
    overrides = {key: getattr(args, flag) for flag, key in (_SCENARIO_FLAGS | _FLIGHT_FLAGS)
                 .items() if getattr(args, flag) is not None}
    if overrides:
        scen = [t | overrides for t in scen] or [overrides]
    doc = {"grid": grid} | ({"scenario": scen} if scen else {})
    return spec_from_mapping(doc)


def _command_line(args: argparse.Namespace, out: Path) -> str:
    if sys.argv[1:2] == ["campaign"]:
        return shlex.join(["gcs", *sys.argv[1:]])
    return f"gcs campaign (called from Python; spec in {out / 'campaign.toml'})"


def run(args: argparse.Namespace) -> int:
    """Fly what is missing, then write the table, summary and plots."""
    try:
        spec = spec_from_args(args)
    except (ValueError, KeyError, TypeError, tomllib.TOMLDecodeError, OSError) as exc:
        print(f"campaign: bad spec: {exc}", file=sys.stderr)
        return 2
    out = args.out or Path("runs") / ("campaign-" + (args.spec.stem if args.spec else "cli"))
    out.mkdir(parents=True, exist_ok=True)
    (out / "campaign.toml").write_text(spec_to_toml(spec))
    command = _command_line(args, out)
    revision = code_revision()
    executor = make_executor(args.executor, args.dask, args.jobs)
    where = (f"dask {args.dask or 'local'}" if args.executor == "dask" or args.dask
             else f"local pool of {args.jobs or os.cpu_count()} processes")
    print(f"campaign: {spec.n_flights} flights into {out} on {where}", file=sys.stderr)
    done = fly_all(spec, out, executor, series_every=args.series,
                   retry_errors=args.retry_errors, revision=revision)
    print(f"campaign: {done.flown} flown this session ({done.errors} raised), {done.skipped} "
          f"already stored, {len(done.lost)} lost to worker failures, {done.elapsed_s:.1f} s",
          file=sys.stderr)
    if not args.no_report:
        rows, _, md = report(spec, out, command, revision, done.elapsed_s)
        print(md)
        print(f"wrote {out / 'summary.md'}, flights.csv/.parquet and box plots in {out}",
              file=sys.stderr)
    stored = len(grid_rows(spec, out))
    if stored < spec.n_flights:
        print(f"campaign: {spec.n_flights - stored} flights missing; rerun to resume",
              file=sys.stderr)
        return 1
    return 0


__all__ = ["CampaignFlight", "CampaignSpec", "FlightStore", "Scenario", "dask_executor",
           "flight_key", "flights", "fly_all", "fly_flight", "local_pool", "make_executor",
           "median_ci_ranks", "register", "report", "run", "spec_from_mapping", "stats",
           "summarise"]
