"""Per-link, per-peer state with two real pymavlink clients on one SITL (issue 12).

Client A and client B are on different links (GCS port vs API port) and use the same MAVLink
system/component ids (pymavlink's defaults, 255/0), as two ground stations of a careless setup or
a stranger impersonating one would:

- B's SET_MESSAGE_INTERVAL(HEARTBEAT, -1) is refused (FAILED, as PX4) and B's
  SET_MESSAGE_INTERVAL(ATTITUDE, -1) only stops ATTITUDE on B's link: A keeps HEARTBEAT at 1 Hz
  and ATTITUDE at 50 Hz, B keeps HEARTBEAT.
- While A (which armed) hovers, B's force disarm (ARM_DISARM 0, 21196) is DENIED with a STATUSTEXT,
  and the vehicle stays armed at its altitude.

Every wait is bounded (MavClient timeouts, pytest-timeout).
"""

from __future__ import annotations

import time

from conftest import MavClient, mav

ACCEPTED = mav.MAV_RESULT_ACCEPTED
DENIED = mav.MAV_RESULT_DENIED
FAILED = mav.MAV_RESULT_FAILED
ATTITUDE_ID = mav.MAVLINK_MSG_ID_ATTITUDE
HEARTBEAT_ID = mav.MAVLINK_MSG_ID_HEARTBEAT


def pump_both(a: MavClient, b: MavClient, duration: float) -> None:
    """Receive on both clients (and send their heartbeats) for `duration` seconds."""
    deadline = time.monotonic() + duration
    while time.monotonic() < deadline:
        a._recv_one(0.005)
        b._recv_one(0.005)


def counts_over(a: MavClient, b: MavClient, duration: float) -> tuple[dict, dict]:
    """Messages of each type each client received over the next `duration` seconds."""
    a.drain()
    b.drain()
    a0, b0 = dict(a.counts), dict(b.counts)
    pump_both(a, b, duration)
    da = {k: v - a0.get(k, 0) for k, v in a.counts.items()}
    db = {k: v - b0.get(k, 0) for k, v in b.counts.items()}
    return da, db


def two_clients(sitl, client_factory) -> tuple[MavClient, MavClient]:
    a = client_factory(sitl.gcs_pymavlink, name="A-gcs")
    b = client_factory(sitl.api_pymavlink, name="B-api")
    a.wait_heartbeat()
    b.wait_heartbeat()
    return a, b


def test_one_clients_intervals_do_not_stop_the_other_links_telemetry(sitl, client_factory):
    a, b = two_clients(sitl, client_factory)
    ack = b.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, HEARTBEAT_ID, -1)
    assert ack.result == FAILED, f"HEARTBEAT interval: result {ack.result}"
    ack = b.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, ATTITUDE_ID, -1)
    assert ack.result == ACCEPTED, f"ATTITUDE interval: result {ack.result}"
    pump_both(a, b, 0.3)  # what was in flight before the change
    da, db = counts_over(a, b, 4.0)
    # A (GCS link): untouched, 1 Hz HEARTBEAT and 15 Hz ATTITUDE (PX4 "Normal"; scheduled on
    # simulated time at speed factor 1; the bounds leave room for a loaded machine, not for a
    # stopped stream).
    assert da.get("HEARTBEAT", 0) >= 3, f"A's HEARTBEATs in 4 s: {da.get('HEARTBEAT')}"
    assert da.get("ATTITUDE", 0) >= 45, f"A's ATTITUDEs in 4 s: {da.get('ATTITUDE')}"
    # B (API link): its own request took effect there, and its HEARTBEAT goes on.
    assert db.get("ATTITUDE", 0) == 0, f"B still gets ATTITUDE: {db.get('ATTITUDE')}"
    assert db.get("HEARTBEAT", 0) >= 3, f"B's HEARTBEATs in 4 s: {db.get('HEARTBEAT')}"
    assert db.get("GLOBAL_POSITION_INT", 0) >= 150, "B's other streams stopped too"
    # A's own request changes A's link (and B keeps what it chose).
    ack = a.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, ATTITUDE_ID, 200_000)
    assert ack.result == ACCEPTED
    pump_both(a, b, 0.3)
    da, db = counts_over(a, b, 4.0)
    assert 15 <= da.get("ATTITUDE", 0) <= 25, f"A's ATTITUDEs at 5 Hz in 4 s: {da.get('ATTITUDE')}"
    assert db.get("ATTITUDE", 0) == 0


def test_force_disarm_from_another_client_is_denied_in_a_hover(sitl, client_factory):
    b = client_factory(sitl.gcs_pymavlink, name="B-gcs")
    a = client_factory(sitl.api_pymavlink, name="A-api")
    a.wait_heartbeat()
    b.wait_heartbeat()
    a.wait_position_valid()
    ack = a.arm()
    assert ack.result == ACCEPTED, f"arm: {ack.result} {a.statustexts[-3:]}"
    a.wait_armed(True, timeout=3.0)
    ack = a.takeoff()
    assert ack.result == ACCEPTED, f"takeoff: {ack.result} {a.statustexts[-3:]}"
    a.wait_until(lambda: abs(a.relative_alt_m() - 2.5) <= 0.2, timeout=20.0, what="hover at 2.5 m")
    a.pump(2.0)
    alt0 = a.relative_alt_m()

    ack = b.command_long(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196)
    assert ack.result == DENIED, f"force disarm from B: result {ack.result}"
    b.pump(0.5)
    assert any("Force disarm denied" in t for t in b.statustexts), b.statustexts[-5:]

    # The vehicle stays armed and holds its altitude for the next 3 s.
    a.drain()
    lowest = alt0
    deadline = time.monotonic() + 3.0
    while time.monotonic() < deadline:
        m = a.recv("GLOBAL_POSITION_INT", 2.0)
        lowest = min(lowest, m.relative_alt / 1000.0)
        assert a.armed(), "the vehicle was disarmed"
    assert lowest >= alt0 - 0.2, f"fell from {alt0:.2f} m to {lowest:.2f} m"
    hb = a.recv("HEARTBEAT", 2.0, cond=lambda m: m.get_srcComponent() == 1)
    assert hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
