"""Issue 20: a law of one's own, from an installed package, beside every registered law.

docs/examples/example_law.py is installed as a package of its own (pip, into a folder of
this test: the suite's other processes never see it) whose entry point in the group
``seaskim.laws`` names the module; processes started with that folder on their path find
it through the entry point, with no file of seaskim changed. On a fresh numba cache and
with ``NUMBA_BOUNDSCHECK=1`` (an index out of a record's subarray or an array raises instead
of corrupting memory):

- every registered law, the example one too, flies a short paper flight and a realistic
  one in-process to completion;
- ``gcs fly --controller pd-height`` completes;
- ``gcs sim --controller pd-height`` completes, and a ground station (``gcs param``) sets
  the law's gains to 0 in flight: from the next frames on the law's PD term is exactly 0.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from seaskim.records import read_records
from tests.netutil import free_udp_port

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable

_PYPROJECT = """\
[build-system]
requires = ["setuptools>=61"]
build-backend = "setuptools.build_meta"

[project]
name = "seaskim-example-law"
version = "0.1.0"
description = "docs/examples/example_law.py as a package of its own"

[project.entry-points."seaskim.laws"]
pd-height = "example_law"

[tool.setuptools]
py-modules = ["example_law"]
"""


@pytest.fixture(scope="module")
def plugin_env(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """The environment of a process that has the example law installed (and a fresh numba
    cache, bounds checked)."""
    tmp = tmp_path_factory.mktemp("own-law")
    pkg = tmp / "pkg"
    pkg.mkdir()
    shutil.copy(ROOT / "docs/examples/example_law.py", pkg / "example_law.py")
    (pkg / "pyproject.toml").write_text(_PYPROJECT)
    site = tmp / "site"
    r = subprocess.run([PY, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                        "--target", str(site), str(pkg)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(ROOT)]),
           "NUMBA_CACHE_DIR": str(tmp / "numba-cache"), "NUMBA_BOUNDSCHECK": "1",
           "RERUN_ANALYTICS": "0"}
    env.pop("SEASKIM_PLANT_KEY", None)
    return env


_EVERY_LAW = textwrap.dedent("""
    import json, math
    from autopilot.laws import LAWS
    from autopilot.reference import PaperScenario
    from gcs_tools.flight import FlightSpec, fly
    short = PaperScenario(initial_h_m=20.0, cruise_s=3.0, descent_s=10.0, duration_s=25.0)
    result = {}
    for name, cls in LAWS.items():
        for preset, enc, level in (("paper", "fixed", 7), ("realistic", "head", 5)):
            r = fly(FlightSpec(controller=name, preset=preset, encounter=enc, sea_level=level,
                               seed=1, scenario=short))
            m = r.metrics()
            result[f"{name}/{preset}"] = [str(r.outcome), cls.number, m["rmse_m"],
                                          float(r.series["h_m"][-1])]
    print(json.dumps(result))
""")


def test_every_law_and_the_installed_one_fly_bounds_checked(
        plugin_env: dict[str, str], tmp_path: Path) -> None:
    r = subprocess.run([PY, "-c", _EVERY_LAW], env=plugin_env, cwd=tmp_path,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-3000:]
    flown = json.loads(r.stdout.strip().splitlines()[-1])
    names = {k.split("/")[0] for k in flown}
    assert "pd-height" in names and len(names) >= 12  # the 11 built-in laws and the example
    assert flown["pd-height/paper"][1] == len(names) - 1  # the next free CTRL_TYPE number
    for case, (outcome, _, rmse_m, h_end_m) in flown.items():
        assert outcome == "completed", case
        assert math.isfinite(rmse_m), (case, rmse_m)
        assert 2.0 < h_end_m < 40.0, (case, h_end_m)  # about the 15 m hold, not in the sea


def test_gcs_fly_flies_the_installed_law(plugin_env: dict[str, str], tmp_path: Path) -> None:
    out = tmp_path / "fly.json"
    r = subprocess.run([PY, "-m", "gcs_tools", "fly", "--controller", "pd-height",
                        "--preset", "realistic", "--encounter", "following", "--sea-state",
                        "5", "--duration", "200", "--json", str(out)], env=plugin_env,
                       cwd=tmp_path, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    m = json.loads(out.read_text())
    assert m["outcome"] == "completed"
    assert m["rmse_m"] < 2 * m["level_flight_rmse_m"] < 4.0  # flies the hold, near the sea


def _gcs(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([PY, "-m", "gcs_tools", *args], env=env, capture_output=True,
                          text=True, timeout=120)


def test_gcs_sim_flies_the_installed_law_and_takes_its_parameters_in_flight(
        plugin_env: dict[str, str], tmp_path: Path) -> None:
    port = free_udp_port()
    out = tmp_path / "sim"
    sim = subprocess.Popen(
        [PY, "-m", "gcs_tools", "sim", "--controller", "pd-height", "--speed", "3",
         "--duration", "45", "--rerun", "none", "--quiet", "--gcs-port", str(port),
         "--out", str(out)], env=plugin_env, cwd=tmp_path, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)
    url = f"udpout:127.0.0.1:{port}"
    try:
        got = None
        while got is None or got.returncode != 0:  # until the vehicle answers (it compiles)
            assert sim.poll() is None, sim.communicate()
            got = _gcs(plugin_env, "param", "get", "PDH_KP", "--connect", url, "--timeout", "5")
        assert "0.06" in got.stdout
        truth = out / "plant_truth.f64"
        while not truth.exists() or truth.stat().st_size < 300 * 8 * 10:  # 3 s flown
            assert sim.poll() is None, sim.communicate()
            time.sleep(0.1)
        for name in ("PDH_KP", "PDH_KD"):
            r = _gcs(plugin_env, "param", "set", name, "0", "--connect", url)
            assert r.returncode == 0, r.stdout + r.stderr
        set_at = time.monotonic()
        stdout, stderr = sim.communicate(timeout=600)
    finally:
        if sim.poll() is None:
            sim.kill()
            sim.communicate()
    assert sim.returncode == 0, stdout[-2000:] + stderr[-2000:]
    assert json.loads((out / "summary.json").read_text())["outcome"] == "completed"
    debug = read_records(out / "autopilot_debug")
    pd = debug["pd_rad"]
    assert len(pd) > 4000 and time.monotonic() > set_at
    assert (pd[:100] != 0.0).any()  # the law's term before the change
    assert (pd[-100:] == 0.0).all()  # and exactly 0 once its gains were set to 0


def test_the_docs_page_shows_the_example_whole() -> None:
    page = (ROOT / "docs/adding-a-law.md").read_text()
    example = (ROOT / "docs/examples/example_law.py").read_text().rstrip()
    assert f"```python\n{example}\n```" in page
