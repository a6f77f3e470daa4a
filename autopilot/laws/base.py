"""The control-law interface and the declarations the laws share.

- :class:`Law`: the interface. A law is one module: its class declares its name, its
  parameter rows (its gains: ``autopilot.laws.layout``), its state and its debug values, and
  names its compiled step, ``step(c, s, x, out)`` on the named records that
  ``autopilot/laws/_core.py`` composes from every registered law (docs/adding-a-law.md).
- :class:`ThrustLaw`: the paper's structure (height through thrust, pitch by Eq. 13 to the
  trim pitch; the frame is ``autopilot.laws._thrust``).
- The shared formulas, re-exported from ``_shared`` (compiled, callable from Python):
  :func:`ndo_gain`, :func:`ndo_z_rate` (Eq. 15 / 20), :func:`backstepping_u` (Eq. 12 / 21),
  :func:`pitch_law` (Eq. 13), :func:`clip`, :func:`sat_thrust`, :func:`sat_elevator`; the
  limits and operating point (:class:`Limits`, :class:`OperatingPoint`), the radar counters
  (:class:`RadarCounts`) and the parameter rows they read (:data:`SHARED_PARAMS`,
  :data:`LIMIT_PARAMS`).

Pure computation on floats: no I/O, no clock (style rule 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple, Protocol

import numpy as np

from autopilot.laws import _shared
from autopilot.laws.layout import StateDecl
from autopilot.paramdef import Param
from seaskim.airframe import AirframeParams
from seaskim.airframe import channels_kernel as channels_kernel  # re-exported


class Sensors(NamedTuple):
    """What the controller sees (SI): radar height/rate above the surface and inertial state."""

    t_s: float
    h_m: float
    hdot_m_s: float
    v_m_s: float
    gamma_rad: float
    theta_rad: float
    q_rad_s: float


class SensorLike(Protocol):
    """Anything with the fields of :class:`Sensors` (e.g. the wire's DecodedSensors, which
    also carries x_m and h_cal_m: a law that needs more fields reads them from it)."""

    @property
    def t_s(self) -> float: ...
    @property
    def h_m(self) -> float: ...
    @property
    def hdot_m_s(self) -> float: ...
    @property
    def v_m_s(self) -> float: ...
    @property
    def gamma_rad(self) -> float: ...
    @property
    def theta_rad(self) -> float: ...
    @property
    def q_rad_s(self) -> float: ...


class Command(NamedTuple):
    thrust_n: float
    elevator_rad: float


class Debug(NamedTuple):
    """The controller's insides at one step (logged and sent as telemetry)."""

    h_d_m: float
    hdot_d_m_s: float
    theta_d_rad: float
    e_h_m: float
    e_2u_m_s: float
    e_th_rad: float
    e_2d_rad_s: float
    d_hat_m_s2: float
    ndo_gain: float
    lyap_ctrl: float
    thrust_unsat_n: float
    elevator_unsat_rad: float
    singular: bool
    radar_valid: bool
    extra: tuple[float, ...] = ()
    """The law's own values, named by its :attr:`Law.debug_fields` (none for the paper's)."""
    height_mode: int = 0
    """HGT_MODE of this step (0 follow: the law saw the radar height as measured)."""
    eta_est_m: float = math.nan
    """The sea estimator's wave seen, h_cal - h (NaN in follow mode: not run)."""
    eta_mean_m: float = math.nan
    """Its estimated mean surface (NaN in follow mode)."""
    hs_est_m: float = math.nan
    """Its estimated significant height 4 std(eta) (NaN in follow mode)."""
    failsafe: int = 0
    """The failsafes active (bits, autopilot/laws/_failsafe.py: 1 radar, 2 envelope, 4 GCS
    link (the vehicle's), 8 the radar hold at its limit, 16 INS)."""
    radar_healthy: bool = True
    """The radar sample was used: a return, and with FS_RADAR_ENABLE healthy."""


# ---- parameter rows of the shared parts -------------------------------------------------
_P = Param
SHARED_PARAMS: tuple[Param, ...] = (
    # Backstepping gains (Eq. 12, 13, 21; Table 4). The spec assigns alpha1/alpha3 to height.
    _P("BS_A1", "1/s", 0.01, 100, 6.0, "Backstepping alpha1, height position gain (Eq. 21)"),
    _P("BS_A3", "1/s", 0.01, 100, 2.0, "Backstepping alpha3, height rate gain (Eq. 21)"),
    _P("BS_A2", "1/s", 0.01, 100, 5.0, "Backstepping alpha2, pitch position gain (Eq. 13)"),
    _P("BS_A4", "1/s", 0.01, 100, 12.0, "Backstepping alpha4, pitch rate gain (Eq. 13)"),
    # NDO with quasi-adaptive gain (Eq. 15, 20).
    _P("NDO_L0", "1/s", 0.0, 50, 2.0, "NDO gain upper bound L0 (Eq. 20); also the LDO gain"),
    _P("NDO_KH", "1/m", 0.0, 10, 0.3, "Quasi-adaptive gain Kh on |e_h| (Eq. 20)"),
    _P("NDO_KHD", "s/m", 0.0, 10, 0.05, "Quasi-adaptive gain Khd on |hdot| (Eq. 20)"),
)
"""Rows read by the shared backstepping, pitch law and NDO (before the laws' own rows)."""

FAILSAFE_PARAMS: tuple[Param, ...] = (
    # The failsafes (autopilot/laws/_failsafe.py, autopilot/failsafes.py, docs/failsafes.md),
    # in ArduPlane's FS_* style; each off by default (every flight as before, bit for bit).
    _P("FS_RADAR_ENABLE", "", 0, 1, 0,
       "Radar failsafe: 1 = judge each radar sample (a return, not frozen, its height within "
       "FS_RADAR_JUMP of its own rate integrated, and the INS within FS_RADAR_GATE + Hs_est "
       "of the mean surface) and, unhealthy for FS_RADAR_TIMEOUT, fly on the INS and climb "
       "to FS_CLIMB_HGT; an INS outside the gate of a self-consistent radar for "
       "FS_RADAR_TIMEOUT: fly on the radar alone; the hold limited to FS_HOLD_MAX",
       integer=True),
    _P("FS_RADAR_TIMEOUT", "s", 0.05, 30.0, 0.5,
       "Radar failsafe: how long the radar may be unhealthy (its hold extrapolating) before "
       "the failsafe; and the INS outside the gate before it is suspect"),
    _P("FS_RADAR_GATE", "m", 0.1, 100.0, 2.0,
       "Radar failsafe: a sample whose wave h_cal - h is more than this + Hs_est from the "
       "estimated mean surface makes the INS (or, with a rate test failing, the radar) suspect"),
    _P("FS_RADAR_JUMP", "m", 0.05, 100.0, 1.0,
       "Radar failsafe: a sample more than this from the height its own rate channel "
       "predicts (bias step, spike, drift) is unhealthy"),
    _P("FS_RADAR_TAU", "s", 0.1, 1000.0, 30.0,
       "Radar failsafe: the rate-channel prediction's correction time (a drift of r m/s is "
       "seen as r x this m)"),
    _P("FS_HOLD_MAX", "s", 0.0, 60.0, 2.0,
       "Radar failsafe armed: the longest the radar hold extrapolates the last sample at its "
       "rate (then holds its height); 0: no limit"),
    # 20 m: at level 7 a climb to 30 m held 10 m of it in none of the worst armed radar-fault
    # flights (2.6-12.3 s beyond, the 26 N engine in the gusts), 20 m in all (<= 1.6 s);
    # docs/fault-campaign.md
    _P("FS_CLIMB_HGT", "m", 2.0, 500.0, 20.0,
       "Radar failsafe: the height above the estimated mean surface it climbs to on the INS; "
       "GCS failsafe climb: the height it commands"),
    # 1 m/s: at levels 6-7 a 2 m/s climb stalled 13 of 37 drifting-radar flights in the
    # gusts, 1 m/s 8 and 0.5 m/s 7 (the stuck radar's 6 at each; docs/fault-campaign.md)
    _P("FS_CLIMB_RATE", "m/s", 0.1, 20.0, 1.0, "Radar failsafe: its climb rate"),
    _P("FS_ENVL_ENABLE", "", 0, 1, 0,
       "Envelope protection: 1 = below FS_ASPD_MIN or above FS_AOA_MAX for FS_ENVL_TIME, "
       "full thrust and the nose no higher than gamma + FS_AOA_MAX - 2 deg (Eq. 13)",
       integer=True),
    _P("FS_ASPD_MIN", "m/s", 5.0, 40.0, 19.0,
       "Envelope protection: the lowest airspeed before it acts (the plant stalls below 18)"),
    _P("FS_AOA_MAX", "deg", 1.0, 20.0, 12.0,
       "Envelope protection: the highest angle of attack theta - gamma before it acts (the "
       "plant stalls above 12 of its own, with the wind)"),
    _P("FS_ENVL_TIME", "s", 0.0, 10.0, 0.25,
       "Envelope protection: how long the airspeed or AoA must be beyond its limit on end"),
    _P("FS_LONG_ACTN", "", 0, 2, 0,
       "GCS failsafe action after FS_LONG_TIMEOUT without a ground-station heartbeat: "
       "0 continue, 1 hold (GUIDED at the height commanded now), 2 climb to FS_CLIMB_HGT",
       integer=True),
    _P("FS_LONG_TIMEOUT", "s", 1.0, 300.0, 20.0,
       "GCS failsafe: seconds (wall clock) without a ground-station heartbeat, once one was "
       "heard, before it acts"),
)
"""Rows of the failsafes (read by the controller's step, ``c.fs``)."""

_TABLE2 = AirframeParams()
_ELEV_MAX_DEG = round(math.degrees(_TABLE2.elevator_max_rad), 9)  # 30 (deg at the human edge)
LIMIT_PARAMS: tuple[Param, ...] = (
    # Operating point: theta_d is the trim pitch at this speed (spec section 4).
    # Range: the Table 2 airframe trims (alpha in (1, 30) deg) only for ~12.2-31.1 m/s;
    # an accepted value outside that would make the controller's trim raise in flight.
    _P("CRUISE_SPD", "m/s", 12.5, 31.0, 25.0,
       "Cruise speed V0 whose level-flight trim gives theta_d and the PID's trim thrust"),
    # Guards and limits (bounds from AirframeParams, paper Table 2).
    _P("THR_MAX", "N", 1.0, _TABLE2.thrust_max_n, _TABLE2.thrust_max_n,
       "Thrust upper limit used by the controller (Table 2)"),
    _P("THR_MIN", "N", _TABLE2.thrust_min_n, _TABLE2.thrust_max_n - 1.0, _TABLE2.thrust_min_n,
       "Thrust lower limit used by the controller"),
    _P("ELEV_MAX", "deg", 1.0, _ELEV_MAX_DEG, _ELEV_MAX_DEG, "Elevator deflection limit (Table 2)"),
    _P("PITCH_MIN_DEG", "deg", 0.1, 10.0, 1.0,
       "Guard: |theta| below this makes the thrust lever sin(theta) singular"),
)
"""Rows of the operating point, the actuator limits and the thrust-lever guard."""


# ---- shared formulas: compiled, in autopilot/laws/_shared.py (re-exported here) ----------
backstepping_u = _shared.backstepping_u
clip = _shared.clip
ndo_gain = _shared.ndo_gain
ndo_z_rate = _shared.ndo_z_rate
pitch_law = _shared.pitch_law
sat_elevator = _shared.sat_elevator
sat_thrust = _shared.sat_thrust


@dataclass(frozen=True)
class Limits:
    """The actuator limits the controller commands within (THR_MIN/THR_MAX, ELEV_MAX); the
    saturation itself is :func:`sat_thrust` / :func:`sat_elevator` (a non-finite command
    becomes THR_MIN / 0 rad)."""

    thrust_min_n: float
    thrust_max_n: float
    elevator_max_rad: float


@dataclass(frozen=True)
class OperatingPoint:
    """What every law is configured with besides its gains: the trim at CRUISE_SPD (theta_d,
    thrust), the limits and the thrust-lever guard sin(PITCH_MIN_DEG)."""

    theta_d_rad: float
    thrust_trim_n: float
    limits: Limits
    sin_min: float


# ---- shared state -------------------------------------------------------------------------
class RadarCounts:
    """The radar hold's counters, read from the controller's state record (spec section 3;
    issue 12 item 2; the hold itself is ``_shared.radar_hold``).

    A sample is valid when h and hdot are finite (``_core.control_step``, the one place). On a
    dropout the last valid sample is extrapolated at its rate (h0 + hdot0 (t - t0), hdot0).
    Before any valid sample (at start or after a reset) there is nothing to extrapolate: the
    reference is held (h = h_d, hdot = hdot_d), so the errors are zero and a law gives its
    feed-forward command (for the paper's laws: about the trim, level flight on the
    reference) until the radar answers. Never raises. ``invalid_frames`` counts the frames
    without a valid sample, ``no_sample_frames`` those of them flown before any valid sample;
    a reset does not clear the counters (they describe the whole run).
    """

    __slots__ = ("_st",)

    def __init__(self, st: np.ndarray) -> None:
        self._st = st  # the controller's state record array (1 element)

    @property
    def invalid_frames(self) -> int:
        return int(self._st["invalid_frames"][0])

    @property
    def no_sample_frames(self) -> int:
        return int(self._st["no_sample_frames"][0])

    def counts(self) -> dict[str, int]:
        """The counters, for a run's summary."""
        return {"invalid_frames": self.invalid_frames, "no_sample_frames": self.no_sample_frames}


# ---- the interface ------------------------------------------------------------------------
class Law:
    """A control law's declaration: (sensors, held radar height/rate, reference) ->
    (Command, Debug), by its compiled :attr:`step`.

    A law module declares a subclass and registers it (``@autopilot.laws.register``):

    - ``name`` (the CTRL_TYPE name), ``summary`` (one line), ``number`` (its CTRL_TYPE value;
      the built-in laws' are fixed for ever, ground stations store them; ``None``: the next
      free numbers, in name order, after the declared ones);
    - ``params``: its own parameter rows (the parameter table collects them); a row
      ``PREFIX_REST`` is the gain ``c.prefix.rest`` of the configuration record (degrees
      become ``rest_rad``, in radians: ``autopilot.laws.layout``);
    - ``reads``: rows declared by another law or family that its step reads too;
    - ``state``: its own state, ``(name, initial value)`` pairs, ``s.<key>.<name>`` in the
      step (``key``: the name with ``-`` as ``_``); a reset restores the initial values, and
      also the shared state named in ``restarts`` (``"ndo"``: the NDO of Eq. 15);
    - ``debug_fields``: the names of its values in ``out.extra`` (``Debug.extra``), at most
      ``_core.N_EXTRA_MAX``;
    - ``step``: its compiled step, ``step(c, s, x, out) -> None`` (an ``@njit(cache=True)``
      function of its module): ``c`` the configuration, ``s`` the state, ``x`` the step's
      inputs as the law flies them (held radar height, height mode applied), ``out`` the
      command and the debug record it writes (``autopilot/laws/_core.py``'s doc lists the
      fields).
    """

    name: ClassVar[str]
    number: ClassVar[int | None] = None
    summary: ClassVar[str]
    params: ClassVar[tuple[Param, ...]] = ()
    reads: ClassVar[tuple[Param, ...]] = ()
    state: ClassVar[StateDecl] = ()
    restarts: ClassVar[tuple[str, ...]] = ()
    debug_fields: ClassVar[tuple[str, ...]] = ()
    in_paper: ClassVar[bool] = False
    """One of the paper's seven laws (its Tables: ``gcs reproduce`` flies these by default)."""
    step: ClassVar[Any] = None

    @classmethod
    def key(cls) -> str:
        """Its name as a record field (``s.<key>``)."""
        return cls.name.replace("-", "_")

    @classmethod
    def rows(cls) -> tuple[Param, ...]:
        """Every parameter row its step reads (its own, then the ones it reads)."""
        return cls.params + cls.reads


class ThrustLaw(Law):
    """The paper's structure: height through thrust, pitch by Eq. 13 to the trim pitch
    (``autopilot.laws._thrust``: each law's step computes its thrust inside that frame).

    Reads the shared backstepping gains (BS_A1..A4: ``c.bs``) and NDO gains (NDO_L0, KH, KHD:
    ``c.ndo``).
    """

    in_paper = True  # the paper's seven laws are exactly its height-through-thrust ones
    reads = SHARED_PARAMS
