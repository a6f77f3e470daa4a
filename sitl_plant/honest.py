"""The honest plant's settings (issue 21, ../shared/spec/honest-plant.md): what the plant
adds to the controller's own model, one frozen record per flight, and the flags that set it
on every command line that flies (``sitl-plant``, ``gcs fly``, ``gcs sim``; campaign keys).

- wind over the sea: the mean wind at 19.5 m (from the sea state, Bales 1983, or given),
  a log profile with Charnock roughness, blowing the way the waves travel;
- turbulence: Dryden or von Karman, MIL-F-8785C / MIL-HDBK-1797 low altitude;
- the elevator servo (second order, rate and position limits) and the engine's thrust lag
  and limit;
- dispersions: the plant's aerodynamics, mass, inertia and thrust efficiency drawn per flight;
- short-crested seas (cos-2s spreading) met at any heading.

:class:`HonestPlant` with its defaults is the plant as it was before issue 21 (the
controller's own model): the paper preset always flies it, and ``--ideal-plant`` gives it
to the realistic preset too (its flights before issue 21, bit for bit). The realistic
preset's defaults (:func:`preset_honest`) turn every piece on; each default's source is in
docs/paper-notes.md ("The honest plant").
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, fields, replace
from typing import Any, Literal

Turbulence = Literal["none", "dryden", "vonkarman"]
TURBULENCE_MODELS: tuple[Turbulence, ...] = ("none", "dryden", "vonkarman")

KNOT_M_S = 1852.0 / 3600.0

BALES_WIND_KT: dict[int, float] = {1: 3.0, 2: 8.5, 3: 13.5, 4: 19.0, 5: 24.5, 6: 37.5,
                                   7: 51.5, 8: 59.5}
"""Mean wind speed at 19.5 m (kt) of each sea state: Bales (1983), "Designing ships to the
natural environment", North Atlantic (as tabulated with the heights and periods of the
realistic preset, sitl_plant.waves.REALISTIC_HS_TP: Fossen 2011, Table 8.3). The middle of
each range: 0-6, 7-10, 11-16, 17-21, 22-27, 28-47, 48-55, 56-63 kt."""

SERVO_RATE_DEG_S = 429.0
"""Realistic preset: the elevator servo's rate limit, 0.14 s per 60 deg (ArduPilot SITL's
SIM_SERVO_SPEED default, a standard digital servo at 6 V)."""
SERVO_WN_RAD_S = 20.0
"""Realistic preset: the servo's natural frequency (a DS8417-class servo, about 20 rad/s;
bolderflight's small-quadplane model has 14.6 rad/s)."""
SERVO_ZETA = 0.7
"""Realistic preset: the servo's damping ratio (MathWorks' second-order actuator example)."""
THRUST_TAU_S = 0.5
"""Realistic preset: the engine's first-order thrust lag (s): a small piston engine and its
fixed-pitch propeller, between an electric motor's tenths of a second and a gas turbine's
seconds (spec section 4); no measured figure for a 26 cc engine was found: the robustness
study sweeps it."""
THRUST_MAX_N = 26.0
"""Realistic preset: the thrust limit (N) of a 1 kW engine at the 25 m/s cruise, eta P / V
with a fixed-pitch propeller's eta = 0.65 (calc): the Aerosonde Mk 2 (13-14 kg, 26 cc,
1 kW; Aerosonde's specification as quoted by T. Worthington, 1999), the paper's 13 kg class.
Twice the 12.7 N of level flight; the paper's 800 N is ~6 g."""
DISPERSION = 0.10
"""Realistic preset: the aerodynamic coefficients' 1-sigma dispersion (NASA's DAVE-ML
discussion +-10 % on CL; 10 % 1-sigma in rocket dispersion practice)."""
WAVE_SPREAD_S = 10.0
"""Realistic preset: the cos-2s spreading exponent s of a wind sea (Goda 2000, s_max = 10
for wind waves)."""


@dataclass(frozen=True)
class HonestPlant:
    """What the plant adds to the controller's own model (SI; see module doc). The defaults
    add nothing: the plant before issue 21."""

    wind_u19_5_m_s: float = 0.0
    """Mean wind at 19.5 m above the sea (m/s); 0: no wind (a swell). It blows the way the
    waves travel."""
    turbulence: Turbulence = "none"
    servo_rate_deg_s: float = 0.0
    """The elevator's rate limit; 0: an ideal elevator (the command is applied at once)."""
    servo_wn_rad_s: float = SERVO_WN_RAD_S
    servo_zeta: float = SERVO_ZETA
    thrust_tau_s: float = 0.0
    """The engine's first-order lag; 0: thrust applied at once."""
    thrust_max_n: float | None = None
    """The thrust limit; None: the airframe's (the paper's 800 N)."""
    dispersion: float = 0.0
    """1-sigma of the aerodynamic coefficients' draw (x (1 + sigma N(0, 1))); mass, inertia
    and thrust efficiency are drawn with fixed fractions of it (sitl_plant.dispersion)."""
    wave_spread_s: float = 0.0
    """cos-2s spreading exponent s; 0: long-crested."""
    heading_deg: float | None = None
    """Angle between the course and the waves' (and wind's) direction of travel: 180 head,
    90 beam, 0 following; None: the encounter's (180 for head and fixed, 0 following)."""

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "turbulence" or v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ValueError(f"{f.name} must be a finite number, got {v!r}")
        if self.turbulence not in TURBULENCE_MODELS:
            raise ValueError(f"turbulence must be one of {', '.join(TURBULENCE_MODELS)}, got "
                             f"{self.turbulence!r}")
        for name in ("wind_u19_5_m_s", "servo_rate_deg_s", "thrust_tau_s", "dispersion",
                     "wave_spread_s"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if self.servo_rate_deg_s > 0.0 and not (self.servo_wn_rad_s > 0.0
                                                and self.servo_zeta > 0.0):
            raise ValueError("the servo needs servo_wn_rad_s > 0 and servo_zeta > 0, got "
                             f"{self.servo_wn_rad_s!r}, {self.servo_zeta!r}")
        if self.thrust_max_n is not None and not self.thrust_max_n > 0.0:
            raise ValueError(f"thrust_max_n must be > 0, got {self.thrust_max_n!r}")
        if self.dispersion > 0.3:
            raise ValueError(f"dispersion must be <= 0.3 (a 3-sigma draw would flip a "
                             f"coefficient's sign), got {self.dispersion!r}")
        if self.heading_deg is not None and not -360.0 <= self.heading_deg <= 360.0:
            raise ValueError(f"heading_deg must be in [-360, 360], got {self.heading_deg!r}")
        if self.turbulence != "none" and self.wind_u19_5_m_s == 0.0:
            raise ValueError("turbulence needs a wind (its intensities scale with the wind "
                             "at 6.1 m): set --wind-mps > 0 or --turbulence none")

    @property
    def ideal(self) -> bool:
        """Nothing added: the controller's own model (the plant before issue 21)."""
        return self == HonestPlant(servo_wn_rad_s=self.servo_wn_rad_s,
                                   servo_zeta=self.servo_zeta)


def resolve_encounter(args: argparse.Namespace) -> None:
    """A command line's encounter when ``--encounter`` was not given (``args.encounter``
    None): ``head`` (flying through the wave field) if ``--heading-deg`` was, since a heading
    means nothing at the fixed point; else ``fixed`` (the paper's)."""
    if getattr(args, "encounter", "fixed") is None:
        heading = getattr(args, "heading_deg", None)
        args.encounter = "fixed" if heading is None else "head"


def heading_for(encounter: str, heading_deg: float | None) -> float:
    """The angle between course and waves (deg): the given one, or the encounter's (0 for
    following seas, 180 for head seas and the fixed point)."""
    if heading_deg is not None:
        return heading_deg
    return 0.0 if encounter == "following" else 180.0


def bales_wind_m_s(sea_level: int) -> float:
    """The mean wind at 19.5 m of a sea state (m/s), :data:`BALES_WIND_KT`."""
    return BALES_WIND_KT[sea_level] * KNOT_M_S


def preset_honest(preset: str, sea_level: int) -> HonestPlant:
    """A preset's honest plant: nothing for the paper; everything for realistic (the wind of
    the sea state with Dryden turbulence, the servo and engine, 10 % dispersion, a spread
    sea)."""
    if preset == "paper":
        return HonestPlant()
    if preset != "realistic":
        raise ValueError(f"unknown preset {preset!r}")
    return HonestPlant(wind_u19_5_m_s=bales_wind_m_s(sea_level), turbulence="dryden",
                       servo_rate_deg_s=SERVO_RATE_DEG_S, thrust_tau_s=THRUST_TAU_S,
                       thrust_max_n=THRUST_MAX_N, dispersion=DISPERSION,
                       wave_spread_s=WAVE_SPREAD_S)


# --- the command-line flags ----------------------------------------------------------------
_FLAGS: tuple[tuple[str, str, type, str, str], ...] = (
    # flag, field, type, metavar, help
    ("--wind-mps", "wind_u19_5_m_s", float, "U",
     "mean wind at 19.5 m, blowing the way the waves travel (m/s; 0 = a swell with no wind; "
     "default: the preset's: 0 for paper, the sea state's for realistic, Bales 1983)"),
    ("--turbulence", "turbulence", str, "MODEL",
     "none, dryden or vonkarman: low-altitude turbulence of the wind (MIL-F-8785C / "
     "MIL-HDBK-1797; default: none for paper, dryden for realistic)"),
    ("--servo-rate-deg-s", "servo_rate_deg_s", float, "DEG/S",
     f"elevator servo rate limit (0 = ideal elevator; default: 0 for paper, "
     f"{SERVO_RATE_DEG_S:g} for realistic)"),
    ("--servo-wn-rad-s", "servo_wn_rad_s", float, "RAD/S",
     f"elevator servo natural frequency (default {SERVO_WN_RAD_S:g})"),
    ("--servo-zeta", "servo_zeta", float, "Z", f"elevator servo damping (default "
                                               f"{SERVO_ZETA:g})"),
    ("--thrust-tau-s", "thrust_tau_s", float, "S",
     f"engine thrust lag, first order (0 = none; default: 0 for paper, {THRUST_TAU_S:g} for "
     "realistic)"),
    ("--thrust-max-n", "thrust_max_n", float, "N",
     f"thrust limit (default: the airframe's 800 N for paper, {THRUST_MAX_N:g} for "
     "realistic)"),
    ("--dispersion", "dispersion", float, "SIGMA",
     "1-sigma dispersion of the plant's aerodynamic coefficients (mass, inertia, thrust "
     "efficiency with it); the controller keeps the nominal model (default: 0 for paper, "
     f"{DISPERSION:g} for realistic)"),
    ("--wave-spread", "wave_spread_s", float, "S",
     f"cos-2s directional spreading exponent of the sea (0 = long-crested; default: 0 for "
     f"paper, {WAVE_SPREAD_S:g} for realistic)"),
    ("--heading-deg", "heading_deg", float, "MU",
     "angle between the course and the waves' travel: 180 head, 135 bow, 90 beam, "
     "45 quartering, 0 following (default: the encounter's)"),
)


def add_honest_options(p: argparse.ArgumentParser) -> None:
    """Add the honest plant's flags to ``p`` (each defaults to the preset's)."""
    g = p.add_argument_group(
        "honest plant", "wind, turbulence, actuators, dispersions and spread seas (default: "
        "the preset's; the paper preset has none of them)")
    for flag, dest, typ, metavar, text in _FLAGS:
        if dest == "turbulence":
            g.add_argument(flag, dest=dest, default=None, choices=TURBULENCE_MODELS,
                           help=text)
        else:
            g.add_argument(flag, dest=dest, type=typ, default=None, metavar=metavar,
                           help=text)
    g.add_argument("--ideal-plant", action="store_true",
                   help="none of it, whatever the preset: the controller's own model, as "
                        "every flight before issue 21 (realistic flights of before, bit for "
                        "bit)")


Overrides = tuple[tuple[str, float | str], ...]
"""Fields of :class:`HonestPlant` given over a preset's (a flag's or a campaign key's)."""


def honest_overrides(args: argparse.Namespace) -> Overrides:
    """The honest plant's flags given on a command line, as (field, value) pairs."""
    given = [(dest, getattr(args, dest)) for _, dest, *_ in _FLAGS
             if getattr(args, dest, None) is not None]
    return tuple(given)


def resolve_honest(preset: str, sea_level: int, overrides: Overrides = (),
                   ideal: bool = False) -> HonestPlant:
    """The preset's honest plant (or none, ``ideal``) with ``overrides`` over it; a wind of 0
    given without a turbulence model turns the turbulence off too. ValueError names the
    problem."""
    base = HonestPlant() if ideal else preset_honest(preset, sea_level)
    given: dict[str, Any] = dict(overrides)
    unknown = set(given) - {f.name for f in fields(HonestPlant)}
    if unknown:
        raise ValueError(f"honest plant: unknown setting(s) {', '.join(sorted(unknown))}")
    if given.get("wind_u19_5_m_s") == 0.0 and "turbulence" not in given:
        given["turbulence"] = "none"  # no wind, no turbulence
    try:
        return replace(base, **given)
    except (TypeError, ValueError) as e:
        raise ValueError(f"honest plant: {e}") from None


def honest_settings(args: argparse.Namespace, preset: str, sea_level: int) -> HonestPlant:
    """The honest plant a command line's flags ask for (:func:`resolve_honest`)."""
    return resolve_honest(preset, sea_level, honest_overrides(args),
                          bool(getattr(args, "ideal_plant", False)))


def controller_params(hp: HonestPlant) -> dict[str, float]:
    """What the autopilot is told of the honest plant: its engine's thrust limit (THR_MAX),
    as an aircraft's autopilot knows its engine; nothing of the wind, the lags or the
    dispersion."""
    return {} if hp.thrust_max_n is None else {"THR_MAX": hp.thrust_max_n}


def honest_argv(args: argparse.Namespace) -> list[str]:
    """The same flags, for a child ``sitl-plant`` (only those given)."""
    out: list[str] = []
    for flag, dest, *_ in _FLAGS:
        v = getattr(args, dest, None)
        if v is not None:
            out += [flag, v if isinstance(v, str) else repr(v)]
    if getattr(args, "ideal_plant", False):
        out.append("--ideal-plant")
    return out
