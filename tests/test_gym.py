"""seaskim.gym (issue 25): the environment passes Gymnasium's checker, an episode flown by
the ndoab-lift policy is gcs fly's flight of the same seed bit for bit (single and
vectorised), seeded resets repeat, the vector environment's next-step autoreset."""

from __future__ import annotations

import doctest
import gc
import os
import warnings

import numpy as np
import pytest

try:
    import gymnasium
except ImportError:  # the gym extra; CI installs it (.[dev])
    if "CI" in os.environ:
        raise
    pytest.skip("gymnasium is not installed (pip install -e '.[gym]')", allow_module_level=True)

from gymnasium.utils.env_checker import check_env

import seaskim
from seaskim.gym import OBS_FIELDS, AutopilotPolicy, SeaSkimEnv, SeaSkimVectorEnv

KNOWN_WARNINGS = ("minimum value is -infinity", "maximum value is infinity",
                  "environment not having a spec")
"""What the checker says of any environment with unbounded observations (a distance flown,
a time) made without gymnasium.make: warnings, not failures."""


@pytest.mark.parametrize("preset", ["paper", "realistic"])
def test_env_checker(preset: str) -> None:
    """Given the paper's and the realistic (honest plant) scenario, Gymnasium's env checker
    passes, with no warning but those of unbounded observations."""
    env = SeaSkimEnv(preset=preset, sea_state=5, duration=3.0)
    gc.collect()  # earlier tests' garbage (a pipe's file object) warns when collected
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    other = [str(w.message) for w in caught  # ResourceWarning: another object's, at GC
             if not issubclass(w.category, ResourceWarning)
             and not any(k in str(w.message) for k in KNOWN_WARNINGS)]
    assert other == []
    made = gymnasium.make("seaskim/SeaSkim-v0", preset=preset, sea_state=5, duration=3.0)
    check_env(made.unwrapped, skip_render_check=True)


def _rollout(env: SeaSkimEnv, policy: AutopilotPolicy, seed: int
             ) -> tuple[list[float], list[np.ndarray], list[np.ndarray], float]:
    obs, _ = env.reset(seed=seed)
    policy.reset()
    heights, actions, observations, total = [], [], [obs], 0.0
    while True:
        a = policy(obs)
        obs, reward, terminated, truncated, info = env.step(a)
        heights.append(info["h_m"])
        actions.append(a)
        observations.append(obs)
        total += float(reward)
        if terminated or truncated:
            return heights, actions, observations, total


@pytest.mark.parametrize(("preset", "encounter", "sea_state", "seed"), [
    ("realistic", "fixed", 5, 3), ("paper", "fixed", 7, 1), ("realistic", "head", 4, 0)])
def test_ndoab_lift_rollout_is_gcs_fly(preset: str, encounter: str, sea_state: int,
                                       seed: int) -> None:
    """Given the ndoab-lift policy on the environment and gcs fly's flight of the same seed
    (seaskim.fly, whose metrics are gcs fly --json's: tests/test_api.py), the true height,
    the controls and the measurements are equal frame for frame, bit for bit (30 s: past the
    fixed-point wave table's first 1024-frame chunk)."""
    flags = {"preset": preset, "encounter": encounter, "sea_state": sea_state,
             "duration": 30.0}
    env = SeaSkimEnv(**flags)
    heights, actions, observations, total = _rollout(env, AutopilotPolicy(env, "ndoab-lift"),
                                                     seed)
    r = seaskim.fly(controller="ndoab-lift", seed=seed, **flags)
    rec = r.records
    assert len(heights) == len(rec) == 3001
    np.testing.assert_array_equal(heights, rec["h_m"].to_numpy())
    a = np.array(actions, dtype=np.float64)
    np.testing.assert_array_equal(a[:, 0] * 800.0, rec["thrust_cmd_n"].to_numpy())
    np.testing.assert_array_equal(a[:, 1] * np.radians(30.0),
                                  rec["elevator_cmd_rad"].to_numpy())
    obs = np.array(observations[:-1])
    # the frame's stamp as the autopilot reads it (k * 10000 us), the truth's time to 1e-12
    t_obs = obs[:, OBS_FIELDS.index("t_s")]
    np.testing.assert_array_equal(t_obs, np.arange(3001) * 10000 * 1e-6)
    np.testing.assert_allclose(t_obs, rec.index.to_numpy(), atol=1e-12)
    np.testing.assert_array_equal(obs[:, OBS_FIELDS.index("h_d_m")], rec["h_d_m"].to_numpy())
    # the reward: the true height error and the effort (the controls from trim)
    e_h = rec["h_m"].to_numpy() - rec["h_d_m"].to_numpy()
    effort = (a[:, 0] - env.episode.throttle_trim) ** 2 + a[:, 1] ** 2
    assert total == pytest.approx(-(e_h ** 2).sum() - 0.01 * effort.sum(), rel=1e-12)


def test_vector_rollout_is_gcs_fly_for_each_seed() -> None:
    """Given 3 plants in one vector environment (seeds 5, 6, 7) flown by the ndoab-lift
    policy, each sub-environment's controls are gcs fly's flight of its seed."""
    venv = SeaSkimVectorEnv(3, preset="realistic", sea_state=5, duration=12.0)
    policy = AutopilotPolicy(venv, "ndoab-lift")
    obs, info = venv.reset(seed=5)
    assert list(info["seed"]) == [5, 6, 7] and obs.shape == (3, len(OBS_FIELDS))
    actions, rewards = [], []
    for _ in range(1201):
        a = policy(obs)
        obs, reward, terminated, truncated, _ = venv.step(a)
        actions.append(a)
        rewards.append(reward)
        assert not terminated.any()
    assert truncated.all()
    a = np.array(actions, dtype=np.float64)
    for i, seed in enumerate((5, 6, 7)):
        rec = seaskim.fly(controller="ndoab-lift", preset="realistic", sea_state=5, seed=seed,
                          duration=12.0).records
        np.testing.assert_array_equal(a[:, i, 0] * 800.0, rec["thrust_cmd_n"].to_numpy())
        np.testing.assert_array_equal(a[:, i, 1] * np.radians(30.0),
                                      rec["elevator_cmd_rad"].to_numpy())
    # the single environment's rewards for seed 6 are sub-environment 1's
    env = SeaSkimEnv(preset="realistic", sea_state=5, duration=12.0)
    single = AutopilotPolicy(env, "ndoab-lift")
    o, _ = env.reset(seed=6)
    single.reset()
    for k in range(1201):
        o, r, *_ = env.step(single(o))
        assert r == rewards[k][1]


def test_seeded_reset_repeats() -> None:
    """The same seed and actions give the same observations; another seed another sea."""
    env = SeaSkimEnv(preset="realistic", sea_state=5, duration=2.0)
    rng = np.random.default_rng(0)
    acts = rng.uniform([0.0, -0.05], [0.05, 0.05], (150, 2)).astype(np.float32)

    def run(seed: int) -> np.ndarray:
        obs = [env.reset(seed=seed)[0]]
        obs += [env.step(a)[0] for a in acts]
        return np.array(obs)

    first = run(11)
    np.testing.assert_array_equal(first, run(11))
    assert not np.array_equal(first, run(12))
    o1, i1 = env.reset()
    o2, i2 = env.reset()
    assert i1["seed"] != i2["seed"]  # unseeded resets draw new seeds


def test_vector_autoreset_next_step() -> None:
    """Given a 5-frame episode, the step after the last returns each plant's first
    observation of a new seed, with reward 0 and its action ignored."""
    venv = SeaSkimVectorEnv(2, preset="paper", sea_state=7, duration=0.04)
    obs0, info = venv.reset(seed=0)
    a = np.tile(np.array([0.02, 0.0], np.float32), (2, 1))
    for _ in range(4):
        obs, reward, terminated, truncated, info = venv.step(a)
        assert not truncated.any()
    obs, reward, terminated, truncated, info = venv.step(a)
    assert truncated.all() and not terminated.any()
    assert list(info["outcome"]) == ["completed", "completed"]
    obs, reward, terminated, truncated, info = venv.step(a)
    assert (venv.frames == 0).all() and (reward == 0.0).all()
    assert (obs[:, OBS_FIELDS.index("t_s")] == 0.0).all()
    assert len(set(venv.seeds) | {0, 1}) == 4  # two new seeds
    assert not np.array_equal(obs[:, OBS_FIELDS.index("hdot_m_s")],
                              obs0[:, OBS_FIELDS.index("hdot_m_s")])  # their seas


def test_a_flight_that_ends_terminates_with_the_penalty() -> None:
    """No thrust and full elevator end the flight (the plant's own rules: here it
    diverges): terminated, the outcome named, the penalty in that frame's reward."""
    env = SeaSkimEnv(preset="paper", sea_state=7, duration=60.0, terminal_penalty=50.0)
    env.reset(seed=0)
    for _ in range(6000):
        _, reward, terminated, truncated, info = env.step(np.array([0.0, 1.0], np.float32))
        if terminated:
            break
    assert terminated and not truncated
    assert info["outcome"] in ("impact", "diverged", "envelope")
    assert float(reward) < -50.0


@pytest.mark.parametrize(("cls", "kwargs", "error", "name"), [
    (SeaSkimEnv, {"sea_state": 0}, ValueError, "sea_state"),
    (SeaSkimEnv, {"turbulance": "dryden"}, TypeError, "turbulance"),
    (SeaSkimEnv, {"effort_weight": -1.0}, ValueError, "effort_weight"),
    (SeaSkimEnv, {"json": "out.json"}, TypeError, "json"),
    (SeaSkimVectorEnv, {"num_envs": 0}, ValueError, "num_envs"),
    (SeaSkimVectorEnv, {"num_envs": 2, "preset": "calm"}, ValueError, "preset"),
])
def test_bad_arguments(cls: type, kwargs: dict[str, object], error: type[Exception],
                       name: str) -> None:
    with pytest.raises(error, match=name):
        cls(**kwargs)
    env = SeaSkimEnv(duration=1.0)
    with pytest.raises(ValueError, match="controller"):
        AutopilotPolicy(env, "nope")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2, np.float32))


def test_docstring_example() -> None:
    import gcs_tools.api.gym as module

    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0 and result.attempted >= 5


def test_single_env_episode_end() -> None:
    """A 3-frame episode: truncated after frame 2 (the flight's last), then step raises
    until reset; info carries the frame, the truth's height and its error."""
    env = SeaSkimEnv(preset="paper", sea_state=7, duration=0.02)
    obs, info = env.reset(seed=4)
    assert info == {"seed": 4, "frame": 0}
    a = np.array([0.016, -0.2], np.float32)
    flags = [env.step(a)[2:] for _ in range(3)]
    assert [(t, u, i["frame"]) for t, u, i in flags] == [
        (False, False, 0), (False, False, 1), (False, True, 2)]
    assert all(i["e_h_m"] == pytest.approx(i["h_m"] - 50.0, abs=1e-9) for *_, i in flags)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(a)
    env.reset()
    env.step(a)
