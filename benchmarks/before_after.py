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
- ``preview_head``: issue 23's preview flight in-process: ndoab-preview, realistic preset
  (the honest plant), level 5 head seas, the forward-looking sensor's defaults
  (``gcs fly --preview``);
- ``lockstep``: ``gcs sim`` of the paper flight (``--duration`` s), its ``rtf`` (plant loop);
  ``lockstep_preview`` the preview flight through ``gcs sim --preview``.

Beside each RTF (wall), ``rtf_cpu``: the simulated time over the CPU time (in-process: the
flying process's ``time.process_time``; lockstep: the whole ``gcs sim`` command with its
children, start-up included, ``RUSAGE_CHILDREN``).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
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
if "preview" in kw:
    from sitl_plant.preview import PreviewParams
    kw["preview"] = PreviewParams(**kw["preview"])
spec = FlightSpec(**kw)
fly(spec.with_(scenario=type(spec.scenario)(duration_s=5.0)))  # compile / warm up
walls, cpus = [], []
for _ in range(int(sys.argv[2])):
    t, c = time.perf_counter(), time.process_time()
    r = fly(spec)
    walls.append(time.perf_counter() - t)
    cpus.append(time.process_time() - c)
wall, cpu = statistics.median(walls), statistics.median(cpus)
sim_s = float(r.series["t_s"][-1])
print(json.dumps({"wall_s": wall, "rtf": sim_s / wall, "rtf_cpu": sim_s / cpu}))
"""

CASES: dict[str, tuple[dict[str, object], bool]] = {
    # name: (FlightSpec keywords, runs on the older revision too)
    "paper": ({}, True),
    "paper_footprint": ({"radar_beam_deg": 40.0}, False),
    "realistic_head": ({"preset": "realistic", "encounter": "head", "sea_level": 5}, True),
    "realistic_head_point": ({"preset": "realistic", "encounter": "head", "sea_level": 5,
                              "radar_beam_deg": 0.0}, False),
    "preview_head": ({"controller": "ndoab-preview", "preset": "realistic", "encounter": "head",
                      "sea_level": 5, "preview": {}}, True),
}
LOCKSTEP_CASES: dict[str, list[str]] = {
    # name: gcs sim's flags beside --duration
    "lockstep": [],
    "lockstep_preview": ["--controller", "ndoab-preview", "--preset", "realistic",
                         "--encounter", "head", "--sea-state", "5", "--preview"],
}


def _env(tree: Path) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(tree), "RERUN_ANALYTICS": "0",
            "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def fly_once(tree: Path, kw: dict[str, object], repeats: int = 1, check: bool = True
             ) -> dict[str, float] | None:
    """One process: a warm-up flight, then ``repeats`` flights of ``kw`` (their median wall);
    None if it failed and not ``check`` (an older revision without the case's feature)."""
    out = subprocess.run([sys.executable, "-c", _FLY, json.dumps(kw), str(repeats)], cwd=tree,
                         env=_env(tree), capture_output=True, text=True, check=check)
    if out.returncode != 0:
        return None
    return dict(json.loads(out.stdout.strip().splitlines()[-1]))


def lockstep_once(tree: Path, duration_s: float, flags: list[str], check: bool = True
                  ) -> dict[str, float] | None:
    """One ``gcs sim`` flight: its ``rtf`` (the plant loop's) and ``rtf_cpu`` (the simulated
    time over the CPU time of the whole command and its children); None as
    :func:`fly_once`."""
    with tempfile.TemporaryDirectory() as d:
        ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        r = subprocess.run([sys.executable, "-m", "gcs_tools", "sim", "--quiet", "--out", d,
                            "--duration", str(duration_s), *flags], cwd=tree, env=_env(tree),
                           check=check, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        if r.returncode != 0:
            return None
        summary = json.loads((Path(d) / "summary.json").read_text())
    cpu = (ru1.ru_utime + ru1.ru_stime) - (ru0.ru_utime + ru0.ru_stime)
    return {"rtf": float(summary["rtf"]), "rtf_cpu": float(summary["sim_time_s"]) / cpu}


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
    ap.add_argument("--only", default="", help="only the cases whose name contains this")
    ap.add_argument("--no-lockstep", action="store_true", help="skip the gcs sim flights")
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
            rtf_cpu: dict[str, dict[str, list[float]]] = {"before": {}, "after": {}}
            cases = {k: v for k, v in CASES.items() if args.only in k}
            lock_cases = {k: v for k, v in LOCKSTEP_CASES.items()
                          if args.only in k and not args.no_lockstep}
            for rnd in range(args.rounds):
                for side in (("before", "after") if rnd % 2 == 0 else ("after", "before")):
                    tree = trees[side]
                    for name, (kw, on_old) in cases.items():
                        if on_old or (side == "after" and args.after is None):
                            r = fly_once(tree, kw, args.repeats, check=side == "after")
                            if r is None:
                                continue
                            rtf[side].setdefault(name, []).append(r["rtf"])
                            if "rtf_cpu" in r:
                                rtf_cpu[side].setdefault(name, []).append(r["rtf_cpu"])
                    for name, flags in lock_cases.items():
                        r = lockstep_once(tree, args.duration, flags, check=side == "after")
                        if r is None:
                            continue
                        rtf[side].setdefault(name, []).append(r["rtf"])
                        rtf_cpu[side].setdefault(name, []).append(r["rtf_cpu"])
                print(f"round {rnd + 1}/{args.rounds} done", file=sys.stderr, flush=True)
        finally:
            for tree in {old, new} - {ROOT}:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                                str(tree)], check=False)
    result = {"ref": args.ref, "after": args.after or "working tree", "rounds": args.rounds,
              "repeats": args.repeats,
              "lockstep_duration_s": args.duration,
              "rtf": rtf, "rtf_cpu": rtf_cpu, "loadavg_end": os.getloadavg(),
              "median": {side: {k: statistics.median(v) for k, v in d.items()}
                         for side, d in rtf.items()},
              "median_cpu": {side: {k: statistics.median(v) for k, v in d.items()}
                             for side, d in rtf_cpu.items()}}
    print(f"| case | before ({args.ref}) | after | after / before |\n|---|---|---|---|")
    for key, label in (("median", "RTF"), ("median_cpu", "RTF per CPU s")):
        med = result[key]
        for name in [*CASES, *LOCKSTEP_CASES]:
            b, a = med["before"].get(name), med["after"].get(name)
            ratio = f"{a / b:.2f}" if a and b else ""
            if a is None:
                continue
            print(f"| {name} {label} | {f'{b:.0f}' if b else '-'} | {a:.0f} | {ratio} |")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
