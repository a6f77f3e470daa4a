"""One flight in-process: the plant and the autopilot's controller joined through the wire
contract's rounding (no sockets).

The same plant, controller and rounding code run in the two-process SITL, so a flight here
and through ``gcs sim`` with the same seed give the same trajectory.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from autopilot.control import Controller
from autopilot.vehicle import debug_extras
from gcs_tools.flight.metrics import flight_metrics, lyapunov
from gcs_tools.flight.records import SIGNALS
from gcs_tools.flight.spec import FlightSpec
from seaskim import wire
from seaskim.outcomes import Outcome
from sitl_plant.plant import Plant


@dataclass
class FlightResult:
    spec: FlightSpec
    series: dict[str, NDArray[np.float64]]
    outcome: Outcome  # COMPLETED, IMPACT, DIVERGED or ENVELOPE
    wall_time_s: float
    steps: int

    def metrics(self, skip_s: float = 0.0) -> dict[str, Any]:
        """Table 5-7 metrics over the flight (or after ``skip_s``) and the sea metrics."""
        spec = self.spec
        return flight_metrics(self.series, self.outcome, skip_s,
                              hold_from_s=spec.scenario.descent_end_s,
                              h_min_m=spec.param_set()["H_MIN"]) | {
            "wall_time_s": self.wall_time_s, "steps": self.steps}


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
    outcome = Outcome.COMPLETED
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
            append((tr.t_s, tr.h_m, r.h_m, tr.h_cal_m, tr.eta_m, tr.d_m_s2, dbg.d_hat_m_s2,
                    dbg.ndo_gain, applied_t, applied_e, st.theta_rad, dbg.theta_d_rad, st.q_rad_s,
                    st.v_m_s, st.theta_rad - st.gamma_rad, st.gamma_rad, dbg.e_h_m, dbg.e_2u_m_s,
                    lyapunov(dbg.lyap_ctrl, tr.d_m_s2, dbg.d_hat_m_s2), st.x_m, tr.eta_radar_m,
                    tr.load_factor, tr.envelope_mask) + debug_extras(ctrl.debug_fields, dbg))
        if plant.impacted:
            outcome = Outcome.IMPACT
            break
        if plant.diverged:
            outcome = Outcome.DIVERGED
            break
        if plant.stalled:
            outcome = Outcome.ENVELOPE
            break
        if k < n_frames:
            advance()
    arr = np.array(rows, dtype=float).reshape(-1, len(SIGNALS))
    series = {name: arr[:, i].copy() for i, name in enumerate(SIGNALS)}
    return FlightResult(spec, series, outcome, time.perf_counter() - t_wall, k + 1)
