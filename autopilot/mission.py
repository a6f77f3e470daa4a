"""Missions (issue 13 item 8): the MAVLink mission protocol without sockets, and flying one.

Three parts, each testable alone:

- ``Item`` and ``check_item``: one mission item as uploaded, and whether it means something
  here (``NAV_WAYPOINT`` with an altitude along the track, ``NAV_LOITER_TIME`` a timed hold,
  ``DO_CHANGE_ALTITUDE``; anything else is ``MAV_MISSION_UNSUPPORTED``).
- ``advance`` (pure): given the items, the progress so far and the aircraft's along-track
  position, speed and time, which items are reached and which height moves to start. The
  height to each waypoint is reached *at* the waypoint: the move lasts the time to fly there
  (distance / ground speed), or longer if the climb rate ``ALT_RATE_MAX`` needs it.
- ``MissionRunner`` (the vehicle's, sim time) and ``MissionProtocol`` (the GCS link's, wall
  time): upload MISSION_COUNT -> MISSION_REQUEST_INT ... -> MISSION_ACK with a timeout and
  retries per request (a count over ``MISSION_CAPACITY`` refused with NO_SPACE at once, an
  error MISSION_ACK from the uploading station ending it), download MISSION_REQUEST_LIST ->
  MISSION_COUNT -> MISSION_REQUEST_INT -> MISSION_ITEM_INT, MISSION_CLEAR_ALL,
  MISSION_SET_CURRENT.

Altitudes are heights above the (mean) surface, as for every command (docs/protocol.md,
"Altitude semantics"). The track runs due north, so a waypoint's latitude gives its
along-track position; lat = lon = 0 means "here".
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Hashable
from dataclasses import dataclass
from typing import Any, NamedTuple

from pymavlink.dialects.v20 import common as mavlink

from autopilot.gnss import HOME_LAT_DEG, M_PER_DEG_LAT
from autopilot.reference import HeightReference

M = mavlink
SUPPORTED = frozenset((M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LOITER_TIME,
                       M.MAV_CMD_DO_CHANGE_ALTITUDE))
REQUEST_TIMEOUT_S = 1.5
"""Upload: wall time to wait for an item before asking again."""
REQUEST_RETRIES = 5
"""Upload: requests of one item re-sent this many times before the upload is cancelled."""
MISSION_CAPACITY = 0xFFFF - 1
"""Most items a mission holds (65534): MISSION_CURRENT reports the count in the uint16
``total``, whose UINT16_MAX means "no mission" (common.xml), so a 65535th item could not be
told apart. The items live in memory (~300 B each, ~20 MB for a full mission). A larger
MISSION_COUNT is refused at once with MAV_MISSION_NO_SPACE."""
MIN_MOVE_S = 2.0


@dataclass(frozen=True)
class Item:
    """A mission item as MISSION_ITEM_INT carries it (x, y in degE7; z in m)."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float

    @staticmethod
    def from_msg(msg: Any) -> Item:
        """From MISSION_ITEM_INT, or the float MISSION_ITEM (lat/lon in degrees)."""
        if msg.get_msgId() == M.MAVLINK_MSG_ID_MISSION_ITEM:
            x, y = _deg_e7(msg.x), _deg_e7(msg.y)
        else:
            x, y = int(msg.x), int(msg.y)
        return Item(int(msg.seq), int(msg.frame), int(msg.command), int(msg.current),
                    int(msg.autocontinue), float(msg.param1), float(msg.param2),
                    float(msg.param3), float(msg.param4), x, y, float(msg.z))

    def message(self, target: tuple[int, int], as_int: bool = True) -> Any:
        """MISSION_ITEM_INT (or the float MISSION_ITEM) for a download."""
        cls = M.MAVLink_mission_item_int_message if as_int else M.MAVLink_mission_item_message
        x: float = self.x if as_int else self.x / 1e7
        y: float = self.y if as_int else self.y / 1e7
        return cls(target[0], target[1], self.seq, self.frame, self.command, self.current,
                   self.autocontinue, self.param1, self.param2, self.param3, self.param4,
                   x, y, self.z, M.MAV_MISSION_TYPE_MISSION)

    @property
    def height_m(self) -> float:
        """The height the item asks for (DO_CHANGE_ALTITUDE: param1; otherwise z)."""
        return self.param1 if self.command == M.MAV_CMD_DO_CHANGE_ALTITUDE else self.z

    @property
    def along_track_m(self) -> float | None:
        """Distance north of home (m) of the item's position; None for "here" (0, 0)."""
        if self.command == M.MAV_CMD_DO_CHANGE_ALTITUDE or (self.x == 0 and self.y == 0):
            return None
        return (self.x / 1e7 - HOME_LAT_DEG) * M_PER_DEG_LAT


def check_item(item: Item, frames: Collection[int], floor_m: float, ceil_m: float) -> int:
    """MAV_MISSION_ACCEPTED, or the MAV_MISSION_RESULT that refuses the item."""
    if item.command not in SUPPORTED:
        return int(M.MAV_MISSION_UNSUPPORTED)
    frame = (_frame(item.param2) if item.command == M.MAV_CMD_DO_CHANGE_ALTITUDE
             else item.frame)
    if frame not in frames:
        return int(M.MAV_MISSION_UNSUPPORTED_FRAME)
    h = item.height_m
    if not (math.isfinite(h) and floor_m <= h <= ceil_m):
        return int(M.MAV_MISSION_INVALID_PARAM1 if item.command == M.MAV_CMD_DO_CHANGE_ALTITUDE
                   else M.MAV_MISSION_INVALID_PARAM7)
    if item.command == M.MAV_CMD_NAV_LOITER_TIME and not (
            math.isfinite(item.param1) and item.param1 >= 0.0):
        return int(M.MAV_MISSION_INVALID_PARAM1)
    return int(M.MAV_MISSION_ACCEPTED)


# --------------------------------------------------------------------- flying (pure)
class Progress(NamedTuple):
    """Where the mission is: the current item, whether its move has started, and for a timed
    hold the sim time it ends (NaN until the hold starts)."""

    item: int = 0
    entered: bool = False
    hold_until_s: float = math.nan


class Move(NamedTuple):
    """A height move to start now: target height (m) over ``duration_s`` (s)."""

    h_m: float
    duration_s: float


def move_duration_s(dist_m: float, v_m_s: float, dh_m: float, rate_max_m_s: float) -> float:
    """Time to fly ``dist_m`` at ``v_m_s``, at least |dh| / rate_max and MIN_MOVE_S (s)."""
    fly = dist_m / v_m_s if v_m_s > 0.1 else 0.0
    return max(fly, abs(dh_m) / rate_max_m_s, MIN_MOVE_S)


def advance(items: list[Item], p: Progress, t_s: float, x_m: float, v_m_s: float,
            h_now_m: float, rate_max_m_s: float
            ) -> tuple[Progress, list[Move], list[int]]:
    """One step of the mission: (new progress, moves to start, seqs reached), in order.

    ``h_now_m`` is the reference height now (m); ``rate_max_m_s`` ALT_RATE_MAX.

    Entering an item starts its move; a waypoint is reached when the aircraft is abreast of
    it (x >= its along-track position); a loiter-time hold starts there and is reached after
    param1 seconds; DO_CHANGE_ALTITUDE is reached as soon as its move starts.
    """
    moves: list[Move] = []
    reached: list[int] = []
    index, entered, hold_until = p
    while index < len(items):
        it = items[index]
        x_it = it.along_track_m
        if x_it is None:
            x_it = x_m
        if not entered:
            dist = max(x_it - x_m, 0.0) if it.command != M.MAV_CMD_DO_CHANGE_ALTITUDE else 0.0
            moves.append(Move(it.height_m, move_duration_s(dist, v_m_s,
                                                           it.height_m - h_now_m,
                                                           rate_max_m_s)))
            h_now_m = it.height_m
            entered, hold_until = True, math.nan
        if it.command == M.MAV_CMD_NAV_WAYPOINT:
            done = x_m >= x_it
        elif it.command == M.MAV_CMD_NAV_LOITER_TIME:
            if math.isnan(hold_until) and x_m >= x_it:
                hold_until = t_s + it.param1
            done = not math.isnan(hold_until) and t_s >= hold_until
        else:
            done = True
        if not done:
            break
        reached.append(it.seq)
        index, entered = index + 1, False
    return Progress(index, entered, hold_until), moves, reached


def height_profile(items: list[Item], x0_m: float, h0_m: float
                   ) -> list[tuple[float, float]]:
    """The planned (along-track x (m), height (m)) where each item is reached, from ``x0_m``
    at ``h0_m``: the height is each waypoint's at the waypoint, a DO_CHANGE_ALTITUDE's from
    where it is reached on (reached there as soon as the climb rate allows)."""
    out: list[tuple[float, float]] = []
    x = x0_m
    for it in items:
        x_it = it.along_track_m
        if it.command != M.MAV_CMD_DO_CHANGE_ALTITUDE and x_it is not None:
            x = max(x, x_it)
        out.append((x, it.height_m))
    return out


class MissionRunner:
    """The vehicle's copy of the mission and its progress (sim time)."""

    def __init__(self, items: list[Item]) -> None:
        self.items = items
        self.progress = Progress()
        self.reached: list[int] = []  # seqs reached, not yet reported (GCS link pops them)

    @property
    def current_seq(self) -> int:
        return min(self.progress.item, len(self.items) - 1) if self.items else 0

    @property
    def complete(self) -> bool:
        return self.progress.item >= len(self.items)

    def set_current(self, seq: int) -> None:
        self.progress = Progress(seq)

    def resume(self) -> None:
        """Re-enter the current item (after GUIDED, its move starts again from here)."""
        self.progress = self.progress._replace(entered=False)

    def update(self, t_s: float, x_m: float, v_m_s: float, reference: HeightReference,
               rate_max_m_s: float) -> list[int]:
        """Advance at sim time ``t_s``; retarget ``reference``; returns the seqs reached."""
        self.progress, moves, reached = advance(self.items, self.progress, t_s, x_m, v_m_s,
                                                reference.at(t_s).h_m, rate_max_m_s)
        for mv in moves:
            dh = abs(mv.h_m - reference.at(t_s).h_m)
            reference.retarget(t_s, mv.h_m, max(dh / mv.duration_s, 1e-9),
                               min_duration_s=min(MIN_MOVE_S, mv.duration_s))
        self.reached += reached
        return reached


# ------------------------------------------------------------------ protocol (wall time)
@dataclass
class _Upload:
    partner: tuple[int, int]
    """The uploading station's (system id, component id): where its requests are addressed."""
    station: Hashable
    """Where it speaks from (the GCS link's route key, its address): retries and the
    timeout's ACK go there, and only its items and ACKs count (two stations may share ids)."""
    count: int
    items: list[Item]
    asked_at: float
    retries: int = 0

    def is_from(self, src: tuple[int, int], station: Hashable) -> bool:
        return src == self.partner and station == self.station


class MissionProtocol:
    """The vehicle's side of the mission protocol (MISSION type only; fence and rally are
    refused with MAV_MISSION_UNSUPPORTED, and download as empty)."""

    def __init__(self, send: Callable[[Any], None], say: Callable[[str], None],
                 install: Callable[[list[Item]], None], items: Callable[[], list[Item]],
                 limits: Callable[[], tuple[float, float]], frames: Collection[int],
                 station: Callable[[], Hashable] = lambda: None) -> None:
        """``send``: a message for the station being answered (in :meth:`tick`: for
        :attr:`upload_station`); ``station``: who is speaking now (the link's route key,
        e.g. its address; None for a caller with one station)."""
        self._send, self._say, self._install, self._items = send, say, install, items
        self._limits, self._frames, self._station = limits, frames, station
        self._upload: _Upload | None = None
        self.uploads = 0  # completed uploads (for tests and logs)

    @property
    def upload_station(self) -> Hashable:
        """Where the upload under way speaks from (None: no upload, or one station)."""
        return self._upload.station if self._upload is not None else None

    def _ack(self, to: tuple[int, int], result: int, mission_type: int = 0) -> None:
        self._send(M.MAVLink_mission_ack_message(to[0], to[1], result, mission_type))

    def _request(self, up: _Upload, now: float) -> None:
        up.asked_at = now
        self._send(M.MAVLink_mission_request_int_message(
            up.partner[0], up.partner[1], len(up.items), M.MAV_MISSION_TYPE_MISSION))

    def on_count(self, msg: Any, now: float) -> None:
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type != M.MAV_MISSION_TYPE_MISSION:
            self._ack(src, M.MAV_MISSION_ACCEPTED if msg.count == 0
                      else M.MAV_MISSION_UNSUPPORTED, mission_type)
            return
        if msg.count == 0:
            self._upload = None
            self._install([])
            self._ack(src, M.MAV_MISSION_ACCEPTED)
            return
        station = self._station()
        if msg.count > MISSION_CAPACITY:  # refused before any request; the old mission stays
            if self._upload is not None and self._upload.is_from(src, station):
                self._upload = None  # its new upload replaced that one, and failed
            self._say(f"mission of {msg.count} items refused: at most {MISSION_CAPACITY}")
            self._ack(src, M.MAV_MISSION_NO_SPACE)
            return
        self._upload = _Upload(src, station, int(msg.count), [], now)
        self._request(self._upload, now)

    def on_item(self, msg: Any, now: float) -> None:
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        up = self._upload
        if getattr(msg, "mission_type", 0) != M.MAV_MISSION_TYPE_MISSION:
            self._ack(src, M.MAV_MISSION_UNSUPPORTED, msg.mission_type)
            return
        if up is None or not up.is_from(src, self._station()):
            self._ack(src, M.MAV_MISSION_DENIED)  # no upload in progress with this station
            return
        if msg.seq != len(up.items):
            if msg.seq > len(up.items):
                self._request(up, now)  # ask again for the one expected
            return  # a duplicate of an item we have: ignore
        item = Item.from_msg(msg)
        result = check_item(item, self._frames, *self._limits())
        if result != M.MAV_MISSION_ACCEPTED:
            name = M.enums["MAV_CMD"].get(item.command)
            self._say(f"mission item {item.seq} refused: "
                      f"{M.enums['MAV_MISSION_RESULT'][result].name} "
                      f"({name.name if name else item.command})")
            self._upload = None
            self._ack(src, result)
            return
        up.items.append(item)
        up.retries = 0
        if len(up.items) < up.count:
            self._request(up, now)
            return
        self._upload = None
        self._install(up.items)
        self.uploads += 1
        self._say(f"mission of {len(up.items)} items accepted")
        self._ack(src, M.MAV_MISSION_ACCEPTED)

    def on_ack(self, msg: Any, now: float) -> None:
        """A MISSION_ACK from a ground station. An error from the station uploading
        (MAV_MISSION_OPERATION_CANCELLED, or any other result but ACCEPTED) ends the upload at
        once: no more requests or retries, no MISSION_ACK back (a STATUSTEXT says so), the
        old mission kept (mavlink.io mission protocol, "Canceling Operations" and
        "Errors/Completion": both ends go idle, the vehicle's mission unaltered). Any other
        MISSION_ACK (the end of a download, another station's, another mission type) changes
        nothing."""
        up = self._upload
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if up is None or not up.is_from(src, self._station()) or \
                msg.type == M.MAV_MISSION_ACCEPTED or \
                getattr(msg, "mission_type", 0) != M.MAV_MISSION_TYPE_MISSION:
            return
        self._upload = None
        result = M.enums["MAV_MISSION_RESULT"].get(msg.type)
        self._say(f"mission upload ended by the ground station at item {len(up.items)} "
                  f"({result.name if result else msg.type}); the old mission is kept")

    def tick(self, now: float) -> Hashable:
        """Re-send an unanswered item request; cancel the upload after REQUEST_RETRIES.
        Returns the uploading station (what was sent is for it alone, whoever spoke last)."""
        up = self._upload
        if up is None or now - up.asked_at < REQUEST_TIMEOUT_S:
            return None if up is None else up.station
        if up.retries >= REQUEST_RETRIES:
            self._upload = None
            self._say(f"mission upload timed out waiting for item {len(up.items)}")
            self._ack(up.partner, M.MAV_MISSION_OPERATION_CANCELLED)
            return up.station
        up.retries += 1
        self._request(up, now)
        return up.station

    def on_request_list(self, msg: Any, now: float) -> None:
        mission_type = getattr(msg, "mission_type", 0)
        n = len(self._items()) if mission_type == M.MAV_MISSION_TYPE_MISSION else 0
        self._send(M.MAVLink_mission_count_message(msg.get_srcSystem(), msg.get_srcComponent(),
                                                   n, mission_type))

    def on_request(self, msg: Any, now: float) -> None:
        """MISSION_REQUEST_INT -> MISSION_ITEM_INT; the old MISSION_REQUEST -> MISSION_ITEM."""
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        items = self._items()
        if getattr(msg, "mission_type", 0) != M.MAV_MISSION_TYPE_MISSION or \
                not 0 <= msg.seq < len(items):
            self._ack(src, M.MAV_MISSION_INVALID_SEQUENCE, getattr(msg, "mission_type", 0))
            return
        self._send(items[msg.seq].message(
            src, as_int=msg.get_msgId() == M.MAVLINK_MSG_ID_MISSION_REQUEST_INT))

    def on_clear_all(self, msg: Any, now: float) -> None:
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        mission_type = getattr(msg, "mission_type", 0)
        if mission_type in (M.MAV_MISSION_TYPE_MISSION, M.MAV_MISSION_TYPE_ALL):
            self._upload = None
            self._install([])
        self._ack(src, M.MAV_MISSION_ACCEPTED, mission_type)


def mission_current(runner: MissionRunner | None, auto: bool) -> Any:
    """MISSION_CURRENT: seq, total (UINT16_MAX: no mission), state, mode (1 in mission mode,
    2 suspended)."""
    mode = 1 if auto else 2
    if runner is None or not runner.items:
        return M.MAVLink_mission_current_message(0, 0xFFFF, M.MISSION_STATE_NO_MISSION, mode)
    if runner.complete:
        state = M.MISSION_STATE_COMPLETE
    elif not auto:
        started = runner.progress.item > 0 or runner.progress.entered
        state = M.MISSION_STATE_PAUSED if started else M.MISSION_STATE_NOT_STARTED
    else:
        state = M.MISSION_STATE_ACTIVE
    return M.MAVLink_mission_current_message(runner.current_seq, len(runner.items), state,
                                             mode)


def _frame(param: float) -> int:
    return int(param) if math.isfinite(param) and param == int(param) else -1


def _deg_e7(deg: float) -> int:
    return int(round(deg * 1e7)) if math.isfinite(deg) else 0


__all__ = ["Item", "MissionProtocol", "MissionRunner", "Move", "Progress", "advance",
           "check_item", "height_profile", "mission_current", "move_duration_s"]
