"""Issue 19: a first flight on an empty numba cache, as a new user meets it.

- :class:`CompileSteps` says what it compiles when a step takes long, and nothing otherwise;
- ``gcs sim`` waits for a starting child as long as it shows a sign of life (a line, or CPU
  time on a compile it announced), and reports one that shows none, with its stderr's tail;
- the README's main command (``bash scripts/run.sh``: its set-up's ``gcs warm``, then the
  flight) on an empty ``NUMBA_CACHE_DIR`` with two CPU-bound processes beside it completes,
  and after it no flight of any kind compiles anything (numba's cache debug lines);
- ``gcs sim`` on an empty cache with no warm step, lockstep and paced, under the same load:
  completes, its progress saying that it compiles.
"""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from gcs_tools.sitl.launch import Liveness, _Child
from gcs_tools.warm import TARGETS, plan
from seaskim.compile_progress import COMPILING, CompileSteps

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable


def test_a_slow_step_is_announced_and_a_fast_one_is_not() -> None:
    log = io.StringIO()
    steps = CompileSteps("proc", 2, log, note_after_s=0.01, every_s=0.01)
    with steps.step("the fast part"):
        pass
    assert log.getvalue() in ("", "proc: compiling the fast part (step 1 of 2) ...\n")
    quiet = CompileSteps("proc", 1, io.StringIO(), note_after_s=60.0)
    with quiet.step("the fast part"):
        pass
    quiet.finish()
    assert not quiet.announced
    with steps.step("the slow part"):
        deadline = time.monotonic() + 60.0
        while "still compiling the slow part" not in log.getvalue():
            assert time.monotonic() < deadline, log.getvalue()
            time.sleep(0.01)
    steps.finish()
    text = log.getvalue()
    assert "proc: compiling the slow part (step 2 of 2) ..." in text
    assert "proc: still compiling the slow part (step 2 of 2), " in text
    assert text.rstrip().splitlines()[-1].startswith("proc: compiled in ")


def test_plan_shares_the_targets_out_longest_first() -> None:
    chains = plan(list(TARGETS), 2)
    assert sorted(n for c in chains for n in c) == sorted(TARGETS)
    assert len(chains) == 2
    assert plan(list(TARGETS), 1) == [sorted(TARGETS, key=lambda n: -TARGETS[n][1])]
    assert len(plan(["plant"], 8)) == 1


def _child(code: str) -> _Child:
    said: list[str] = []
    return _Child("child", [PY, "-c", code], quiet=False, echo=said.append)


def test_a_silent_sleeping_child_is_reported_stuck_with_its_tail() -> None:
    child = _child("import sys, time; print('child: starting', file=sys.stderr, flush=True);"
                   " time.sleep(600)")
    try:
        with pytest.raises(RuntimeError) as e:
            child.read_ready(silence_s=1.0)
        assert "did not become ready: no sign of life" in str(e.value)
        assert "[child] child: starting" in str(e.value)
        assert child.proc.poll() is not None  # stopped
    finally:
        child.stop()


def _armed_child(on_term: str) -> tuple[_Child, list[str]]:
    """A child that runs ``on_term`` on SIGTERM, started and past its handler's install."""
    said: list[str] = []
    code = ("import signal, sys, time\n"
            f"def on_term(*_):\n    {on_term}\n"
            "signal.signal(signal.SIGTERM, on_term)\n"
            "signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})  # born blocked\n"
            "print('child: armed', file=sys.stderr, flush=True)\n"
            "time.sleep(600)\n")
    child = _Child("child", [PY, "-c", code], quiet=False, echo=said.append)
    deadline = time.monotonic() + 120.0  # a bound against a hang, never reached when alive
    while not any("armed" in ln for ln in child.lines):
        assert child.proc.poll() is None and time.monotonic() < deadline, child.lines
        time.sleep(0.02)
    return child, said


def test_a_stopped_child_still_working_on_its_exit_is_waited_for_not_killed() -> None:
    """Writing its records takes a loaded machine many times its quiet time: gcs sim waits
    while the child spends CPU time (one CPU second of work: at least one 2 s window's
    0.05 s, whatever the load), where a fixed 5 s wait killed it and gcs sim reported a death
    (issue 24 item 7)."""
    child, _ = _armed_child("t = time.process_time()\n"
                            "    while time.process_time() - t < 1.0:\n        pass\n"
                            "    sys.exit(7)")
    assert child.stop(timeout_s=2.0) == 7


def test_a_stopped_child_that_sleeps_instead_of_exiting_is_killed() -> None:
    child, _ = _armed_child("pass  # ignores it")
    assert child.stop(timeout_s=0.25) == -signal.SIGKILL


def test_a_child_compiling_silently_for_longer_than_the_bound_is_waited_for() -> None:
    """It announces a compile, then spends CPU time without a word for 3 s (three times the
    silence bound), then says READY: gcs sim waits for it."""
    child = _child(f"import sys, time; print('child: {COMPILING} the controller', "
                   "file=sys.stderr, flush=True)\nt = time.process_time()\n"
                   "while time.process_time() - t < 3.0: pass\nprint('READY x=1', flush=True)")
    try:
        assert child.read_ready(silence_s=1.0) == "READY x=1"
    finally:
        child.stop()


def test_cpu_time_counts_only_after_a_compile_was_announced() -> None:
    busy = subprocess.Popen([PY, "-c", BUSY_LOOP])
    try:
        life = Liveness(busy.pid)
        life.last_s -= 1000.0
        time.sleep(0.3)  # let it spend some CPU time
        assert life.silent_for_s() > 1000.0  # not compiling: CPU time is no sign of life
        life.said(f"x: {COMPILING} the plant (step 1 of 2) ...")
        life.last_s -= 1000.0
        deadline = time.monotonic() + 60.0
        while life.silent_for_s() > 1000.0:  # its CPU time advances: alive
            assert time.monotonic() < deadline
            time.sleep(0.05)
        life.said("x: compiled in 3 s")
        assert not life.compiling
    finally:
        busy.kill()
        busy.wait()


BUSY_LOOP = ("import os\nparent = os.getppid()\nwhile True:\n"
             "    for _ in range(10**6):\n        pass\n"
             "    if os.getppid() != parent:\n        break\n")
"""A CPU-bound loop that ends when the test process is gone (a killed pytest must not leave
two cores busy behind it)."""


@pytest.fixture
def two_busy_loops() -> Iterator[None]:
    """Two CPU-bound processes beside the test, as on a user's busy laptop."""
    procs = [subprocess.Popen([PY, "-c", BUSY_LOOP]) for _ in range(2)]
    try:
        yield
    finally:
        for p in procs:
            p.kill()
            p.wait()


def _env(cache: Path, **extra: str) -> dict[str, str]:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "RERUN_ANALYTICS": "0", **extra}
    env.pop("SEASKIM_PLANT_KEY", None)
    return env


def _saved(text: str) -> list[str]:
    """numba's cache debug lines of a function compiled and written to the cache."""
    return [ln for ln in text.splitlines() if "[cache] data saved to" in ln]


def test_readme_main_command_on_an_empty_cache_under_load_then_nothing_compiles(
        tmp_path: Path, two_busy_loops: None) -> None:
    cache = tmp_path / "numba-cache"
    out = tmp_path / "default"
    r = subprocess.run(["bash", "scripts/run.sh", "--duration", "5", "--rerun", "none",
                        "--out", str(out)], cwd=ROOT, env=_env(cache), capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert "gcs warm: 3 targets ready" in r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "completed"
    assert summary["sim_time_s"] == pytest.approx(5.0, abs=0.011)
    # after the set-up's warm step nothing compiles: gcs sim, gcs fly (both presets)
    debug = _env(cache, NUMBA_DEBUG_CACHE="1")
    for argv in (["sim", "--duration", "2", "--rerun", "none", "--out", str(tmp_path / "s")],
                 ["fly", "--duration", "2"],
                 ["fly", "--duration", "2", "--preset", "realistic", "--controller",
                  "ndoab-lift", "--encounter", "following", "--sea-state", "6"]):
        r = subprocess.run([PY, "-m", "gcs_tools", *argv], cwd=tmp_path, env=debug,
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr[-3000:]
        assert _saved(r.stdout + r.stderr) == [], argv  # (a load may be slow under load)


@pytest.mark.parametrize("paced", [False, True], ids=["lockstep", "paced"])
def test_gcs_sim_on_an_empty_cache_without_warm_under_load(
        tmp_path: Path, two_busy_loops: None, paced: bool) -> None:
    argv = [PY, "-m", "gcs_tools", "sim", "--duration", "3", "--rerun", "none",
            "--out", str(tmp_path / "out")] + (["--speed", "3"] if paced else [])
    r = subprocess.run(argv, cwd=tmp_path, env=_env(tmp_path / "empty-cache"),
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert f"[autopilot] autopilot: {COMPILING}" in r.stderr
    assert f"[sitl-plant] sitl-plant: {COMPILING}" in r.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["outcome"] == "completed"


def test_gcs_warm_refuses_an_unknown_target() -> None:
    r = subprocess.run([PY, "-m", "gcs_tools", "warm", "nonsense"], capture_output=True,
                       text=True, env=_env(Path("/nonexistent")))
    assert r.returncode == 2
    assert "unknown target 'nonsense'" in r.stderr


def test_interrupted_warm_leaves_no_worker_behind(tmp_path: Path) -> None:
    """SIGINT to gcs warm while its workers compile: it exits 130 and its workers are gone."""
    proc = subprocess.Popen([PY, "-m", "gcs_tools", "warm"], env=_env(tmp_path / "c"),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stderr is not None
    children: list[int] = []

    def find_workers() -> None:
        deadline = time.monotonic() + 120.0
        while not children and time.monotonic() < deadline:
            try:
                kids = Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()
            except OSError:
                return
            children.extend(int(k) for k in kids)
            time.sleep(0.05)

    t = threading.Thread(target=find_workers)
    t.start()
    t.join()
    assert children, "gcs warm started no worker"
    proc.send_signal(2)
    assert proc.wait(timeout=120) == 130
    for pid in children:
        assert not Path(f"/proc/{pid}").exists() or "zombie" in _state(pid)


def _state(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/status").read_text().split("State:")[1].split("\n")[0]
    except (OSError, IndexError):
        return "zombie"
