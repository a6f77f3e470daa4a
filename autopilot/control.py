"""The controller facade: the law selected by ``CTRL_TYPE``, fed the held radar values.

The laws are plug-ins (``autopilot/laws/``, one module per law or family, registered by
name); this facade is what the vehicle and the in-process runner call. Each step it takes
the parameter values when one has changed (re-trimming when CRUISE_SPD changes, switching
law when CTRL_TYPE changes), applies the one radar validity rule and hold
(``autopilot.laws._core.control_step``), and returns the selected law's
``(Command, Debug)``. The paper's laws (all height-through-thrust, pitch by Eq. 13):

- ``ndoab``: backstepping thrust (Eq. 21) with the NDO of Eq. 15 and quasi-adaptive L (Eq. 20)
- ``ldo``:   the same with a constant observer gain L = L0 (paper Fig. 10)
- ``bs``:    backstepping without any disturbance estimate (Eq. 12 with d = 0)
- ``smc``:   sliding-mode thrust law using the NDO estimate
- ``ndi``:   nonlinear dynamic inversion with linear desired dynamics, no estimate
- ``eso``:   backstepping thrust with an extended-state-observer estimate
  (x1hat_dot = x2hat + beta1 |e|^0.5 sgn(e), paper Sec. 6)
- ``pid``:   PID on height error around the trim thrust, scaled by m / sin(theta_trim)

Beyond the paper, height through attitude and speed through thrust (``autopilot/laws/
_attitude.py``, docs/paper-notes.md section 28): ``ndoab-lift``, ``bs-lift``, ``tecs``,
``pid-lift``; and any law an installed package registers (docs/adding-a-law.md).

The per-step maths is compiled (``autopilot/laws/_core.py``: the radar rule, the height
modes, the sea estimator, the dispatch; each law's step in its module); this facade packs
the parameters into the core's configuration record when one changes and turns its output
record into ``(Command, Debug)``. :meth:`Controller.core` hands the very same record to a
compiled runner that calls ``_core.control_step`` itself.

Pure computation on floats: parameters come from :class:`autopilot.params.ParamSet`; an
accepted change takes effect at the next step.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.laws import LAWS, _core, layout
from autopilot.laws.base import (
    Command,
    Debug,
    Law,
    RadarCounts,
    SensorLike,
    Sensors,
    backstepping_u,
    ndo_gain,
    ndo_z_rate,
)
from autopilot.params import ParamSet
from autopilot.reference import RefPoint
from seaskim.airframe import AirframeParams, trim_level

__all__ = ["Command", "Controller", "Debug", "SensorLike", "Sensors", "backstepping_u",
           "ndo_gain", "ndo_z_rate"]

_control_step = _core.control_step
_NAN = math.nan
_new = tuple.__new__


class Controller:
    """Height/pitch controller for the longitudinal model (see module doc).

    ``model`` is the autopilot's own knowledge of the airframe (by default Table 2; it may
    differ from the simulated aircraft for robustness studies).
    """

    def __init__(self, params: ParamSet, model: AirframeParams | None = None) -> None:
        self.params = params
        self.model = model or AirframeParams()
        self._core = _core.new_core()
        self._inp = self._core["inp"]
        self.radar = RadarCounts(self._core["s"])
        self._trim_key: float | None = None
        self._params_version = -1
        self._trim()  # solve it now (scipy import and all), not in the first control step
        self._configure()

    @property
    def law(self) -> type[Law]:
        """The law flying now."""
        if self._params_version != self.params.version:
            self._configure()
        return self._law

    @property
    def debug_fields(self) -> tuple[str, ...]:
        """Names of the values in ``Debug.extra`` for the law flying now."""
        return self.law.debug_fields

    def core(self) -> np.ndarray:
        """The compiled core's record (a one-element ``_core.CORE`` array, for
        ``_core.control_step``), configured for the current parameters: the record
        :meth:`update` itself uses (a runner that steps it must call :meth:`core` again
        after a parameter change)."""
        if self._params_version != self.params.version:
            self._configure()
        return self._core

    def reset(self) -> None:
        """Forget all internal state (observers, integrators, last valid radar sample)."""
        _core.control_reset(self._core)

    def _trim(self) -> tuple[float, float]:
        v0 = self.params["CRUISE_SPD"]  # trim is solved again only when V0 changes
        if self._trim_key != v0:
            trim = trim_level(self.model, v0)
            self._theta_d, self._thrust_trim = trim.theta_rad, trim.thrust_n
            self._trim_key = v0
        return self._theta_d, self._thrust_trim

    def _configure(self) -> None:
        """Take the current parameter values (a parameter changed): re-pack the configuration
        record (``_core.SHARED_CONFIG`` and every law's gains), then the entry rules."""
        p = dict(self.params)
        theta_d, thrust_trim = self._trim()
        law = LAWS[self.params.controller]
        m = self.model
        c = self._core["c"]
        for name, value in (
                ("law", law.number), ("mode", int(p["HGT_MODE"])), ("theta_d_rad", theta_d),
                ("thrust_trim_n", thrust_trim), ("thr_min_n", p["THR_MIN"]),
                ("thr_max_n", p["THR_MAX"]), ("elev_max_rad", math.radians(p["ELEV_MAX"])),
                ("sin_min", math.sin(math.radians(p["PITCH_MIN_DEG"]))),
                ("v0_m_s", p["CRUISE_SPD"]), ("mass_kg", m.mass_kg),
                ("rho_kg_m3", m.air_density_kg_m3), ("area_m2", m.wing_area_m2),
                ("cl0", m.cl0), ("cl_alpha", m.cl_alpha), ("k", m.kernel_constants),
                ("h_min_m", p["H_MIN"]), ("clr_k", p["HGT_CLR_K"]),
                ("mean_tau_s", p["HGT_MEAN_TAU"]), ("var_tau_s", p["HGT_VAR_TAU"]),
                ("follow_k", p["HGT_FOLLOW_K"])):
            c[name] = value
        layout.write_gains(c, _core.GAIN_ROWS, p)
        _core.control_enter(self._core)  # first selection of a law, entry into a mode
        self._law = law
        self._params_version = self.params.version

    def update(self, s: SensorLike, ref: RefPoint, dt_s: float) -> tuple[Command, Debug]:
        """One control step: command for the next ``dt_s`` seconds and the debug record."""
        if self._params_version != self.params.version:  # a parameter changed: re-read all
            self._configure()
        self._inp[0] = (s.t_s, s.h_m, s.hdot_m_s, s.v_m_s, s.gamma_rad, s.theta_rad,
                        s.q_rad_s, getattr(s, "h_cal_m", _NAN), ref.h_m, ref.hdot_m_s,
                        ref.hddot_m_s2, dt_s, False, getattr(s, "x_m", _NAN), _NAN)
        _control_step(self._core)
        return self.result()

    def result(self) -> tuple[Command, Debug]:
        """The last step's ``(Command, Debug)``, read off the core's output record (also
        after a compiled caller stepped it: :meth:`core`)."""
        o = self._core["out"][0].item()  # OUT's order: Command, Debug less extra, extra
        extra = tuple(o[23][:o[22]].tolist()) if o[22] else ()
        # tuple.__new__: the NamedTuples without their Python-level __new__ (this runs every
        # step); the field order is the record's (checked at import below)
        return _new(Command, (o[0], o[1])), _new(Debug, (*o[2:16], extra, *o[16:22]))


assert _core.OUT.names == (*Command._fields, *(f for f in Debug._fields if f != "extra"),
                           "n_extra", "extra")
assert Debug._fields.index("extra") == 14 and len(Debug._fields) == 21
