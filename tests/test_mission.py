"""Missions in memory (issue 13 item 8): the protocol state machine through GcsLink, and the
height profile that AUTO flies.

Given a vehicle that has flown one frame, when a ground station uploads / downloads / clears
a mission, then every reply is as the mission protocol says; given a mission, when the
aircraft flies along the track, then the reference height reaches each waypoint's height at
the waypoint, holds for a loiter time, and follows DO_CHANGE_ALTITUDE.
"""

from __future__ import annotations

import math
from typing import Any

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink

from autopilot.gcs_link import ALTITUDE_FRAMES, GcsLink
from autopilot.gnss import HOME_LAT_DEG, HOME_LON_DEG, M_PER_DEG_LAT
from autopilot.mission import (
    MISSION_CAPACITY,
    REQUEST_RETRIES,
    REQUEST_TIMEOUT_S,
    Item,
    MissionProtocol,
    Progress,
    advance,
    height_profile,
)
from autopilot.params import ParamSet
from autopilot.reference import PaperScenario
from autopilot.vehicle import Vehicle
from seaskim.wire import DecodedSensors

M = mavlink
V_M_S = 25.0


def _sensors(t_s: float, x_m: float, h_m: float = 50.0) -> DecodedSensors:
    return DecodedSensors(t_s, h_m, 0.0, V_M_S, 0.0, 0.0697, 0.0, x_m, h_m)


def _vehicle() -> Vehicle:
    v = Vehicle(ParamSet(), PaperScenario(), 0.01)
    v.step(_sensors(1.0, 25.0))
    return v


class _Gcs:
    def __init__(self, link: GcsLink, sysid: int = 255) -> None:
        self.link = link
        self.tx = M.MAVLink(None, srcSystem=sysid, srcComponent=190)
        self.rx = M.MAVLink(None)

    def send(self, msg: Any, now: float = 0.0) -> list[Any]:
        return self._decode(self.link.on_datagram(bytes(msg.pack(self.tx)), now))

    def tick(self, now: float) -> list[Any]:
        return self._decode(self.link.telemetry(now))

    def _decode(self, frames: list[bytes]) -> list[Any]:
        return [m for f in frames for m in (self.rx.parse_buffer(f) or [])]


def _of(msgs: list[Any], kind: str) -> list[Any]:
    return [m for m in msgs if m.get_type() == kind]


def _lat_e7(x_m: float) -> int:
    return round((HOME_LAT_DEG + x_m / M_PER_DEG_LAT) * 1e7)


def _wp(seq: int, x_m: float, h_m: float, command: int = M.MAV_CMD_NAV_WAYPOINT,
        p1: float = 0.0, frame: int = M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT) -> Any:
    return M.MAVLink_mission_item_int_message(1, 1, seq, frame, command, 0, 1, p1, 0, 0,
                                              math.nan, _lat_e7(x_m),
                                              round(HOME_LON_DEG * 1e7), h_m)


def _change_alt(seq: int, h_m: float) -> Any:
    return M.MAVLink_mission_item_int_message(1, 1, seq, M.MAV_FRAME_MISSION,
                                              M.MAV_CMD_DO_CHANGE_ALTITUDE, 0, 1, h_m,
                                              M.MAV_FRAME_GLOBAL_RELATIVE_ALT, 0, 0, 0, 0, 0)


MISSION = [_wp(0, 500.0, 40.0), _wp(1, 1500.0, 20.0),
           _wp(2, 0.0, 20.0, M.MAV_CMD_NAV_LOITER_TIME, p1=30.0), _change_alt(3, 30.0)]


def _upload(g: _Gcs, items: list[Any]) -> list[Any]:
    r = g.send(M.MAVLink_mission_count_message(1, 1, len(items), 0))
    for it in items:
        req = _of(r, "MISSION_REQUEST_INT")
        assert [q.seq for q in req] == [it.seq]
        r = g.send(it)
    return r


def test_upload_download_and_clear() -> None:
    v = _vehicle()
    g = _Gcs(GcsLink(v))
    r = _upload(g, MISSION)
    assert [a.type for a in _of(r, "MISSION_ACK")] == [M.MAV_MISSION_ACCEPTED]
    assert v.mission is not None and len(v.mission.items) == 4
    r = g.send(M.MAVLink_mission_request_list_message(1, 1, 0))
    assert _of(r, "MISSION_COUNT")[0].count == 4
    for seq, sent in enumerate(MISSION):
        got = _of(g.send(M.MAVLink_mission_request_int_message(1, 1, seq, 0)),
                  "MISSION_ITEM_INT")[0]
        assert (got.seq, got.command, got.x, got.y, got.z, got.param1) == (
            sent.seq, sent.command, sent.x, sent.y, pytest.approx(sent.z), sent.param1)
    bad = g.send(M.MAVLink_mission_request_int_message(1, 1, 9, 0))
    assert _of(bad, "MISSION_ACK")[0].type == M.MAV_MISSION_INVALID_SEQUENCE
    r = g.send(M.MAVLink_mission_clear_all_message(1, 1, 0))
    assert _of(r, "MISSION_ACK")[0].type == M.MAV_MISSION_ACCEPTED and v.mission is None
    assert _of(g.send(M.MAVLink_mission_request_list_message(1, 1, 0)),
               "MISSION_COUNT")[0].count == 0


@pytest.mark.parametrize(("item", "result"), [
    (_wp(1, 0.0, 30.0, M.MAV_CMD_NAV_LAND), M.MAV_MISSION_UNSUPPORTED),
    (_wp(1, 0.0, 30.0, frame=M.MAV_FRAME_LOCAL_NED), M.MAV_MISSION_UNSUPPORTED_FRAME),
    (_wp(1, 0.0, 1000.0), M.MAV_MISSION_INVALID_PARAM7),
    (_change_alt(1, 1.0), M.MAV_MISSION_INVALID_PARAM1),
    (_wp(1, 0.0, 20.0, M.MAV_CMD_NAV_LOITER_TIME, p1=-5.0), M.MAV_MISSION_INVALID_PARAM1),
])
def test_refused_items_end_the_upload_and_keep_the_old_mission(item: Any, result: int) -> None:
    v = _vehicle()
    g = _Gcs(GcsLink(v))
    _upload(g, MISSION[:1])
    before = v.mission
    r = _upload(g, [MISSION[0], item])
    assert [a.type for a in _of(r, "MISSION_ACK")] == [result]
    assert v.mission is before and before is not None and len(before.items) == 1
    assert _of(g.send(item), "MISSION_ACK")[0].type == M.MAV_MISSION_DENIED  # upload over


def test_lost_item_is_requested_again_then_the_upload_is_cancelled() -> None:
    v = _vehicle()
    g = _Gcs(GcsLink(v))
    g.send(M.MAVLink_mission_count_message(1, 1, 2, 0), now=0.0)
    g.send(MISSION[0], now=0.1)
    requests, acks = [], []
    t = 0.1
    while t < 0.1 + REQUEST_TIMEOUT_S * (REQUEST_RETRIES + 2):
        t += 0.05
        r = g.tick(t)
        requests += [q.seq for q in _of(r, "MISSION_REQUEST_INT")]
        acks += [a.type for a in _of(r, "MISSION_ACK")]
    assert requests == [1] * REQUEST_RETRIES
    assert acks == [M.MAV_MISSION_OPERATION_CANCELLED]
    assert v.mission is None


def test_a_retried_item_completes_the_upload() -> None:
    v = _vehicle()
    g = _Gcs(GcsLink(v))
    g.send(M.MAVLink_mission_count_message(1, 1, 2, 0), now=0.0)
    g.send(MISSION[0], now=0.1)
    assert [q.seq for q in _of(g.tick(0.1 + REQUEST_TIMEOUT_S + 0.01),
                               "MISSION_REQUEST_INT")] == [1]
    assert _of(g.send(MISSION[0], now=2.0), "MISSION_REQUEST_INT") == []  # duplicate: ignored
    r = g.send(MISSION[1], now=2.1)
    assert [a.type for a in _of(r, "MISSION_ACK")] == [M.MAV_MISSION_ACCEPTED]


def test_fence_and_rally_are_refused_and_count_zero_clears() -> None:
    v = _vehicle()
    g = _Gcs(GcsLink(v))
    r = g.send(M.MAVLink_mission_count_message(1, 1, 3, M.MAV_MISSION_TYPE_FENCE))
    assert _of(r, "MISSION_ACK")[0].type == M.MAV_MISSION_UNSUPPORTED
    _upload(g, MISSION)
    r = g.send(M.MAVLink_mission_count_message(1, 1, 0, 0))
    assert _of(r, "MISSION_ACK")[0].type == M.MAV_MISSION_ACCEPTED and v.mission is None


def _ticks(g: _Gcs, t0: float) -> list[Any]:
    """What the vehicle sends over the whole retry window after ``t0`` (every 50 ms)."""
    out: list[Any] = []
    t = t0
    while t < t0 + REQUEST_TIMEOUT_S * (REQUEST_RETRIES + 2):
        t += 0.05
        out += g.tick(t)
    return out


def test_a_count_over_the_capacity_is_refused_at_once_and_keeps_the_old_mission() -> None:
    """Given a mission of 4 items, when a station announces MISSION_CAPACITY + 1 items, then
    the answer is MISSION_ACK NO_SPACE at once, no item is requested, then or later, and the
    old mission is still there to fly and to download."""
    v = _vehicle()
    g = _Gcs(GcsLink(v))
    _upload(g, MISSION)
    before = v.mission
    r = g.send(M.MAVLink_mission_count_message(1, 1, MISSION_CAPACITY + 1, 0), now=0.0)
    assert [a.type for a in _of(r, "MISSION_ACK")] == [M.MAV_MISSION_NO_SPACE]
    assert _of(r, "MISSION_REQUEST_INT") == []
    later = _ticks(g, 0.0)
    assert _of(later, "MISSION_REQUEST_INT") == [] and _of(later, "MISSION_ACK") == []
    assert v.mission is before and before is not None and len(before.items) == len(MISSION)
    assert _of(g.send(M.MAVLink_mission_request_list_message(1, 1, 0)),
               "MISSION_COUNT")[0].count == len(MISSION)
    assert _of(g.send(MISSION[0]), "MISSION_ACK")[0].type == M.MAV_MISSION_DENIED  # no upload


def test_a_count_over_the_capacity_ends_only_its_own_stations_upload() -> None:
    """Given an upload under way, when another station's MISSION_COUNT is refused, then the
    upload goes on; when the uploader's own new count is refused, then its old upload ends
    (both ends idle: no retries)."""
    v = _vehicle()
    link = GcsLink(v)
    g, other = _Gcs(link), _Gcs(link, sysid=254)
    g.send(M.MAVLink_mission_count_message(1, 1, 2, 0), now=0.0)
    g.send(MISSION[0], now=0.1)
    r = other.send(M.MAVLink_mission_count_message(1, 1, MISSION_CAPACITY + 1, 0), now=0.2)
    assert [a.type for a in _of(r, "MISSION_ACK")] == [M.MAV_MISSION_NO_SPACE]
    assert [q.seq for q in _of(g.tick(0.1 + REQUEST_TIMEOUT_S + 0.01),
                               "MISSION_REQUEST_INT")] == [1]  # g's upload goes on
    r = g.send(M.MAVLink_mission_count_message(1, 1, MISSION_CAPACITY + 1, 0), now=2.0)
    assert [a.type for a in _of(r, "MISSION_ACK")] == [M.MAV_MISSION_NO_SPACE]
    later = _ticks(g, 2.0)
    assert _of(later, "MISSION_REQUEST_INT") == [] and _of(later, "MISSION_ACK") == []
    assert v.mission is None


def test_a_count_of_the_capacity_is_accepted() -> None:
    g = _Gcs(GcsLink(_vehicle()))
    r = g.send(M.MAVLink_mission_count_message(1, 1, MISSION_CAPACITY, 0))
    assert [q.seq for q in _of(r, "MISSION_REQUEST_INT")] == [0] and _of(r, "MISSION_ACK") == []


@given(st.integers(1, 0xFFFF))  # every count MISSION_COUNT's uint16 can carry
def test_the_first_answer_to_a_count_is_a_request_or_no_space(count: int) -> None:
    sent: list[Any] = []
    proto = MissionProtocol(sent.append, lambda text: None, lambda items: None, list,
                            lambda: (3.0, 150.0), ALTITUDE_FRAMES)
    tx, rx = M.MAVLink(None, srcSystem=255, srcComponent=190), M.MAVLink(None)
    frame = bytearray(M.MAVLink_mission_count_message(1, 1, count, 0).pack(tx))
    proto.on_count(rx.decode(frame), 0.0)
    [answer] = sent
    if count <= MISSION_CAPACITY:
        assert answer.get_type() == "MISSION_REQUEST_INT" and answer.seq == 0
    else:
        assert answer.get_type() == "MISSION_ACK" and answer.type == M.MAV_MISSION_NO_SPACE


@pytest.mark.parametrize("result", [M.MAV_MISSION_OPERATION_CANCELLED, M.MAV_MISSION_ERROR])
def test_a_cancel_from_the_uploading_station_ends_the_upload(result: int) -> None:
    """Given a mission of 1 item and an upload of 3 under way (item 0 sent, item 1 asked),
    when the uploading station answers with MISSION_ACK OPERATION_CANCELLED (or another
    error), then the vehicle sends no more requests, no retries and no ACK, keeps the old
    mission, and refuses a late item as outside an upload."""
    v = _vehicle()
    g = _Gcs(GcsLink(v))
    _upload(g, MISSION[:1])
    before = v.mission
    g.send(M.MAVLink_mission_count_message(1, 1, 3, 0), now=0.0)
    assert [q.seq for q in _of(g.send(MISSION[0], now=0.1), "MISSION_REQUEST_INT")] == [1]
    r = g.send(M.MAVLink_mission_ack_message(1, 1, result, M.MAV_MISSION_TYPE_MISSION),
               now=0.2)
    assert _of(r, "MISSION_REQUEST_INT") == [] and _of(r, "MISSION_ACK") == []
    later = _ticks(g, 0.2)
    assert _of(later, "MISSION_REQUEST_INT") == [] and _of(later, "MISSION_ACK") == []
    assert v.mission is before and before is not None and len(before.items) == 1
    assert _of(g.send(MISSION[1], now=10.0), "MISSION_ACK")[0].type == M.MAV_MISSION_DENIED


def test_acks_that_do_not_cancel_this_upload_change_nothing() -> None:
    """An ACCEPTED from the uploader, a cancel from another station and a cancel of another
    mission type leave the upload going: its next item completes it."""
    v = _vehicle()
    link = GcsLink(v)
    g, other = _Gcs(link), _Gcs(link, sysid=254)
    g.send(M.MAVLink_mission_count_message(1, 1, 2, 0), now=0.0)
    g.send(MISSION[0], now=0.1)
    for who, result, mission_type in (
            (g, M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_TYPE_MISSION),
            (other, M.MAV_MISSION_OPERATION_CANCELLED, M.MAV_MISSION_TYPE_MISSION),
            (g, M.MAV_MISSION_OPERATION_CANCELLED, M.MAV_MISSION_TYPE_FENCE)):
        assert who.send(M.MAVLink_mission_ack_message(1, 1, result, mission_type),
                        now=0.2) == []
    r = g.send(MISSION[1], now=0.3)
    assert [a.type for a in _of(r, "MISSION_ACK")] == [M.MAV_MISSION_ACCEPTED]
    assert v.mission is not None and len(v.mission.items) == 2


class _Station:
    """A ground station at its own address on a link shared with others (the routed API the
    autopilot process uses): what it receives is what is routed to its address."""

    def __init__(self, link: GcsLink, addr: tuple[str, int], sysid: int = 255) -> None:
        self.link, self.addr = link, addr
        self.tx = M.MAVLink(None, srcSystem=sysid, srcComponent=190)

    def send(self, msg: Any, now: float) -> list[Any]:
        return _delivered(self.link.on_datagram_routed(bytes(msg.pack(self.tx)), now,
                                                       self.addr))


def _delivered(routes: list[Any]) -> list[Any]:
    """(address or None = every station, message) of each routed frame."""
    rx = M.MAVLink(None)
    return [(r.to, m) for r in routes for f in r.frames for m in (rx.parse_buffer(f) or [])]


def _routed_ticks(link: GcsLink, t0: float, t1: float) -> list[tuple[Any, Any]]:
    out: list[tuple[Any, Any]] = []
    t = t0
    while t < t1:
        t += 0.05
        out += [(to, m) for to, m in _delivered(link.routed_telemetry(t))
                if m.get_type() in ("MISSION_REQUEST_INT", "MISSION_ACK")]
    return out


@pytest.mark.parametrize("same_ids", [False, True])
def test_upload_retries_go_to_the_uploader_whoever_spoke_last(same_ids: bool) -> None:
    """Given station A's upload waiting for item 1, when station B (another address; with
    other or the same system/component ids) sends mission messages (a download, a refused
    count, a stray item, a cancel), then every retry and the timeout's CANCELLED go to A
    alone, B's messages neither feed nor end A's upload, and A's late item completes it.
    (Before: any mission message moved the retries to its sender's address.)"""
    v = _vehicle()
    link = GcsLink(v)
    a = _Station(link, ("127.0.0.1", 14550))
    b = _Station(link, ("127.0.0.1", 14551), sysid=255 if same_ids else 254)
    a.send(M.MAVLink_mission_count_message(1, 1, 2, 0), now=0.0)
    a.send(MISSION[0], now=0.1)
    replies = b.send(M.MAVLink_mission_request_list_message(1, 1, 0), now=0.2)
    replies += b.send(M.MAVLink_mission_count_message(1, 1, MISSION_CAPACITY + 1, 0), now=0.3)
    replies += b.send(MISSION[1], now=0.4)  # not B's upload: refused, not taken for A's
    replies += b.send(M.MAVLink_mission_ack_message(
        1, 1, M.MAV_MISSION_OPERATION_CANCELLED, M.MAV_MISSION_TYPE_MISSION), now=0.45)
    assert {to for to, _ in replies} == {b.addr}
    assert [m.type for _, m in replies if m.get_type() == "MISSION_ACK"] == [
        M.MAV_MISSION_NO_SPACE, M.MAV_MISSION_DENIED]
    retries = _routed_ticks(link, 0.45, 0.1 + REQUEST_TIMEOUT_S * 2.5)
    assert [(to, m.seq) for to, m in retries] == [(a.addr, 1), (a.addr, 1)]
    done = a.send(MISSION[1], now=4.0)
    assert [(to, m.type) for to, m in done if m.get_type() == "MISSION_ACK"] == [
        (a.addr, M.MAV_MISSION_ACCEPTED)]
    assert v.mission is not None and len(v.mission.items) == 2
    # a second upload by A that B interrupts with its own messages times out towards A
    a.send(M.MAVLink_mission_count_message(1, 1, 3, 0), now=5.0)
    b.send(M.MAVLink_mission_request_list_message(1, 1, 0), now=5.1)
    end = _routed_ticks(link, 5.1, 5.0 + REQUEST_TIMEOUT_S * (REQUEST_RETRIES + 2))
    assert {to for to, _ in end} == {a.addr}
    assert [m.type for _, m in end if m.get_type() == "MISSION_ACK"] == [
        M.MAV_MISSION_OPERATION_CANCELLED]
    assert len(v.mission.items) == 2  # the old mission kept


def _items() -> list[Item]:
    return [Item.from_msg(m) for m in MISSION]


def test_advance_enters_waypoints_with_the_time_to_fly_there() -> None:
    """At x = 0 m and 25 m/s, waypoint 0 (500 m ahead, 40 m) is a 20 s move."""
    p, moves, reached = advance(_items(), Progress(), 0.0, 0.0, V_M_S, 50.0, 1.0)
    assert moves == [(40.0, pytest.approx(20.0, abs=1e-3))] and reached == [] and p.item == 0
    p, moves, reached = advance(_items(), p, 20.0, 500.01, V_M_S, 40.0, 1.0)
    assert reached == [0] and moves == [(20.0, pytest.approx(40.0, abs=1e-3))]  # 1000 m


def test_loiter_time_holds_then_change_altitude() -> None:
    items = _items()
    p = Progress(2)
    p, moves, reached = advance(items, p, 100.0, 1500.0, V_M_S, 20.0, 1.0)
    assert reached == [] and p.hold_until_s == pytest.approx(130.0)
    p, moves, reached = advance(items, p, 129.9, 4000.0, V_M_S, 20.0, 1.0)
    assert reached == []
    p, moves, reached = advance(items, p, 130.0, 4000.0, V_M_S, 20.0, 1.0)
    assert reached == [2, 3] and moves == [(30.0, pytest.approx(10.0))]
    assert p.item == 4  # complete


def test_height_profile() -> None:
    got = [c for xh in height_profile(_items(), 0.0, 50.0) for c in xh]
    assert got == pytest.approx([500.0, 40.0, 1500.0, 20.0, 1500.0, 20.0, 1500.0, 30.0],
                                abs=0.01)


def test_auto_flies_the_uploaded_mission_along_the_track() -> None:
    """Closed on the reference (the aircraft at h_d exactly, 25 m/s): the height is each
    waypoint's when abreast of it, then the hold, then 30 m; MISSION_ITEM_REACHED each."""
    v = _vehicle()
    link = GcsLink(v)
    g = _Gcs(link)
    _upload(g, MISSION)
    reached: list[int] = []
    h_at: dict[float, float] = {}
    t, x, h = 1.0, 25.0, 50.0
    while t < 200.0:
        t, x = t + 0.01, x + V_M_S * 0.01
        v.step(_sensors(t, x, h))
        h = v.reference.at(t).h_m
        for wp_x in (500.0, 1500.0):
            if abs(x - wp_x) < V_M_S * 0.005:
                h_at[wp_x] = h
        if round(t * 100) % 10 == 0:
            reached += [m.seq for m in _of(g.tick(t), "MISSION_ITEM_REACHED")]
    assert h_at[500.0] == pytest.approx(40.0, abs=0.05)
    assert h_at[1500.0] == pytest.approx(20.0, abs=0.05)
    assert reached == [0, 1, 2, 3]
    assert v.reference.target_h_m == 30.0 and h == pytest.approx(30.0, abs=1e-6)
    cur = _of(g.tick(1000.0), "MISSION_CURRENT")[0]
    assert (cur.seq, cur.total, cur.mission_state) == (3, 4, M.MISSION_STATE_COMPLETE)


def test_items_reached_go_out_before_the_mission_current_that_says_complete() -> None:
    """A station that stops listening at MISSION_CURRENT COMPLETE (as tests/test_mission_peers
    does) still gets every MISSION_ITEM_REACHED: in one tick the last items are reached and
    the mission completes, and the reached items come first."""
    v = _vehicle()
    g = _Gcs(GcsLink(v))
    _upload(g, MISSION)
    t, x = 1.0, 25.0
    while v.mission is not None and 3 not in v.mission.reached:  # no ticks: all queued
        t, x = t + 0.01, x + V_M_S * 0.01
        v.step(_sensors(t, x, v.reference.at(t).h_m))
        assert t < 200.0
    kinds = [(m.get_type(), getattr(m, "seq", None), getattr(m, "mission_state", None))
             for m in g.tick(t)]
    done = kinds.index(("MISSION_CURRENT", 3, M.MISSION_STATE_COMPLETE))
    assert [s for k, s, _ in kinds[:done] if k == "MISSION_ITEM_REACHED"] == [0, 1, 2, 3]


def test_mission_current_without_a_mission() -> None:
    g = _Gcs(GcsLink(_vehicle()))
    cur = _of(g.tick(0.0), "MISSION_CURRENT")[0]
    assert (cur.total, cur.mission_state, cur.mission_mode) == (
        65535, M.MISSION_STATE_NO_MISSION, 1)


def test_guided_pauses_the_mission_and_auto_resumes_the_current_item() -> None:
    """A height command mid-mission switches to GUIDED (the mission PAUSED, its moves stop);
    AUTO again re-enters the current waypoint from where the aircraft is."""
    v = _vehicle()
    g = _Gcs(GcsLink(v))
    _upload(g, MISSION)
    t, x = 1.0, 25.0
    for _ in range(500):  # 5 s: towards waypoint 0 (40 m)
        t, x = t + 0.01, x + V_M_S * 0.01
        v.step(_sensors(t, x))
    v.command_height(45.0)
    assert v.mode == "GUIDED" and v.reference.target_h_m == 45.0
    cur = _of(g.tick(10.0), "MISSION_CURRENT")[0]
    assert (cur.seq, cur.mission_state, cur.mission_mode) == (0, M.MISSION_STATE_PAUSED, 2)
    v.step(_sensors(t + 0.01, x + 0.25))
    assert v.reference.target_h_m == 45.0  # the mission does not move it in GUIDED
    v.set_mode("AUTO")
    v.step(_sensors(t + 0.02, x + 0.5))
    assert v.reference.target_h_m == 40.0
    seg = v.reference._segments[-1]
    assert seg.duration_s == pytest.approx((500.0 - (x + 0.5)) / V_M_S, abs=0.01)
