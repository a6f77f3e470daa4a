"""One flight in-process: the plant and the autopilot's controller joined through the wire
contract's rounding (no sockets), plus the flight's metrics (spec section 5).

The same plant, controller and rounding code run in the two-process SITL, so a flight here
and through ``gcs sim`` with the same seed give the same trajectory.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from autopilot.control import Controller
from autopilot.params import ParamSet, for_paper
from autopilot.reference import PaperScenario
from seaskim import wire
from sitl_plant.altimeter import AltimeterParams
from sitl_plant.plant import Plant, PlantConfig
from sitl_plant.waves import Encounter, Preset, sea_state

BAND_FRACTION = 0.03
"""Table 5's accuracy band: |h - h_d| <= 3 % of h_d."""

SIGNALS: tuple[str, ...] = (
    "t_s", "h_m", "h_d_m", "h_cal_m", "eta_m", "d_m_s2", "d_hat_m_s2", "ndo_gain",
    "thrust_n", "elevator_rad", "theta_rad", "theta_d_rad", "q_rad_s", "v_m_s", "alpha_rad",
    "gamma_rad", "e_h_m", "e_2u_m_s", "lyapunov", "x_m",
)
"""Per-frame records of a flight (SI units in the names)."""


@dataclass(frozen=True)
class FlightSpec:
    """What to fly: controller, sea, seed, scenario, rates, parameter overrides."""

    controller: str = "ndoab"
    sea_level: int = 7
    preset: Preset = "paper"
    encounter: Encounter = "fixed"
    seed: int = 0
    scenario: PaperScenario = field(default_factory=PaperScenario)
    sensor_rate_hz: float = 100.0
    physics_rate_hz: float = 100.0
    cruise_speed_m_s: float = 25.0
    altimeter: AltimeterParams = field(default_factory=AltimeterParams)
    params: tuple[tuple[str, float], ...] = ()
    n_wave_components: int = 128

    def plant_config(self) -> PlantConfig:
        return PlantConfig(
            sea=sea_state(self.sea_level, self.preset), encounter=self.encounter, seed=self.seed,
            altimeter=self.altimeter, cruise_speed_m_s=self.cruise_speed_m_s,
            initial_height_m=self.scenario.initial_h_m, sensor_rate_hz=self.sensor_rate_hz,
            physics_rate_hz=self.physics_rate_hz, n_wave_components=self.n_wave_components)

    def param_set(self) -> ParamSet:
        overrides = for_paper(self.controller, self.sea_level)
        overrides["CRUISE_SPD"] = self.cruise_speed_m_s
        overrides.update(dict(self.params))
        return ParamSet(overrides)

    def key(self) -> str:
        return (f"{self.controller}-L{self.sea_level}-{self.preset}-{self.encounter}"
                f"-s{self.seed}")

    def with_(self, **changes: Any) -> FlightSpec:
        return replace(self, **changes)


@dataclass
class FlightResult:
    spec: FlightSpec
    series: dict[str, NDArray[np.float64]]
    outcome: str  # "completed" | "impact" | "diverged"
    wall_time_s: float
    steps: int

    def metrics(self, skip_s: float = 0.0) -> dict[str, Any]:
        """Table 5-7 metrics over the flight (or after ``skip_s``)."""
        return flight_metrics(self.series, self.outcome, skip_s) | {
            "wall_time_s": self.wall_time_s, "steps": self.steps}


def flight_metrics(series: dict[str, NDArray[np.float64]], outcome: str,
                   skip_s: float = 0.0) -> dict[str, Any]:
    """accuracy (fraction in the 3 % band), RMSE and max |h - h_d|, saturation fractions."""
    if len(series["t_s"]) == 0:
        return {"accuracy": 0.0, "rmse_m": math.inf, "max_error_m": math.inf,
                "thrust_saturated_frac": 0.0, "elevator_saturated_frac": 0.0, "sim_time_s": 0.0,
                "diverged": True, "outcome": outcome}
    sel = series["t_s"] >= skip_s
    err = series["h_m"][sel] - series["h_d_m"][sel]
    band = BAND_FRACTION * np.abs(series["h_d_m"][sel])
    thrust = series["thrust_n"][sel]
    elev = np.abs(series["elevator_rad"][sel])
    n = max(int(sel.sum()), 1)
    finite = np.isfinite(err)
    return {
        "accuracy": float(np.sum(finite & (np.abs(err) <= band)) / n),
        "rmse_m": float(np.sqrt(np.mean(err**2))) if finite.all() else math.inf,
        "max_error_m": float(np.max(np.abs(err))) if finite.all() else math.inf,
        "thrust_saturated_frac": float(np.mean((thrust >= 800.0 - 1e-6) | (thrust <= 1e-6))),
        "elevator_saturated_frac": float(np.mean(elev >= math.radians(30.0) - 1e-9)),
        "sim_time_s": float(series["t_s"][-1]) if len(series["t_s"]) else 0.0,
        "diverged": outcome != "completed",
        "outcome": outcome,
    }


def fly(spec: FlightSpec, record_every: int = 1) -> FlightResult:
    """Fly ``spec`` in-process; records every ``record_every``-th frame."""
    t_wall = time.perf_counter()
    plant = Plant(spec.plant_config())
    params = spec.param_set()
    ctrl = Controller(params)
    ref = spec.scenario.reference()
    cfg = plant.config
    frame_us = wire.frame_period_us(cfg.sensor_rate_hz)
    dt = frame_us * 1e-6  # the autopilot process uses the same control period
    n_frames = int(round(spec.scenario.duration_s * cfg.sensor_rate_hz))
    rows: list[tuple[float, ...]] = []
    append = rows.append
    outcome = "completed"
    sensor_wire, decode_sensors = wire.sensor_wire, wire.decode_sensors
    actuator_wire, decode_actuators = wire.actuator_wire, wire.decode_actuators
    measure, truth, set_actuators, advance = (plant.measure, plant.truth, plant.set_actuators,
                                              plant.advance)
    ref_at, update = ref.at, ctrl.update
    for k in range(n_frames + 1):
        m = measure()
        w = sensor_wire(k * frame_us, m.radar_h_m, m.radar_hdot_m_s, m.x_m, m.h_cal_m, m.v_m_s,
                        m.gamma_rad, m.theta_rad, m.q_rad_s)
        s = decode_sensors(w)
        r = ref_at(s.t_s)
        cmd, dbg = update(s, r, dt)
        thrust, elevator = decode_actuators(actuator_wire(w.time_usec, cmd.thrust_n,
                                                          cmd.elevator_rad))
        applied_t, applied_e = set_actuators(thrust, elevator)
        if k % record_every == 0:
            tr = truth()
            st = plant.state
            d_tilde = tr.d_m_s2 - dbg.d_hat_m_s2
            append((tr.t_s, tr.h_m, r.h_m, tr.h_cal_m, tr.eta_m, tr.d_m_s2, dbg.d_hat_m_s2,
                    dbg.ndo_gain, applied_t, applied_e, st.theta_rad, dbg.theta_d_rad, st.q_rad_s,
                    st.v_m_s, st.theta_rad - st.gamma_rad, st.gamma_rad, dbg.e_h_m, dbg.e_2u_m_s,
                    dbg.lyap_ctrl + 0.5 * d_tilde * d_tilde, st.x_m))
        if plant.impacted:
            outcome = "impact"
            break
        v = plant.state.v_m_s
        if not 1.0 < v < 500.0:  # also catches NaN
            outcome = "diverged"
            break
        if k < n_frames:
            advance()
    arr = np.array(rows, dtype=float).reshape(-1, len(SIGNALS))
    series = {name: arr[:, i].copy() for i, name in enumerate(SIGNALS)}
    return FlightResult(spec, series, outcome, time.perf_counter() - t_wall, k + 1)
