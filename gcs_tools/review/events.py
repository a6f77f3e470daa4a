"""The flight's events and its mode lane, from the scenario and the outcome (no rerun)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from autopilot.failsafes import change_texts
from autopilot.reference import PaperScenario
from autopilot.vehicle import failsafe_changes
from gcs_tools.review.plots import Event
from seaskim.outcomes import Outcome


def scheduled_events(scenario: PaperScenario, t_end_s: float,
                     start_text: str = "flight start") -> list[Event]:
    """What the scenario schedules, up to ``t_end_s``: flight start, descent start and end."""
    ev: list[Event] = [(0.0, "INFO", start_text)]
    if t_end_s >= scenario.cruise_s:
        ev.append((scenario.cruise_s, "INFO",
                   f"descent start: h_d {scenario.initial_h_m:g} m -> {scenario.final_h_m:g} m "
                   f"over {scenario.descent_s:g} s"))
    if t_end_s >= scenario.cruise_s + scenario.descent_s:
        ev.append((scenario.cruise_s + scenario.descent_s, "INFO",
                   f"descent end: holding h_d = {scenario.final_h_m:g} m"))
    return ev


def flight_events(scenario: PaperScenario, t_end_s: float, outcome: str,
                  summary: dict[str, Any] | None = None, start_text: str = "flight start",
                  extra: Iterable[Event] = ()) -> list[Event]:
    """The scheduled events reached, the end with its outcome and, for an impact or a lost
    link, that event; plus ``extra`` (later: commands, ACKs, parameter changes)."""
    s = summary or {}
    ev = scheduled_events(scenario, t_end_s, start_text)
    if outcome == Outcome.IMPACT:
        ev.append((t_end_s, "CRITICAL", f"IMPACT with the sea surface at t = {t_end_s:.2f} s"))
    elif outcome == Outcome.LINK_LOST:
        ev.append((t_end_s, "ERROR", f"LINK LOST on the plant link at t = {t_end_s:.2f} s"))
    elif outcome != Outcome.COMPLETED:
        ev.append((t_end_s, "ERROR", f"{outcome.replace('_', ' ')} at t = {t_end_s:.2f} s"))
    text = f"end: {outcome.upper()} after {t_end_s:.2f} s"
    if isinstance(s.get("accuracy"), float) and math.isfinite(s.get("rmse_m", math.inf)):
        text += (f"; accuracy (3 % band) {100 * s['accuracy']:.2f} %, RMSE "
                 f"{s['rmse_m']:.4f} m, max |h - h_d| {s['max_error_m']:.4f} m")
    ev.append((t_end_s, "INFO" if outcome == Outcome.COMPLETED else "ERROR", text))
    ev.extend(extra)
    return sorted(ev, key=lambda e: e[0])


_LEVELS = {0: "EMERGENCY", 1: "ALERT", 2: "CRITICAL", 3: "ERROR", 4: "WARNING", 5: "NOTICE",
           6: "INFO", 7: "DEBUG"}  # MAV_SEVERITY's names, as the tlog's events have them


def failsafe_events(series: Mapping[str, Any], params: Mapping[str, float],
                    events: Iterable[Event] = ()) -> list[Event]:
    """The event lane's failsafe rows from a flight's ``failsafe`` column (each began and
    ended, with the vehicle's STATUSTEXT: autopilot/failsafes.py); none if ``events``
    already has the vehicle's own (a two-process flight's tlog)."""
    if "failsafe" not in series or any("FAILSAFE" in text for _, _, text in events):
        return []
    out: list[Event] = []
    prev = 0
    for change in failsafe_changes(series["t_s"], series["failsafe"]):
        out += [(change.t_s, _LEVELS.get(sev, "INFO"), text)
                for sev, text in change_texts(prev, change.failsafe, params)]
        prev = change.failsafe
    return out


def mode_changes(scenario: PaperScenario, t_end_s: float, outcome: str,
                 events: Iterable[Event] = ()) -> list[tuple[float, str]]:
    """The mode lane: AUTO's scenario phases (cruise, descent, hold), any "mode X" event (a
    GUIDED stretch suspends the phases), and the outcome when it is not a completion."""
    phases = [(0.0, "cruise"), (scenario.cruise_s, "descent"),
              (scenario.cruise_s + scenario.descent_s, "hold")]
    marks: list[tuple[float, int, str]] = [(t, 0, p) for t, p in phases if t <= t_end_s]
    marks += [(t, 1, text.split()[1]) for t, _, text in events
              if text.startswith("mode ") and len(text.split()) > 1]
    marks.sort(key=lambda m: (m[0], m[1]))
    out: list[tuple[float, str]] = []
    mode, phase = "AUTO", "cruise"
    for t, kind, v in marks:
        if kind == 0:
            phase = v
        else:
            mode = v
        state = f"AUTO: {phase}" if mode == "AUTO" else mode
        if not out or out[-1][1] != state:
            out.append((t, state))
    if outcome != Outcome.COMPLETED:
        out.append((t_end_s, outcome.upper()))
    return out
