"""The lowest safe hold height (issue 22 item 3): the bisection on the grid against a known
clearance law, the early stop, clearance mode's H_MIN, and the command end to end."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

import gcs_tools.experiments.safe_height as sh
from autopilot.params import HEIGHT_MODES
from gcs_tools.flight import FlightSpec


def _fake(monkeypatch: pytest.MonkeyPatch, calls: list[tuple[float, int]]) -> None:
    """Clearance = hold height - 3 m - 0.01 (seed mod 8) (seed 7 the worst: 0.07 m less)."""
    def clearance(spec: FlightSpec) -> tuple[float, str]:
        h = spec.scenario.final_h_m
        calls.append((h, spec.seed))
        return h - 3.0 - 0.01 * (spec.seed % 8), "completed"
    monkeypatch.setattr(sh, "flight_clearance", clearance)


def test_bisection_finds_the_lowest_grid_height(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[tuple[float, int]] = []
    _fake(monkeypatch, calls)
    r = sh.lowest_safe_height(FlightSpec(), list(range(59)), low_m=1.0, top_m=20.0,
                              step_m=0.5, margin_m=1.0)
    # h - 3 - 0.07 >= 1 first at h = 4.5 on the grid (4.0 gives 0.99 already at seed 1)
    assert r.lowest_m == 4.5
    s = r.setting
    assert s is not None and (s.height_m, s.worst_seed, s.flights) == (4.0, 1, 2)  # stopped
    assert s.worst_clearance_m == pytest.approx(0.99)
    assert all(t.flights == 59 and t.worst_seed == 7 for t in r.trials if t.passed)
    assert len(r.trials) <= math.ceil(math.log2(39)) + 1  # bisection, not a scan
    # a failing height stops at its first bad flight
    for t in r.trials:
        if not t.passed:
            assert sum(h == t.height_m for h, _ in calls) == t.flights < 59


@pytest.mark.parametrize(("hint_m", "trials"), [(4.5, 2), (4.0, 2), (5.0, None), (6.0, None),
                                                 (1.0, None), (20.0, None), (30.0, None)])
def test_a_hint_gives_the_bisections_answer(monkeypatch: pytest.MonkeyPatch, hint_m: float,
                                            trials: int | None) -> None:
    """A previous answer as the hint: the same lowest height and setting flight as the plain
    bisection, from wherever the hint is; two trials when the hint is right."""
    _fake(monkeypatch, [])
    r = sh.lowest_safe_height(FlightSpec(), list(range(59)), low_m=1.0, top_m=20.0,
                              step_m=0.5, margin_m=1.0, hint_m=hint_m)
    assert r.lowest_m == 4.5
    s = r.setting
    assert s is not None and (s.height_m, s.worst_seed) == (4.0, 1)
    if trials is not None:
        assert len(r.trials) == trials
    assert len(r.trials) <= math.ceil(math.log2(39)) + 3
    heights = [t.height_m for t in r.trials]
    assert len(set(heights)) == len(heights)  # no height flown twice


def test_a_hint_with_nothing_safe(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake(monkeypatch, [])
    for hint_m in (3.5, 2.0):
        r = sh.lowest_safe_height(FlightSpec(), list(range(10)), low_m=1.0, top_m=3.5,
                                  margin_m=1.0, hint_m=hint_m)
        assert r.lowest_m is None and r.setting is None
        assert [t.passed for t in r.trials] == [False] * len(r.trials)
        assert r.trials[-1].height_m == 3.5  # the top was flown and failed


def test_nothing_safe_below_the_top(monkeypatch: pytest.MonkeyPatch) -> None:
    _fake(monkeypatch, [])
    r = sh.lowest_safe_height(FlightSpec(), list(range(10)), low_m=1.0, top_m=3.5,
                              margin_m=1.0)
    assert r.lowest_m is None and len(r.trials) == 1 and r.setting is None


def test_clearance_mode_holds_h_min(monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[dict[str, float]] = []

    def clearance(spec: FlightSpec) -> tuple[float, str]:
        seen.append(dict(spec.params))
        return 10.0, "completed"
    monkeypatch.setattr(sh, "flight_clearance", clearance)
    mode = float(HEIGHT_MODES.index("clearance"))
    sh.trial(FlightSpec(params=(("HGT_MODE", mode),)), 6.5, [0, 1], 1.0, None)
    assert all(p["H_MIN"] == 6.5 and p["HGT_MODE"] == mode for p in seen)
    seen.clear()
    sh.trial(FlightSpec(params=(("HGT_MODE", 1.0),)), 6.5, [0], 1.0, None)
    assert "H_MIN" not in seen[0]


def test_the_command_end_to_end(tmp_path: Path) -> None:
    out = tmp_path / "safe.json"
    r = subprocess.run([sys.executable, "-m", "gcs_tools", "safe-height", "--preset",
                        "realistic", "--encounter", "following", "--sea-state", "4",
                        "--controller", "ndoab-lift", "--height-mode", "mean", "--flights", "2",
                        "--duration", "150", "--low", "4", "--top", "20", "--step", "4",
                        "--jobs", "1", "--json", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode in (0, 1) and "Traceback" not in r.stderr, r.stderr
    doc = json.loads(out.read_text())
    assert doc["flights"] == 2 and doc["trials"]
    if doc["lowest_m"] is not None:
        assert f"lowest safe height {doc['lowest_m']:g} m" in r.stdout
        passing = [t for t in doc["trials"] if t["passed"]]
        assert min(t["height_m"] for t in passing) == doc["lowest_m"]
    bad = subprocess.run([sys.executable, "-m", "gcs_tools", "safe-height", "--flights", "0"],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "error" in bad.stderr


def test_the_table_searches_a_stale_entry_again_from_its_answer(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    """scripts/safe_height_table.py: an entry found for another configuration of the law is
    searched again with its old answer as the hint; one found for this configuration is read;
    a refusal (no headway) is read whatever the configuration."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
    try:
        import safe_height_table as table
    finally:
        sys.path.pop(0)
    hints: list[float | None] = []

    def search(spec: FlightSpec, seeds: list[int], *args: object,
               hint_m: float | None = None) -> sh.SafeHeight:
        hints.append(hint_m)
        return sh.SafeHeight(4.5, [sh.HeightTrial(4.5, True, 59, 3, 1.2, "completed"),
                                   sh.HeightTrial(4.0, False, 5, 4, 0.8, "completed")])
    monkeypatch.setattr(table, "lowest_safe_height", search)
    argv = ["--laws", "ndoab-lift", "--levels", "4", "--headings", "180", "--modes", "mean",
            "--jobs", "1", "--out", str(tmp_path)]
    path = tmp_path / "ndoab-lift-L4-h180-mean.json"
    path.write_text(json.dumps({"law": "ndoab-lift", "level": 4, "heading_deg": 180.0,
                                "height_mode": "mean", "lowest_m": 5.0, "trials": []}))
    assert table.main(argv) == 0
    e = json.loads(path.read_text())
    assert hints == [5.0] and e["lowest_m"] == 4.5 and e["before_m"] == 5.0
    assert e["config"] == table.config(table.cell_spec("ndoab-lift", 4, 180.0, "mean"))
    assert "| ndoab-lift | mean | 4 | 180 | 4.5 | 4 m: seed 4 came to 0.80 m |" in (
        capsys.readouterr().out)
    assert table.main(argv) == 0 and hints == [5.0]  # current: read, not flown
    path.write_text(json.dumps(e | {"config": "another"}))
    assert table.main(argv) == 0 and hints == [5.0, 4.5]
    refused = tmp_path / "ndoab-lift-L4-h0-mean.json"
    refused.write_text(json.dumps({"law": "ndoab-lift", "level": 4, "heading_deg": 0.0,
                                   "height_mode": "mean", "refused": "no headway",
                                   "lowest_m": None, "trials": []}))
    assert table.main([*argv[:5], "0", *argv[6:]]) == 0 and hints == [5.0, 4.5]
