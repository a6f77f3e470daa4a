"""``gcs reproduce``'s computation: the paper's grid (controllers x sea levels x seeds), each
flight's JSON run object, and Tables 5-7 beside the paper's values with the generated
paragraph and results.md. Plain functions; the flying is the grid runner
(:mod:`gcs_tools.experiments.grid`), the files and the terminal are the command's
(:mod:`gcs_tools.commands.reproduce`).
"""

from __future__ import annotations

import argparse
import math
import shlex
from collections.abc import Sequence
from typing import Any

from autopilot.reference import PaperScenario
from gcs_tools.experiments.grid import GridFlight, GridResult
from gcs_tools.experiments.paper import (
    PAPER_ACCURACY,
    PAPER_MAX_ERROR_M,
    PAPER_RMSE_M,
    PAPER_SIMULATED_HS_M,
    PAPER_TABLE7_FAILED,
    PAPER_TABLE7_LEVEL,
    PAPER_TABLE7_RMSE_M,
    controller_name,
)
from gcs_tools.experiments.stats import baseline_ratio, failures
from gcs_tools.experiments.stats import summarise as summarise_by
from gcs_tools.experiments.tables import (
    METRES,
    fmt_list,
    fmt_number,
    markdown_table,
    outcome_counts,
)
from gcs_tools.flight import SEA_METRIC_KEYS, FlightSpec
from sitl_plant.sensor_options import sensor_argv
from sitl_plant.waves import Encounter, Preset

SERIES_EVERY = 10
"""Seed-0 flights send every 10th frame back to the parent for the figures."""

FIGURE_SIGNALS: tuple[str, ...] = (
    "t_s", "h_m", "h_d_m", "eta_m", "d_m_s2", "d_hat_m_s2", "ndo_gain", "thrust_n",
    "elevator_rad", "lyapunov",
)
"""The signals the figures use (a subset of :data:`gcs_tools.flight.SIGNALS`)."""

RUN_METRICS: tuple[str, ...] = (
    "accuracy", "rmse_m", "max_error_m", "thrust_saturated_frac", "elevator_saturated_frac",
    "sim_time_s", "diverged", "outcome", "wall_time_s", "steps", *SEA_METRIC_KEYS,
    "failsafe_events", "failsafe_first_s", "failsafe_kinds", "radar_rejected",
    "radar_rejected_first_s", "cmd_error_max_m", "cmd_error_over_10m_s",
)
"""A run object's metrics (after what was flown and the measured Hs), the sea metrics last."""


def grid_specs(controllers: Sequence[str], sea_levels: Sequence[int], n_seeds: int,
               preset: Preset = "paper", encounter: Encounter = "fixed", duration_s: float = 708.0,
               physics_rate_hz: float = 100.0) -> list[FlightSpec]:
    """Every (controller, sea level, seed) flight, in that nesting order."""
    scenario = PaperScenario(duration_s=duration_s)
    return [FlightSpec(controller=c, sea_level=level, preset=preset, encounter=encounter,
                       seed=seed, scenario=scenario, physics_rate_hz=physics_rate_hz)
            for c in controllers for level in sea_levels for seed in range(n_seeds)]


def grid_flight(spec: FlightSpec) -> GridFlight:
    """One flight of the grid for the grid runner; seed 0 sends its series back."""
    flown = {"controller": spec.controller, "sea_state": spec.sea_level, "preset": spec.preset,
             "encounter": spec.encounter, "seed": spec.seed, "key": spec.key(),
             "duration_s": spec.scenario.duration_s, "physics_rate_hz": spec.physics_rate_hz,
             "radar_beam_deg": spec.beam_deg, "wave_cutoff_fp": spec.wave_cutoff_fp,
             "n_wave_components": spec.n_wave_components}
    return GridFlight(spec, flown, FIGURE_SIGNALS, SERIES_EVERY if spec.seed == 0 else 0)


def run_record(flight: GridFlight, result: GridResult) -> dict[str, Any]:
    """The JSON run object of one flight: what was flown plus its Table 5-7 metrics (and the
    error, for a flight that raised)."""
    row = result.row
    run = (flight.row | {"measured_hs_m": row["measured_hs_m"]}
           | {k: row.get(k) for k in RUN_METRICS})
    return run | ({"error": row["error"]} if row.get("error") else {})


def summarise(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (controller, sea level): counts and statistics over the completed flights."""
    return summarise_by(runs, ("controller", "sea_state"))


def _case(cases: Sequence[dict[str, Any]], controller: str, level: int) -> dict[str, Any] | None:
    for c in cases:
        if c["controller"] == controller and c["sea_state"] == level:
            return c
    return None


def _median(case: dict[str, Any] | None, key: str, digits: int, scale: float = 1.0) -> str:
    if case is None:
        return "not run"
    st = case[key]
    return "all failed" if st is None else fmt_number(st["median"], digits, scale)


def _spread(case: dict[str, Any] | None, key: str, digits: int, scale: float = 1.0) -> str:
    if case is None or case[key] is None:
        return "-"
    st = case[key]
    return f"{fmt_number(st['min'], digits, scale)} - {fmt_number(st['max'], digits, scale)}"


def _failed(case: dict[str, Any] | None) -> str:
    return "-" if case is None else f"{case['n_failed']}/{case['n']}"


def table5(cases: Sequence[dict[str, Any]], levels: Sequence[int]) -> list[str]:
    """Table 5: NDOAB accuracy (% of samples in the 3 % band) per sea level, paper vs ours."""
    rows = []
    for level in levels:
        c = _case(cases, "ndoab", level)
        rows.append([str(level), fmt_number(PAPER_ACCURACY.get(level), 2, 100.0),
                     _median(c, "accuracy", 2, 100.0), _spread(c, "accuracy", 2, 100.0),
                     fmt_number(PAPER_SIMULATED_HS_M.get(level), 2), _median(c, "measured_hs_m", 2),
                     _spread(c, "measured_hs_m", 2), _failed(c)])
    return markdown_table(["sea level", "paper accuracy %", "ours median %", "ours min - max %",
                   "paper Hs m", "our Hs median m", "our Hs min - max m", "failed"], rows)


def table6(cases: Sequence[dict[str, Any]], levels: Sequence[int]) -> list[str]:
    """Table 6: NDOAB max |h - h_d| and RMSE (m) per sea level, paper vs ours, and the
    level-flight baseline (median ``level_flight_rmse_m``: what flying level scores)."""
    rows = []
    for level in levels:
        c = _case(cases, "ndoab", level)
        rows.append([str(level), fmt_number(PAPER_MAX_ERROR_M.get(level), 4),
                     _median(c, "max_error_m", METRES), _spread(c, "max_error_m", METRES),
                     fmt_number(PAPER_RMSE_M.get(level), 4), _median(c, "rmse_m", METRES),
                     _spread(c, "rmse_m", METRES), _median(c, "level_flight_rmse_m", METRES),
                     _failed(c)])
    return markdown_table(["sea level", "paper max err m", "ours median m", "ours min - max m",
                   "paper RMSE m", "ours median m", "ours min - max m", "baseline median m",
                   "failed"], rows)


def _paper_table7(controller: str, level: int) -> str:
    if level != PAPER_TABLE7_LEVEL or controller not in PAPER_TABLE7_RMSE_M:
        return "-"
    value = f"{PAPER_TABLE7_RMSE_M[controller]:.4f}".rstrip("0").rstrip(".")
    return value + (" (failed)" if controller in PAPER_TABLE7_FAILED else "")


def table7(cases: Sequence[dict[str, Any]], controllers: Sequence[str],
           levels: Sequence[int]) -> list[str]:
    """Table 7: RMSE (m) per controller and sea level, paper (level 7 only) vs ours, beside
    the level-flight baseline of the same flights."""
    rows = []
    for level in levels:
        for controller in controllers:
            c = _case(cases, controller, level)
            rows.append([controller_name(controller), str(level),
                         _paper_table7(controller, level), _median(c, "rmse_m", METRES),
                         _spread(c, "rmse_m", METRES), _median(c, "level_flight_rmse_m", METRES),
                         _median(c, "accuracy", 2, 100.0),
                         _median(c, "thrust_saturated_frac", 2, 100.0), _failed(c)])
    return markdown_table(["controller", "sea level", "paper RMSE m", "ours median m",
                   "ours min - max m", "baseline median m", "accuracy median %",
                   "thrust sat. median %", "failed"], rows)


def what_this_shows(cases: Sequence[dict[str, Any]], controllers: Sequence[str],
                    levels: Sequence[int], preset: str, encounter: str) -> str:
    """A paragraph stating what the numbers show, generated from them (nothing hand-written)."""
    out = [f"Preset '{preset}', encounter '{encounter}'."]
    n_runs = sum(c["n"] for c in cases)
    n_failed = sum(c["n_failed"] for c in cases)
    if n_failed:
        bad = [f"{controller_name(c['controller'])} at level "
               f"{c['sea_state']} ({c['n_failed']}/{c['n']}: "
               + outcome_counts(failures(c["outcomes"])) + ")"
               for c in cases if c["n_failed"]]
        out.append(f"{n_failed} of {n_runs} flights did not complete: {fmt_list(bad)}.")
    else:
        out.append(f"All {n_runs} flights completed.")
    for level in levels:
        c = _case(cases, "ndoab", level)
        if c is None or c["rmse_m"] is None:
            continue
        acc, rmse, mx = c["accuracy"], c["rmse_m"], c["max_error_m"]
        sentence = (f"At sea level {level} NDOAB keeps a median {100 * acc['median']:.2f} % "
                    f"of samples in the 3 % band (min {100 * acc['min']:.2f} %), RMSE "
                    f"{rmse['median']:.4g} m and max error {mx['median']:.4g} m")
        if level in PAPER_RMSE_M:
            sentence += (f", against the paper's {100 * PAPER_ACCURACY[level]:.2f} %, "
                         f"{PAPER_RMSE_M[level]:.4f} m and {PAPER_MAX_ERROR_M[level]:.4f} m "
                         f"(our median RMSE is {rmse['median'] / PAPER_RMSE_M[level]:.2g} x "
                         "the paper's)")
        thr = c["thrust_saturated_frac"]
        out.append(sentence + f"; thrust is at a limit {100 * thr['median']:.2f} % of the time.")
    for level in levels:
        ranked = sorted((c for c in cases if c["sea_state"] == level and c["rmse_m"] is not None
                         and c["controller"] in controllers),
                        key=lambda c: c["rmse_m"]["median"])
        if len(ranked) < 2:
            continue
        order = [f"{controller_name(c['controller'])} "
                 f"{c['rmse_m']['median']:.4g} m" for c in ranked]
        out.append(f"Median RMSE at level {level}, smallest first: {', '.join(order)}.")
        nd, bs = _case(ranked, "ndoab", level), _case(ranked, "bs", level)
        if nd is not None and bs is not None and nd["rmse_m"]["median"] > 0.0:
            ratio = bs["rmse_m"]["median"] / nd["rmse_m"]["median"]
            out.append(f"Without the NDO (backstepping alone) the median RMSE is {ratio:.3g} x "
                       "NDOAB's.")
        better = [controller_name(c["controller"]) for c in ranked
                  if (baseline_ratio(c) or math.inf) < 1.0]
        base = [c["level_flight_rmse_m"]["median"] for c in ranked
                if c.get("level_flight_rmse_m") is not None]
        if base:
            out.append(f"The level-flight baseline (flying level, median over the flights) is "
                       f"{min(base):.4g} - {max(base):.4g} m at level {level}; "
                       f"{len(better)} of {len(ranked)} controllers have a smaller median RMSE.")
        in_band = [c for c in ranked if c["accuracy"]["median"] >= 0.99]
        out.append(f"{len(in_band)} of {len(ranked)} controllers that completed keep a median "
                   f">= 99 % of samples in the band at level {level}.")
    return " ".join(out)


def results_markdown(command: str, cases: Sequence[dict[str, Any]],
                     controllers: Sequence[str], levels: Sequence[int], preset: str,
                     encounter: str, n_seeds: int, figures: Sequence[str],
                     elapsed_s: float, revision: str = "unknown") -> str:
    """DIR/results.md: command line, Tables 5-7, the generated paragraph, the figures."""
    lines = [f"# Reproduction: preset {preset}, encounter {encounter}", "", "Command:", "",
             f"    {command}", "", f"Code revision: `{revision}`.", "",
             f"{len(controllers)} controllers x {len(levels)} sea levels x {n_seeds} seeds; "
             f"wall time {elapsed_s:.0f} s. Ours: median and min - max over the flights that "
             "completed (seeds 0..N-1); `failed` counts flights that did not complete "
             "(impact, divergence or envelope: a stall). `baseline`: the median level-flight RMSE "
             "(RMS of the true surface along the flown path after the descent, what flying "
             "level at h_cal = h_d scores).", "",
             "## Table 5: NDOAB tracking accuracy (3 % band)", "", *table5(cases, levels), "",
             "## Table 6: NDOAB maximum error and RMSE of h - h_d", "", *table6(cases, levels),
             "", "## Table 7: RMSE per controller", "", *table7(cases, controllers, levels), "",
             "## What this shows", "",
             what_this_shows(cases, controllers, levels, preset, encounter), "",
             "## Figures (seed 0)", ""]
    lines += [f"- [{name}]({name})" for name in figures]
    return "\n".join(lines) + "\n"


def canonical_command(args: argparse.Namespace) -> str:
    """The command line that reproduces ``args`` with every option spelt out."""
    argv = ["gcs", "reproduce", "--sea-states", *map(str, args.sea_states),
            "--controllers", *args.controllers, "--seeds", str(args.seeds),
            "--preset", args.preset, "--encounter", args.encounter,
            "--duration", f"{args.duration:g}", "--physics-rate", f"{args.physics_rate:g}",
            "--json", str(args.json), "--out", str(args.out)]
    if args.jobs is not None:
        argv += ["--jobs", str(args.jobs)]
    return shlex.join(argv + sensor_argv(args))
