"""The one grid runner of ``gcs reproduce`` and ``gcs campaign``: fly a list of flights on an
executor (a local process pool or a Dask cluster), each as it is free, and hand every result
to the caller as it finishes.

Every flight is :func:`gcs_tools.flight.fly`; a flight that raises becomes a row with
outcome ``error`` (one bad spec does not stop a grid); a worker that fails (not the flight)
is reported apart, so the caller can fly it again.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import socket
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Any, cast

from gcs_tools.flight import SEA_METRIC_KEYS, FlightSpec, Series, fly, measured_hs_m
from seaskim.outcomes import Outcome

Row = dict[str, Any]

METRIC_KEYS: tuple[str, ...] = (
    "accuracy", "rmse_m", "max_error_m", "thrust_saturated_frac", "elevator_saturated_frac",
    "sim_time_s", "diverged", "outcome", "wall_time_s", "steps", "measured_hs_m",
    *SEA_METRIC_KEYS, "failsafe_events", "failsafe_first_s", "failsafe_kinds",
    "radar_rejected", "radar_rejected_first_s", "cmd_error_max_m", "cmd_error_over_10m_s",
)
"""What a flight adds to its row (FlightResult.metrics: Tables 5-7 and the sea metrics, plus
the measured Hs, and the failsafes: how many began, when the first did)."""


@dataclass(frozen=True)
class GridFlight:
    """One flight of a grid: what :func:`fly` gets, the columns that say what was flown, and
    which series (every ``series_every``-th frame, 0: none) come back with it."""

    spec: FlightSpec
    row: Row
    series_signals: tuple[str, ...] = ()
    series_every: int = 0


@dataclass(frozen=True)
class GridResult:
    """What a worker sends back: the row (what was flown + metrics) and, if asked, series."""

    row: Row
    series: Series | None


def fly_one(flight: GridFlight) -> GridResult:
    """Fly one grid flight (in a worker); an exception becomes the row's ``error``."""
    t0 = time.perf_counter()
    row = flight.row | {"worker": f"{socket.gethostname()}:{os.getpid()}"}
    try:
        result = fly(flight.spec)
    except Exception as exc:  # recorded, so that one bad spec does not stop a grid
        row |= {k: None for k in METRIC_KEYS} | {
            "outcome": Outcome.ERROR, "wall_time_s": time.perf_counter() - t0,
            "error": f"{type(exc).__name__}: {exc}"}
        return GridResult(row, None)
    row |= result.metrics() | {"measured_hs_m": measured_hs_m(result.series["eta_m"]),
                               "error": None}
    series = ({k: result.series[k][::flight.series_every].copy()
               for k in flight.series_signals} if flight.series_every > 0 else None)
    return GridResult(row, series)


ExecutorFactory = Callable[[], contextlib.AbstractContextManager[Executor]]


def _one_thread() -> None:
    """Pool worker start: native thread pools (BLAS, OpenMP) down to one thread, as Dask's
    nanny does for its workers. With one worker process per core, a multi-threaded BLAS in
    each (the waves' block matrix product) oversubscribes the cores; its spinning threads
    doubled the CPU time per flight."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)


@contextlib.contextmanager
def local_pool(jobs: int | None = None) -> Iterator[Executor]:
    """A ProcessPoolExecutor on ``jobs`` processes (all cores by default).

    Workers are spawned (fresh interpreters, not forks of this one) and limit their native
    thread pools to one thread (``threadpoolctl``) before they fly.
    """
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=jobs or os.cpu_count() or 1, mp_context=ctx,
                             initializer=_one_thread) as pool:
        yield pool


@contextlib.contextmanager
def dask_executor(address: str = "local", jobs: int | None = None,
                  processes: bool = True) -> Iterator[Executor]:
    """``Client.get_executor()`` on a new LocalCluster ("local") or a scheduler's address.

    A LocalCluster gets ``jobs`` single-threaded workers (all cores by default), processes
    unless ``processes`` is False (threads in this process: light, for tests).
    """
    from distributed import Client, LocalCluster

    if address == "local":
        n = jobs or os.cpu_count() or 1
        with (LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                           dashboard_address=None) as cluster,
              Client(cluster) as client):
            yield cast(Executor, client.get_executor())
    else:
        with Client(address) as client:
            yield cast(Executor, client.get_executor())


def make_executor(kind: str = "local", dask: str | None = None,
                  jobs: int | None = None) -> ExecutorFactory:
    """The executor the CLI asked for: "local" (process pool) or "dask" (``dask`` address)."""
    if kind == "dask" or dask is not None:
        address = dask or "local"
        return lambda: dask_executor(address, jobs)
    return lambda: local_pool(jobs)


@dataclass
class GridRun:
    """What :func:`fly_grid` did."""

    flown: int = 0
    lost: list[GridFlight] = field(default_factory=list)
    """Flights whose worker failed (not the flight)."""
    elapsed_s: float = 0.0


def fly_grid(flights: Sequence[GridFlight], executor: ExecutorFactory,
             on_result: Callable[[GridFlight, GridResult], None],
             on_lost: Callable[[GridFlight, BaseException], None] | None = None) -> GridRun:
    """Fly ``flights`` on ``executor``; ``on_result`` gets each as it finishes (in this
    process), ``on_lost`` each whose worker failed. An interrupt cancels what has not
    started."""
    run = GridRun()
    t0 = time.perf_counter()
    try:
        if flights:
            with executor() as pool:
                futures: dict[Future[GridResult], GridFlight] = {
                    pool.submit(fly_one, f): f for f in flights}
                try:
                    for fut in as_completed(futures):
                        flight = futures[fut]
                        try:
                            result = fut.result()
                        except Exception as exc:  # the worker, not the flight, failed
                            run.lost.append(flight)
                            if on_lost is None:
                                raise
                            on_lost(flight, exc)
                            continue
                        run.flown += 1
                        on_result(flight, result)
                except BaseException:
                    for f in futures:
                        f.cancel()
                    raise
    finally:
        run.elapsed_s = time.perf_counter() - t0
    return run
