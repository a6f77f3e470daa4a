"""The controller facade: the law selected by ``CTRL_TYPE``, fed the held radar values.

The laws are plug-ins (``autopilot/laws/``, one module per law or family, registered by
name); this facade is what the vehicle and the in-process runner call. Each step it takes
the parameter values when one has changed (re-trimming when CRUISE_SPD changes, switching
law when CTRL_TYPE changes), applies the one radar validity rule and hold
(:class:`~autopilot.laws.base.RadarHold`), and returns the selected law's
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
``pid-lift``.

The per-step maths is compiled (``autopilot/laws/_core.py``: every law, the radar rule,
the height modes, the sea estimator); this facade packs the parameters into the core's
configuration array when one changes and turns its output array into ``(Command, Debug)``.
``core_arrays()`` hands the very same arrays to a compiled runner that calls
``_core.control_step`` itself.

Pure computation on floats: parameters come from :class:`autopilot.params.ParamSet`; an
accepted change takes effect at the next step.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.laws import LAWS, _core
from autopilot.laws.base import (
    Command,
    Debug,
    Law,
    Limits,
    OperatingPoint,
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
(_O_THRUST, _O_ELEVATOR, _O_SINGULAR, _O_RADAR_VALID, _O_HEIGHT_MODE, _O_N_EXTRA,
 _O_EXTRA) = (_core.O_THRUST, _core.O_ELEVATOR, _core.O_SINGULAR, _core.O_RADAR_VALID,
              _core.O_HEIGHT_MODE, _core.O_N_EXTRA, _core.O_EXTRA)


class Controller:
    """Height/pitch controller for the longitudinal model (see module doc).

    ``model`` is the autopilot's own knowledge of the airframe (by default Table 2; it may
    differ from the simulated aircraft for robustness studies).
    """

    def __init__(self, params: ParamSet, model: AirframeParams | None = None) -> None:
        self.params = params
        self.model = model or AirframeParams()
        self._g = np.full(_core.N_G, math.nan)
        self._st = _core.control_state()
        self._out = np.full(_core.N_OUT, math.nan)
        self.radar = RadarCounts(self._st)
        self._laws: dict[str, Law] = {}
        self._trim_key: float | None = None
        self._params_version = -1
        self._trim()  # solve it now (scipy import and all), not in the first control step
        self._configure()

    @property
    def law(self) -> Law:
        """The law flying now."""
        if self._params_version != self.params.version:
            self._configure()
        return self._law

    @property
    def debug_fields(self) -> tuple[str, ...]:
        """Names of the values in ``Debug.extra`` for the law flying now."""
        return self.law.debug_fields

    def core_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(g, st, out) of the compiled core (``_core.control_step``), configured for the
        current parameters: the arrays :meth:`update` itself uses (a runner that steps them
        must call :meth:`core_arrays` again after a parameter change)."""
        if self._params_version != self.params.version:
            self._configure()
        return self._g, self._st, self._out

    def reset(self) -> None:
        """Forget all internal state (observers, integrators, last valid radar sample)."""
        _core.control_reset(self._st)

    def _trim(self) -> tuple[float, float]:
        v0 = self.params["CRUISE_SPD"]  # trim is solved again only when V0 changes
        if self._trim_key != v0:
            trim = trim_level(self.model, v0)
            self._theta_d, self._thrust_trim = trim.theta_rad, trim.thrust_n
            self._trim_key = v0
        return self._theta_d, self._thrust_trim

    def _configure(self) -> None:
        """Take the current parameter values (a parameter changed): re-pack ``g``."""
        p = dict(self.params)
        theta_d, thrust_trim = self._trim()
        op = OperatingPoint(theta_d, thrust_trim,
                            Limits(p["THR_MIN"], p["THR_MAX"], math.radians(p["ELEV_MAX"])),
                            math.sin(math.radians(p["PITCH_MIN_DEG"])))
        name = self.params.controller
        law = self._laws.get(name)
        if law is None:
            law = self._laws[name] = LAWS[name](self.model)
        g, m = self._g, self.model
        g.fill(math.nan)  # a slot the law does not write stays NaN
        g[_core.G_LAW] = law.number
        g[_core.G_MODE] = int(p["HGT_MODE"])
        g[_core.G_THETA_D], g[_core.G_THRUST_TRIM] = op.theta_d_rad, op.thrust_trim_n
        lim = op.limits
        g[_core.G_THR_MIN], g[_core.G_THR_MAX] = lim.thrust_min_n, lim.thrust_max_n
        g[_core.G_ELEV_MAX], g[_core.G_SIN_MIN] = lim.elevator_max_rad, op.sin_min
        g[_core.G_MASS], g[_core.G_RHO], g[_core.G_AREA] = (m.mass_kg, m.air_density_kg_m3,
                                                            m.wing_area_m2)
        g[_core.G_CL0], g[_core.G_CLA] = m.cl0, m.cl_alpha
        g[_core.G_H_MIN], g[_core.G_CLR_K] = p["H_MIN"], p["HGT_CLR_K"]
        g[_core.G_MEAN_TAU], g[_core.G_VAR_TAU] = p["HGT_MEAN_TAU"], p["HGT_VAR_TAU"]
        g[_core.G_K:_core.G_K + _core.N_K] = m.kernel_constants
        law.configure(p, op, g)
        _core.control_enter(g, self._st)  # first selection of a law, entry into a mode
        self._law = law
        self._params_version = self.params.version

    def update(self, s: SensorLike, ref: RefPoint, dt_s: float) -> tuple[Command, Debug]:
        """One control step: command for the next ``dt_s`` seconds and the debug record."""
        if self._params_version != self.params.version:  # a parameter changed: re-read all
            self._configure()
        _control_step(self._g, self._st, s.t_s, s.h_m, s.hdot_m_s, s.v_m_s, s.gamma_rad,
                      s.theta_rad, s.q_rad_s, getattr(s, "h_cal_m", _NAN), ref.h_m,
                      ref.hdot_m_s, ref.hddot_m_s2, dt_s, self._out)
        return self.result()

    def result(self) -> tuple[Command, Debug]:
        """The last step's ``(Command, Debug)``, read off the core's output array (also
        after a compiled caller stepped it: ``core_arrays``)."""
        o = self._out.tolist()
        n = int(o[_O_N_EXTRA])
        # tuple.__new__: the NamedTuples without their Python-level __new__ (this runs every
        # step); the field order is the layout's (checked at import below)
        return _new(Command, (o[_O_THRUST], o[_O_ELEVATOR])), _new(Debug, (
            o[2], o[3], o[4], o[5], o[6], o[7], o[8], o[9], o[10], o[11], o[12], o[13],
            o[_O_SINGULAR] != 0.0, o[_O_RADAR_VALID] != 0.0,
            tuple(o[_O_EXTRA:_O_EXTRA + n]) if n else (), int(o[_O_HEIGHT_MODE]), o[17],
            o[18], o[19]))


_new = tuple.__new__
assert Debug._fields[:12] == ("h_d_m", "hdot_d_m_s", "theta_d_rad", "e_h_m", "e_2u_m_s",
                              "e_th_rad", "e_2d_rad_s", "d_hat_m_s2", "ndo_gain", "lyap_ctrl",
                              "thrust_unsat_n", "elevator_unsat_rad")
assert (_core.O_H_D, _core.O_ELEVATOR_UNSAT, _core.O_ETA_EST, _core.O_ETA_MEAN,
        _core.O_HS_EST) == (2, 13, 17, 18, 19)
