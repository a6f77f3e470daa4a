"""Cold compile before and after: the wall of a first `gcs fly` and a first `gcs sim` on an
empty numba cache, on an older revision and on this tree, alternated round by round.

    .venv/bin/python benchmarks/cold_compile_before_after.py [--ref 0a501af] [--rounds 2] \
        [--json benchmarks/results/cold_compile_issue20.json]

The older revision is checked out in a temporary git worktree and run with this venv (its
packages first on PYTHONPATH), as benchmarks/before_after.py does.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = {"fly": ["fly", "--duration", "2"],
         "sim": ["sim", "--duration", "2", "--rerun", "none", "--quiet"]}


def _cold(tree: Path, argv: list[str]) -> float:
    with tempfile.TemporaryDirectory() as d:
        env = {**os.environ, "NUMBA_CACHE_DIR": d, "PYTHONPATH": str(tree),
               "RERUN_ANALYTICS": "0"}
        out = ["--out", f"{d}/out"] if argv[0] == "sim" else []
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "gcs_tools", *argv, *out], env=env, cwd=d,
                           capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if r.returncode != 0:
            raise SystemExit(f"{tree}: gcs {' '.join(argv)} failed:\n{r.stderr[-2000:]}")
        return wall


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ref", default="0a501af")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--json", type=Path,
                    default=ROOT / "benchmarks/results/cold_compile_issue20.json")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        ref = Path(d) / "ref"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(ref),
                        a.ref], check=True)
        try:
            trees = {"before": ref, "after": ROOT}
            runs: dict[str, dict[str, list[float]]] = {t: {c: [] for c in CASES} for t in trees}
            for rnd in range(a.rounds):
                for side, tree in trees.items():
                    for case, argv in CASES.items():
                        runs[side][case].append(_cold(tree, argv))
                        print(f"round {rnd + 1} {side} {case}: {runs[side][case][-1]:.1f} s",
                              flush=True)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(ref)], check=False)
    median = {s: {c: statistics.median(v) for c, v in cs.items()} for s, cs in runs.items()}
    print("| command | before | after | after / before |\n|---|---|---|---|")
    for case in CASES:
        b, f = median["before"][case], median["after"][case]
        print(f"| gcs {' '.join(CASES[case])} | {b:.1f} s | {f:.1f} s | {f / b:.2f} |")
    a.json.parent.mkdir(parents=True, exist_ok=True)
    a.json.write_text(json.dumps({"ref": a.ref, "runs": runs, "median": median}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
