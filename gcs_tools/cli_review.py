"""`gcs review` / `gcs compare` and the `gcs sim --rerun` option (docs/review.md).

The rerun work is in :mod:`gcs_tools.review`; this module only parses the command line, so
it imports rerun lazily (``gcs`` starts as fast with or without it).
"""

from __future__ import annotations

import argparse
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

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


def add_rerun_options(p: argparse.ArgumentParser) -> None:
    """``--rerun`` and its companions, for ``gcs sim``."""
    g = p.add_argument_group("rerun review (docs/review.md)")
    g.add_argument("--rerun", nargs="+", default=["file"], metavar="MODE",
                   help="file (default): write OUT/flight.rrd as the flight goes; "
                        "connect [URL]: also stream to a running viewer (default "
                        f"{DEFAULT_URL}); serve [WEB_PORT [GRPC_PORT]]: also serve the web "
                        "viewer on 127.0.0.1 (default 9090, 9876); none: no rerun logging")
    g.add_argument("--rerun-vertical-exaggeration", type=float, default=1.0, metavar="X",
                   help="3D view: multiply heights (sea and aircraft) by X (default 1)")
    g.add_argument("--rerun-hold", type=float, default=None, metavar="S",
                   help="serve: keep serving S seconds after the flight (default: until "
                        "Ctrl-C; 0: stop at once)")


def with_rerun(run: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """Wrap ``gcs sim``'s ``run`` with its rerun sink (see :class:`gcs_tools.review.SimRerun`).

    The recording is built and fed from a thread of the gcs process; the flight starts at
    once and never waits for it."""

    def run_with_rerun(args: argparse.Namespace) -> int:
        try:
            sink = parse_sink(args.rerun)
        except ValueError as e:
            print(f"gcs sim: error: {e}", file=sys.stderr)
            return 2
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
                try:  # first, so that even the imports only use idle CPU time
                    os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 19)
                except (AttributeError, OSError):
                    pass
                from gcs_tools import review

                live = review.SimRerun(
                    out, review.spec_from_sim_args(args), sink.kind, sink.url, sink.web_port,
                    sink.grpc_port, review.View3D(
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
                from gcs_tools import review

                review.hold(args.rerun_hold, f"serving the flight on "
                                             f"http://127.0.0.1:{sink.web_port}")
            return code
        finally:
            if live is not None:
                live.stop_server()

    return run_with_rerun


def register(sub: Any) -> None:
    p = sub.add_parser(
        "review", help="make (and serve) a rerun recording of a flight: .tlog, .rrd or a "
                       "gcs sim folder",
        description="PATH is a MAVLink .tlog (ours or another vehicle's: every altitude "
                    "sample is kept with its log time), a gcs sim output folder (its records: "
                    "rebuilds flight.rrd, e.g. after a crash) or an .rrd. Writes -o OUT.rrd "
                    "(default: beside PATH) and, with --serve, serves it with the web viewer "
                    "on 127.0.0.1.")
    p.add_argument("path", type=Path, metavar="PATH")
    p.add_argument("-o", "--output", type=Path, default=None, metavar="OUT.rrd")
    p.add_argument("--serve", action="store_true",
                   help="serve the recording with the web viewer on 127.0.0.1 until Ctrl-C")
    p.add_argument("--web-port", type=int, default=9090)
    p.add_argument("--grpc-port", type=int, default=9876)
    p.add_argument("--hold", type=float, default=None, metavar="S",
                   help="with --serve: serve S seconds instead of until Ctrl-C")
    p.add_argument("--vertical-exaggeration", type=float, default=1.0, metavar="X",
                   help="3D view of a gcs sim folder: multiply heights by X")
    p.set_defaults(func=run_review)

    c = sub.add_parser(
        "compare", help="overlay several gcs sim runs in one rerun recording",
        description="Overlay the runs of gcs sim output folders (their records and "
                    "summary.json) in one recording, one entity prefix per run label.")
    c.add_argument("dirs", type=Path, nargs="+", metavar="DIR")
    c.add_argument("-o", "--output", type=Path, default=Path("compare.rrd"), metavar="OUT.rrd")
    c.add_argument("--labels", nargs="+", default=None, metavar="LABEL",
                   help="run labels (default: controller-level-preset-encounter-seed)")
    c.add_argument("--serve", action="store_true")
    c.add_argument("--web-port", type=int, default=9090)
    c.add_argument("--grpc-port", type=int, default=9876)
    c.add_argument("--hold", type=float, default=None, metavar="S")
    c.set_defaults(func=run_compare)


def run_review(args: argparse.Namespace) -> int:
    from gcs_tools import review

    path: Path = args.path
    if not path.exists():
        print(f"gcs review: error: {path} does not exist", file=sys.stderr)
        return 2
    if path.is_dir():
        if not (path / "plant_truth.json").exists():
            print(f"gcs review: error: {path} has no gcs sim records (plant_truth.*)",
                  file=sys.stderr)
            return 2
        rrd = args.output or path / "flight.rrd"
        review.write_sim_rrd(path, None, rrd, review.View3D(
            vertical_exaggeration=args.vertical_exaggeration))
        print(f"gcs review: {path} records -> {rrd}")
    elif path.suffix == ".rrd":
        rrd = path
        if args.output is not None:
            print("gcs review: error: -o applies to a .tlog or a folder, not an .rrd",
                  file=sys.stderr)
            return 2
    else:
        rrd = args.output or path.with_suffix(".rrd")
        try:
            data = review.tlog_to_rrd(path, rrd)
        except ValueError as e:
            print(f"gcs review: error: {e}", file=sys.stderr)
            return 2
        n_alt = sum(len(c.log_us) for e, c in data.columns.items()
                    if e in review.ALTITUDE_ENTITIES or e.startswith("height/"))
        print(f"gcs review: {path} ({sum(data.counts.values())} messages, {n_alt} altitude "
              f"samples) -> {rrd}")
    if args.serve:
        return review.serve_rrd(rrd, args.web_port, args.grpc_port, args.hold)
    return 0


def run_compare(args: argparse.Namespace) -> int:
    from gcs_tools import review

    for d in args.dirs:
        if not (d / "plant_truth.json").exists():
            print(f"gcs compare: error: {d} has no gcs sim records", file=sys.stderr)
            return 2
    if args.labels is not None and len(args.labels) != len(args.dirs):
        print("gcs compare: error: give one label per folder", file=sys.stderr)
        return 2
    labels = review.compare_rrd(args.dirs, args.output, args.labels)
    print(f"gcs compare: {', '.join(labels)} -> {args.output}")
    if args.serve:
        return review.serve_rrd(args.output, args.web_port, args.grpc_port, args.hold)
    return 0
