"""ATT_PMAX, the attitude laws' pitch limit (docs/paper-notes.md 50): off by default (the
paper preset and every law's defaults unchanged); set, no pitch command above it, and the
level-7 tailwind shear that stalls tecs's fast set climbing over a crest is flown out."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.params import TABLE
from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec, fly
from gcs_tools.flight.honest_gains import HONEST_GAINS

_ROW = {p.name: p for p in TABLE}["ATT_PMAX"]


def test_off_by_default_and_on_in_the_honest_sets() -> None:
    assert _ROW.default == 90.0 and _ROW.unit == "deg"
    paper = FlightSpec(controller="tecs").param_set()
    assert paper["ATT_PMAX"] == 90.0
    for law in ("ndoab-lift", "bs-lift", "tecs", "pid-lift"):
        assert HONEST_GAINS[law]["ATT_PMAX"] == 20.0
    assert "ATT_PMAX" not in HONEST_GAINS["ndoab-preview"]  # its own study, flown without


def _flight(*params: tuple[str, float]) -> tuple[str, np.ndarray, np.ndarray]:
    """tecs at level 7, heading 135, seed 2000 (a validation seed: neither the study's nor
    the tuning's), follow mode, 300 s: (outcome, theta_c, theta_d) in rad."""
    spec = FlightSpec(controller="tecs", preset="realistic", sea_level=7, encounter="head",
                      seed=2000, honest=(("heading_deg", 135.0),), params=params,
                      scenario=PaperScenario(duration_s=300.0))
    r = fly(spec)
    return (str(r.metrics()["outcome"]), np.asarray(r.series["theta_c_rad"]),
            np.asarray(r.series["theta_d_rad"]))


@pytest.mark.parametrize("limit_deg", [20.0, 25.0])
def test_no_pitch_command_above_the_limit(limit_deg: float) -> None:
    outcome, theta_c, theta_d = _flight(("ATT_PMAX", limit_deg))
    lim = math.radians(limit_deg)
    assert np.nanmax(theta_c) <= lim + 1e-12
    assert np.nanmax(theta_d) <= lim + 1e-9  # the command filter (damping 1) adds no overshoot
    assert np.nanmax(theta_c) >= lim - 1e-9  # and the flight did ask for that much
    if limit_deg == 20.0:
        assert outcome == "completed"


def test_without_it_the_same_flight_stalls_nose_high() -> None:
    outcome, theta_c, _ = _flight(("ATT_PMAX", 90.0))
    assert outcome == "envelope"
    assert np.nanmax(theta_c) > math.radians(35.0)
