"""A finished ``gcs sim`` flight: its outcome from the two exit codes, ``summary.json`` (the
merged records' metrics and the processes' counters) and the printed summary."""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

from autopilot.params import ParamSet
from autopilot.reference import PaperScenario
from gcs_tools.flight.records import record_metrics
from gcs_tools.jsonio import json_default, load_json
from gcs_tools.sitl.settings import checked_params
from seaskim.airframe import AirframeParams
from seaskim.outcomes import EXIT_OUTCOME, ExitCode, Outcome, exit_code
from seaskim.procutil import write_text_atomic
from sitl_plant.honest import honest_settings
from sitl_plant.process import TRUTH_COLUMNS

AUTOPILOT_STOPPED = (0, -signal.SIGTERM)
"""The autopilot's exit codes of a flight that went well (it exits, or gcs sim stops it)."""


def outcome_of(plant_code: int | None, ap_code: int | None) -> Outcome:
    """The flight's outcome from the two processes' exit codes (None: still running)."""
    if ExitCode.WRITE_FAILED in (plant_code, ap_code):
        return Outcome.OUTPUT_ERROR  # a full disk, not a dead process (it said which file)
    outcome = EXIT_OUTCOME.get(plant_code if plant_code is not None else -1,
                               Outcome.PLANT_DIED)
    if outcome == Outcome.COMPLETED and ap_code == ExitCode.LINK_LOST:
        # the plant flew to the end, then the autopilot's link timeout (0.5 s paced) ran out
        # before gcs stopped it (a slow exit of the plant on a busy machine): no death. An
        # autopilot gone earlier leaves the plant without replies: link_lost, not completed
        return outcome
    if (outcome in (Outcome.COMPLETED, Outcome.LINK_LOST) and ap_code is not None
            and ap_code not in AUTOPILOT_STOPPED):
        outcome = Outcome.AUTOPILOT_DIED
    return outcome


def summarise(args: argparse.Namespace, out: Path, plant_code: int | None,
              ap_code: int | None, wall_s: float, interrupted: bool = False) -> int:
    """Write OUT/summary.json, print the summary; the flight's exit code.

    ``interrupted`` (a stop signal before the flight ended): outcome ``interrupted``, exit
    130, the metrics of the frames flown so far; before the first frame (the plant's truth
    record absent or empty) no metrics at all, ``sim_time_s`` 0 and ``steps`` 0."""
    plant_sum = load_json(out / "plant_summary.json")
    ap_sum = load_json(out / "autopilot_summary.json")
    outcome = Outcome.INTERRUPTED if interrupted else outcome_of(plant_code, ap_code)
    summary: dict[str, Any] = {"outcome": outcome, "plant_exit_code": plant_code,
                               "autopilot_exit_code": ap_code}
    flown = not interrupted or _has_rows(out / "plant_truth.f64")
    try:
        if flown:
            # block by block: the memory does not grow with the flight (issue 24 item 6)
            t_max = honest_settings(args, args.preset, args.sea_state).thrust_max_n
            summary |= record_metrics(
                out, outcome, PaperScenario(duration_s=args.duration).descent_end_s,
                ParamSet(checked_params(args))["H_MIN"],
                airframe=None if t_max is None else replace(AirframeParams(),
                                                            thrust_max_n=t_max))
    except (OSError, ValueError, KeyError) as e:
        summary["error"] = f"could not read the flight records: {e}"
        flown = False
    summary |= {
        "controller": args.controller, "sea_state": args.sea_state, "preset": args.preset,
        "encounter": args.encounter, "seed": args.seed,
        "sim_time_s": plant_sum.get("sim_time_s", 0.0) if flown else 0.0,
        "wall_time_s": wall_s, "plant_wall_time_s": plant_sum.get("wall_time_s"),
        "steps": plant_sum.get("frames", 0) if flown else 0,
        "rtf": plant_sum.get("rtf", 0.0) if flown else 0.0,
        "retransmits": plant_sum.get("retransmits", 0),
        "dropped_datagrams": plant_sum.get("dropped_datagrams", 0)
        + ap_sum.get("dropped_datagrams", 0),
        "duplicates_answered": ap_sum.get("duplicates", 0),
        "stale_replies": plant_sum.get("stale_replies", 0),
        "late_frames": plant_sum.get("late_frames", 0),
        "injected": plant_sum.get("injected", {}),
        "faults": plant_sum.get("faults", []),
        "failsafe_events": ap_sum.get("failsafe_events", 0),
        "failsafe_first_s": ap_sum.get("failsafe_first_s"),
        "failsafe_kinds": ap_sum.get("failsafe_kinds", ""),
        "radar_rejected": ap_sum.get("radar_rejected", 0),
        "radar_rejected_first_s": ap_sum.get("radar_rejected_first_s"),
        "outcome": outcome,
    }
    summary["diverged"] = outcome != Outcome.COMPLETED
    path = out / "summary.json"
    try:
        write_text_atomic(path, json.dumps(summary, indent=2, default=json_default))
    except OSError as e:  # disk full, no permission: the records written so far stay
        print(f"gcs sim: error: cannot write {path}: {e.strerror or e} (exit "
              f"{int(ExitCode.WRITE_FAILED)}; the flight's records stay readable)",
              file=sys.stderr, flush=True)
        return ExitCode.WRITE_FAILED
    _print_summary(summary, out)
    return exit_code(outcome)


def _has_rows(path: Path) -> bool:
    """Whether the truth record at ``path`` holds a whole row (a frame was flown)."""
    try:
        return path.stat().st_size >= 8 * len(TRUTH_COLUMNS)
    except OSError:
        return False


def describe_exit(code: int | None) -> str:
    """"exited with code N" or "was killed by SIGNAME"."""
    if code is not None and code < 0:
        return f"was killed by {signal.Signals(-code).name}"
    return f"exited with code {code}"


def _print_summary(s: dict[str, Any], out: Path) -> None:
    print(f"\nSITL flight {s['controller']} / sea level {s['sea_state']} ({s['preset']}, "
          f"{s['encounter']}) seed {s['seed']}: {s['outcome'].upper()}")
    if "accuracy" in s:
        print(f"  accuracy (3 % band) {100 * s['accuracy']:.2f} %   RMSE {s['rmse_m']:.4f} m   "
              f"max |h - h_d| {s['max_error_m']:.4f} m")
        print(f"  thrust saturated {100 * s['thrust_saturated_frac']:.2f} %   elevator "
              f"saturated {100 * s['elevator_saturated_frac']:.2f} %")
    if "level_flight_rmse_m" in s:
        print(f"  level flight would score RMSE {s['level_flight_rmse_m']:.4f} m   min clearance "
              f"{s['min_clearance_m']:.2f} m   outside the envelope "
              f"{100 * s['envelope_excursion_frac']:.2f} %")
    print(f"  {s['sim_time_s']:.1f} s simulated in {s['wall_time_s']:.2f} s wall "
          f"({s['rtf']:.0f}x real time in the loop), {s['steps']} frames, "
          f"{s['retransmits']} retransmits, {s['dropped_datagrams']} dropped datagrams")
    files = sorted(p.name for p in out.iterdir() if p.is_file())
    print(f"  files in {out}{os.sep}: {', '.join(files)}")

