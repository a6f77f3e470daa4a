"""The tables of docs/realistic-seas.md from a `gcs campaign` run of docs/study-lift/spec.toml.

    .venv/bin/python scripts/study_report.py runs/study-lift > tables.md

Reads the campaign's store (``flights.jsonl``) and prints markdown: the median RMSE of every
law and height mode per condition beside the level-flight baseline, with the 95 % CI of the
median (the order-statistic interval of gcs_tools.experiments.stats); the lowest clearance;
the flights that did not complete; the envelope and actuator activity of the attitude laws;
and the paired NDO effect (``ndoab-lift`` minus ``bs-lift`` on the same seed and mode).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import defaultdict
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from gcs_tools.experiments.stats import stats
from seaskim.outcomes import Outcome

LIFT = ("ndoab-lift", "bs-lift", "tecs", "pid-lift")
PAPER = ("ndoab", "bs", "pid", "smc", "ndi", "eso", "ldo")
MODES = ("follow", "mean", "clearance")
ENCOUNTERS = ("head", "following")
LEVELS = (4, 5, 6, 7)

Row = dict[str, Any]


def load(out: Path) -> list[Row]:
    """The flights of a campaign's store: of a key's records the last (a re-flown error),
    and of the keys of one case (law, level, conditions, seed, scenario and height mode:
    the key but its parameter hash) the last stored, with a note on stderr. A store keeps
    every flight it ever flew, so a campaign flown again into it with other gains would
    otherwise be read beside the old one."""
    case: dict[tuple[str, str], Row] = {}  # the file is in the order flown: the last wins
    keys: set[str] = set()
    with open(out / "flights.jsonl") as f:
        for line in f:
            if line.strip():
                r = json.loads(line)
                keys.add(r["key"])
                case[(str(r["key"]).rsplit("-", 1)[0], str(r.get("height_mode", "follow")))] = r
    if len(case) < len(keys):
        print(f"{out}: {len(keys) - len(case)} flights set aside, each replaced by a later "
              "flight of the same case with other parameters", file=sys.stderr)
    return list(case.values())


def fmt(x: float | None, digits: int = 3) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def cell(values: Iterable[float | None]) -> str:
    st = stats(values)
    if st is None:
        return "-"
    ci = (f" [{fmt(st['ci_low'])}, {fmt(st['ci_high'])}]" if st["ci_low"] is not None
          else "")
    return fmt(st["median"]) + ci


def table(head: Sequence[str], body: Iterable[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in body]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out", type=Path, help="the campaign's --out directory")
    args = ap.parse_args()
    rows = load(args.out)
    by: dict[tuple[str, str, str, int], list[Row]] = defaultdict(list)
    for r in rows:
        by[(r["controller"], r.get("height_mode", "follow"), r["encounter"], r["sea_state"])
           ].append(r)
    conds = [(e, lv) for e in ENCOUNTERS for lv in LEVELS]
    cond_head = [f"{e} L{lv}" for e, lv in conds]
    cases = [(c, m) for c in LIFT for m in MODES] + [(c, "follow") for c in PAPER] + [
        (c, m) for c in PAPER for m in MODES[1:]]

    def done(c: str, m: str, e: str, lv: int) -> list[Row]:
        return [r for r in by[(c, m, e, lv)] if r["outcome"] == Outcome.COMPLETED]

    print(f"{len(rows)} flights read from {args.out / 'flights.jsonl'}.\n")
    print("### Issue 11's done-when cases: ndoab-lift (follow mode), seeds 0-7\n")
    body = []
    for e, lv in (("head", 7), ("following", 5), ("following", 7), ("head", 5)):
        lift = sorted((r for r in by[("ndoab-lift", "follow", e, lv)] if r["seed"] < 8),
                      key=lambda r: r["seed"])
        paper = [r for r in by[("ndoab", "follow", e, lv)] if r["seed"] < 8]
        ok = [r for r in lift if r["outcome"] == Outcome.COMPLETED]
        med = stats(r["rmse_m"] for r in ok)
        base = stats(r["level_flight_rmse_m"] for r in lift)
        ref = stats(r["rmse_m"] for r in paper if r["outcome"] == Outcome.COMPLETED)
        if med is None or base is None or ref is None:
            continue
        body.append([f"{e} L{lv}", f"{len(ok)}/{len(lift)}", fmt(med["median"]),
                     fmt(base["median"]), fmt(ref["median"]),
                     f"{med['median'] / ref['median']:.3f}",
                     fmt(max(r["envelope_excursion_frac"] for r in lift), 2),
                     " ".join(f"{r['rmse_m']:.2f}" for r in lift)])
    print(table(["case", "completed", "ndoab-lift median RMSE m", "baseline median m",
                 "ndoab median RMSE m", "ratio to ndoab", "envelope exc. max",
                 "ndoab-lift per seed m"], body) + "\n")
    print("### Median RMSE of h - h_d (m) over the seeds [95 % CI of the median]\n")
    base = ["level-flight baseline"] + [
        cell(r["level_flight_rmse_m"] for r in by[("ndoab-lift", "follow", e, lv)])
        for e, lv in conds]
    body = [base] + [[c if m == "follow" else f"{c} [{m}]"]
                     + [cell(r["rmse_m"] for r in done(c, m, e, lv)) for e, lv in conds]
                     for c, m in cases]
    print(table(["law [mode]", *cond_head], body) + "\n")

    print("### Median error of the height above the mean surface, RMS of h_cal - h_d (m) "
          "[95 % CI]\n")
    print("What modes mean and clearance hold (the waves' mean is 0); follow rows for "
          "comparison.\n")
    body = [[c if m == "follow" else f"{c} [{m}]"]
            + [cell(r.get("mean_surface_rmse_m") for r in done(c, m, e, lv)) for e, lv in conds]
            for c, m in cases]
    print(table(["law [mode]", *cond_head], body) + "\n")

    print("### Flights that did not complete (of those flown)\n")
    bad = []
    for c, m in cases:
        for e, lv in conds:
            rs = by[(c, m, e, lv)]
            n_bad = sum(r["outcome"] != Outcome.COMPLETED for r in rs)
            if n_bad:
                kinds: dict[str, int] = defaultdict(int)
                for r in rs:
                    if r["outcome"] != Outcome.COMPLETED:
                        kinds[r["outcome"]] += 1
                bad.append([c if m == "follow" else f"{c} [{m}]", f"{e} L{lv}",
                            f"{n_bad} of {len(rs)}",
                            ", ".join(f"{k} {v}" for k, v in sorted(kinds.items()))])
    print(table(["law [mode]", "condition", "not completed", "outcomes"], bad) if bad
          else "None.")
    print()

    print("### Lowest true clearance over the hold, all seeds (m; H_MIN = 5 m)\n")
    body = [[c if m == "follow" else f"{c} [{m}]"]
            + [fmt(min((r["min_clearance_m"] for r in done(c, m, e, lv)
                        if r["min_clearance_m"] is not None), default=None))
               for e, lv in conds] for c, m in cases if c in LIFT]
    print(table(["law [mode]", *cond_head], body) + "\n")

    print("### Attitude laws, follow mode: envelope and actuator activity (medians)\n")
    body = []
    for c in LIFT:
        for e, lv in conds:
            rs = done(c, "follow", e, lv)
            if not rs:
                continue
            body.append([c, f"{e} L{lv}",
                         fmt(max(r["envelope_excursion_frac"] for r in rs), 2),
                         cell(r["load_factor_rms"] for r in rs).split(" [")[0],
                         cell(r["elevator_rate_rms_deg_s"] for r in rs).split(" [")[0],
                         cell(r["mean_thrust_n"] for r in rs).split(" [")[0],
                         cell(r["elevator_saturated_frac"] for r in rs).split(" [")[0],
                         cell(r["thrust_saturated_frac"] for r in rs).split(" [")[0]])
    print(table(["law", "condition", "envelope exc. max", "load factor rms",
                 "elevator rate rms deg/s", "mean thrust N", "elevator sat.", "thrust sat."],
                body) + "\n")

    print("### The NDO's effect: RMSE(ndoab-lift) - RMSE(bs-lift), same seed and mode (m)\n")
    body = []
    for m in MODES:
        for e, lv in conds:
            a = {r["seed"]: r["rmse_m"] for r in done("ndoab-lift", m, e, lv)}
            b = {r["seed"]: r["rmse_m"] for r in done("bs-lift", m, e, lv)}
            diffs = [a[s] - b[s] for s in sorted(a.keys() & b.keys())]
            if not diffs:
                continue
            st = stats(diffs)
            assert st is not None
            helps = sum(d < 0.0 for d in diffs)
            ci = (f"[{st['ci_low']:+.3f}, {st['ci_high']:+.3f}]" if st["ci_low"] is not None
                  else "-")
            body.append([m, f"{e} L{lv}", f"{st['median']:+.3f}", ci,
                         f"{helps}/{len(diffs)}"])
    print(table(["mode", "condition", "median difference", "95 % CI of the median",
                 "seeds where the NDO helps"], body))


if __name__ == "__main__":
    main()
