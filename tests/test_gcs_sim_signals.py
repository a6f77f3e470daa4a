"""Signals as a terminal sends them (issue 24 item 4): SIGINT or SIGTERM to the whole process
group of a real ``gcs sim`` (gcs and both children at once), at moments told by the flight's
own events (tests/simsignals.py, :data:`PHASES`), on 127.0.0.1. Every trial must end with
130, or 0 when the flight was done, never 6 ("a process died"), with whole files
(benchmarks/gcs_sim_signals.py runs 100 of these and reports the tally)."""

from __future__ import annotations

import json
import random
import tempfile
from pathlib import Path

import pytest

from tests.simsignals import ENV, PHASES, group_signal_trial


@pytest.mark.parametrize("seed", range(12))
def test_a_signal_to_the_process_group_ends_gcs_sim_with_130_or_0(tmp_path: Path,
                                                                  seed: int) -> None:
    """Given a gcs sim leading its own process group (rerun, --quiet, --speed at random),
    when its group gets SIGINT or SIGTERM at a moment of each phase in turn (gcs importing,
    the autopilot starting and compiling, the plant starting, mid-flight at a random row of
    the truth record, after the plant's end), then gcs exits 130 (0 after the flight was
    done), summary.json is whole and says interrupted/completed, and the records are whole
    rows (before: exit 6 in several of twenty tries)."""
    t = group_signal_trial(tmp_path, random.Random(seed), phase=PHASES[seed % len(PHASES)])
    assert not t.problems, t
    assert t.code in (0, 130)


def test_a_signal_to_the_process_group_during_a_cold_compile(tmp_path: Path) -> None:
    """Given an empty numba cache (the children compile for tens of seconds), when the
    group gets SIGINT once the autopilot says it is compiling, then gcs exits 130 within the
    children's stop bound, with a summary.json saying interrupted and no metrics (no frame
    was flown), and no child left."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**ENV, "NUMBA_CACHE_DIR": cache}
        t = group_signal_trial(tmp_path / "out", random.Random(7), env=env,
                               wait_line="compiling")
    assert not t.problems, t
    assert t.code == 130
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["outcome"] == "interrupted" and summary["sim_time_s"] == 0.0
    assert "rmse_m" not in summary and summary["steps"] == 0
    assert t.wall_s < 60.0, t

