"""`gcs sim` refuses a bad setting before it starts anything: exit 2, the reason, no files."""

from __future__ import annotations

import signal
from collections.abc import Iterator
from pathlib import Path

import pytest

from gcs_tools.__main__ import main

BAD = [
    (["--duration", "-5"], "--duration"),
    (["--duration", "nan"], "--duration"),
    (["--rate", "0"], "sensor_rate_hz"),
    (["--rate", "3"], "whole multiple"),
    (["--rate", "30", "--physics-rate", "30"], "whole number of microseconds"),
    (["--physics-rate", "150"], "whole multiple"),
    (["--param", "NDO_L0=abc"], "not a number"),
    (["--param", "NDO_L0=1e9"], "NDO_L0"),
    (["--param", "FOO=1"], "unknown parameter 'FOO'"),
    (["--param", "NDO_L0"], "NAME=VALUE"),
    (["--speed", "0"], "--speed"),
    (["--speed", "-1"], "--speed"),
    (["--link-loss", "1.5"], "--link-loss"),
    (["--link-timeout", "0"], "--link-timeout"),
]


@pytest.mark.parametrize(("flags", "reason"), BAD, ids=[" ".join(f) for f, _ in BAD])
def test_bad_setting_is_refused_before_anything_starts(
        flags: list[str], reason: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    assert main(["sim", *flags, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gcs sim: error: ") and reason in err, err
    assert not out.exists()  # no process ran, no file was written


def test_gcs_fly_refuses_a_bad_duration(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["fly", "--duration", "-1"]) == 2
    assert "gcs fly: error: " in capsys.readouterr().err


def test_gcs_review_refuses_a_file_without_mavlink(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    junk = tmp_path / "notes.tlog"
    junk.write_text("not a MAVLink log\n" * 50)
    assert main(["review", str(junk)]) == 2
    assert "holds no MAVLink message" in capsys.readouterr().err
    assert not junk.with_suffix(".rrd").exists()


def test_gcs_tools_refuse_a_connection_string_that_cannot_open(
        capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["alt", "20", "--connect", "/nonexistent/serial-port"]) == 2
    assert "cannot connect with --connect" in capsys.readouterr().err


@pytest.fixture
def keep_signal_handlers() -> Iterator[None]:
    """The process mains install SIGTERM/SIGINT handlers; give pytest its own back."""
    saved = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)}
    yield
    for s, handler in saved.items():
        signal.signal(s, handler)


def test_processes_refuse_unresolvable_or_unbindable_addresses(
        capsys: pytest.CaptureFixture[str], keep_signal_handlers: None) -> None:
    from autopilot.__main__ import main as autopilot_main
    from sitl_plant.__main__ import main as plant_main

    assert plant_main(["--autopilot", "no-such-host.invalid:5761", "--duration", "1"]) == 2
    assert "cannot resolve --autopilot" in capsys.readouterr().err
    assert plant_main(["--autopilot", "127.0.0.1:5761", "--bind", "10.255.254.253:5760",
                       "--duration", "1"]) == 2
    assert "cannot bind the plant link" in capsys.readouterr().err
    assert autopilot_main(["--bind", "10.255.254.253:5761", "--no-gcs"]) == 2
    assert "cannot bind the plant link" in capsys.readouterr().err
    assert autopilot_main(["--bind", "127.0.0.1:0", "--gcs-bind", "127.0.0.1:0",
                           "--gcs-target", "no-such-host.invalid:14550"]) == 2
    assert "cannot resolve --gcs-target" in capsys.readouterr().err
