"""``tecs``: a total-energy controller in the structure of ArduPilot's AP_TECS (Riseborough)
and PX4's TECS: thrust for the total specific energy (rate), pitch for the energy balance.

Specific energies (m^2/s^2): potential SPE = g h (h: the radar height, the height the mode
holds), kinetic SKE = V^2 / 2; rates SPE' = g hdot, SKE' = V V', with V' from the model at the
measured state and the thrust applied over the last step (no accelerometer). Demands: h_d,
hdot_d from the reference, V0 = CRUISE_SPD, V'_dem = sat(TECS_SPD_K (V0 - V), +-TECS_VACC).

- Total energy STE = SPE + SKE, to thrust. AP_TECS maps the total-energy-rate demand to
  throttle linearly around a trim throttle; here the model inverts it exactly:
      T = [D + m / V (STE'_dem + STE_err / tau + THR_DAMP (STE'_dem - STE') + I_T)] / cos(alpha)
  (tau = TECS_TCONST; I_T the integral of TECS_THR_I STE_err, clamped, frozen in saturation)
  since V (T cos(alpha) - D) / m is the exact specific total energy rate.
- Energy balance SEB = w_p SPE - w_k SKE, to pitch (w = TECS_SPDWGHT in [0, 2]:
  w_k = min(w, 1), w_p = min(2 - w, 1), AP_TECS's TECS_SPDWEIGHT), as in AP_TECS:
      theta_c = theta_trim + (SEB_err + tau SEB'_dem + PTCH_DAMP (SEB'_dem - SEB') + I_P)
                / (V tau g)
  (I_P the integral of TECS_PTCH_I SEB_err, clamped). Pitch is kept inside the angle-of-attack
  envelope around the measured gamma (an AoA limiter; AP_TECS limits pitch itself), then the
  shared command filter and Eq. 13 (step: ``autopilot.laws._core.attitude_law_step``).

Gains and the seeds they were chosen on: docs/paper-notes.md.
"""

from __future__ import annotations

from types import MappingProxyType

from autopilot.laws import _core, register
from autopilot.laws._attitude import AttitudeLaw
from autopilot.paramdef import Param

_P = Param


@register
class Tecs(AttitudeLaw):
    name = "tecs"
    number = _core.LAW_TECS
    summary = ("total-energy control (AP_TECS / PX4 structure): thrust for the total "
               "specific energy, pitch for the energy balance")
    params = (
        _P("TECS_TCONST", "s", 0.1, 20.0, 0.8, "TECS time constant tau (AP TECS_TIME_CONST)"),
        _P("TECS_THR_DAMP", "s", 0.0, 10.0, 0.5,
           "TECS damping of the total-energy-rate error (AP TECS_THR_DAMP)"),
        _P("TECS_THR_I", "1/s", 0.0, 10.0, 0.1,
           "TECS integrator gain on the total-energy error (AP TECS_INTEG_GAIN)"),
        _P("TECS_PTCH_DAMP", "s", 0.0, 10.0, 0.3,
           "TECS damping of the energy-balance-rate error (AP TECS_PTCH_DAMP)"),
        _P("TECS_PTCH_I", "1/s", 0.0, 10.0, 0.1,
           "TECS integrator gain on the energy-balance error (AP TECS_INTEG_GAIN)"),
        _P("TECS_SPDWGHT", "", 0.0, 2.0, 1.0,
           "TECS speed weight: 0 pitch holds height only, 2 speed only (AP TECS_SPDWEIGHT)"),
        _P("TECS_SPD_K", "1/s", 0.0, 10.0, 1.0, "TECS airspeed-rate demand gain on V0 - V"),
        _P("TECS_VACC", "m/s^2", 0.1, 20.0, 3.0, "TECS airspeed-rate demand limit"),
        _P("TECS_IMAX", "m^2/s^2", 0.0, 1e4, 500.0, "TECS integrator clamps |I_T|, |I_P|"),
    )
    own_fields = ("ste_err_m2_s2", "seb_err_m2_s2", "i_thr_m2_s3", "i_pitch_m2_s2")
    slots = MappingProxyType({
        "TECS_TCONST": _core.G_TECS_TCONST, "TECS_THR_DAMP": _core.G_TECS_THR_DAMP,
        "TECS_THR_I": _core.G_TECS_THR_I, "TECS_PTCH_DAMP": _core.G_TECS_PTCH_DAMP,
        "TECS_PTCH_I": _core.G_TECS_PTCH_I, "TECS_SPDWGHT": _core.G_TECS_SPDWGHT,
        "TECS_SPD_K": _core.G_TECS_SPD_K, "TECS_VACC": _core.G_TECS_VACC,
        "TECS_IMAX": _core.G_TECS_IMAX})
    tconst: float
    thr_damp: float
    thr_i: float
    ptch_damp: float
    ptch_i: float
    spdwght: float
    spd_k: float
    vacc: float
    imax: float
