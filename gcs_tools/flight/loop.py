"""A whole in-process flight inside compiled code (numba): the plant's frame, the wire's
rounding both ways, the reference and the controller's step, frame after frame, with the
records written into a preallocated array.

Nothing here is an equation: the loop calls the only copies, which the two-process SITL
calls too (``sitl_plant._core``, ``seaskim.wire``, ``autopilot.reference``,
``autopilot.laws._core``, ``gcs_tools.flight.metrics.lyapunov``), in the order of
``gcs sim``'s lockstep: measure, send (float32), decode, reference, control, reply
(float32), apply, record, check the outcome, advance. So a flight here and through
``gcs sim`` with the same seed give the same trajectory (tests/test_closed_loop.py).

:func:`fly_frames` is the loop; ``gcs_tools.flight.fly`` builds its arguments from a
:class:`~gcs_tools.flight.spec.FlightSpec` and turns the records into the series.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from autopilot import preview as _preview
from autopilot.laws import _core as ctrl
from autopilot.laws._shared import Rec
from autopilot.reference import reference_at
from autopilot.vehicle import LAW_FIELDS
from gcs_tools.flight.metrics import lyapunov
from gcs_tools.flight.records import SIGNALS
from seaskim._jit import cache_depends_on
from seaskim.layout import Record, Records
from seaskim.wire import actuator_values, applied_values, decoded_values, sensor_values
from sitl_plant import _core as plant
from sitl_plant import _plantcore
from sitl_plant._plantcore import PlantCore
from sitl_plant._wavesum import WaveComponents
from sitl_plant.preview import PreviewParams, preview_scan_drawn

predictor_scan = _preview.predictor_scan
cache_depends_on(__file__, *ctrl.DEPENDENCIES, *_plantcore.DEPENDENCIES, _preview.__file__,
                 preview_scan_drawn.py_func.__code__.co_filename,
                 *(f.py_func.__code__.co_filename for f in (reference_at, lyapunov,
                                                            sensor_values)))

N_NAMED = len(SIGNALS) - len(LAW_FIELDS)
"""SIGNALS before the law fields (``autopilot.vehicle.LAW_FIELDS``, its last columns)."""
assert SIGNALS[N_NAMED:] == LAW_FIELDS
ROW = np.dtype([*((name, np.float64) for name in SIGNALS[:N_NAMED]),
                ("law", np.float64, (len(LAW_FIELDS),))])
"""One record row: a field per SIGNALS name, then the law fields as one array ``law`` (a row
of floats in SIGNALS order, as a (n, len(SIGNALS)) float64 block's)."""

STATUS_OUTCOMES = ("completed", "impact", "diverged", "envelope")


class PreviewRun(NamedTuple):
    """The forward-looking sensor's settings and draws, and the predictor's arrays (its
    model: a view of the controller's ``s.pv``), for :func:`fly_frames`."""

    every: int  # a scan every this many frames; 0: no sensor
    r0_m: float
    dr_m: float
    noise_std_m: float
    dropout_prob: float
    shadowing: bool
    rng: np.random.Generator
    out: NDArray[np.float64]
    cfg: Records
    state: Records
    model: Records


def preview_run(p: PreviewParams | None, sensor_rate_hz: float, rng: np.random.Generator,
                ctl: NDArray[np.void]) -> PreviewRun:
    """:class:`PreviewRun` for the sensor ``p`` (None: off) and the controller record ``ctl``
    (the predictor's defaults: ``autopilot.preview.PredictorParams``)."""
    params = _preview.PredictorParams()
    model = ctl["s"]["pv"]
    if p is None:
        return PreviewRun(0, 0.0, 1.0, 0.0, 0.0, False, rng, np.zeros(2), params.config(),
                          _preview.new_state(), model)
    return PreviewRun(p.every_frames(sensor_rate_hz), p.range_min_m, p.spacing_m,
                      p.noise_std_m, p.dropout_prob, p.shadowing, rng, np.zeros(p.points),
                      params.config(), _preview.new_state(), model)
"""``plant_status`` values 0-3 as :class:`seaskim.outcomes.Outcome` values."""


@njit(cache=True)
def _controller_columns(row: Record, out: Rec, law_cols: NDArray[np.int64]) -> None:
    """The facade's step values and the law's ``Debug.extra`` (value j to ``row.law``'s
    ``law_cols[j]``; the other law fields NaN)."""
    row.radar_valid = 1.0 if out.radar_valid else 0.0
    row.height_mode = out.height_mode
    row.eta_est_m, row.eta_mean_m = out.eta_est_m, out.eta_mean_m
    row.hs_est_m = out.hs_est_m
    row.failsafe = out.failsafe
    row.radar_healthy = 1.0 if out.radar_healthy else 0.0
    law = row.law
    law[:] = np.nan
    for j in range(out.n_extra):
        law[law_cols[j]] = out.extra[j]


@njit(cache=True)
def _preview_frame(pv: PreviewRun, waves: WaveComponents, k: int, t_true_s: float,
                   x_true_m: float, h_cal_true_m: float, t_s: float, x_m: float,
                   h_cal_m: float) -> None:
    """Frame k's scan of the forward-looking sensor, if one is due (the plant's truth at the
    frame), through the wire's float32 (seaskim.preview_wire) into the predictor (at the
    frame's decoded position and inertial height), as the two processes do it."""
    if pv.every <= 0 or k % pv.every != 0:
        return
    out = pv.out
    preview_scan_drawn(waves, pv.rng, t_true_s, x_true_m, h_cal_true_m, pv.r0_m, pv.dr_m,
                       pv.noise_std_m, pv.dropout_prob, pv.shadowing, out)
    for j in range(out.shape[0]):
        out[j] = np.float64(np.float32(out[j]))
    predictor_scan(pv.cfg, pv.state, pv.model, t_s, x_m, h_cal_m,
                   np.float64(np.float32(pv.r0_m)), np.float64(np.float32(pv.dr_m)), out)


@njit(cache=True)
def fly_frames(core: PlantCore, ctl: NDArray[np.void], ref_table: NDArray[np.float64],
               ref_h0_m: float,
               n_frames: int, frame_us: int, dt_s: float, record_every: int,
               law_cols: NDArray[np.int64], rec: Records,
               pv: PreviewRun) -> tuple[int, int, int]:
    """Fly the plant ``core`` (``Plant.core``, its fixed wave made for n_frames + 1 frames)
    frames 0..n_frames (or to the first impact, divergence or stall); every
    ``record_every``-th frame one :data:`ROW` record of ``rec`` (the law's ``Debug.extra``
    value j goes to ``row.law[law_cols[j]]``, the other law fields are NaN). ``pv``: the
    forward-looking sensor and the predictor (:func:`preview_run`; ``every`` 0: none).

    Returns (frames flown, plant status at the end (STATUS_OUTCOMES), rows written).
    """
    cfg, pst, ring = core.config, core.state, core.ring
    waves, airy, fixed = core.waves, core.airy, core.fixed
    rng_sensors, rng_ins, rng_turb = core.rng_sensors, core.rng_ins, core.rng_turbulence
    rng_faults = core.rng_faults
    meas, tru = core.measurement, core.truth
    m, tr, s = meas[0], tru[0], pst[0]
    inp, out = ctl[0].inp, ctl[0].out  # the controller's inputs and outputs (its record)
    n_rec = 0
    status = 0
    k = 0
    for k in range(n_frames + 1):
        plant.plant_measure(cfg, pst, ring, rng_sensors, rng_ins, rng_faults, meas)
        w = sensor_values(m.radar_h_m, m.radar_hdot_m_s, m.x_m, m.h_cal_m, m.v_m_s,
                          m.gamma_rad, m.theta_rad, m.q_rad_s)
        t, h, hdot, v, gamma, theta, q, x, h_cal = decoded_values(
            k * frame_us, w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7], w[8])
        h_d, hdot_d, hddot_d = reference_at(ref_table, ref_h0_m, t)
        inp.t_s, inp.h_m, inp.hdot_m_s, inp.v_m_s, inp.gamma_rad = t, h, hdot, v, gamma
        inp.theta_rad, inp.q_rad_s, inp.h_cal_m = theta, q, h_cal
        inp.h_d_m, inp.hdot_d_m_s, inp.hddot_d_m_s2, inp.dt_s = h_d, hdot_d, hddot_d, dt_s
        inp.x_m = x
        ctrl.control_step(ctl)
        _preview_frame(pv, waves, k, k * cfg[0].frame_dt_s, s.x_m, s.h_cal_m, t, x, h_cal)
        c0, c1 = actuator_values(out.thrust_n, out.elevator_rad)
        thrust, elevator = applied_values(c0, c1)
        plant.plant_set_actuators(cfg, pst, thrust, elevator)
        if k % record_every == 0:
            plant.plant_truth(cfg, pst, tru)
            row = rec[n_rec]
            row.t_s, row.h_m, row.h_d_m = tr.t_s, tr.h_m, h_d
            row.h_cal_m, row.eta_m, row.d_m_s2 = tr.h_cal_m, tr.eta_m, tr.d_m_s2
            row.d_hat_m_s2, row.ndo_gain = out.d_hat_m_s2, out.ndo_gain
            row.thrust_n, row.elevator_rad = tr.thrust_n, tr.elevator_rad
            row.theta_rad, row.theta_d_rad = s.theta_rad, out.theta_d_rad
            row.q_rad_s, row.v_m_s = s.q_rad_s, s.v_m_s
            row.alpha_rad = s.theta_rad - s.gamma_rad
            row.gamma_rad = s.gamma_rad
            row.e_h_m, row.e_2u_m_s = out.e_h_m, out.e_2u_m_s
            row.lyapunov = lyapunov(out.lyap_ctrl, tr.d_m_s2, out.d_hat_m_s2)
            row.x_m, row.eta_radar_m = s.x_m, tr.eta_radar_m
            row.load_factor, row.envelope_mask = tr.load_factor, tr.envelope_mask
            row.thrust_cmd_n, row.elevator_cmd_rad = tr.thrust_cmd_n, tr.elevator_cmd_rad
            row.wind_u_m_s, row.wind_w_m_s = tr.wind_u_m_s, tr.wind_w_m_s
            row.ground_speed_m_s, row.fault_mask = tr.ground_speed_m_s, tr.fault_mask
            _controller_columns(row, out, law_cols)
            n_rec += 1
        status = plant.plant_status(pst)
        if status != 0:
            break
        if k < n_frames:
            plant.plant_advance(cfg, pst, waves, airy, fixed, rng_ins, rng_turb)
    return k + 1, status, n_rec
