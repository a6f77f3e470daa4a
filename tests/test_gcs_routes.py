"""Direct replies go to the ground station that asked; streams stay broadcast; one station's
SET_MESSAGE_INTERVAL is its own (issue 13 item 6); the PARAM_VALUE after a PARAM_SET goes to
every station (issue 24 item 5). Two ground stations on two UDP ports against a real
`autopilot` process (127.0.0.1; every wait bounded in wall time), and the sans-I/O routes of
GcsLink in memory."""

from __future__ import annotations

import socket
import time
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from pymavlink.dialects.v20 import common as mavlink

from autopilot.gcs_link import GcsLink
from autopilot.gcs_routes import Routed, StreamRates
from autopilot.params import BY_NAME, ParamSet
from autopilot.reference import PaperScenario
from autopilot.vehicle import Vehicle
from tests.test_hardening_sitl import Autopilot

M = mavlink


class Station:
    """A ground station on its own UDP port."""

    def __init__(self, autopilot: Autopilot, sysid: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.mav = M.MAVLink(None, srcSystem=sysid, srcComponent=190)
        self.rx = M.MAVLink(None)
        self.addr = ("127.0.0.1", autopilot.gcs_port)

    def send(self, msg: Any) -> None:
        self.sock.sendto(msg.pack(self.mav), self.addr)

    def heartbeat(self) -> None:
        self.send(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0,
                                              0, 3))

    def listen(self, seconds: float) -> list[Any]:
        out: list[Any] = []
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            try:
                data = self.sock.recv(65535)
            except TimeoutError:
                continue
            out += self.rx.parse_buffer(data) or []
        return out


def _text(m: Any) -> str:
    if m.get_type() != "STATUSTEXT":
        return ""
    return m.text if isinstance(m.text, str) else bytes(m.text).decode(errors="replace")


def _types(msgs: list[Any]) -> Counter[str]:
    return Counter(m.get_type() for m in msgs)


@pytest.fixture
def two_stations(tmp_path: Path) -> Iterator[tuple[Station, Station]]:
    ap = Autopilot(tmp_path)
    a, b = Station(ap, 255), Station(ap, 254)
    try:
        a.heartbeat()
        b.heartbeat()
        for s in (a, b):  # both are peers: both get the streams
            assert _types(s.listen(1.5))["HEARTBEAT"] >= 1
        yield a, b
    finally:
        ap.stop()


def test_replies_go_to_the_station_that_asked(two_stations: tuple[Station, Station]) -> None:
    a, b = two_stations
    a.send(M.MAVLink_command_long_message(1, 1, M.MAV_CMD_DO_SET_MODE, 0, 1, 15, 0, 0, 0, 0,
                                          0))  # GUIDED: ACCEPTED
    a.send(M.MAVLink_command_long_message(1, 1, 31999, 0, 0, 0, 0, 0, 0, 0, 0))  # UNSUPPORTED
    a.send(M.MAVLink_param_request_read_message(1, 1, b"H_MIN", -1))
    a.send(M.MAVLink_param_set_message(1, 1, b"NO_SUCH_PARAM", 1.0, M.MAV_PARAM_TYPE_REAL32))
    a.send(M.MAVLink_mission_request_list_message(1, 1, 0))
    got_a, got_b = a.listen(1.5), b.listen(0.5)
    ta, tb = _types(got_a), _types(got_b)
    assert ta["COMMAND_ACK"] == 2 and ta["PARAM_VALUE"] == 1 and ta["MISSION_COUNT"] == 1, ta
    assert any("refused" in _text(m) for m in got_a), [_text(m) for m in got_a]
    # b asked nothing: it gets the streams (telemetry stays broadcast) and no reply of a's
    assert tb["HEARTBEAT"] >= 1 and tb["SYS_STATUS"] >= 1, tb
    assert tb["COMMAND_ACK"] == tb["PARAM_VALUE"] == tb["MISSION_COUNT"] == 0, tb
    assert not any("refused" in _text(m) for m in got_b)
    # ... and b's own command is answered to b alone
    b.send(M.MAVLink_command_long_message(1, 1, 31999, 0, 0, 0, 0, 0, 0, 0, 0))
    assert _types(b.listen(1.0))["COMMAND_ACK"] == 1
    assert _types(a.listen(0.3))["COMMAND_ACK"] == 0


def test_set_message_interval_is_per_station(two_stations: tuple[Station, Station]) -> None:
    """a asks SYS_STATUS at 20 Hz, b turns EXTENDED_SYS_STATE off: each gets its own, the
    other keeps the defaults (1 Hz each)."""
    a, b = two_stations
    a.send(M.MAVLink_command_long_message(1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                          M.MAVLINK_MSG_ID_SYS_STATUS, 50_000, 0, 0, 0, 0, 0))
    b.send(M.MAVLink_command_long_message(1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                          M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, -1, 0, 0, 0, 0,
                                          0))
    a.listen(0.3)
    b.listen(0.01)
    t0 = time.monotonic()
    got_a = a.listen(3.0)
    got_b = b.listen(0.1)  # b's socket buffered the same 3 s
    dt = time.monotonic() - t0
    ta, tb = _types(got_a), _types(got_b)
    assert 15 * dt <= ta["SYS_STATUS"] <= 22 * dt, (ta, dt)  # its own 20 Hz
    assert 1 <= tb["SYS_STATUS"] <= 1.5 * dt + 1, (tb, dt)  # still the default 1 Hz
    assert tb["EXTENDED_SYS_STATE"] == 0 and ta["EXTENDED_SYS_STATE"] >= 2, (ta, tb)
    assert tb["HEARTBEAT"] >= 2, tb


PARAM = BY_NAME["NDO_L0"]
NEW_VALUE = (PARAM.default + PARAM.max) / 2  # accepted, and not the value in force
TOO_BIG = PARAM.max * 10  # refused: the value in force is sent again


def _param_values(msgs: list[Any]) -> list[tuple[str, float]]:
    return [(str(m.param_id), m.param_value) for m in msgs if m.get_type() == "PARAM_VALUE"]


def _param_set(value: float) -> Any:
    return M.MAVLink_param_set_message(1, 1, PARAM.name.encode(), value,
                                       M.MAV_PARAM_TYPE_REAL32)


def test_param_set_is_broadcast_to_every_station(two_stations: tuple[Station, Station]
                                                 ) -> None:
    """Given two ground stations, when a sets a parameter (accepted, then a refused value),
    then b sees each PARAM_VALUE a gets, with the value in force, and the STATUSTEXT of the
    change; a gets them once (it is left out of the broadcast); the refusal's STATUSTEXT
    stays a's."""
    a, b = two_stations
    a.listen(0.2)
    b.listen(0.01)  # both buffers drained
    a.send(_param_set(NEW_VALUE))
    got_a, got_b = a.listen(1.0), b.listen(0.2)
    assert _param_values(got_a) == [(PARAM.name, NEW_VALUE)], _types(got_a)
    assert _param_values(got_b) == [(PARAM.name, NEW_VALUE)], _types(got_b)
    change = f"param {PARAM.name} {PARAM.default:g} -> {NEW_VALUE:g}"
    for got in (got_a, got_b):
        assert [_text(m) for m in got].count(change) == 1, [_text(m) for m in got]
    a.send(_param_set(TOO_BIG))
    got_a, got_b = a.listen(1.0), b.listen(0.2)
    assert _param_values(got_a) == [(PARAM.name, NEW_VALUE)], _types(got_a)
    assert _param_values(got_b) == [(PARAM.name, NEW_VALUE)], _types(got_b)
    assert any("refused" in _text(m) for m in got_a)
    assert not any("refused" in _text(m) for m in got_b)
    # a parameter read stays a reply: b gets nothing of it
    a.send(M.MAVLink_param_request_read_message(1, 1, PARAM.name.encode(), -1))
    got_a, got_b = a.listen(1.0), b.listen(0.2)
    assert _param_values(got_a) == [(PARAM.name, NEW_VALUE)]
    assert _param_values(got_b) == []


def _decoded(routes: list[Routed]) -> dict[tuple[Any, frozenset[Any]], list[Any]]:
    rx = M.MAVLink(None)
    return {(r.to, r.exclude): [m for f in r.frames for m in rx.parse_buffer(f) or []]
            for r in routes}


def test_param_set_routes_in_memory() -> None:
    """The sans-I/O side: on_datagram_routed gives the PARAM_VALUE of a PARAM_SET to the
    setter and, the same frame, to every station but the setter, with the STATUSTEXT of the
    change; a refused value too (the value in force), its STATUSTEXT to the setter alone; an
    unknown id has no PARAM_VALUE."""
    v = Vehicle(ParamSet(), PaperScenario(), 0.01)
    link = GcsLink(v)
    gcs = M.MAVLink(None, srcSystem=255, srcComponent=190)
    routes = link.on_datagram_routed(_param_set(NEW_VALUE).pack(gcs), 0.0, "a")
    assert [(r.to, r.exclude) for r in routes] == [("a", frozenset()),
                                                   (None, frozenset({"a"}))]
    assert set(routes[1].frames) <= set(routes[0].frames)  # the same frames
    by_dest = _decoded(routes)
    assert _param_values(by_dest[(None, frozenset({"a"}))]) == [(PARAM.name, NEW_VALUE)]
    change = f"param {PARAM.name} {PARAM.default:g} -> {NEW_VALUE:g}"
    for dest in (("a", frozenset()), (None, frozenset({"a"}))):
        assert [_text(m) for m in by_dest[dest]].count(change) == 1, dest
    assert v.params[PARAM.name] == NEW_VALUE

    by_dest = _decoded(link.on_datagram_routed(_param_set(TOO_BIG).pack(gcs), 0.0, "b"))
    assert v.params[PARAM.name] == NEW_VALUE
    for dest in (("b", frozenset()), (None, frozenset({"b"}))):
        assert _param_values(by_dest[dest]) == [(PARAM.name, NEW_VALUE)], dest
    assert any("refused" in _text(m) for m in by_dest[("b", frozenset())])
    assert not any(m.get_type() == "STATUSTEXT" for m in by_dest[(None, frozenset({"b"}))])

    routes = link.on_datagram_routed(M.MAVLink_param_set_message(
        1, 1, b"NO_SUCH_PARAM", 1.0, M.MAV_PARAM_TYPE_REAL32).pack(gcs), 0.0, "a")
    assert [r.to for r in routes] == ["a"]
    assert _param_values(_decoded(routes)[("a", frozenset())]) == []


def test_param_set_broadcast_waits_for_telemetry_after_on_datagram() -> None:
    """A caller of plain on_datagram gets the reply; the copy for the other stations comes
    with the next routed_telemetry, once; with station None there is no copy (one station)."""
    link = GcsLink(Vehicle(ParamSet(), PaperScenario(), 0.01))
    gcs = M.MAVLink(None, srcSystem=255, srcComponent=190)
    reply = link.on_datagram(_param_set(NEW_VALUE).pack(gcs), 0.0, "a")
    assert _param_values(_decoded([Routed(tuple(reply), "a")])[("a", frozenset())]) == [
        (PARAM.name, NEW_VALUE)]
    first = _decoded(link.routed_telemetry(0.0))
    assert _param_values(first[(None, frozenset({"a"}))]) == [(PARAM.name, NEW_VALUE)]
    again = _decoded(link.routed_telemetry(0.01))
    assert all(_param_values(msgs) == [] for msgs in again.values())
    link.on_datagram(_param_set(PARAM.default).pack(gcs), 1.0)  # station None
    later = _decoded(link.routed_telemetry(1.0))
    assert all(_param_values(msgs) == [] for msgs in later.values())


def test_routes_in_memory() -> None:
    """The sans-I/O side: the reply of on_datagram is the caller's to send to the station;
    a parameter stream goes to the station that asked for it, the streams to everyone but
    the stations with their own interval."""
    link = GcsLink(Vehicle(ParamSet(), PaperScenario(), 0.01))
    gcs = M.MAVLink(None, srcSystem=255, srcComponent=190)
    link.on_datagram(M.MAVLink_param_request_list_message(1, 1).pack(gcs), 0.0, "a")
    link.on_datagram(M.MAVLink_command_long_message(
        1, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, M.MAVLINK_MSG_ID_SYS_STATUS, 20_000, 0, 0, 0,
        0, 0).pack(gcs), 0.0, "b")
    routes = link.routed_telemetry(0.0)
    rx = M.MAVLink(None)
    by_dest = {(r.to, r.exclude): Counter(m.get_type() for f in r.frames
                                          for m in rx.parse_buffer(f) or []) for r in routes}
    assert by_dest[("a", frozenset())]["PARAM_VALUE"] == 10
    assert by_dest[("b", frozenset())] == Counter({"SYS_STATUS": 1})
    assert by_dest[(None, frozenset({"b"}))]["SYS_STATUS"] == 1
    assert all(c["PARAM_VALUE"] == 0 for (to, _), c in by_dest.items() if to != "a")
    link.forget("b")
    routes = link.routed_telemetry(1.0)
    assert all(r.to != "b" and not r.exclude for r in routes)


def test_stream_rates_refuse_what_they_cannot_keep() -> None:
    rates = StreamRates({1: 10.0}, max_rate_hz=100.0)
    assert not rates.set("a", 2, 1000.0)  # no such stream
    assert not rates.set("a", 1, -5.0) and not rates.set("a", 1, float("nan"))
    assert rates.set("a", 1, 1.0) and rates.own["a"][1] == pytest.approx(0.01)  # capped
    assert rates.set("a", 1, -1) and rates.own["a"][1] is None
    assert rates.set(None, 1, 0) and rates.default[1] == pytest.approx(0.1)
