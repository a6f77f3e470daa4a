"""Closed loop: a short NDOAB flight at sea level 7 stays in the 3 % band after the transient."""

from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec, fly


def test_short_level7_flight_holds_band() -> None:
    r = fly(FlightSpec(scenario=PaperScenario(duration_s=150.0)))
    m = r.metrics(skip_s=20.0)
    assert r.outcome == "completed"
    assert m["accuracy"] == 1.0
    assert m["rmse_m"] < 0.25


def test_the_record_row_is_signals() -> None:
    """The in-process record row is SIGNALS (the law fields as one array field, last), and
    a flight's series have SIGNALS' names in that order, the law fields of another law NaN."""
    import math

    import numpy as np

    from autopilot.control import Controller
    from autopilot.vehicle import LAW_FIELDS
    from gcs_tools.flight.loop import ROW
    from gcs_tools.flight.records import SIGNALS

    assert ROW.names[:-1] + LAW_FIELDS == SIGNALS and ROW["law"].shape == (len(LAW_FIELDS),)
    assert ROW.itemsize == 8 * len(SIGNALS)
    r = fly(FlightSpec(controller="tecs", scenario=PaperScenario(duration_s=2.0)))
    assert tuple(r.series) == SIGNALS and len(r.series["t_s"]) == 201
    own = set(Controller(r.spec.param_set()).debug_fields)
    for name in LAW_FIELDS:
        assert np.isnan(r.series[name]).all() != (name in own), name
    assert math.isfinite(r.series["h_m"][-1])
