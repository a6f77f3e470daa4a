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

import numpy as np
from numba import njit
from numpy.typing import NDArray

import seaskim._kernels
import seaskim.envelope
import sitl_plant.footprint
from autopilot.laws import _core as ctrl
from autopilot.reference import reference_at
from gcs_tools.flight.metrics import lyapunov
from seaskim._jit import cache_depends_on
from seaskim.wire import actuator_values, applied_values, decoded_values, sensor_values
from sitl_plant import _core as plant

cache_depends_on(__file__, *ctrl.DEPENDENCIES, plant.__file__, seaskim._kernels.__file__,
                 seaskim.envelope.__file__, sitl_plant.footprint.__file__,
                 *(f.py_func.__code__.co_filename for f in (reference_at, lyapunov,
                                                            sensor_values)))

# record columns (gcs_tools.flight.records.SIGNALS, in order)
(R_T, R_H, R_H_D, R_H_CAL, R_ETA, R_D, R_D_HAT, R_NDO_GAIN, R_THRUST, R_ELEV, R_THETA,
 R_THETA_D, R_Q, R_V, R_ALPHA, R_GAMMA, R_E_H, R_E_2U, R_LYAP, R_X, R_ETA_RADAR, R_LOAD,
 R_MASK, R_RADAR_VALID, R_HEIGHT_MODE, R_ETA_EST, R_ETA_MEAN, R_HS_EST) = range(28)
R_LAW = 28
"""The first of the law-field columns (``autopilot.vehicle.LAW_FIELDS``)."""

STATUS_OUTCOMES = ("completed", "impact", "diverged", "envelope")
"""``plant_status`` values 0-3 as :class:`seaskim.outcomes.Outcome` values."""


@njit(cache=True)
def _controller_columns(row: NDArray[np.float64], cout: NDArray[np.float64],
                        law_cols: NDArray[np.int64]) -> None:
    """The facade's step values and the law's ``Debug.extra`` (value j to column
    ``law_cols[j]``; the other law columns NaN)."""
    row[R_RADAR_VALID] = cout[ctrl.O_RADAR_VALID]
    row[R_HEIGHT_MODE] = cout[ctrl.O_HEIGHT_MODE]
    row[R_ETA_EST], row[R_ETA_MEAN] = cout[ctrl.O_ETA_EST], cout[ctrl.O_ETA_MEAN]
    row[R_HS_EST] = cout[ctrl.O_HS_EST]
    row[R_LAW:] = np.nan
    for j in range(int(cout[ctrl.O_N_EXTRA])):
        row[law_cols[j]] = cout[ctrl.O_EXTRA + j]


@njit(cache=True)
def fly_frames(core: plant.PlantCore, g: NDArray[np.float64], cst: NDArray[np.float64],
               cout: NDArray[np.float64], ref_table: NDArray[np.float64], ref_h0_m: float,
               n_frames: int, frame_us: int, dt_s: float, record_every: int,
               law_cols: NDArray[np.int64], rec: NDArray[np.float64]) -> tuple[int, int, int]:
    """Fly the plant ``core`` (``Plant.core``, its fixed wave made for n_frames + 1 frames)
    frames 0..n_frames (or to the first impact, divergence or stall); every
    ``record_every``-th frame one row of ``rec`` (columns R_*; the law's ``Debug.extra``
    value j goes to column ``law_cols[j]``, the other law columns stay NaN).

    Returns (frames flown, plant status at the end (STATUS_OUTCOMES), rows written).
    """
    cfg, pst, ring = core.config, core.state, core.ring
    waves, airy, fixed = core.waves, core.airy, core.fixed
    rng_sensors, rng_ins = core.rng_sensors, core.rng_ins
    meas, tru = core.measurement, core.truth
    m, tr, s = meas[0], tru[0], pst[0]
    n_rec = 0
    status = 0
    k = 0
    for k in range(n_frames + 1):
        plant.plant_measure(cfg, pst, ring, rng_sensors, rng_ins, meas)
        w = sensor_values(m.radar_h_m, m.radar_hdot_m_s, m.x_m, m.h_cal_m, m.v_m_s,
                          m.gamma_rad, m.theta_rad, m.q_rad_s)
        t, h, hdot, v, gamma, theta, q, x, h_cal = decoded_values(
            k * frame_us, w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7], w[8])
        h_d, hdot_d, hddot_d = reference_at(ref_table, ref_h0_m, t)
        ctrl.control_step(g, cst, t, h, hdot, v, gamma, theta, q, h_cal, h_d, hdot_d,
                          hddot_d, dt_s, cout)
        c0, c1 = actuator_values(cout[ctrl.O_THRUST], cout[ctrl.O_ELEVATOR])
        thrust, elevator = applied_values(c0, c1)
        applied_t, applied_e = plant.plant_set_actuators(cfg, pst, thrust, elevator)
        if k % record_every == 0:
            plant.plant_truth(cfg, pst, tru)
            row = rec[n_rec]
            row[R_T], row[R_H], row[R_H_D] = tr.t_s, tr.h_m, h_d
            row[R_H_CAL], row[R_ETA], row[R_D] = tr.h_cal_m, tr.eta_m, tr.d_m_s2
            row[R_D_HAT], row[R_NDO_GAIN] = cout[ctrl.O_D_HAT], cout[ctrl.O_NDO_GAIN]
            row[R_THRUST], row[R_ELEV] = applied_t, applied_e
            row[R_THETA], row[R_THETA_D] = s.theta_rad, cout[ctrl.O_THETA_D]
            row[R_Q], row[R_V] = s.q_rad_s, s.v_m_s
            row[R_ALPHA] = s.theta_rad - s.gamma_rad
            row[R_GAMMA] = s.gamma_rad
            row[R_E_H], row[R_E_2U] = cout[ctrl.O_E_H], cout[ctrl.O_E_2U]
            row[R_LYAP] = lyapunov(cout[ctrl.O_LYAP], tr.d_m_s2, cout[ctrl.O_D_HAT])
            row[R_X], row[R_ETA_RADAR] = s.x_m, tr.eta_radar_m
            row[R_LOAD], row[R_MASK] = tr.load_factor, tr.envelope_mask
            if row.shape[0] > R_MASK + 1:  # the controller's own columns
                _controller_columns(row, cout, law_cols)
            n_rec += 1
        status = plant.plant_status(pst)
        if status != 0:
            break
        if k < n_frames:
            plant.plant_advance(cfg, pst, waves, airy, fixed, rng_ins)
    return k + 1, status, n_rec
