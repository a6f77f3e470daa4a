"""Where the lockstep time goes: both SITL processes under cProfile for one flight.

    .venv/bin/python benchmarks/profile_lockstep.py [--duration 200] [--top 15]

Prints each process's top functions by own time, grouped into codec / physics / waves /
control / sockets / logging, and writes benchmarks/results/profile_lockstep.json.
(cProfile inflates per-call costs; read the shares, not the absolute times.)
"""

from __future__ import annotations

import argparse
import json
import pstats
import subprocess
import sys
import tempfile
from pathlib import Path

GROUPS = {
    "compiled frame": ("_frame.py", "_endpoint.py"),
    "codec": ("wire.py", "_codec.py", "tlog.py", "struct"),
    "physics": ("airframe.py", "plant.py:", "altimeter.py"),
    "waves": ("waves.py", "numpy"),
    "control": ("control.py", "reference.py", "vehicle.py", "params.py"),
    "sockets": ("socket", "select", "recv", "send", "poll"),
    "logging": ("records.py",),
    "gcs link": ("gcs_link.py", "mavlink", "pymavlink"),
}


def _group(key: tuple[str, int, str]) -> str:
    text = f"{key[0]}:{key[2]}"
    for name, needles in GROUPS.items():
        if any(n in text for n in needles):
            return name
    return "other (loop, Python)"


def _summary(path: Path, top: int) -> dict[str, object]:
    st = pstats.Stats(str(path))
    total = st.total_tt  # type: ignore[attr-defined]
    groups: dict[str, float] = {}
    rows = []
    for key, (_, _, tt, _, _) in st.stats.items():  # type: ignore[attr-defined]
        groups[_group(key)] = groups.get(_group(key), 0.0) + tt
        rows.append((tt, f"{Path(key[0]).name}:{key[1]}({key[2]})"))
    rows.sort(reverse=True)
    return {"total_s": total, "groups": {k: v / total for k, v in sorted(
        groups.items(), key=lambda kv: -kv[1])}, "top": [(f, t) for t, f in rows[:top]]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=200.0)
    ap.add_argument("--top", type=int, default=15)
    ap.add_argument("--json", type=Path, default=Path("benchmarks/results/profile_lockstep.json"))
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        out = Path(d)
        ap_prof, plant_prof = out / "autopilot.prof", out / "plant.prof"
        autopilot = subprocess.Popen(
            [sys.executable, "-m", "cProfile", "-o", str(ap_prof), "-m", "autopilot",
             "--no-gcs", "--out", str(out)], stdout=subprocess.PIPE, text=True)
        assert autopilot.stdout is not None
        ready = autopilot.stdout.readline()
        addr = ready.split("plant_link=")[1].split()[0]
        subprocess.run([sys.executable, "-m", "cProfile", "-o", str(plant_prof), "-m",
                        "sitl_plant", "--autopilot", addr, "--duration", str(args.duration),
                        "--out", str(out)], check=True)
        autopilot.terminate()
        autopilot.wait(30)
        result = {"duration_s": args.duration, "plant": _summary(plant_prof, args.top),
                  "autopilot": _summary(ap_prof, args.top)}
    for side in ("plant", "autopilot"):
        r = result[side]
        assert isinstance(r, dict)
        print(f"\n## {side}: {r['total_s']:.2f} s of own time under cProfile")
        print("| group | share |\n|---|---|")
        for g, share in r["groups"].items():
            print(f"| {g} | {100 * share:.1f} % |")
        print("\n| function | own time (s) |\n|---|---|")
        for f, t in r["top"]:
            print(f"| `{f}` | {t:.3f} |")
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
