"""The autopilot's compiled lockstep frame (autopilot/_endpoint.py, issue 14): the rule's
verdicts, the one-call path against the Python controller's own step, the slow paths (a new
simulation, a mission in AUTO) and a parameter change taking effect at the next frame."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot import _endpoint
from autopilot.params import ParamSet
from autopilot.reference import PaperScenario
from autopilot.vehicle import PlantLinkEndpoint, Vehicle
from seaskim import wire
from seaskim.wire import LinkCounters, LinkSigning, SensorWire
from sitl_plant.process import exchange_quantiles

FRAME_US = 10_000
KEY = bytes(range(32))


def _rule_state() -> np.ndarray:
    return _endpoint.new_endpoint(FRAME_US, 50 * FRAME_US)


def test_the_lockstep_rule_verdicts_and_counts() -> None:
    ep = _rule_state()
    rule = _endpoint.lockstep_rule
    assert rule(ep, 0, 3) == _endpoint.ACT_STEP
    assert rule(ep, FRAME_US, 3) == _endpoint.ACT_STEP
    assert rule(ep, FRAME_US, 3) == _endpoint.ACT_DUPLICATE
    assert rule(ep, 0, 3) == _endpoint.ACT_STALE  # a late copy of an answered frame
    assert rule(ep, 4 * FRAME_US, 3) == _endpoint.ACT_STEP  # frames 2, 3 missed: a gap
    assert rule(ep, 0, 4) == _endpoint.ACT_RESET  # a new session
    assert rule(ep, 100 * FRAME_US, 4) == _endpoint.ACT_STEP
    assert rule(ep, 0, 4) == _endpoint.ACT_RESET  # far in the past: a new simulation
    counts = {name: int(ep[name][0]) for name in ("duplicates", "stale", "gaps", "resets")}
    assert counts == {"duplicates": 1, "stale": 1, "gaps": 2, "resets": 2}
    assert ep["last_us"][0] == 0 and ep["session"][0] == 4


def _same(a: tuple[object, ...], b: tuple[object, ...]) -> bool:
    """Field by field, NaN equal to NaN (the estimator's fields in follow mode)."""
    return len(a) == len(b) and all(
        x == y or (isinstance(x, float) and isinstance(y, float) and math.isnan(x)
                   and math.isnan(y)) for x, y in zip(a, b, strict=True))


def _sensors(k: int, h_m: float = 50.0) -> SensorWire:
    return wire.sensor_wire(k * FRAME_US, h_m, -0.1, 25.0 * k * 0.01, h_m, 25.0, 0.0, 0.0697,
                            0.001)._replace(session=7)


@pytest.mark.parametrize("signed", [False, True])
def test_one_call_frame_equals_the_controllers_python_step(signed: bool) -> None:
    """The reply and the debug row of the compiled frame carry the command and debug record
    of Vehicle.step on the same decoded sensors (a second vehicle, the Python facade)."""
    tx = LinkSigning(KEY) if signed else None
    ep = PlantLinkEndpoint(Vehicle(ParamSet(), PaperScenario(), 0.01), 1, 1, FRAME_US,
                           LinkSigning(KEY, timestamp=0) if signed else None)
    twin = Vehicle(ParamSet(), PaperScenario(), 0.01)
    for k in range(60):
        w = _sensors(k, 50.0 - 0.05 * k)
        reply = ep.on_datagram(wire.encode_sensors(w, 2 * k, 1, 25, tx))
        assert reply is not None and ep.stepped
        got = wire.decode_actuator_datagram(reply, LinkCounters(), 1,
                                            LinkSigning(KEY, timestamp=0) if signed else None)
        cmd, dbg = twin.step(wire.decode_sensors(w))
        assert got is not None and got.time_usec == w.time_usec
        assert (got.throttle, got.elevator) == wire.actuator_values(cmd.thrust_n,
                                                                    cmd.elevator_rad)
        s, cmd2, dbg2 = ep.vehicle.last  # built on demand from the compiled step's arrays
        assert cmd2 == cmd and _same(dbg2, dbg) and s == wire.decode_sensors(w)
        assert ep.vehicle.debug_row[13] == cmd.thrust_n
        assert ep.vehicle.debug_row[3] == dbg.h_d_m
    assert ep.stats.steps == 60 and ep.stats.counters.frames_ok == 120


def test_a_new_session_resets_and_a_mission_goes_the_python_way() -> None:
    v = Vehicle(ParamSet(), PaperScenario(), 0.01)
    ep = PlantLinkEndpoint(v, 1, 1, FRAME_US)
    for k in range(5):
        assert ep.on_datagram(wire.encode_sensors(_sensors(k), 2 * k, 1, 25)) is not None
    v.command_height(20.0)  # GUIDED, a new reference: prepared again before the next step
    assert ep.on_datagram(wire.encode_sensors(_sensors(5), 10, 1, 25)) is not None
    assert ep.vehicle.last[2].h_d_m != 50.0  # the new reference flies
    again = wire.encode_sensors(_sensors(0)._replace(session=8), 12, 1, 25)
    assert ep.on_datagram(again) is not None  # a new simulation: reset, then stepped
    assert ep.stats.resets == 1 and v.mode == "AUTO" and ep.last_stamp_us == 0
    assert v.wire_fast
    v.mission = _StubMission()
    assert not v.wire_fast  # AUTO with a mission: its update runs in Python first
    assert ep.on_datagram(wire.encode_sensors(_sensors(1)._replace(session=8), 14, 1,
                                              25)) is not None
    assert v.mission.updates == [0.01]
    assert ep.stats.steps == 8


class _StubMission:
    """What Vehicle.step_wire asks of a mission: its update each step."""

    def __init__(self) -> None:
        self.updates: list[float] = []

    def update(self, t_s: float, *_: object) -> list[int]:
        self.updates.append(t_s)
        return []

    def set_current(self, seq: int) -> None:
        pass


def test_a_parameter_change_takes_effect_at_the_next_frame() -> None:
    v = Vehicle(ParamSet(), PaperScenario(), 0.01)
    ep = PlantLinkEndpoint(v, 1, 1, FRAME_US)
    assert ep.on_datagram(wire.encode_sensors(_sensors(0), 0, 1, 25)) is not None
    before = v.last[1].thrust_n
    v.params.set("THR_MAX", 1.0)  # the thrust limit: the very next command obeys it
    assert ep.on_datagram(wire.encode_sensors(_sensors(1), 2, 1, 25)) is not None
    assert v.last[1].thrust_n <= 1.0 < before


def test_exchange_quantiles_from_the_histogram() -> None:
    hist = np.zeros(10_001, np.int64)
    assert exchange_quantiles(hist) == {"p50": None, "p90": None, "p99": None}
    hist[10] = 50
    hist[20] = 40
    hist[10_000] = 10  # 10 ms or longer
    assert exchange_quantiles(hist) == {"p50": 10.0, "p90": 20.0, "p99": 10_000.0}
