"""``gcs sim --rerun``: the sink asked for (:func:`parse_sink`) and the rerun lifecycle around
a flight (:func:`with_rerun`).

rerun is imported only in the setup thread (``gcs`` starts as fast with or without it).
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gcs_tools.review.nice import lower_priority
from seaskim.outcomes import ExitCode

DEFAULT_URL = "rerun+http://127.0.0.1:9876/proxy"


@dataclass(frozen=True)
class RerunSink:
    """What ``gcs sim --rerun`` asked for."""

    kind: str  # "file" | "none" | "connect" | "serve"
    url: str = DEFAULT_URL
    web_port: int = 9090
    grpc_port: int = 9876


def parse_sink(words: Sequence[str]) -> RerunSink:
    """``file`` | ``none`` | ``connect [URL]`` | ``serve [WEB_PORT [GRPC_PORT]]``."""
    if not words:
        return RerunSink("file")
    kind, rest = words[0], list(words[1:])
    try:
        if kind in ("file", "none") and not rest:
            return RerunSink(kind)
        if kind == "connect" and len(rest) <= 1:
            return RerunSink("connect", url=rest[0] if rest else DEFAULT_URL)
        if kind == "serve" and len(rest) <= 2:
            ports = [int(x) for x in rest]
            return RerunSink("serve", web_port=ports[0] if ports else 9090,
                             grpc_port=ports[1] if len(ports) > 1 else 9876)
    except ValueError:
        pass
    raise ValueError(f"--rerun {' '.join(words)}: expected file, none, connect [URL] or "
                     "serve [WEB_PORT [GRPC_PORT]]")


def with_rerun(run: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """Wrap ``gcs sim``'s ``run`` with its rerun sink (see :class:`gcs_tools.review.SimRerun`).

    The recording is built and fed from a thread of the gcs process; the flight starts at
    once and never waits for it."""

    def run_with_rerun(args: argparse.Namespace) -> int:
        try:
            sink = parse_sink(args.rerun)
        except ValueError as e:
            print(f"gcs sim: error: {e}", file=sys.stderr)
            return ExitCode.USAGE
        out: Path = args.out
        if sink.kind == "none":
            (out / "flight.rrd").unlink(missing_ok=True)  # not this flight's
            return run(args)
        out.mkdir(parents=True, exist_ok=True)
        # before the processes start: stale files of an earlier run must not be streamed
        for name in ("flight.rrd", "plant_truth.f64", "plant_truth.json",
                     "autopilot_debug.f64", "autopilot_debug.json"):
            (out / name).unlink(missing_ok=True)
        box: dict[str, Any] = {}

        def setup() -> None:
            try:
                # the imports (rerun, ~1 s of CPU) at normal priority, while the processes
                # start: niced, a flight shorter than them would wait for them after its end,
                # and under other load a niced thread gets almost no CPU (a short flight
                # then waited minutes, seen in the test suite)
                from gcs_tools.review.scene import View3D
                from gcs_tools.review.simfiles import spec_from_sim_args
                from gcs_tools.review.simlive import SimRerun

                lower_priority()  # the logging threads started below inherit it
                live = SimRerun(out, spec_from_sim_args(args), sink.kind, sink.url,
                                sink.web_port, sink.grpc_port, View3D(
                                    vertical_exaggeration=args.rerun_vertical_exaggeration))
                live.start()
                box["live"] = live
            except Exception as e:  # the flight goes on without rerun
                box["error"] = e

        starter = threading.Thread(target=setup, name="rerun-setup", daemon=True)
        starter.start()
        live = None
        try:
            code = run(args)
        finally:
            t_end = time.perf_counter()
            starter.join()
            live = box.get("live")
            if live is not None:
                try:
                    live.finish()
                except BaseException:
                    live.stop_server()
                    raise
            finish_s = time.perf_counter() - t_end
        try:
            if live is None or live.error is not None:
                err = box.get("error") or (live.error if live is not None else None)
                print(f"gcs sim: rerun logging failed: {err!r}; rebuild the recording with "
                      f"`gcs review {out}`", file=sys.stderr)
                return code
            where = f" and {live.url}" if sink.kind != "file" else ""
            print(f"  rerun: {live.logger.rows if live.logger else 0} frames in "
                  f"{live.batches} batches to {live.rrd}{where}, {finish_s:.2f} s after the "
                  f"flight (look: gcs review {live.rrd} --serve)")
            if sink.kind == "serve":
                from gcs_tools.review.server import hold

                hold(args.rerun_hold, f"serving the flight on "
                                             f"http://127.0.0.1:{sink.web_port}")
            return code
        finally:
            if live is not None:
                live.stop_server()

    return run_with_rerun


