"""One ``gcs sim`` stopped by SIGINT or SIGTERM at a random moment, and what it left: shared by
tests/test_gcs_sim_hardening.py and tests/test_gcs_sim_signals.py (a few trials in CI) and
benchmarks/gcs_sim_signals.py (100).

:func:`signal_trial` signals gcs alone (``kill PID``); :func:`group_signal_trial` signals its
whole process group, as a terminal's Ctrl-C does (``kill -- -PGID``: gcs and both children at
once), at a moment picked by what the flight shows (a process started, its stop flag in place,
rows of the truth record, the plant's summary), never by a wall-clock guess.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from autopilot.vehicle import DEBUG_COLUMNS
from gcs_tools.jsonio import load_json
from sitl_plant.process import TRUTH_COLUMNS
from tests.netutil import free_udp_port

ENV = {**os.environ, "RERUN_ANALYTICS": "0"}
ENV.pop("SEASKIM_PLANT_KEY", None)

JSON_FILES = ("summary.json", "plant_summary.json", "autopilot_summary.json")


@dataclass
class Trial:
    """What one signalled ``gcs sim`` did."""

    signame: str
    delay_s: float
    rerun: bool
    code: int
    problems: list[str] = field(default_factory=list)
    """Empty when it behaved: exit 130 (or 0 if the flight was done), no traceback, every
    JSON file absent or whole, no temporary file left, no child left running."""


def wait_stop_flag_installed(pid: int, timeout_s: float = 20.0) -> None:
    """Until the process catches SIGHUP (only seaskim.procutil.STOP does; Python's own
    start-up catches SIGINT alone): /proc/PID/status SigCgt."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        try:
            status = Path(f"/proc/{pid}/status").read_text()
        except OSError:
            return
        cgt = int(next(ln for ln in status.splitlines() if ln.startswith("SigCgt:")).split()[1],
                  16)
        if cgt & (1 << (signal.SIGHUP - 1)):
            return
        time.sleep(0.001)
    raise AssertionError("the stop flag was never installed")


def _children(pid: int) -> list[int]:
    r = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True)
    return [int(x) for x in r.stdout.split()]


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except OSError:
        return False


def signal_trial(out: Path, rng: random.Random, max_delay_s: float = 4.0,
                 duration_s: float = 10.0) -> Trial:
    """Start ``gcs sim`` (rerun on or off, --quiet or not), wait until its stop flag is in
    place, sleep a random 0..``max_delay_s`` s (start-up, flight, summary, recording), send
    SIGINT or SIGTERM, and check what it left."""
    sig = rng.choice([signal.SIGINT, signal.SIGTERM])
    rerun = rng.random() < 0.5
    argv = [sys.executable, "-m", "gcs_tools", "sim", "--out", str(out), "--duration",
            str(duration_s), "--gcs-port", str(free_udp_port()),
            *(["--rerun", "file"] if rerun else ["--rerun", "none"]),
            *(["--quiet"] if rng.random() < 0.5 else [])]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=ENV)
    wait_stop_flag_installed(proc.pid)
    delay = rng.uniform(0.0, max_delay_s)
    time.sleep(delay)
    kids = _children(proc.pid)
    proc.send_signal(sig)
    try:
        stdout, stderr = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        stdout, stderr = proc.communicate()
    t = Trial(sig.name, delay, rerun, proc.returncode)
    if proc.returncode not in (0, 130):
        t.problems.append(f"exit {proc.returncode}")
    if "Traceback" in stdout + stderr or "KeyboardInterrupt" in stdout + stderr:
        t.problems.append("traceback: " + stderr[-2000:])
    for name in JSON_FILES:
        p = out / name
        if p.exists():
            try:
                json.loads(p.read_text())
            except ValueError as e:
                t.problems.append(f"{name}: {e}")
    if proc.returncode == 0 and not (out / "summary.json").exists():
        t.problems.append("exit 0 without summary.json")
    return _leftovers(t, out, kids)


PHASES = ("gcs_started", "autopilot_spawned", "autopilot_flag", "plant_spawned", "flying",
          "flight_done")
"""The moments of :func:`group_signal_trial`, each told by an event seen from outside:

- ``gcs_started``: gcs's stop flag is in place (its imports go on);
- ``autopilot_spawned``: gcs has started the autopilot (its interpreter is starting: the
  signals are blocked until its own flag is in place);
- ``autopilot_flag``: the autopilot's flag is in place (imports, compile or cache load);
- ``plant_spawned``: gcs has started the plant (the autopilot was READY);
- ``flying``: the truth record holds a random number of the flight's rows;
- ``flight_done``: the plant has written its summary (gcs stops the autopilot, reads the
  records, writes summary.json, closes flight.rrd): exit 0 is then the only right answer."""

TRUTH_ROW_BYTES = 8 * len(TRUTH_COLUMNS)
RECORDS = {"plant_truth": TRUTH_ROW_BYTES, "autopilot_debug": 8 * len(DEBUG_COLUMNS)}


@dataclass
class GroupTrial:
    """What one ``gcs sim`` signalled through its process group did."""

    signame: str
    phase: str
    rerun: bool
    quiet: bool
    speed: float | None
    code: int
    rows_at_signal: int = 0
    outcome: str | None = None
    wall_s: float = 0.0
    problems: list[str] = field(default_factory=list)
    """Empty when it behaved (see :func:`group_signal_trial`)."""


def _catches_sighup(pid: int) -> bool:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    cgt = int(next(ln for ln in status.splitlines() if ln.startswith("SigCgt:")).split()[1], 16)
    return bool(cgt & (1 << (signal.SIGHUP - 1)))


def _child_running(pid: int, module: str) -> int | None:
    """The pid of ``pid``'s child started as ``python -m MODULE``, if there is one now."""
    try:
        kids = Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    except OSError:
        return None
    for kid in kids:
        try:
            if module.encode() in Path(f"/proc/{kid}/cmdline").read_bytes().split(b"\0"):
                return int(kid)
        except OSError:
            continue
    return None


def _rows(path: Path) -> int:
    try:
        return path.stat().st_size // TRUTH_ROW_BYTES
    except OSError:
        return 0


def _wait_phase(proc: subprocess.Popen[str], out: Path, phase: str, target_rows: int,
                timeout_s: float) -> bool:
    """Poll (1 ms) until ``phase`` has come; False if gcs ended first or ``timeout_s``
    (wall, a bound: a flight that never gets there is a failure) passed."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if proc.poll() is not None:
            return False
        if phase == "gcs_started":
            came = _catches_sighup(proc.pid)
        elif phase == "autopilot_spawned":
            came = _child_running(proc.pid, "autopilot") is not None
        elif phase == "autopilot_flag":
            ap = _child_running(proc.pid, "autopilot")
            came = ap is not None and _catches_sighup(ap)
        elif phase == "plant_spawned":
            came = _child_running(proc.pid, "sitl_plant") is not None
        elif phase == "flying":  # or the flight ended first (a last block of rows)
            came = _rows(out / "plant_truth.f64") >= target_rows or \
                (out / "plant_summary.json").exists()
        else:
            came = (out / "plant_summary.json").exists()
        if came:
            return True
        time.sleep(0.001)
    raise AssertionError(f"phase {phase} never came within {timeout_s} s")


def _drain(stream: IO[str], into: list[str]) -> threading.Thread:
    t = threading.Thread(target=lambda: into.extend(stream), daemon=True)
    t.start()
    return t


def group_signal_trial(out: Path, rng: random.Random, phase: str | None = None,
                       env: dict[str, str] | None = None, wait_line: str | None = None,
                       timeout_s: float = 120.0,
                       sig: signal.Signals | None = None) -> GroupTrial:
    """Start ``gcs sim`` as the leader of its own process group (``start_new_session``, as a
    shell's job), wait for ``phase`` (random if None; :data:`PHASES`), then a random 0-20 ms
    more (spreading the moments within the phase, never needed for what follows) and send
    SIGINT or SIGTERM to the whole group. Rerun on or off, ``--quiet`` or not, lockstep or
    paced (``--speed``) at random. ``wait_line``: wait instead for gcs to echo a line
    containing it (e.g. "compiling", with an empty numba cache in ``env``).

    The trial behaved (no ``problems``) when: gcs exits within ``timeout_s`` with 130, or 0
    if the flight was done (always 0 after ``flight_done``), never 6 or any other code;
    summary.json says ``interrupted`` for 130 and ``completed`` for 0, and is present
    whenever gcs had started a child (a signal during gcs's own imports writes nothing),
    with the flight's metrics when the truth record holds rows; every JSON file parses;
    every record's header parses and its data is whole rows; no traceback, no temporary
    file and no child left. ``sig``: that signal every time (default: SIGINT or SIGTERM at
    random)."""
    sig = sig or rng.choice([signal.SIGINT, signal.SIGTERM])
    phase = phase or rng.choice(PHASES)
    rerun, quiet = rng.random() < 0.5, rng.random() < 0.5 and wait_line is None
    speed = rng.choice([10.0, 40.0]) if rng.random() < 0.3 else None
    duration_s = 20.0 if speed else 600.0  # 0.5-2 s paced; ~3-6 s of lockstep (the truth
    # record grows every 0.5 s of wall time: a few steps of progress to land between)
    argv = [sys.executable, "-m", "gcs_tools", "sim", "--out", str(out), "--duration",
            str(duration_s), "--gcs-port", str(free_udp_port()),
            "--rerun", "file" if rerun else "none", *(["--quiet"] if quiet else []),
            *(["--speed", str(speed)] if speed else [])]
    t0 = time.monotonic()
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env or ENV, start_new_session=True)
    assert proc.stdout is not None and proc.stderr is not None
    stdout: list[str] = []
    stderr: list[str] = []
    pumps = [_drain(proc.stdout, stdout), _drain(proc.stderr, stderr)]
    t = GroupTrial(sig.name, f"line:{wait_line}" if wait_line else phase, rerun, quiet, speed, 0)
    try:
        if wait_line is not None:
            end = time.monotonic() + timeout_s
            while not any(wait_line in ln for ln in stderr) and proc.poll() is None:
                assert time.monotonic() < end, f"no line with {wait_line!r}"
                time.sleep(0.005)
        else:
            target = rng.randint(1, int(0.9 * duration_s * 100))
            _wait_phase(proc, out, phase, target, timeout_s)
            time.sleep(rng.uniform(0.0, 0.02))
        kids = [k for k in (_child_running(proc.pid, m) for m in ("autopilot", "sitl_plant"))
                if k is not None]
        t.rows_at_signal = _rows(out / "plant_truth.f64")
        done_before = (out / "plant_summary.json").exists()
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            pass  # it had ended: then what it left is checked all the same
        proc.wait(timeout_s)
    except subprocess.TimeoutExpired:
        t.problems.append(f"gcs still running {timeout_s} s after the signal")
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        for p in pumps:
            p.join(5.0)
    t.code, t.wall_s = proc.returncode, time.monotonic() - t0
    text = "".join(stdout) + "".join(stderr)
    if t.code not in (0, 130):
        t.problems.append(f"exit {t.code}" + (" (a death reported)" if t.code == 6 else ""))
    if done_before and t.code != 0:
        t.problems.append(f"exit {t.code} after the flight was done (expected 0)")
    if "Traceback" in text or "KeyboardInterrupt" in text:
        t.problems.append("traceback: " + text[-2000:])
    for name in JSON_FILES:
        if (out / name).exists():
            try:
                json.loads((out / name).read_text())
            except ValueError as e:
                t.problems.append(f"{name}: {e}")
    summary = load_json(out / "summary.json")
    t.outcome = summary.get("outcome")
    if not (out / "summary.json").exists():
        if kids:
            t.problems.append("no summary.json (gcs had started a child)")
    elif t.outcome != {0: "completed", 130: "interrupted"}.get(t.code, t.outcome):
        t.problems.append(f"exit {t.code} with outcome {t.outcome}")
    rows = _rows(out / "plant_truth.f64")
    if summary and rows and "rmse_m" not in summary:
        t.problems.append(f"{rows} rows flown but no metrics in summary.json")
    if summary and not rows and summary.get("sim_time_s") != 0.0:
        t.problems.append("no row flown but sim_time_s != 0")
    for stem, row_bytes in RECORDS.items():
        data = out / f"{stem}.f64"
        if data.exists():
            try:
                json.loads((out / f"{stem}.json").read_text())
            except (OSError, ValueError) as e:
                t.problems.append(f"{stem}.json: {e}")
            if data.stat().st_size % row_bytes:
                t.problems.append(f"{stem}.f64: a torn last row")
    return _leftovers(t, out, kids)


def _leftovers(t: Any, out: Path, kids: list[int]) -> Any:
    """Add to ``t.problems`` the temporary files left in ``out`` and the children still
    running 2 s on; returns ``t``."""
    t.problems += [f"left {p.name}" for p in out.glob(".*.tmp")]
    end = time.monotonic() + 2.0
    while any(_alive(k) for k in kids) and time.monotonic() < end:
        time.sleep(0.02)
    t.problems += [f"child {k} still running" for k in kids if _alive(k)]
    return t
