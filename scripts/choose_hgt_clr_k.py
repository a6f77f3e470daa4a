"""Choose HGT_CLR_K (issue 11: ``--height-mode clearance`` keeps min_clearance_m >= H_MIN).

Flies ``gcs fly --preset realistic --height-mode clearance`` in-process, one flight at a time,
on seeds that are not the study's (the study uses 0-31), and appends one JSON line per flight
to OUT (flights already in OUT are not flown again). ``--final-h`` lowers the scenario's
commanded hold height (15 m in the study) so that the floor H_MIN + k Hs_est binds: the k
that keeps the clearance there keeps it for any higher command.

    .venv/bin/python scripts/choose_hgt_clr_k.py OUT --k 0.6 0.8 1.0 --final-h 5 \
        --seeds 1000 1001
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

from gcs_tools.commands import build_parser
from gcs_tools.commands.fly import spec_from_args
from gcs_tools.flight import fly

LAWS = ("ndoab-lift", "bs-lift", "tecs", "pid-lift")
LEVELS = (4, 5, 6, 7)
ENCOUNTERS = ("head", "following")


def table(out: Path) -> str:
    """Markdown: the lowest min_clearance_m over laws and seeds for each k and case, the
    flights below H_MIN (5 m) and the seeds flown (a flight flown twice counts once)."""
    rows: dict[tuple[object, ...], dict[str, object]] = {}
    for line in out.read_text().splitlines():
        r = json.loads(line)
        rows[(r["k"], r["final_h_m"], r["controller"], r["sea_level"], r["encounter"],
              r["seed"])] = r
    cases = [(lv, enc) for lv in LEVELS for enc in ENCOUNTERS]
    head = "| k | h_cmd (m) | " + " | ".join(f"L{lv} {enc}" for lv, enc in cases) + \
        " | lowest | flights below 5 m / flown | seeds |"
    lines = [head, "|" + "---|" * (len(cases) + 5)]
    for k, h in sorted({(key[0], key[1]) for key in rows}):
        sel = [r for key, r in rows.items() if key[0] == k and key[1] == h]
        cells = []
        for lv, enc in cases:
            v = [float(r["min_clearance_m"]) for r in sel  # type: ignore[arg-type]
                 if r["sea_level"] == lv and r["encounter"] == enc]
            cells.append(f"{min(v):.2f} ({len(v)})" if v else "-")
        lows = [float(r["min_clearance_m"]) for r in sel]  # type: ignore[arg-type]
        below = sum(x < 5.0 for x in lows)
        seeds = sorted({int(r["seed"]) for r in sel})  # type: ignore[call-overload]
        lines.append(f"| {k:g} | {h:g} | " + " | ".join(cells) +
                     f" | **{min(lows):.2f}** | {below} / {len(sel)} | "
                     f"{seeds[0]}-{seeds[-1]} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--table", action="store_true", help="print the table of OUT and exit")
    ap.add_argument("--k", type=float, nargs="+")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1000, 1001])
    ap.add_argument("--final-h", type=float, default=15.0, help="hold height h_cmd (m)")
    ap.add_argument("--laws", nargs="+", default=list(LAWS))
    ap.add_argument("--levels", type=int, nargs="+", default=list(LEVELS))
    ap.add_argument("--encounters", nargs="+", default=list(ENCOUNTERS))
    a = ap.parse_args()
    if a.table:
        print(table(a.out))
        return
    if not a.k:
        ap.error("--k is required (or --table)")
    done = set()
    if a.out.exists():
        for line in a.out.read_text().splitlines():
            r = json.loads(line)
            done.add((r["k"], r["final_h_m"], r["controller"], r["sea_level"], r["encounter"],
                      r["seed"]))
    with a.out.open("a") as f:
        for k in a.k:
            for law in a.laws:
                for level in a.levels:
                    for enc in a.encounters:
                        for seed in a.seeds:
                            key = (k, a.final_h, law, level, enc, seed)
                            if key in done:
                                continue
                            args = build_parser().parse_args([
                                "fly", "--controller", law, "--preset", "realistic",
                                "--encounter", enc, "--sea-state", str(level),
                                "--seed", str(seed), "--height-mode", "clearance"])
                            spec = spec_from_args(args)
                            spec = spec.with_(
                                scenario=replace(spec.scenario, final_h_m=a.final_h),
                                params=(*spec.params, ("HGT_CLR_K", k)))
                            t0 = time.perf_counter()
                            res = fly(spec)
                            m = res.metrics()
                            row = {"k": k, "final_h_m": a.final_h, "controller": law,
                                   "sea_level": level, "encounter": enc, "seed": seed,
                                   "outcome": str(m["outcome"]),
                                   "min_clearance_m": m["min_clearance_m"],
                                   "below_clearance_frac": m["below_clearance_frac"],
                                   "rmse_m": m["rmse_m"],
                                   "hs_est_end_m": float(res.series["hs_est_m"][-1])
                                   if "hs_est_m" in res.series else None,
                                   "wall_s": round(time.perf_counter() - t0, 2)}
                            f.write(json.dumps(row) + "\n")
                            f.flush()
                            print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
