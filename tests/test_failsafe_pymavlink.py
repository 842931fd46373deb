"""Failsafes seen from pymavlink, each with its PX4 parameter: offboard setpoints stop -> Hold
within COM_OF_LOSS_T + 0.1 s; GCS heartbeats stop -> NAV_DLL_ACT after COM_DL_LOSS_T; battery
(drained fast with SIM_BAT_DRAIN) below BAT_CRIT_THR -> Return, below BAT_EMERGEN_THR -> Land;
leaving GF_MAX_HOR_DIST / GF_MAX_VER_DIST -> GF_ACTION. Each is reported with STATUSTEXT and
HEARTBEAT system_status CRITICAL; none acts while disarmed."""

import math
import time

from conftest import PX4_MODE, mav
from missionlib import ned_to_geodetic

CRITICAL = mav.MAV_STATE_CRITICAL  # 5
STANDBY = mav.MAV_STATE_STANDBY  # 3
I32 = mav.MAV_PARAM_TYPE_INT32


def texts_since(c, n0):
    return c.statustexts[n0:]


def wait_text(c, needle, timeout, what=None):
    """Wait for a STATUSTEXT containing `needle` (any received so far counts); returns its text."""
    return c.wait_until(
        lambda: next((t for t in c.statustexts if needle in t), None),
        timeout=timeout,
        what=what or f"STATUSTEXT containing {needle!r}",
    )


def text_times(c):
    """Record (arrival time, text) of every STATUSTEXT from now on."""
    log = []
    c.hooks.append(lambda m: log.append((m._t, m.text)) if m.get_type() == "STATUSTEXT" else None)
    return log


def vehicle_hb(c, timeout=3.0, cond=None):
    return c.recv("HEARTBEAT", timeout, cond=lambda m: m.get_srcComponent() == 1 and m.type != mav.MAV_TYPE_GCS
                  and (cond is None or cond(m)), what="vehicle HEARTBEAT")


def set_params(c, pairs):
    for name, value in pairs:
        ptype = I32 if isinstance(value, int) else mav.MAV_PARAM_TYPE_REAL32
        pv = c.param_set(name, value, ptype)
        assert pv.param_id == name


def test_offboard_loss_holds_within_com_of_loss_t(sitl_factory, client_factory):
    s = sitl_factory(speed_factor=1.0)
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    set_params(c, [("COM_OF_LOSS_T", 0.5)])
    c.arm_and_takeoff()

    sent = []

    def setpoint():
        sent.append(time.monotonic())
        return c.position_target_msg(1.0, 0.0, -3.0, 0.0)

    c.start_stream("setpoint", setpoint, 20.0)
    c.pump(0.3)
    ack = c.set_mode("OFFBOARD")
    assert ack.result == mav.MAV_RESULT_ACCEPTED, ack
    c.wait_mode("OFFBOARD", timeout=3.0)
    c.wait_reach(1.0, 0.0, -3.0, 0.3, timeout=10.0)
    log = text_times(c)
    c.stop_stream("setpoint")
    t_last = sent[-1]
    wait_text(c, "Failsafe: offboard control lost", 3.0)
    wait_text(c, "Failsafe activated: switching to Hold", 1.0)
    t_lost = next(t for t, text in log if "offboard control lost" in text)
    lost_after = t_lost - t_last
    # Not before COM_OF_LOSS_T; within COM_OF_LOSS_T + 0.1 s (+ 50 ms for the STATUSTEXT's trip).
    assert 0.49 <= lost_after <= 0.5 + 0.1 + 0.05, f"offboard loss reported {lost_after:.3f} s after the last setpoint"
    hb = vehicle_hb(c, cond=lambda m: m.custom_mode == PX4_MODE["LOITER"])
    assert hb.system_status == CRITICAL, hb.to_dict()
    # Holds where it was.
    p0 = c.fresh("LOCAL_POSITION_NED")
    c.pump(2.0)
    p1 = c.fresh("LOCAL_POSITION_NED")
    assert math.dist((p0.x, p0.y, p0.z), (p1.x, p1.y, p1.z)) < 0.3
    assert math.dist((p1.x, p1.y, p1.z), (1.0, 0.0, -3.0)) < 0.5
    print(f"offboard loss -> Hold reported after {lost_after * 1000:.0f} ms (COM_OF_LOSS_T 500 ms)")


def test_data_link_loss_lands_after_com_dl_loss_t(sitl_factory, client_factory):
    speed = 3.0
    s = sitl_factory(speed_factor=speed)
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    set_params(c, [("COM_DL_LOSS_T", 5), ("NAV_DLL_ACT", 3)])
    c.arm_and_takeoff()
    n0 = len(c.statustexts)
    log = text_times(c)
    c.send_heartbeat = False
    t_last_hb = c._next_hb - 1.0  # MavClient sends its heartbeat at 1 Hz; this was the last one
    wait_text(c, "Connection to ground station lost", 10.0)
    t_lost = next(t for t, text in log if "ground station lost" in text)
    lost_after_sim = (t_lost - t_last_hb) * speed
    assert 4.9 <= lost_after_sim <= 5.0 + 0.5, f"data link loss after {lost_after_sim:.2f} s simulated"
    hb = vehicle_hb(c, cond=lambda m: m.custom_mode == PX4_MODE["LAND"])
    assert hb.system_status == CRITICAL
    assert any("switching to Land" in t for t in texts_since(c, n0)), texts_since(c, n0)
    c.wait_armed(False, timeout=20.0)
    # Heartbeats again: reported.
    c.send_heartbeat = True
    wait_text(c, "Connection to ground station regained", 5.0)
    print(f"data link loss detected {lost_after_sim:.2f} s (simulated) after the last GCS heartbeat")


def test_battery_critical_returns_then_lands(sitl_factory, client_factory):
    speed = 3.0
    s = sitl_factory(speed_factor=speed)
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    set_params(c, [("SIM_BAT_DRAIN", 25.0), ("COM_LOW_BAT_ACT", 3), ("RTL_RETURN_ALT", 5.0)])
    # The API link streams BATTERY_STATUS at PX4's Onboard 0.5 Hz: at this drain (4 %/s) a sample
    # would be up to 8 % stale. Ask for 10 Hz on this link, as a client that watches it does.
    ack = c.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_BATTERY_STATUS, 100_000)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    c.arm_and_takeoff()
    n0 = len(c.statustexts)
    batt = []
    c.hooks.append(lambda m: batt.append(m.battery_remaining) if m.get_type() == "BATTERY_STATUS" else None)
    wait_text(c, "Low battery level", 40.0)
    wait_text(c, "Critical battery level", 20.0)
    at_critical = batt[-1]
    wait_text(c, "Failsafe activated: switching to Return", 2.0)
    wait_text(c, "Emergency battery level", 10.0)
    wait_text(c, "Failsafe activated: switching to Land", 2.0)
    hb = vehicle_hb(c)
    assert hb.system_status == CRITICAL
    c.wait_armed(False, timeout=30.0)
    order = [t for t in texts_since(c, n0) if "battery" in t.lower() or "Failsafe" in t]
    assert order.index("Critical battery level") < order.index("Failsafe activated: switching to Return") < order.index(
        "Failsafe activated: switching to Land"), order
    assert at_critical <= 8, f"BATTERY_STATUS {at_critical} % at the critical warning (BAT_CRIT_THR 7 %)"
    print(f"battery failsafe sequence: {order}")


def test_geofence_hold_then_return(sitl_factory, client_factory):
    s = sitl_factory(speed_factor=3.0)
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    set_params(c, [("GF_MAX_HOR_DIST", 12.0), ("GF_ACTION", 2), ("RTL_RETURN_ALT", 5.0)])
    c.arm_and_takeoff()
    lat, lon = ned_to_geodetic(30.0, 0.0)
    n0 = len(c.statustexts)
    ack = c.command_int(mav.MAV_CMD_DO_REPOSITION, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, -1, 1, 0, math.nan,
                        round(lat * 1e7), round(lon * 1e7), 4.0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    wait_text(c, "Geofence exceeded", 20.0)
    hb = vehicle_hb(c)
    assert hb.system_status == CRITICAL and hb.custom_mode == PX4_MODE["LOITER"]
    c.pump(3.0)
    p = c.fresh("LOCAL_POSITION_NED")
    assert 12.0 < p.x < 18.0, f"GF_ACTION 2 (Hold): stopped just outside 12 m, at {p.x:.2f} m"
    c.pump(1.0)
    assert abs(c.fresh("LOCAL_POSITION_NED").x - p.x) < 0.3, "holds"

    # Vertical fence with Return: horizontal off, 8 m ceiling, climb above it.
    set_params(c, [("GF_MAX_HOR_DIST", 0.0), ("GF_MAX_VER_DIST", 8.0), ("GF_ACTION", 3)])
    ack = c.command_int(mav.MAV_CMD_DO_REPOSITION, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, -1, 1, 0, math.nan,
                        round(lat * 1e7), round(lon * 1e7), 15.0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    c.wait_until(lambda: sum("Geofence exceeded" in t for t in texts_since(c, n0)) >= 2, 20.0, "second breach")
    wait_text(c, "Failsafe activated: switching to Return", 2.0)
    c.wait_armed(False, timeout=60.0)
    p = c.fresh("LOCAL_POSITION_NED")
    assert math.hypot(p.x, p.y) < 1.0, f"returned home: {p.x:.2f}, {p.y:.2f}"


def test_no_failsafe_acts_while_disarmed(sitl_factory, client_factory):
    speed = 4.0
    s = sitl_factory(speed_factor=speed)
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    set_params(c, [("COM_DL_LOSS_T", 5), ("NAV_DLL_ACT", 3), ("COM_LOW_BAT_ACT", 2), ("SIM_BAT_DRAIN", 0.2)])
    statuses = set()
    modes = set()

    def hook(m):
        if m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1 and m.type != mav.MAV_TYPE_GCS:
            statuses.add(m.system_status)
            modes.add(m.custom_mode)

    c.hooks.append(hook)
    # Offboard, disarmed: setpoints, switch, stop -> back to Hold quietly.
    c.start_stream("setpoint", lambda: c.position_target_msg(0.0, 0.0, -2.0, 0.0), 20.0)
    c.pump(0.3)
    assert c.set_mode("OFFBOARD").result == mav.MAV_RESULT_ACCEPTED
    c.wait_mode("OFFBOARD")
    c.stop_stream("setpoint")
    c.wait_mode("LOITER", timeout=5.0)
    # GCS heartbeats stop and the battery empties while disarmed.
    c.send_heartbeat = False
    wait_text(c, "Connection to ground station lost", 10.0)
    wait_text(c, "Critical battery level", 20.0)
    c.pump(2.0)
    assert not any("Failsafe" in t for t in c.statustexts), c.statustexts
    assert statuses == {STANDBY}, f"system_status seen {statuses}"
    assert modes <= {PX4_MODE["LOITER"], PX4_MODE["OFFBOARD"]}, modes
    hb = vehicle_hb(c)
    assert hb.custom_mode == PX4_MODE["LOITER"] and not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED
    # ... and the empty battery refuses arming.
    c.send_heartbeat = True
    ack = c.arm()
    assert ack.result == mav.MAV_RESULT_TEMPORARILY_REJECTED
    wait_text(c, "Arming denied: low battery", 2.0)
