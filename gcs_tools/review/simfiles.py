"""A ``gcs sim`` folder: its spec, outcome and merged records, the ``.rrd`` rebuilt from them
(:func:`write_sim_rrd`) and the rows of a running flight read so far (:class:`SimRecordTail`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec, merge_records, merged_series
from gcs_tools.jsonio import load_json
from gcs_tools.review.logger import log_flight, new_recording
from gcs_tools.review.plots import Series
from gcs_tools.review.scene import DEFAULT_VIEW, View3D
from gcs_tools.sitl.settings import param_overrides
from seaskim.outcomes import Outcome
from seaskim.records import RecordTail


def spec_from_sim_args(args: Any) -> FlightSpec:
    """The FlightSpec a ``gcs sim`` command line flies (for the wave field and properties)."""
    try:
        params = param_overrides(getattr(args, "param", []) or [])
    except ValueError:  # gcs sim refuses it before it flies; the review shows no overrides
        params = {}
    spec = FlightSpec(controller=args.controller, sea_level=args.sea_state, preset=args.preset,
                      encounter=args.encounter, seed=args.seed,
                      scenario=PaperScenario(duration_s=args.duration),
                      sensor_rate_hz=args.rate, physics_rate_hz=args.physics_rate,
                      params=tuple(params.items()))
    try:
        return spec.with_honest(args)
    except ValueError:  # refused by gcs sim before it flies
        return spec


def spec_from_summary(summary: dict[str, Any]) -> FlightSpec | None:
    """The FlightSpec of a finished ``gcs sim`` folder (summary.json), if it says enough."""
    try:
        return FlightSpec(controller=str(summary["controller"]),
                          sea_level=int(summary["sea_state"]), preset=summary["preset"],
                          encounter=summary["encounter"], seed=int(summary["seed"]),
                          scenario=PaperScenario(duration_s=float(summary.get(
                              "duration_s", summary.get("sim_time_s", 708.0)) or 708.0)))
    except (KeyError, TypeError, ValueError):
        return None


def sim_outcome(out: Path) -> tuple[str, dict[str, Any]]:
    """Outcome of a ``gcs sim`` folder: summary.json, else the plant's, else "interrupted"."""
    summary = load_json(out / "summary.json")
    if "outcome" in summary:
        return str(summary["outcome"]), summary
    plant = load_json(out / "plant_summary.json")
    return str(plant.get("outcome", Outcome.INTERRUPTED)), summary


def sim_series(out: Path) -> Series:
    """The merged records of a ``gcs sim`` folder (what survives any crash)."""
    return merged_series(out)


def write_sim_rrd(out: Path, spec: FlightSpec | None, rrd: Path | None = None,
                  view: View3D | None = DEFAULT_VIEW, recording_id: str | None = None) -> Path:
    """``out``/flight.rrd from a ``gcs sim`` folder's records and summaries."""
    rrd = rrd or out / "flight.rrd"
    outcome, summary = sim_outcome(out)
    spec = spec or spec_from_summary(summary)
    series = sim_series(out)
    rec = new_recording(spec.key() if spec else out.name, recording_id)
    rec.save(rrd)
    if spec is not None:
        rec.send_recording_name(f"gcs sim {spec.key()}")
    log_flight(rec, series, spec, outcome, summary=summary, view=view, source="gcs sim")
    rec.flush()
    rec.disconnect()
    return rrd


@dataclass
class _Pending:
    truth: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    dbg: dict[str, NDArray[np.float64]] = field(default_factory=dict)


def _cat(a: dict[str, NDArray[np.float64]], b: dict[str, NDArray[np.float64]]
         ) -> dict[str, NDArray[np.float64]]:
    if not a:
        return b
    if not b or len(next(iter(b.values()))) == 0:
        return a
    return {k: np.concatenate([a[k], b[k]]) for k in a}


def _take(d: dict[str, NDArray[np.float64]], sel: NDArray[np.bool_]
          ) -> dict[str, NDArray[np.float64]]:
    return {k: v[sel] for k, v in d.items()}


def _room(d: dict[str, NDArray[np.float64]], max_rows: int | None) -> int | None:
    """How many more rows a record may read with ``d`` held (None: no bound)."""
    return None if max_rows is None else max_rows - (len(next(iter(d.values()))) if d else 0)


class SimRecordTail:
    """The rows of a running ``gcs sim`` read so far, joined like
    :func:`gcs_tools.flight.merged_series` (a frame waits until the autopilot's row for it
    is on disk too, or the flight is over).

    ``read(max_rows=N)`` holds at most N rows of each record (read, not merged yet), however
    far ahead the flight is; :attr:`more` then says whether rows are still on disk."""

    def __init__(self, out: Path) -> None:
        self.truth = RecordTail(out / "plant_truth")
        self.dbg = RecordTail(out / "autopilot_debug")
        self._p = _Pending()
        self.more = False

    def read(self, final: bool = False, max_rows: int | None = None) -> Series | None:
        """The frames ready since the last call (None if none). ``final``: the flight is over,
        every frame read goes out, with its autopilot row or without; with ``max_rows``, once
        both records are read to their end."""
        self._p.truth = _cat(self._p.truth, self.truth.read_new(_room(self._p.truth, max_rows)))
        self._p.dbg = _cat(self._p.dbg, self.dbg.read_new(_room(self._p.dbg, max_rows)))
        self.more = max_rows is not None and (self.truth.rows_waiting() > 0
                                              or self.dbg.rows_waiting() > 0)
        at_end = final and not self.more
        tr = self._p.truth
        if not tr or len(tr["time_usec"]) == 0:
            return None
        dbg = self._p.dbg
        if not dbg and self.dbg.columns is None and not at_end:
            return None
        if not dbg:
            from autopilot.vehicle import DEBUG_COLUMNS

            dbg = {c: np.zeros(0) for c in DEBUG_COLUMNS}
        last = dbg["time_usec"][-1] if len(dbg["time_usec"]) else -math.inf
        ready = np.ones(len(tr["time_usec"]), bool) if at_end else tr["time_usec"] <= last
        if not ready.any():
            if final and self.more:  # a plant's frames beyond the autopilot's last row,
                return self.read(True)  # more than max_rows of them: read to the end at once
            return None
        done = _take(tr, ready)
        series = merge_records(done, dbg)
        self._p.truth = _take(tr, ~ready)
        # the autopilot's rows of frames still to come stay for the next call
        self._p.dbg = _take(dbg, dbg["time_usec"] > done["time_usec"][-1])
        return series
