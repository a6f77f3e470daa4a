"""Cold start, measured (issue 19): what each compiled entry costs on an empty numba cache,
``gcs warm`` cold and warm, and the first and second default flights after it.

    .venv/bin/python benchmarks/cold_start.py [--json FILE] [--skip-flights]

Every case runs in fresh processes on its own empty ``NUMBA_CACHE_DIR``:

1. per ``gcs warm`` target, alone: its wall time cold and warm, and numba's compile events
   (``numba.core.event``, kind ``numba:compile``): the top-level compiles (what Python
   called) with their inclusive seconds, the count of every function compiled, and the
   functions compiled for more than one signature (a second specialisation is a second
   compile);
2. ``gcs warm`` (all targets, one process a core): cold, then again (warm);
3. the README's main flight (``gcs sim --out DIR``, the default 708 s paper flight) on the
   cache ``gcs warm`` left: first and second flight, wall seconds;
4. ``gcs sim --duration 30`` on an empty cache with no warm step (the compile inside the
   children, which ``gcs sim`` waits for).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GCS = [sys.executable, "-m", "gcs_tools"]

_PROBE = r"""
import json, sys, time
from numba.core import event as ev

class Recorder(ev.Listener):
    def __init__(self):
        self.stack, self.rows = [], []
    def on_start(self, e):
        self.stack.append(time.perf_counter())
    def on_end(self, e):
        t = time.perf_counter() - self.stack.pop()
        f = e.data["dispatcher"].py_func
        self.rows.append({"function": f"{f.__module__}.{f.__qualname__}",
                          "signature": str(e.data["args"]), "seconds": t,
                          "depth": len(self.stack)})

rec = Recorder()
ev.register("numba:compile", rec)
from gcs_tools.warm import TARGETS
from seaskim.compile_progress import CompileSteps
n, _, target = TARGETS[sys.argv[1]]
t0 = time.perf_counter()
target(CompileSteps("probe", n, note_after_s=1e9))
print(json.dumps({"wall_s": time.perf_counter() - t0, "events": rec.rows}))
"""


def _env(cache: Path) -> dict[str, str]:
    return {**os.environ, "NUMBA_CACHE_DIR": str(cache), "RERUN_ANALYTICS": "0",
            "PYTHONPATH": str(ROOT)}


def _timed(argv: list[str], env: dict[str, str], cwd: Path) -> float:
    t0 = time.perf_counter()
    r = subprocess.run(argv, env=env, cwd=cwd, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed ({r.returncode}):\n{r.stderr[-2000:]}")
    return time.perf_counter() - t0


def per_target(tmp: Path) -> dict[str, object]:
    from gcs_tools.warm import TARGETS
    out: dict[str, object] = {}
    for name in TARGETS:
        cache = tmp / f"cache-{name}"
        runs = []
        for _ in range(2):  # cold, then warm
            r = subprocess.run([sys.executable, "-c", _PROBE, name], env=_env(cache), cwd=tmp,
                               capture_output=True, text=True)
            if r.returncode != 0:
                raise SystemExit(f"target {name} failed:\n{r.stderr[-2000:]}")
            runs.append(json.loads(r.stdout.strip().splitlines()[-1]))
        events = runs[0]["events"]
        sigs: dict[str, set[str]] = {}
        for e in events:
            sigs.setdefault(e["function"], set()).add(e["signature"])
        out[name] = {
            "cold_s": runs[0]["wall_s"], "warm_s": runs[1]["wall_s"],
            "compiled_functions": len(sigs), "compiles": len(events),
            "compiles_warm": len(runs[1]["events"]),
            "top_level": sorted(({"function": e["function"], "seconds": e["seconds"]}
                                 for e in events if e["depth"] == 0),
                                key=lambda e: -e["seconds"]),
            "several_signatures": {f: sorted(s) for f, s in sigs.items() if len(s) > 1},
        }
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/cold_start.json")
    ap.add_argument("--skip-flights", action="store_true")
    a = ap.parse_args()
    result: dict[str, object] = {"cpus": os.cpu_count()}
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        targets = per_target(tmp)
        result["targets"] = targets
        print(f"{'target':<12} {'cold s':>7} {'warm s':>7} {'functions':>9} {'compiles':>8}"
              f" {'warm compiles':>13}")
        for name, t in targets.items():
            assert isinstance(t, dict)
            print(f"{name:<12} {t['cold_s']:7.1f} {t['warm_s']:7.2f} "
                  f"{t['compiled_functions']:9d} {t['compiles']:8d} {t['compiles_warm']:13d}")
            for e in t["top_level"][:6]:
                print(f"    {e['seconds']:6.2f} s  {e['function']}")
            for f, s in t["several_signatures"].items():
                print(f"    {len(s)} signatures: {f}")
        cache = tmp / "cache-all"
        env = _env(cache)
        result["warm_cold_s"] = _timed([*GCS, "warm", "--quiet"], env, tmp)
        result["warm_again_s"] = _timed([*GCS, "warm", "--quiet"], env, tmp)
        print(f"gcs warm: cold {result['warm_cold_s']:.1f} s, again {result['warm_again_s']:.2f} s")
        if not a.skip_flights:
            for i in (1, 2):
                key = f"default_flight_{i}_s"
                result[key] = _timed([*GCS, "sim", "--out", str(tmp / "runs/default")], env, tmp)
                print(f"default flight {i} after gcs warm: {result[key]:.1f} s wall")
            cold = _env(tmp / "cache-none")
            result["sim_30s_no_warm_s"] = _timed(
                [*GCS, "sim", "--duration", "30", "--out", str(tmp / "runs/cold")], cold, tmp)
            print(f"gcs sim --duration 30, empty cache, no warm: "
                  f"{result['sim_30s_no_warm_s']:.1f} s wall")
    a.json.parent.mkdir(parents=True, exist_ok=True)
    a.json.write_text(json.dumps(result, indent=2))
    print(f"wrote {a.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
