"""The simulated world: airframe + sea + radar altimeter, advanced frame by frame.

A *frame* is one sensor sample / actuator reply (the control rate, default 100 Hz); each frame
integrates ``physics_rate_hz / sensor_rate_hz`` RK4 sub-steps with the actuators held.
No I/O here: the SITL process and the in-process runner both drive this class. The per-frame
maths is compiled, once, in sitl_plant/_core.py; :class:`Plant` configures it and wraps it,
and :meth:`Plant.core_arrays` hands its arrays to compiled callers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from seaskim.airframe import G_M_S2, AirframeParams, State, Trim, trim_level
from seaskim.envelope import EnvelopeLimits
from seaskim.layout import Records, record_values
from sitl_plant import _core, _plantcore
from sitl_plant._faults import MAX_FAULTS
from sitl_plant._wavesum import WaveComponents
from sitl_plant.actuators import engine_config, servo_config
from sitl_plant.altimeter import AltimeterParams
from sitl_plant.dispersion import AERO_FIELDS, Dispersed, disperse
from sitl_plant.faults import Fault, Scheduled, faults_config, faults_summary, schedule
from sitl_plant.footprint import airy_table
from sitl_plant.honest import HonestPlant, heading_for
from sitl_plant.ins import InsParams
from sitl_plant.preview import PreviewParams, scan
from sitl_plant.readings import MEASUREMENT, TRUTH, Measurement, Truth
from sitl_plant.turbulence import MODELS as TURBULENCE_CODES
from sitl_plant.turbulence import low_altitude
from sitl_plant.waves import ENCOUNTERS, Encounter, SeaState, WaveField, synthesize
from sitl_plant.wind import charnock_profile

_FIXED_CHUNK = 1024  # frames of fixed-point wave evaluated per vectorised batch
FIXED_CHUNK_FRAMES = _FIXED_CHUNK
"""The fixed-point wave table's chunk (frames): a compiled runner that steps a plant past
its table calls ``Plant.ensure_frames`` before a frame crosses into the next chunk."""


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
    honest: HonestPlant = field(default_factory=HonestPlant)
    """Wind, turbulence, actuators, dispersions, spread seas (sitl_plant.honest); the
    default adds none: the controller's own model."""
    hold_height_m: float = 15.0
    """The height the flight holds (the scenario's final one): where the summary gives the
    wind and the turbulence's scales (:meth:`Plant.honest_summary`); nothing else."""
    faults: tuple[Fault, ...] = ()
    """Injected faults (sitl_plant.faults, at most 8); none: the plant of before."""
    hold_from_s: float = 120.0
    """When the scenario's hold begins (the paper scenario's 40 s cruise + 80 s descent) and
    ``duration_s`` the flight's end: the window of the faults' random onsets; nothing else."""
    duration_s: float = 708.0
    preview: PreviewParams | None = None
    """The forward-looking surface sensor (sitl_plant.preview); None: off, the plant of
    before (its scans are drawn from their own stream and touch nothing else)."""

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
        trim_level(self.plant_airframe_nominal, self.cruise_speed_m_s)  # a clear error if
        # impossible (the dispersed airframe is checked when the plant draws it)
        self._check_headway()
        if len(self.faults) > MAX_FAULTS:
            raise ValueError(f"at most {MAX_FAULTS} faults a flight, got "
                             f"{len(self.faults)}")
        if any(f.random_onset for f in self.faults) and not self.duration_s > self.hold_from_s:
            raise ValueError(f"a random fault onset (AT_S r) needs a hold phase: the flight "
                             f"ends at {self.duration_s:g} s, its hold starts at "
                             f"{self.hold_from_s:g} s")

    def _check_headway(self) -> None:
        """Refuse a wind the airframe cannot make headway into (ground speed <= 0 at the
        top of its flight, where the profile's wind is strongest)."""
        if self.honest.wind_u19_5_m_s == 0.0:
            return
        z = max(self.initial_height_m, self.hold_height_m)
        along = math.cos(math.radians(self.heading_deg)) * charnock_profile(
            self.honest.wind_u19_5_m_s).at(z)
        if self.cruise_speed_m_s + along <= 0.0:
            raise ValueError(
                f"no headway: a {-along:.1f} m/s headwind at {z:g} m (wind "
                f"{self.honest.wind_u19_5_m_s:.1f} m/s at 19.5 m, heading "
                f"{self.heading_deg:g} deg) against a {self.cruise_speed_m_s:g} m/s airspeed; "
                "lower --wind-mps or change --heading-deg")

    @property
    def plant_airframe_nominal(self) -> AirframeParams:
        """The airframe with the honest plant's thrust limit (before any dispersion)."""
        t_max = self.honest.thrust_max_n
        return self.airframe if t_max is None else replace(self.airframe, thrust_max_n=t_max)

    @property
    def heading_deg(self) -> float:
        """The angle between the course and the waves' (and the wind's) travel: 180 head,
        0 following (``honest.heading_deg``, or the encounter's: 180 for head and fixed)."""
        return heading_for(self.encounter, self.honest.heading_deg)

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
    wave_directions: np.random.Generator  # a spread sea's component directions
    turbulence: np.random.Generator  # the gusts' white noise
    dispersion: np.random.Generator  # the plant's model error, drawn once per flight
    faults: np.random.Generator  # the faults' random onsets, then radar-spikes' outliers
    preview: np.random.Generator  # the forward-looking sensor's noise and dropouts


def random_streams(seed: int) -> RandomStreams:
    """The seed split, once: one generator per stream from one seed
    (``SeedSequence(seed).spawn(8)``; a SeedSequence's first children do not depend on how
    many are spawned, so the sea, the radar noise and the INS noise of a seed did not change
    when later streams were added)."""
    return RandomStreams(*(np.random.default_rng(s)
                           for s in np.random.SeedSequence(seed).spawn(8)))


class CoreArrays(NamedTuple):
    """What the compiled functions of sitl_plant/_core.py take, on a plant's very state (see
    that module's doc for the records). ``fixed`` covers the frames ``ensure_frames`` made."""

    config: Records
    state: Records
    ring: Records
    waves: WaveComponents
    airy: NDArray[np.float64]
    fixed: Records
    rng_sensors: np.random.Generator
    rng_ins: np.random.Generator
    rng_turbulence: np.random.Generator
    rng_faults: np.random.Generator


def _core_config(c: PlantConfig, a: AirframeParams, thrust_efficiency: float,
                 trim: Trim) -> Records:
    """The configuration record of sitl_plant/_core.py (``_core.CONFIG``) for a plant flying
    the airframe ``a`` (the configured one, or its dispersion)."""
    alt, ins, env, hp = c.altimeter, c.ins, c.envelope, c.honest
    cfg = np.zeros(1, _core.CONFIG)
    r = cfg[0]
    r["airframe_k"] = a.kernel_constants
    r["substeps"] = c.substeps
    r["sub_dt_s"] = c.frame_dt_s / c.substeps
    r["frame_dt_s"] = c.frame_dt_s
    r["weight_n"] = a.mass_kg * G_M_S2
    r["thrust_min_n"], r["thrust_max_n"] = a.thrust_min_n, a.thrust_max_n
    r["elevator_max_rad"] = a.elevator_max_rad
    sub_dt = c.frame_dt_s / c.substeps
    r["servo"] = servo_config(hp.servo_rate_deg_s, hp.servo_wn_rad_s, hp.servo_zeta, sub_dt)
    r["engine"] = engine_config(hp.thrust_tau_s, sub_dt, thrust_efficiency)
    if hp.wind_u19_5_m_s > 0.0:
        profile = charnock_profile(hp.wind_u19_5_m_s)
        wind = r["wind"]
        wind["on"] = True
        wind["u_star_m_s"], wind["z0_m"] = profile.u_star_m_s, profile.z0_m
        wind["along"] = math.cos(math.radians(c.heading_deg))
        wind["w20_m_s"] = profile.w20_m_s
        wind["turbulence"] = TURBULENCE_CODES[hp.turbulence]
    r["radar"] = record_values(alt)
    r["radar_ideal"] = alt.ideal
    r["latency_frames"] = c.radar_latency_frames
    r["footprint"] = alt.beam_rad > 0.0
    tan_half = math.tan(0.5 * alt.beam_rad)
    r["tan_half_beam"], r["footprint_r_max_m"] = tan_half, alt.max_range_m * tan_half
    r["ins"] = record_values(ins)
    r["ins_ideal"] = ins.ideal
    r["sqrt_frame_dt"] = math.sqrt(c.frame_dt_s)
    r["envelope"] = record_values(env)
    r["stall_hold_frames"] = env.stall_hold_s / c.frame_dt_s
    r["fixed_encounter"] = c.encounter == "fixed"
    r["cruise_speed_m_s"], r["initial_height_m"] = c.cruise_speed_m_s, c.initial_height_m
    r["above_surface"] = c.initial_height_above == "surface"
    r["trim"] = record_values(trim)
    return cfg


def _faults_config(cfg: Records, scheduled: tuple[Scheduled, ...], frame_dt_s: float) -> None:
    """``cfg.faults``: the faults scheduled (none: ``n`` = 0)."""
    if scheduled:
        cfg[0]["faults"] = faults_config(scheduled, frame_dt_s)


class Plant:
    """Airframe, sea and altimeter stepping in frames (see module doc): thin wrappers over the
    compiled functions of sitl_plant/_core.py, which hold all the per-frame maths."""

    def __init__(self, config: PlantConfig) -> None:
        self.config = config
        streams = random_streams(config.seed)
        self.waves: WaveField = synthesize(
            config.sea, streams.waves, config.n_wave_components, config.encounter,
            f_hi_over_fp=config.wave_cutoff_fp, heading_rad=math.radians(config.heading_deg),
            spread_s=config.honest.wave_spread_s, direction_rng=streams.wave_directions)
        drawn = disperse(config.plant_airframe_nominal, config.honest.dispersion,
                         streams.dispersion)
        self.dispersed: Dispersed = drawn
        """The plant's own airframe (the configured one unless dispersed), as drawn."""
        self.airframe: AirframeParams = drawn.airframe
        try:
            self.trim: Trim = trim_level(self.airframe, config.cruise_speed_m_s)
        except ValueError as e:
            raise ValueError(f"the dispersed airframe (seed {config.seed}) cannot trim: "
                             f"{e}") from None
        alt = config.altimeter
        self._cfg = _core_config(config, self.airframe, drawn.thrust_efficiency, self.trim)
        self._st = np.zeros(1, _core.STATE)
        self._ring = np.zeros(_core.ring_size(config.radar_latency_frames), _core.RADAR_READING)
        self._waves = self.waves.components()
        if alt.beam_rad > 0.0:  # the table covers max(k) r within range
            r_max_m = alt.max_range_m * math.tan(0.5 * alt.beam_rad)
            self._airy = airy_table(float(self.waves.wavenumber_rad_m.max()) * r_max_m)
        else:
            self._airy = np.zeros((2, 4))
        self._fixed_point = config.encounter == "fixed" and alt.beam_rad == 0.0
        self._fixed_buf = np.zeros(0, _core.FIXED_WAVE)
        self._fixed_base = 0  # the frame of the table's first row (a multiple of the chunk)
        self._fixed_rows = 0
        self._out_m = np.zeros(1, MEASUREMENT)
        self._out_t = np.zeros(1, TRUTH)
        self._rng_sensors, self._rng_ins = streams.sensors, streams.ins
        self._rng_turbulence = streams.turbulence
        self.faults: tuple[Scheduled, ...] = schedule(
            config.faults, config.frame_dt_s, config.hold_from_s, config.duration_s,
            streams.faults)
        """The injected faults with their onsets (drawn, if random) and frames."""
        _faults_config(self._cfg, self.faults, config.frame_dt_s)
        self._rng_faults = streams.faults
        self._rng_preview = streams.preview
        self._core = _plantcore.make_core(
            self._cfg, self._st, self._ring, self._waves, self._airy, self._fixed_buf[:0],
            self._rng_sensors, self._rng_ins, self._rng_turbulence, self._rng_faults,
            self._out_m, self._out_t)
        self.reset()

    def honest_summary(self) -> dict[str, object]:
        """What the honest plant flew with (plant_summary.json): the wind and turbulence at
        the hold height, the actuators, the dispersion's draws (docs/protocol.md)."""
        c, hp = self.config, self.config.honest
        z = c.hold_height_m
        wind: dict[str, object] = {"u19_5_m_s": hp.wind_u19_5_m_s, "heading_deg": c.heading_deg,
                                   "turbulence": hp.turbulence, "at_height_m": z}
        if hp.wind_u19_5_m_s > 0.0:
            profile = charnock_profile(hp.wind_u19_5_m_s)
            sigma_u, sigma_w, l_u, l_w = low_altitude(z, profile.w20_m_s)
            on = hp.turbulence != "none"
            wind |= {"u_star_m_s": profile.u_star_m_s, "z0_m": profile.z0_m,
                     "w20_m_s": profile.w20_m_s, "mean_m_s": profile.at(z),
                     "along_course_m_s": math.cos(math.radians(c.heading_deg)) * profile.at(z),
                     "sigma_u_m_s": sigma_u if on else 0.0,
                     "sigma_w_m_s": sigma_w if on else 0.0, "l_u_m": l_u, "l_w_m": l_w}
        return {
            "wind": wind,
            "actuators": {"elevator_rate_limit_deg_s": hp.servo_rate_deg_s,
                          "servo_wn_rad_s": hp.servo_wn_rad_s, "servo_zeta": hp.servo_zeta,
                          "thrust_tau_s": hp.thrust_tau_s,
                          "thrust_max_n": self.airframe.thrust_max_n,
                          "elevator_max_deg": math.degrees(self.airframe.elevator_max_rad)},
            "dispersion": {"sigma": hp.dispersion, "factors": self.dispersed.factors,
                           "thrust_efficiency": self.dispersed.thrust_efficiency,
                           "airframe": {name: getattr(self.airframe, name)
                                        for name in (*AERO_FIELDS, "mass_kg",
                                                     "pitch_inertia_kg_m2")}},
            "wave_spread_s": hp.wave_spread_s,
        }

    def faults_summary(self) -> list[dict[str, object]]:
        """What was injected and when (plant_summary.json ``faults``,
        ``sitl_plant.faults.faults_summary``): the frames each fault was active so far."""
        return faults_summary(self.faults, self._st[0]["faults"], self.config.sensor_rate_hz)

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
            buf = np.zeros(max(hi - base, 2 * self._fixed_buf.shape[0]), _core.FIXED_WAVE)
            buf[:rows] = self._fixed_buf[:rows]
            self._fixed_buf = buf
        dt = self.config.frame_dt_s
        # one BLAS thread: each chunk is a small complex matrix product, which OpenBLAS's
        # thread pool makes ~35 times slower on 2 cores (benchmarks/inprocess.py)
        with threadpool_limits(1, user_api="blas"):
            for start in range(base + rows, hi, _FIXED_CHUNK):
                block = self.waves.fixed_block(start * dt, dt, _FIXED_CHUNK)
                for name, values in zip(_core.FIXED_WAVE.names or (), block, strict=True):
                    self._fixed_buf[name][start - base:start - base + _FIXED_CHUNK] = values
        self._fixed_base, self._fixed_rows = base, hi - base
        self._cfg["fixed_base_frame"] = base
        _plantcore.core_set_fixed(self._core, self._fixed_buf[:hi - base])

    def core_arrays(self) -> CoreArrays:
        """The arrays and Generators the compiled functions take, shared with this plant (a
        whole-flight runner calls ``ensure_frames(n_frames + 1)`` first: ``fixed`` is replaced
        when it grows)."""
        return CoreArrays(self._cfg, self._st, self._ring, self._waves, self._airy,
                          self._fixed_buf[:self._fixed_rows], self._rng_sensors, self._rng_ins,
                          self._rng_turbulence, self._rng_faults)

    @property
    def core(self) -> _plantcore.PlantCore:
        """The compiled functions' struct on this plant's arrays and Generators (a compiled
        frame that advances past the fixed wave's table needs ``ensure_frames`` first)."""
        return self._core

    def reset(self) -> None:
        """Back to frame 0: trimmed level flight at the initial height."""
        self.ensure_frames(1)
        _core.plant_init(self._cfg, self._st, self._waves, self._airy,
                         self._fixed_buf[:self._fixed_rows], self._rng_turbulence)

    @property
    def frame(self) -> int:
        return int(self._st[0]["frame"])

    @property
    def state(self) -> State:
        s = self._st[0]
        return State._make(float(s[name]) for name in State._fields)

    @state.setter
    def state(self, state: State) -> None:
        s = self._st[0]
        for name, value in zip(State._fields, state, strict=True):
            s[name] = value

    @property
    def thrust_n(self) -> float:
        return float(self._st[0]["thrust_n"])

    @property
    def elevator_rad(self) -> float:
        return float(self._st[0]["elevator_rad"])

    @property
    def t_s(self) -> float:
        return self.frame * self.config.frame_dt_s

    def set_actuators(self, thrust_n: float, elevator_rad: float) -> tuple[float, float]:
        """Clip to the actuator limits and hold until the next call; returns what is applied.

        Non-finite commands are refused (the previous values are kept).
        """
        return _core.plant_set_actuators(self._cfg, self._st, float(thrust_n),
                                         float(elevator_rad))

    def advance(self) -> None:
        """Integrate one frame (``substeps`` RK4 steps) and move to the next frame."""
        if self._fixed_point:
            self.ensure_frames(self.frame + 2)
        _plantcore.core_advance(self._core)

    @property
    def stalled(self) -> bool:
        """True once alpha above or V below its limit held longer than the stall time."""
        return bool(_core.stalled(self._st))

    def measure(self) -> Measurement:
        """Sensor readings at the current frame (the radar sees the footprint's surface)."""
        _plantcore.core_measure(self._core)
        return Measurement._make(self._out_m[0].tolist())

    @property
    def measurement(self) -> Measurement:
        """The last :meth:`measure` (or compiled measure) again, without drawing."""
        return Measurement._make(self._out_m[0].tolist())

    def truth(self) -> Truth:
        """Ground truth at the current frame.

        ``h``, ``eta`` and its rates are the surface under the aircraft; ``d = -eta_ddot`` of
        the surface the radar sees (Eq. 9: the disturbance in the radar-height channel; the
        same surface for a point radar).
        """
        _core.plant_truth(self._cfg, self._st, self._out_t)
        return Truth._make(self._out_t[0].tolist())

    @property
    def preview_rng(self) -> np.random.Generator:
        """The forward-looking sensor's stream (``RandomStreams.preview``) for a compiled
        runner that scans itself."""
        return self._rng_preview

    def preview_scan(self, out: NDArray[np.float64]) -> int:
        """The forward-looking sensor's scan at the current frame into ``out``
        (``config.preview.points`` values: sitl_plant.preview); the NaN count. ValueError if
        the sensor is off."""
        p = self.config.preview
        if p is None:
            raise ValueError("the plant has no forward-looking sensor (PlantConfig.preview)")
        s = self._st[0]
        return scan(self._waves, p, self._rng_preview, self.t_s, float(s["x_m"]),
                    float(s["h_cal_m"]), out)

    @property
    def impacted(self) -> bool:
        """True once the aircraft is at or below the local surface (h <= 0)."""
        return bool(_core.impacted(self._st))

    @property
    def diverged(self) -> bool:
        """True once the airspeed is not finite or outside (1, 500) m/s: the state has left
        the model's domain (the divergence rule, once)."""
        return bool(_core.diverged(self._st))
