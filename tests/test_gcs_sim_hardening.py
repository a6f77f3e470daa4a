"""Issue 12 on the ground side, on real ``gcs sim`` processes over UDP (127.0.0.1 only; every
wait bounded in wall time): item 8 (signals), 9 (full disk), 11 (paced kill -9), 12 (--quiet
crash), and issue 13 item 9 (a calm end)."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from seaskim.outcomes import ExitCode, Outcome
from seaskim.records import read_records
from tests.netutil import free_udp_port
from tests.simsignals import ENV, signal_trial

PY = sys.executable


def _sim(out: Path, *extra: str) -> list[str]:
    return [PY, "-m", "gcs_tools", "sim", "--out", str(out), "--gcs-port",
            str(free_udp_port()), *extra]


# -------------------------------------------------------------------------- item 8
@pytest.mark.parametrize("seed", range(10))
def test_signal_at_a_random_moment_of_gcs_sim(tmp_path: Path, seed: int) -> None:
    """SIGINT or SIGTERM at a random moment of a gcs sim (rerun on or off): exit 130, or 0 if
    the flight was done; no traceback; every JSON whole or absent; no child left
    (benchmarks/gcs_sim_signals.py runs 100 of these)."""
    t = signal_trial(tmp_path, random.Random(seed))
    assert not t.problems, t


def test_sigint_during_gcs_imports_gives_no_traceback(tmp_path: Path) -> None:
    """The signal lands in the imports of `gcs` (its sub-commands import numpy and the
    autopilot's tables, before main()'s try block): as soon as numpy's extension is mapped,
    SIGINT or SIGTERM: exit 130, no traceback (before: a KeyboardInterrupt traceback, or
    killed by SIGTERM)."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        p = subprocess.Popen(_sim(tmp_path, "--rerun", "none"), stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=ENV)
        _wait_mapped(p.pid, "_multiarray_umath")
        p.send_signal(sig)
        _, err = p.communicate(timeout=30)
        assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
        assert p.returncode == ExitCode.INTERRUPTED, err
        assert not (tmp_path / "plant_truth.f64").exists()  # stopped before the flight


def _wait_mapped(pid: int, library: str, timeout_s: float = 20.0) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if library in Path(f"/proc/{pid}/maps").read_text():
            return
        time.sleep(0.001)
    raise AssertionError(f"{library} never loaded")


# -------------------------------------------------------------------------- item 9
def test_full_disk_under_gcs_sim_is_output_error(tmp_path: Path) -> None:
    """flight.tlog is /dev/full: the plant exits 8 naming the file; gcs sim reports
    output_error (not "plant died"), exit 8, one error line, no traceback, both processes
    stopped, the records written so far readable."""
    (tmp_path / "flight.tlog").symlink_to("/dev/full")
    r = subprocess.run(_sim(tmp_path, "--rerun", "none", "--quiet", "--duration", "20"),
                       capture_output=True, text=True, env=ENV, timeout=120)
    assert r.returncode == ExitCode.WRITE_FAILED, r.stderr
    assert "Traceback" not in r.stdout + r.stderr, r.stderr
    errors = [ln for ln in r.stderr.splitlines() if "error:" in ln]
    assert len(errors) == 1 and "flight.tlog" in errors[0] and "No space left" in errors[0], \
        r.stderr
    assert "died" not in r.stderr and "exited with code" not in r.stderr, r.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["outcome"] == Outcome.OUTPUT_ERROR
    assert len(read_records(tmp_path / "plant_truth")["t_s"]) > 10


@pytest.mark.skipif(os.geteuid() != 0, reason="mounting a small tmpfs needs root")
def test_gcs_sim_on_a_full_tmpfs(tmp_path: Path) -> None:
    """--out on a 64 MiB tmpfs: exit 8, the full path named, no traceback, no child left, the
    rows written before readable, summary.json whole or absent (64 MiB: the first half
    second's batches of every file fit even at ~600x, ~860 B a frame without the recording;
    with 16 MiB the tlog's and the debug record's first batches could fill the disk before
    the truth record's first, as 4 MiB did at ~300x)."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64m", "tmpfs", str(mnt)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount tmpfs: {r.stderr}")
    try:
        # the disk fills at ~750 s simulated: 1-2 s wall quiet, minutes at a load of 15
        # (lockstep at ~10x); the timeout is a bound against a hang, not a guess of its speed
        r = subprocess.run(_sim(mnt, "--duration", "3000"), capture_output=True,
                           text=True, env=ENV, timeout=1800)
        assert r.returncode == ExitCode.WRITE_FAILED, r.stderr[-3000:]
        assert "Traceback" not in r.stdout + r.stderr, r.stderr[-3000:]
        assert str(mnt) in r.stderr and "No space left" in r.stderr, r.stderr[-3000:]
        rows = read_records(mnt / "plant_truth")
        assert len(rows["t_s"]) > 10
        if (mnt / "summary.json").exists():
            json.loads((mnt / "summary.json").read_text())
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


# ------------------------------------------------------------------- items 11 and 12
@pytest.mark.parametrize("victim", ["autopilot", "sitl_plant"])
def test_paced_kill9_of_a_child_is_reported_before_the_link_timeout(tmp_path: Path,
                                                                   victim: str) -> None:
    """Paced flight, kill -9 of one child: gcs sim says so at once, from its 50 ms poll (before:
    the autopilot's loss only after the plant's link timeout), before the survivor's link
    timeout, then exits 6 (PROCESS_DIED) with its files (the survivor's link timeout, the
    summary, flight.rrd). The link timeout is 10 s here, so that the order of the two events
    is the test, not the clock: gcs reports within ~0.05 s on a quiet machine (printed), and
    only a machine that starved it for 10 s could put the survivor's line first."""
    p = subprocess.Popen(_sim(tmp_path, "--rerun", "file", "--duration", "600", "--speed", "2",
                              "--link-timeout", "10"),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    assert p.stderr is not None
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (tmp_path / "plant_truth.f64").exists():
            time.sleep(0.05)
        time.sleep(1.0)
        kids = subprocess.run(["pgrep", "-P", str(p.pid), "-f", f"[-]m {victim}( |$)"],
                              capture_output=True, text=True).stdout.split()
        assert len(kids) == 1, kids
        t0 = time.monotonic()
        os.kill(int(kids[0]), signal.SIGKILL)
        name = "sitl-plant" if victim == "sitl_plant" else "autopilot"
        before: list[str] = []  # gcs's lines before its report (the children's echoed)
        for line in p.stderr:
            if line.startswith(f"gcs sim: {name} was killed by SIGKILL"):
                break
            before.append(line)
        seen_s = time.monotonic() - t0
        rest = p.stderr.read()
        p.wait(300)
        exit_s = time.monotonic() - t0
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    # the report is the poll's, not the survivor's link timeout's (the order of events)
    lost = [ln for ln in before if "LINK LOST" in ln]
    assert not lost, (seen_s, lost)
    # then the survivor's link timeout (10 s), the summary and flight.rrd: a bound against
    # a hang only
    assert exit_s < 300.0, exit_s
    assert p.returncode == ExitCode.PROCESS_DIED, rest
    assert "Traceback" not in rest, rest
    json.loads((tmp_path / "summary.json").read_text())
    print(f"{victim} kill -9 reported after {seen_s:.3f} s, gcs sim done after {exit_s:.3f} s")


_CRASH_AT_FRAME_300 = """
import builtins, sys
if sys.orig_argv[1:3] == ["-m", "autopilot"]:
    _import = builtins.__import__
    def _hook(name, *a, **k):
        m = _import(name, *a, **k)
        v = sys.modules.get("autopilot.vehicle")
        cls = getattr(v, "PlantLinkEndpoint", None)
        if cls is not None and not hasattr(cls, "_faulted"):
            on_datagram, n = v.PlantLinkEndpoint.on_datagram, [0]
            def faulty(self, data):
                n[0] += 1
                if n[0] == 300:
                    raise RuntimeError("injected fault at frame 300")
                return on_datagram(self, data)
            v.PlantLinkEndpoint.on_datagram, v.PlantLinkEndpoint._faulted = faulty, True
        return m
    builtins.__import__ = _hook
"""


def test_quiet_crash_shows_the_childs_stderr(tmp_path: Path) -> None:
    """--quiet, the autopilot raises in the middle of the flight (a fault injected by a
    sitecustomize): gcs sim's report shows the tail of its stderr (the exception), not only
    "exited with code 1"."""
    site = tmp_path / "site"
    site.mkdir()
    (site / "sitecustomize.py").write_text(_CRASH_AT_FRAME_300)
    env = {**ENV, "PYTHONPATH": os.pathsep.join([str(site), ENV.get("PYTHONPATH", "")])}
    r = subprocess.run(_sim(tmp_path / "out", "--rerun", "none", "--quiet", "--duration", "20"),
                       capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == ExitCode.PROCESS_DIED, r.stderr
    assert "gcs sim: autopilot exited with code 1" in r.stderr, r.stderr
    assert "[autopilot] RuntimeError: injected fault at frame 300" in r.stderr, r.stderr


# ------------------------------------------------------------------- issue 13 item 9
def test_a_completed_flight_ends_calmly(tmp_path: Path) -> None:
    """The end of a default flight reads as normal: "flight done, autopilot stopped", no
    "stopped by SIGTERM" and no status line glued to a child's line."""
    r = subprocess.run(_sim(tmp_path, "--rerun", "none", "--duration", "5"),
                       capture_output=True, text=True, env=ENV, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "stopped by SIGTERM" not in r.stderr, r.stderr
    assert "gcs sim: flight done, autopilot stopped" in r.stderr, r.stderr
    for line in r.stderr.splitlines():
        assert line.count("gcs sim:") + line.count("[sitl-plant]") + \
            line.count("[autopilot]") <= 1, line
