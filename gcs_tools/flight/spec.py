"""What to fly: :class:`FlightSpec` (controller, sea, seed, scenario, rates, overrides)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

from autopilot.params import ParamSet, for_paper
from autopilot.reference import PaperScenario
from gcs_tools.flight.honest_gains import honest_params
from sitl_plant.altimeter import AltimeterParams
from sitl_plant.faults import Fault, fault_settings
from sitl_plant.footprint import preset_beam_deg
from sitl_plant.honest import (
    HonestPlant,
    Overrides,
    honest_overrides,
    resolve_honest,
)
from sitl_plant.ins import InsParams
from sitl_plant.plant import PlantConfig
from sitl_plant.preview import PreviewParams, preview_settings
from sitl_plant.sensor_options import SensorSettings
from sitl_plant.waves import Encounter, Preset, sea_state


@dataclass(frozen=True)
class FlightSpec:
    """What to fly: controller, sea, seed, scenario, rates, parameter overrides."""

    controller: str = "ndoab"
    sea_level: int = 7
    preset: Preset = "paper"
    encounter: Encounter = "fixed"
    seed: int = 0
    scenario: PaperScenario = field(default_factory=PaperScenario)
    sensor_rate_hz: float = 100.0
    physics_rate_hz: float = 100.0
    cruise_speed_m_s: float = 25.0
    altimeter: AltimeterParams = field(default_factory=AltimeterParams)
    params: tuple[tuple[str, float], ...] = ()
    n_wave_components: int = 128
    wave_cutoff_fp: float = 8.0
    radar_beam_deg: float | None = None
    """The radar's full beamwidth; None: the preset's (0 = point for "paper", 40 deg for
    "realistic"). It replaces ``altimeter.beam_rad``."""
    ins: InsParams = field(default_factory=InsParams)
    honest: Overrides = ()
    """The honest plant's settings given over the preset's (sitl_plant.honest: wind,
    turbulence, servo, engine, dispersion, spread and heading), as (field, value) pairs."""
    ideal_plant: bool = False
    """None of the honest plant whatever the preset (the controller's own model)."""
    faults: tuple[Fault, ...] = ()
    """Faults injected into the plant (sitl_plant.faults); random onsets are drawn in the
    scenario's hold phase."""
    preview: PreviewParams | None = None
    """The forward-looking surface sensor (sitl_plant.preview; None: off)."""

    def honest_plant(self) -> HonestPlant:
        """The honest plant this flight's plant flies (the preset's with ``honest`` over it)."""
        return resolve_honest(self.preset, self.sea_level, self.honest, self.ideal_plant)

    @property
    def beam_deg(self) -> float:
        """The beamwidth this flight's radar has (deg)."""
        return preset_beam_deg(self.preset) if self.radar_beam_deg is None else (
            self.radar_beam_deg)

    def plant_config(self) -> PlantConfig:
        return PlantConfig(
            sea=sea_state(self.sea_level, self.preset), encounter=self.encounter, seed=self.seed,
            altimeter=replace(self.altimeter, beam_rad=math.radians(self.beam_deg)),
            cruise_speed_m_s=self.cruise_speed_m_s,
            initial_height_m=self.scenario.initial_h_m, sensor_rate_hz=self.sensor_rate_hz,
            physics_rate_hz=self.physics_rate_hz, n_wave_components=self.n_wave_components,
            wave_cutoff_fp=self.wave_cutoff_fp, ins=self.ins, honest=self.honest_plant(),
            hold_height_m=self.scenario.final_h_m, faults=self.faults,
            hold_from_s=self.scenario.descent_end_s, duration_s=self.scenario.duration_s,
            preview=self.preview)

    def param_set(self) -> ParamSet:
        overrides = for_paper(self.controller, self.sea_level)
        overrides["CRUISE_SPD"] = self.cruise_speed_m_s
        overrides.update(honest_params(self.controller, self.honest_plant()))
        overrides.update(dict(self.params))
        return ParamSet(overrides)

    def key(self) -> str:
        return (f"{self.controller}-L{self.sea_level}-{self.preset}-{self.encounter}"
                f"-s{self.seed}")

    def with_sensors(self, sensors: SensorSettings) -> FlightSpec:
        """This flight with the radar, INS and sea-resolution settings of the command-line
        flags (``sitl_plant.sensor_options``)."""
        return replace(self, altimeter=sensors.altimeter, radar_beam_deg=sensors.beam_deg,
                       ins=sensors.ins, wave_cutoff_fp=sensors.wave_cutoff_fp,
                       n_wave_components=sensors.n_wave_components)

    def with_honest(self, args: Any) -> FlightSpec:
        """This flight with the honest plant's command-line flags (sitl_plant.honest); checks
        them (ValueError)."""
        spec = replace(self, honest=honest_overrides(args),
                       ideal_plant=bool(getattr(args, "ideal_plant", False)))
        spec.honest_plant()
        return spec

    def with_faults(self, args: Any) -> FlightSpec:
        """This flight with the ``--fault`` flags (sitl_plant.faults); checks them
        (ValueError in one line)."""
        return replace(self, faults=fault_settings(args))

    def with_preview(self, args: Any) -> FlightSpec:
        """This flight with the ``--preview`` flags (sitl_plant.preview); checks them."""
        return replace(self, preview=preview_settings(args))

    def with_(self, **changes: Any) -> FlightSpec:
        return replace(self, **changes)
