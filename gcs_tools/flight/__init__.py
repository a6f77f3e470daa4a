"""One flight, in-process or read back from a two-process SITL: what to fly
(:class:`FlightSpec`), the in-process runner (:func:`fly`: plant and controller joined through
the wire's rounding, no sockets), the per-frame records and their join
(:func:`merged_series`), and the flight's metrics (:func:`flight_metrics`; of records on disk
block by block, :func:`record_metrics`).

Everything else in gcs_tools builds on this package; it imports no other gcs_tools package.
"""

from gcs_tools.flight.fly import FlightResult, fly
from gcs_tools.flight.metrics import (
    BAND_FRACTION,
    SEA_METRIC_KEYS,
    flight_metrics,
    lyapunov,
    measured_hs_m,
)
from gcs_tools.flight.records import SIGNALS, Series, merge_records, merged_series, record_metrics
from gcs_tools.flight.spec import FlightSpec

__all__ = ["BAND_FRACTION", "SEA_METRIC_KEYS", "SIGNALS", "FlightResult", "FlightSpec", "Series",
           "flight_metrics", "fly", "lyapunov", "measured_hs_m", "merge_records", "merged_series",
           "record_metrics"]
