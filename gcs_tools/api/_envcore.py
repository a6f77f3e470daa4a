"""The Gymnasium environment's frame, compiled (numba): the in-process flight's frame
(``gcs_tools.flight.loop.fly_frames``) cut where the controller steps, so that a policy
outside can fly it.

Nothing here is an equation: each function calls the only copies, in ``fly_frames``'s order
(``sitl_plant._core``'s measure, set_actuators, truth, status and advance, ``seaskim.wire``'s
rounding both ways, ``autopilot.reference.reference_at``, ``autopilot.laws._core``'s control
step). :func:`observe` is frame k up to the controller (measure, float32 wire values, decode
to SI, the reference), :func:`act` the rest (the float32 actuator controls applied, truth,
the outcome, the advance to frame k + 1), :func:`autopilot_action` the autopilot's own step
on an observation. So an episode flown with :func:`autopilot_action` as its policy is
``gcs fly``'s flight, bit for bit (tests/test_gym.py).

Observation (float64, :data:`OBS_FIELDS`): what the autopilot's sensors give, decoded to SI
as the autopilot decodes them, and the reference it tracks. Action (float32): the two
controls of the HIL_ACTUATOR_CONTROLS reply, throttle T / 800 N in [0, 1] and elevator
delta_e / 30 deg in [-1, 1].
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numba.typed import List
from numpy.typing import NDArray

from autopilot.laws import _core as ctrl
from autopilot.reference import reference_at
from seaskim._jit import cache_depends_on
from seaskim.wire import actuator_values, applied_values, decoded_values, sensor_values
from sitl_plant import _core as plant
from sitl_plant import _plantcore
from sitl_plant._plantcore import PlantCore

cache_depends_on(__file__, *ctrl.DEPENDENCIES, *_plantcore.DEPENDENCIES,
                 *(f.py_func.__code__.co_filename for f in (reference_at, sensor_values)))

OBS_FIELDS: tuple[str, ...] = (
    "t_s", "h_m", "hdot_m_s", "v_m_s", "gamma_rad", "theta_rad", "q_rad_s", "x_m", "h_cal_m",
    "h_d_m", "hdot_d_m_s", "hddot_d_m_s2")
"""The observation's values: the frame's time (its stamp), the radar height and rate, the
airspeed and flight-path angle (from the INS velocity), pitch and pitch rate, the distance
flown, the INS (calibrated) height, then the reference height and its two rates."""
OBS_H_D = OBS_FIELDS.index("h_d_m")
ACTION_FIELDS: tuple[str, ...] = ("throttle", "elevator")
"""The action's values: T / 800 N and delta_e / 30 deg, as the wire carries them."""


@njit(cache=True)
def observe(core: PlantCore, k: int, frame_us: int, ref_table: NDArray[np.float64],
            ref_h0_m: float, obs: NDArray[np.float64]) -> None:
    """Frame ``k``'s observation into ``obs`` (:data:`OBS_FIELDS`): the plant's measurement
    through the sensor datagram's float32 values, decoded as the autopilot decodes them, and
    the reference at the frame's time."""
    plant.plant_measure(core.config, core.state, core.ring, core.rng_sensors, core.rng_ins,
                        core.rng_faults, core.measurement)
    m = core.measurement[0]
    w = sensor_values(m.radar_h_m, m.radar_hdot_m_s, m.x_m, m.h_cal_m, m.v_m_s,
                      m.gamma_rad, m.theta_rad, m.q_rad_s)
    t, h, hdot, v, gamma, theta, q, x, h_cal = decoded_values(
        k * frame_us, w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7], w[8])
    h_d, hdot_d, hddot_d = reference_at(ref_table, ref_h0_m, t)
    obs[0], obs[1], obs[2], obs[3], obs[4], obs[5] = t, h, hdot, v, gamma, theta
    obs[6], obs[7], obs[8], obs[9], obs[10], obs[11] = q, x, h_cal, h_d, hdot_d, hddot_d


@njit(cache=True)
def act(core: PlantCore, k: int, n_frames: int, throttle: float, elevator: float,
        h_d_m: float, throttle_trim: float, effort_weight: float) -> tuple[int, float, float]:
    """Apply the controls (wire values) at frame ``k``, then, if still flying and
    ``k < n_frames``, advance to frame k + 1.

    Returns (plant status: 0 flying, 1 impact, 2 diverged, 3 stall; the true height h_m at
    frame k; the reward
    ``-(h - h_d)^2 - effort_weight ((throttle - throttle_trim)^2 + elevator^2)``, h the true
    height above the local surface (m), the controls as applied, clipped to their ranges)."""
    thrust, elev = applied_values(min(max(throttle, 0.0), 1.0), min(max(elevator, -1.0), 1.0))
    cfg, pst = core.config, core.state
    plant.plant_set_actuators(cfg, pst, thrust, elev)
    plant.plant_truth(cfg, pst, core.truth)
    tr = core.truth[0]
    e_h = tr.h_m - h_d_m
    du = min(max(throttle, 0.0), 1.0) - throttle_trim
    de = min(max(elevator, -1.0), 1.0)
    reward = -e_h * e_h - effort_weight * (du * du + de * de)
    status = plant.plant_status(pst)
    if status == 0 and k < n_frames:
        plant.plant_advance(cfg, pst, core.waves, core.airy, core.fixed, core.rng_ins,
                            core.rng_turbulence)
    return status, tr.h_m, reward


@njit(cache=True)
def step_all(cores: List[PlantCore], ks: NDArray[np.int64], active: NDArray[np.bool_],
             n_frames: int, frame_us: int, ref_table: NDArray[np.float64], ref_h0_m: float,
             actions: NDArray[np.float32], throttle_trim: NDArray[np.float64],
             effort_weight: float, terminal_penalty: float, obs: NDArray[np.float64],
             rewards: NDArray[np.float64], status: NDArray[np.int64],
             truncated: NDArray[np.bool_], e_h_m: NDArray[np.float64]) -> None:
    """One step of every ``active`` plant (:func:`act`, then :func:`observe` of the next
    frame): ``ks`` advanced, ``obs`` / ``rewards`` / ``status`` / ``truncated`` / ``e_h_m``
    (the true height error h - h_d of the frame acted on, m) written (a stopped plant's
    reward includes ``-terminal_penalty``; truncated after frame n_frames)."""
    for i in range(len(cores)):
        if not active[i]:
            continue
        core = cores[i]
        k = ks[i]
        h_d = obs[i, 9]
        s, h, r = act(core, k, n_frames, np.float64(actions[i, 0]), np.float64(actions[i, 1]),
                      h_d, throttle_trim[i], effort_weight)
        e_h_m[i] = h - h_d
        status[i] = s
        truncated[i] = s == 0 and k >= n_frames
        rewards[i] = r - terminal_penalty if s != 0 else r
        if s == 0 and k < n_frames:
            ks[i] = k + 1
            observe(core, k + 1, frame_us, ref_table, ref_h0_m, obs[i])


@njit(cache=True)
def autopilot_action(ctl: NDArray[np.void], obs: NDArray[np.float64], dt_s: float,
                     action: NDArray[np.float32]) -> None:
    """The autopilot's controller (its compiled core, ``Controller.core()``) stepped on an
    observation, as ``fly_frames`` steps it; its command as the wire's two float32 controls
    into ``action``."""
    inp, out = ctl[0].inp, ctl[0].out
    inp.t_s, inp.h_m, inp.hdot_m_s, inp.v_m_s, inp.gamma_rad = obs[0], obs[1], obs[2], obs[3], \
        obs[4]
    inp.theta_rad, inp.q_rad_s, inp.h_cal_m = obs[5], obs[6], obs[8]
    inp.h_d_m, inp.hdot_d_m_s, inp.hddot_d_m_s2, inp.dt_s = obs[9], obs[10], obs[11], dt_s
    ctrl.control_step(ctl)
    c0, c1 = actuator_values(out.thrust_n, out.elevator_rad)
    action[0], action[1] = c0, c1


@njit(cache=True)
def autopilot_actions(ctls: List[NDArray[np.void]], obs: NDArray[np.float64], dt_s: float,
                      actions: NDArray[np.float32]) -> None:
    """:func:`autopilot_action` for a batch: controller i on ``obs[i]`` into ``actions[i]``."""
    for i in range(len(ctls)):
        autopilot_action(ctls[i], obs[i], dt_s, actions[i])
