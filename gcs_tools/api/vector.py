"""``SeaSkimVectorEnv``: N plants stepped in one compiled call
(:func:`gcs_tools.api._envcore.step_all`), a ``gymnasium.vector.VectorEnv`` with the single
environment's spaces batched (``seaskim.gym``'s module doc).

Sub-environment i of ``reset(seed=s)`` flies seed s + i (a list of seeds: one each). A
sub-environment whose episode ended (terminated or truncated) is reset at the next
:meth:`~SeaSkimVectorEnv.step`, which ignores its action and returns its first observation
with reward 0 (Gymnasium's next-step autoreset); its new seed is drawn from the vector
environment's generator. ``info["e_h_m"]``: each plant's true height error h - h_d (m) in the
frame it acted on (NaN for a plant that was reset in this step).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numba.typed import List
from numpy.typing import NDArray

from gcs_tools.api._envcore import OBS_FIELDS, observe, step_all
from gcs_tools.api._episode import ACTION_SPACE, OBSERVATION_SPACE, Episode, flight_spec
from gcs_tools.flight.loop import STATUS_OUTCOMES
from sitl_plant.plant import FIXED_CHUNK_FRAMES


class SeaSkimVectorEnv(VectorEnv[NDArray[np.float64], NDArray[np.float32], NDArray[Any]]):
    """``num_envs`` plants of one flight's settings (:class:`~gcs_tools.api.gym.SeaSkimEnv`'s
    keywords), each with its own seed, stepped together in compiled code."""

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int, *, effort_weight: float = 0.01,
                 terminal_penalty: float = 100.0, **flags: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"SeaSkimVectorEnv(): num_envs must be an int >= 1, got "
                             f"{num_envs!r}")
        for name, v in (("effort_weight", effort_weight), ("terminal_penalty", terminal_penalty)):
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"SeaSkimVectorEnv(): {name} must be >= 0, got {v!r}")
        self.flight = flight_spec("SeaSkimVectorEnv", flags)
        self.num_envs = num_envs
        self.effort_weight = float(effort_weight)
        self.terminal_penalty = float(terminal_penalty)
        self.single_observation_space = OBSERVATION_SPACE
        self.single_action_space = ACTION_SPACE
        self.observation_space = batch_space(OBSERVATION_SPACE, num_envs)
        self.action_space = batch_space(ACTION_SPACE, num_envs)
        self._episodes: list[Episode] = []
        self._cores: Any = None
        n = num_envs
        self._ks = np.zeros(n, np.int64)
        self._obs = np.zeros((n, len(OBS_FIELDS)))
        self._rewards = np.zeros(n)
        self._status = np.zeros(n, np.int64)
        self._truncated = np.zeros(n, np.bool_)
        self._e_h = np.zeros(n)
        self._terminated = np.zeros(n, np.bool_)
        self._trims = np.zeros(n)
        self._needs_reset = np.zeros(n, np.bool_)
        self._seeds = np.zeros(n, np.int64)

    def reset(self, *, seed: int | list[int] | None = None,
              options: dict[str, Any] | None = None
              ) -> tuple[NDArray[np.float64], dict[str, Any]]:
        """Every sub-environment at frame 0 (seeds: ``seed`` + i, a list's, or, without one,
        the constructor's ``seed`` + i the first time and drawn ones after)."""
        first = not self._episodes
        if isinstance(seed, list | tuple):
            if len(seed) != self.num_envs:
                raise ValueError(f"reset(): {len(seed)} seeds for {self.num_envs} envs")
            super().reset(seed=int(seed[0]))
            seeds = [int(s) for s in seed]
        else:
            super().reset(seed=seed)
            base = (self.flight.seed if first else int(self._np_random_draw())) if seed is None \
                else int(seed)
            seeds = [base + i for i in range(self.num_envs)]
        self._episodes = [Episode(self.flight.with_(seed=s)) for s in seeds]
        self._cores = List([ep.plant.core for ep in self._episodes])
        for i, ep in enumerate(self._episodes):
            self._start(i, ep, seeds[i])
        return self._obs.copy(), {"seed": self._seeds.copy()}

    def _np_random_draw(self) -> int:
        return int(self.np_random.integers(2**31 - 1 - self.num_envs))

    def _start(self, i: int, ep: Episode, seed: int) -> None:
        self._ks[i] = 0
        self._trims[i] = ep.throttle_trim
        self._needs_reset[i] = False
        self._seeds[i] = seed
        observe(ep.plant.core, 0, ep.frame_us, ep.ref_table, ep.ref_h0_m, self._obs[i])

    def step(self, actions: NDArray[np.float32]
             ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_],
                        NDArray[np.bool_], dict[str, Any]]:
        if not self._episodes:
            raise RuntimeError("call reset() before step()")
        a = np.ascontiguousarray(actions, dtype=np.float32).reshape(self.num_envs, 2)
        active = ~self._needs_reset  # next-step autoreset: a new plant, its first observation
        for i in np.flatnonzero(self._needs_reset):
            ep = Episode(self.flight.with_(seed=self._np_random_draw()))
            self._episodes[i] = ep
            self._cores[i] = ep.plant.core
            self._start(int(i), ep, int(ep.spec.seed))
        # the fixed point's wave table: the next chunk before a frame crosses into it
        for i in np.flatnonzero((self._ks + 1) % FIXED_CHUNK_FRAMES == 0):
            self._episodes[i].plant.ensure_frames(int(self._ks[i]) + 2, int(self._ks[i]))
        ep0 = self._episodes[0]
        self._rewards[:] = 0.0
        self._status[:] = 0
        self._truncated[:] = False
        self._e_h[:] = np.nan
        step_all(self._cores, self._ks, active, ep0.n_frames, ep0.frame_us, ep0.ref_table,
                 ep0.ref_h0_m, a, self._trims, self.effort_weight, self.terminal_penalty,
                 self._obs, self._rewards, self._status, self._truncated, self._e_h)
        terminated = self._status != 0
        self._needs_reset = terminated | self._truncated
        info: dict[str, Any] = {"e_h_m": self._e_h.copy(), "_e_h_m": active.copy()}
        if self._needs_reset.any():
            info["outcome"] = np.array([STATUS_OUTCOMES[s] if d else "" for s, d in
                                        zip(self._status, self._needs_reset, strict=True)])
            info["_outcome"] = self._needs_reset.copy()
        return (self._obs.copy(), self._rewards.copy(), terminated, self._truncated.copy(),
                info)

    @property
    def seeds(self) -> NDArray[np.int64]:
        """The seed each sub-environment's current episode flies."""
        return self._seeds.copy()

    @property
    def frames(self) -> NDArray[np.int64]:
        """Each sub-environment's current frame."""
        return self._ks.copy()


__all__ = ["SeaSkimVectorEnv"]
