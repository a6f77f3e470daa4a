"""Flights from Python: :func:`fly` (in-process, as ``gcs fly``), :func:`sim` (the
two-process SITL over UDP, as ``gcs sim``), :func:`campaign` (as ``gcs campaign``) and
:func:`load` (a ``gcs sim`` folder or a campaign's). Keyword arguments are the command's
flags (``gcs_tools.api.keywords``); the work is the command's own code.

>>> import seaskim
>>> r = seaskim.fly(controller="ndoab-lift", preset="realistic", sea_state=5, duration=20.0)
>>> r.outcome
'completed'
>>> r.records.index.name, r.records.shape[0]       # 100 Hz, frames 0..2000
('t_s', 2001)
>>> round(r.metrics["sim_time_s"], 2)
20.0
"""

from __future__ import annotations

import contextlib
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from gcs_tools.api import keywords
from gcs_tools.flight import fly as fly_spec
from gcs_tools.flight import merged_series
from gcs_tools.flight.records import SIGNALS, Series

if TYPE_CHECKING:
    import pandas as pd


def _pandas() -> Any:
    try:
        import pandas
    except ImportError as e:  # the API's one optional dependency
        raise ImportError("seaskim's Python API returns pandas DataFrames: "
                          "pip install 'seaskim[api]' (or pandas)") from e
    return pandas


def records_frame(series: Series) -> pd.DataFrame:
    """A flight's per-frame records as a DataFrame indexed by ``t_s`` (the simulated time, s),
    one column per :data:`gcs_tools.flight.SIGNALS` name, units in the names."""
    pd = _pandas()
    index = pd.Index(series["t_s"], name="t_s")
    return pd.DataFrame({name: series[name] for name in SIGNALS if name != "t_s"},
                        index=index)


@dataclass(frozen=True)
class Flight:
    """One flight: its summary and its records.

    ``metrics`` is the summary as the command writes it (``gcs fly --json``'s dict, or
    ``gcs sim``'s ``summary.json``), ``records`` the per-frame records (a DataFrame indexed
    by ``t_s``, units in the column names: ``h_m``, ``h_d_m``, ``thrust_n``,
    ``elevator_rad`` ...), ``outcome`` how it ended (``completed``, ``impact`` ...,
    ``seaskim.outcomes.Outcome``), ``exit_code`` what the command would exit with, ``path``
    the folder it was written to (None for an in-process flight)."""

    metrics: dict[str, Any]
    records: pd.DataFrame = field(repr=False)
    outcome: str
    exit_code: int
    path: Path | None = None

    def __repr__(self) -> str:
        rmse = self.metrics.get("rmse_m")
        where = f", path={str(self.path)!r}" if self.path else ""
        return (f"Flight({self.metrics.get('key', self.metrics.get('controller'))!r}, "
                f"outcome={self.outcome!r}, rmse_m={rmse!r}, "
                f"records={self.records.shape}{where})")


def fly(**flags: Any) -> Flight:
    """Fly one flight in-process, as ``gcs fly`` does (plant and autopilot joined in memory
    through the wire's rounding; the whole flight compiled).

    Keywords are ``gcs fly``'s flags (``gcs fly --help``): ``controller`` ("ndoab"),
    ``sea_state`` (7), ``preset`` ("paper" | "realistic"), ``encounter``, ``seed``,
    ``duration`` (s), ``height_mode``, the sensor flags (``radar_beam_deg``,
    ``radar_noise`` ...), the honest plant's (``wind_mps``, ``turbulence``, ``dispersion``,
    ``ideal_plant`` ...), ``faults`` (a list of ``KIND[:AT_S[:DURATION_S[:VALUE]]]``) and
    ``json`` (a path: also write the summary there). Unknown keywords raise TypeError, values
    the command line refuses ValueError, before anything flies.

    Returns a :class:`Flight` whose ``metrics`` equal ``gcs fly --json``'s (but
    ``wall_time_s``).

    >>> import seaskim
    >>> r = seaskim.fly(controller="ndoab", sea_state=7, duration=10.0)
    >>> r.metrics["outcome"], r.metrics["key"]
    ('completed', 'ndoab-L7-paper-fixed-s0')
    >>> list(r.records.columns[:4])
    ['h_m', 'h_d_m', 'h_cal_m', 'eta_m']
    >>> seaskim.fly(sea_state=9)
    Traceback (most recent call last):
    ...
    ValueError: seaskim.fly(): sea_state: invalid choice: ...9... (choose from 1, 2, ...)
    >>> seaskim.fly(sea_sate=5)
    Traceback (most recent call last):
    ...
    TypeError: seaskim.fly() got an unexpected keyword argument 'sea_sate'; did you mean ...
    """
    from gcs_tools.commands.fly import spec_from_args
    from seaskim.outcomes import ExitCode, Outcome

    args = keywords.parse("fly", "seaskim.fly", flags)
    try:
        spec = spec_from_args(args)
        spec.plant_config()  # the plant's own checks, as gcs fly makes them
    except ValueError as e:
        raise ValueError(f"seaskim.fly(): {e}") from None
    result = fly_spec(spec)
    text = json.dumps(result.summary(), indent=2)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(text)
    summary = json.loads(text)  # as --json has it: plain JSON values
    code = ExitCode.OK if summary["outcome"] == Outcome.COMPLETED else ExitCode.FAILED
    return Flight(summary, records_frame(result.series), str(summary["outcome"]), int(code))


def sim(**flags: Any) -> Flight:
    """Fly one two-process SITL flight, as ``gcs sim`` does: the ``autopilot`` and the
    ``sitl-plant`` as separate processes over MAVLink 2/UDP on 127.0.0.1, in lockstep (or
    paced with ``speed``), then read back the folder it wrote (``out``, default
    ``runs/sim``) with :func:`load`.

    Keywords are ``gcs sim``'s flags (``gcs sim --help``): those of :func:`fly` and ``out``,
    ``speed``, ``rate``, ``param`` (a dict ``{"NDO_L0": 2.5}`` or ``["NDO_L0=2.5"]``),
    ``link_loss``, ``quiet`` .... Settings the processes refuse raise ValueError before
    anything starts; an ``out`` that cannot be written raises OSError. A flight that does not
    complete (impact, link lost ...) is returned with its ``outcome`` and ``exit_code``.

    >>> import seaskim, tempfile
    >>> r = seaskim.sim(controller="ndoab", duration=5.0, out=tempfile.mkdtemp(), quiet=True)
    >>> r.outcome, r.exit_code, r.records.shape[0]
    ('completed', 0, 501)
    """
    from gcs_tools.commands import sim as sim_cmd
    from gcs_tools.sitl import prepare_out

    args = keywords.parse("sim", "seaskim.sim", flags)
    try:
        sim_cmd.check_settings(args)
    except ValueError as e:
        raise ValueError(f"seaskim.sim(): {e}") from None
    prepare_out(args.out)  # OSError names the path
    if args.quiet:  # not even the summary (it is in .metrics)
        with contextlib.redirect_stdout(io.StringIO()):
            code = sim_cmd.flight(args)
    else:
        code = sim_cmd.flight(args)
    return _load_flight(Path(args.out), code)


def load(run_dir: str | Path) -> Flight | pd.DataFrame:
    """Read back what a command wrote: a ``gcs sim`` folder (``summary.json`` and the
    records) as a :class:`Flight`; a ``gcs campaign`` folder (``flights.jsonl``) as its
    flights' DataFrame (:func:`campaign`'s).

    >>> import seaskim, tempfile
    >>> out = tempfile.mkdtemp()
    >>> r = seaskim.sim(duration=2.0, out=out, quiet=True)
    >>> seaskim.load(out).metrics == r.metrics
    True
    """
    path = Path(run_dir)
    if (path / "flights.jsonl").exists():
        return _campaign_frame(path)
    if not (path / "summary.json").exists():
        raise FileNotFoundError(f"seaskim.load(): {path} has neither summary.json (gcs sim) "
                                "nor flights.jsonl (gcs campaign)")
    return _load_flight(path, None)


def _load_flight(path: Path, code: int | None) -> Flight:
    from seaskim.outcomes import Outcome, exit_code

    summary = json.loads((path / "summary.json").read_text())
    series = merged_series(path)
    outcome = str(summary["outcome"])
    return Flight(summary, records_frame(series), outcome,
                  int(exit_code(Outcome(outcome))) if code is None else int(code), path)


def campaign(**flags: Any) -> pd.DataFrame:
    """Fly a grid of in-process flights, as ``gcs campaign`` does (resumable: the flights
    already stored in ``out`` are not flown again), and return one row per flight of the grid
    as a DataFrame (the columns of ``flights.parquet``: what was flown and its metrics).

    Keywords are ``gcs campaign``'s flags: ``spec`` (a TOML file), ``out`` (the folder,
    default ``runs/campaign-cli``), ``sea_states``, ``controllers``, ``presets``,
    ``encounters``, ``conditions``, ``height_modes``, ``seeds`` (a number N: seeds 0..N-1, or
    a list), ``duration``, ``jobs``, ``executor``, ``no_report`` .... ``df.attrs`` holds
    ``out`` and ``missing`` (flights not stored: a flight lost to a worker failure).

    >>> import seaskim, tempfile
    >>> df = seaskim.campaign(controllers=["ndoab", "pid"], sea_states=[7], seeds=[0, 1],
    ...                       duration=10.0, jobs=1, no_report=True, out=tempfile.mkdtemp())
    >>> print(df[["controller", "seed", "outcome"]].to_string(index=False))
    controller  seed   outcome
         ndoab     0 completed
           pid     0 completed
         ndoab     1 completed
           pid     1 completed
    >>> df.attrs["missing"]
    0
    """
    import tomllib

    from gcs_tools.commands import campaign as campaign_cmd
    from gcs_tools.experiments.campaign import grid_rows

    args = keywords.parse("campaign", "seaskim.campaign", flags)
    try:
        spec = campaign_cmd.spec_from_args(args)
    except (ValueError, KeyError, TypeError, tomllib.TOMLDecodeError) as e:
        raise ValueError(f"seaskim.campaign(): bad spec: {e}") from None
    out = args.out or Path("runs") / ("campaign-" + (args.spec.stem if args.spec else "cli"))
    args.out = out
    report = io.StringIO()
    with contextlib.redirect_stdout(report):  # the markdown report: in out/summary.md
        code = campaign_cmd.run(args)
    if code == 8:
        raise OSError(f"seaskim.campaign(): cannot write to out {out}")
    rows = grid_rows(spec, out)
    df = _rows_frame(rows)
    df.attrs |= {"out": str(out), "missing": spec.n_flights - len(rows)}
    return df


def _campaign_frame(out: Path) -> pd.DataFrame:
    from gcs_tools.experiments.store import FlightStore

    rows = list(FlightStore(out).rows().values())
    df = _rows_frame(rows)
    df.attrs |= {"out": str(out)}
    return df


def _rows_frame(rows: list[dict[str, Any]]) -> pd.DataFrame:
    """Campaign rows (``flights.jsonl``) as a DataFrame with the columns of flights.parquet."""
    from gcs_tools.experiments.campaign import ROW_KEYS

    pd = _pandas()
    clean = [{k: _number(r.get(k)) for k in ROW_KEYS} for r in rows]
    return pd.DataFrame(clean, columns=list(ROW_KEYS))


def _number(v: Any) -> Any:
    """None where the store has no value as NaN (columns of numbers stay numeric)."""
    return math.nan if v is None else v
