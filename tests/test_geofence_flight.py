"""The geofence and the rally points in flight, with pymavlink over UDP (docs/geofence.md):

- an offboard velocity setpoint pushed towards an inclusion fence edge: with GF_PREDICT 1 the
  breach triggers on the predicted stopping point and the vehicle holds (GF_ACTION 2) before the
  edge; with GF_PREDICT 0 it triggers when the position crosses it, within PX4's fence-check
  period (0.2 s) of the crossing;
- a mission waypoint inside an exclusion zone: the upload is accepted (PX4's MAVLink layer) but the
  mission is infeasible, as PX4's navigator says ("Geofence violation for waypoint 2"): MISSION_START
  is DENIED; a mission whose leg (not a waypoint) crosses the zone flies and stops at its boundary;
- Return with two rally points goes to the nearest one (RTL_TYPE 0) and lands there."""

import math

from conftest import PX4_MODE, mav
from missionlib import MISSION_ACCEPTED, ned_to_geodetic, upload, waypoint
from test_geofence_protocol import FENCE, RALLY, circle, polygon, rally, square

SPEED = 4.0
I32 = mav.MAV_PARAM_TYPE_INT32
CHECK_INTERVAL_S = 0.2  # PX4 navigator GEOFENCE_CHECK_INTERVAL_US


def start(sitl_factory, client_factory):
    s = sitl_factory(speed_factor=SPEED)
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    c.wait_position_valid()
    return s, c


def track(c):
    """Record (time_boot_ms s, x, y) of every LOCAL_POSITION_NED and, per STATUSTEXT, the index
    of the next position sample."""
    log = {"pos": [], "texts": []}

    def hook(m):
        if m.get_type() == "LOCAL_POSITION_NED":
            log["pos"].append((m.time_boot_ms / 1000.0, m.x, m.y))
        elif m.get_type() == "STATUSTEXT":
            log["texts"].append((m.text, len(log["pos"])))

    c.hooks.append(hook)
    return log


def wait_mode_hb(c, name, timeout):
    return c.recv("HEARTBEAT", timeout, cond=lambda m: m.get_srcComponent() == 1 and m.type != mav.MAV_TYPE_GCS
                  and m.custom_mode == PX4_MODE[name], what=f"HEARTBEAT in {name}")


def breaches(log):
    return [k for text, k in log["texts"] if "Geofence exceeded" in text]


def test_offboard_push_across_the_fence(sitl_factory, client_factory):
    s, c = start(sitl_factory, client_factory)
    edge_n = 20.0
    assert upload(c, polygon(square(0.0, 0.0, edge_n)), FENCE).ack.type == MISSION_ACCEPTED
    c.param_set("GF_PREDICT", 1, I32)
    c.arm_and_takeoff()
    log = track(c)
    v = 3.0
    c.stream_velocity(v, 0.0, 0.0, 0.0)
    c.pump(0.2)
    assert c.set_mode("OFFBOARD").result == mav.MAV_RESULT_ACCEPTED
    c.wait_until(lambda: breaches(log), 20.0, "Geofence exceeded (predicted)")
    wait_mode_hb(c, "LOITER", 3.0)
    c.pump(3.0)
    k = breaches(log)[0]
    x_trigger = log["pos"][k - 1][1]
    x_max = max(x for _, x, _ in log["pos"])
    print(f"GF_PREDICT 1: breach at x = {x_trigger:.2f} m, stopped at max x = {x_max:.2f} m (edge {edge_n} m)")
    # Braking distance at 3 m/s, MPC_ACC_HOR 3: 1.5 m + 0.2 s * 3 m/s = 2.1 m before the edge.
    assert edge_n - 3.0 < x_trigger < edge_n - 1.5, x_trigger
    assert x_max < edge_n, f"predicted breach: stopped before the edge, max x {x_max:.2f}"

    # Without prediction: the breach comes when the position crosses the edge.
    c.param_set("GF_PREDICT", 0, I32)
    n_pos = len(log["pos"])
    assert c.set_mode("OFFBOARD").result == mav.MAV_RESULT_ACCEPTED
    c.wait_until(lambda: len(breaches(log)) >= 2, 20.0, "Geofence exceeded (position)")
    wait_mode_hb(c, "LOITER", 3.0)
    c.pump(3.0)
    k = breaches(log)[1]
    pos = log["pos"]
    t_cross = next(t for t, x, _ in pos[n_pos:] if x > edge_n)
    t_after = pos[k][0]  # first sample sent after the STATUSTEXT
    period = (pos[-1][0] - pos[n_pos][0]) / max(1, len(pos) - n_pos - 1)
    delay = t_after - t_cross
    x_max = max(x for _, x, _ in pos[n_pos:])
    print(f"GF_PREDICT 0: breach reported {delay:.3f} s (simulated) after the first sample beyond the edge "
          f"(LOCAL_POSITION_NED period {period:.3f} s); stopped at max x = {x_max:.2f} m")
    assert delay <= CHECK_INTERVAL_S + 2 * period, delay
    # Stops within the braking distance (1.5 m) plus the reaction of the check interval.
    assert edge_n < x_max < edge_n + 1.5 + v * CHECK_INTERVAL_S + 0.3, x_max
    hb = c.recv("HEARTBEAT", 3.0, cond=lambda m: m.get_srcComponent() == 1 and m.type != mav.MAV_TYPE_GCS)
    assert hb.system_status == mav.MAV_STATE_CRITICAL
    assert s.alive()


def test_mission_waypoint_in_an_exclusion_zone(sitl_factory, client_factory):
    s, c = start(sitl_factory, client_factory)
    zone_n, radius = 20.0, 5.0
    assert upload(c, [circle(zone_n, 0.0, radius)], FENCE).ack.type == MISSION_ACCEPTED
    n0 = len(c.statustexts)
    bad = [waypoint(5.0, 0.0, 5.0), waypoint(zone_n, 1.0, 5.0), waypoint(35.0, 0.0, 5.0)]
    r = upload(c, bad, 0)
    assert r.ack.type == MISSION_ACCEPTED, r.ack.to_dict()
    c.pump(0.3)
    assert any("Geofence violation for waypoint 2" in t for t in c.statustexts[n0:]), c.statustexts[n0:]
    ack = c.command_long(mav.MAV_CMD_MISSION_START, 0, 0)
    assert ack.result == mav.MAV_RESULT_DENIED, ack
    assert not c.armed()

    # The waypoints are clear of the zone, the leg between them is not: flown, stopped at the edge.
    c.param_set("GF_PREDICT", 1, I32)
    n0 = len(c.statustexts)
    good = [waypoint(0.0, 0.0, 5.0), waypoint(40.0, 0.0, 5.0)]
    assert upload(c, good, 0).ack.type == MISSION_ACCEPTED
    log = track(c)
    ack = c.command_long(mav.MAV_CMD_MISSION_START, 0, 0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED, (ack, c.statustexts[n0:])
    c.wait_until(lambda: breaches(log), 40.0, "Geofence exceeded")
    wait_mode_hb(c, "LOITER", 3.0)
    c.pump(3.0)
    x_max = max(x for _, x, _ in log["pos"])
    edge = zone_n - radius
    print(f"mission leg into the exclusion circle: stopped at max x = {x_max:.2f} m (edge {edge} m)")
    assert edge - 3.0 < x_max <= edge + 0.3, x_max
    assert not any("violation" in t for t in c.statustexts[n0:])


def test_return_goes_to_the_nearest_rally_point(sitl_factory, client_factory):
    s, c = start(sitl_factory, client_factory)
    points = [(30.0, 0.0), (-30.0, 10.0)]
    assert upload(c, [rally(n, e) for n, e in points], RALLY).ack.type == MISSION_ACCEPTED
    c.param_set("RTL_RETURN_ALT", 5.0)
    c.arm_and_takeoff()
    lat, lon = ned_to_geodetic(18.0, 0.0)
    ack = c.command_int(mav.MAV_CMD_DO_REPOSITION, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, -1, 1, 0, math.nan,
                        round(lat * 1e7), round(lon * 1e7), 5.0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    c.wait_reach(18.0, 0.0, -5.0, 0.5, timeout=30.0)
    # 12 m to the rally point (30, 0), 18 m home, 49 m to the other point.
    assert c.set_mode("RTL").result == mav.MAV_RESULT_ACCEPTED
    c.wait_armed(False, timeout=60.0)
    p = c.fresh("LOCAL_POSITION_NED")
    d = math.hypot(p.x - points[0][0], p.y - points[0][1])
    print(f"Return landed {d:.2f} m from the nearest rally point")
    assert d < 1.0, f"landed at ({p.x:.2f}, {p.y:.2f}), {d:.2f} m from the rally point"
