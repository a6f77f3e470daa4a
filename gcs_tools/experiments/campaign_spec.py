"""A campaign's grid (sea level x preset/encounter x controller x seed x scenario): the
:class:`CampaignSpec`, its flights with their keys, the plant's sensor and sea options of each
scenario (:class:`PlantOptions`) and its TOML form (docs/campaign.md).

Plain data and functions; no I/O.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any

import tomli_w

from autopilot.params import BY_NAME, CONTROLLERS, HEIGHT_MODES, ParamSet
from autopilot.reference import PaperScenario
from gcs_tools.flight import FlightSpec
from sitl_plant.faults import parse_faults
from sitl_plant.honest import Overrides
from sitl_plant.ins import InsParams
from sitl_plant.preview import PreviewParams
from sitl_plant.sensor_options import DEFAULT_CUTOFF_FP, components_for_cutoff
from sitl_plant.waves import ENCOUNTERS, PRESETS, Encounter, Preset


@dataclass(frozen=True)
class PlantOptions:
    """The plant's sensor and sea options of a scenario's flights (TOML ``[plant]`` for every
    scenario, or a ``[[scenario]]``'s own keys), the campaign's form of the ``sitl-plant`` /
    ``gcs fly`` flags (``sitl_plant.sensor_options``); all default to what those flags do."""

    radar_beam_deg: float | None = None
    """Radar full beamwidth (deg); None: the preset's (0 = point for paper, 40 for realistic)."""
    radar_latency_s: float = 0.0
    radar_noise_m: float = 0.0
    radar_rate_noise_m_s: float = 0.0
    radar_bias_m: float = 0.0
    radar_dropout: float = 0.0
    """Probability of a missing radar return per frame."""
    ins_noise_m: float = 0.0
    ins_vz_noise_m_s: float = 0.0
    ins_bias_drift_m_sqrt_s: float = 0.0
    wave_cutoff_fp: float = DEFAULT_CUTOFF_FP
    """Highest synthesised wave frequency, multiples of fp."""
    wave_components: int | None = None
    """None: scaled with the cutoff (``components_for_cutoff``)."""
    # the honest plant (sitl_plant.honest), each None: the preset's
    wind_mps: float | None = None
    turbulence: str | None = None
    servo_rate_deg_s: float | None = None
    servo_wn_rad_s: float | None = None
    servo_zeta: float | None = None
    thrust_tau_s: float | None = None
    thrust_max_n: float | None = None
    dispersion: float | None = None
    wave_spread: float | None = None
    heading_deg: float | None = None
    ideal_plant: bool = False
    """None of the honest plant, whatever the preset."""
    faults: tuple[str, ...] = ()
    """Injected faults, each as the ``--fault`` flag's KIND[:AT_S[:DURATION_S[:VALUE]]]
    (sitl_plant.faults; ``faults = ["radar-stuck:200:30"]``)."""
    preview: bool = False
    """The forward-looking surface sensor with its defaults (``--preview``,
    sitl_plant.preview)."""

    @property
    def honest(self) -> Overrides:
        """The honest plant's settings given, as ``FlightSpec.honest`` takes them."""
        return tuple((HONEST_KEYS[k], getattr(self, k)) for k in HONEST_KEYS
                     if getattr(self, k) is not None)

    def __post_init__(self) -> None:
        if self.radar_beam_deg is not None and not (
                math.isfinite(self.radar_beam_deg) and 0.0 <= self.radar_beam_deg < 180.0):
            raise ValueError(f"radar_beam_deg must be in [0, 180), got {self.radar_beam_deg}")
        if not (math.isfinite(self.wave_cutoff_fp) and self.wave_cutoff_fp > 0.0):
            raise ValueError(f"wave_cutoff_fp must be > 0, got {self.wave_cutoff_fp}")
        if self.wave_components is not None and self.wave_components < 1:
            raise ValueError(f"wave_components must be >= 1, got {self.wave_components}")
        self.apply(FlightSpec())  # AltimeterParams and InsParams check the rest

    @property
    def n_wave_components(self) -> int:
        return (components_for_cutoff(self.wave_cutoff_fp) if self.wave_components is None
                else self.wave_components)

    def apply(self, spec: FlightSpec) -> FlightSpec:
        """``spec`` with these options (the defaults leave it equal, so its key is kept)."""
        return spec.with_(
            radar_beam_deg=self.radar_beam_deg,
            altimeter=replace(spec.altimeter, noise_std_m=self.radar_noise_m,
                              rate_noise_std_m_s=self.radar_rate_noise_m_s,
                              bias_m=self.radar_bias_m, dropout_prob=self.radar_dropout,
                              latency_s=self.radar_latency_s),
            ins=InsParams(self.ins_noise_m, self.ins_vz_noise_m_s, self.ins_bias_drift_m_sqrt_s),
            wave_cutoff_fp=self.wave_cutoff_fp, n_wave_components=self.n_wave_components,
            honest=self.honest, ideal_plant=self.ideal_plant,
            faults=parse_faults(self.faults),
            preview=PreviewParams() if self.preview else None)


HONEST_KEYS: dict[str, str] = {
    "wind_mps": "wind_u19_5_m_s", "turbulence": "turbulence",
    "servo_rate_deg_s": "servo_rate_deg_s", "servo_wn_rad_s": "servo_wn_rad_s",
    "servo_zeta": "servo_zeta", "thrust_tau_s": "thrust_tau_s", "thrust_max_n": "thrust_max_n",
    "dispersion": "dispersion", "wave_spread": "wave_spread_s", "heading_deg": "heading_deg"}
"""A campaign's honest-plant keys (the flags' names) and the HonestPlant field each sets."""


def plant_options(table: Mapping[str, Any], base: PlantOptions | None = None) -> PlantOptions:
    """:class:`PlantOptions` from a TOML table's plant keys (others ignored), over ``base``."""
    kw: dict[str, Any] = {}
    for k in _PLANT_FIELDS & set(table):
        v = table[k]
        if k == "faults":
            if isinstance(v, str) or not all(isinstance(t, str) for t in v):
                raise ValueError(f"faults must be a list of strings (KIND[:AT_S[:DURATION_S"
                                 f"[:VALUE]]]), got {v!r}")
            try:
                parse_faults(list(v))
            except ValueError as e:
                raise ValueError(f"faults: {e}") from None
            kw[k] = tuple(v)
            continue
        if k in ("turbulence", "ideal_plant", "preview"):
            want = str if k == "turbulence" else bool
            if not isinstance(v, want):
                raise ValueError(f"{k} must be a {want.__name__}, got {v!r}")
            kw[k] = v
            continue
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ValueError(f"{k} must be a number, got {v!r}")
        if k == "wave_components":
            if v != int(v):
                raise ValueError(f"wave_components must be an integer, got {v!r}")
            kw[k] = int(v)
        else:
            kw[k] = float(v)
    return replace(base or PlantOptions(), **kw)


@dataclass(frozen=True)
class Scenario:
    """One scenario of the grid: the height profile, the flight's rates and speed, and the
    plant's sensor and sea options."""

    name: str = "paper"
    profile: PaperScenario = field(default_factory=PaperScenario)
    cruise_speed_m_s: float = 25.0
    physics_rate_hz: float = 100.0
    sensor_rate_hz: float = 100.0
    plant: PlantOptions = field(default_factory=PlantOptions)
    params: tuple[tuple[str, float], ...] = ()
    """Autopilot parameter overrides of its flights (``params = {FS_RADAR_ENABLE = 1}``;
    docs/parameters.md), after the height mode's."""


@dataclass(frozen=True)
class CampaignSpec:
    """The grid: every combination of its axes is one flight."""

    controllers: tuple[str, ...] = CONTROLLERS
    sea_levels: tuple[int, ...] = (7, 5, 4)
    conditions: tuple[tuple[Preset, Encounter], ...] = (("paper", "fixed"),)
    seeds: tuple[int, ...] = tuple(range(8))
    scenarios: tuple[Scenario, ...] = (Scenario(),)
    height_modes: tuple[str, ...] = ("follow",)
    """HGT_MODE of each controller's flights (every controller flies every mode)."""

    def __post_init__(self) -> None:
        for c in self.controllers:
            if c not in CONTROLLERS:
                raise ValueError(f"controller must be one of {CONTROLLERS}, got {c!r}")
        for m in self.height_modes:
            if m not in HEIGHT_MODES:
                raise ValueError(f"height mode must be one of {HEIGHT_MODES}, got {m!r}")
        for level in self.sea_levels:
            if isinstance(level, bool) or not isinstance(level, int) or not 1 <= level <= 8:
                raise ValueError(f"sea level must be an integer 1-8, got {level!r}")
        for preset, encounter in self.conditions:
            if preset not in PRESETS:
                raise ValueError(f"preset must be one of {PRESETS}, got {preset!r}")
            if encounter not in ENCOUNTERS:
                raise ValueError(f"encounter must be one of {ENCOUNTERS}, got {encounter!r}")
        names = [s.name for s in self.scenarios]
        if len(set(names)) != len(names):
            raise ValueError(f"scenario names must be unique, got {names}")
        for axis in ("controllers", "sea_levels", "conditions", "seeds", "scenarios",
                     "height_modes"):
            values = getattr(self, axis)
            if not values:
                raise ValueError(f"the grid needs at least one of {axis}")
            if len(set(values)) != len(values):
                raise ValueError(f"{axis} has duplicates: {values}")

    @property
    def n_flights(self) -> int:
        return (len(self.controllers) * len(self.sea_levels) * len(self.conditions)
                * len(self.seeds) * len(self.scenarios) * len(self.height_modes))


@dataclass(frozen=True)
class CampaignFlight:
    """One flight of a campaign: its key, its scenario's name and what fly() gets."""

    key: str
    scenario: str
    spec: FlightSpec


def flight_key(spec: FlightSpec, scenario: str) -> str:
    """Readable, unique key: FlightSpec.key(), the scenario name and a digest of the spec.

    The digest (of the frozen spec's repr: every field, floats exactly) makes a changed
    duration or speed a different flight even under the same scenario name. On a plant
    that is not ideal it also covers the parameters as resolved that differ from their
    defaults (``FlightSpec.param_set``: the gains tuned for the honest plant,
    gcs_tools/flight/honest_gains.py), so retuned gains are new flights, never a stored result
    of the old ones, while a parameter added at its default changes no key.
    """
    if spec.faults or spec.preview is not None:  # with faults (issue 24) or the preview
        text = _repr(spec) + repr(spec.honest_plant())  # sensor (23): no key of before
        if not spec.honest_plant().ideal:
            text += _resolved(spec)
    elif spec.honest_plant().ideal:  # the plant before issue 21: the key it had then
        tail = ", honest=(), ideal_plant=False)"
        text = _repr_without_faults(replace(spec, honest=(), ideal_plant=False))
        assert text.endswith(tail)
        text = text[:-len(tail)] + ")"
    else:  # the honest plant and the parameters as resolved
        text = (_repr_without_faults(spec) + repr(spec.honest_plant())
                + _resolved(spec))
    digest = hashlib.sha1(text.encode()).hexdigest()[:10]
    return f"{spec.key()}-{scenario}-{digest}"


def _resolved(spec: FlightSpec) -> str:
    """The flight's parameters that differ from their defaults, sorted, as text."""
    return repr(sorted((name, float(v)) for name, v in dict(spec.param_set()).items()
                       if float(v) != BY_NAME[name].default))


def _repr(spec: FlightSpec) -> str:
    """The repr of a spec, without the preview field when it is off (the key of a flight
    of before issue 23 added it is kept)."""
    text, tail = repr(spec), ", preview=None)"
    if spec.preview is None:
        assert text.endswith(tail)
        return text[:-len(tail)] + ")"
    return text


def _repr_without_faults(spec: FlightSpec) -> str:
    """The repr of a spec without faults as it was before issue 24 added the field."""
    text, tail = _repr(spec), ", faults=())"
    assert text.endswith(tail)
    return text[:-len(tail)] + ")"


def mode_params(mode: str) -> tuple[tuple[str, float], ...]:
    """The parameter override of height mode ``mode`` (none for follow: a follow flight is
    the same FlightSpec, and key, as before modes existed)."""
    index = HEIGHT_MODES.index(mode)
    return (("HGT_MODE", float(index)),) if index else ()


def height_mode(spec: FlightSpec) -> str:
    """The height mode ``spec`` flies (its HGT_MODE override, else follow)."""
    return HEIGHT_MODES[int(dict(spec.params).get("HGT_MODE", 0.0))]


def flights(spec: CampaignSpec) -> list[CampaignFlight]:
    """Every flight of ``spec``; seeds outermost so that a partial campaign covers every cell."""
    out = []
    for seed in spec.seeds:
        for sc in spec.scenarios:
            for preset, encounter in spec.conditions:
                for level in spec.sea_levels:
                    for controller in spec.controllers:
                        for mode in spec.height_modes:
                            fs = FlightSpec(controller=controller, sea_level=level,
                                            preset=preset, encounter=encounter, seed=seed,
                                            scenario=sc.profile,
                                            cruise_speed_m_s=sc.cruise_speed_m_s,
                                            physics_rate_hz=sc.physics_rate_hz,
                                            sensor_rate_hz=sc.sensor_rate_hz,
                                            params=mode_params(mode) + sc.params)
                            fs = sc.plant.apply(fs)
                            out.append(CampaignFlight(flight_key(fs, sc.name), sc.name, fs))
    return out


_SCENARIO_FIELDS = {f.name for f in fields(PaperScenario)}
_FLIGHT_FIELDS = {"cruise_speed_m_s", "physics_rate_hz", "sensor_rate_hz"}
_PLANT_FIELDS = {f.name for f in fields(PlantOptions)}
_GRID_FIELDS = {"controllers", "sea_states", "presets", "encounters", "conditions", "seeds",
                "height_modes"}


def _seeds(value: Any) -> tuple[int, ...]:
    """An int N means seeds 0..N-1; a list means those seeds (integers >= 0)."""
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise ValueError(f"seeds must be >= 1, got {value}")
        return tuple(range(value))
    seeds = tuple(value)
    bad = [s for s in seeds if isinstance(s, bool) or not isinstance(s, int) or s < 0]
    if bad:
        raise ValueError(f"seeds must be integers >= 0, got {bad[0]!r} in {list(seeds)}")
    return seeds


def _scenario(table: Mapping[str, Any], default_name: str, plant: PlantOptions) -> Scenario:
    known = _SCENARIO_FIELDS | _FLIGHT_FIELDS | _PLANT_FIELDS | {"name", "params"}
    unknown = set(table) - known
    if unknown:
        raise ValueError(f"unknown scenario keys {sorted(unknown)}; known: {sorted(known)}")
    profile = PaperScenario(**{k: float(v) for k, v in table.items() if k in _SCENARIO_FIELDS})
    flight = {k: float(v) for k, v in table.items() if k in _FLIGHT_FIELDS}
    return Scenario(name=str(table.get("name", default_name)), profile=profile,
                    plant=plant_options(table, plant), params=_params(table.get("params", {})),
                    **flight)


def _params(table: Any) -> tuple[tuple[str, float], ...]:
    """A scenario's ``params`` table, checked as the autopilot checks them (ValueError)."""
    if not isinstance(table, Mapping):
        raise ValueError(f"params must be a table of NAME = value, got {table!r}")
    bad = [v for v in table.values() if isinstance(v, bool) or not isinstance(v, int | float)]
    if bad:
        raise ValueError(f"params: {bad[0]!r} is not a number")
    out = tuple((str(k), float(v)) for k, v in table.items())
    ParamSet(dict(out))  # ranges and names (ParamError is a ValueError)
    return out


def spec_from_mapping(doc: Mapping[str, Any]) -> CampaignSpec:
    """A campaign spec from a parsed TOML document (see docs/campaign.md for the format).

    ``[grid]``: controllers, sea_states, seeds (N or a list), height_modes (default
    ["follow"]), and either presets x encounters
    (every combination) or conditions = [{preset=..., encounter=...}, ...]. ``[[scenario]]``
    (zero or more): name, PaperScenario's fields (duration_s, initial_h_m, final_h_m,
    cruise_s, descent_s), cruise_speed_m_s, physics_rate_hz, sensor_rate_hz and the plant
    keys. ``[plant]``: the plant keys (:class:`PlantOptions`' fields) for every scenario; a
    scenario's own plant keys override them.
    """
    unknown = set(doc) - {"grid", "scenario", "plant"}
    if unknown:
        raise ValueError(f"unknown top-level keys {sorted(unknown)}; known: grid, plant, "
                         "scenario")
    plant_table = dict(doc.get("plant", {}))
    bad_plant = set(plant_table) - _PLANT_FIELDS
    if bad_plant:
        raise ValueError(f"unknown [plant] keys {sorted(bad_plant)}; known: "
                         f"{sorted(_PLANT_FIELDS)}")
    plant = plant_options(plant_table)
    grid = dict(doc.get("grid", {}))
    bad = set(grid) - _GRID_FIELDS
    if bad:
        raise ValueError(f"unknown [grid] keys {sorted(bad)}; known: {sorted(_GRID_FIELDS)}")
    kw: dict[str, Any] = {}
    if "controllers" in grid:
        kw["controllers"] = tuple(str(c) for c in grid["controllers"])
    if "sea_states" in grid:
        kw["sea_levels"] = tuple(grid["sea_states"])
    if "seeds" in grid:
        kw["seeds"] = _seeds(grid["seeds"])
    if "height_modes" in grid:
        kw["height_modes"] = tuple(str(m) for m in grid["height_modes"])
    if "conditions" in grid:
        if "presets" in grid or "encounters" in grid:
            raise ValueError("give either conditions or presets/encounters, not both")
        kw["conditions"] = tuple((c["preset"], c["encounter"]) for c in grid["conditions"])
    elif "presets" in grid or "encounters" in grid:
        kw["conditions"] = tuple((p, e) for p in grid.get("presets", ["paper"])
                                 for e in grid.get("encounters", ["fixed"]))
    scen = doc.get("scenario", [])
    if isinstance(scen, Mapping):
        scen = [scen]
    if not scen:
        scen = [{}]
    kw["scenarios"] = tuple(_scenario(t, "paper" if i == 0 else f"scenario{i}", plant)
                            for i, t in enumerate(scen))
    return CampaignSpec(**kw)


def spec_to_toml(spec: CampaignSpec) -> str:
    """The TOML text of ``spec`` (read back by :func:`spec_from_mapping`), by ``tomli_w``."""
    doc: dict[str, Any] = {"grid": {
        "controllers": list(spec.controllers), "sea_states": list(spec.sea_levels),
        "seeds": list(spec.seeds), "height_modes": list(spec.height_modes),
        "conditions": [{"preset": p, "encounter": e} for p, e in spec.conditions]}}
    doc["scenario"] = [
        {"name": sc.name} | {f.name: getattr(sc.profile, f.name) for f in fields(PaperScenario)}
        | {k: getattr(sc, k) for k in sorted(_FLIGHT_FIELDS)}
        | {f.name: getattr(sc.plant, f.name) for f in fields(PlantOptions)
           if getattr(sc.plant, f.name) not in (None, ())}
        | ({"params": dict(sc.params)} if sc.params else {}) for sc in spec.scenarios]
    return tomli_w.dumps(doc)
