"""The GCS link over real UDP with our own `gcs` tools: signing on, then param and mode."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.netutil import free_udp_port

PY = sys.executable

SignedSim = tuple[str, Path, Path, "subprocess.Popen[str]"]
"""The vehicle's URL, the key file, the output folder and the gcs sim process."""


def _gcs(*args: str, timeout_s: float = 180) -> subprocess.CompletedProcess[str]:
    return subprocess.run([PY, "-m", "gcs_tools", *args], capture_output=True, text=True,
                          timeout=timeout_s)


@pytest.fixture
def signed_sim(tmp_path: Path) -> Iterator[SignedSim]:
    key = tmp_path / "key.txt"
    key.write_text("correct horse battery staple\n")
    port = free_udp_port()
    out = tmp_path / "run"
    proc = subprocess.Popen(
        # paced, and long: every test ends it (SIGINT) when done; a flight that ended by
        # itself while a loaded machine started the tools would fail them by the clock
        [PY, "-m", "gcs_tools", "sim", "--quiet", "--speed", "4", "--sea-state", "1",
         "--duration", "7200", "--gcs-port", str(port), "--signing-key", str(key),
         "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True)
    try:
        yield f"udpout:127.0.0.1:{port}", key, out, proc
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
        proc.communicate(timeout=300)  # bounds against a hang, not a guess of its speed


def test_signing_over_udp(signed_sim: SignedSim, tmp_path: Path) -> None:
    """Signed: height command accepted and flown; unsigned / wrong key: no answer at all."""
    url, key, out, _ = signed_sim
    wrong = tmp_path / "wrong.txt"
    wrong.write_text("not the key\n")
    r = _gcs("alt", "30", "--connect", url, "--signing-key", str(key), "--wait",
             "--tolerance", "0.5", "--hold", "2", "--wait-timeout", "300", timeout_s=400)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "MAV_RESULT_ACCEPTED" in r.stdout
    for extra in ([], ["--signing-key", str(wrong)]):
        r = _gcs("alt", "40", "--connect", url, "--timeout", "3", *extra)
        assert r.returncode == 2, r.stdout + r.stderr  # never acknowledged
        assert "MAV_RESULT_ACCEPTED" not in r.stdout
    r = _gcs("param", "get", "ALT_CEIL", "--connect", url, "--signing-key", str(key))
    assert r.returncode == 0 and "ALT_CEIL = 150" in r.stdout, r.stdout + r.stderr


def test_param_and_mode_over_udp(signed_sim: SignedSim) -> None:
    url, key, out, _ = signed_sim
    k = ["--connect", url, "--signing-key", str(key)]
    r = _gcs("param", "set", "NDO_L0", "2.5", *k)
    assert r.returncode == 0 and "NDO_L0 = 2.5" in r.stdout, r.stdout + r.stderr
    r = _gcs("param", "set", "NDO_L0", "500", *k)
    assert r.returncode == 1 and "NDO_L0 = 2.5" in r.stdout, r.stdout + r.stderr
    r = _gcs("param", "list", *k)
    assert r.returncode == 0 and len(r.stdout.splitlines()) >= 29, r.stdout + r.stderr
    r = _gcs("mode", "GUIDED", *k)
    assert r.returncode == 0 and "ACCEPTED" in r.stdout
    deadline = time.monotonic() + 300  # a bound against a hang: each try is a new process
    while time.monotonic() < deadline:
        r = _gcs("mode", *k)
        if r.stdout.strip() == "GUIDED":
            break
    assert r.stdout.strip() == "GUIDED"


def test_signing_counters_after_the_flight(signed_sim: SignedSim) -> None:
    url, key, out, proc = signed_sim
    # signed first: its answer proves the vehicle is up, so the unsigned attempts that follow
    # reach it (sent before its port is bound, they would be lost, not rejected)
    r = _gcs("alt", "25", "--connect", url, "--signing-key", str(key))
    assert r.returncode == 0, r.stdout + r.stderr
    r = _gcs("alt", "25", "--connect", url, "--timeout", "2")
    assert r.returncode == 2
    # stop the flight and read the vehicle's counters
    proc.send_signal(signal.SIGINT)  # gcs sim stops both processes; they write summaries
    proc.communicate(timeout=300)
    s = json.loads((out / "autopilot_summary.json").read_text())["signing"]
    assert s["enabled"] is True
    assert s["rejected"] >= 1  # the unsigned attempts
    assert s["good"] >= 1
