"""Steps per second of seaskim.gym's environments (issue 25: >= 100,000 a second on one core,
vectorised).

For each preset (paper: the fixed-point sea and a point radar; realistic: the honest plant,
footprint radar, wind and Dryden gusts) and each number of plants N, the vector environment
is flown by the ndoab-lift policy (so that no episode ends and resets during the timing).
Only ``env.step`` is timed, for ``--seconds`` or until the plants reach frame 70,000 (the
policy's own time is given apart); N = 1 also as the single environment (a Python call a
step). One process, one thread (numba and BLAS held to one). Rates are per second of wall
time and per second of the thread's CPU time (``time.thread_time``: what one core gives
when the machine is shared); CPU/wall is the process's share of a core during the row.

    .venv/bin/python benchmarks/gym_env.py [--seconds S] [--envs 1 16 64 256]

Prints a table and writes benchmarks/results/gym_env.json.
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import json
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np

from seaskim.gym import AutopilotPolicy, SeaSkimEnv, SeaSkimVectorEnv

RESULTS = Path(__file__).resolve().parent / "results" / "gym_env.json"
PRESETS = {"paper": {"preset": "paper", "sea_state": 7},
           "realistic": {"preset": "realistic", "sea_state": 5}}
LAST_FRAME = 70_000
"""A row stops before this frame (the 708 s flight has 70,801): no episode ends in it."""


def vector_rate(n: int, flags: dict[str, Any], seconds: float) -> dict[str, float]:
    """env.step's steps a second for N plants (timed alone), and the policy's."""
    env = SeaSkimVectorEnv(n, duration=708.0, **flags)
    policy = AutopilotPolicy(env, "ndoab-lift")
    obs, _ = env.reset(seed=0)
    for _ in range(10):  # warm: compiled code loaded, caches filled
        obs, *_ = env.step(policy(obs))
    t_env = t_pol = c_env = 0.0
    steps = 0
    cpu0, wall0 = time.process_time(), time.perf_counter()
    while time.perf_counter() - wall0 < seconds and env.frames.max() < LAST_FRAME:
        for _ in range(50):
            t1 = time.perf_counter()
            a = policy(obs)
            t2, c2 = time.perf_counter(), time.thread_time()
            obs, _, terminated, truncated, _ = env.step(a)
            t_env += time.perf_counter() - t2
            c_env += time.thread_time() - c2
            t_pol += t2 - t1
            if terminated.any() or truncated.any():
                raise RuntimeError("an episode ended during the timing")
        steps += 50 * n
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    return {"env_steps_per_s": steps / t_env, "env_steps_per_cpu_s": steps / c_env,
            "policy_steps_per_s": steps / t_pol,
            "env_and_policy_steps_per_s": steps / (t_env + t_pol), "steps": steps,
            "cpu_over_wall": cpu / wall}


def single_rate(flags: dict[str, Any], seconds: float) -> dict[str, float]:
    """SeaSkimEnv.step's steps a second (one Python call a step), the policy apart."""
    env = SeaSkimEnv(duration=708.0, **flags)
    policy = AutopilotPolicy(env, "ndoab-lift")
    obs, _ = env.reset(seed=0)
    t_env = t_pol = c_env = 0.0
    steps = 0
    cpu0, wall0 = time.process_time(), time.perf_counter()
    while time.perf_counter() - wall0 < seconds and env.episode.k < LAST_FRAME:
        for _ in range(200):
            t1 = time.perf_counter()
            a = policy(obs)
            t2, c2 = time.perf_counter(), time.thread_time()
            obs, *_ = env.step(a)
            t_env += time.perf_counter() - t2
            c_env += time.thread_time() - c2
            t_pol += t2 - t1
        steps += 200
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    return {"env_steps_per_s": steps / t_env, "env_steps_per_cpu_s": steps / c_env,
            "policy_steps_per_s": steps / t_pol, "cpu_over_wall": cpu / wall,
            "env_and_policy_steps_per_s": steps / (t_env + t_pol), "steps": steps}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=3.0, help="timing per row (s)")
    ap.add_argument("--envs", type=int, nargs="+", default=[1, 16, 64, 256])
    args = ap.parse_args()
    load = os.getloadavg()[0]
    rows: list[dict[str, Any]] = []
    for name, flags in PRESETS.items():
        rows.append({"preset": name, "kind": "SeaSkimEnv", "n": 1,
                     **single_rate(flags, args.seconds)})
        for n in args.envs:
            rows.append({"preset": name, "kind": "SeaSkimVectorEnv", "n": n,
                         **vector_rate(n, flags, args.seconds)})
    print(f"load average at the start {load:.2f}; {os.cpu_count()} cores, one thread used")
    print("| preset | env | N | env.step steps/s (wall) | steps per CPU-s | CPU/wall | "
          "policy steps/s | env + policy steps/s |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['preset']} | {r['kind']} | {r['n']} | {r['env_steps_per_s']:,.0f} | "
              f"{r['env_steps_per_cpu_s']:,.0f} | {r['cpu_over_wall']:.2f} | "
              f"{r['policy_steps_per_s']:,.0f} | {r['env_and_policy_steps_per_s']:,.0f} |")
    vec = [r for r in rows if r["kind"] == "SeaSkimVectorEnv"]
    best = max(r["env_steps_per_s"] for r in vec)
    worst_big = min(r["env_steps_per_s"] for r in vec if r["n"] >= 16)
    print(f"vectorised (N >= 16): {worst_big:,.0f} to {best:,.0f} env steps/s of wall time "
          "(goal >= 100,000)")
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    RESULTS.write_text(json.dumps({
        "benchmark": "benchmarks/gym_env.py", "seconds_per_row": args.seconds,
        "load_average_start": load, "cpu_count": os.cpu_count(),
        "python": platform.python_version(), "numpy": np.__version__,
        "rows": rows, "best_vectorised_env_steps_per_s": best,
        "worst_vectorised_n16_env_steps_per_s": worst_big,
        "time_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}, indent=2))
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
