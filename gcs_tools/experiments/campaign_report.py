"""A campaign's ``summary.md``: one table per condition (median, IQR and 95 % CI of the
median), the rankings, the paper's Table 7 ordering. Plain functions; no I/O."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from autopilot.params import HEIGHT_MODES
from gcs_tools.experiments.campaign_spec import CampaignSpec
from gcs_tools.experiments.paper import (
    PAPER_TABLE7_FAILED,
    PAPER_TABLE7_LEVEL,
    PAPER_TABLE7_RMSE_M,
    controller_name,
)
from gcs_tools.experiments.stats import baseline_ratio, failures
from gcs_tools.experiments.tables import fmt_wide, markdown_table, outcome_counts
from seaskim.outcomes import Outcome

Row = dict[str, Any]
Condition = tuple[str, str, str, int]
"""(preset, encounter, scenario, sea level)."""


def _cell(st: dict[str, Any] | None, key: str, digits: int = 4, scale: float = 1.0) -> str:
    if st is None:
        return "-"
    x = st[key]
    return "-" if x is None else fmt_wide(scale * x, digits)


def _interval(st: dict[str, Any] | None, lo: str, hi: str, digits: int = 4,
              scale: float = 1.0) -> str:
    if st is None or st[lo] is None:
        return "-"
    return f"{fmt_wide(scale * st[lo], digits)} - {fmt_wide(scale * st[hi], digits)}"


def _failed(case: dict[str, Any]) -> str:
    bad = failures(case["outcomes"])
    if not bad:
        return "0"
    return f"{case['n_failed']} (" + outcome_counts(bad) + ")"


def case_name(case: dict[str, Any]) -> str:
    """A case's display name: the controller's, with its height mode unless follow."""
    mode = case.get("height_mode", "follow")
    name = controller_name(case["controller"])
    return name if mode == "follow" else f"{name} [{mode}]"


def _case_order(controllers: Sequence[str]) -> Any:
    order = {c: i for i, c in enumerate(controllers)}
    modes = {m: i for i, m in enumerate(HEIGHT_MODES)}
    return lambda c: (order.get(c["controller"], len(order)),
                      modes.get(c.get("height_mode", "follow"), len(modes)))


def condition_table(cases: Sequence[dict[str, Any]], controllers: Sequence[str]) -> list[str]:
    """One condition's rows: RMSE median, IQR, 95 % CI beside the level-flight baseline (the
    median RMSE of flying level, ``level_flight_rmse_m``); accuracy, max error, saturation,
    clearance, envelope excursions."""
    rows = []
    for c in sorted(cases, key=_case_order(controllers)):
        r, a = c["rmse_m"], c["accuracy"]
        rows.append([case_name(c), str(c["n"]), _failed(c), _cell(r, "median"),
                     _cell(c.get("level_flight_rmse_m"), "median"),
                     _interval(r, "q1", "q3"), _interval(r, "ci_low", "ci_high"),
                     _cell(a, "median", 2, 100.0), _interval(a, "q1", "q3", 2, 100.0),
                     _cell(c["max_error_m"], "median"),
                     _cell(c["thrust_saturated_frac"], "median", 2, 100.0),
                     _cell(c["elevator_saturated_frac"], "median", 2, 100.0),
                     _cell(c.get("min_clearance_m"), "median", 2),
                     _cell(c.get("envelope_excursion_frac"), "median", 2, 100.0),
                     _cell(c["measured_hs_m"], "median", 2)])
    return markdown_table(["controller", "n", "failed", "RMSE median m", "baseline median m",
                   "RMSE IQR m", "RMSE median 95 % CI m", "accuracy median %",
                   "accuracy IQR %", "max err median m", "thrust sat. %", "elev. sat. %",
                   "min clearance median m", "envelope exc. median %", "Hs median m"], rows)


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
        parts.append(f"{case_name(c)} {fmt_wide(c['rmse_m']['median'], 4)}"
                     + (f" ({failed}/{c['n']} failed)" if failed else ""))
    dead = [f"{case_name(c)} (all {c['n']} failed)" for c in cases
            if c["rmse_m"] is None]
    return "".join(parts) + ("; " + ", ".join(dead) if dead else "")


def baseline_sentence(cases: Sequence[dict[str, Any]]) -> str:
    """Which controllers beat the level-flight baseline (median RMSE below the median baseline
    of their own flights), and by what ratio each scores against it."""
    ratios = [(case_name(c), baseline_ratio(c)) for c in cases]
    known = [(n, r) for n, r in ratios if r is not None]
    if not known:
        return ""
    better = [n for n, r in known if r < 1.0]
    listed = ", ".join(f"{n} {r:.3g}" for n, r in sorted(known, key=lambda nr: nr[1]))
    head = (f"{len(better)} of {len(known)} controllers beat the level-flight baseline"
            + (f" ({', '.join(better)})" if better else ""))
    return f"{head}; median RMSE / median baseline: {listed}."


def paper_table7_order() -> str:
    """The paper's Table 7 ordering at sea level 7 (RMSE, m)."""
    items = sorted(PAPER_TABLE7_RMSE_M.items(), key=lambda kv: kv[1])
    return " < ".join(f"{controller_name(c)} {v:g}"
                      + (" (failed)" if c in PAPER_TABLE7_FAILED else "") for c, v in items)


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
        if (c["sea_state"] == PAPER_TABLE7_LEVEL and c["controller"] in PAPER_TABLE7_RMSE_M
                and c.get("height_mode", "follow") == "follow"):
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
                   f"counts as failed) is {' < '.join(controller_name(c) for c in ours)}; "
                   f"{agree} of {len(pairs)} pairs are in the paper's order"
                   + (" (the same order)." if ours == present else "."))
    return out


def summary_markdown(command: str, spec: CampaignSpec, rows: Sequence[Row],
                     cases: Sequence[dict[str, Any]], figures: Sequence[str],
                     revision: str = "unknown", elapsed_s: float | None = None) -> str:
    """summary.md: the command, one table per condition, rankings, errors, the figures."""
    n_err = sum(r["outcome"] == Outcome.ERROR for r in rows)
    wall = sum(r["wall_time_s"] or 0.0 for r in rows)
    lines = ["# Campaign summary", "", "Command:", "", f"    {command}", "",
             f"Code revision: `{revision}`.", "",
             f"{len(rows)} of {spec.n_flights} flights stored ({len(spec.controllers)} "
             f"controllers x {len(spec.sea_levels)} sea levels x {len(spec.conditions)} "
             f"conditions x {len(spec.seeds)} seeds x {len(spec.scenarios)} scenarios"
             + (f" x {len(spec.height_modes)} height modes" if len(spec.height_modes) > 1
                else "") + "); "
             f"{n_err} raised an error; flight wall time summed over workers {wall:.0f} s"
             + (f", this session's elapsed time {elapsed_s:.0f} s." if elapsed_s else "."), "",
             "Statistics are over the flights that completed (`failed` counts the others: "
             "impact, divergence, envelope (a stall) or an error). `baseline`: the median "
             "level-flight RMSE (RMS of the true surface along the flown path after the "
             "descent: what flying level at h_cal = h_d scores); a controller helps only "
             "where its RMSE is below it. `min clearance`: lowest true height above the "
             "local surface after the descent; `envelope exc.`: frames outside the flight "
             "envelope. IQR: 25th - 75th percentile (numpy linear "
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
        base = baseline_sentence(groups[cond])
        if base:
            lines += [base, ""]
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
