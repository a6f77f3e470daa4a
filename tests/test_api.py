"""The Python API (issue 25, docs/api.md): ``seaskim.fly`` equals ``gcs fly`` for the same
flight, ``seaskim.sim`` / ``load`` read back what ``gcs sim`` wrote, ``seaskim.campaign``'s
DataFrame, keywords refused with the offending name, the docstrings' examples, and importing
``seaskim`` staying cheap."""

from __future__ import annotations

import doctest
import importlib
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

try:
    import pandas as pd
except ImportError:  # the api extra; CI installs it (.[dev])
    if "CI" in os.environ:
        raise
    pytest.skip("pandas is not installed (pip install -e '.[api]')", allow_module_level=True)

import seaskim
from gcs_tools.flight import SIGNALS

ROOT = Path(__file__).resolve().parents[1]
DONE_WHEN = ("import seaskim; r = seaskim.fly(controller='ndoab-lift', preset='realistic', "
             "sea_state=5); print(r.metrics['rmse_m'], r.records.shape)")


def _same(a: Any, b: Any) -> bool:
    """Equal as JSON values (NaN equal to NaN)."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


def test_the_issue_command_equals_gcs_fly(tmp_path: Path) -> None:
    """Given the issue's command and gcs fly --json for the same flight (the whole 708 s
    realistic sea-state-5 flight of ndoab-lift), when both run, then the API's metrics are
    gcs fly's, key for key (but the wall time), and its records one row a frame."""
    out = subprocess.run([sys.executable, "-c", DONE_WHEN], capture_output=True, text=True,
                         check=True, cwd=tmp_path, timeout=300)
    rmse_text, shape_text = out.stdout.strip().split(" ", 1)
    js = tmp_path / "fly.json"
    subprocess.run([sys.executable, "-m", "gcs_tools", "fly", "--controller", "ndoab-lift",
                    "--preset", "realistic", "--sea-state", "5", "--json", str(js)],
                   capture_output=True, text=True, check=True, cwd=tmp_path, timeout=300)
    cli = json.loads(js.read_text())
    assert float(rmse_text) == cli["rmse_m"]
    assert shape_text == f"({cli['steps']}, {len(SIGNALS) - 1})"
    assert cli["steps"] == 70801 and cli["outcome"] == "completed"
    r = seaskim.fly(controller="ndoab-lift", preset="realistic", sea_state=5)
    assert r.metrics.pop("wall_time_s") > 0 and cli.pop("wall_time_s") > 0
    assert _same(r.metrics, cli)
    assert r.outcome == "completed" and r.exit_code == 0


def test_fly_records_are_the_in_process_series() -> None:
    """The records are gcs_tools.flight.fly's series of the same flight, as a DataFrame
    indexed by t_s (units in the column names), every column bit for bit."""
    from autopilot.reference import PaperScenario
    from gcs_tools.flight import FlightSpec, fly

    r = seaskim.fly(controller="ndoab-lift", preset="realistic", encounter="head", sea_state=4,
                    seed=2, duration=30.0, wind_mps=8.0)
    spec = FlightSpec(controller="ndoab-lift", preset="realistic", encounter="head",
                      sea_level=4, seed=2, scenario=PaperScenario(duration_s=30.0),
                      honest=(("wind_u19_5_m_s", 8.0),))
    series = fly(spec).series
    assert r.records.index.name == "t_s"
    np.testing.assert_array_equal(r.records.index.to_numpy(), series["t_s"])
    assert list(r.records.columns) == list(SIGNALS[1:])
    for name in SIGNALS[1:]:
        np.testing.assert_array_equal(r.records[name].to_numpy(), series[name], err_msg=name)
    assert r.metrics["key"] == spec.key()


@pytest.mark.parametrize(("flags", "error", "names"), [
    ({"sea_sate": 5}, TypeError, ("sea_sate", "sea_state")),
    ({"sea_state": 9}, ValueError, ("sea_state",)),
    ({"controller": "nope"}, ValueError, ("controller", "nope")),
    ({"duration": "long"}, ValueError, ("duration",)),
    ({"ideal_plant": 1}, TypeError, ("ideal_plant",)),
    ({"seed": [1, 2]}, TypeError, ("seed",)),
    ({"wind_mps": -3.0}, ValueError, ("wind_u19_5_m_s",)),
    ({"wind_mps": 3.0, "wind_u19_5_m_s": 3.0}, TypeError, ("wind_mps", "wind_u19_5_m_s")),
    ({"fault": "no-such-fault"}, ValueError, ("fault",)),
])
def test_bad_keywords_are_refused_by_name(flags: dict[str, Any], error: type[Exception],
                                          names: tuple[str, ...]) -> None:
    """Given a keyword the command line would refuse, seaskim.fly raises TypeError or
    ValueError naming it, at once (no flight, no exit)."""
    with pytest.raises(error) as info:
        seaskim.fly(**flags)
    assert info.traceback[-1].frame.f_globals["__name__"].startswith("gcs_tools.api")
    for name in names:
        assert name in str(info.value)


def test_keywords_are_the_flags() -> None:
    """Every flag of gcs fly / sim / campaign is a keyword (long flag, - as _)."""
    from gcs_tools.api import keywords

    for command in ("fly", "sim", "campaign"):
        names = keywords.keywords(command)
        flags = {o for a in keywords.parser(command)._actions for o in a.option_strings
                 if o.startswith("--") and o != "--help"}
        assert {f"--{n.replace('_', '-')}" for n in names if names[n].option_strings} == flags
    assert {"sea_state", "wind_mps", "fault", "radar_beam_deg"} <= set(keywords.keywords("fly"))
    assert {"param", "out", "speed", "link_loss"} <= set(keywords.keywords("sim"))
    assert {"spec", "seeds", "sea_states", "no_report"} <= set(keywords.keywords("campaign"))


def test_sim_and_load(tmp_path: Path) -> None:
    """Given a two-process flight, when read back with load, then its metrics are the
    summary.json gcs sim wrote and its trajectory the in-process flight's (the lockstep
    SITL and gcs fly fly the same code: bit for bit)."""
    out = tmp_path / "sim"
    r = seaskim.sim(controller="ndoab-lift", preset="realistic", sea_state=5, duration=8.0,
                    out=out, quiet=True, param={"H_MIN": 2.0})
    assert r.outcome == "completed" and r.exit_code == 0 and r.path == out
    assert _same(r.metrics, json.loads((out / "summary.json").read_text()))
    back = seaskim.load(out)
    assert isinstance(back, seaskim.Flight)
    assert _same(back.metrics, r.metrics)
    pd.testing.assert_frame_equal(back.records, r.records)
    inproc = seaskim.fly(controller="ndoab-lift", preset="realistic", sea_state=5, duration=8.0)
    assert r.records.shape == inproc.records.shape == (801, len(SIGNALS) - 1)
    for name in ("h_m", "theta_rad", "thrust_n", "elevator_rad", "d_hat_m_s2"):
        np.testing.assert_array_equal(r.records[name].to_numpy(),
                                      inproc.records[name].to_numpy(), err_msg=name)
    assert r.metrics["rmse_m"] == inproc.metrics["rmse_m"]


def test_sim_refuses_bad_settings_before_starting(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="NO_SUCH_PARAM"):
        seaskim.sim(param={"NO_SUCH_PARAM": 1.0}, out=tmp_path / "x", quiet=True)
    assert not (tmp_path / "x").exists()
    with pytest.raises(TypeError, match="speeed"):
        seaskim.sim(speeed=2.0)
    with pytest.raises(FileNotFoundError, match="summary.json"):
        seaskim.load(tmp_path)


def test_campaign_dataframe(tmp_path: Path) -> None:
    """Given a 2 x 2 grid, the campaign's DataFrame has a row per flight, each flight's
    metrics equal to seaskim.fly's of the same flight, and load(out) reads it back."""
    out = tmp_path / "c"
    df = seaskim.campaign(controllers=["ndoab-lift", "pid"], sea_states=[5],
                          presets=["realistic"], seeds=2, duration=6.0, jobs=1, out=out)
    assert isinstance(df, pd.DataFrame) and len(df) == 4 and df.attrs["missing"] == 0
    assert (out / "summary.md").exists() and (out / "flights.parquet").exists()
    assert sorted(zip(df.controller, df.seed, strict=True)) == [
        ("ndoab-lift", 0), ("ndoab-lift", 1), ("pid", 0), ("pid", 1)]
    row = df[(df.controller == "pid") & (df.seed == 1)].iloc[0]
    one = seaskim.fly(controller="pid", sea_state=5, preset="realistic", seed=1, duration=6.0)
    assert row.rmse_m == one.metrics["rmse_m"] and row.outcome == "completed"
    assert df.rmse_m.dtype == np.float64
    back = seaskim.load(out)
    assert isinstance(back, pd.DataFrame)
    pd.testing.assert_frame_equal(back.sort_values("key").reset_index(drop=True),
                                  df.sort_values("key").reset_index(drop=True))
    with pytest.raises(ValueError, match="bad spec"):
        seaskim.campaign(seeds=[-1], out=tmp_path / "bad")


@pytest.mark.parametrize("module", ["gcs_tools.api.flights", "seaskim"])
def test_docstring_examples(module: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                            ) -> None:
    """The examples in the API's docstrings run and give what they show (seaskim.gym's:
    tests/test_gym.py)."""
    monkeypatch.chdir(tmp_path)
    result = doctest.testmod(importlib.import_module(module),
                             optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
    assert result.attempted >= 2


def test_import_seaskim_stays_cheap() -> None:
    """import seaskim imports nothing of the API (nor numpy, pandas, gcs_tools); the first
    use of seaskim.fly loads it."""
    code = ("import sys, seaskim; heavy = [m for m in sys.modules if m.split('.')[0] in "
            "('gcs_tools', 'autopilot', 'sitl_plant', 'numpy', 'pandas', 'gymnasium')]; "
            "print(heavy); seaskim.fly; print('gcs_tools.api.flights' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout.split("\n")
    assert out[:2] == ["[]", "True"]
    with pytest.raises(AttributeError, match="no_such_name"):
        seaskim.no_such_name  # noqa: B018
