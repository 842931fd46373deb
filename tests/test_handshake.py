"""What QGroundControl does at connect, with real pymavlink over UDP on the GCS link: HEARTBEAT
(base_mode as PX4), AUTOPILOT_VERSION (capability bits), PROTOCOL_VERSION (both ways QGC asks),
the parameter list starting with _HASH_CHECK and QGC's cache check (hash computed here as QGC
does, then PARAM_SET _HASH_CHECK stops the list), unknown parameters answered as PX4, and the
mission, fence and rally downloads (empty lists as PX4 with nothing stored)."""

import struct
import time
import zlib

import pytest

from conftest import MavTimeout, mav

ACCEPTED = mav.MAV_RESULT_ACCEPTED


def crc32_part(crc: int, data: bytes) -> int:
    """PX4's crc32part / QGC::crc32: the zlib table without the initial and final inversion."""
    return ~zlib.crc32(data, ~crc & 0xFFFFFFFF) & 0xFFFFFFFF


def qgc_hash(values: dict) -> int:
    """QGC's cache hash: its QMap (name order) of name -> 4 value bytes as received."""
    crc = 0
    for name in sorted(values):
        crc = crc32_part(crc, name.encode())
        crc = crc32_part(crc, values[name])
    return crc


def protocol_version(gcs):
    """(version, min, max) of the next PROTOCOL_VERSION. pymavlink's common dialect no longer
    defines message 300, so it arrives as UNKNOWN_300: decode the raw MAVLink 2 frame."""
    # recv() filters on the source system, which pymavlink leaves unset for an unknown message:
    # read the connection directly (ACKs still go through the client's bookkeeping).
    deadline = time.monotonic() + 3.0
    got = []
    while not got and time.monotonic() < deadline:
        m = gcs.conn.recv_match(blocking=True, timeout=0.05)
        if m is not None and m.get_type() == "UNKNOWN_300":
            got.append(m)
        elif m is not None:
            gcs._process(m)
    assert got, "no PROTOCOL_VERSION (id 300) within 3 s"
    raw = bytes(got[0].data)
    assert raw[0] == 0xFD, raw
    payload = raw[10:10 + raw[1]] + bytes(22)  # MAVLink 2 trims trailing zeros
    return struct.unpack("<HHH", payload[:6])


@pytest.fixture
def gcs(sitl, client_factory):
    c = client_factory(sitl.gcs_pymavlink, name="gcs")
    c.wait_heartbeat()
    return c


def download_params(gcs, timeout=15.0):
    """PARAM_REQUEST_LIST: (the _HASH_CHECK PARAM_VALUE, {name: value bytes}, param_count)."""
    got = {}
    gcs.drain()
    gcs.mav.param_request_list_send(gcs.target_system, gcs.target_component)
    first = gcs.recv("PARAM_VALUE", 5.0, what="first PARAM_VALUE")
    count = first.param_count
    deadline = time.monotonic() + timeout
    while len(got) < count and time.monotonic() < deadline:
        m = gcs.recv("PARAM_VALUE", max(0.05, deadline - time.monotonic()))
        got[m.param_id] = struct.pack("<f", m.param_value)
    return first, got, count


def test_qgc_connect_sequence(sitl, gcs):
    hb = gcs.heartbeat()
    assert hb.autopilot == mav.MAV_AUTOPILOT_PX4
    # Disarmed, in the mode the custom_mode says: PX4's base_mode for it.
    main = (hb.custom_mode >> 16) & 0xFF
    expected = {1: 81, 2: 81, 3: 81, 6: 29, 4: 29, 7: 17}  # MANUAL ALTCTL POSCTL OFFBOARD AUTO
    if main in expected:
        assert hb.base_mode == expected[main], f"main {main}: base_mode {hb.base_mode}"

    # AUTOPILOT_VERSION: the bits that work (fence and rally included; no terrain).
    ack = gcs.command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == ACCEPTED
    av = gcs.recv("AUTOPILOT_VERSION", 3.0)
    must = (mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT
            | mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT | mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
            | mav.MAV_PROTOCOL_CAPABILITY_FLIGHT_TERMINATION | mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
            | mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY)
    assert av.capabilities & must == must, f"{av.capabilities:#x}"
    assert not av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_TERRAIN

    # PROTOCOL_VERSION both ways QGC asks: REQUEST_MESSAGE 300 and REQUEST_PROTOCOL_VERSION.
    for cmd, params in ((mav.MAV_CMD_REQUEST_MESSAGE, (300,)), (mav.MAV_CMD_REQUEST_PROTOCOL_VERSION, (1,))):
        gcs.acks.clear()
        gcs.send_command_long(cmd, *params)
        assert protocol_version(gcs) == (200, 100, 200)
        assert [(a.command, a.result) for a in gcs.acks] == [(cmd, ACCEPTED)]

    # GPS_GLOBAL_ORIGIN and FLIGHT_INFORMATION on request.
    assert gcs.command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN).result == ACCEPTED
    origin = gcs.recv("GPS_GLOBAL_ORIGIN", 3.0)
    assert abs(origin.latitude - 473977420) < 10 and origin.altitude == 488000
    assert gcs.command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_FLIGHT_INFORMATION).result == ACCEPTED
    fi = gcs.recv("FLIGHT_INFORMATION", 3.0)
    assert fi.arming_time_utc == 0 and fi.time_boot_ms > 0

    # Parameters: _HASH_CHECK first (index -1), then the whole list; QGC's hash of it matches.
    first, values, count = download_params(gcs)
    assert first.param_id == "_HASH_CHECK" and first.param_index == 65535
    assert first.param_type == mav.MAV_PARAM_TYPE_UINT32
    assert len(values) == count, f"{len(values)} of {count}"
    for name in ("SYS_AUTOSTART", "COM_RC_IN_MODE", "MPC_THR_HOVER", "RTL_TYPE", "SDLOG_MODE"):
        assert name in values, name
    vehicle_hash = struct.unpack("<I", struct.pack("<f", first.param_value))[0]
    assert qgc_hash(values) == vehicle_hash

    # Reconnect with the cache: the hash matches, QGC sends PARAM_SET _HASH_CHECK, the list stops.
    gcs.drain()
    gcs.mav.param_request_list_send(gcs.target_system, gcs.target_component)
    h = gcs.recv("PARAM_VALUE", 5.0, what="_HASH_CHECK")
    assert h.param_id == "_HASH_CHECK"
    assert struct.unpack("<I", struct.pack("<f", h.param_value))[0] == qgc_hash(values)
    gcs.mav.param_set_send(gcs.target_system, gcs.target_component, b"_HASH_CHECK", 0.0, mav.MAV_PARAM_TYPE_UINT32)
    gcs.pump(0.3)
    gcs.drain()
    n = 0
    t_end = time.monotonic() + 1.0
    while time.monotonic() < t_end:
        try:
            gcs.recv("PARAM_VALUE", t_end - time.monotonic())
            n += 1
        except MavTimeout:
            break
    assert n == 0, f"{n} PARAM_VALUEs after PARAM_SET _HASH_CHECK"

    # A changed value changes the hash.
    gcs.param_set("MPC_THR_HOVER", 0.45)
    gcs.drain()
    gcs.mav.param_request_read_send(gcs.target_system, gcs.target_component, b"_HASH_CHECK", -1)
    h2 = gcs.recv("PARAM_VALUE", 3.0, cond=lambda m: m.param_id == "_HASH_CHECK")
    assert h2.param_value != h.param_value

    # Mission, fence, rally downloads: PX4 answers an empty list for each.
    for mtype in (mav.MAV_MISSION_TYPE_MISSION, mav.MAV_MISSION_TYPE_FENCE, mav.MAV_MISSION_TYPE_RALLY):
        gcs.drain()
        gcs.mav.mission_request_list_send(gcs.target_system, gcs.target_component, mtype)
        mc = gcs.recv("MISSION_COUNT", 3.0, cond=lambda m, t=mtype: m.mission_type == t)
        assert mc.count == 0, f"type {mtype}: {mc.count}"


def test_unknown_parameters_get_px4s_answer(sitl, gcs):
    # By name: PX4 sends nothing.
    gcs.drain()
    gcs.mav.param_request_read_send(gcs.target_system, gcs.target_component, b"NO_SUCH_PARAM", -1)
    with pytest.raises(MavTimeout):
        gcs.recv("PARAM_VALUE", 1.0)
    # By index out of range: an INFO STATUSTEXT.
    gcs.mav.param_request_read_send(gcs.target_system, gcs.target_component, b"", 30000)
    t = gcs.recv("STATUSTEXT", 3.0, cond=lambda m: "unknown param ID" in m.text)
    assert t.text == "[pm] unknown param ID: 30000" and t.severity == mav.MAV_SEVERITY_INFO
    # PARAM_SET of an unknown name: INFO STATUSTEXT, nothing changes.
    gcs.mav.param_set_send(gcs.target_system, gcs.target_component, b"NO_SUCH_PARAM", 1.0, mav.MAV_PARAM_TYPE_REAL32)
    t = gcs.recv("STATUSTEXT", 3.0, cond=lambda m: "unknown param:" in m.text)
    assert t.text == "[pm] unknown param: NO_SUCH_PARAM"
    # RTL_TYPE beyond PX4's range (0..3) is refused, the value stays.
    gcs.mav.param_set_send(gcs.target_system, gcs.target_component, b"RTL_TYPE", struct.unpack("<f", struct.pack("<i", 7))[0],
                           mav.MAV_PARAM_TYPE_INT32)
    v = gcs.recv("PARAM_VALUE", 3.0, cond=lambda m: m.param_id == "RTL_TYPE")
    assert struct.unpack("<i", struct.pack("<f", v.param_value))[0] == 0
    # SERIAL_CONTROL: no answer (PX4 without a shell).
    gcs.drain()
    gcs.mav.serial_control_send(10, 0, 0, 0, 0, [0] * 70)
    with pytest.raises(MavTimeout):
        gcs.recv("SERIAL_CONTROL", 1.0)
