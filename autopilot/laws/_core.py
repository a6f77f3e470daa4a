"""The compiled controller, composed from the registered laws: its records and its step.

One record bundles everything a control step reads and writes (:data:`CORE`, a numpy record
dtype; in compiled code ``k.c.mass_kg``, ``k.s.ndo.z``, ``k.out.thrust_n``):

- ``c`` (:data:`CONFIG`): the shared configuration (:data:`SHARED_CONFIG`: the selected law,
  the height mode, the trim, the limits, the model) and one record of gains per parameter
  group of the registered laws (``c.tecs.tconst``: ``autopilot.laws.layout``); packed in
  Python when a parameter changes (``Controller``);
- ``s`` (:data:`STATE`): the shared state (``_shared.SHARED_STATE``: the last valid radar
  sample, the NDO, the sea estimator), the radar counters, the laws selected so far
  (``created``, by CTRL_TYPE) and the last height mode, and one record per law that keeps
  state (``s.pid.i_m_s``), so a law switched away from and back resumes where it was;
- ``inp`` (:data:`STEP`): the step's inputs, written by the caller: the sensors (SI), the
  inertial height ``h_cal_m`` (NaN: none, a step in mode mean/clearance is flown as follow),
  the reference and the control period;
- ``x`` (:data:`STEP`): the same as the law flies them (the held radar values, the height
  above the estimated mean surface in modes mean and clearance, ``valid``);
- ``out`` (:data:`OUT`): the command and the debug record, one field per
  :class:`~autopilot.laws.base.Command` and :class:`~autopilot.laws.base.Debug` field
  (``Debug.extra`` as ``n_extra`` and ``extra``).

:func:`control_step` (``control_step(core)``, ``core`` a one-element :data:`CORE` array),
callable from Python and from compiled callers (the autopilot's frame, the in-process
loop), applies the one radar validity rule, the hold, the height mode, then the selected
law's step: the dispatch :func:`law_step` unrolls the registry's steps
(``numba.literal_unroll`` over ``(number, step)`` pairs: one direct call per law, no
indirect call). The registry is part of this module's compile-cache stamp (every law's file
is a dependency: ``seaskim._jit.cache_depends_on``), so a law added, removed or edited makes
the cache stale. :func:`new_core`, :func:`control_reset` and :func:`control_enter` (the
reset and entry rules) run in Python.
"""

from __future__ import annotations

import math
import sys
import typing
import warnings

import numpy as np
from numba import literal_unroll, njit
from numba.core.errors import NumbaExperimentalFeatureWarning

from autopilot import preview
from autopilot.laws import LAWS, N_EXTRA_MAX, _attitude, _failsafe, _shared, _thrust, layout
from autopilot.laws._failsafe import (
    FS_ENVELOPE,
    FS_HOLD,
    FS_INS,
    FS_RADAR,
    PROTECT_MARGIN_RAD,
    envelope_elevator,
    envelope_step,
    failsafe_reference,
    failsafe_step,
    ins_step,
    radar_check,
)
from autopilot.laws._shared import (
    SEA_STATE,
    SHARED_STATE,
    Rec,
    airframe,
    pitch_law,
    radar_hold,
    radar_store,
    sat_elevator,
    sea_update,
)
from autopilot.laws.base import FAILSAFE_PARAMS, SHARED_PARAMS, Command, Debug, Law
from seaskim import _kernels
from seaskim._jit import cache_depends_on
from seaskim._kernels import channels
from seaskim.layout import record_fields

LAW_FILES: tuple[str, ...] = tuple(dict.fromkeys(
    typing.cast(str, sys.modules[cls.step.py_func.__module__].__file__)
    for cls in LAWS.values()))
"""The source files of the registered laws' steps."""
DEPENDENCIES: tuple[str, ...] = (__file__, _shared.__file__, _failsafe.__file__, _thrust.__file__,
                                 _attitude.__file__, _kernels.__file__, layout.__file__,
                                 preview.__file__, *LAW_FILES)
"""The source files compiled into :func:`control_step` (a compiled caller's cache depends on
them: ``seaskim._jit.cache_depends_on``)."""
cache_depends_on(*DEPENDENCIES)
# loading the dispatch from numba's cache re-types its (number, step) tuple, which numba
# calls a first-class function type and warns about in every process
warnings.filterwarnings("ignore", category=NumbaExperimentalFeatureWarning,
                        message="First-class function type")

_NAN = math.nan
_F8, _I8, _B = np.float64, np.int64, np.bool_

# ---- the records ---------------------------------------------------------------------------
SHARED_CONFIG: tuple[tuple[typing.Any, ...], ...] = (
    ("law", _I8),  # CTRL_TYPE
    ("mode", _I8),  # HGT_MODE (0 follow, 1 mean, 2 clearance)
    ("theta_d_rad", _F8),  # trim pitch at CRUISE_SPD
    ("thrust_trim_n", _F8),  # trim thrust
    ("thr_min_n", _F8), ("thr_max_n", _F8), ("elev_max_rad", _F8),  # THR_MIN/MAX, ELEV_MAX
    ("sin_min", _F8),  # sin(PITCH_MIN_DEG)
    ("v0_m_s", _F8),  # CRUISE_SPD
    ("mass_kg", _F8), ("rho_kg_m3", _F8), ("area_m2", _F8), ("cl0", _F8),  # the model's
    ("cl_alpha", _F8),  # 1/rad
    ("k", _F8, (12,)),  # AirframeParams.kernel_constants (seaskim/_kernels.py gives the order)
    ("h_min_m", _F8), ("clr_k", _F8),  # H_MIN, HGT_CLR_K
    ("mean_tau_s", _F8), ("var_tau_s", _F8),  # HGT_MEAN_TAU, HGT_VAR_TAU
    ("follow_k", _F8),  # HGT_FOLLOW_K
)
"""The configuration every law reads (``Controller._configure`` packs it)."""

GAIN_ROWS = tuple(dict.fromkeys((*SHARED_PARAMS, *FAILSAFE_PARAMS,
                                 *(r for cls in LAWS.values() for r in cls.rows()))))
"""Every row a registered law's step reads, and the failsafes' (``c.fs``): the gains
record's."""
_GAINS = layout.fields_of(layout.gains_dtype(GAIN_ROWS))
_CLASH = {g for g, _ in _GAINS} & {f[0] for f in SHARED_CONFIG}
if _CLASH:
    raise layout.LayoutError(f"a parameter group is named like a shared configuration field: "
                             f"{_CLASH}")
CONFIG = np.dtype([*SHARED_CONFIG, *_GAINS], align=True)
"""The configuration record (module doc)."""

N_NUMBERS = max(cls.number or 0 for cls in LAWS.values()) + 1
STATE_DECL: layout.StateDecl = (
    *SHARED_STATE, *((cls.key(), cls.state) for cls in LAWS.values() if cls.state))
"""What a reset restores (the counters, ``created`` and ``mode_prev`` are kept)."""
STATE = np.dtype([*layout.fields_of(layout.state_dtype(STATE_DECL)), ("invalid_frames", _I8),
                  ("no_sample_frames", _I8), ("mode_prev", _I8),
                  ("created", np.uint8, (N_NUMBERS,)), ("pv", preview.MODEL)], align=True)
"""The state record (module doc): frames without a valid sample (never reset), of them
those flown before any valid sample (never reset), HGT_MODE of the last configuration, the
laws selected so far by CTRL_TYPE, and the sea predicted from the forward-looking sensor
(``autopilot.preview.MODEL``: written by the frame's caller after a scan, read by a preview
law; not reset with the laws)."""

STEP = np.dtype([
    ("t_s", _F8), ("h_m", _F8), ("hdot_m_s", _F8), ("v_m_s", _F8), ("gamma_rad", _F8),
    ("theta_rad", _F8), ("q_rad_s", _F8), ("h_cal_m", _F8),  # the sensors (SI)
    ("h_d_m", _F8), ("hdot_d_m_s", _F8), ("hddot_d_m_s2", _F8),  # the reference
    ("dt_s", _F8), ("valid", _B),  # the control period; the sample is valid
    ("x_m", _F8),  # the along-track position (INS; NaN: none)
    ("h_cmd_m", _F8)], align=True)  # x only: h_d before the clearance floor (inp: unused)
"""A control step's inputs (module doc)."""

OUT = np.dtype([*record_fields(Command), *record_fields(Debug, skip=("extra",)),
                ("n_extra", _I8), ("extra", _F8, (N_EXTRA_MAX,))], align=True)
"""The command (Command's fields) and the debug record (Debug's; ``extra`` as its count
``n_extra`` and the values ``extra``)."""

CORE = np.dtype([("c", CONFIG), ("s", STATE), ("inp", STEP), ("x", STEP), ("out", OUT)],
                align=True)
"""Everything a control step reads and writes (module doc)."""

_STEPS = tuple((int(cls.number or 0), cls.step) for cls in LAWS.values())


# ---- the step ------------------------------------------------------------------------------
@njit(cache=True)
def law_step(c: Rec, s: Rec, x: Rec, out: Rec) -> None:
    """The selected law's step (``c.law``): the registry's steps, unrolled."""
    law = c.law
    for entry in literal_unroll(_STEPS):
        if law == entry[0]:
            entry[1](c, s, x, out)


@njit(cache=True)
def _armed_hold(c: Rec, s: Rec, t_s: float, h_d_m: float, hdot_d_m_s: float
                ) -> tuple[float, float, bool]:
    """The radar hold with the failsafe armed: extrapolated for at most FS_HOLD_MAX, then
    the height it reached held (rate 0); whether it is at that limit."""
    h, hdot = radar_hold(s, t_s, h_d_m, hdot_d_m_s)
    hold_max = c.fs.hold_max
    r = s.radar
    if hold_max > 0.0 and r.has and t_s - r.t_s > hold_max:
        return r.h_m + r.hdot_m_s * hold_max, 0.0, True
    return h, hdot, False


@njit(cache=True)
def _protect(c: Rec, s: Rec, inp: Rec, out: Rec) -> int:
    """Envelope protection (``_failsafe.envelope_step``) over the law's command: its bit."""
    alpha = inp.theta_rad - inp.gamma_rad
    if not envelope_step(s.fs, c.fs.aspd_min, c.fs.aoa_max_rad, c.fs.envl_time, inp.t_s,
                         inp.dt_s, inp.v_m_s, alpha):
        return 0
    out.thrust_n = c.thr_max_n
    _, _, f_th, g_th = channels(inp.v_m_s, inp.gamma_rad, inp.theta_rad, inp.q_rad_s,
                                airframe(c))
    target = inp.gamma_rad + c.fs.aoa_max_rad - PROTECT_MARGIN_RAD
    elev, _, _ = pitch_law(f_th, g_th, target, inp.theta_rad, inp.q_rad_s, c.bs.a2, c.bs.a4,
                           0.0, 0.0)
    out.elevator_rad = sat_elevator(envelope_elevator(out.elevator_rad, elev, g_th),
                                    c.elev_max_rad)
    return FS_ENVELOPE


@njit(cache=True)
def control_step(core: np.ndarray) -> None:
    """One control step (module doc): ``core[0].out`` gets the command for the next
    ``inp.dt_s`` seconds and the debug record.

    The one radar validity rule (h and hdot finite; with FS_RADAR_ENABLE, healthy:
    ``_failsafe.radar_check``), the hold of a frame without a valid sample (armed: at most
    FS_HOLD_MAX), the height mode, the radar failsafe (on the INS, climbing) and the INS
    one (on the radar alone: ``_failsafe``), the selected law, then the envelope
    protection (FS_ENVL_ENABLE).
    In mode mean or clearance (with a finite inertial height ``h_cal_m``; without one the
    step is flown in follow mode) the law tracks the height above the estimated mean
    surface, h_cal - eta_mean (rate V sin(gamma) - eta_mean'), and in clearance mode
    h_d = max(h_cmd, H_MIN + HGT_CLR_K Hs_est) (held: its rates are those of h_cmd or 0);
    realistic-sea-skimming section 5. The failsafe flies the same, whatever the mode, the
    mean surface held still.
    """
    k = core[0]
    c, s, inp, x, out = k.c, k.s, k.inp, k.x, k.out
    t_s, h_m, hdot_m_s, h_cal_m = inp.t_s, inp.h_m, inp.hdot_m_s, inp.h_cal_m
    h_d_m, hdot_d_m_s, hddot_d_m_s2 = inp.h_d_m, inp.hdot_d_m_s, inp.hddot_d_m_s2
    valid = math.isfinite(h_m) and math.isfinite(hdot_m_s)
    x.t_s, x.v_m_s, x.gamma_rad = t_s, inp.v_m_s, inp.gamma_rad
    x.theta_rad, x.q_rad_s, x.h_cal_m = inp.theta_rad, inp.q_rad_s, h_cal_m
    x.dt_s, x.valid = inp.dt_s, valid
    x.x_m = inp.x_m
    x.h_cmd_m = h_d_m
    fs = s.fs
    armed = c.fs.radar_enable != 0.0  # the radar failsafe (_failsafe.py): a sample is used
    bits = 0
    if armed:  # only if healthy
        valid, ins_ok = radar_check(fs, s.sea, c.fs.radar_gate, c.fs.radar_jump,
                                    c.fs.radar_tau, c.fs.radar_timeout, c.mean_tau_s, t_s,
                                    inp.dt_s, h_m, hdot_m_s, h_cal_m,
                                    inp.v_m_s * math.sin(inp.gamma_rad))
        ins_step(fs, c.fs.radar_timeout, ins_ok, inp.dt_s)
        if fs.ins_suspect:
            bits |= FS_INS
    out.radar_healthy = valid
    mode = c.mode
    ins = math.isfinite(h_cal_m) and not (armed and fs.ins_suspect)
    follow_k = c.follow_k
    if (mode != 0 or armed or follow_k != 1.0) and ins:
        sea = s.sea
        if valid:
            radar_store(s.radar, t_s, h_m, hdot_m_s)
            if not (armed and fs.active):  # in the failsafe, the mean surface is held
                sea_update(sea, h_cal_m, h_m, inp.dt_s, c.mean_tau_s, c.var_tau_s)
            held_h, held_hdot = h_m, hdot_m_s
        elif armed:
            held_h, held_hdot, capped = _armed_hold(c, s, t_s, h_d_m, hdot_d_m_s)
            if capped:
                bits |= FS_HOLD
        else:  # counted; the estimate is held
            held_h, held_hdot = radar_hold(s, t_s, h_d_m, hdot_d_m_s)
        eta_mean_est, hs_est = sea.eta_mean_m, sea.hs_m
        eta_mean = eta_mean_est if math.isfinite(eta_mean_est) else 0.0
        if armed:
            failsafe_step(fs, c.fs.radar_timeout, valid, t_s, inp.dt_s, h_cal_m - eta_mean)
        flying_fs = armed and fs.active
        if flying_fs:  # above the mean surface, on the INS, the mean surface held still
            x.h_m = h_cal_m - eta_mean
            x.hdot_m_s = inp.v_m_s * math.sin(inp.gamma_rad)
            h_d_m, hdot_d_m_s, hddot_d_m_s2 = failsafe_reference(
                fs, c.fs.climb_hgt, c.fs.climb_rate, t_s, h_d_m, hdot_d_m_s, hddot_d_m_s2)
            bits = (bits | FS_RADAR) & ~FS_HOLD
        elif mode != 0:  # above the mean surface, on the INS
            x.h_m = h_cal_m - eta_mean
            x.hdot_m_s = inp.v_m_s * math.sin(inp.gamma_rad) - sea.rate_m_s
            if mode == 2:
                floor = c.h_min_m + c.clr_k * (hs_est if math.isfinite(hs_est) else 0.0)
                if floor > h_d_m:
                    h_d_m, hdot_d_m_s, hddot_d_m_s2 = floor, 0.0, 0.0
        elif follow_k != 1.0:  # follow mode, a fraction of the wave: a blend with mean's
            x.h_m = follow_k * held_h + (1.0 - follow_k) * (h_cal_m - eta_mean)
            x.hdot_m_s = follow_k * held_hdot + (1.0 - follow_k) * (
                inp.v_m_s * math.sin(inp.gamma_rad) - sea.rate_m_s)
        else:  # follow mode, the failsafe armed: the estimator runs beside it
            x.h_m, x.hdot_m_s = held_h, held_hdot
        x.h_d_m, x.hdot_d_m_s, x.hddot_d_m_s2 = h_d_m, hdot_d_m_s, hddot_d_m_s2
        law_step(c, s, x, out)
        out.height_mode = mode
        out.eta_est_m = sea.eta_m
        out.eta_mean_m = eta_mean_est
        out.hs_est_m = hs_est
        if c.fs.envl_enable != 0.0:
            bits |= _protect(c, s, inp, out)
        out.failsafe = bits
        return
    if valid:
        radar_store(s.radar, t_s, h_m, hdot_m_s)
        x.h_m, x.hdot_m_s = h_m, hdot_m_s
    elif armed:
        x.h_m, x.hdot_m_s, capped = _armed_hold(c, s, t_s, h_d_m, hdot_d_m_s)
        if capped:
            bits |= FS_HOLD
    else:
        x.h_m, x.hdot_m_s = radar_hold(s, t_s, h_d_m, hdot_d_m_s)
    if armed:  # no INS (or a suspect one): the failsafe cannot fly on it, the timer runs
        failsafe_step(fs, c.fs.radar_timeout, valid, t_s, inp.dt_s, _NAN)
    x.h_d_m, x.hdot_d_m_s, x.hddot_d_m_s2 = h_d_m, hdot_d_m_s, hddot_d_m_s2
    law_step(c, s, x, out)
    out.height_mode = 0
    out.eta_est_m = _NAN
    out.eta_mean_m = _NAN
    out.hs_est_m = _NAN
    if c.fs.envl_enable != 0.0:
        bits |= _protect(c, s, inp, out)
    out.failsafe = bits


# ---- state: fresh, reset, entry rules (Python) --------------------------------------------
_STATE_RESET = layout.reset_values(STATE_DECL)
_OUT_UNSET = tuple(_NAN if t == _F8 else 0 for _, t in layout.fields_of(OUT)[:-1]) + (
    np.full(N_EXTRA_MAX, _NAN),)
_SHARED_RESET = dict(zip((n for n, _ in SHARED_STATE), layout.reset_values(SHARED_STATE),
                         strict=True))


def new_core() -> np.ndarray:
    """A fresh one-element :data:`CORE` array: configuration zero (``Controller`` packs
    it), the state at its initial values, nothing selected yet, the counters at 0."""
    core = np.zeros(1, CORE)
    core["out"][0] = _OUT_UNSET
    control_reset(core)
    return core


def _restore(rec: np.ndarray, values: tuple[typing.Any, ...]) -> None:
    """Assign a declaration's initial values to a one-element record array's element."""
    rec[0] = values


def law_reset(core: np.ndarray, cls: type[Law]) -> None:
    """Forget one law's own state, and the shared state it restarts (``cls.restarts``)."""
    s = core["s"]
    if cls.state:
        _restore(s[cls.key()], layout.reset_values(cls.state))
    for name in cls.restarts:
        _restore(s[name], _SHARED_RESET[name])


def control_reset(core: np.ndarray) -> None:
    """Forget all internal state (observers, integrators, filters, the last valid radar
    sample, the sea estimate); the radar counters, the laws selected so far and the last
    height mode are kept (``Controller.reset``)."""
    s = core["s"]
    for i, (name, _) in enumerate(STATE_DECL):
        _restore(s[name], _STATE_RESET[i])


def control_enter(core: np.ndarray) -> None:
    """The entry rules of a (re-)configuration: a law selected for the first time starts
    from its reset; entering mode mean or clearance from follow restarts the sea
    estimator; a radar failsafe disarmed (FS_RADAR_ENABLE 0) is cleared."""
    c, s = core["c"][0], core["s"]
    law = int(c["law"])
    created = s["created"][0]
    if not created[law]:
        created[law] = 1
        law_reset(core, next(cls for cls in LAWS.values() if cls.number == law))
    mode = int(c["mode"])
    if mode != 0 and int(s["mode_prev"][0]) == 0:
        _restore(s["sea"], layout.reset_values(SEA_STATE))
    s["mode_prev"] = mode
    if c["fs"]["radar_enable"] == 0.0:
        _restore(s["fs"], _SHARED_RESET["fs"])
