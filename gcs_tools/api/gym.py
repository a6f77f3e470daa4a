"""``seaskim.gym``: Gymnasium environments on the same compiled plant and sensors as every
flight (``sitl_plant``), and the autopilot's own controllers as policies.

- :class:`SeaSkimEnv`: one plant. Its keyword arguments are ``gcs fly``'s flags for the
  plant and the scenario (``preset`` "paper" | "realistic", ``sea_state``, ``encounter``,
  ``seed``, ``duration``, the sensor flags, the honest plant's ``wind_mps``, ``turbulence``,
  ``dispersion``, ``ideal_plant`` ..., ``fault``), plus ``effort_weight`` and
  ``terminal_penalty``.
- :class:`SeaSkimVectorEnv`: N plants stepped in one compiled call (``gymnasium.vector``).
- :class:`AutopilotPolicy`: an autopilot law (``ndoab-lift``, ``ndoab``, ...) as a policy on
  the observations: its compiled step, configured as ``gcs fly`` configures it. An episode
  flown with it is ``gcs fly``'s flight of the same seed, bit for bit.

Observation (float64, 12 values, :data:`OBS_FIELDS`): what the autopilot's sensors give,
decoded as the autopilot decodes them (t_s, radar h_m and hdot_m_s, v_m_s, gamma_rad,
theta_rad, q_rad_s, x_m, INS h_cal_m) and the reference it tracks (h_d_m, hdot_d_m_s,
hddot_d_m_s2). Action (float32, 2 values): the actuator reply's controls, throttle
T / 800 N in [0, 1] and elevator delta_e / 30 deg in [-1, 1] (the plant clips thrust to its
engine's limit). Reward per frame: ``-(h - h_d)^2 - effort_weight ((throttle - trim)^2 +
elevator^2)``, h the true height above the local surface; ``-terminal_penalty`` more on the
frame the flight ends (impact, divergence, stall: ``terminated``). An episode is the
scenario's frames 0..duration x 100 Hz (``truncated`` after the last). ``info``: the
``frame`` acted on, the ``outcome`` so far, the true height ``h_m`` and its error ``e_h_m``
(h - h_d, m) in that frame.

>>> from seaskim.gym import SeaSkimEnv, AutopilotPolicy
>>> env = SeaSkimEnv(preset="realistic", sea_state=5, duration=5.0)
>>> policy = AutopilotPolicy(env, "ndoab-lift")
>>> obs, info = env.reset(seed=3)
>>> policy.reset()
>>> total, done = 0.0, False
>>> while not done:
...     obs, reward, terminated, truncated, info = env.step(policy(obs))
...     total += reward
...     done = terminated or truncated
>>> info["frame"], info["outcome"]
(500, 'completed')
"""

from __future__ import annotations

import math
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from numba.typed import List
from numpy.typing import NDArray

from autopilot.control import Controller
from autopilot.params import CONTROLLERS
from gcs_tools.api._envcore import (
    ACTION_FIELDS,
    OBS_FIELDS,
    OBS_H_D,
    act,
    autopilot_action,
    autopilot_actions,
    observe,
)
from gcs_tools.api._episode import ACTION_SPACE, OBSERVATION_SPACE, Episode, flight_spec
from gcs_tools.api.vector import SeaSkimVectorEnv
from gcs_tools.flight.loop import STATUS_OUTCOMES
from seaskim import wire

__all__ = ["ACTION_FIELDS", "OBS_FIELDS", "AutopilotPolicy", "SeaSkimEnv", "SeaSkimVectorEnv"]


class SeaSkimEnv(gym.Env[NDArray[np.float64], NDArray[np.float32]]):
    """The sea-skimming aircraft's height control as a Gymnasium environment (module doc).

    Keywords: ``gcs fly``'s flags for the plant and the scenario (``preset``, ``sea_state``,
    ``encounter``, ``seed`` (the first reset's, when ``reset`` has none), ``duration`` (s),
    ``radar_noise`` ..., ``wind_mps``, ``turbulence``, ``dispersion``, ``ideal_plant``, ...;
    ``controller`` and ``height_mode`` choose only what :class:`AutopilotPolicy` flies by
    default), ``effort_weight`` (1 / (wire unit)^2, default 0.01) and ``terminal_penalty``
    (default 100).
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, *, effort_weight: float = 0.01, terminal_penalty: float = 100.0,
                 **flags: Any) -> None:
        if not (math.isfinite(effort_weight) and effort_weight >= 0.0):
            raise ValueError(f"SeaSkimEnv(): effort_weight must be >= 0, got {effort_weight!r}")
        if not (math.isfinite(terminal_penalty) and terminal_penalty >= 0.0):
            raise ValueError("SeaSkimEnv(): terminal_penalty must be >= 0, got "
                             f"{terminal_penalty!r}")
        self.flight = flight_spec("SeaSkimEnv", flags)
        """The flight the environment's plant flies (its seed: the first reset's default)."""
        self.effort_weight = float(effort_weight)
        self.terminal_penalty = float(terminal_penalty)
        self.observation_space = OBSERVATION_SPACE
        self.action_space = ACTION_SPACE
        self._episode: Episode | None = None
        self._obs = np.zeros(len(OBS_FIELDS))
        self._seeded = False
        self._ended = False

    @property
    def episode(self) -> Episode:
        if self._episode is None:
            raise RuntimeError("call reset() before step()")
        return self._episode

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[NDArray[np.float64], dict[str, Any]]:
        """A new flight at frame 0: the plant of ``seed`` (its sea, sensor noise, gusts and
        dispersion, ``sitl_plant.plant.random_streams``). Without a seed: the constructor's
        ``seed`` the first time, then seeds drawn from the environment's generator."""
        super().reset(seed=seed)
        if seed is not None:
            plant_seed = int(seed)
        elif not self._seeded:
            plant_seed = self.flight.seed
        else:
            plant_seed = int(self.np_random.integers(2**31 - 1))
        self._seeded = True
        self._episode = ep = Episode(self.flight.with_(seed=plant_seed))
        self._ended = False
        self._obs = np.zeros(len(OBS_FIELDS))
        observe(ep.plant.core, 0, ep.frame_us, ep.ref_table, ep.ref_h0_m, self._obs)
        return self._obs.copy(), {"seed": plant_seed, "frame": 0}

    def step(self, action: NDArray[np.float32]
             ) -> tuple[NDArray[np.float64], SupportsFloat, bool, bool, dict[str, Any]]:
        ep = self.episode
        if self._ended:
            raise RuntimeError("the episode has ended (terminated or truncated): call reset()")
        a = np.asarray(action, dtype=np.float32).reshape(2)
        ep.plant.ensure_frames(ep.k + 2, from_frame=ep.k)  # the fixed point's wave table
        status, h_m, reward = act(ep.plant.core, ep.k, ep.n_frames, float(a[0]), float(a[1]),
                             float(self._obs[OBS_H_D]), ep.throttle_trim, self.effort_weight)
        terminated = status != 0
        truncated = not terminated and ep.k >= ep.n_frames
        frame = ep.k
        e_h_m = h_m - float(self._obs[OBS_H_D])
        self._ended = terminated or truncated
        if terminated:
            reward -= self.terminal_penalty
        elif not truncated:
            ep.k += 1
            observe(ep.plant.core, ep.k, ep.frame_us, ep.ref_table, ep.ref_h0_m, self._obs)
        info = {"frame": frame, "outcome": STATUS_OUTCOMES[status], "h_m": h_m,
                "e_h_m": e_h_m}
        return self._obs.copy(), float(reward), terminated, truncated, info


class AutopilotPolicy:
    """An autopilot law as a policy: its compiled controller, configured as ``gcs fly``
    configures it for the environment's flight (the paper's gains for the sea state, the
    honest plant's gains), stepped on observations. Call :meth:`reset` at each episode's
    start. Works on one observation (shape (12,)) or a batch (N, 12) of a
    :class:`SeaSkimVectorEnv` (one controller per sub-environment; after a sub-environment
    ends, call :meth:`reset` with its index).
    """

    def __init__(self, env: SeaSkimEnv | SeaSkimVectorEnv, controller: str | None = None
                 ) -> None:
        if controller is not None and controller not in CONTROLLERS:
            raise ValueError(f"AutopilotPolicy(): controller {controller!r} is not one of "
                             f"{', '.join(CONTROLLERS)}")
        spec = env.flight if controller is None else env.flight.with_(controller=controller)
        self.flight = spec
        """The flight whose controller this is (gcs fly --controller CONTROLLER ...)."""
        self.n = env.num_envs if isinstance(env, SeaSkimVectorEnv) else 1
        frame_us = wire.frame_period_us(spec.sensor_rate_hz)
        self.dt_s = frame_us * 1e-6
        self._cores = List([Controller(spec.param_set()).core() for _ in range(self.n)])

    def reset(self, index: int | None = None) -> None:
        """A fresh controller (all, or sub-environment ``index``'s)."""
        for i in range(self.n) if index is None else (index,):
            self._cores[i] = Controller(self.flight.param_set()).core()

    def reset_done(self, terminated: NDArray[np.bool_], truncated: NDArray[np.bool_]) -> None:
        """After a :class:`SeaSkimVectorEnv` step: a fresh controller for each sub-environment
        whose episode ended (the next step starts its new episode)."""
        for i in np.flatnonzero(np.asarray(terminated) | np.asarray(truncated)):
            self.reset(int(i))

    def __call__(self, obs: NDArray[np.float64]) -> NDArray[np.float32]:
        o = np.asarray(obs, dtype=np.float64)
        if o.ndim == 1:
            action = np.zeros(2, np.float32)
            autopilot_action(self._cores[0], o, self.dt_s, action)
            return action
        if o.shape != (self.n, len(OBS_FIELDS)):
            raise ValueError(f"AutopilotPolicy: observations of shape {o.shape}, expected "
                             f"({self.n}, {len(OBS_FIELDS)}) or ({len(OBS_FIELDS)},)")
        actions = np.zeros((self.n, 2), np.float32)
        autopilot_actions(self._cores, np.ascontiguousarray(o), self.dt_s, actions)
        return actions



if "seaskim/SeaSkim-v0" not in gym.registry:  # gymnasium.make("seaskim/SeaSkim-v0", ...)
    gym.register(id="seaskim/SeaSkim-v0", entry_point="seaskim.gym:SeaSkimEnv")
