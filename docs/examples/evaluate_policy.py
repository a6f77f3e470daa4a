"""Evaluate a policy of your own against ``ndoab-lift`` on the same seeds, with seaskim.gym
(docs/api.md, "Gymnasium").

The policy here is a hand-written one on the observation (PD on the height error to a pitch
demand, a pitch loop on the elevator, a speed loop on the throttle, about the nominal
airframe's trim: what the controller's model knows, not the dispersed plant's truth). Put a
trained network in its place: anything that maps the (N, 12) observations to (N, 2) actions.
Both are flown on one :class:`seaskim.gym.SeaSkimVectorEnv` per policy, sub-environment i on
seed i, so both meet the same seas, gusts, sensor noise and dispersed airframe.

    .venv/bin/python docs/examples/evaluate_policy.py --seeds 4 --duration 150

Training is not part of it: a Gymnasium-compatible library (e.g. Stable-Baselines3's PPO or
SAC on ``gymnasium.make("seaskim/SeaSkim-v0", preset="realistic", sea_state=4)``) trains on
the same environment.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from seaskim.airframe import AirframeParams, trim_level
from seaskim.gym import OBS_FIELDS, AutopilotPolicy, SeaSkimVectorEnv

IDX = {name: i for i, name in enumerate(OBS_FIELDS)}
Policy = Callable[[NDArray[np.float64]], NDArray[np.float32]]


def pd_policy(cruise_speed_m_s: float = 25.0) -> Policy:
    """A linear policy on the observations, about the nominal airframe's level trim."""
    trim = trim_level(AirframeParams(), cruise_speed_m_s)
    kp, kd, k_theta, k_q, k_v = 0.05, 0.05, 1.0, 0.3, 20.0

    def act(obs: NDArray[np.float64]) -> NDArray[np.float32]:
        e_h = obs[:, IDX["h_d_m"]] - obs[:, IDX["h_m"]]
        e_hdot = obs[:, IDX["hdot_d_m_s"]] - obs[:, IDX["hdot_m_s"]]
        theta_c = trim.alpha_rad + kp * e_h + kd * e_hdot
        elevator = trim.elevator_rad + k_theta * (obs[:, IDX["theta_rad"]] - theta_c) \
            + k_q * obs[:, IDX["q_rad_s"]]
        thrust = trim.thrust_n + k_v * (cruise_speed_m_s - obs[:, IDX["v_m_s"]])
        return np.stack([thrust / 800.0, elevator / math.radians(30.0)], axis=1).astype(
            np.float32)
    return act


def evaluate(make_policy: Callable[[SeaSkimVectorEnv], Any], seeds: list[int],
             **flags: Any) -> list[dict[str, Any]]:
    """One episode per seed (all at once, one vector environment) with the policy
    ``make_policy(env)`` gives; per seed its return, height RMSE (m) and outcome."""
    env = SeaSkimVectorEnv(len(seeds), **flags)
    policy = make_policy(env)
    obs, _ = env.reset(seed=list(seeds))
    if isinstance(policy, AutopilotPolicy):
        policy.reset()
    n = len(seeds)
    ret, sq, frames = np.zeros(n), np.zeros(n), np.zeros(n, np.int64)
    outcome = [""] * n
    flying = np.ones(n, bool)
    while flying.any():
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        ret[flying] += reward[flying]
        sq[flying] += info["e_h_m"][flying] ** 2
        frames[flying] += 1
        for i in np.flatnonzero(flying & (terminated | truncated)):
            outcome[i] = "completed" if truncated[i] else str(info["outcome"][i])
        flying &= ~(terminated | truncated)
    return [{"seed": s, "return": float(ret[i]), "rmse_m": float(np.sqrt(sq[i] / frames[i])),
             "frames": int(frames[i]), "outcome": outcome[i]} for i, s in enumerate(seeds)]


def compare(seeds: list[int], **flags: Any) -> dict[str, list[dict[str, Any]]]:
    """Your policy and ndoab-lift, on the same seeds."""
    return {"pd-policy": evaluate(lambda env: pd_policy(), seeds, **flags),
            "ndoab-lift": evaluate(lambda env: AutopilotPolicy(env, "ndoab-lift"), seeds,
                                   **flags)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=4, help="seeds 0..N-1 (default 4)")
    ap.add_argument("--duration", type=float, default=150.0, help="flight length (s)")
    ap.add_argument("--sea-state", type=int, default=4)
    ap.add_argument("--preset", default="realistic")
    a = ap.parse_args()
    results = compare(list(range(a.seeds)), preset=a.preset, sea_state=a.sea_state,
                      duration=a.duration)
    print("| policy | seed | return | RMSE (m) | outcome |")
    print("|---|---|---|---|---|")
    for name, rows in results.items():
        for r in rows:
            print(f"| {name} | {r['seed']} | {r['return']:.1f} | {r['rmse_m']:.3f} | "
                  f"{r['outcome']} |")


if __name__ == "__main__":
    main()
