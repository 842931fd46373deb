"""The command table of issue 10 with real pymavlink over UDP (docs/commands.md):

- what QGroundControl does on its Takeoff button (NAV_TAKEOFF while disarmed, then ARM) and its
  Pause and Change Altitude actions (DO_REPOSITION as COMMAND_LONG with NaN lat/lon and the
  CHANGE_MODE flag), ROI (yaw toward the point in Hold, an impossible latitude DENIED with no
  change), DO_CHANGE_SPEED bad values, reboot while armed DENIED, reboot on the ground (state
  restarts, parameters kept);
- PX4's ACK codes on the ground: another component FAILED, REQUEST_MESSAGE unknown DENIED,
  SET_MESSAGE_INTERVAL failure FAILED, DO_SET_MODE unknown sub mode TEMPORARILY_REJECTED,
  DO_SET_MISSION_CURRENT out of range FAILED, MISSION_START (DENIED without a mission or with a bad
  p1; switches to Mission and arms), DO_SET_HOME (COMMAND_INT degE7, INT32_MAX unset, p1 = 1
  current), mode changes while disarmed, force arm that still runs the checks, PLAY_TUNE;
- shutdown: the ACK, then the process ends with code 0, as PX4 SITL.
"""

import math
import time

from conftest import HOME, PX4_MODE, ack_str, mav, wrap_pi
from missionlib import MISSION_ACCEPTED, ned_to_geodetic, upload, waypoint

NAN = math.nan
ACCEPTED = mav.MAV_RESULT_ACCEPTED
DENIED = mav.MAV_RESULT_DENIED
FAILED = mav.MAV_RESULT_FAILED
TEMPORARILY_REJECTED = mav.MAV_RESULT_TEMPORARILY_REJECTED
INT32_MAX = 2**31 - 1
FLAG_CHANGE_MODE = 1  # MAV_DO_REPOSITION_FLAGS_CHANGE_MODE


def want(ack, result, what):
    assert ack.result == result, f"{what}: {ack_str(ack)}"


def speed_xy(c):
    p = c.fresh("LOCAL_POSITION_NED")
    return math.hypot(p.vx, p.vy)


def test_qgc_takeoff_pause_change_altitude_roi_and_reboot(sitl_factory, client_factory):
    s = sitl_factory(speed_factor=3.0)
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    c.wait_position_valid()

    # QGC Takeoff button: NAV_TAKEOFF (p7 = AMSL) while disarmed -> ACCEPTED, Takeoff mode...
    ack = c.command_long(mav.MAV_CMD_NAV_TAKEOFF, -1, 0, 0, NAN, NAN, NAN, HOME[2] + 4.0)
    want(ack, ACCEPTED, "NAV_TAKEOFF while disarmed")
    c.wait_mode("TAKEOFF")
    assert not c.armed()
    # ... then QGC arms, and the vehicle takes off to 4 m and holds.
    want(c.arm(), ACCEPTED, "arm in Takeoff")
    c.wait_until(lambda: abs(c.relative_alt_m() - 4.0) < 0.3, 20.0, "4 m after arming in Takeoff")
    c.wait_mode("LOITER", 10.0)

    # Fly north (COMMAND_INT, degE7) and press Pause while moving.
    lat, lon = ned_to_geodetic(40.0, 0.0)
    ack = c.command_int(mav.MAV_CMD_DO_REPOSITION, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, -1, FLAG_CHANGE_MODE,
                        0, NAN, round(lat * 1e7), round(lon * 1e7), 4.0)
    want(ack, ACCEPTED, "DO_REPOSITION COMMAND_INT")
    c.wait_until(lambda: c.fresh("LOCAL_POSITION_NED").x > 4.0 and speed_xy(c) > 2.0, 15.0, "moving north")
    ack = c.command_long(mav.MAV_CMD_DO_REPOSITION, -1, FLAG_CHANGE_MODE, 0, NAN, NAN, NAN, NAN)
    want(ack, ACCEPTED, "QGC Pause (DO_REPOSITION COMMAND_LONG, NaN lat/lon/alt)")
    c.wait_until(lambda: speed_xy(c) < 0.2, 10.0, "stopped after Pause")
    p_pause = c.fresh("LOCAL_POSITION_NED")
    print(f"Pause: stopped at x {p_pause.x:.2f} m (of 40 m)")
    assert p_pause.x < 25.0, f"did not stop: x {p_pause.x:.1f} m of 40"
    c.pump(1.0)
    p = c.fresh("LOCAL_POSITION_NED")
    assert math.hypot(p.x - p_pause.x, p.y - p_pause.y) < 0.5, "holds where it paused"
    assert c.custom_mode() == PX4_MODE["LOITER"]

    # QGC Change Altitude: DO_REPOSITION COMMAND_LONG, lat/lon NaN, p7 = AMSL.
    ack = c.command_long(mav.MAV_CMD_DO_REPOSITION, -1, FLAG_CHANGE_MODE, 0, NAN, NAN, NAN, HOME[2] + 7.0)
    want(ack, ACCEPTED, "QGC Change Altitude")
    c.wait_until(lambda: abs(c.relative_alt_m() - 7.0) < 0.3, 15.0, "7 m after Change Altitude")
    p = c.fresh("LOCAL_POSITION_NED")
    assert math.hypot(p.x - p_pause.x, p.y - p_pause.y) < 0.7, f"moved sideways: {p.x:.2f}, {p.y:.2f}"

    # ROI 30 m east: yaw turns toward it (+pi/2) in Hold.
    lat, lon = ned_to_geodetic(p.x, p.y + 30.0)
    ack = c.command_int(mav.MAV_CMD_DO_SET_ROI_LOCATION, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 0, 0, 0, 0,
                        round(lat * 1e7), round(lon * 1e7), 0.0)
    want(ack, ACCEPTED, "DO_SET_ROI_LOCATION")
    t_roi = time.monotonic()
    c.wait_until(lambda: abs(wrap_pi(c.yaw_rad() - math.pi / 2)) < 0.05, 10.0, "yaw toward the ROI (east)")
    print(f"ROI: yaw within 0.05 rad of +pi/2 after {time.monotonic() - t_roi:.2f} s wall (speed factor 3)")
    # An impossible latitude, a NaN latitude: DENIED, the ROI and yaw stay.
    want(c.command_long(mav.MAV_CMD_DO_SET_ROI_LOCATION, 0, 0, 0, 0, 95.0, lon, 0.0), DENIED, "ROI lat 95")
    want(c.command_long(mav.MAV_CMD_DO_SET_ROI_LOCATION, 0, 0, 0, 0, NAN, lon, 0.0), DENIED, "ROI lat NaN")
    c.pump(1.0)
    assert abs(wrap_pi(c.yaw_rad() - math.pi / 2)) < 0.05, "yaw changed by a refused ROI"
    # ROI_NONE: the heading stays where it is.
    want(c.command_long(mav.MAV_CMD_DO_SET_ROI_NONE), ACCEPTED, "DO_SET_ROI_NONE")
    c.pump(1.5)
    assert abs(wrap_pi(c.yaw_rad() - math.pi / 2)) < 0.05, "yaw snapped back after ROI_NONE"

    # DO_CHANGE_SPEED: NaN speed and a speed above MPC_XY_VEL_MAX are DENIED.
    want(c.command_long(mav.MAV_CMD_DO_CHANGE_SPEED, 1, NAN, -1), DENIED, "DO_CHANGE_SPEED NaN")
    want(c.command_long(mav.MAV_CMD_DO_CHANGE_SPEED, 1, 500.0, -1), DENIED, "DO_CHANGE_SPEED 500 m/s")
    want(c.command_long(mav.MAV_CMD_DO_CHANGE_SPEED, 1, 3.0, -1), ACCEPTED, "DO_CHANGE_SPEED 3 m/s")

    # Reboot while armed: DENIED with a STATUSTEXT, still flying where it was.
    n0 = len(c.statustexts)
    p0 = c.fresh("LOCAL_POSITION_NED")
    want(c.command_long(mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1), DENIED, "reboot while armed")
    want(c.command_long(mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, NAN), DENIED, "reboot p1 NaN")
    c.pump(1.0)
    assert c.armed()
    p = c.fresh("LOCAL_POSITION_NED")
    assert math.dist((p.x, p.y, p.z), (p0.x, p0.y, p0.z)) < 0.3
    assert any("Reboot denied" in t for t in c.statustexts[n0:]), c.statustexts[n0:]

    # Land, then reboot on the ground: the vehicle state restarts (back at its spawn point,
    # disarmed, Hold), a parameter set before the reboot is kept.
    want(c.land(), ACCEPTED, "land")
    c.wait_armed(False, timeout=30.0)
    c.param_set("MPC_XY_CRUISE", 4.0)
    want(c.command_long(mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1, 1, 1, 1), ACCEPTED, "reboot")
    c.wait_until(lambda: abs(c.fresh("LOCAL_POSITION_NED").x) < 0.2, 5.0, "back at the spawn point")
    c.pump(0.5)
    hb = c.heartbeat()
    assert hb.custom_mode == PX4_MODE["LOITER"] and not c.armed()
    assert abs(c.param_value("MPC_XY_CRUISE") - 4.0) < 1e-6, "parameter lost in the reboot"
    # On the EKF (the default, as PX4) home is set again once the restarted filter has a global
    # position: GET_HOME_POSITION is DENIED until then (as without a home), then ACCEPTED.
    c.wait_until(lambda: c.command_long(mav.MAV_CMD_GET_HOME_POSITION).result == ACCEPTED, 30.0,
                 "GET_HOME_POSITION ACCEPTED after the reboot")
    h = c.recv("HOME_POSITION", 3.0)
    assert abs(h.latitude - round(HOME[0] * 1e7)) <= 20, f"home after reboot not at the spawn point: {h}"


def test_px4_ack_codes_and_ground_commands(sitl, api):
    c = api
    c.wait_position_valid()

    # A command to another component: FAILED (PX4 mavlink_receiver), nothing follows.
    t = time.monotonic()
    c.drain()
    c.mav.command_long_send(c.target_system, 100, mav.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0)
    ack = c.recv("COMMAND_ACK", 3.0, cond=lambda m: m.command == mav.MAV_CMD_REQUEST_MESSAGE and m._t >= t)
    want(ack, FAILED, "command to component 100")

    want(c.command_long(mav.MAV_CMD_REQUEST_MESSAGE, 9999), DENIED, "REQUEST_MESSAGE unknown id")
    want(c.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, 9999, 1e5), FAILED, "SET_MESSAGE_INTERVAL unknown id")
    base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    want(c.command_long(mav.MAV_CMD_DO_SET_MODE, base, 4, 42), TEMPORARILY_REJECTED, "DO_SET_MODE sub 42")
    assert c.custom_mode() == PX4_MODE["LOITER"]
    want(c.command_long(mav.MAV_CMD_DO_SET_MISSION_CURRENT, 5), FAILED, "DO_SET_MISSION_CURRENT 5 of 0")
    want(c.command_long(mav.MAV_CMD_MISSION_START, 0, 0), DENIED, "MISSION_START without a mission")

    # DO_SET_HOME as COMMAND_INT: x/y degE7, z AMSL.
    lat, lon = ned_to_geodetic(10.0, -5.0)
    ack = c.command_int(mav.MAV_CMD_DO_SET_HOME, mav.MAV_FRAME_GLOBAL_INT, 0, 0, 0, NAN,
                        round(lat * 1e7), round(lon * 1e7), 490.0)
    want(ack, ACCEPTED, "DO_SET_HOME COMMAND_INT")
    want(c.command_long(mav.MAV_CMD_GET_HOME_POSITION), ACCEPTED, "GET_HOME_POSITION")
    h = c.recv("HOME_POSITION", 3.0)
    assert abs(h.latitude - round(lat * 1e7)) <= 2 and abs(h.longitude - round(lon * 1e7)) <= 2, h
    assert abs(h.altitude - 490_000) <= 10, h
    # INT32_MAX x/y = unset, which DO_SET_HOME p1 = 0 needs: DENIED, home unchanged.
    ack = c.command_int(mav.MAV_CMD_DO_SET_HOME, mav.MAV_FRAME_GLOBAL_INT, 0, 0, 0, NAN, INT32_MAX, INT32_MAX, 490.0)
    want(ack, DENIED, "DO_SET_HOME with unset lat/lon")
    want(c.command_long(mav.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, 91.0, 8.0, 490.0), DENIED, "DO_SET_HOME lat 91")
    c.command_long(mav.MAV_CMD_GET_HOME_POSITION)
    h = c.recv("HOME_POSITION", 3.0)
    assert abs(h.latitude - round(lat * 1e7)) <= 2, "home changed by a refused DO_SET_HOME"
    # p1 = 1: the current position.
    want(c.command_long(mav.MAV_CMD_DO_SET_HOME, 1), ACCEPTED, "DO_SET_HOME current")
    c.command_long(mav.MAV_CMD_GET_HOME_POSITION)
    h = c.recv("HOME_POSITION", 3.0)
    assert abs(h.latitude - round(HOME[0] * 1e7)) <= 20 and abs(h.longitude - round(HOME[1] * 1e7)) <= 20, h

    # PLAY_TUNE: taken, no reply, nothing breaks (pymavlink has no PLAY_TUNE_V2 encoder; the bridge
    # takes it the same way).
    n_acks = len(c.acks)
    c.mav.play_tune_send(c.target_system, 1, b"MFT240L8 O4aO5dc", b"")
    c.pump(0.5)
    assert len(c.acks) == n_acks and c.fresh("HEARTBEAT", 2.0) is not None

    # Mode changes while disarmed: accepted as PX4; the arming then refuses with the reason.
    n0 = len(c.statustexts)
    want(c.set_mode("MISSION"), ACCEPTED, "Mission while disarmed without a mission")
    c.wait_mode("MISSION")
    want(c.arm(), TEMPORARILY_REJECTED, "arm in Mission without a mission")
    c.pump(0.5)
    assert any("no valid mission" in t for t in c.statustexts[n0:]), c.statustexts[n0:]
    # Force arm (21196) from MAVLink still runs the checks (PX4: from_external): refused in Land.
    want(c.set_mode("LAND"), ACCEPTED, "Land while disarmed")
    c.wait_mode("LAND")
    want(c.arm(force=True), TEMPORARILY_REJECTED, "force arm in Land")
    c.pump(0.5)
    assert not c.armed()
    want(c.set_mode("LOITER"), ACCEPTED, "back to Hold")

    # MISSION_START with a mission: bad p1 DENIED (nothing changes); p1 0 switches to Mission and arms.
    res = upload(c, [waypoint(0.0, 0.0, 3.0), waypoint(5.0, 0.0, 3.0)])
    assert res.ack.type == MISSION_ACCEPTED, res.ack
    want(c.command_long(mav.MAV_CMD_MISSION_START, NAN, NAN), DENIED, "MISSION_START p1 NaN")
    want(c.command_long(mav.MAV_CMD_MISSION_START, 7, 0), DENIED, "MISSION_START p1 7 of 2")
    c.pump(0.5)
    assert not c.armed() and c.custom_mode() == PX4_MODE["LOITER"]
    want(c.command_long(mav.MAV_CMD_MISSION_START, 0, 0), ACCEPTED, "MISSION_START")
    c.wait_armed(True, 3.0)
    c.wait_mode("MISSION")
    want(c.disarm(force=True), ACCEPTED, "force disarm")


def test_shutdown_ends_the_process(sitl_factory, client_factory):
    s = sitl_factory()
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    want(c.command_long(mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 7), DENIED, "p1 7")
    want(c.command_long(mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 2), ACCEPTED, "shutdown")
    s.proc.wait(timeout=5)
    assert s.proc.returncode == 0, s.log_tail()
    # The fixture must not report this exit as a crash.
    s._stopped = True
    if s._log:
        s._log.close()
        s._log = None
