"""The tables of docs/honest-seas.md from the `gcs campaign` runs of docs/honest-seas/*.toml.

    .venv/bin/python scripts/honest_report.py runs/honest-seas [more study dirs] \
        [--clearance runs/honest-seas-clearance ...] [--sweeps runs/honest-seas-sweeps] \
        > tables.md

Reads each campaign's store (``flights.jsonl``) and prints markdown: issue 22's done-when
cells; per level and heading, every law's median RMSE with the 95 % CI of the median (the
order-statistic interval of gcs_tools.experiments.stats) beside the level-flight baseline,
which law is best and whether ndoab-lift is best or CI-tied with it; the same in mean mode;
the clearance-mode flights (h_cmd = H_MIN) against H_MIN; envelope and actuator activity;
the paper's thrust laws; the flights refused for want of headway; the sensitivity sweeps.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
from study_report import Row, fmt, load, table  # scripts/: the campaign store's readers

from gcs_tools.experiments.stats import stats
from seaskim.outcomes import Outcome

LIFT = ("ndoab-lift", "bs-lift", "tecs", "pid-lift")
PAPER = ("ndoab", "bs", "pid", "smc", "ndi", "eso", "ldo")
LEVELS = (4, 5, 6, 7)
HEADINGS = (180.0, 135.0, 90.0, 45.0, 0.0)
H_MIN_M = 5.0


def refused(r: Row) -> bool:
    return bool(r.get("error")) and "headway" in str(r["error"])


def completed(rows: Iterable[Row]) -> list[Row]:
    return [r for r in rows if r["outcome"] == Outcome.COMPLETED]


def by_cell(rows: Iterable[Row]) -> dict[tuple[str, str, int, float], list[Row]]:
    out: dict[tuple[str, str, int, float], list[Row]] = defaultdict(list)
    for r in rows:
        out[(r["controller"], r.get("height_mode", "follow"), r["sea_state"],
             float(r["heading_deg"]))].append(r)
    return out


def rank_cell(cell: dict[str, list[Row]]) -> tuple[str | None, bool | None, dict[str, Any]]:
    """(the best law, ndoab-lift best or CI-tied with it, each law's stats) of one cell;
    a law is ranked if at least half of its flights completed."""
    st = {law: stats(r["rmse_m"] for r in completed(rows)) for law, rows in cell.items()}
    ok = {law: s for law, s in st.items()
          if s is not None and 2 * s["n"] >= len([r for r in cell[law] if not refused(r)])}
    if not ok:
        return None, None, st
    best = min(ok, key=lambda law: ok[law]["median"])
    if "ndoab-lift" not in ok:
        return best, False, st
    b, n = ok[best], ok["ndoab-lift"]
    tied = best == "ndoab-lift" or (b["ci_high"] is not None and n["ci_low"] is not None
                                    and n["ci_low"] <= b["ci_high"])
    return best, tied, st


def mode_table(cells: dict[tuple[str, str, int, float], list[Row]], mode: str) -> str:
    """Per level and heading: each lift law's completed/flown and median [CI], the baseline,
    the best law; then the count of cells where ndoab-lift is best or tied."""
    body, wins, ranked = [], 0, 0
    for lv in LEVELS:
        for hd in HEADINGS:
            cell = {law: cells.get((law, mode, lv, hd), []) for law in LIFT}
            flown = [r for rows in cell.values() for r in rows if not refused(r)]
            if not flown:
                body.append([str(lv), f"{hd:.0f}", "refused: no headway", "", "", "", "", "",
                             ""])
                continue
            best, tied, st = rank_cell(cell)
            base = stats(r["level_flight_rmse_m"] for r in completed(flown))
            row = [str(lv), f"{hd:.0f}", fmt(base["median"]) if base else "-"]
            for law in LIFT:
                s, n = st[law], len([r for r in cell[law] if not refused(r)])
                if s is None:
                    row.append(f"0/{n}")
                    continue
                ci = (f" [{fmt(s['ci_low'])}, {fmt(s['ci_high'])}]" if s["ci_low"] is not None
                      else "")
                row.append(f"{s['n']}/{n}: {fmt(s['median'])}{ci}")
            row += [best or "-", "-" if tied is None else ("yes" if tied else "no")]
            if tied is not None:
                ranked += 1
                wins += bool(tied)
            body.append(row)
    head = ["level", "heading", "baseline m", *LIFT, "best", "ndoab-lift best or tied"]
    return (table(head, body) + f"\n\nndoab-lift best or CI-tied with the best in {wins} of "
            f"{ranked} ranked cells ({100 * wins / max(ranked, 1):.0f} %).\n")


def done_when(cells: dict[tuple[str, str, int, float], list[Row]]) -> str:
    """Issue 22's first done-when: ndoab-lift, follow mode, seeds 0-7, levels 5 and 7,
    headings 180 / 135 / 90 / 0."""
    body = []
    for lv in (5, 7):
        for hd in (180.0, 135.0, 90.0, 0.0):
            rows = [r for r in cells.get(("ndoab-lift", "follow", lv, hd), []) if r["seed"] < 8]
            if rows and all(refused(r) for r in rows):
                body.append([str(lv), f"{hd:.0f}", "refused (no headway)", "", "", "", ""])
                continue
            ok = completed(rows)
            env = sum(r["outcome"] == Outcome.ENVELOPE for r in rows)
            med = stats(r["rmse_m"] for r in ok)
            base = stats(r["level_flight_rmse_m"] for r in ok)
            passed = (med is not None and base is not None and env == 0
                      and len(ok) == len(rows) and med["median"] < base["median"])
            body.append([str(lv), f"{hd:.0f}", f"{len(ok)}/{len(rows)}", str(env),
                         fmt(med["median"]) if med else "-",
                         fmt(base["median"]) if base else "-", "yes" if passed else "no"])
    return table(["level", "heading", "completed", "envelope", "median rmse_m",
                  "median level_flight_rmse_m", "met"], body) + "\n"


def activity(cells: dict[tuple[str, str, int, float], list[Row]], mode: str) -> str:
    """Per law and level (all headings): stalls, elevator rate, thrust at its limit, load
    factor and the envelope excursions (medians over the completed flights)."""
    body = []
    for law in LIFT:
        for lv in LEVELS:
            rows = [r for hd in HEADINGS for r in cells.get((law, mode, lv, hd), [])
                    if not refused(r)]
            ok = completed(rows)

            def med(key: str, rows: list[Row] = ok) -> str:
                v = [r[key] for r in rows if r.get(key) is not None]
                return fmt(float(np.median(v))) if v else "-"

            body.append([law, str(lv), f"{len(ok)}/{len(rows)}",
                         str(sum(r["outcome"] == Outcome.ENVELOPE for r in rows)),
                         str(sum(r["outcome"] == Outcome.IMPACT for r in rows)),
                         med("elevator_rate_rms_deg_s"), med("thrust_saturated_frac"),
                         med("load_factor_rms"), med("envelope_excursion_frac"),
                         med("min_clearance_m")])
    return table(["law", "level", "completed", "stalls (envelope)", "impacts",
                  "elevator rate rms deg/s", "thrust at limit frac", "load factor rms",
                  "envelope excursion frac", "min clearance m"], body) + "\n"


def clearance(rows: list[Row]) -> str:
    """Clearance mode, h_cmd = H_MIN: per law and level, the lowest clearance of any flight
    against H_MIN."""
    body = []
    for law in (*LIFT, *PAPER):
        for lv in LEVELS:
            rs = [r for r in rows if r["controller"] == law and r["sea_state"] == lv
                  and not refused(r)]
            if not rs:
                continue
            ok = completed(rs)
            clr = [r["min_clearance_m"] for r in ok if r.get("min_clearance_m") is not None]
            below = sum(c < H_MIN_M for c in clr)
            body.append([law, str(lv), f"{len(ok)}/{len(rs)}",
                         fmt(min(clr)) if clr else "-",
                         fmt(float(np.median(clr))) if clr else "-", str(below)])
    return table(["law", "level", "completed", "lowest min clearance m",
                  "median min clearance m", f"flights below H_MIN ({H_MIN_M:g} m)"], body) + "\n"


def paper_laws(cells: dict[tuple[str, str, int, float], list[Row]]) -> str:
    body = []
    for law in PAPER:
        row = [law]
        for lv in LEVELS:
            rows = [r for m in ("follow", "mean") for hd in HEADINGS
                    for r in cells.get((law, m, lv, hd), []) if not refused(r)]
            row.append(f"{len(completed(rows))}/{len(rows)}")
        body.append(row)
    return table(["law (follow + mean)", *(f"L{lv} completed" for lv in LEVELS)], body) + "\n"


def sweeps(rows: list[Row]) -> str:
    """Per sweep setting, law and level (headings pooled): completed flights and the median of
    each flight's rmse / level-flight baseline (a flight refused before it flew, e.g. a
    dispersed airframe that cannot trim, counts as flown and not completed)."""
    settings = sorted({r["scenario"].rsplit("-heading-", 1)[0] for r in rows})
    laws = [law for law in LIFT if any(r["controller"] == law for r in rows)]
    body = []
    for s in settings:
        for law in laws:
            row = [s, law]
            for lv in LEVELS:
                rs = [r for r in rows if r["scenario"].startswith(s + "-heading-")
                      and r["controller"] == law and r["sea_state"] == lv and not refused(r)]
                ok = [r for r in completed(rs) if r["level_flight_rmse_m"]]
                ratio = [r["rmse_m"] / r["level_flight_rmse_m"] for r in ok]
                row.append(f"{len(ok)}/{len(rs)}: {fmt(float(np.median(ratio)))}" if ratio
                           else f"0/{len(rs)}")
            body.append(row)
    return table(["setting", "law", *(f"L{lv}" for lv in LEVELS)], body) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("study", type=Path, nargs="+",
                    help="docs/honest-seas/study.toml's --out directory (or several: the "
                         "same study flown in parts, e.g. by --controllers)")
    ap.add_argument("--clearance", type=Path, nargs="+",
                    help="study-clearance.toml's --out directory (or several)")
    ap.add_argument("--sweeps", type=Path, help="sweeps.toml's --out directory")
    a = ap.parse_args()
    rows = [r for d in a.study for r in load(d)]
    cells = by_cell(rows)
    print(f"{len(rows)} flights read from " + ", ".join(str(d) for d in a.study) + ".\n")
    print("### Issue 22's done-when: ndoab-lift, follow mode, seeds 0-7\n")
    print(done_when(cells))
    for mode in ("follow", "mean"):
        print(f"### {mode} mode: completed / flown, median RMSE m [95 % CI of the median]\n")
        print(mode_table(cells, mode))
    print("### Envelope and actuators, follow mode (all headings pooled)\n")
    print(activity(cells, "follow"))
    print("### The paper's thrust-channel laws (26 N engine)\n")
    print(paper_laws(cells))
    refusals = sorted({(r["sea_state"], r["heading_deg"]) for r in rows if refused(r)})
    print("### Refused: no headway\n")
    print(", ".join(f"L{lv} heading {hd:.0f}" for lv, hd in refusals) or "none", "\n")
    if a.clearance:
        crow = [r for d in a.clearance for r in load(d)]
        print(f"### Clearance mode, h_cmd = H_MIN ({len(crow)} flights)\n")
        print(clearance(crow))
    if a.sweeps:
        srow = load(a.sweeps)
        print(f"### Sensitivity sweeps ({len(srow)} flights): completed / flown, median "
              "rmse / baseline\n")
        print(sweeps(srow))


if __name__ == "__main__":
    main()
