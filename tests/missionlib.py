"""Helpers for the mission, failsafe and multi-vehicle tests: the MAVLink mission protocol done by
hand with pymavlink (upload, download, with hooks to misbehave), and local-NED <-> geodetic
conversion (the azimuthal equidistant projection PX4 and `sitl/src/mavlink/geo.rs` use).

Not a test module; imported by tests/test_mission_*.py, test_failsafe_*.py, test_multi_vehicle.py.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field

from conftest import HOME, MavTimeout, mav

EARTH_RADIUS_M = 6_371_000.0

# MAV_MISSION_RESULT
MISSION_ACCEPTED = 0
MISSION_ERROR = 1
MISSION_UNSUPPORTED_FRAME = 2
MISSION_UNSUPPORTED = 3
MISSION_NO_SPACE = 4
MISSION_INVALID_PARAM1 = 6
MISSION_INVALID_PARAM5_X = 10
MISSION_INVALID_PARAM7 = 12
MISSION_INVALID_SEQUENCE = 13
MISSION_OPERATION_CANCELLED = 15

# MISSION_STATE
STATE_NO_MISSION = 1
STATE_NOT_STARTED = 2
STATE_ACTIVE = 3
STATE_PAUSED = 4
STATE_COMPLETE = 5


def ned_to_geodetic(n_m: float, e_m: float, origin=HOME) -> tuple[float, float]:
    """(lat, lon) deg of local (north, east) m about `origin` (lat, lon, alt)."""
    lat0, lon0 = math.radians(origin[0]), math.radians(origin[1])
    x, y = n_m / EARTH_RADIUS_M, e_m / EARTH_RADIUS_M
    c = math.hypot(x, y)
    if c == 0:
        return origin[0], origin[1]
    sc, cc = math.sin(c), math.cos(c)
    lat = math.asin(cc * math.sin(lat0) + x * sc * math.cos(lat0) / c)
    lon = lon0 + math.atan2(y * sc, c * math.cos(lat0) * cc - x * math.sin(lat0) * sc)
    return math.degrees(lat), math.degrees(lon)


def geodetic_to_ned(lat: float, lon: float, origin=HOME) -> tuple[float, float]:
    """Local (north, east) m of (lat, lon) deg about `origin`."""
    lat0, lon0 = math.radians(origin[0]), math.radians(origin[1])
    la, lo = math.radians(lat), math.radians(lon)
    dlon = lo - lon0
    arg = max(-1.0, min(1.0, math.sin(lat0) * math.sin(la) + math.cos(lat0) * math.cos(la) * math.cos(dlon)))
    c = math.acos(arg)
    k = c / math.sin(c) if abs(c) > 1e-12 else 1.0
    n = k * (math.cos(lat0) * math.sin(la) - math.sin(lat0) * math.cos(la) * math.cos(dlon)) * EARTH_RADIUS_M
    e = k * math.cos(la) * math.sin(dlon) * EARTH_RADIUS_M
    return n, e


def horizontal_distance_m(lat1, lon1, lat2, lon2) -> float:
    n, e = geodetic_to_ned(lat2, lon2, (lat1, lon1, 0.0))
    return math.hypot(n, e)


@dataclass
class Item:
    """One MISSION_ITEM_INT as a test writes it."""

    command: int
    frame: int = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    params: tuple = (0.0, 0.0, 0.0, math.nan)
    x: int = 0
    y: int = 0
    z: float = 0.0
    autocontinue: int = 1
    current: int = 0
    mission_type: int = 0

    def fields(self):
        return (self.frame, self.command, self.current, self.autocontinue, *self.params, self.x, self.y, self.z)


def waypoint(n_m: float, e_m: float, alt_m: float, hold_s: float = 0.0, radius_m: float = 0.0,
             origin=HOME) -> Item:
    lat, lon = ned_to_geodetic(n_m, e_m, origin)
    return Item(mav.MAV_CMD_NAV_WAYPOINT, params=(hold_s, radius_m, 0.0, math.nan),
                x=round(lat * 1e7), y=round(lon * 1e7), z=alt_m)


def rtl_item() -> Item:
    return Item(mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, frame=mav.MAV_FRAME_MISSION, params=(0.0, 0.0, 0.0, 0.0))


@dataclass
class UploadResult:
    ack: object
    requests: list = field(default_factory=list)  # (type, seq, monotonic time) of every request seen
    statustexts: list = field(default_factory=list)


def send_item(c, seq: int, it: Item) -> None:
    c.mav.mission_item_int_send(
        c.target_system, c.target_component, seq, it.frame, it.command, it.current, it.autocontinue,
        it.params[0], it.params[1], it.params[2], it.params[3], it.x, it.y, it.z, it.mission_type,
    )


def upload(c, items: list[Item], mission_type: int = 0, timeout: float = 5.0, count: int | None = None,
           on_request=None) -> UploadResult:
    """Upload `items` by hand: MISSION_COUNT, answer every request, return the MISSION_ACK.
    `on_request(seq, msg)` may return "skip" (do not answer), "cancel" (send MISSION_ACK
    OPERATION_CANCELLED and stop) or None (answer)."""
    c.drain()
    n0 = len(c.statustexts)
    res = UploadResult(ack=None)
    c.mav.mission_count_send(c.target_system, c.target_component, len(items) if count is None else count,
                             mission_type)
    deadline = time.monotonic() + timeout
    while True:
        left = deadline - time.monotonic()
        m = c.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], max(0.05, left),
                   what="mission request or ack")
        if m.get_type() == "MISSION_ACK":
            res.ack = m
            res.statustexts = c.statustexts[n0:]
            return res
        res.requests.append((m.get_type(), m.seq, m._t))
        action = on_request(m.seq, m) if on_request else None
        if action == "skip":
            continue
        if action == "cancel":
            c.mav.mission_ack_send(c.target_system, c.target_component, mav.MAV_MISSION_OPERATION_CANCELLED,
                                   mission_type)
            c.pump(0.3)
            res.statustexts = c.statustexts[n0:]
            return res
        if m.seq < len(items):
            send_item(c, m.seq, items[m.seq])


def download(c, mission_type: int = 0, timeout: float = 5.0, use_int: bool = True):
    """REQUEST_LIST -> COUNT -> REQUEST_INT (or REQUEST) each -> items -> ACK. Returns (count msg, items)."""
    c.drain()
    c.mav.mission_request_list_send(c.target_system, c.target_component, mission_type)
    cnt = c.recv("MISSION_COUNT", timeout, cond=lambda m: m.mission_type == mission_type, what="MISSION_COUNT")
    items = []
    want = "MISSION_ITEM_INT" if use_int else "MISSION_ITEM"
    for seq in range(cnt.count):
        if use_int:
            c.mav.mission_request_int_send(c.target_system, c.target_component, seq, mission_type)
        else:
            c.mav.mission_request_send(c.target_system, c.target_component, seq, mission_type)
        items.append(c.recv(want, timeout, cond=lambda m, s=seq: m.seq == s, what=f"{want} {seq}"))
    if cnt.count:
        c.mav.mission_ack_send(c.target_system, c.target_component, mav.MAV_MISSION_ACCEPTED, mission_type)
    return cnt, items


def same_item(got, want: Item) -> bool:
    def eq(a, b):
        return (math.isnan(a) and math.isnan(b)) or a == b

    return (
        got.command == want.command
        and got.frame == want.frame
        and got.autocontinue == want.autocontinue
        and got.x == want.x
        and got.y == want.y
        and eq(got.z, want.z)
        and all(eq(a, b) for a, b in zip((got.param1, got.param2, got.param3, got.param4), want.params))
    )


def wait_for(pred, timeout: float, what: str, period: float = 0.05):
    deadline = time.monotonic() + timeout
    while True:
        v = pred()
        if v:
            return v
        if time.monotonic() > deadline:
            raise MavTimeout(f"timed out after {timeout} s waiting for {what}")
        time.sleep(period)


class MavsdkDrone:
    """A MAVSDK 4 instance connected to one vehicle, with the plugins the mission tests use and a
    record of the mission progress (current, total) it reported. Imports mavsdk lazily."""

    def __init__(self, url: str, timeout_s: float = 15.0):
        from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk
        from mavsdk.plugins.action import Action
        from mavsdk.plugins.mission import Mission
        from mavsdk.plugins.param import Param
        from mavsdk.plugins.telemetry import Telemetry

        self.mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        r = self.mavsdk.add_any_connection(url)
        assert r == ConnectionResult.SUCCESS, f"add_any_connection({url}): {r!r}"
        self.system = self.mavsdk.first_autopilot(timeout_s)
        assert self.system is not None, f"MAVSDK discovered no autopilot on {url}"
        self.action = Action(self.system)
        self.telemetry = Telemetry(self.system)
        self.mission = Mission(self.system)
        self.param = Param(self.system)
        self.progress = []
        self._lock = threading.Lock()
        self.mission.subscribe_mission_progress(self._on_progress)

    def _on_progress(self, p, _user_data=None):
        with self._lock:
            if not self.progress or self.progress[-1] != (p.current, p.total):
                self.progress.append((p.current, p.total))

    def close(self):
        self.mavsdk.destroy()
