"""How a flight ended (:class:`Outcome`) and the exit codes every command shares
(:class:`ExitCode`): ``gcs`` (all sub-commands), ``sitl-plant`` and ``autopilot``.

Both are plain enums with no I/O. ``Outcome`` is a ``str`` enum, so it is written to JSON
(summaries, campaign rows) as the same lower-case words as before ("completed", ...).
The table is written out in the README ("Exit codes").
"""

from __future__ import annotations

from enum import IntEnum, StrEnum


class Outcome(StrEnum):
    """How a flight ended."""

    COMPLETED = "completed"
    """Flew the whole scenario."""
    IMPACT = "impact"
    """The aircraft touched the sea surface."""
    DIVERGED = "diverged"
    """The state left the flyable range (airspeed outside (1, 500) m/s, or not finite)."""
    ENVELOPE = "envelope"
    """The aircraft left its flight envelope: alpha above or V below its limit for longer
    than the stall time (seaskim/envelope.py)."""
    LINK_LOST = "link_lost"
    """The plant link fell silent for longer than the link timeout."""
    PLANT_DIED = "plant_died"
    """gcs sim: the sitl-plant process ended without an outcome of its own."""
    AUTOPILOT_DIED = "autopilot_died"
    """gcs sim: the autopilot process ended with an error."""
    ERROR = "error"
    """gcs campaign: the flight raised (the row keeps the exception)."""
    OUTPUT_ERROR = "output_error"
    """An output file could not be written (e.g. the disk is full); what was written stays
    readable."""
    INTERRUPTED = "interrupted"
    """Stopped by a signal (SIGINT, SIGTERM, SIGHUP) before the flight ended: gcs sim's
    summary.json then says so (exit 130); also a gcs sim folder with no outcome written."""


class ExitCode(IntEnum):
    """Exit codes of every seaskim command (README, "Exit codes")."""

    OK = 0
    """Success; for a flight: completed."""
    FAILED = 1
    """Any other failure (a refused command, a flight that did not complete in gcs fly,
    campaign flights still missing)."""
    USAGE = 2
    """Bad command line or settings, found before anything starts. The ground commands
    (gcs alt/param/mode/...) also use it for "no reply from the vehicle"."""
    LINK_LOST = 3
    """The plant link was lost."""
    IMPACT = 4
    """The aircraft hit the sea."""
    DIVERGED = 5
    """The simulated state diverged."""
    PROCESS_DIED = 6
    """gcs sim: the plant or the autopilot process died (or never became ready)."""
    ENVELOPE = 7
    """The aircraft stalled (left its flight envelope for longer than the stall time)."""
    WRITE_FAILED = 8
    """An output file could not be written (disk full, no permission): one message names
    the file; what was written before stays readable."""
    INTERRUPTED = 130
    """Ctrl-C, SIGTERM or SIGHUP (128 + SIGINT, as a shell reports it)."""


NO_REPLY = ExitCode.USAGE
"""The ground commands' "no reply from the vehicle" (kept at 2: scripts rely on it)."""

OUTCOME_EXIT: dict[Outcome, ExitCode] = {
    Outcome.COMPLETED: ExitCode.OK, Outcome.IMPACT: ExitCode.IMPACT,
    Outcome.DIVERGED: ExitCode.DIVERGED, Outcome.LINK_LOST: ExitCode.LINK_LOST,
    Outcome.ENVELOPE: ExitCode.ENVELOPE, Outcome.OUTPUT_ERROR: ExitCode.WRITE_FAILED,
    Outcome.INTERRUPTED: ExitCode.INTERRUPTED,
}
"""A flight outcome's exit code (the outcomes not here exit :attr:`ExitCode.PROCESS_DIED`)."""

EXIT_OUTCOME: dict[int, Outcome] = {int(code): o for o, code in OUTCOME_EXIT.items()}
"""The outcome a process exit code stands for (sitl-plant's codes read by gcs sim)."""


def exit_code(outcome: Outcome) -> ExitCode:
    """The exit code of a flight that ended with ``outcome``."""
    return OUTCOME_EXIT.get(outcome, ExitCode.PROCESS_DIED)
