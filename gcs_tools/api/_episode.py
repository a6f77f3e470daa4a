"""What the Gymnasium environments share (:mod:`gcs_tools.api.gym`,
:mod:`gcs_tools.api.vector`): their spaces, the flight their keyword arguments make, and one
plant's episode."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from gcs_tools.api import keywords
from gcs_tools.api._envcore import OBS_FIELDS
from gcs_tools.flight.spec import FlightSpec
from seaskim import wire
from sitl_plant.plant import Plant

OBSERVATION_SPACE = gym.spaces.Box(-np.inf, np.inf, (len(OBS_FIELDS),), np.float64)
ACTION_SPACE = gym.spaces.Box(np.array([0.0, -1.0], np.float32), np.array([1.0, 1.0], np.float32),
                              dtype=np.float32)


def flight_spec(caller: str, flags: dict[str, Any]) -> FlightSpec:
    """The flight ``gcs fly`` would fly with these flags (its parser and its checks; TypeError
    or ValueError naming a keyword it refuses)."""
    from gcs_tools.commands.fly import spec_from_args

    if "json" in flags:  # gcs fly's, for a summary file: an environment writes none
        raise TypeError(f"{caller}() got an unexpected keyword argument 'json'")
    args = keywords.parse("fly", caller, flags)
    try:
        spec = spec_from_args(args)
        spec.plant_config()
    except ValueError as e:
        raise ValueError(f"{caller}(): {e}") from None
    return spec


class Episode:
    """One plant's episode state: the plant of a seed, its frame, the scenario's reference."""

    def __init__(self, spec: FlightSpec) -> None:
        self.spec = spec
        self.plant = Plant(spec.plant_config())
        cfg = self.plant.config
        self.frame_us = wire.frame_period_us(cfg.sensor_rate_hz)
        self.dt_s = self.frame_us * 1e-6
        self.n_frames = int(round(spec.scenario.duration_s * cfg.sensor_rate_hz))
        self.ref_table, self.ref_h0_m = spec.scenario.reference().table()
        self.throttle_trim = self.plant.trim.thrust_n / wire.THRUST_FULL_SCALE_N
        self.k = 0


