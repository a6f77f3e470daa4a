"""Issue 24 item 3: the fault campaign's specs and its one-page answer (docs/fault-campaign.md).

    .venv/bin/python scripts/fault_campaign.py spec      # writes docs/faults/campaign.toml and
                                                         #   docs/faults/clean.toml
    .venv/bin/gcs campaign docs/faults/campaign.toml --jobs 2 --out runs/fault-campaign
    .venv/bin/gcs campaign docs/faults/clean.toml --jobs 2 --out runs/fault-clean
    .venv/bin/python scripts/fault_campaign.py report runs/fault-campaign runs/fault-clean

The faulty grid: every fault kind (sitl_plant.faults.KINDS, each at its default VALUE, from its
onset to the end of the flight, and the elevator stuck hard over at +30 and -30 deg) x two
onsets (150 s and 220 s, in the hold at 15 m) x levels 4-7 x three headings (180 head seas, 90
beam, 0 following) x seeds x three arms: the failsafes off (the defaults), the sensor failsafes
(FS_RADAR_ENABLE 1: the radar's and the INS's) and all of them (FS_ENVL_ENABLE 1 too), ndoab-
lift on the realistic preset (the honest plant), 300 s flights. The clean grid: no fault,
levels 4-7 x five headings x 50 seeds x the same three arms.

The report reads each run's ``flights.jsonl`` (the store: one JSON row per flight) and prints
markdown: per arm and fault kind, the flights that reached the onset, their outcomes
(impact, envelope stall, completed), the lowest clearance, the detection time (the kind's
failsafe's first onset after the fault's, or the first radar return judged unhealthy for
spikes) and, for the clean grid, the false alarms.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

import tomli_w

ROOT = Path(__file__).resolve().parents[1]
FAULTS: dict[str, str] = {
    **{k: k + ":{onset}" for k in ("radar-stuck", "radar-bias", "radar-drift", "radar-spikes",
                                   "radar-loss", "ins-jump", "ins-drift", "elevator-stuck",
                                   "elevator-slow", "engine-out")},
    "elevator-stuck+30": "elevator-stuck:{onset}:0:30",  # hard over, each way
    "elevator-stuck-30": "elevator-stuck:{onset}:0:-30",
}
"""Each fault flown (a label: its --fault flag, at the kind's default VALUE unless given)."""
KINDS = tuple(FAULTS)
SENSOR_KINDS = KINDS[:7]
"""The kinds a failsafe can act on (the radar's and the INS's)."""
ONSETS_S = (150.0, 220.0)
HEADINGS_DEG = (180.0, 90.0, 0.0)
CLEAN_HEADINGS_DEG = (180.0, 135.0, 90.0, 45.0, 0.0)
ARMS: dict[str, dict[str, int]] = {
    "off": {},
    "sensors": {"FS_RADAR_ENABLE": 1},
    "all": {"FS_RADAR_ENABLE": 1, "FS_ENVL_ENABLE": 1},
}
DURATION_S = 300.0
GRID = {"controllers": ["ndoab-lift"], "sea_states": [4, 5, 6, 7],
        "conditions": [{"preset": "realistic", "encounter": "head"}]}
FAULTY_SEEDS = 5
CLEAN_SEEDS = 50
"""Seeds 0-49 of the clean grid: 4 levels x 5 headings x 50 = 1,000 flights an arm."""


def _scenario(name: str, heading: float, arm: str, faults: list[str]) -> dict[str, Any]:
    sc: dict[str, Any] = {"name": name, "duration_s": DURATION_S, "heading_deg": heading,
                          "faults": faults}
    if ARMS[arm]:
        sc["params"] = ARMS[arm]
    return sc


def specs() -> dict[str, dict[str, Any]]:
    """The two campaign documents (as ``gcs campaign`` reads them)."""
    faulty = [_scenario(f"{kind}@{onset:g}-h{heading:g}-{arm}", heading, arm,
                        [FAULTS[kind].format(onset=f"{onset:g}")])
              for kind in KINDS for onset in ONSETS_S for heading in HEADINGS_DEG
              for arm in ARMS]
    clean = [_scenario(f"clean-h{heading:g}-{arm}", heading, arm, [])
             for heading in CLEAN_HEADINGS_DEG for arm in ARMS]
    return {"campaign": {"grid": GRID | {"seeds": FAULTY_SEEDS}, "scenario": faulty},
            "clean": {"grid": GRID | {"seeds": CLEAN_SEEDS}, "scenario": clean}}


HEADER = {
    "campaign": "# The fault campaign (issue 24 item 3, docs/fault-campaign.md): written by\n"
                "#     .venv/bin/python scripts/fault_campaign.py spec\n"
                "# run with\n"
                "#     .venv/bin/gcs campaign docs/faults/campaign.toml --jobs 2 "
                "--out runs/fault-campaign\n",
    "clean": "# The clean flights of the fault campaign (false alarms; docs/fault-campaign.md):\n"
             "# written by scripts/fault_campaign.py spec, run with\n"
             "#     .venv/bin/gcs campaign docs/faults/clean.toml --jobs 2 "
             "--out runs/fault-clean\n",
}


def write_specs() -> None:
    out = ROOT / "docs" / "faults"
    out.mkdir(parents=True, exist_ok=True)
    for name, doc in specs().items():
        (out / f"{name}.toml").write_text(HEADER[name] + tomli_w.dumps(doc))
        print(f"wrote docs/faults/{name}.toml: {len(doc['scenario'])} scenarios")


# ---- the report ----------------------------------------------------------------------------
def _rows(run: Path) -> list[dict[str, Any]]:
    rows: dict[str, dict[str, Any]] = {}
    with (run / "flights.jsonl").open() as f:
        for line in f:
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            rows[row["key"]] = row
    return list(rows.values())


def _parts(scenario: str) -> tuple[str, float, float, str]:
    """(kind, onset, heading, arm) of a faulty scenario's name."""
    kind, rest = scenario.split("@")
    onset, heading, arm = rest.split("-")
    return kind, float(onset), float(heading[1:]), arm


def _kinds(text: str | None) -> dict[str, float]:
    out: dict[str, float] = {}
    for part in (text or "").split(";"):
        if part:
            k, t = part.split(":")
            out[k] = float(t)
    return out


def _detection(row: dict[str, Any], kind: str, onset: float) -> float | None:
    """The time from the onset to the failsafe of the fault's sensor (radar or INS), or to
    the first return judged unhealthy for spikes (which start no failsafe); None: none."""
    if kind == "radar-spikes":
        t = row.get("radar_rejected_first_s")
        return t - onset if t is not None and t >= onset else None
    sensor = "ins" if kind.startswith("ins") else "radar"
    t = _kinds(row.get("failsafe_kinds")).get(sensor)
    return t - onset if t is not None and t >= onset else None


def _finite(x: Any) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


def _fmt(x: float | None, spec: str = ".2f") -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def _pct(values: list[float], q: float) -> float | None:
    if not values:
        return None
    values = sorted(values)
    return values[min(len(values) - 1, int(round(q * (len(values) - 1))))]


def report_faulty(rows: list[dict[str, Any]]) -> str:
    cells: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    errors: dict[str, int] = defaultdict(int)
    for r in rows:
        kind, onset, _, arm = _parts(r["scenario"])
        if r["outcome"] == "error":  # not flown (a headwind it cannot fly into)
            errors[(r.get("error") or "")[:60]] += 1
            continue
        if r["sim_time_s"] < onset:  # ended (a gust stall) before its fault began
            cells[(kind, arm + "#early")].append(r)
            continue
        r = dict(r, _onset=onset, _kind=kind)
        cells[(kind, arm)].append(r)
    lines = ["| fault | arm | flights (early end) | impact | envelope | completed | min clr "
             "m (p5) | detected | detection s (median, max) | false before onset | "
             "max from command m (p95, max) | > 10 m for > 2 s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for kind in KINDS:
        for arm in ARMS:
            rs = cells.get((kind, arm), [])
            early = len(cells.get((kind, arm + "#early"), []))
            if not rs:
                continue
            out = [r["outcome"] for r in rs]
            clr = [r["min_clearance_m"] for r in rs if _finite(r.get("min_clearance_m"))]
            det = [d for d in (_detection(r, kind, r["_onset"]) for r in rs) if d is not None]
            before = sum(1 for r in rs if any(
                t < r["_onset"] for k, t in _kinds(r.get("failsafe_kinds")).items()
                if k in ("radar", "ins")))
            cmd = [r["cmd_error_max_m"] for r in rs if _finite(r.get("cmd_error_max_m"))]
            far = sum(1 for r in rs if (r.get("cmd_error_over_10m_s") or 0.0) > 2.0)
            lines.append(
                f"| {kind} | {arm} | {len(rs)} ({early}) | {out.count('impact')} | "
                f"{out.count('envelope')} | {out.count('completed')} | "
                f"{_fmt(min(clr) if clr else None)} ({_fmt(_pct(clr, 0.05))}) | "
                f"{len(det) if arm != 'off' else '-'} | "
                f"{_fmt(statistics.median(det)) if det else '-'}, {_fmt(max(det) if det else None)}"
                f" | {before if arm != 'off' else '-'} | {_fmt(_pct(cmd, 0.95), '.1f')}, "
                f"{_fmt(max(cmd) if cmd else None, '.1f')} | {far} |")
    lines += [f"\nnot flown: {n} ({e}...)" for e, n in errors.items()]
    return "\n".join(lines)


def report_clean(rows: list[dict[str, Any]]) -> str:
    by_arm: dict[str, list[dict[str, Any]]] = defaultdict(list)
    errors = 0
    for r in rows:
        if r["outcome"] != "error":
            by_arm[r["scenario"].rsplit("-", 1)[1]].append(r)
        else:
            errors += 1
    lines = ["| arm | flights | completed | envelope | impact | sensor failsafes (radar, "
             "INS) | radar returns rejected | envelope protections (flights) |",
             "|---|---|---|---|---|---|---|---|"]
    for arm in ARMS:
        rs = by_arm.get(arm, [])
        if not rs:
            continue
        out = [r["outcome"] for r in rs]
        ks = [_kinds(r.get("failsafe_kinds")) for r in rs]
        radar = sum(1 for k in ks if "radar" in k)
        ins = sum(1 for k in ks if "ins" in k)
        env = sum(1 for k in ks if "envelope" in k)
        rej = sum(int(r.get("radar_rejected") or 0) for r in rs)
        lines.append(f"| {arm} | {len(rs)} | {out.count('completed')} | "
                     f"{out.count('envelope')} | {out.count('impact')} | {radar}, {ins} | {rej} | "
                     f"{env} |")
    clr = {arm: sorted(r["min_clearance_m"] for r in rs if _finite(r.get("min_clearance_m")))
           for arm, rs in by_arm.items()}
    lines.append("")
    lines += [f"{arm}: min clearance p5 {_fmt(_pct(c, 0.05))} m, median "
              f"{_fmt(_pct(c, 0.5))} m" for arm, c in clr.items()]
    lines.append(f"not flown (errors, e.g. no headway at level 7 into a 180 deg sea): {errors}")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("spec", help="write docs/faults/campaign.toml and clean.toml")
    rp = sub.add_parser("report", help="the markdown tables of two runs")
    rp.add_argument("faulty", type=Path)
    rp.add_argument("clean", type=Path, nargs="?")
    args = ap.parse_args()
    if args.cmd == "spec":
        write_specs()
        return 0
    print(report_faulty(_rows(args.faulty)))
    if args.clean is not None:
        print()
        print(report_clean(_rows(args.clean)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
