"""The simulated world: airframe + sea + radar altimeter, advanced frame by frame.

A *frame* is one sensor sample / actuator reply (the control rate, default 100 Hz); each frame
integrates ``physics_rate_hz / sensor_rate_hz`` RK4 sub-steps with the actuators held.
No I/O here: the SITL process and the in-process runner both drive this class. The per-frame
maths is compiled, once, in sitl_plant/_core.py; :class:`Plant` configures it and wraps it,
and :meth:`Plant.core_arrays` hands its arrays to compiled callers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from seaskim.airframe import G_M_S2, AirframeParams, State, Trim, trim_level
from seaskim.envelope import EnvelopeLimits
from sitl_plant import _core
from sitl_plant.altimeter import AltimeterParams
from sitl_plant.footprint import airy_table
from sitl_plant.ins import InsParams
from sitl_plant.waves import ENCOUNTERS, Encounter, SeaState, WaveField, synthesize

_FIXED_CHUNK = 1024  # frames of fixed-point wave evaluated per vectorised batch


@dataclass(frozen=True)
class PlantConfig:
    """Everything that defines a simulated flight's world (SI units)."""

    sea: SeaState = field(default_factory=lambda: SeaState(8.0, 0.02))
    encounter: Encounter = "fixed"
    seed: int = 0
    airframe: AirframeParams = field(default_factory=AirframeParams)
    altimeter: AltimeterParams = field(default_factory=AltimeterParams)
    cruise_speed_m_s: float = 25.0
    initial_height_m: float = 50.0
    sensor_rate_hz: float = 100.0
    physics_rate_hz: float = 100.0
    n_wave_components: int = 128
    wave_cutoff_fp: float = 8.0
    """Highest synthesised frequency, in multiples of the peak frequency fp."""
    ins: InsParams = field(default_factory=InsParams)
    envelope: EnvelopeLimits = field(default_factory=EnvelopeLimits)
    initial_height_above: Literal["surface", "msl"] = "surface"
    """'surface': start initial_height_m above the local sea surface (h(0), the radar
    height, equals it; the paper's "initial level as 0 m"); 'msl': above mean sea level."""

    def __post_init__(self) -> None:
        if self.initial_height_above not in ("surface", "msl"):
            raise ValueError("initial_height_above must be 'surface' or 'msl', got "
                             f"{self.initial_height_above!r}")
        if self.encounter not in ENCOUNTERS:
            raise ValueError(f"encounter must be one of {ENCOUNTERS}, got {self.encounter!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")
        for name in ("cruise_speed_m_s", "initial_height_m", "sensor_rate_hz", "physics_rate_hz"):
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0.0:
                raise ValueError(f"PlantConfig.{name} must be finite and > 0, got {value!r}")
        if not (math.isfinite(self.wave_cutoff_fp) and 0.3 < self.wave_cutoff_fp <= 64.0):
            raise ValueError(f"wave_cutoff_fp must be in (0.3, 64] (multiples of fp), got "
                             f"{self.wave_cutoff_fp!r}")
        ratio = self.physics_rate_hz / self.sensor_rate_hz
        if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-9:
            raise ValueError(
                f"physics_rate_hz ({self.physics_rate_hz}) must be a whole multiple of "
                f"sensor_rate_hz ({self.sensor_rate_hz})")
        trim_level(self.airframe, self.cruise_speed_m_s)  # raises a clear error if impossible

    @property
    def substeps(self) -> int:
        return int(round(self.physics_rate_hz / self.sensor_rate_hz))

    @property
    def frame_dt_s(self) -> float:
        return 1.0 / self.sensor_rate_hz

    @property
    def radar_latency_frames(self) -> int:
        return int(round(self.altimeter.latency_s * self.sensor_rate_hz))


class RandomStreams(NamedTuple):
    """The plant's independent random streams."""

    waves: np.random.Generator
    sensors: np.random.Generator  # the radar's errors
    ins: np.random.Generator  # the inertial sensors' errors


def random_streams(seed: int) -> RandomStreams:
    """The seed split, once: the sea's, the radar's and the INS's generators from one seed
    (``SeedSequence(seed).spawn(3)``; the first two children are those of ``spawn(2)``, so
    the sea and the radar noise of a seed did not change when the INS stream was added)."""
    waves, sensors, ins = np.random.SeedSequence(seed).spawn(3)
    return RandomStreams(np.random.default_rng(waves), np.random.default_rng(sensors),
                         np.random.default_rng(ins))


class Measurement(NamedTuple):
    """What the aircraft's sensors report at a frame (SI; radar NaN when no return)."""

    t_s: float
    radar_h_m: float
    radar_hdot_m_s: float
    x_m: float
    h_cal_m: float
    v_m_s: float
    gamma_rad: float
    theta_rad: float
    q_rad_s: float


class Truth(NamedTuple):
    """Ground truth kept for logging and metrics (never sent to the controller)."""

    t_s: float
    h_m: float
    h_cal_m: float
    eta_m: float
    eta_dot_m_s: float
    eta_ddot_m_s2: float
    d_m_s2: float
    thrust_n: float
    elevator_rad: float
    eta_radar_m: float
    """The surface the radar sees: the footprint average (= eta for a point radar)."""
    load_factor: float
    """n = L / (m g)."""
    envelope_mask: int
    """Envelope excursion bits of this frame (seaskim.envelope; 0 = inside)."""


class CoreArrays(NamedTuple):
    """What the compiled functions of sitl_plant/_core.py take, on a plant's very state (see
    that module's doc for the layouts). ``fixed`` covers the frames ``ensure_frames`` made."""

    P: NDArray[np.float64]
    st: NDArray[np.float64]
    waves: NDArray[np.float64]
    airy: NDArray[np.float64]
    fixed: NDArray[np.float64]
    rng_sensors: np.random.Generator
    rng_ins: np.random.Generator


def _core_config(c: PlantConfig, trim: Trim, waves: WaveField) -> NDArray[np.float64]:
    """The ``P`` array of sitl_plant/_core.py for a configuration."""
    alt, ins, env, a = c.altimeter, c.ins, c.envelope, c.airframe
    P = np.zeros(_core.P_SIZE)
    P[_core.P_K:_core.P_K + 12] = a.kernel_constants
    P[_core.P_NSUB] = c.substeps
    P[_core.P_SUB_DT] = c.frame_dt_s / c.substeps
    P[_core.P_FRAME_DT] = c.frame_dt_s
    P[_core.P_WEIGHT] = a.mass_kg * G_M_S2
    P[_core.P_T_MIN], P[_core.P_T_MAX], P[_core.P_DE_MAX] = (a.thrust_min_n, a.thrust_max_n,
                                                             a.elevator_max_rad)
    P[_core.P_R_IDEAL] = alt.ideal
    P[_core.P_R_NOISE], P[_core.P_R_RATE_NOISE] = alt.noise_std_m, alt.rate_noise_std_m_s
    P[_core.P_R_BIAS], P[_core.P_R_DROPOUT] = alt.bias_m, alt.dropout_prob
    P[_core.P_R_RANGE] = alt.max_range_m
    P[_core.P_R_LATENCY] = c.radar_latency_frames
    P[_core.P_BEAM] = alt.beam_rad > 0.0
    tan_half = math.tan(0.5 * alt.beam_rad)
    P[_core.P_TAN_HALF], P[_core.P_R_MAX] = tan_half, alt.max_range_m * tan_half
    P[_core.P_I_IDEAL] = ins.ideal
    P[_core.P_I_H_NOISE], P[_core.P_I_VZ_NOISE] = ins.h_noise_std_m, ins.vz_noise_std_m_s
    P[_core.P_I_DRIFT] = ins.h_bias_drift_m_sqrt_s
    P[_core.P_SQRT_DT] = math.sqrt(c.frame_dt_s)
    P[_core.P_A_MIN:_core.P_L_MAX + 1] = (env.alpha_min_rad, env.alpha_max_rad, env.v_min_m_s,
                                          env.v_max_m_s, env.load_min, env.load_max)
    P[_core.P_HOLD] = env.stall_hold_s / c.frame_dt_s
    P[_core.P_FIXED] = c.encounter == "fixed"
    P[_core.P_KAPPA] = waves.kappa
    P[_core.P_V0], P[_core.P_H0] = c.cruise_speed_m_s, c.initial_height_m
    P[_core.P_SURFACE] = c.initial_height_above == "surface"
    P[_core.P_THETA0], P[_core.P_T0], P[_core.P_DE0] = (trim.theta_rad, trim.thrust_n,
                                                        trim.elevator_rad)
    return P


class Plant:
    """Airframe, sea and altimeter stepping in frames (see module doc): thin wrappers over the
    compiled functions of sitl_plant/_core.py, which hold all the per-frame maths."""

    def __init__(self, config: PlantConfig) -> None:
        self.config = config
        streams = random_streams(config.seed)
        self.waves: WaveField = synthesize(config.sea, streams.waves, config.n_wave_components,
                                           config.encounter, f_hi_over_fp=config.wave_cutoff_fp)
        self.trim: Trim = trim_level(config.airframe, config.cruise_speed_m_s)
        alt = config.altimeter
        self._P = _core_config(config, self.trim, self.waves)
        self._st = np.zeros(_core.state_size(config.radar_latency_frames))
        self._waves = self.waves.components()
        if alt.beam_rad > 0.0:  # the table covers max(k) r within range
            r_max_m = alt.max_range_m * math.tan(0.5 * alt.beam_rad)
            self._airy = airy_table(float(self.waves.wavenumber_rad_m.max()) * r_max_m)
        else:
            self._airy = np.zeros((2, 4))
        self._fixed_point = config.encounter == "fixed" and alt.beam_rad == 0.0
        self._fixed_buf = np.zeros((0, 3))
        self._fixed_base = 0  # the frame of the table's first row (a multiple of the chunk)
        self._fixed_rows = 0
        self._out_m = np.zeros(_core.M_SIZE)
        self._out_t = np.zeros(_core.T_SIZE)
        self._rng_sensors, self._rng_ins = streams.sensors, streams.ins
        self._core = _core.make_core(self._P, self._st, self._waves, self._airy,
                                     self._fixed_buf[:0], self._rng_sensors, self._rng_ins,
                                     self._out_m, self._out_t)
        self.reset()

    def ensure_frames(self, n: int, from_frame: int = 0) -> None:
        """Precompute the fixed-point encounter's wave for frames ``from_frame``..n-1 (whole
        1024-frame ``WaveField.fixed_block`` chunks; a no-op for moving encounters or a beam
        > 0). Chunks wholly before ``from_frame`` are dropped: the SITL, which flies for as
        long as it is asked and never goes back, keeps a window of a few thousand frames
        instead of a table that grows with the flight (24 B a frame: 35 MB, doubled while it
        grew, in a 4 h flight; issue 24 item 6). A chunk's values do not depend on the
        others, so a frame's wave is the same whatever the window."""
        if not self._fixed_point:
            return
        lo = from_frame // _FIXED_CHUNK * _FIXED_CHUNK
        base, rows = self._fixed_base, self._fixed_rows
        if base <= lo < base + _FIXED_CHUNK and n <= base + rows:
            return
        if lo < base or lo >= base + rows:  # back before the window (a reset), or past it
            base, rows = lo, 0
        elif lo > base:  # slide: drop the chunks before from_frame's
            drop = lo - base
            self._fixed_buf[:rows - drop] = self._fixed_buf[drop:rows]
            base, rows = lo, rows - drop
        hi = max(-(-n // _FIXED_CHUNK) * _FIXED_CHUNK, base + rows)
        if hi - base > self._fixed_buf.shape[0]:  # grow by doubling (kept when it slides)
            buf = np.zeros((max(hi - base, 2 * self._fixed_buf.shape[0]), 3))
            buf[:rows] = self._fixed_buf[:rows]
            self._fixed_buf = buf
        dt = self.config.frame_dt_s
        # one BLAS thread: each chunk is a small complex matrix product, which OpenBLAS's
        # thread pool makes ~35 times slower on 2 cores (benchmarks/inprocess.py)
        with threadpool_limits(1, user_api="blas"):
            for start in range(base + rows, hi, _FIXED_CHUNK):
                block = self.waves.fixed_block(start * dt, dt, _FIXED_CHUNK)
                for col in range(3):
                    self._fixed_buf[start - base:start - base + _FIXED_CHUNK, col] = block[col]
        self._fixed_base, self._fixed_rows = base, hi - base
        self._P[_core.P_FIXED_BASE] = base
        _core.core_set_fixed(self._core, self._fixed_buf[:hi - base])

    def core_arrays(self) -> CoreArrays:
        """The arrays and Generators the compiled functions take, shared with this plant (a
        whole-flight runner calls ``ensure_frames(n_frames + 1)`` first: ``fixed`` is replaced
        when it grows)."""
        return CoreArrays(self._P, self._st, self._waves, self._airy,
                          self._fixed_buf[:self._fixed_rows], self._rng_sensors, self._rng_ins)

    @property
    def core(self) -> _core.PlantCore:
        """The compiled functions' struct on this plant's arrays and Generators (a compiled
        frame that advances past the fixed wave's table needs ``ensure_frames`` first)."""
        return self._core

    def reset(self) -> None:
        """Back to frame 0: trimmed level flight at the initial height."""
        self.ensure_frames(1)
        _core.plant_init(self._P, self._st, self._waves, self._airy,
                         self._fixed_buf[:self._fixed_rows])

    @property
    def frame(self) -> int:
        return int(self._st[_core.S_FRAME])

    @property
    def state(self) -> State:
        return State._make(self._st[_core.S_X:_core.S_Q + 1].tolist())

    @state.setter
    def state(self, s: State) -> None:
        self._st[_core.S_X:_core.S_Q + 1] = s

    @property
    def thrust_n(self) -> float:
        return float(self._st[_core.S_THRUST])

    @property
    def elevator_rad(self) -> float:
        return float(self._st[_core.S_ELEV])

    @property
    def t_s(self) -> float:
        return self.frame * self.config.frame_dt_s

    def set_actuators(self, thrust_n: float, elevator_rad: float) -> tuple[float, float]:
        """Clip to the actuator limits and hold until the next call; returns what is applied.

        Non-finite commands are refused (the previous values are kept).
        """
        return _core.plant_set_actuators(self._P, self._st, float(thrust_n),
                                         float(elevator_rad))

    def advance(self) -> None:
        """Integrate one frame (``substeps`` RK4 steps) and move to the next frame."""
        if self._fixed_point:
            self.ensure_frames(int(self._st[_core.S_FRAME]) + 2)
        _core.core_advance(self._core)

    @property
    def stalled(self) -> bool:
        """True once alpha above or V below its limit held longer than the stall time."""
        return bool(_core.stalled(self._st))

    def measure(self) -> Measurement:
        """Sensor readings at the current frame (the radar sees the footprint's surface)."""
        _core.core_measure(self._core)
        return Measurement._make(self._out_m.tolist())

    @property
    def measurement(self) -> Measurement:
        """The last :meth:`measure` (or compiled measure) again, without drawing."""
        return Measurement._make(self._out_m.tolist())

    def truth(self) -> Truth:
        """Ground truth at the current frame.

        ``h``, ``eta`` and its rates are the surface under the aircraft; ``d = -eta_ddot`` of
        the surface the radar sees (Eq. 9: the disturbance in the radar-height channel; the
        same surface for a point radar).
        """
        _core.plant_truth(self._P, self._st, self._out_t)
        out = self._out_t.tolist()
        out[_core.T_MASK] = int(out[_core.T_MASK])
        return Truth._make(out)

    @property
    def impacted(self) -> bool:
        """True once the aircraft is at or below the local surface (h <= 0)."""
        return bool(_core.impacted(self._st))

    @property
    def diverged(self) -> bool:
        """True once the airspeed is not finite or outside (1, 500) m/s: the state has left
        the model's domain (the divergence rule, once)."""
        return bool(_core.diverged(self._st))
