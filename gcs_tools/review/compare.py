"""Several runs overlaid in one recording, one entity prefix per run label."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from gcs_tools.flight import FlightSpec
from gcs_tools.review.blueprint import review_blueprint
from gcs_tools.review.logger import log_flight, new_recording
from gcs_tools.review.plots import Series
from gcs_tools.review.simfiles import sim_outcome, sim_series, spec_from_summary
from seaskim.outcomes import Outcome


def run_label(out: Path, summary: dict[str, Any], taken: set[str]) -> str:
    """A unique entity-path-safe label for a run folder."""
    spec = spec_from_summary(summary)
    base = spec.key() if spec is not None else out.name
    base = "".join(c if c.isalnum() or c in "_-" else "_" for c in base) or "run"
    label, i = base, 2
    while label in taken:
        label, i = f"{base}_{i}", i + 1
    taken.add(label)
    return label


def compare_rrd(dirs: Sequence[Path], rrd: Path, labels: Sequence[str] | None = None) -> list[str]:
    """Several ``gcs sim`` folders overlaid in one recording (one entity prefix per run)."""
    rec = new_recording("compare")
    rec.save(rrd)
    rec.send_recording_name("compare: " + ", ".join(d.name for d in dirs))
    taken: set[str] = set()
    used: list[str] = []
    panels: set[str] = set()
    for i, d in enumerate(dirs):
        outcome, summary = sim_outcome(d)
        label = labels[i] if labels else run_label(d, summary, taken)
        used.append(label)
        panels |= log_flight(rec, sim_series(d), spec_from_summary(summary), outcome,
                             summary=summary, view=None, prefix=f"/{label}", label=label,
                             run_index=i, source=f"gcs sim {d}", blueprint=False).panels
    rec.send_blueprint(review_blueprint([f"/{x}" for x in used], with_3d=False,
                                        optional=sorted(panels)))
    rec.flush()
    rec.disconnect()
    return used


def compare_series_rrd(runs: Sequence[tuple[str, Series, FlightSpec | None, str]], rrd: Path
                       ) -> None:
    """Series in memory (label, series, spec, outcome) overlaid in one recording."""
    rec = new_recording("compare")
    rec.save(rrd)
    panels: set[str] = set()
    for i, (label, series, spec, outcome) in enumerate(runs):
        panels |= log_flight(rec, series, spec, outcome, view=None, prefix=f"/{label}",
                             label=label, run_index=i, blueprint=False).panels
    rec.send_blueprint(review_blueprint([f"/{r[0]}" for r in runs], with_3d=False,
                                        optional=sorted(panels)))
    rec.flush()
    rec.disconnect()


def reproduce_rrd(runs: Sequence[tuple[dict[str, Any], Series]], rrd: Path) -> list[str]:
    """``gcs reproduce --rrd``: its kept (seed-0, downsampled) flights overlaid, one prefix
    per run key; ``runs`` are (JSON run object, series)."""
    items = []
    for run, series in runs:
        spec = spec_from_summary(run)
        items.append((str(run["key"]), series, spec, str(run.get("outcome", Outcome.COMPLETED))))
    compare_series_rrd(items, rrd)
    return [i[0] for i in items]
