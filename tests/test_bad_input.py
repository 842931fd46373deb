"""Bad input: NaN and out-of-range command parameters, unknown commands, commands in the wrong
state, NaN setpoints, foreign-addressed frames and a garbage flood on both ports. The vehicle
answers with the right ACK codes (or drops the input), never panics, and keeps flying.

Decisions checked here (see docs/px4-mavlink-compat.md):
- NaN in a parameter the command needs, or an out-of-range value: DENIED, nothing changes.
- Unknown command: UNSUPPORTED. Unknown PX4 mode in DO_SET_MODE: TEMPORARILY_REJECTED; a
  SET_MESSAGE_INTERVAL that fails: FAILED (PX4's codes, docs/commands.md).
- Arming an armed vehicle is a no-op that PX4 answers ACCEPTED (TRANSITION_NOT_CHANGED); so is
  disarming a disarmed one. Disarming in the air without force is refused.
- Exactly one COMMAND_ACK per COMMAND_LONG copy.
"""

import math
import os
import random
import socket
import threading
import time

import pytest

from conftest import PX4_MODE, TRUE_STATE, ack_str, mav, mavutil

NAN = math.nan
ACCEPTED = mav.MAV_RESULT_ACCEPTED
DENIED = mav.MAV_RESULT_DENIED
UNSUPPORTED = mav.MAV_RESULT_UNSUPPORTED
FAILED = mav.MAV_RESULT_FAILED
TEMPORARILY_REJECTED = mav.MAV_RESULT_TEMPORARILY_REJECTED
REFUSED = (mav.MAV_RESULT_TEMPORARILY_REJECTED, mav.MAV_RESULT_DENIED)


def assert_result(ack, want, what):
    want = want if isinstance(want, tuple) else (want,)
    assert ack.result in want, f"{what}: {ack_str(ack)}, want {[mav.enums['MAV_RESULT'][w].name for w in want]}"


def test_bad_commands_on_the_ground(sitl, api):
    api.wait_position_valid()
    c = api.command_long

    # ARM_DISARM with NaN p1 (required): DENIED, still disarmed.
    assert_result(c(mav.MAV_CMD_COMPONENT_ARM_DISARM, NAN), DENIED, "ARM_DISARM p1=NaN")
    # Out of range p1 (only 0 and 1 mean something).
    assert_result(c(mav.MAV_CMD_COMPONENT_ARM_DISARM, 5), DENIED, "ARM_DISARM p1=5")
    assert_result(c(mav.MAV_CMD_COMPONENT_ARM_DISARM, -1), DENIED, "ARM_DISARM p1=-1")
    assert_result(c(mav.MAV_CMD_COMPONENT_ARM_DISARM, math.inf), DENIED, "ARM_DISARM p1=inf")
    api.pump(1.2)
    assert not api.armed(), "armed by a bad ARM_DISARM"

    # DO_SET_MODE with NaN main mode, or a main mode that does not exist.
    base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert_result(c(mav.MAV_CMD_DO_SET_MODE, base, NAN, 0), DENIED, "DO_SET_MODE p2=NaN")
    assert_result(c(mav.MAV_CMD_DO_SET_MODE, NAN, 3, 0), DENIED, "DO_SET_MODE p1=NaN")
    assert_result(c(mav.MAV_CMD_DO_SET_MODE, base, 99, 0), TEMPORARILY_REJECTED, "DO_SET_MODE p2=99")
    api.pump(1.2)
    assert api.custom_mode() == PX4_MODE["LOITER"], f"mode changed by a bad DO_SET_MODE: {api.mode_name()}"

    # Unknown commands.
    for cmd in (31999, 42424, mav.MAV_CMD_DO_SET_SERVO):
        assert_result(c(cmd, 1, 2, 3), UNSUPPORTED, f"command {cmd}")

    # The ACK is addressed to us (COMMAND_ACK target_system/target_component extensions).
    ack = c(31999)
    assert (ack.target_system, ack.target_component) == (255, 0), (
        f"COMMAND_ACK target ({ack.target_system}, {ack.target_component}), want our (255, 0)"
    )
    assert ack._latency < 0.5, f"ACK after {ack._latency:.3f} s (MAVSDK retries after 0.5 s)"

    # Takeoff while disarmed: ACCEPTED and Takeoff mode, as PX4 (arming would take off); back to Hold.
    ack = c(mav.MAV_CMD_NAV_TAKEOFF, NAN, NAN, NAN, NAN, NAN, NAN, NAN)
    assert_result(ack, ACCEPTED, "NAV_TAKEOFF while disarmed")
    api.wait_mode("TAKEOFF")
    assert not api.armed()
    assert_result(api.set_mode("LOITER"), ACCEPTED, "back to Hold")
    # Disarm while disarmed: PX4 no-op, ACCEPTED.
    assert_result(c(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0), ACCEPTED, "disarm while disarmed")

    # SET_MESSAGE_INTERVAL with NaN message id: FAILED (PX4); REQUEST_MESSAGE of NaN: DENIED.
    assert_result(c(mav.MAV_CMD_SET_MESSAGE_INTERVAL, NAN, 1e6), FAILED, "SET_MESSAGE_INTERVAL p1=NaN")
    assert_result(c(mav.MAV_CMD_REQUEST_MESSAGE, NAN), DENIED, "REQUEST_MESSAGE p1=NaN")

    # MAVSDK-style NaN "not set" parameters are fine where allowed: REQUEST_MESSAGE 148 p2..p7 NaN.
    ack = c(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, NAN, NAN, NAN, NAN, NAN, NAN)
    assert_result(ack, ACCEPTED, "REQUEST_MESSAGE AUTOPILOT_VERSION with NaN extras")
    av = api.recv("AUTOPILOT_VERSION", 3.0)
    assert av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    assert av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT

    # Exactly one ACK per copy; a command with confirmation > 0 (a retransmission) is acked too.
    n_before = len(api.acks)
    api.send_command_long(42424, 0, 0)
    api.send_command_long(42424, 0, 0, confirmation=1)
    api.pump(1.5)
    acks = [a for a in api.acks[n_before:] if a.command == 42424]
    assert len(acks) == 2, f"{len(acks)} ACKs for 2 copies of command 42424"

    # Still alive and untouched.
    api.pump(1.2)
    assert not api.armed() and api.custom_mode() == PX4_MODE["LOITER"]
    assert api.param_read("MAV_SYS_ID").param_id == "MAV_SYS_ID"


def test_nan_takeoff_altitude_and_arm_in_invalid_state(sitl, api):
    """Arming is refused in a mode that does not allow it (Land), accepted otherwise; NAV_TAKEOFF p7
    NaN means MIS_TAKEOFF_ALT; arming while flying is a no-op ACCEPTED."""
    api.wait_position_valid()
    # Land mode on the ground: arming refused (PX4 refuses arming in Land / Return).
    ack = api.set_mode("LAND")
    if ack.result == ACCEPTED:
        api.wait_mode("LAND", 3.0)
        assert_result(api.arm(), REFUSED, "arm in AUTO.LAND")
        api.pump(1.2)
        assert not api.armed()
        assert_result(api.set_mode("LOITER"), ACCEPTED, "back to Hold")
        api.wait_mode("LOITER", 3.0)

    api.arm_and_takeoff(expect_alt=2.5)
    p0 = api.local_position()

    # Arming again while flying: PX4 answers ACCEPTED (no change); nothing happens.
    ack = api.arm()
    assert_result(ack, ACCEPTED, "arm while armed and flying")
    # Disarm in the air without force: refused, keeps flying.
    ack = api.disarm()
    assert_result(ack, REFUSED, "disarm in the air without force")
    # Takeoff again in the air: must not descend (target is the higher of the two).
    ack = api.takeoff()
    api.pump(2.0)
    assert api.armed(), "disarmed in the air"
    lp = api.local_position()
    assert math.dist((lp.x, lp.y, lp.z), (p0.x, p0.y, p0.z)) < 0.2, "moved after no-op commands"

    # Takeoff to an AMSL altitude below home: refused or ignored, never a descent into the ground.
    ack = api.takeoff(amsl_alt=100.0)
    api.pump(2.0)
    lp = api.local_position()
    assert -lp.z > 2.2, f"descended after NAV_TAKEOFF p7=100 m AMSL: z {lp.z}"


def test_nan_offboard_setpoints_are_ignored(sitl, api):
    api.arm_and_takeoff()
    lp = api.local_position()
    yaw = api.yaw_rad()
    x0, y0, z0 = lp.x, lp.y, lp.z
    api.stream_position(x0, y0, z0, yaw)
    api.pump(0.5)
    assert_result(api.set_mode("OFFBOARD"), ACCEPTED, "OFFBOARD")
    api.wait_mode("OFFBOARD")

    # Move 2 m north with a good setpoint, then send NaN setpoints in used fields among good ones.
    api.stream_position(x0 + 2.0, y0, z0, yaw)
    api.wait_reach(x0 + 2.0, y0, z0, 0.15, 10.0, "good target")
    api.pump(1.0)

    bad_msgs = [
        api.position_target_msg(NAN, y0, z0, yaw),  # NaN x
        api.position_target_msg(x0, NAN, NAN, yaw),
        api.position_target_msg(x0 - 3, y0, z0, NAN),  # NaN yaw (used by mask 2552)
        api.position_target_msg(math.inf, y0, z0, yaw),
        api.position_target_msg(0, 0, 0, yaw, type_mask=2503, vx=NAN, vy=0, vz=0),  # NaN velocity
        api.position_target_msg(0, 0, 0, yaw, type_mask=2503, vx=1e9, vy=NAN, vz=0),
    ]
    i = [0]

    def next_bad():
        i[0] += 1
        return bad_msgs[i[0] % len(bad_msgs)]

    # Only bad setpoints for a while, but within COM_OF_LOSS_T the good stream resumes...
    api.stop_stream("setpoint")
    api.start_stream("bad", next_bad, 50.0)
    t0 = time.monotonic()
    max_dev = 0.0
    while time.monotonic() - t0 < 0.6:
        m = api.recv("LOCAL_POSITION_NED", 1.0)
        max_dev = max(max_dev, math.dist((m.x, m.y, m.z), (x0 + 2.0, y0, z0)))
    api.stream_position(x0 + 2.0, y0, z0, yaw)
    # ...and interleaved with good ones for 3 s.
    t0 = time.monotonic()
    while time.monotonic() - t0 < 3.0:
        m = api.recv("LOCAL_POSITION_NED", 1.0)
        max_dev = max(max_dev, math.dist((m.x, m.y, m.z), (x0 + 2.0, y0, z0)))
    api.stop_stream("bad")
    assert max_dev < 0.15, f"NaN setpoints moved the vehicle: max deviation {max_dev:.3f} m"
    assert api.custom_mode() == PX4_MODE["OFFBOARD"], api.mode_name()
    assert api.armed()

    # NaN-only setpoints do not keep OFFBOARD alive: after COM_OF_LOSS_T it goes to Hold, in place.
    api.stop_stream("setpoint")
    api.start_stream("bad", next_bad, 20.0)
    api.wait_mode("LOITER", timeout=api.param_value("COM_OF_LOSS_T") + 3.0)
    api.stop_stream("bad")
    lp = api.local_position()
    assert math.dist((lp.x, lp.y, lp.z), (x0 + 2.0, y0, z0)) < 0.3, "Hold after offboard loss moved away"


def test_foreign_addressed_commands_are_dropped(sitl, api):
    """Commands for another system id must not be executed (nor acked)."""
    api.arm_and_takeoff()
    lp0 = api.local_position()
    n_acks = len(api.acks)
    for _ in range(3):
        api.mav.command_long_send(99, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 0, 21196, 0, 0, 0, 0, 0)
        api.mav.command_long_send(99, 1, mav.MAV_CMD_NAV_LAND, 0, 0, 0, 0, NAN, 0, 0, 0)
        api.mav.param_set_send(99, 1, b"MIS_TAKEOFF_ALT", 9.0, mav.MAV_PARAM_TYPE_REAL32)
        api.pump(0.3)
    api.pump(1.5)
    assert api.armed(), "a force-disarm addressed to system 99 disarmed system 1"
    assert api.custom_mode() == PX4_MODE["LOITER"], f"mode changed by a foreign command: {api.mode_name()}"
    assert len(api.acks) == n_acks, f"ACKs for foreign commands: {api.acks[n_acks:]}"
    assert abs(api.param_value("MIS_TAKEOFF_ALT") - 2.5) < 1e-6
    lp = api.local_position()
    assert math.dist((lp.x, lp.y, lp.z), (lp0.x, lp0.y, lp0.z)) < 0.1


# ------------------------------------------------------------------------------------------------
# Garbage flood
# ------------------------------------------------------------------------------------------------


def garbage_datagrams(rng: random.Random, valid_frame: bytes):
    """An endless mix of junk: random bytes, MAVLink-looking headers with bad CRCs, truncated and
    bit-flipped copies of a valid frame, oversized and empty datagrams, unknown message ids."""
    kinds = 8
    while True:
        k = rng.randrange(kinds)
        if k == 0:
            yield os.urandom(rng.randrange(1, 300))
        elif k == 1:  # v2 header, random payload, random CRC
            ln = rng.randrange(0, 256)
            yield bytes([0xFD, ln, 0, 0, rng.randrange(256), 255, 0]) + os.urandom(3 + ln + 2)
        elif k == 2:  # v1 header, random payload
            ln = rng.randrange(0, 256)
            yield bytes([0xFE, ln, rng.randrange(256), 255, 0, rng.randrange(256)]) + os.urandom(ln + 2)
        elif k == 3:  # truncated valid frame
            yield valid_frame[: rng.randrange(1, len(valid_frame))]
        elif k == 4:  # one flipped bit in a valid frame (CRC fails)
            b = bytearray(valid_frame)
            j = rng.randrange(len(b))
            b[j] ^= 1 << rng.randrange(8)
            yield bytes(b)
        elif k == 5:  # big datagram of magic bytes
            yield bytes([0xFD, 0xFE] * rng.randrange(100, 4000))
        elif k == 6:  # unknown message id 0xFFFFFF, v2, incompatible flags set
            yield bytes([0xFD, 4, 0xFF, 0, 1, 255, 0, 0xFF, 0xFF, 0xFF]) + os.urandom(4 + 2)
        else:  # zero-length-ish junk
            yield b"\x00" * rng.randrange(0, 3)


def flood(ports, stop: threading.Event, counter: list, valid_frame: bytes, rate_hz: float):
    rng = random.Random(12345)
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(4)]
    gen = garbage_datagrams(rng, valid_frame)
    period = 1.0 / rate_hz
    next_t = time.monotonic()
    try:
        while not stop.is_set():
            d = next(gen)
            for p in ports:
                try:
                    socks[rng.randrange(len(socks))].sendto(d, ("127.0.0.1", p))
                    counter[0] += 1
                except OSError:
                    pass
            next_t += period
            dt = next_t - time.monotonic()
            if dt > 0:
                time.sleep(dt)
    finally:
        for s in socks:
            s.close()


@pytest.mark.timeout(180)
def test_garbage_flood_while_hovering(sitl_factory, client_factory):
    # Link counters in the log; on the true state: the 0.1 m bound on the hover is below the EKF's
    # noise, and the subject is what the flood does, not the estimate.
    sitl = sitl_factory("--stats", params=TRUE_STATE)
    api = client_factory(sitl.api_pymavlink, name="api")
    api.wait_heartbeat()
    gcs = client_factory(sitl.gcs_pymavlink, name="gcs", source_component=190)
    gcs.wait_heartbeat()
    api.arm_and_takeoff()
    api.pump(2.0)  # settle in Hold

    ref = [api.local_position() for _ in range(10)]
    x0 = sum(m.x for m in ref) / len(ref)
    y0 = sum(m.y for m in ref) / len(ref)
    z0 = sum(m.z for m in ref) / len(ref)

    # A valid frame to corrupt (MAVLink 2), addressed to the vehicle: DO_SET_MODE to AUTO.LAND. Should a
    # corrupted copy ever be accepted, the mode changes and the test says so.
    enc = mavutil.mavlink.MAVLink(None, srcSystem=200, srcComponent=1)
    valid = enc.command_long_encode(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, 157, 4, 6, 0, 0, 0, 0).pack(enc)

    stop = threading.Event()
    sent = [0]
    th = threading.Thread(
        target=flood, args=([sitl.api_port, sitl.gcs_port], stop, sent, valid, 2000.0), daemon=True
    )
    flood_s = 6.0
    th.start()
    t0 = time.monotonic()
    max_dev = 0.0
    hb_api = hb_gcs = 0
    n_pos = 0
    try:
        while time.monotonic() - t0 < flood_s:
            m = api.recv(["LOCAL_POSITION_NED", "HEARTBEAT"], 2.0, what="telemetry during the flood")
            if m.get_type() == "HEARTBEAT":
                hb_api += 1
            else:
                n_pos += 1
                max_dev = max(max_dev, math.dist((m.x, m.y, m.z), (x0, y0, z0)))
            # Drain the GCS link too, counting its heartbeats.
            n0 = len(gcs.heartbeats)
            gcs.drain()
            hb_gcs += len(gcs.heartbeats) - n0
    finally:
        stop.set()
        th.join(5.0)

    print(f"flood: {sent[0]} datagrams in {flood_s} s; heartbeats api {hb_api} gcs {hb_gcs}; "
          f"{n_pos} positions, max deviation {max_dev:.4f} m")
    assert sent[0] >= 5000, f"only {sent[0]} garbage datagrams sent"
    assert sitl.alive(), "SITL died during the garbage flood"
    assert hb_api >= flood_s - 2, f"{hb_api} heartbeats on the API link in {flood_s} s of flood"
    assert hb_gcs >= flood_s - 2, f"{hb_gcs} heartbeats on the GCS link in {flood_s} s of flood"
    assert n_pos >= 10 * flood_s, f"only {n_pos} LOCAL_POSITION_NED in {flood_s} s of flood"
    assert max_dev <= 0.1, f"position moved {max_dev:.3f} m during the garbage flood (limit 0.1 m)"
    assert api.armed() and api.custom_mode() == PX4_MODE["LOITER"], f"state changed: {api.mode_name()}"

    # Still answering requests on both links. The first request may land in a receive queue still
    # full of garbage (UDP drops it), so retry as every parameter client does; report the tries.
    t_end = time.monotonic()
    for client, name in ((api, "MIS_TAKEOFF_ALT"), (gcs, "MAV_TYPE")):
        for attempt in range(1, 4):
            try:
                v = client.param_read(name, timeout=2.0)
                break
            except AssertionError:
                if attempt == 3:
                    raise
        print(f"{client.name}: PARAM_VALUE {name} after {attempt} request(s), "
              f"{time.monotonic() - t_end:.2f} s after the flood")
        assert v.param_id == name
    ack = api.command_long(31999)
    assert_result(ack, UNSUPPORTED, "unknown command after the flood")
    assert sitl.alive()
