"""`gcs reproduce`: fly the paper's grid (controllers x sea levels x seeds) on a process pool,
print Tables 5-7 beside the paper's values, write the runs as JSON, Figs. 3-10 and results.md.

Every flight is :func:`gcs_tools.flight.fly`; nothing here computes physics or control. The
computation (grid, per-flight record, summary statistics, tables, the generated paragraph)
is plain functions; :func:`run` owns the pool, the terminal and the files.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import subprocess
import sys
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec, fly
from gcs_tools.options import add_sea_options
from sitl_plant.waves import Encounter, Preset

Series = dict[str, NDArray[np.float64]]

SERIES_EVERY = 10
"""Seed-0 flights send every 10th frame back to the parent for the figures."""

FIGURE_SIGNALS: tuple[str, ...] = (
    "t_s", "h_m", "h_d_m", "eta_m", "d_m_s2", "d_hat_m_s2", "ndo_gain", "thrust_n",
    "elevator_rad", "lyapunov",
)
"""The signals the figures use (a subset of :data:`gcs_tools.flight.SIGNALS`)."""

CONTROLLER_NAMES: dict[str, str] = {
    "ndoab": "NDOAB", "bs": "Backstepping (no NDO)", "pid": "PID", "smc": "SMC + NDO",
    "ndi": "NDI", "eso": "ESO", "ldo": "LDO (L = L0)",
}
"""Display names, as the paper's Table 7 and Figs. 9-10 label them."""

# The paper's numbers (Section 6). Table 5: accuracy (fraction); Table 6: max error, RMSE (m);
# Table 7: RMSE (m) at sea level 7 (PID failed; no LDO entry); "simulated Hs" of Figs. 3-4.
PAPER_ACCURACY: dict[int, float] = {7: 0.9852, 5: 0.9971, 4: 0.9930}
PAPER_MAX_ERROR_M: dict[int, float] = {7: 3.1876, 5: 2.7838, 4: 2.6424}
PAPER_RMSE_M: dict[int, float] = {7: 0.2512, 5: 0.2269, 4: 0.2112}
PAPER_TABLE7_LEVEL = 7
PAPER_TABLE7_RMSE_M: dict[str, float] = {
    "ndoab": 0.2512, "bs": 1.2626, "pid": 25789.0, "smc": 0.4361, "ndi": 0.4634, "eso": 0.6568,
}
PAPER_TABLE7_FAILED: frozenset[str] = frozenset({"pid"})
PAPER_SIMULATED_HS_M: dict[int, float] = {7: 7.62, 5: 4.04, 4: 1.69}

STAT_KEYS: tuple[str, ...] = (
    "accuracy", "rmse_m", "max_error_m", "thrust_saturated_frac", "elevator_saturated_frac",
    "measured_hs_m",
)
"""Per-run numbers summarised over seeds."""


@dataclass(frozen=True)
class FlightRecord:
    """One finished flight: its JSON run object and, for seed 0, downsampled series."""

    run: dict[str, Any]
    series: Series | None


def register(sub: Any) -> None:
    """Add the ``reproduce`` sub-command to the gcs parser."""
    p = sub.add_parser(
        "reproduce", help="fly the paper's grid on a process pool; Tables 5-7, JSON, figures",
        description="Fly every (controller, sea level, seed) in-process on a local process pool, "
                    "print the paper's Tables 5-7 beside ours (median and min-max over seeds), "
                    "and write the runs as JSON, Figs. 3-10 (PNG) and results.md.")
    add_sea_options(p, many=True)
    p.add_argument("--json", type=Path, required=True, help="write the runs and summary here")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="directory for the PNG figures and results.md")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="worker processes (default: os.cpu_count())")
    p.add_argument("--rrd", type=Path, default=None, metavar="FILE",
                   help="also overlay the kept (seed-0) flights in one rerun recording")
    p.set_defaults(func=run)


# ---- computation -------------------------------------------------------------------------

def grid_specs(controllers: Sequence[str], sea_levels: Sequence[int], n_seeds: int,
               preset: Preset = "paper", encounter: Encounter = "fixed", duration_s: float = 708.0,
               physics_rate_hz: float = 100.0) -> list[FlightSpec]:
    """Every (controller, sea level, seed) flight, in that nesting order."""
    scenario = PaperScenario(duration_s=duration_s)
    return [FlightSpec(controller=c, sea_level=level, preset=preset, encounter=encounter,
                       seed=seed, scenario=scenario, physics_rate_hz=physics_rate_hz)
            for c in controllers for level in sea_levels for seed in range(n_seeds)]


def measured_hs_m(eta_m: NDArray[np.float64]) -> float:
    """Significant height of the wave record seen in flight, 4 std(eta) (m; spec section 2)."""
    return float(4.0 * np.std(eta_m)) if len(eta_m) else math.nan


def run_record(spec: FlightSpec, metrics: dict[str, Any], series: Series) -> dict[str, Any]:
    """The JSON run object of one flight: what was flown plus its Table 5-7 metrics."""
    return {"controller": spec.controller, "sea_state": spec.sea_level, "preset": spec.preset,
            "encounter": spec.encounter, "seed": spec.seed, "key": spec.key(),
            "duration_s": spec.scenario.duration_s, "physics_rate_hz": spec.physics_rate_hz,
            "measured_hs_m": measured_hs_m(series["eta_m"])} | metrics


def fly_case(spec: FlightSpec, keep_series: bool) -> FlightRecord:
    """Fly one spec at full rate (metrics from every frame); downsample series if kept."""
    result = fly(spec)
    record = run_record(spec, result.metrics(), result.series)
    series = ({k: result.series[k][::SERIES_EVERY].copy() for k in FIGURE_SIGNALS}
              if keep_series else None)
    return FlightRecord(record, series)


def _stats(values: Iterable[float]) -> dict[str, float] | None:
    """Median, min, max and quartiles of the finite values (None if there are none)."""
    v = np.array([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if not len(v):
        return None
    q1, med, q3 = np.percentile(v, [25.0, 50.0, 75.0])
    return {"median": float(med), "min": float(v.min()), "max": float(v.max()),
            "q1": float(q1), "q3": float(q3)}


def summarise(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (controller, sea level): counts and statistics over the completed flights."""
    groups: dict[tuple[str, int], list[dict[str, Any]]] = {}
    for r in runs:
        groups.setdefault((r["controller"], r["sea_state"]), []).append(r)
    cases = []
    for (controller, level), rs in groups.items():
        done = [r for r in rs if r["outcome"] == "completed"]
        outcomes: dict[str, int] = {}
        for r in rs:
            outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
        cases.append({"controller": controller, "sea_state": level, "n": len(rs),
                      "n_failed": len(rs) - len(done), "outcomes": outcomes}
                     | {k: _stats(r[k] for r in done) for k in STAT_KEYS})
    return cases


def _case(cases: Sequence[dict[str, Any]], controller: str, level: int) -> dict[str, Any] | None:
    for c in cases:
        if c["controller"] == controller and c["sea_state"] == level:
            return c
    return None


METRES = -4
"""``digits`` value meaning 4 significant digits (metres span 1e-4 m to 1e2 m here)."""


def _num(x: float | None, digits: int, scale: float = 1.0) -> str:
    """``digits`` decimals, or 4 significant digits for :data:`METRES`; "-" if unknown."""
    if x is None or not math.isfinite(x):
        return "-"
    v = scale * x
    if digits == METRES:
        return f"{v:.4g}" if abs(v) < 1000.0 else f"{v:.0f}"
    return f"{v:.{digits}f}"


def _median(case: dict[str, Any] | None, key: str, digits: int, scale: float = 1.0) -> str:
    if case is None:
        return "not run"
    st = case[key]
    return "all failed" if st is None else _num(st["median"], digits, scale)


def _spread(case: dict[str, Any] | None, key: str, digits: int, scale: float = 1.0) -> str:
    if case is None or case[key] is None:
        return "-"
    st = case[key]
    return f"{_num(st['min'], digits, scale)} - {_num(st['max'], digits, scale)}"


def _failed(case: dict[str, Any] | None) -> str:
    return "-" if case is None else f"{case['n_failed']}/{case['n']}"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    """A markdown table, columns padded so that it also reads in a terminal."""
    widths = [max(len(header[i]), *(len(r[i]) for r in rows)) for i in range(len(header))]
    line = lambda cells: "| " + " | ".join(  # noqa: E731
        c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"
    return [line(header), "|" + "|".join("-" * (w + 2) for w in widths) + "|",
            *(line(r) for r in rows)]


def table5(cases: Sequence[dict[str, Any]], levels: Sequence[int]) -> list[str]:
    """Table 5: NDOAB accuracy (% of samples in the 3 % band) per sea level, paper vs ours."""
    rows = []
    for level in levels:
        c = _case(cases, "ndoab", level)
        rows.append([str(level), _num(PAPER_ACCURACY.get(level), 2, 100.0),
                     _median(c, "accuracy", 2, 100.0), _spread(c, "accuracy", 2, 100.0),
                     _num(PAPER_SIMULATED_HS_M.get(level), 2), _median(c, "measured_hs_m", 2),
                     _spread(c, "measured_hs_m", 2), _failed(c)])
    return _table(["sea level", "paper accuracy %", "ours median %", "ours min - max %",
                   "paper Hs m", "our Hs median m", "our Hs min - max m", "failed"], rows)


def table6(cases: Sequence[dict[str, Any]], levels: Sequence[int]) -> list[str]:
    """Table 6: NDOAB max |h - h_d| and RMSE (m) per sea level, paper vs ours."""
    rows = []
    for level in levels:
        c = _case(cases, "ndoab", level)
        rows.append([str(level), _num(PAPER_MAX_ERROR_M.get(level), 4),
                     _median(c, "max_error_m", METRES), _spread(c, "max_error_m", METRES),
                     _num(PAPER_RMSE_M.get(level), 4), _median(c, "rmse_m", METRES),
                     _spread(c, "rmse_m", METRES), _failed(c)])
    return _table(["sea level", "paper max err m", "ours median m", "ours min - max m",
                   "paper RMSE m", "ours median m", "ours min - max m", "failed"], rows)


def _paper_table7(controller: str, level: int) -> str:
    if level != PAPER_TABLE7_LEVEL or controller not in PAPER_TABLE7_RMSE_M:
        return "-"
    value = f"{PAPER_TABLE7_RMSE_M[controller]:.4f}".rstrip("0").rstrip(".")
    return value + (" (failed)" if controller in PAPER_TABLE7_FAILED else "")


def table7(cases: Sequence[dict[str, Any]], controllers: Sequence[str],
           levels: Sequence[int]) -> list[str]:
    """Table 7: RMSE (m) per controller and sea level, paper (level 7 only) vs ours."""
    rows = []
    for level in levels:
        for controller in controllers:
            c = _case(cases, controller, level)
            rows.append([CONTROLLER_NAMES.get(controller, controller), str(level),
                         _paper_table7(controller, level), _median(c, "rmse_m", METRES),
                         _spread(c, "rmse_m", METRES), _median(c, "accuracy", 2, 100.0),
                         _median(c, "thrust_saturated_frac", 2, 100.0), _failed(c)])
    return _table(["controller", "sea level", "paper RMSE m", "ours median m",
                   "ours min - max m", "accuracy median %", "thrust sat. median %", "failed"],
                  rows)


def _fmt_list(items: Sequence[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def what_this_shows(cases: Sequence[dict[str, Any]], controllers: Sequence[str],
                    levels: Sequence[int], preset: str, encounter: str) -> str:
    """A paragraph stating what the numbers show, generated from them (nothing hand-written)."""
    out = [f"Preset '{preset}', encounter '{encounter}'."]
    n_runs = sum(c["n"] for c in cases)
    n_failed = sum(c["n_failed"] for c in cases)
    if n_failed:
        bad = [f"{CONTROLLER_NAMES.get(c['controller'], c['controller'])} at level "
               f"{c['sea_state']} ({c['n_failed']}/{c['n']}: "
               + ", ".join(f"{k} {v}" for k, v in sorted(c["outcomes"].items())
                           if k != "completed") + ")"
               for c in cases if c["n_failed"]]
        out.append(f"{n_failed} of {n_runs} flights did not complete: {_fmt_list(bad)}.")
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
        order = [f"{CONTROLLER_NAMES.get(c['controller'], c['controller'])} "
                 f"{c['rmse_m']['median']:.4g} m" for c in ranked]
        out.append(f"Median RMSE at level {level}, smallest first: {', '.join(order)}.")
        nd, bs = _case(ranked, "ndoab", level), _case(ranked, "bs", level)
        if nd is not None and bs is not None and nd["rmse_m"]["median"] > 0.0:
            ratio = bs["rmse_m"]["median"] / nd["rmse_m"]["median"]
            out.append(f"Without the NDO (backstepping alone) the median RMSE is {ratio:.3g} x "
                       "NDOAB's.")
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
             "(impact or divergence).", "",
             "## Table 5: NDOAB tracking accuracy (3 % band)", "", *table5(cases, levels), "",
             "## Table 6: NDOAB maximum error and RMSE of h - h_d", "", *table6(cases, levels),
             "", "## Table 7: RMSE per controller", "", *table7(cases, controllers, levels), "",
             "## What this shows", "",
             what_this_shows(cases, controllers, levels, preset, encounter), "",
             "## Figures (seed 0)", ""]
    lines += [f"- [{name}]({name})" for name in figures]
    return "\n".join(lines) + "\n"


def _json_safe(x: Any) -> Any:
    """Replace non-finite floats by None so that the JSON is strict."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    return x


def canonical_command(args: argparse.Namespace) -> str:
    """The command line that reproduces ``args`` with every option spelt out."""
    argv = ["gcs", "reproduce", "--sea-states", *map(str, args.sea_states),
            "--controllers", *args.controllers, "--seeds", str(args.seeds),
            "--preset", args.preset, "--encounter", args.encounter,
            "--duration", f"{args.duration:g}", "--physics-rate", f"{args.physics_rate:g}",
            "--json", str(args.json), "--out", str(args.out)]
    if args.jobs is not None:
        argv += ["--jobs", str(args.jobs)]
    return shlex.join(argv)


# ---- I/O ---------------------------------------------------------------------------------

def _command_line(args: argparse.Namespace) -> str:
    """The command as typed when run as ``gcs reproduce``; else the canonical one."""
    if sys.argv[1:2] == ["reproduce"]:
        return shlex.join(["gcs", *sys.argv[1:]])
    return canonical_command(args)


def code_revision() -> str:
    """``git describe --always --dirty`` of the source tree, or "unknown" outside git."""
    try:
        out = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True,
                             text=True, timeout=10, check=True, cwd=Path(__file__).parent)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() or "unknown"


def _fmt_s(seconds: float) -> str:
    m, s = divmod(int(round(seconds)), 60)
    return f"{m}m{s:02d}s" if m else f"{s}s"


def fly_grid(specs: Sequence[FlightSpec], jobs: int) -> list[FlightRecord]:
    """Fly ``specs`` on a process pool (seed 0 keeps series), a stderr line per flight."""
    t0 = time.perf_counter()
    records: dict[int, FlightRecord] = {}
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = {pool.submit(fly_case, s, s.seed == 0): i for i, s in enumerate(specs)}
        for done, fut in enumerate(as_completed(futures), start=1):
            rec = fut.result()
            records[futures[fut]] = rec
            r = rec.run
            elapsed = time.perf_counter() - t0
            eta = elapsed / done * (len(specs) - done)
            print(f"[{done:{len(str(len(specs)))}d}/{len(specs)}] {r['key']}: {r['outcome']}, "
                  f"RMSE {r['rmse_m']:.4g} m, accuracy {100 * r['accuracy']:.2f} % "
                  f"({r['wall_time_s']:.1f} s)  elapsed {_fmt_s(elapsed)}, ETA {_fmt_s(eta)}",
                  file=sys.stderr, flush=True)
    return [records[i] for i in range(len(specs))]


def run(args: argparse.Namespace) -> int:
    """Fly the grid, print Tables 5-7, write JSON, figures and results.md."""
    from gcs_tools import figures  # matplotlib only when drawing

    command = _command_line(args)
    revision = code_revision()  # before flying: the code the workers were forked with
    levels, controllers = list(args.sea_states), list(args.controllers)
    if args.seeds < 1:
        print("--seeds must be >= 1", file=sys.stderr)
        return 2
    jobs = args.jobs or os.cpu_count() or 1
    specs = grid_specs(controllers, levels, args.seeds, args.preset, args.encounter,
                       args.duration, args.physics_rate)
    print(f"reproduce: {len(specs)} flights ({len(controllers)} controllers x {len(levels)} "
          f"sea levels x {args.seeds} seeds) on {jobs} processes", file=sys.stderr)
    t0 = time.perf_counter()
    records = fly_grid(specs, jobs)
    elapsed_s = time.perf_counter() - t0
    runs = [r.run for r in records]
    cases = summarise(runs)

    print(f"\n{command}\n")
    print("Table 5: NDOAB tracking accuracy (3 % band); ours = median and min - max over "
          "completed seeds")
    print("\n".join(table5(cases, levels)))
    print("\nTable 6: NDOAB maximum error and RMSE of h - h_d")
    print("\n".join(table6(cases, levels)))
    print("\nTable 7: RMSE per controller (the paper reports level 7 only)")
    print("\n".join(table7(cases, controllers, levels)))
    n_failed = sum(c["n_failed"] for c in cases)
    print(f"\nfailed flights (outcome != completed): {n_failed} of {len(runs)}")

    series = {(r.run["controller"], r.run["sea_state"]): r.series
              for r in records if r.series is not None}
    args.out.mkdir(parents=True, exist_ok=True)
    written = figures.draw_all(series, controllers, levels, args.out)
    if args.rrd is not None:
        from gcs_tools.review import reproduce_rrd

        reproduce_rrd([(r.run, r.series) for r in records if r.series is not None], args.rrd)

    doc = {"command": command, "code_revision": revision, "jobs": jobs, "elapsed_s": elapsed_s,
           "runs": runs,
           "summary": {"cases": cases, "n_runs": len(runs), "n_failed": n_failed,
                       "stats_over": "completed flights",
                       "paper": {"accuracy": PAPER_ACCURACY, "max_error_m": PAPER_MAX_ERROR_M,
                                 "rmse_m": PAPER_RMSE_M,
                                 "table7_rmse_m_level7": PAPER_TABLE7_RMSE_M,
                                 "simulated_hs_m": PAPER_SIMULATED_HS_M}}}
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(_json_safe(doc), indent=1, allow_nan=False) + "\n")
    md = results_markdown(command, cases, controllers, levels, args.preset, args.encounter,
                          args.seeds, [p.name for p in written], elapsed_s, revision)
    (args.out / "results.md").write_text(md)

    shows = what_this_shows(cases, controllers, levels, args.preset, args.encounter)
    print(f"\nwhat this shows: {shows}")
    print(f"\nwrote {args.json}, {args.out / 'results.md'} and {len(written)} figures:")
    for p in written:
        print(f"  {p}")
    print(f"total wall time {elapsed_s:.1f} s", file=sys.stderr)
    return 0


__all__ = ["FlightRecord", "fly_case", "grid_specs", "register", "run",
           "summarise", "table5", "table6", "table7", "what_this_shows"]
