"""docs/parameters.md is generated from autopilot.params and must be kept up to date."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

from autopilot import params

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "gen_param_docs.py"
DOC = ROOT / "docs" / "parameters.md"


def _gen() -> ModuleType:
    spec = importlib.util.spec_from_file_location("gen_param_docs", SCRIPT)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_parameters_md_is_up_to_date() -> None:
    assert DOC.read_text() == _gen().render(), (
        "docs/parameters.md differs from autopilot.params.TABLE: "
        "run .venv/bin/python scripts/gen_param_docs.py")


def test_doc_holds_the_table_verbatim_with_every_row() -> None:
    text = DOC.read_text()
    table = params.markdown_table()
    assert text.endswith(table)
    rows = [line for line in table.splitlines() if line.startswith("| `")]
    assert [r.split("`")[1] for r in rows] == [p.name for p in params.TABLE]
    by_name = {r.split("`")[1]: r for r in rows}
    assert "| 6 |" in by_name["BS_A1"] and "| 1/s |" in by_name["BS_A1"]
    assert "| 25 |" in by_name["CRUISE_SPD"]


def test_check_mode_detects_a_stale_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                         ) -> None:
    gen = _gen()
    out = tmp_path / "parameters.md"
    assert gen.main(["--check", "--output", str(out)]) == 1  # missing
    assert gen.main(["--output", str(out)]) == 0
    assert gen.main(["--check", "--output", str(out)]) == 0
    changed = params.Param("NEW_PARAM", "m", 0.0, 1.0, 0.5, "a row the doc does not have")
    monkeypatch.setattr(params, "TABLE", params.TABLE + (changed,))
    assert gen.main(["--check", "--output", str(out)]) == 1
    assert "`NEW_PARAM`" not in out.read_text()


def test_script_runs_standalone(tmp_path: Path) -> None:
    out = tmp_path / "p.md"
    r = subprocess.run([sys.executable, str(SCRIPT), "--output", str(out)], cwd=tmp_path,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert out.read_text() == DOC.read_text()
