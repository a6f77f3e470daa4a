"""Start the autopilot and sitl-plant processes on 127.0.0.1, watch them fly, stop them.

:func:`run` owns the two child processes; what they leave behind is summarised by
:mod:`gcs_tools.sitl.summary`.
"""

from __future__ import annotations

import argparse
import os
import secrets
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO

from autopilot.reference import PaperScenario
from gcs_tools.sitl.summary import AUTOPILOT_STOPPED, describe_exit, summarise
from gcs_tools.terminal import StatusLine
from seaskim.compile_progress import COMPILING
from seaskim.outcomes import EXIT_OUTCOME, ExitCode
from seaskim.procutil import EXIT_OUTPUT, PLANT_KEY_ENV, STOP, stop_signals_blocked
from sitl_plant.faults import fault_argv
from sitl_plant.honest import honest_argv
from sitl_plant.preview import preview_argv
from sitl_plant.process import TRUTH_COLUMNS
from sitl_plant.sensor_options import sensor_argv

STOP_WORK_S = 0.05
"""A stopped child that spends less CPU time than this in a stop's ``timeout_s`` is not
working on its exit (asleep or stuck): it is killed. One busy on its records gets several
tenths of a second in 5 s however loaded the machine (13 % of a core at a load of 15)."""
STOP_CAP_S = 300.0
"""The longest a stop waits for a child that keeps working (one spinning for ever)."""
_CLK_TCK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


class _Child:
    """A child process whose stderr and stdout are echoed with a prefix (and kept); a
    'READY ...' line on stdout is kept apart (:meth:`read_ready`). Both pipes are always
    read: a child writing to a pipe nobody reads would block once it is full."""

    def __init__(self, name: str, argv: list[str], quiet: bool,
                 echo: Callable[[str], None], stopped_codes: frozenset[int] = frozenset()
                 ) -> None:
        self.name = name
        self._echo = echo
        self.stopped_codes = stopped_codes
        """The exit codes by which this child says a stop signal ended it (README, "Exit
        codes": sitl-plant 130, the autopilot 0)."""
        # born with SIGINT/SIGTERM/SIGHUP blocked until its stop flag is in place: a Ctrl-C
        # to the whole process group during its start-up sets its flag, never kills it (a
        # child that never installs it only stops by stop()'s kill after its timeout)
        with stop_signals_blocked():
            self.proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                         text=True, bufsize=1)
        self.lines: list[str] = []
        self.life = Liveness(self.proc.pid)
        self.ready_line: str | None = None
        self._ready = threading.Event()
        self._quiet = quiet
        self.calm_stop = False
        """Set when gcs sim stops this child after a completed flight: its "stopped by
        SIGTERM" line is then not echoed (gcs sim says "flight done" itself)."""
        assert self.proc.stderr is not None and self.proc.stdout is not None
        self._t = threading.Thread(target=self._pump, args=(self.proc.stderr,), daemon=True)
        self._t.start()
        self._t_out = threading.Thread(target=self._pump, args=(self.proc.stdout, True),
                                       daemon=True)
        self._t_out.start()

    def _pump(self, stream: IO[str], stdout: bool = False) -> None:
        for line in stream:
            if stdout and line.startswith("READY") and self.ready_line is None:
                self.ready_line = line.strip()
                self._ready.set()
                continue
            self.lines.append(line.rstrip())
            self.life.said(line)
            if self.calm_stop and line.startswith(f"{self.name}: stopped by SIG"):
                continue
            if not self._quiet:
                self._echo(f"[{self.name}] {line.rstrip()}")
        if stdout:
            self._ready.set()  # closed: it has ended (or closed its stdout) without READY

    def tail(self, n: int = 12) -> str:
        """The last ``n`` lines of its stderr, indented, for a report after a crash ("" if it
        wrote nothing): with --quiet they were not echoed (issue 12 item 12)."""
        self._t.join(0.5)  # the pipe's last lines (the process has ended)
        lines = self.lines[-n:]
        return "".join(f"\n  [{self.name}] {line}" for line in lines)

    def read_ready(self, silence_s: float) -> str:
        """The 'READY ...' line from stdout, or raise RuntimeError if the child exits first or
        shows no sign of life for ``silence_s`` (:class:`Liveness`): no fixed deadline, a
        cold start compiles for as long as it needs (issue 19)."""
        while not self._ready.wait(0.05):
            if STOP:
                raise _Interrupted
            self.check_alive(silence_s, "become ready")
        if self.ready_line is None:
            code = self.proc.wait()  # its stdout closed: it is ending
            if STOP or code in self.stopped_codes:  # a signal to the process group
                raise _Interrupted
            raise RuntimeError(f"{self.name} exited with code {code} before it was ready"
                               + self.tail(5))
        return self.ready_line

    def check_alive(self, silence_s: float, waiting_to: str) -> None:
        """Raise RuntimeError (with its stderr's tail) if it has shown no sign of life for
        ``silence_s``; it is then stopped."""
        quiet_s = self.life.silent_for_s()
        if quiet_s > silence_s:
            self.stop(timeout_s=2.0)
            raise RuntimeError(
                f"{self.name} did not {waiting_to}: no sign of life for {quiet_s:.0f} s (no "
                "output, and no CPU time spent on a compile it announced); stopped it"
                + self.tail(8))

    def stop(self, timeout_s: float = 5.0, calm: bool = False,
             cap_s: float = STOP_CAP_S) -> int:
        """SIGTERM, then wait for it to exit for as long as it works on its way out (writing
        its records and summary: on a busy machine that can take many times its quiet time);
        SIGKILL once it has spent less than :data:`STOP_WORK_S` of CPU time in ``timeout_s``
        (asleep, stuck) or was compiling (a compile is no work on its exit: a Ctrl-C during
        a cold start must not wait for it), or after ``cap_s`` in all. Its exit code."""
        if self.proc.poll() is None:
            self.calm_stop = calm
            self.proc.send_signal(signal.SIGTERM)
            t0 = window_t = time.monotonic()
            window_cpu = self.life.cpu_s()
            while True:
                try:
                    self.proc.wait(0.1)
                    break
                except subprocess.TimeoutExpired:
                    now = time.monotonic()
                    if now - t0 > cap_s:
                        break
                    if now - window_t >= timeout_s:
                        cpu = self.life.cpu_s()
                        if (cpu is None or window_cpu is None or self.life.compiling
                                or cpu - window_cpu < STOP_WORK_S):
                            break
                        window_t, window_cpu = now, cpu
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()
        self._t.join(1.0)
        self._t_out.join(1.0)
        return int(self.proc.returncode)


class Liveness:
    """When a starting child last showed a sign of life: a line on stdout or stderr, or CPU
    time spent while its last line announced a compile (numba holds no lock on the output
    but a compile step can take long between two "still compiling" lines on a busy machine).
    A child sleeping or blocked without a word is stuck; one that compiles is not, however
    long it takes (``seaskim.compile_progress``)."""

    def __init__(self, pid: int) -> None:
        self._stat = Path(f"/proc/{pid}/stat")
        self.last_s = time.monotonic()
        self.compiling = False
        self._cpu = self._cpu_ticks()

    def said(self, line: str) -> None:
        """A line from the child (any thread)."""
        self.last_s = time.monotonic()
        self.compiling = COMPILING in line and "compiled in" not in line

    def cpu_s(self) -> float | None:
        """The CPU time it has spent (user + system, s), None once it has ended."""
        ticks = self._cpu_ticks()
        return None if ticks is None else ticks / _CLK_TCK

    def _cpu_ticks(self) -> int | None:
        try:  # fields 14 and 15 (utime, stime), after the parenthesised command name
            fields = self._stat.read_text().rsplit(")", 1)[1].split()
            return int(fields[11]) + int(fields[12])
        except (OSError, IndexError, ValueError):
            return None  # not Linux, or it has ended

    def silent_for_s(self) -> float:
        """Seconds since the last sign of life (sampling its CPU time now)."""
        now = time.monotonic()
        cpu = self._cpu_ticks()
        if cpu is not None and self._cpu is not None and cpu > self._cpu and self.compiling:
            self.last_s = now
        self._cpu = cpu
        return now - self.last_s


class _Interrupted(Exception):
    """STOP was set (SIGINT, SIGTERM, SIGHUP), or a child says a stop signal ended it:
    raised by run()'s own polls, between steps, never from inside a signal handler."""


_KILLED_BY_STOP_SIGNAL = frozenset(-int(s) for s in STOP.SIGNALS)
"""A child killed by SIGINT/SIGTERM/SIGHUP before its handler (not since it starts with them
blocked; kept for a child started some other way)."""
PLANT_STOPPED = frozenset({int(ExitCode.INTERRUPTED)}) | _KILLED_BY_STOP_SIGNAL
"""sitl-plant's exit codes when a stop signal ended it."""
AUTOPILOT_SIGNALLED = frozenset({int(ExitCode.OK)}) | _KILLED_BY_STOP_SIGNAL
"""The autopilot's exit codes when a stop signal ended it (a server: its one way to exit 0)."""
FLIGHT_ENDED = frozenset(int(c) for c in (ExitCode.OK, ExitCode.IMPACT, ExitCode.DIVERGED,
                                          ExitCode.ENVELOPE, ExitCode.WRITE_FAILED))
"""sitl-plant's exit codes of a flight that ended by itself, whatever signal came after: a
signal then leaves the flight's outcome and exit code as they are (0 for a completed one).
Link loss is not one of them when gcs sim was signalled: the autopilot's stop ends the link."""


CHILD_SILENCE_S = 60.0
"""How long a starting child may show no sign of life (:class:`Liveness`) before ``gcs sim``
calls it stuck; a compile says "still compiling" every 10 s, however long it takes."""


def _argv(module: str) -> list[str]:
    return [sys.executable, "-m", module]


STALE = ("summary.json", "plant_summary.json", "autopilot_summary.json", "plant_truth.f64",
         "plant_truth.json", "autopilot_debug.f64", "autopilot_debug.json")
"""An earlier flight's files in OUT, removed before a flight (the progress reads one)."""


def prepare_out(out: Path) -> None:
    """Create OUT and remove an earlier flight's files; OSError names the path (gcs sim
    reports it once, exit :attr:`ExitCode.WRITE_FAILED`)."""
    out.mkdir(parents=True, exist_ok=True)
    for stale in STALE:
        (out / stale).unlink(missing_ok=True)


def run(args: argparse.Namespace) -> int:
    """Fly one two-process flight as ``gcs sim ARGS`` asks; its exit code (:class:`ExitCode`)."""
    params: dict[str, float] = args.checked_params  # set by gcs_tools.commands.sim
    out: Path = args.out
    prepare_out(out)
    if args.link_timeout is None:
        args.link_timeout = 0.5 if args.speed is not None else 5.0
    ap_argv = _argv("autopilot") + [
        "--bind", f"127.0.0.1:{args.autopilot_port}", "--controller", args.controller,
        "--paper-gains", str(args.sea_state), "--rate", str(args.rate), "--out", str(out),
        "--exit-on-link-loss", "--plant-timeout", str(args.link_timeout)]
    ap_argv += [a for k, v in params.items() if k != "CTRL_TYPE" for a in ("--param", f"{k}={v}")]
    if args.speed is not None:
        ap_argv += ["--spin", "0"]  # paced: frames are milliseconds apart, never busy-wait
    if args.gcs_port is None:  # 14555, or a free port if that one is taken (several sims)
        ap_argv += ["--gcs-bind", "127.0.0.1:14555", "--gcs-port-fallback"]
    else:
        ap_argv += ["--gcs-bind", f"127.0.0.1:{args.gcs_port}"]
    if args.signing_key is not None:
        ap_argv += ["--signing-key", str(args.signing_key)]
    # The plant link is signed with a fresh key per flight, handed over in the environment
    # (not on a command line other users can read); the children die with gcs sim (kill -9).
    os.environ[PLANT_KEY_ENV] = secrets.token_hex(32)
    ap_argv += ["--parent-pid", str(os.getpid())]
    t0 = time.perf_counter()
    children: list[_Child] = []
    plant_code = ap_code = None
    interrupted = False
    progress = _SimProgress(out / "plant_truth.f64", len(TRUTH_COLUMNS), args.rate,
                            args.duration, enabled=not args.quiet)
    try:
        if STOP:  # a signal while OUT was being prepared: no child is started
            raise _Interrupted
        ap = _Child("autopilot", ap_argv, args.quiet, progress.status.echo,
                    AUTOPILOT_SIGNALLED)
        children.append(ap)
        ready = ap.read_ready(CHILD_SILENCE_S)
        fields = dict(f.split("=", 1) for f in ready.split()[1:])
        ap_addr = fields["plant_link"]
        progress.status.echo(f"gcs sim: vehicle GCS link on {fields.get('gcs_link')} (e.g. "
                             f"gcs alt 20 --wait --connect udpout:{fields.get('gcs_link')})")
        plant_argv = _argv("sitl_plant") + [
            "--autopilot", ap_addr, "--bind", f"127.0.0.1:{args.plant_port}",
            "--sea-state", str(args.sea_state), "--preset", args.preset,
            "--encounter", args.encounter, "--seed", str(args.seed),
            "--duration", str(args.duration), "--rate", str(args.rate),
            "--physics-rate", str(args.physics_rate), "--out", str(out),
            "--link-loss", str(args.link_loss), "--link-dup", str(args.link_dup),
            "--link-reorder", str(args.link_reorder), "--link-timeout", str(args.link_timeout),
            # the autopilot has compiled all it needs before READY: its first reply is a
            # matter of milliseconds, so a silence this long means it is gone
            "--startup-timeout", "30",
            *sensor_argv(args), *honest_argv(args),
            *preview_argv(getattr(args, "preview_sensor", None)),
            "--parent-pid", str(os.getpid())]
        if args.speed is not None:
            plant_argv += ["--speed", str(args.speed)]
        if args.faults:  # the hold phase a random onset is drawn in: the scenario's
            plant_argv += [*fault_argv(args), "--hold-from",
                           repr(PaperScenario(duration_s=args.duration).descent_end_s)]
        if STOP:
            raise _Interrupted
        plant = _Child("sitl-plant", plant_argv, args.quiet, progress.status.echo,
                       PLANT_STOPPED)
        children.insert(0, plant)  # stopped first: its records end with the autopilot's
        while plant.proc.poll() is None:
            if STOP:
                raise _Interrupted
            if not progress.started():  # until its first frame: compiling, or stuck?
                plant.check_alive(CHILD_SILENCE_S, "start flying")
            if ap.proc.poll() is not None and ap_code is None:
                if STOP:  # the same signal ended the autopilot (checked again: it may have
                    raise _Interrupted  # come while this turn ran)
                ap_code = ap.proc.returncode  # report the loss now; the plant's link-loss
                progress.close()              # rules then end the flight
                _report(ap, ap_code, args.quiet)
            progress.show()
            time.sleep(0.05)
        progress.close()
        plant_code = plant.stop()
        # the signal that stopped the plant reached gcs too (a process group), or only the
        # plant: either way an interruption, unless the flight had ended by itself before
        if plant_code not in FLIGHT_ENDED and (STOP or plant_code in PLANT_STOPPED):
            raise _Interrupted
        if plant_code not in EXIT_OUTCOME or plant_code == EXIT_OUTPUT:
            _report(plant, plant_code, args.quiet)
        if plant_code not in EXIT_OUTCOME:
            if ap_code is None:
                # the plant died: give the autopilot the time to notice the silence itself
                deadline = time.monotonic() + args.link_timeout + 2.0
                while ap.proc.poll() is None and time.monotonic() < deadline and not STOP:
                    time.sleep(0.05)
                ap_code = ap.proc.poll()
        if ap_code is None:  # the flight is over: gcs stops the autopilot, as planned
            ap_code = ap.stop(calm=plant_code in EXIT_OUTCOME)
            if ap_code in AUTOPILOT_STOPPED and plant_code in EXIT_OUTCOME:
                why = "flight done" if plant_code == ExitCode.OK else "flight ended"
                print(f"gcs sim: {why}, autopilot stopped", file=sys.stderr, flush=True)
            elif ap_code not in (*AUTOPILOT_STOPPED, ExitCode.LINK_LOST):
                _report(ap, ap_code, args.quiet)
    except (KeyboardInterrupt, _Interrupted):
        progress.close()
        plant_code, ap_code = _stop_interrupted(children, plant_code, ap_code)
        interrupted = plant_code not in FLIGHT_ENDED  # else the flight was done before
    except RuntimeError as e:
        if not STOP:
            print(f"gcs sim: error: {e}", file=sys.stderr)
            return ExitCode.PROCESS_DIED
        progress.close()
        plant_code, ap_code = _stop_interrupted(children, plant_code, ap_code)
        interrupted = True  # what raised was the signal's doing (a child it stopped)
    finally:
        progress.close()
        for c in children:
            c.stop()
    wall = time.perf_counter() - t0
    # interrupted too: summary.json says so, with the metrics of the frames flown
    return summarise(args, out, plant_code, ap_code, wall, interrupted=interrupted)


def _stop_interrupted(children: list[_Child], plant_code: int | None, ap_code: int | None
                      ) -> tuple[int | None, int | None]:
    """Stop the children after a signal (the plant first); their exit codes."""
    why = f" ({STOP.signame})" if STOP else ""
    print(f"gcs sim: interrupted{why}, stopping both processes", file=sys.stderr, flush=True)
    for c in children:
        code = c.stop()
        if c.name == "sitl-plant":
            plant_code = code
        elif ap_code is None:
            ap_code = code
    return plant_code, ap_code


def _report(child: _Child, code: int | None, quiet: bool) -> None:
    """Say at once how a child ended unexpectedly; with --quiet, with its stderr's tail."""
    if code == EXIT_OUTPUT:  # it named the file it could not write (summary: output_error)
        said = [ln for ln in child.lines if ": error:" in ln][-1:]
        if quiet and said:  # not echoed: show its one line
            print(f"[{child.name}] {said[0]}", file=sys.stderr, flush=True)
        return
    tail = child.tail() if quiet else ""
    print(f"gcs sim: {child.name} {describe_exit(code)}{tail}", file=sys.stderr, flush=True)


class _SimProgress:
    """Simulated time flown so far, read from the size of the plant's truth record (flushed
    every 0.5 s): a line rewritten every 0.5 s on a terminal, a line every 10 s otherwise."""

    def __init__(self, path: Path, n_columns: int, rate_hz: float, duration_s: float,
                 enabled: bool) -> None:
        self.path, self.row_bytes, self.duration_s = path, 8 * n_columns, duration_s
        self.rate_hz = rate_hz
        self.enabled = enabled
        self._started = False
        self.status = StatusLine(tty_every_s=0.5, log_every_s=10.0)

    def started(self) -> bool:
        """Whether the plant's truth record has its first rows (its flight has begun)."""
        if not self._started:
            try:
                self._started = self.path.stat().st_size >= self.row_bytes
            except OSError:
                pass
        return self._started

    def show(self) -> None:
        if not self.enabled or not self.status.due():
            return
        try:
            rows = self.path.stat().st_size // self.row_bytes
        except OSError:
            return
        t_s = min(rows / self.rate_hz, self.duration_s)
        frac = t_s / self.duration_s if self.duration_s > 0 else 1.0
        wall = self.status.last - self.status.t0
        self.status.show(f"gcs sim: {t_s:7.1f} / {self.duration_s:.0f} s simulated "
                         f"({100 * frac:3.0f} %), {wall:6.1f} s wall")

    def close(self) -> None:
        self.status.close()
