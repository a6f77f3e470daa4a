"""The shared outcome and exit-code tables, and the truths the ground and the vehicle share."""

from __future__ import annotations

import json

from gcs_tools.sitl import outcome_of
from seaskim.modes import MODES, mode_name
from seaskim.outcomes import EXIT_OUTCOME, ExitCode, Outcome, exit_code
from sitl_plant import process as plant_process


def test_outcomes_serialise_to_the_same_words() -> None:
    doc = json.dumps({"outcome": Outcome.COMPLETED, "outcomes": {Outcome.IMPACT: 2}})
    assert doc == '{"outcome": "completed", "outcomes": {"impact": 2}}'
    assert Outcome("link_lost") is Outcome.LINK_LOST
    assert f"{Outcome.DIVERGED}" == "diverged" and Outcome.DIVERGED.upper() == "DIVERGED"


def test_exit_codes_are_one_table_with_distinct_meanings() -> None:
    assert len({int(c) for c in ExitCode}) == len(ExitCode)
    assert (ExitCode.USAGE, ExitCode.LINK_LOST, ExitCode.IMPACT, ExitCode.INTERRUPTED) == (
        2, 3, 4, 130)
    assert ExitCode.DIVERGED != ExitCode.PROCESS_DIED
    # the plant's codes are the table's, and gcs sim reads them back as outcomes
    assert plant_process.EXIT_DIVERGED == ExitCode.DIVERGED
    assert EXIT_OUTCOME[plant_process.EXIT_DIVERGED] is Outcome.DIVERGED
    assert EXIT_OUTCOME[plant_process.EXIT_IMPACT] is Outcome.IMPACT
    assert exit_code(Outcome.PLANT_DIED) == ExitCode.PROCESS_DIED
    assert exit_code(Outcome.COMPLETED) == ExitCode.OK


def test_mode_numbers_come_from_pymavlinks_fixed_wing_map() -> None:
    assert MODES == {"AUTO": 10, "GUIDED": 15}  # ArduPlane's numbers
    assert mode_name(10) == "AUTO" and mode_name(999) == "custom 999"


def test_gcs_sim_outcome_from_the_two_exit_codes() -> None:
    """The plant's code says how the flight ended; the autopilot's turns it into a death only
    when it ended badly while it mattered. A completed plant and an autopilot that then saw
    the silence as a link loss (before gcs stopped it: a slow plant exit under load, seen
    in tests/test_cold_start.py) is a completed flight."""
    assert outcome_of(0, 0) is Outcome.COMPLETED
    assert outcome_of(0, -15) is Outcome.COMPLETED
    assert outcome_of(0, ExitCode.LINK_LOST) is Outcome.COMPLETED
    assert outcome_of(0, 1) is Outcome.AUTOPILOT_DIED
    assert outcome_of(0, -9) is Outcome.AUTOPILOT_DIED
    assert outcome_of(ExitCode.LINK_LOST, -9) is Outcome.AUTOPILOT_DIED
    assert outcome_of(ExitCode.IMPACT, -9) is Outcome.IMPACT
    assert outcome_of(-9, 0) is Outcome.PLANT_DIED
    assert outcome_of(ExitCode.INTERRUPTED, 0) is Outcome.INTERRUPTED
    assert outcome_of(0, ExitCode.WRITE_FAILED) is Outcome.OUTPUT_ERROR
