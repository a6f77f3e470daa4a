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
from autopilot.laws._shared import Rec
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
def _controller_columns(row: NDArray[np.float64], out: Rec,
                        law_cols: NDArray[np.int64]) -> None:
    """The facade's step values and the law's ``Debug.extra`` (value j to column
    ``law_cols[j]``; the other law columns NaN)."""
    row[R_RADAR_VALID] = 1.0 if out.radar_valid else 0.0
    row[R_HEIGHT_MODE] = out.height_mode
    row[R_ETA_EST], row[R_ETA_MEAN] = out.eta_est_m, out.eta_mean_m
    row[R_HS_EST] = out.hs_est_m
    row[R_LAW:] = np.nan
    for j in range(out.n_extra):
        row[law_cols[j]] = out.extra[j]


@njit(cache=True)
def fly_frames(P: NDArray[np.float64], pst: NDArray[np.float64], waves: NDArray[np.float64],
               airy: NDArray[np.float64], fixed: NDArray[np.float64],
               rng_sensors: np.random.Generator, rng_ins: np.random.Generator,
               core: NDArray[np.void], ref_table: NDArray[np.float64], ref_h0_m: float,
               n_frames: int, frame_us: int, dt_s: float, record_every: int,
               law_cols: NDArray[np.int64], rec: NDArray[np.float64]) -> tuple[int, int, int]:
    """Fly frames 0..n_frames (or to the first impact, divergence or stall); every
    ``record_every``-th frame one row of ``rec`` (columns R_*; the law's ``Debug.extra``
    value j goes to column ``law_cols[j]``, the other law columns stay NaN).

    Returns (frames flown, plant status at the end (STATUS_OUTCOMES), rows written).
    """
    inp, out = core[0].inp, core[0].out  # the controller's inputs and outputs
    meas = np.empty(plant.M_SIZE)
    tru = np.empty(plant.T_SIZE)
    n_rec = 0
    status = 0
    k = 0
    for k in range(n_frames + 1):
        plant.plant_measure(P, pst, rng_sensors, rng_ins, meas)
        w = sensor_values(meas[plant.M_RADAR_H], meas[plant.M_RADAR_HDOT], meas[plant.M_X],
                          meas[plant.M_H_CAL], meas[plant.M_V], meas[plant.M_GAMMA],
                          meas[plant.M_THETA], meas[plant.M_Q])
        t, h, hdot, v, gamma, theta, q, x, h_cal = decoded_values(
            k * frame_us, w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7], w[8])
        h_d, hdot_d, hddot_d = reference_at(ref_table, ref_h0_m, t)
        inp.t_s, inp.h_m, inp.hdot_m_s, inp.v_m_s, inp.gamma_rad = t, h, hdot, v, gamma
        inp.theta_rad, inp.q_rad_s, inp.h_cal_m = theta, q, h_cal
        inp.h_d_m, inp.hdot_d_m_s, inp.hddot_d_m_s2, inp.dt_s = h_d, hdot_d, hddot_d, dt_s
        ctrl.control_step(core)
        c0, c1 = actuator_values(out.thrust_n, out.elevator_rad)
        thrust, elevator = applied_values(c0, c1)
        applied_t, applied_e = plant.plant_set_actuators(P, pst, thrust, elevator)
        if k % record_every == 0:
            plant.plant_truth(P, pst, tru)
            row = rec[n_rec]
            row[R_T], row[R_H], row[R_H_D] = tru[plant.T_T], tru[plant.T_H], h_d
            row[R_H_CAL], row[R_ETA], row[R_D] = (tru[plant.T_H_CAL], tru[plant.T_ETA],
                                                   tru[plant.T_D])
            row[R_D_HAT], row[R_NDO_GAIN] = out.d_hat_m_s2, out.ndo_gain
            row[R_THRUST], row[R_ELEV] = applied_t, applied_e
            row[R_THETA], row[R_THETA_D] = pst[plant.S_THETA], out.theta_d_rad
            row[R_Q], row[R_V] = pst[plant.S_Q], pst[plant.S_V]
            row[R_ALPHA] = pst[plant.S_THETA] - pst[plant.S_GAMMA]
            row[R_GAMMA] = pst[plant.S_GAMMA]
            row[R_E_H], row[R_E_2U] = out.e_h_m, out.e_2u_m_s
            row[R_LYAP] = lyapunov(out.lyap_ctrl, tru[plant.T_D], out.d_hat_m_s2)
            row[R_X], row[R_ETA_RADAR] = pst[plant.S_X], tru[plant.T_ETA_RADAR]
            row[R_LOAD], row[R_MASK] = tru[plant.T_LOAD], tru[plant.T_MASK]
            if row.shape[0] > R_MASK + 1:  # the controller's own columns
                _controller_columns(row, out, law_cols)
            n_rec += 1
        status = plant.plant_status(P, pst)
        if status != 0:
            break
        if k < n_frames:
            plant.plant_advance(P, pst, waves, airy, fixed, rng_ins)
    return k + 1, status, n_rec
