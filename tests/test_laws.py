"""Control laws as plug-ins (autopilot/laws/): the registry, the table it feeds, the interface."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import pytest

from autopilot import laws
from autopilot.control import Command, Controller, Debug, SensorLike, Sensors
from autopilot.laws import _core
from autopilot.laws.base import (
    LIMIT_PARAMS,
    SHARED_PARAMS,
    Law,
    OperatingPoint,
    channels_kernel,
    pitch_law,
    sat_elevator,
    sat_thrust,
)
from autopilot.paramdef import Param
from autopilot.params import CONTROLLERS, PAPER_CONTROLLERS, TABLE, ParamSet, for_paper
from autopilot.reference import RefPoint
from seaskim.airframe import AirframeParams


def test_registry_orders_the_laws_by_their_ctrl_type_number() -> None:
    """Given the registered laws, then CONTROLLERS lists them by number 0..n-1 (the CTRL_TYPE
    values ground stations store), the paper's seven keep their historic numbers (and are
    the ones marked ``in_paper``) and issue 11's attitude laws follow."""
    paper = ("ndoab", "bs", "pid", "smc", "ndi", "eso", "ldo")
    assert CONTROLLERS == tuple(laws.LAWS) == (*paper, "ndoab-lift", "bs-lift", "tecs",
                                               "pid-lift")
    assert PAPER_CONTROLLERS == paper
    assert [cls.number for cls in laws.LAWS.values()] == list(range(len(CONTROLLERS)))


def test_the_table_collects_every_law_row_once_in_order() -> None:
    """Given the laws' declared rows, then TABLE holds CTRL_TYPE, the shared rows, each law's
    rows in CTRL_TYPE order, the limits and the vehicle's rows, each name once."""
    names = [p.name for p in TABLE]
    assert len(names) == len(set(names))
    own = [p.name for cls in laws.LAWS.values() for p in cls.params]
    shared = [p.name for p in SHARED_PARAMS]
    limits = [p.name for p in LIMIT_PARAMS]
    assert names[: 1 + len(shared) + len(own) + len(limits)] == ["CTRL_TYPE", *shared, *own,
                                                                  *limits]
    assert own[:4] == ["PID_KP", "PID_KI", "PID_KD", "PID_IMAX"]


def test_a_second_law_with_a_taken_name_is_refused() -> None:
    class Twin(Law):
        name, number, summary = "ndoab", 99, "a copy"

        def update(self, s: SensorLike, h_m: float, hdot_m_s: float, radar_valid: bool,
                   ref: RefPoint, dt_s: float) -> tuple[Command, Debug]:
            raise NotImplementedError

    with pytest.raises(ValueError, match="two control laws"):
        laws.register(Twin)


class _PitchHold(Law):
    """A law of another structure (as issue 11's lift laws): it reads an extra sensor field,
    commands a pitch through the shared Eq. 13 and reports its own debug values."""

    name, number, summary = "pitch-hold", 99, "test only: hold a commanded pitch"
    params = (Param("PH_THETA", "deg", -10.0, 10.0, 6.0, "commanded pitch"),)
    debug_fields = ("theta_c_rad", "h_cal_m")
    theta: float

    def configure(self, p: Mapping[str, float], op: OperatingPoint, g: np.ndarray) -> None:
        super().configure(p, op, g)
        self.a2, self.a4 = p["BS_A2"], p["BS_A4"]

    def update(self, s: SensorLike, h_m: float, hdot_m_s: float, radar_valid: bool,
               ref: RefPoint, dt_s: float) -> tuple[Command, Debug]:
        _, _, f_th, g_th = channels_kernel(s.v_m_s, s.gamma_rad, s.theta_rad, s.q_rad_s,
                                           self.model.kernel_constants)
        theta_c = math.radians(self.theta)
        elevator, e_th, e_2d = pitch_law(f_th, g_th, theta_c, s.theta_rad, s.q_rad_s, self.a2,
                                         self.a4, 0.0, 0.0)
        limits = self.op.limits
        h_cal = float(getattr(s, "h_cal_m", math.nan))
        return Command(sat_thrust(self.op.thrust_trim_n, limits.thrust_min_n,
                                  limits.thrust_max_n),
                       sat_elevator(elevator, limits.elevator_max_rad)), Debug(
            ref.h_m, ref.hdot_m_s, theta_c, ref.h_m - h_m, 0.0, e_th, e_2d, 0.0, 0.0, 0.0,
            self.op.thrust_trim_n, elevator, False, radar_valid, (theta_c, h_cal))


def test_a_law_of_another_structure_fits_the_interface_with_its_own_debug_fields() -> None:
    """Given a law written against Law alone (not registered: the table stays the paper's),
    when configured like the facade does and updated, then it uses the shared parts (the
    compiled ones, called from Python), its parameter row becomes an attribute and
    Debug.extra carries its declared fields."""
    ctrl = Controller(ParamSet(for_paper("ndoab")))
    law = _PitchHold(AirframeParams())
    values = dict(ctrl.params) | {"PH_THETA": 6.0}
    law.configure(values, ctrl.law.op, np.full(_core.N_G, math.nan))
    assert law.theta == 6.0
    cmd, dbg = law.update(Sensors(0.0, 50.0, 0.0, 25.0, 0.0, 0.07, 0.0), 50.0, 0.0, True,
                          RefPoint(50.0, 0.0, 0.0), 0.01)
    assert dict(zip(law.debug_fields, dbg.extra, strict=True))["theta_c_rad"] == math.radians(6)
    assert math.isnan(dbg.extra[1])  # Sensors has no h_cal_m; the wire's DecodedSensors has
    assert cmd.elevator_rad < 0.0  # pitch up from 4 deg to 6 deg: trailing edge up
    assert ctrl.debug_fields == ()  # the paper's laws add none
