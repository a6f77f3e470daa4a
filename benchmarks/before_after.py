"""Before and after, side by side in one run: in-process RTF and lockstep rtf_100hz of an older
revision and of this tree, alternated round by round so that load drifts hit both alike.

    .venv/bin/python benchmarks/before_after.py [--ref 5e9a938] [--rounds 3] [--repeats 1]
        [--json FILE]

The older revision is checked out in a temporary git worktree and run with the same venv
(its packages first on PYTHONPATH). Cases (median wall over rounds):

- ``paper``: the paper flight in-process (708 s, 100 Hz, NDOAB, level 7, point radar);
- ``paper_footprint``: the same with a 40 deg radar footprint (this tree only);
- ``realistic_head``: realistic preset, level 5 head seas (before: point radar; now: the
  preset's default 40 deg footprint), and ``realistic_head_point`` (this tree, beam 0);
- ``lockstep``: ``gcs sim`` of the paper flight (``--duration`` s), its ``rtf`` (plant loop).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_FLY = """
import json, statistics, sys, time
from gcs_tools.flight import FlightSpec, fly
kw = json.loads(sys.argv[1])
spec = FlightSpec(**kw)
fly(spec.with_(scenario=type(spec.scenario)(duration_s=5.0)))  # compile / warm up
walls = []
for _ in range(int(sys.argv[2])):
    t = time.perf_counter(); r = fly(spec); walls.append(time.perf_counter() - t)
wall = statistics.median(walls)
print(json.dumps({"wall_s": wall, "rtf": float(r.series["t_s"][-1]) / wall}))
"""

CASES: dict[str, tuple[dict[str, object], bool]] = {
    # name: (FlightSpec keywords, runs on the older revision too)
    "paper": ({}, True),
    "paper_footprint": ({"radar_beam_deg": 40.0}, False),
    "realistic_head": ({"preset": "realistic", "encounter": "head", "sea_level": 5}, True),
    "realistic_head_point": ({"preset": "realistic", "encounter": "head", "sea_level": 5,
                              "radar_beam_deg": 0.0}, False),
}


def _env(tree: Path) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(tree), "RERUN_ANALYTICS": "0",
            "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def fly_once(tree: Path, kw: dict[str, object], repeats: int = 1) -> dict[str, float]:
    """One process: a warm-up flight, then ``repeats`` flights of ``kw`` (their median wall)."""
    out = subprocess.run([sys.executable, "-c", _FLY, json.dumps(kw), str(repeats)], cwd=tree,
                         env=_env(tree), capture_output=True, text=True, check=True)
    return dict(json.loads(out.stdout.strip().splitlines()[-1]))


def lockstep_once(tree: Path, duration_s: float) -> float:
    with tempfile.TemporaryDirectory() as d:
        subprocess.run([sys.executable, "-m", "gcs_tools", "sim", "--quiet", "--out", d,
                        "--duration", str(duration_s)], cwd=tree, env=_env(tree), check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return float(json.loads((Path(d) / "summary.json").read_text())["rtf"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ref", default="5e9a938", help="the older revision (default 5e9a938)")
    ap.add_argument("--after", default=None, metavar="REV",
                    help="measure this revision instead of the working tree (checked out the "
                         "same way); its FlightSpec may lack the newer cases' fields")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=1,
                    help="in-process flights per process, their median wall (default 1; a "
                         "paper flight is ~60 ms of wall, so a busy machine may want more)")
    ap.add_argument("--duration", type=float, default=708.0,
                    help="simulated seconds of each lockstep flight (default 708)")
    ap.add_argument("--json", type=Path, default=ROOT / "benchmarks/results/before_after.json")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "old"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(old),
                        args.ref], check=True)
        new = ROOT
        if args.after is not None:
            new = Path(tmp) / "new"
            subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q",
                            str(new), args.after], check=True)
        try:
            trees = {"before": old, "after": new}
            rtf: dict[str, dict[str, list[float]]] = {"before": {}, "after": {}}
            for rnd in range(args.rounds):
                for side in (("before", "after") if rnd % 2 == 0 else ("after", "before")):
                    tree = trees[side]
                    for name, (kw, on_old) in CASES.items():
                        if on_old or (side == "after" and args.after is None):
                            rtf[side].setdefault(name, []).append(
                                fly_once(tree, kw, args.repeats)["rtf"])
                    rtf[side].setdefault("lockstep", []).append(
                        lockstep_once(tree, args.duration))
                print(f"round {rnd + 1}/{args.rounds} done", file=sys.stderr, flush=True)
        finally:
            for tree in {old, new} - {ROOT}:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                                str(tree)], check=False)
    result = {"ref": args.ref, "after": args.after or "working tree", "rounds": args.rounds,
              "repeats": args.repeats,
              "lockstep_duration_s": args.duration,
              "rtf": rtf,
              "median": {side: {k: statistics.median(v) for k, v in d.items()}
                         for side, d in rtf.items()}}
    med = result["median"]
    print(f"| case | before ({args.ref}) | after | after / before |\n|---|---|---|---|")
    for name in [*CASES, "lockstep"]:
        b, a = med["before"].get(name), med["after"].get(name)
        ratio = f"{a / b:.2f}" if a and b else ""
        if a is None:
            continue
        print(f"| {name} RTF | {f'{b:.0f}' if b else '-'} | {a:.0f} | {ratio} |")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
