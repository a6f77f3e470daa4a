"""The notebooks of docs/notebooks (jupytext plain-text notebooks) run top to bottom in a
fresh Jupyter kernel (nbclient, Jupyter's own executor), each checking its own results with
asserts in its last cell; and docs/examples/evaluate_policy.py evaluates a policy against
ndoab-lift on the same seeds (its ndoab-lift RMSE is gcs fly's)."""

from __future__ import annotations

import importlib.util
import math
import os
from pathlib import Path

import pytest

try:
    import jupytext
    import nbclient
except ImportError:  # the notebooks extra; CI installs it (.[dev])
    if "CI" in os.environ:
        raise
    pytest.skip("jupytext / nbclient are not installed (pip install -e '.[notebooks]')",
                allow_module_level=True)

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "docs/notebooks").glob("*.py"))


def test_there_are_notebooks() -> None:
    assert {p.stem for p in NOTEBOOKS} == {"flight_review", "campaign_boxplots", "own_law"}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs(path: Path, tmp_path: Path) -> None:
    """Given a notebook, when every cell runs in a new kernel (working in a temporary folder),
    then none raises (its checks included) and its plots were drawn."""
    nb = jupytext.read(path)
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # CellExecutionError on the first cell that raises
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.execution_count is not None for c in code)
    texts = [o.get("text", "") for c in code for o in c.outputs if o.output_type == "stream"]
    figures = [o for c in code for o in c.outputs if "image/png" in o.get("data", {})]
    assert texts and figures, "no printed result or no figure"


def test_evaluate_policy_example() -> None:
    """The example flies its policy and ndoab-lift on the same seeds; ndoab-lift's RMSE is
    seaskim.fly's (gcs fly's) for each seed."""
    import seaskim

    spec = importlib.util.spec_from_file_location(
        "evaluate_policy", ROOT / "docs/examples/evaluate_policy.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    results = module.compare([0, 1], preset="realistic", sea_state=4, duration=20.0)
    for name, rows in results.items():
        assert [r["seed"] for r in rows] == [0, 1]
        assert all(r["outcome"] == "completed" and r["frames"] == 2001 for r in rows), name
    for r in results["ndoab-lift"]:
        fly = seaskim.fly(controller="ndoab-lift", preset="realistic", sea_state=4,
                          seed=r["seed"], duration=20.0)
        assert math.isclose(r["rmse_m"], fly.metrics["rmse_m"], rel_tol=1e-12)
