"""Issue 12 on the real processes over UDP (127.0.0.1 only; every wait bounded in wall time):
items 1, 3, 4, 6, 7, 8 (children), 9 (children), 12.

Each test launches `autopilot`, `sitl-plant` or `gcs sim` with Popen handles and talks UDP to
them; attackers and floods are bounded in count and time.
"""

from __future__ import annotations

import json
import math
import os
import random
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from seaskim import wire
from seaskim.outcomes import ExitCode
from seaskim.records import read_records
from tests.netutil import free_udp_port
from tests.simsignals import wait_stop_flag_installed

PY = sys.executable
M = mavlink
ENV = {**os.environ, "RERUN_ANALYTICS": "0"}
ENV.pop("SEASKIM_PLANT_KEY", None)


class Autopilot:
    """An `autopilot` process on free ports, its READY line read."""

    def __init__(self, out: Path, *extra: str, env: dict[str, str] | None = None) -> None:
        self.gcs_port = free_udp_port()
        self.proc = subprocess.Popen(
            [PY, "-m", "autopilot", "--out", str(out), "--gcs-bind",
             f"127.0.0.1:{self.gcs_port}", "--gcs-target", "127.0.0.1:9", *extra],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env or ENV)
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline()  # bounded by the test timeout of the caller
        assert line.startswith("READY"), line + self.stop()[1]
        fields = dict(f.split("=", 1) for f in line.split()[1:])
        host, port = fields["plant_link"].rsplit(":", 1)
        self.plant_addr = (host, int(port))

    def stop(self, sig: int = signal.SIGTERM) -> tuple[int, str]:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            _, err = self.proc.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            _, err = self.proc.communicate()
        return self.proc.returncode, err


@pytest.fixture
def autopilot(tmp_path: Path) -> Iterator[Autopilot]:
    ap = Autopilot(tmp_path)
    try:
        yield ap
    finally:
        ap.stop()


def _sock() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.settimeout(0.2)
    return s


def _sensor(t_us: int, session: int = 9, **field: float) -> wire.SensorWire:
    w = wire.sensor_wire(t_us, 50.0, 0.0, 0.0, 50.0, 25.0, 0.0, 0.0697, 0.0)
    return w._replace(session=session, **field)


def _exchange(s: socket.socket, addr: tuple[str, int], data: bytes, tries: int = 20
              ) -> bytes | None:
    """Send until a reply comes (bounded): None if the autopilot never answered."""
    for _ in range(tries):
        s.sendto(data, addr)
        try:
            return s.recv(65535)
        except TimeoutError:
            continue
    return None


def _acks(s: socket.socket, deadline_s: float, command: int) -> list[object]:
    rx = M.MAVLink(None)
    end = time.monotonic() + deadline_s
    out = []
    while time.monotonic() < end and not out:
        try:
            data = s.recv(65535)
        except TimeoutError:
            continue
        for m in rx.parse_buffer(data) or []:
            if m.get_type() == "COMMAND_ACK" and m.command == command:
                out.append(m)
    return out


# -------------------------------------------------------------------------- item 1
def test_nan_command_does_not_kill_the_vehicle(autopilot: Autopilot, tmp_path: Path) -> None:
    """DO_SET_MODE param2 = NaN over UDP: COMMAND_ACK DENIED, the process lives, the next
    command is ACCEPTED, and the summary counts one handler error."""
    s = _sock()
    gcs = M.MAVLink(None, srcSystem=255, srcComponent=190)
    gcs_addr = ("127.0.0.1", autopilot.gcs_port)
    for bad in (math.nan, math.inf):
        s.sendto(M.MAVLink_command_long_message(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, bad, 0, 0,
                                                0, 0, 0).pack(gcs), gcs_addr)
        acks = _acks(s, 10.0, M.MAV_CMD_DO_SET_MODE)
        assert [a.result for a in acks] == [M.MAV_RESULT_DENIED]  # type: ignore[attr-defined]
    assert autopilot.proc.poll() is None
    s.sendto(M.MAVLink_command_long_message(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, 15, 0, 0, 0, 0,
                                            0).pack(gcs), gcs_addr)
    acks = _acks(s, 10.0, M.MAV_CMD_DO_SET_MODE)
    assert [a.result for a in acks] == [M.MAV_RESULT_ACCEPTED]  # type: ignore[attr-defined]
    code, err = autopilot.stop()
    assert code == 0 and "Traceback" not in err, err
    summary = json.loads((tmp_path / "autopilot_summary.json").read_text())
    assert summary["gcs_counters"]["handler_errors"] == 2
    assert summary["final_mode"] == "GUIDED"


# ---------------------------------------------------------------------- items 3, 12
def test_non_finite_and_huge_sensor_values_are_counted(autopilot: Autopilot,
                                                       tmp_path: Path) -> None:
    """NaN/inf/1e20..1e30 in x, h_cal, the radar and a huge stamp, plus empty datagrams:
    dropped and counted (out_of_range, empty); a good frame before and after is answered."""
    s = _sock()
    addr = autopilot.plant_addr
    assert _exchange(s, addr, wire.encode_sensors(_sensor(0), 0, 1, 25)) is not None
    bad = [_sensor(10_000, x_m=math.nan), _sensor(10_000, z_m=math.inf),
           _sensor(10_000, x_m=1e20), _sensor(10_000, z_m=-1e30),
           _sensor(10_000, radar_z_m=math.inf), _sensor(10_000, radar_vz_m_s=1e25),
           _sensor(2**62)]
    for w in bad:
        s.sendto(wire.encode_sensors(w, 0, 1, 25), addr)
    for _ in range(3):
        s.sendto(b"", addr)
    # a good next frame is still answered (the socket processes in order)
    assert _exchange(s, addr, wire.encode_sensors(_sensor(10_000), 2, 1, 25)) is not None
    code, err = autopilot.stop()
    assert code == 0 and "Traceback" not in err, err
    c = json.loads((tmp_path / "autopilot_summary.json").read_text())
    assert c["link_counters"]["out_of_range"] == len(bad)
    assert c["link_counters"]["empty"] == 3
    assert c["steps"] == 2 and c["resets"] == 0


# -------------------------------------------------------------------------- item 4
def test_autopilot_binds_to_its_plant(autopilot: Autopilot, tmp_path: Path) -> None:
    """Once a plant's frame decoded, another source port (other session, a stamp far ahead)
    is dropped by the kernel: no reset, no step, no reply."""
    plant, attacker = _sock(), _sock()
    addr = autopilot.plant_addr
    assert _exchange(plant, addr, wire.encode_sensors(_sensor(0, 5), 0, 1, 25)) is not None
    for k in range(40):
        attacker.sendto(wire.encode_sensors(_sensor(10_000 * (k + 30), session=77), 0, 1, 25),
                        addr)
    with pytest.raises(TimeoutError):
        attacker.recv(65535)
    assert _exchange(plant, addr, wire.encode_sensors(_sensor(10_000, 5), 2, 1, 25)) is not None
    autopilot.stop()
    c = json.loads((tmp_path / "autopilot_summary.json").read_text())
    assert c["resets"] == 0 and c["steps"] == 2 and c["gaps"] == 0


def test_a_new_plant_may_join_after_link_loss(tmp_path: Path) -> None:
    """The binding lasts as long as the link: after --plant-timeout of silence a plant on
    another port (a new session) is answered, and the vehicle resets for it."""
    ap = Autopilot(tmp_path, "--plant-timeout", "0.3")
    try:
        first, second = _sock(), _sock()
        assert _exchange(first, ap.plant_addr, wire.encode_sensors(_sensor(0, 5), 0, 1, 25))
        assert _exchange(second, ap.plant_addr, wire.encode_sensors(_sensor(0, 6), 0, 1, 25),
                         tries=1) is None  # bound to the first
        deadline = time.monotonic() + 10
        reply = None
        while reply is None and time.monotonic() < deadline:  # until the loss is declared
            reply = _exchange(second, ap.plant_addr,
                              wire.encode_sensors(_sensor(0, 6), 0, 1, 25), tries=1)
        assert reply is not None
    finally:
        code, err = ap.stop()
    assert code == 0 and "LINK LOST" in err, err
    s = json.loads((tmp_path / "autopilot_summary.json").read_text())
    assert s["resets"] == 1 and s["steps"] == 2


def test_plant_link_signing_over_udp(tmp_path: Path) -> None:
    """With a key in $SEASKIM_PLANT_KEY, frames signed with another key or unsigned are
    counted and never stepped, and do not bind the autopilot; a frame with the key is."""
    key, other = bytes(range(32)), bytes(range(1, 33))
    ap = Autopilot(tmp_path, env={**ENV, "SEASKIM_PLANT_KEY": key.hex()})
    try:
        forger, plant = _sock(), _sock()
        addr = ap.plant_addr
        assert _exchange(forger, addr, wire.encode_sensors(
            _sensor(0), 0, 1, 25, wire.LinkSigning(other)), tries=3) is None
        assert _exchange(forger, addr, wire.encode_sensors(_sensor(0), 0, 1, 25),
                         tries=3) is None
        reply = _exchange(plant, addr, wire.encode_sensors(_sensor(0), 0, 1, 25,
                                                           wire.LinkSigning(key)))
        assert reply is not None and reply[2] & 1  # the reply is signed too
        c = wire.LinkCounters()
        assert wire.decode_actuator_datagram(reply, c, 1, wire.LinkSigning(key)) is not None
    finally:
        code, err = ap.stop()
    assert code == 0, err
    s = json.loads((tmp_path / "autopilot_summary.json").read_text())
    assert s["plant_signing"] is True and s["steps"] == 1
    assert s["link_counters"]["bad_signature"] >= 6 and s["link_counters"]["unsigned"] >= 6


def _truth(out: Path) -> dict[str, np.ndarray]:
    return read_records(out / "plant_truth")


@pytest.fixture(scope="module")
def clean_flight(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("clean")
    r = subprocess.run([PY, "-m", "gcs_tools", "sim", "--quiet", "--rerun", "none", "--out",
                        str(out), "--duration", "30", "--seed", "4", "--gcs-port",
                        str(free_udp_port())], capture_output=True, text=True, timeout=240,
                       env=ENV)
    assert r.returncode == 0, r.stdout + r.stderr
    return out


def test_attacker_on_the_plant_link_changes_nothing(clean_flight: Path, tmp_path: Path) -> None:
    """During a lockstep flight an attacker sends, from its own port, well-formed sensor
    frames (another session, stamps ahead), forged HIL_ACTUATOR_CONTROLS for every stamp
    around the current one (thrust 0, elevator full down) and frames signed with another key
    to both ports: the plant truth is bit-identical to a clean flight."""
    plant_port, ap_port = free_udp_port(), free_udp_port()
    proc = subprocess.Popen(
        [PY, "-m", "gcs_tools", "sim", "--quiet", "--rerun", "none", "--out", str(tmp_path),
         "--duration", "30", "--seed", "4", "--plant-port", str(plant_port),
         "--autopilot-port", str(ap_port), "--gcs-port", str(free_udp_port())],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    other = wire.LinkSigning(bytes(32))
    sent = 0
    deadline = time.monotonic() + 120
    truth = tmp_path / "plant_truth.f64"
    while proc.poll() is None and time.monotonic() < deadline:
        k = truth.stat().st_size // (8 * 15) if truth.exists() else 0
        for j in range(k, k + 300, 3):  # forged replies around the frame in flight
            stamp = j * 10_000
            forged = wire.encode_actuators(wire.actuator_wire(stamp, 0.0, -0.5), 0, 1, 1)
            s.sendto(forged, ("127.0.0.1", plant_port))
            s.sendto(wire.encode_actuators(wire.actuator_wire(stamp, 800.0, 0.5), 0, 1, 1,
                                           other), ("127.0.0.1", plant_port))
        for j in (k + 10, k + 40, 0):
            s.sendto(wire.encode_sensors(_sensor(j * 10_000, session=201), 0, 1, 25),
                     ("127.0.0.1", ap_port))
            s.sendto(wire.encode_sensors(_sensor(j * 10_000, session=202), 0, 1, 25, other),
                     ("127.0.0.1", ap_port))
        sent += 1
        time.sleep(0.005)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, out + err
    assert sent >= 20, "the flight ended before the attack"
    a, b = _truth(clean_flight), _truth(tmp_path)
    assert len(a["t_s"]) == len(b["t_s"]) == 3001
    for col in a:
        assert np.array_equal(a[col], b[col], equal_nan=True), col
    ap = json.loads((tmp_path / "autopilot_summary.json").read_text())
    assert ap["resets"] == 0 and ap["plant_signing"] is True


def test_paced_flight_ignores_stamps_ahead_from_another_port(tmp_path: Path) -> None:
    """Paced (x5): an attacker's frames with stamps 10-40 frames ahead and another session,
    from its own port: no reset, no real frame dropped as stale (before: both)."""
    ap_port = free_udp_port()
    proc = subprocess.Popen(
        [PY, "-m", "gcs_tools", "sim", "--quiet", "--rerun", "none", "--out", str(tmp_path),
         "--duration", "20", "--speed", "5", "--autopilot-port", str(ap_port), "--gcs-port",
         str(free_udp_port())], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=ENV)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    truth = tmp_path / "plant_truth.f64"
    deadline = time.monotonic() + 60
    sent = 0
    while proc.poll() is None and time.monotonic() < deadline:
        k = truth.stat().st_size // (8 * 15) if truth.exists() else 0
        for j in (k + 10, k + 40):
            for session in (201, 0):
                s.sendto(wire.encode_sensors(_sensor(j * 10_000, session=session), 0, 1, 25),
                         ("127.0.0.1", ap_port))
                sent += 1
        time.sleep(0.01)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, out + err
    assert sent >= 100
    ap = json.loads((tmp_path / "autopilot_summary.json").read_text())
    assert ap["resets"] == 0 and ap["stale"] == 0, ap


# -------------------------------------------------------------------------- item 7
def test_kill9_of_gcs_sim_leaves_no_process(tmp_path: Path) -> None:
    """kill -9 of gcs sim: both children are gone (PR_SET_PDEATHSIG via --parent-pid), the
    plant stopped by that signal, not by its link timeout (outcome stopped, not
    link_lost), and their summaries are whole JSON (they stopped as on SIGTERM). About 0.1 s
    on a quiet machine; the wait is a bound against a hang, so that a loaded machine, where
    writing the summaries takes seconds, does not fail it by the clock."""
    proc = subprocess.Popen(
        [PY, "-m", "gcs_tools", "sim", "--quiet", "--rerun", "none", "--out", str(tmp_path),
         "--duration", "600", "--speed", "5", "--gcs-port", str(free_udp_port())],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV)
    deadline = time.monotonic() + 60
    kids: list[int] = []
    while time.monotonic() < deadline and not (tmp_path / "plant_truth.f64").exists():
        time.sleep(0.05)
    r = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True, text=True)
    kids = [int(x) for x in r.stdout.split()]
    assert len(kids) == 2, r.stdout
    time.sleep(0.5)  # fly a little
    t0 = time.monotonic()
    proc.kill()
    proc.wait(10)
    while time.monotonic() - t0 < 120 and any(_alive(k) for k in kids):
        time.sleep(0.02)
    gone_s = time.monotonic() - t0
    assert not any(_alive(k) for k in kids), "children left behind"
    print(f"children gone {gone_s:.3f} s after kill -9")
    plant = json.loads((tmp_path / "plant_summary.json").read_text())
    assert plant["outcome"] == "stopped", plant["outcome"]
    json.loads((tmp_path / "autopilot_summary.json").read_text())


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split()[2]
    except OSError:
        return False
    return state != "Z"


# ------------------------------------------------------------------- item 8 (children)
def _pair(out: Path, *plant_extra: str) -> tuple[Autopilot, subprocess.Popen[str]]:
    ap = Autopilot(out)
    plant = subprocess.Popen(
        [PY, "-m", "sitl_plant", "--autopilot", f"127.0.0.1:{ap.plant_addr[1]}", "--out",
         str(out), "--duration", "600", *plant_extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    return ap, plant


@pytest.mark.parametrize("seed", range(4))
def test_signal_at_a_random_moment_closes_files_whole(tmp_path: Path, seed: int) -> None:
    """SIGINT or SIGTERM to each child at a random moment (including during its imports): no
    traceback, exit 130 (plant) / 0 (autopilot), summaries parse, records readable."""
    rng = random.Random(seed)
    ap, plant = _pair(tmp_path)
    wait_stop_flag_installed(plant.pid)  # earlier, Python's own start-up owns SIGINT
    time.sleep(rng.uniform(0.0, 1.5))
    sig_p, sig_a = rng.choice([signal.SIGINT, signal.SIGTERM]), rng.choice(
        [signal.SIGINT, signal.SIGTERM])
    plant.send_signal(sig_p)
    ap.proc.send_signal(sig_a)
    _, perr = plant.communicate(timeout=30)
    ap.proc.wait(timeout=30)  # its own signal stops it; a second one could land in Python's
    acode, aerr = ap.stop()  # finalisation, where the default handler is back (exit -15)
    for err in (perr, aerr):
        assert "Traceback" not in err, err
    assert acode == 0, aerr
    if (tmp_path / "plant_summary.json").exists():  # absent only if stopped in the imports
        assert plant.returncode == 130, perr
        json.loads((tmp_path / "plant_summary.json").read_text())
        read_records(tmp_path / "plant_truth")
    else:
        assert plant.returncode in (130, -sig_p), perr
    json.loads((tmp_path / "autopilot_summary.json").read_text())
    dbg = read_records(tmp_path / "autopilot_debug")
    assert len((tmp_path / "autopilot_debug.f64").read_bytes()) == 8 * len(dbg) * len(
        dbg["time_usec"])  # whole rows only


def test_sigint_during_the_imports_gives_no_traceback(tmp_path: Path) -> None:
    for module in ("autopilot", "sitl_plant"):
        p = subprocess.Popen([PY, "-m", module, "--autopilot", "127.0.0.1:9"]
                             if module == "sitl_plant" else [PY, "-m", module, "--no-gcs"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
        wait_stop_flag_installed(p.pid)  # then SIGINT lands in the numpy/numba imports
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=30)
        assert "Traceback" not in err and "KeyboardInterrupt" not in err, (module, err)


# ------------------------------------------------------------------- item 9 (children)
@pytest.mark.parametrize("who", ["sitl_plant", "autopilot"])
def test_full_disk_gives_one_message_and_exit_8(tmp_path: Path, who: str) -> None:
    """The record file of one process is /dev/full (every write: ENOSPC): that process exits
    6 with one line naming the file, no traceback; the other stops by the link rules."""
    stem = "plant_truth" if who == "sitl_plant" else "autopilot_debug"
    (tmp_path / f"{stem}.f64").symlink_to("/dev/full")
    ap, plant = _pair(tmp_path, "--link-timeout", "1")
    try:
        _, perr = plant.communicate(timeout=60)
    finally:
        acode, aerr = ap.stop()
    err, code = (perr, plant.returncode) if who == "sitl_plant" else (aerr, acode)
    assert code == ExitCode.WRITE_FAILED, err
    assert "Traceback" not in perr + aerr, perr + aerr
    lines = [ln for ln in err.splitlines() if ": error:" in ln]
    assert len(lines) == 1 and f"{stem}.f64" in lines[0] and "No space left" in lines[0], err


@pytest.mark.skipif(os.geteuid() != 0, reason="mounting a small tmpfs needs root")
def test_full_tmpfs_keeps_what_was_written_readable(tmp_path: Path) -> None:
    """--out on a 64 MiB tmpfs (a flight writes ~860 B a frame: full after ~78,000 frames, over
    a second of wall time even at ~600x real time): exit 8 (WRITE_FAILED) naming the file; the
    rows written before are whole and readable; both processes are gone. (Each record file
    flushes every 0.5 s; a 16 MiB tmpfs filled within the first 0.5 s at ~600x, at the tlog's
    and the debug record's first flush, before the truth record's first: seen on a clean
    clone.)"""
    mnt = tmp_path / "small"
    mnt.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64m", "tmpfs", str(mnt)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount tmpfs: {r.stderr}")
    try:
        ap, plant = _pair(mnt, "--link-timeout", "1", "--duration", "3000")  # 300,000 frames
        try:
            _, perr = plant.communicate(timeout=120)
        finally:
            acode, aerr = ap.stop()
        assert "Traceback" not in perr + aerr, perr + aerr
        codes = (plant.returncode, acode)
        assert ExitCode.WRITE_FAILED in codes, (codes, perr, aerr)
        assert "No space left" in perr + aerr
        rows = read_records(mnt / "plant_truth")
        assert len(rows["t_s"]) > 10
        assert np.all(np.diff(rows["t_s"]) > 0)
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


# -------------------------------------------------------------------------- item 6
def test_peer_table_is_capped(autopilot: Autopilot, tmp_path: Path) -> None:
    """1000 source ports each send a heartbeat: only the first GCS_PEER_CAP become telemetry
    peers (before: all 1000, each stream sent 1000 times); the rest are refused, counted."""
    from autopilot.process import GCS_PEER_CAP
    hb = M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, 8, 0, 0, 4, 3).pack(
        M.MAVLink(None, srcSystem=255, srcComponent=190))
    socks = [_sock() for _ in range(1000)]
    try:
        for s in socks:
            s.sendto(hb, ("127.0.0.1", autopilot.gcs_port))
            time.sleep(0.0002)  # in order: the first ones are the first seen

        def streams_to(s: socket.socket) -> bool:
            end = time.monotonic() + 2.5  # HEARTBEAT streams at 1 Hz
            while time.monotonic() < end:
                try:
                    if s.recv(65535):
                        return True
                except TimeoutError:
                    continue
            return False
        assert streams_to(socks[0])
        assert not streams_to(socks[-1])
    finally:
        for s in socks:
            s.close()
    autopilot.stop()
    ap = json.loads((tmp_path / "autopilot_summary.json").read_text())
    assert ap["gcs_peers_refused"] == 1000 - GCS_PEER_CAP


def test_flood_during_lockstep_changes_nothing(clean_flight: Path, tmp_path: Path) -> None:
    """A lockstep flight while 1000 source ports send heartbeats and junk commands to the GCS
    port (2000 a second, the rate of the issue's report): plant truth bit-identical."""
    # the flood's ports bound first: an unbound socket takes a port at its first send,
    # which could be the one the autopilot is about to bind (seen: EADDRINUSE, exit 6)
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(1000)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    gcs_port = free_udp_port()
    proc = subprocess.Popen(
        [PY, "-m", "gcs_tools", "sim", "--quiet", "--rerun", "none", "--out", str(tmp_path),
         "--duration", "30", "--seed", "4", "--gcs-port", str(gcs_port)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    gmav = M.MAVLink(None, srcSystem=255, srcComponent=190)
    msgs = [M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, 8, 0, 0, 4, 3).pack(gmav),
            M.MAVLink_command_long_message(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, math.nan, 0, 0,
                                           0, 0, 0).pack(gmav)]
    deadline = time.monotonic() + 120
    sent = 0
    try:
        while proc.poll() is None and time.monotonic() < deadline:
            t_round = time.monotonic()
            for i, s in enumerate(socks):
                s.sendto(msgs[i % 2], ("127.0.0.1", gcs_port))
                sent += 1
            time.sleep(max(0.0, 0.5 - (time.monotonic() - t_round)))
        out, err = proc.communicate(timeout=60)
    finally:
        for s in socks:
            s.close()
    assert proc.returncode == 0, out + err
    assert sent >= 2000
    a, b = _truth(clean_flight), _truth(tmp_path)
    for col in a:
        assert np.array_equal(a[col], b[col], equal_nan=True), col
    ap = json.loads((tmp_path / "autopilot_summary.json").read_text())
    assert ap["gcs_peers_refused"] > 0 and ap["gcs_counters"]["handler_errors"] > 0
