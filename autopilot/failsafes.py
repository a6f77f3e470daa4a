"""The failsafes as the vehicle reports them (issue 24 item 2; docs/failsafes.md): the bits
of ``Debug.failsafe`` (autopilot/laws/_failsafe.py computes all but the GCS link's), what
STATUSTEXT says when one begins or ends, the summaries' counts, and the GCS-link-loss
action (FS_LONG_ACTN / FS_LONG_TIMEOUT, after ArduPlane's parameters of those names and
PX4's NAV_DLL_ACT / COM_DL_LOSS_T).

Pure Python on values: no socket, no clock (the caller passes the time).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

from pymavlink.dialects.v20 import common as mavlink

from autopilot.laws._failsafe import FS_ENVELOPE, FS_GCS, FS_HOLD, FS_INS, FS_RADAR

M = mavlink

KINDS: dict[int, str] = {FS_RADAR: "radar", FS_ENVELOPE: "envelope", FS_GCS: "gcs",
                         FS_HOLD: "hold", FS_INS: "ins"}
"""Each failsafe bit's name (summary.json's ``failsafe_kinds``, the review's lane)."""

LONG_ACTIONS: tuple[str, ...] = ("continue", "hold", "climb")
"""FS_LONG_ACTN's values (ArduPlane FS_LONG_ACTN 0 continue; PX4 NAV_DLL_ACT 1 hold)."""


FAILSAFES_ON: tuple[tuple[str, float], ...] = (("FS_RADAR_ENABLE", 1.0),)
"""The overrides ``gcs fly --failsafes`` sets: the sensor failsafes (the radar's and the INS's
health, their failsafes, the hold limit), not the envelope protection, which the fault
campaign found to trade stalls for impacts (docs/fault-campaign.md)."""


class FailsafeEvent(NamedTuple):
    """A change of the failsafes active (``Debug.failsafe``'s bits) at a time."""

    t_s: float
    failsafe: int


def entry_text(bit: int, p: Mapping[str, float]) -> tuple[int, str]:
    """(severity, STATUSTEXT) when failsafe ``bit`` begins, with the parameters ``p``."""
    if bit == FS_RADAR:
        return M.MAV_SEVERITY_CRITICAL, (
            f"FAILSAFE radar: unhealthy for {p['FS_RADAR_TIMEOUT']:g} s, flying on the INS, "
            f"climbing to {p['FS_CLIMB_HGT']:g} m")
    if bit == FS_ENVELOPE:
        return M.MAV_SEVERITY_CRITICAL, (
            f"FAILSAFE envelope: airspeed below {p['FS_ASPD_MIN']:g} m/s or AoA above "
            f"{p['FS_AOA_MAX']:g} deg, full thrust, nose down")
    if bit == FS_GCS:
        action = LONG_ACTIONS[int(p["FS_LONG_ACTN"])]
        return M.MAV_SEVERITY_CRITICAL, (
            f"FAILSAFE GCS: no heartbeat for {p['FS_LONG_TIMEOUT']:g} s, {action}")
    if bit == FS_HOLD:
        return M.MAV_SEVERITY_WARNING, (
            f"radar hold at its limit ({p['FS_HOLD_MAX']:g} s): holding the height")
    if bit == FS_INS:
        return M.MAV_SEVERITY_CRITICAL, (
            "FAILSAFE INS: disagrees with a self-consistent radar, flying on the radar alone")
    return M.MAV_SEVERITY_CRITICAL, f"FAILSAFE {bit}"


def change_texts(prev: int, new: int, p: Mapping[str, float]) -> list[tuple[int, str]]:
    """What the vehicle says when its failsafe bits go from ``prev`` to ``new``: each that
    began (its entry text), each that ended (NOTICE "... failsafe cleared")."""
    out = []
    for bit, name in KINDS.items():
        if new & bit and not prev & bit:
            out.append(entry_text(bit, p))
        elif prev & bit and not new & bit:
            out.append((M.MAV_SEVERITY_NOTICE, f"{name} failsafe cleared"))
    return out


def failsafe_summary(changes: list[FailsafeEvent]) -> dict[str, Any]:
    """summary.json's ``failsafe_events`` (how many times a failsafe began: a change that
    sets a bit), ``failsafe_first_s`` (when the first began; None: never) and
    ``failsafe_kinds`` (each kind that began, with its first time, in the order they first
    began: ``"radar:200.50;ins:201.00"``; "" if none)."""
    n, first, prev = 0, None, 0
    kinds: dict[str, float] = {}
    for e in changes:
        began = e.failsafe & ~prev
        if began:
            n += 1
            first = e.t_s if first is None else first
            for bit, name in KINDS.items():
                if began & bit:
                    kinds.setdefault(name, e.t_s)
        prev = e.failsafe
    return {"failsafe_events": n, "failsafe_first_s": first,
            "failsafe_kinds": ";".join(f"{k}:{t:.2f}" for k, t in kinds.items())}


def rejected_summary(rejected: int, first_s: float) -> dict[str, Any]:
    """``radar_rejected`` (returns judged unhealthy and not flown: frozen, or off their own
    rate) and ``radar_rejected_first_s`` (None: none)."""
    return {"radar_rejected": int(rejected),
            "radar_rejected_first_s": float(first_s) if first_s == first_s else None}


class GcsLoss:
    """The GCS-link-loss failsafe's state: armed once a ground station was heard; the link
    lost after FS_LONG_TIMEOUT s without one of its heartbeats (wall clock, as the link's
    own timeout: the simulation may run faster than the station beats), regained at the next.

    :meth:`update` returns the action to take now ("hold", "climb"; None: nothing new)."""

    def __init__(self) -> None:
        self.last_heard: float | None = None
        self.lost = False

    def heard(self, now: float) -> bool:
        """A ground-station heartbeat at ``now``; True if it ends a loss."""
        self.last_heard = now
        was, self.lost = self.lost, False
        return was

    def update(self, now: float, p: Mapping[str, float]) -> str | None:
        """The loss begins (its action, or "continue") at ``now``; None: no change."""
        if self.lost or self.last_heard is None:
            return None
        if now - self.last_heard > p["FS_LONG_TIMEOUT"]:
            self.lost = True
            return LONG_ACTIONS[int(p["FS_LONG_ACTN"])]
        return None
