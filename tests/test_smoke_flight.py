"""Closed loop: a short NDOAB flight at sea level 7 stays in the 3 % band after the transient."""

from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec, fly


def test_short_level7_flight_holds_band() -> None:
    r = fly(FlightSpec(scenario=PaperScenario(duration_s=150.0)))
    m = r.metrics(skip_s=20.0)
    assert r.outcome == "completed"
    assert m["accuracy"] == 1.0
    assert m["rmse_m"] < 0.25
