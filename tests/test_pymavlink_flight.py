"""pymavlink flies the SITL as it flies PX4 SITL: heartbeat and modes, arm, takeoff to
MIS_TAKEOFF_ALT, an offboard square with position setpoints, land and auto-disarm."""

import math
import time

from conftest import (
    ARMED_FLAG,
    HOME,
    PX4_MODE,
    ack_str,
    mav,
    mavutil,
)

ACCEPTED = mav.MAV_RESULT_ACCEPTED


def test_heartbeat_decodes_as_px4(sitl, api):
    hb = api.wait_heartbeat()
    assert hb.get_srcSystem() == 1, "instance 0 has MAVLink system id 1"
    assert hb.get_srcComponent() == 1, "autopilot component id 1"
    assert hb.autopilot == mav.MAV_AUTOPILOT_PX4 == 12
    assert hb.type == mav.MAV_TYPE_QUADROTOR == 2
    assert hb.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, f"base_mode {hb.base_mode}"
    assert not hb.base_mode & ARMED_FLAG, "starts disarmed"
    assert hb.system_status == mav.MAV_STATE_STANDBY, f"system_status {hb.system_status}"
    assert hb.custom_mode == PX4_MODE["LOITER"], f"starts in Hold, custom_mode {hb.custom_mode}"
    assert hb.mavlink_version == 3

    # pymavlink's own PX4 decoding
    mapping = api.conn.mode_mapping()
    assert mapping is mavutil.px4_map, f"mode_mapping() {mapping}"
    assert "POSCTL" in mapping and "OFFBOARD" in mapping
    assert api.conn.flightmode == "LOITER", api.conn.flightmode
    assert not api.conn.motors_armed()

    # Heartbeats at 1 Hz.
    n0 = len(api.heartbeats)
    api.pump(3.2)
    n = len(api.heartbeats) - n0
    assert 2 <= n <= 5, f"{n} heartbeats in 3.2 s"

    # The vehicle speaks MAVLink 2 and sends the basic telemetry.
    assert api.conn.WIRE_PROTOCOL_VERSION == "2.0"
    for t in ("SYS_STATUS", "ATTITUDE", "LOCAL_POSITION_NED", "GLOBAL_POSITION_INT", "EXTENDED_SYS_STATE"):
        assert api.counts.get(t, 0) > 0, f"no {t} in 3 s"

    gp = api.last["GLOBAL_POSITION_INT"]
    assert abs(gp.lat * 1e-7 - HOME[0]) < 1e-5 and abs(gp.lon * 1e-7 - HOME[1]) < 1e-5, gp
    assert abs(gp.alt / 1000.0 - HOME[2]) < 0.5, gp
    assert abs(gp.relative_alt) < 200, f"on the ground: relative_alt {gp.relative_alt} mm"
    assert api.last["EXTENDED_SYS_STATE"].landed_state == mav.MAV_LANDED_STATE_ON_GROUND


def test_udpout_peer_is_adopted_on_both_links(sitl, client_factory):
    """A client that sends first (udpout to the bound port) is answered, on the GCS link too."""
    for port, link in ((sitl.gcs_port, "gcs"), (sitl.api_port, "api")):
        c = client_factory(f"udpout:127.0.0.1:{port}", name=f"udpout-{link}")
        c.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, mav.MAV_STATE_ACTIVE)
        hb = c.wait_heartbeat(timeout=5.0)
        assert hb.autopilot == mav.MAV_AUTOPILOT_PX4
        v = c.param_read("MAV_SYS_ID")
        assert v.param_id == "MAV_SYS_ID"


def test_set_mode_posctl_and_offboard_semantics(sitl, api):
    """On the ground, disarmed: mode changes are accepted as PX4 (docs/commands.md), but OFFBOARD
    without a setpoint stream falls back to Hold and POSCTL without manual input cannot be armed;
    with them, both hold (reported in the next heartbeats)."""
    api.wait_position_valid()
    lp = api.local_position()
    yaw = api.yaw_rad()

    # OFFBOARD without any setpoint: accepted while disarmed (PX4), falls back to Hold.
    ack = api.set_mode("OFFBOARD")
    assert ack.result == ACCEPTED, ack_str(ack)
    api.pump(1.5)
    assert api.custom_mode() == PX4_MODE["LOITER"], f"mode after OFFBOARD without setpoints: {api.mode_name()}"

    # POSCTL without manual control input: accepted while disarmed, but arming is refused.
    ack = api.set_mode("POSCTL")
    assert ack.result == ACCEPTED, ack_str(ack)
    ack = api.arm()
    assert ack.result == mav.MAV_RESULT_TEMPORARILY_REJECTED, ack_str(ack)
    assert not api.armed()

    # POSCTL with QGC-style virtual joystick input: accepted.
    api.stream_manual_centred(rate_hz=20)
    api.pump(0.5)
    ack = api.set_mode("POSCTL")
    assert ack.result == ACCEPTED, ack_str(ack)
    assert ack._latency < 0.5, f"ACK after {ack._latency:.3f} s"
    api.wait_mode("POSCTL", timeout=3.0)
    assert api.conn.flightmode == "POSCTL"

    # OFFBOARD once a setpoint streams (PX4 accepts it armed or not).
    api.stream_position(lp.x, lp.y, lp.z, yaw)
    api.pump(0.5)
    ack = api.set_mode("OFFBOARD")
    assert ack.result == ACCEPTED, ack_str(ack)
    hb = api.wait_mode("OFFBOARD", timeout=3.0)
    assert hb.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & ARMED_FLAG
    assert api.conn.flightmode == "OFFBOARD"

    # Setpoints stop (and no manual input): after COM_OF_LOSS_T the vehicle leaves OFFBOARD for Hold.
    loss_t = api.param_value("COM_OF_LOSS_T")
    api.stop_stream("manual")
    api.stop_stream("setpoint")
    t0 = time.monotonic()
    api.wait_mode("LOITER", timeout=loss_t + 3.0)
    assert time.monotonic() - t0 >= loss_t - 0.3, "left OFFBOARD before COM_OF_LOSS_T"


def test_takeoff_offboard_square_land_autodisarm(sitl, api):
    assert abs(api.param_value("MIS_TAKEOFF_ALT") - 2.5) < 1e-6
    disarm_land_s = api.param_value("COM_DISARM_LAND")

    # --- arm and take off to MIS_TAKEOFF_ALT -------------------------------------------------
    api.wait_position_valid()
    ack = api.arm()
    assert ack.result == ACCEPTED, f"{ack_str(ack)} {api.statustexts[-3:]}"
    hb = api.wait_armed(True, timeout=3.0)
    assert hb.system_status == mav.MAV_STATE_ACTIVE, f"armed system_status {hb.system_status}"
    assert api.conn.motors_armed()

    t_cmd = time.monotonic()
    ack = api.takeoff()
    assert ack.result == ACCEPTED, f"{ack_str(ack)} {api.statustexts[-3:]}"
    api.wait_until(
        lambda: abs(api.relative_alt_m() - 2.5) <= 0.2, timeout=20.0, what="relative_alt 2.5 +- 0.2 m"
    )
    t_alt = time.monotonic()
    api.recv(
        "HEARTBEAT",
        5.0,
        cond=lambda m: m._t > t_alt and m.custom_mode == PX4_MODE["LOITER"],
        what="Hold (AUTO.LOITER) after takeoff",
    )
    modes = {m.custom_mode for t, m in api.heartbeats if t >= t_cmd}
    assert PX4_MODE["TAKEOFF"] in modes, f"AUTO.TAKEOFF never reported; custom_modes {modes}"
    api.pump(2.0)
    rel = api.relative_alt_m()
    lp = api.local_position()
    home = api.fresh("HOME_POSITION", 5.0)
    assert abs(rel - 2.5) <= 0.2, f"GLOBAL_POSITION_INT.relative_alt {rel:.3f} m"
    assert abs((home.z - lp.z) - 2.5) <= 0.2, f"LOCAL_POSITION_NED z {lp.z:.3f} m, HOME_POSITION z {home.z:.3f} m"
    assert api.landed_state() == mav.MAV_LANDED_STATE_IN_AIR

    # --- offboard square, position setpoints at 20 Hz ---------------------------------------
    x0, y0, z0 = lp.x, lp.y, home.z - 2.5
    yaw = api.yaw_rad()
    api.stream_position(x0, y0, z0, yaw)
    api.pump(0.5)
    ack = api.set_mode("OFFBOARD")
    assert ack.result == ACCEPTED, ack_str(ack)
    api.wait_mode("OFFBOARD", timeout=3.0)

    side = 4.0
    corners = [(x0 + side, y0), (x0 + side, y0 + side), (x0, y0 + side), (x0, y0)]
    for i, (cx, cy) in enumerate(corners):
        api.stream_position(cx, cy, z0, yaw)
        api.wait_reach(cx, cy, z0, tol=0.3, timeout=15.0, what=f"corner {i + 1}")
        assert api.custom_mode() == PX4_MODE["OFFBOARD"], f"left OFFBOARD at corner {i + 1}: {api.mode_name()}"
    api.pump(1.0)
    lp = api.local_position()
    assert math.dist((lp.x, lp.y, lp.z), (x0, y0, z0)) < 0.3

    # --- land and auto-disarm ----------------------------------------------------------------
    ack = api.land()
    assert ack.result == ACCEPTED, ack_str(ack)
    api.wait_mode("LAND", timeout=3.0)
    api.stop_stream("setpoint")
    api.wait_until(
        lambda: api.landed_state() == mav.MAV_LANDED_STATE_ON_GROUND, timeout=30.0, what="landed_state ON_GROUND"
    )
    t_landed = time.monotonic()
    rel = api.relative_alt_m()
    assert abs(rel) < 0.2, f"landed at relative_alt {rel:.3f} m"
    lp = api.local_position()
    assert math.hypot(lp.x - x0, lp.y - y0) < 0.5, f"landed {math.hypot(lp.x - x0, lp.y - y0):.2f} m off"
    api.wait_armed(False, timeout=disarm_land_s + 3.0)
    dt = time.monotonic() - t_landed
    assert dt >= disarm_land_s - 0.5, f"disarmed {dt:.2f} s after landing, COM_DISARM_LAND {disarm_land_s}"
    hb = api.heartbeat()
    assert hb.system_status == mav.MAV_STATE_STANDBY


def test_telemetry_contents_and_rates(sitl, api):
    """The default stream at PX4-like rates, with fields a GCS shows taken at face value."""
    api.wait_position_valid()
    arrivals: dict[str, list[float]] = {}

    def arrived(m):
        arrivals.setdefault(m.get_type(), []).append(m._t)

    api.hooks.append(arrived)
    try:
        c0 = dict(api.counts)
        t0 = time.monotonic()
        api.pump(4.0)
        dt = time.monotonic() - t0
        # BATTERY_STATUS (PX4 Onboard 0.5 Hz): a 4 s window holds one or two of them, depending on
        # its phase and the scheduling jitter, so its rate is taken from the interval between
        # consecutive ones (the true rate: a 0.25 Hz stream still fails).
        api.wait_until(lambda: len(arrivals.get("BATTERY_STATUS", [])) >= 2, timeout=6.0, what="two BATTERY_STATUS")
    finally:
        api.hooks.remove(arrived)
    rate = {t: (api.counts.get(t, 0) - c0.get(t, 0)) / dt for t in api.counts}
    battery = arrivals["BATTERY_STATUS"]
    rate["BATTERY_STATUS"] = (len(battery) - 1) / (battery[-1] - battery[0])
    want = {  # minimum rates, Hz (PX4 SITL: ATTITUDE 50-100, LOCAL 30-50, GLOBAL 50, SYS_STATUS 5, ...)
        "HEARTBEAT": 0.7, "SYS_STATUS": 3, "EXTENDED_SYS_STATE": 3, "ATTITUDE": 40, "ATTITUDE_QUATERNION": 25,
        "LOCAL_POSITION_NED": 25, "GLOBAL_POSITION_INT": 25, "GPS_RAW_INT": 3, "ALTITUDE": 3,
        # BATTERY_STATUS: PX4 Onboard 0.5 Hz (measured by its interval, above).
        "BATTERY_STATUS": 0.4, "HIL_STATE_QUATERNION": 3, "HOME_POSITION": 0.2,
    }
    slow = {t: round(rate.get(t, 0.0), 1) for t, r in want.items() if rate.get(t, 0.0) < r}
    assert not slow, f"telemetry below PX4-like rates (Hz): {slow}; all: { {k: round(v, 1) for k, v in rate.items()} }"

    bs = api.last["BATTERY_STATUS"]
    assert bs.fault_bitmask == 0, (
        f"BATTERY_STATUS.fault_bitmask {bs.fault_bitmask} (1 = MAV_BATTERY_FAULT_DEEP_DISCHARGE) on a full battery"
    )
    assert bs.charge_state == mav.MAV_BATTERY_CHARGE_STATE_OK, bs.charge_state
    assert 0 < bs.battery_remaining <= 100, bs.battery_remaining
    cells = [v for v in bs.voltages if v != 65535]
    assert cells and all(3000 < v < 4300 for v in cells), bs.voltages

    ss = api.last["SYS_STATUS"]
    for bit, name in ((0x1, "gyro"), (0x2, "accel"), (0x4, "mag"), (0x20, "GPS"), (0x10000000, "pre-arm check")):
        for field in ("present", "enabled", "health"):
            assert getattr(ss, f"onboard_control_sensors_{field}") & bit, f"SYS_STATUS {name} not {field}"
    assert ss.onboard_control_sensors_present_extended == 0, (
        f"SYS_STATUS onboard_control_sensors_present_extended {ss.onboard_control_sensors_present_extended} "
        f"(1 = MAV_SYS_STATUS_RECOVERY_SYSTEM: a parachute the vehicle does not have)"
    )
    assert abs(ss.voltage_battery - sum(cells)) < 50, (ss.voltage_battery, cells)

    ack = api.command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == ACCEPTED, ack_str(ack)
    av = api.recv("AUTOPILOT_VERSION", 3.0)
    caps = mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT | \
        mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT | mav.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT | \
        mav.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED | mav.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
    assert av.capabilities & caps == caps, f"capabilities {av.capabilities:#x}"
    v = av.flight_sw_version
    assert (v >> 24, (v >> 16) & 0xFF, (v >> 8) & 0xFF) >= (1, 4, 1) and v & 0xFF == 255, f"flight_sw_version {v:#x}"
    ack = api.command_long(mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 1)
    assert ack.result == ACCEPTED, ack_str(ack)
    api.recv("AUTOPILOT_VERSION", 3.0)

    # SET_MESSAGE_INTERVAL: 1 Hz, back to the default (0), off (-1).
    def gpi_rate(seconds):
        api.pump(0.3)
        n0 = api.counts.get("GLOBAL_POSITION_INT", 0)
        api.pump(seconds)
        return (api.counts.get("GLOBAL_POSITION_INT", 0) - n0) / seconds

    gpi = mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT
    assert api.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, gpi, 1e6).result == ACCEPTED
    assert 0.4 <= gpi_rate(3.0) <= 1.7
    assert api.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, gpi, 0).result == ACCEPTED
    assert gpi_rate(2.0) >= 25
    assert api.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, gpi, -1).result == ACCEPTED
    assert gpi_rate(2.0) == 0

    # TIMESYNC request (tc1 = 0) is answered with our ts1 and the vehicle's time.
    api.mav.timesync_send(0, 987654321)
    ts = api.recv("TIMESYNC", 2.0, cond=lambda m: m.ts1 == 987654321 and m.tc1 != 0)
    assert ts.tc1 > 0

    # GET_HOME_POSITION answers with HOME_POSITION at home.
    t = time.monotonic()
    assert api.command_long(mav.MAV_CMD_GET_HOME_POSITION).result == ACCEPTED
    hp = api.recv("HOME_POSITION", 3.0, cond=lambda m: m._t >= t)
    assert abs(hp.latitude * 1e-7 - HOME[0]) < 1e-6 and abs(hp.longitude * 1e-7 - HOME[1]) < 1e-6
    assert abs(hp.altitude / 1000.0 - HOME[2]) < 0.5


def test_posctl_manual_control_in_flight(sitl, api):
    """POSCTL with MANUAL_CONTROL as QGC's virtual joystick sends it: centred sticks hold the
    position, the pitch stick flies forward, centring stops the vehicle."""
    api.arm_and_takeoff()
    api.stream_manual_centred()
    api.pump(0.3)
    ack = api.set_mode("POSCTL")
    assert ack.result == ACCEPTED, ack_str(ack)
    api.wait_mode("POSCTL", 3.0)
    p0 = api.local_position()
    api.pump(2.0)
    p1 = api.local_position()
    assert math.dist((p0.x, p0.y, p0.z), (p1.x, p1.y, p1.z)) < 0.1, "centred sticks do not hold the position"

    # Pitch stick 30 % forward for 1.5 s (heading north after takeoff: moves north).
    yaw = api.yaw_rad()
    api.start_stream("manual", lambda: api.mav.manual_control_encode(api.target_system, 300, 0, 500, 0, 0), 20.0)
    api.pump(1.5)
    api.stream_manual_centred()
    api.wait_until(lambda: math.hypot(api.local_position().vx, api.local_position().vy) < 0.15, 8.0, "stopped")
    p2 = api.local_position()
    fwd = (p2.x - p1.x) * math.cos(yaw) + (p2.y - p1.y) * math.sin(yaw)
    side = -(p2.x - p1.x) * math.sin(yaw) + (p2.y - p1.y) * math.cos(yaw)
    assert fwd > 0.5, f"moved {fwd:.2f} m forward for a 30 % pitch stick over 1.5 s"
    assert abs(side) < 0.3 * fwd, f"moved {side:.2f} m sideways"
    assert abs(p2.z - p1.z) < 0.3, f"altitude changed {p2.z - p1.z:.2f} m with a centred throttle"
    api.pump(3.0)  # settle
    p3 = api.local_position()
    api.pump(2.0)
    p4 = api.local_position()
    assert math.dist((p3.x, p3.y, p3.z), (p4.x, p4.y, p4.z)) < 0.1, "does not hold after the stick is centred"
    assert math.dist((p2.x, p2.y, p2.z), (p4.x, p4.y, p4.z)) < 0.5, "drifted after the stick was centred"


def test_offboard_body_velocity_and_global_position_setpoints(sitl, api):
    """SET_POSITION_TARGET_LOCAL_NED in BODY_NED (velocity + yaw rate, mask 1479) and
    SET_POSITION_TARGET_GLOBAL_INT (mask 2552, relative and AMSL altitude frames)."""
    api.arm_and_takeoff()
    home = api.fresh("HOME_POSITION", 5.0)
    lp = api.local_position()
    x0, y0, z0 = lp.x, lp.y, lp.z
    api.stream_position(x0, y0, z0, math.pi / 2)  # face east
    api.pump(0.5)
    assert api.set_mode("OFFBOARD").result == ACCEPTED
    api.wait_mode("OFFBOARD")
    api.wait_until(lambda: abs(api.yaw_rad() - math.pi / 2) < math.radians(3), 10.0, "heading east")
    api.wait_reach(x0, y0, z0, 0.2, 10.0, "start")

    # Body-frame forward velocity 1 m/s while facing east: flies east.
    body = lambda: api.position_target_msg(  # noqa: E731
        0, 0, 0, 0, type_mask=1479, frame=mav.MAV_FRAME_BODY_NED, vx=1.0, vy=0.0, vz=0.0
    )
    api.start_stream("setpoint", body, 20.0)
    api.pump(2.5)
    lpv = api.local_position()
    assert abs(lpv.vy - 1.0) < 0.15 and abs(lpv.vx) < 0.15 and abs(lpv.vz) < 0.15, (
        f"BODY_NED forward 1 m/s facing east gave NED velocity ({lpv.vx:.2f}, {lpv.vy:.2f}, {lpv.vz:.2f})"
    )

    # Global setpoints: 3 m north of home at 3 m above home, then 4 m AMSL above home, 2 m east.
    lat0, lon0 = home.latitude * 1e-7, home.longitude * 1e-7
    r_earth = 6371000.0

    def global_target(north_m, east_m):
        lat = lat0 + math.degrees(north_m / r_earth)
        lon = lon0 + math.degrees(east_m / (r_earth * math.cos(math.radians(lat0))))
        return int(round(lat * 1e7)), int(round(lon * 1e7))

    for frame, north, east, alt, rel_alt in (
        (mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 3.0, 0.0, 3.0, 3.0),
        (mav.MAV_FRAME_GLOBAL_INT, 3.0, 2.0, home.altitude / 1000.0 + 4.0, 4.0),
    ):
        lat_i, lon_i = global_target(north, east)
        msg = lambda lat_i=lat_i, lon_i=lon_i, frame=frame, alt=alt: (  # noqa: E731
            api.mav.set_position_target_global_int_encode(
                api.ms(), api.target_system, api.target_component, frame, 2552,
                lat_i, lon_i, alt, 0, 0, 0, 0, 0, 0, math.pi / 2, 0,
            )
        )
        api.start_stream("setpoint", msg, 20.0)
        target = (home.x + north, home.y + east, home.z - rel_alt)
        api.wait_reach(*target, tol=0.3, timeout=15.0, what=f"SET_POSITION_TARGET_GLOBAL_INT frame {frame}")
        api.pump(1.5)
        lp = api.local_position()
        err = math.dist((lp.x, lp.y, lp.z), target)
        assert err < 0.15, f"global frame {frame}: settled {err:.3f} m from the target"
        gp = api.recv("GLOBAL_POSITION_INT", 2.0)
        assert abs(gp.lat - lat_i) < 20 and abs(gp.lon - lon_i) < 30, (gp.lat, lat_i, gp.lon, lon_i)
        assert abs(gp.relative_alt / 1000.0 - rel_alt) < 0.15
    assert api.custom_mode() == PX4_MODE["OFFBOARD"]
