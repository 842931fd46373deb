"""The swarm endpoint: `octolink sitl --vehicles 200 --swarm udp:127.0.0.1:0` serves 200 vehicles
(sysids 1..200) through one UDP port, as a MAVLink router would (docs/sitl.md, "Swarm"). One
pymavlink connection reads each vehicle's own MAV_SYS_ID with PARAM_REQUEST_READ and arms each one
with COMMAND_LONG, by target system; nothing addressed to one vehicle is answered by another. MAVSDK
on the same port sees 200 autopilots. The vehicles are not flown.

The test turns the fast streams off with one broadcast SET_MESSAGE_INTERVAL (the full set is ~8,700
messages/s, more than a Python client on a loaded machine parses). The machine these run on is shared (2 cores, several builds): the SITL runs at --rate-hz 250, which
changes the physics step only (telemetry rates and timeouts are in simulated seconds)."""

from __future__ import annotations

import time

import pytest

from conftest import decode_param_value, mav
from pymavlink import mavutil
from test_ports import ReadySitl

N = 200
RATE_HZ = 250
# ATTITUDE, HIL_STATE_QUATERNION, GLOBAL_POSITION_INT, VFR_HUD, RC_CHANNELS: 39 of the 43 msgs/s.
FAST_STREAMS = (30, 115, 33, 74, 65)


@pytest.fixture(scope="module")
def swarm(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("swarm")
    s = ReadySitl(tmp, "swarm", ["--vehicles", N, "--swarm", "udp:127.0.0.1:0", "--rate-hz", RATE_HZ, "--stats"]).start()
    try:
        s.wait_ready(60.0)
        yield s
    finally:
        code = s.stop()
        log = s.log()
        assert "panicked" not in log, log
        assert code == 0, log


def collect(conn, want, timeout: float, what: str, on_msg=None):
    """Read until want() is empty-ish: on_msg(m) for every message; want() returns what is missing."""
    deadline = time.monotonic() + timeout
    last_hb = 0.0
    while want():
        now = time.monotonic()
        if now > deadline:
            missing = sorted(want())
            raise AssertionError(f"{what}: {len(missing)} missing after {timeout} s, e.g. {missing[:10]}")
        if now - last_hb > 1.0:
            conn.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            last_hb = now
        m = conn.recv_match(blocking=True, timeout=0.05)
        if m is not None and on_msg is not None:
            on_msg(m)


def pump(conn, seconds: float, on_msg):
    """Read (and heart-beat) for `seconds`."""
    end = time.monotonic() + seconds
    collect(conn, lambda: time.monotonic() < end, seconds + 5.0, "pump", on_msg)


def pump(conn, seconds: float, on_msg):
    """Read (and heart-beat) for `seconds`."""
    end = time.monotonic() + seconds
    collect(conn, lambda: time.monotonic() < end, seconds + 5.0, "pump", on_msg)


def test_200_vehicles_on_one_port_answer_their_own_sysid_and_arm(swarm):
    info = swarm.info
    sw = info["swarm"]
    assert sw["sysids"] == list(range(1, N + 1))
    assert sw["pymavlink_url"] == f"udpout:127.0.0.1:{sw['port']}"
    assert all(v["api_port"] == sw["port"] for v in info["vehicles"])
    conn = mavutil.mavlink_connection(sw["pymavlink_url"], source_system=255, source_component=190)
    try:
        seen_hb: dict[int, object] = {}
        answers: dict[int, list] = {k: [] for k in range(1, N + 1)}
        acks: dict[int, list] = {k: [] for k in range(1, N + 1)}
        foreign = []

        def on_msg(m):
            t, src = m.get_type(), m.get_srcSystem()
            if t == "HEARTBEAT" and m.get_srcComponent() == 1:
                seen_hb[src] = m
            elif t == "PARAM_VALUE" and m.param_id == "MAV_SYS_ID":
                (answers.get(src) if src in answers else foreign).append(m)
            elif t == "COMMAND_ACK" and m.command == mav.MAV_CMD_COMPONENT_ARM_DISARM:
                (acks.get(src) if src in acks else foreign).append(m)

        # A broadcast command (target 0) reaches every vehicle: turn the fast streams off, so this
        # one Python client keeps up with 200 vehicles on a loaded machine (their full Normal set is
        # ~8,700 messages/s; docs/performance.md).
        for _ in range(2):
            for msg_id in FAST_STREAMS:
                conn.mav.command_long_send(0, 0, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, -1, 0, 0, 0, 0, 0)
        # Every vehicle's telemetry reaches the one peer.
        collect(conn, lambda: set(range(1, N + 1)) - set(seen_hb), 60.0, "HEARTBEAT from every sysid", on_msg)
        assert not set(seen_hb) - set(range(1, N + 1)), sorted(seen_hb)
        # PARAM_REQUEST_READ by target system: each vehicle answers with its own MAV_SYS_ID.
        for k in range(1, N + 1):
            conn.mav.param_request_read_send(k, 1, b"MAV_SYS_ID", -1)
        collect(conn, lambda: {k for k, a in answers.items() if not a}, 30.0, "PARAM_VALUE MAV_SYS_ID", on_msg)
        pump(conn, 0.5, on_msg)  # late duplicates would arrive now
        for k, a in answers.items():
            assert decode_param_value(a[0]) == k, (k, a[0])
            assert len(a) == 1, f"sysid {k} answered {len(a)} times one request addressed to it"
        # Arm each by target system (preflight checks may need a moment: retry on refusal).
        def missing_arm():
            return {k for k in range(1, N + 1)
                    if not any(a.result == mav.MAV_RESULT_ACCEPTED for a in acks[k])}

        deadline = time.monotonic() + 60.0
        while missing_arm():
            results = sorted({a.result for k in missing_arm() for a in acks[k]})
            assert time.monotonic() < deadline, f"not armed: {sorted(missing_arm())[:10]}, results {results}"
            for k in missing_arm():
                conn.mav.command_long_send(k, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
            pump(conn, 1.0, on_msg)
        # Their heartbeats say armed (each its own: arming one did not arm another before).
        seen_hb.clear()
        collect(conn, lambda: {k for k in range(1, N + 1)
                               if not (k in seen_hb and seen_hb[k].base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)},
                20.0, "armed HEARTBEAT", on_msg)
        assert not foreign, foreign[:3]
        # Broadcast (target 0) reaches every vehicle: disarm all with one frame.
        for a in acks.values():
            a.clear()
        conn.mav.command_long_send(0, 0, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 0, 0, 0, 0, 0, 0)
        collect(conn, lambda: {k for k, a in acks.items() if not a}, 20.0, "disarm ACK from every sysid", on_msg)
        assert all(a[0].result == mav.MAV_RESULT_ACCEPTED for a in acks.values())
    finally:
        conn.close()


def test_mavsdk_sees_every_autopilot_on_the_swarm_port(swarm):
    pytest.importorskip("mavsdk")
    from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk

    m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        assert m.add_any_connection(swarm.info["swarm"]["mavsdk_url"]) == ConnectionResult.SUCCESS
        deadline = time.monotonic() + 30
        while True:
            ids = sorted(s.get_system_id() for s in m.get_systems() if s.has_autopilot())
            if ids == list(range(1, N + 1)):
                break
            assert time.monotonic() < deadline, f"MAVSDK sees {len(ids)} autopilots: {ids[:5]}..."
            time.sleep(0.2)
    finally:
        m.destroy()
