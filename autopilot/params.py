"""The one parameter table: every tunable of the autopilot (unit, range, default, meaning).

The MAVLink PARAM list, TOML config, CLI overrides and docs are all made from ``TABLE``.
Names are MAVLink param ids (<= 16 characters).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from types import MappingProxyType

from autopilot.laws import LAWS, law_params
from autopilot.laws.base import FAILSAFE_PARAMS, LIMIT_PARAMS, SHARED_PARAMS
from autopilot.paramdef import Param

PAPER_CONTROLLERS: tuple[str, ...] = tuple(n for n, c in LAWS.items() if c.in_paper)
"""The paper's seven laws, in CTRL_TYPE order (the rest are beyond the paper)."""

HEIGHT_MODES: tuple[str, ...] = ("follow", "mean", "clearance")
"""What the height loop holds (HGT_MODE is the index; realistic-sea-skimming section 5):
above the local surface (the paper's objective), above the estimated mean surface, or above
the mean surface at max(h_cmd, H_MIN + HGT_CLR_K Hs_est)."""

CONTROLLERS: tuple[str, ...] = tuple(LAWS)
"""Controller names (the registered laws, autopilot/laws/); CTRL_TYPE is the index into this
tuple."""

_P = Param
TABLE: tuple[Param, ...] = (
    _P("CTRL_TYPE", "", 0, len(CONTROLLERS) - 1, 0,
       "Controller: " + ", ".join(f"{i}={n}" for i, n in enumerate(CONTROLLERS)), integer=True),
    *SHARED_PARAMS,  # backstepping, pitch law, NDO (autopilot/laws/base.py)
    *law_params(),  # each law's own rows, declared on its class
    *LIMIT_PARAMS,  # operating point, limits, guard (autopilot/laws/base.py)
    # The vehicle's height commands (autopilot/vehicle.py).
    _P("ALT_FLOOR", "m", 1.0, 500, 3.0, "Lowest commandable height above the surface"),
    _P("ALT_CEIL", "m", 2.0, 1000, 150.0, "Highest commandable height above the surface"),
    _P("ALT_RATE_MAX", "m/s", 0.1, 20, 1.0,
       "Mean climb/descent rate of a commanded height change (sets its duration)"),
    _P("H_MIN", "m", 0.0, 100, 5.0,
       "Lowest acceptable true height above the local surface (the clearance metrics)"),
    # Height modes and the sea estimator (autopilot/sea_estimator.py, autopilot/control.py).
    _P("HGT_MODE", "", 0, len(HEIGHT_MODES) - 1, 0,
       "Height mode: " + ", ".join(f"{i}={n}" for i, n in enumerate(HEIGHT_MODES)),
       integer=True),
    # 1.25: the smallest of 0.5/0.75/1/1.25 that kept min clearance >= H_MIN on seeds
    # 1000-1007 (not the study's), the floor binding (docs/paper-notes.md section 29)
    _P("HGT_CLR_K", "", 0.0, 20.0, 1.25,
       "Clearance mode: h_d = max(h_cmd, H_MIN + HGT_CLR_K Hs_est), above the mean surface "
       "(chosen on seeds 1000-1007, paper-notes section 29)"),
    _P("HGT_FOLLOW_K", "", 0.0, 1.0, 1.0,
       "Follow mode: the fraction of the wave followed (1 the local surface, 0 the mean)"),
    _P("HGT_MEAN_TAU", "s", 1.0, 1000.0, 30.0, "Sea estimator: mean-surface window"),
    _P("HGT_VAR_TAU", "s", 1.0, 1000.0, 120.0, "Sea estimator: variance (Hs) window"),
    *FAILSAFE_PARAMS,  # the radar failsafe (autopilot/laws/_failsafe.py)
)
"""The one table: the controller's rows are declared with the code that reads them and
collected here (docs/parameters.md is generated from this tuple)."""
BY_NAME: Mapping[str, Param] = MappingProxyType({p.name: p for p in TABLE})

# Table 4: the quasi-adaptive gains the paper uses at each sea level.
PAPER_NDO_GAINS: Mapping[int, tuple[float, float]] = MappingProxyType(
    {7: (0.3, 0.05), 5: (0.5, 0.03), 4: (0.5, 0.03)})


class ParamError(ValueError):
    """A refused parameter set: unknown name, non-finite, out of range, not an integer."""


def check(name: str, value: float) -> float:
    """Validate one value against the table; returns it (as float) or raises ParamError."""
    p = BY_NAME.get(name)
    if p is None:
        raise ParamError(f"unknown parameter {name!r}")
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParamError(f"{name}: value {value!r} is not a finite number")
    if not p.min <= value <= p.max:
        raise ParamError(f"{name}={value:g} outside [{p.min:g}, {p.max:g}] {p.unit}".rstrip())
    if p.integer and float(value) != int(value):
        raise ParamError(f"{name} must be an integer, got {value!r}")
    return float(value)


class ParamSet(Mapping[str, float]):
    """A validated set of values for every entry of TABLE (mutable through ``set``)."""

    def __init__(self, overrides: Mapping[str, float] | None = None) -> None:
        self._values = {p.name: float(p.default) for p in TABLE}
        self.version = 0
        for k, v in (overrides or {}).items():
            self.set(k, v)

    def set(self, name: str, value: float) -> float:
        """Validate and store; raises ParamError and leaves the set unchanged if refused."""
        checked = check(name, value)
        trial = dict(self._values)
        trial[name] = checked
        _check_consistency(trial)
        self._values = trial
        self.version += 1
        return checked

    def __getitem__(self, name: str) -> float:
        return self._values[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    @property
    def controller(self) -> str:
        return CONTROLLERS[int(self._values["CTRL_TYPE"])]


def _check_consistency(v: Mapping[str, float]) -> None:
    if v["THR_MIN"] >= v["THR_MAX"]:
        raise ParamError(f"THR_MIN ({v['THR_MIN']:g}) must be below THR_MAX ({v['THR_MAX']:g})")
    if v["ALT_FLOOR"] >= v["ALT_CEIL"]:
        raise ParamError(f"ALT_FLOOR ({v['ALT_FLOOR']:g}) must be below ALT_CEIL "
                         f"({v['ALT_CEIL']:g})")


def for_paper(controller: str, sea_level: int | None = None) -> dict[str, float]:
    """Overrides that select a controller and, for a sea level, Table 4's Kh / Khd.

    Table 4 gives levels 7 (used for 6-8 too) and 5 / 4 (used for 1-5).
    """
    if controller not in CONTROLLERS:
        raise ParamError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
    out: dict[str, float] = {"CTRL_TYPE": float(CONTROLLERS.index(controller))}
    if sea_level is not None:
        kh, khd = PAPER_NDO_GAINS[7 if sea_level >= 6 else 5]
        out["NDO_KH"], out["NDO_KHD"] = kh, khd
    return out


def markdown_table() -> str:
    """The table as markdown for docs/parameters.md."""
    rows = ["| name | unit | min | max | default | description |", "|---|---|---|---|---|---|"]
    rows += [f"| `{p.name}` | {p.unit} | {p.min:g} | {p.max:g} | {p.default:g} | "
             f"{p.description} |" for p in TABLE]
    return "\n".join(rows) + "\n"
