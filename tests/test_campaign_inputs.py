"""`gcs campaign` refuses a bad spec or --out before any flight (issue 12 item 10): unknown
top-level keys or tables exit 2 naming them, negative seeds exit 2 naming them, an --out that
cannot be written is one message (exit 8), never a traceback."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from seaskim.outcomes import ExitCode

ENV = {**os.environ, "RERUN_ANALYTICS": "0"}
SMALL = '[grid]\ncontrollers = ["ndoab"]\nsea_states = [1]\nseeds = 1\n'


def _campaign(tmp_path: Path, toml: str,
              out: Path | None = None) -> subprocess.CompletedProcess[str]:
    spec = tmp_path / "spec.toml"
    spec.write_text(toml)
    return subprocess.run(
        [sys.executable, "-m", "gcs_tools", "campaign", str(spec), "--jobs", "1", "--out",
         str(out or tmp_path / "out"), "--duration", "1", "--no-report"],
        capture_output=True, text=True, env=ENV, timeout=120)


@pytest.mark.parametrize(("toml", "named"), [
    (SMALL + "[extra]\nx = 1\n", "'extra'"),
    ("typo = 3\n" + SMALL, "'typo'"),
    (SMALL.replace("seeds = 1", "seeds = [-1, 2]"), "-1"),
    (SMALL.replace("seeds = 1", "seeds = [1.5]"), "1.5"),
])
def test_bad_spec_exits_2_naming_the_key(tmp_path: Path, toml: str, named: str) -> None:
    r = _campaign(tmp_path, toml)
    assert r.returncode == ExitCode.USAGE, r.stderr
    assert "Traceback" not in r.stderr and named in r.stderr, r.stderr
    assert not (tmp_path / "out" / "flights.jsonl").exists()  # nothing flown


def test_unwritable_out_is_one_message(tmp_path: Path) -> None:
    (tmp_path / "a_file").write_text("")
    out = tmp_path / "a_file" / "campaign"  # below a regular file: ENOTDIR, even as root
    r = _campaign(tmp_path, SMALL, out)
    assert r.returncode == ExitCode.WRITE_FAILED, r.stderr
    assert "Traceback" not in r.stderr, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if "error" in ln]
    assert len(lines) == 1 and str(out) in lines[0], r.stderr


def test_honest_plant_keys_and_flight_keys() -> None:
    """The honest plant's campaign keys reach the flight; a flight on the plant of before
    issue 21 keeps its key, a realistic one on the honest plant gets a new one."""
    from gcs_tools.experiments.campaign_spec import flight_key, plant_options
    from gcs_tools.flight import FlightSpec

    opts = plant_options({"wind_mps": 5.0, "turbulence": "vonkarman", "dispersion": 0.02,
                          "ideal_plant": False})
    spec = opts.apply(FlightSpec(preset="realistic", encounter="head", sea_level=5))
    hp = spec.honest_plant()
    assert (hp.wind_u19_5_m_s, hp.turbulence, hp.dispersion) == (5.0, "vonkarman", 0.02)
    assert hp.servo_rate_deg_s > 0  # the rest is the preset's
    paper = FlightSpec()
    assert flight_key(paper, "x") == flight_key(plant_options({}).apply(paper), "x")
    assert flight_key(paper, "x").endswith("-x-" + __import__("hashlib").sha1(
        repr(paper).replace(", honest=(), ideal_plant=False, faults=(), preview=None)",
                            ")").encode()
    ).hexdigest()[:10])
    real = FlightSpec(preset="realistic", encounter="head", sea_level=5)
    ideal = plant_options({"ideal_plant": True}).apply(real)
    assert flight_key(real, "x") != flight_key(ideal, "x")
    assert flight_key(ideal, "x") == flight_key(real, "x").rsplit("-", 1)[0] + "-" + (
        __import__("hashlib").sha1(repr(real).replace(", honest=(), ideal_plant=False, "
                                                      "faults=(), preview=None)", ")")
                                   .encode()).hexdigest()[:10])
    with pytest.raises(ValueError, match="turbulence must be a str"):
        plant_options({"turbulence": 3})
