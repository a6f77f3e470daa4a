"""`gcs sim` refuses a bad setting before it starts anything: exit 2, the reason, no files."""

from __future__ import annotations

from pathlib import Path

import pytest

from gcs_tools.__main__ import main

BAD = [
    (["--duration", "-5"], "--duration"),
    (["--duration", "nan"], "--duration"),
    (["--rate", "0"], "sensor_rate_hz"),
    (["--rate", "3"], "whole multiple"),
    (["--rate", "30", "--physics-rate", "30"], "whole microseconds"),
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
