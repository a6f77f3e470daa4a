"""The fault campaign's specs (issue 24 item 3, docs/fault-campaign.md): what
docs/faults/*.toml hold is what scripts/fault_campaign.py writes, they have the flights the
issue asks for, a scenario's ``params`` reach its flights, are checked, and survive the
resolved grid's TOML."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from gcs_tools.experiments.campaign_spec import flights, spec_from_mapping, spec_to_toml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
import fault_campaign  # noqa: E402


def _doc(name: str) -> dict:
    return tomllib.loads((ROOT / "docs" / "faults" / f"{name}.toml").read_text())


def test_the_committed_specs_are_the_generators() -> None:
    for name, doc in fault_campaign.specs().items():
        assert _doc(name) == doc, name


def test_the_grid_has_what_the_issue_asks() -> None:
    faulty = flights(spec_from_mapping(_doc("campaign")))
    clean = flights(spec_from_mapping(_doc("clean")))
    armed = [f for f in faulty if dict(f.spec.params).get("FS_RADAR_ENABLE") == 1.0]
    assert len(faulty) == 4320 and len(armed) == 2880 and len(faulty) - len(armed) == 1440
    kinds = {f.spec.faults[0].kind for f in faulty}
    assert len(kinds) == 10  # every kind of sitl_plant.faults
    assert {f.spec.sea_level for f in faulty} == {4, 5, 6, 7}
    assert {dict(f.spec.honest)["heading_deg"] for f in faulty} == {0.0, 90.0, 180.0}
    assert all(not f.spec.faults for f in clean) and len(clean) == 3000
    assert sum(dict(f.spec.params).get("FS_RADAR_ENABLE") == 1.0 for f in clean) == 2000
    assert len({f.key for f in faulty + clean}) == 7320  # every flight its own key


def test_a_scenarios_params_are_checked_and_round_trip() -> None:
    doc = {"grid": {"controllers": ["ndoab"], "sea_states": [5], "seeds": 1},
           "scenario": [{"name": "on", "params": {"FS_RADAR_ENABLE": 1}}, {"name": "off"}]}
    spec = spec_from_mapping(doc)
    on, off = flights(spec)
    assert on.spec.params == (("FS_RADAR_ENABLE", 1.0),) and off.spec.params == ()
    assert on.key != off.key
    again = spec_from_mapping(tomllib.loads(spec_to_toml(spec)))
    assert [f.key for f in flights(again)] == [on.key, off.key]
    for bad in ({"FS_NOPE": 1}, {"FS_RADAR_ENABLE": 3}, {"FS_RADAR_ENABLE": True}, [1]):
        doc["scenario"][0]["params"] = bad
        with pytest.raises(ValueError):
            spec_from_mapping(doc)


def test_gcs_campaign_refuses_a_bad_params_table(tmp_path: Path) -> None:
    spec = tmp_path / "bad.toml"
    spec.write_text('[grid]\ncontrollers = ["ndoab"]\nsea_states = [5]\nseeds = 1\n'
                    '[[scenario]]\nname = "x"\nparams = { FS_NOPE = 1 }\n')
    r = subprocess.run([sys.executable, "-m", "gcs_tools", "campaign", str(spec), "--out",
                        str(tmp_path / "out")], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "FS_NOPE" in r.stderr and "Traceback" not in r.stderr
