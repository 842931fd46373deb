"""Orbit (MAV_CMD_DO_ORBIT): MAVSDK `Action.do_orbit` and QGC's Orbit button (pymavlink COMMAND_INT)
fly PX4's FlightTaskOrbit; ORBIT_EXECUTION_STATUS is streamed; IN_PROGRESS then ACCEPTED; bad input
gets PX4's refusal and changes nothing."""

import math
import time

import pytest

from conftest import ack_str, mav

ORBIT_CUSTOM_MODE = (3 << 16) | (1 << 24)  # POSCTL main mode, ORBIT sub mode
EARTH_R = 6_371_000.0
SPEED = 3.0  # --speed-factor of these tests


def ned_offset_m(lat0, lon0, lat, lon):
    n = math.radians(lat - lat0) * EARTH_R
    e = math.radians(lon - lon0) * EARTH_R * math.cos(math.radians(lat0))
    return n, e


def orbit_figures(obs, center_latlon, seconds):
    """Sample GLOBAL_POSITION_INT / ATTITUDE for `seconds` (wall) and return the worst radius
    error, mean ground speed, worst nose-to-centre error (deg) and the altitudes seen."""
    lat0, lon0 = center_latlon
    radii, speeds, yaw_err, alts = [], [], [], []
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        gp = obs.recv("GLOBAL_POSITION_INT", 2.0)
        n, e = ned_offset_m(lat0, lon0, gp.lat * 1e-7, gp.lon * 1e-7)
        radii.append(math.hypot(n, e))
        speeds.append(math.hypot(gp.vx, gp.vy) / 100.0)
        alts.append(gp.relative_alt / 1000.0)
        att = obs.last.get("ATTITUDE")
        if att is not None:
            want = math.atan2(-e, -n)
            yaw_err.append(abs(math.degrees((att.yaw - want + math.pi) % (2 * math.pi) - math.pi)))
    return radii, speeds, yaw_err, alts


def test_mavsdk_do_orbit_flies_the_circle(sitl_factory, client_factory):
    mavsdk = pytest.importorskip("mavsdk")
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.action import Action, OrbitYawBehavior

    sitl = sitl_factory(speed_factor=SPEED)
    obs = client_factory(sitl.gcs_pymavlink, name="gcs-observer", source_component=190)
    obs.wait_heartbeat()
    obs.arm_and_takeoff(timeout=30.0)
    gp = obs.recv("GLOBAL_POSITION_INT", 2.0)
    home_amsl = gp.alt / 1000.0 - gp.relative_alt / 1000.0
    # Centre 10 m north of the vehicle, radius 10 m: it starts on the circle.
    lat_c = gp.lat * 1e-7 + math.degrees(10.0 / EARTH_R)
    lon_c = gp.lon * 1e-7

    m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        m.add_any_connection(sitl.api_mavsdk)
        system = m.first_autopilot(15.0)
        assert system is not None
        action = Action(system)
        action.do_orbit(10.0, 2.0, OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER, lat_c, lon_c, home_amsl + 4.0)
    finally:
        m.destroy()

    obs.recv("HEARTBEAT", 3.0, cond=lambda h: h.get_srcComponent() == 1 and h.custom_mode == ORBIT_CUSTOM_MODE,
             what="HEARTBEAT in Orbit")
    st = obs.recv("ORBIT_EXECUTION_STATUS", 3.0)
    assert abs(st.radius - 10.0) < 1e-3, st
    assert st.frame == mav.MAV_FRAME_GLOBAL
    assert abs(st.x * 1e-7 - lat_c) < 2e-7 and abs(st.y * 1e-7 - lon_c) < 2e-7, st
    assert abs(st.z - (home_amsl + 4.0)) < 0.05, st

    obs.pump(12.0 / SPEED)  # climb to 4 m and settle on the circle
    radii, speeds, yaw_err, alts = orbit_figures(obs, (lat_c, lon_c), 20.0 / SPEED)
    print(f"orbit r=10 v=2: radius {min(radii):.2f}..{max(radii):.2f} m, mean speed "
          f"{sum(speeds) / len(speeds):.2f} m/s, worst nose-to-centre error {max(yaw_err):.1f} deg, "
          f"altitude {min(alts):.2f}..{max(alts):.2f} m")
    assert max(abs(r - 10.0) for r in radii) < 0.6, (min(radii), max(radii))
    assert abs(sum(speeds) / len(speeds) - 2.0) < 0.2, speeds
    assert max(yaw_err) < 10.0, max(yaw_err)
    assert max(abs(a - 4.0) for a in alts) < 0.3, (min(alts), max(alts))
    # Clockwise seen from above: the bearing from the centre grows.
    gp1 = obs.recv("GLOBAL_POSITION_INT", 2.0)
    obs.pump(2.0 / SPEED)
    gp2 = obs.recv("GLOBAL_POSITION_INT", 2.0)
    b1 = math.atan2(*reversed(ned_offset_m(lat_c, lon_c, gp1.lat * 1e-7, gp1.lon * 1e-7)))
    b2 = math.atan2(*reversed(ned_offset_m(lat_c, lon_c, gp2.lat * 1e-7, gp2.lon * 1e-7)))
    assert 0.0 < (b2 - b1 + math.pi) % (2 * math.pi) - math.pi < 1.0, (b1, b2)


def test_qgc_orbit_button_and_bad_input(sitl_factory, client_factory):
    sitl = sitl_factory(speed_factor=SPEED)
    gcs = client_factory(sitl.gcs_pymavlink, name="qgc")
    gcs.wait_heartbeat()
    gcs.wait_position_valid()
    nan, unset = math.nan, 2**31 - 1

    # On the ground: PX4's "Orbit command rejected", TEMPORARILY_REJECTED.
    ack = gcs.command_int(mav.MAV_CMD_DO_ORBIT, mav.MAV_FRAME_GLOBAL, 5.0, 1.0, 0, nan, unset, unset, nan)
    assert ack.result == mav.MAV_RESULT_TEMPORARILY_REJECTED, ack_str(ack)

    gcs.arm_and_takeoff(timeout=30.0)
    # QGC's Orbit button: COMMAND_INT, centre unset (the current position), NaN speed and altitude,
    # radius -5 (counter-clockwise).
    t0 = time.monotonic()
    ack = gcs.command_int(mav.MAV_CMD_DO_ORBIT, mav.MAV_FRAME_GLOBAL, -5.0, nan, nan, nan, unset, unset, nan)
    assert ack.result == mav.MAV_RESULT_IN_PROGRESS, ack_str(ack)
    final = gcs.recv("COMMAND_ACK", 2.0, cond=lambda m: m.command == mav.MAV_CMD_DO_ORBIT and m._t >= t0
                     and m.result != mav.MAV_RESULT_IN_PROGRESS, what="final DO_ORBIT ACK")
    assert final.result == mav.MAV_RESULT_ACCEPTED, ack_str(final)
    gcs.wait_until(lambda: gcs.custom_mode() == ORBIT_CUSTOM_MODE, 3.0, "Orbit mode")
    st = gcs.recv("ORBIT_EXECUTION_STATUS", 3.0)
    assert abs(st.radius + 5.0) < 1e-3, st

    def status():
        return gcs.recv("ORBIT_EXECUTION_STATUS", 3.0)

    before = status()
    bad = [
        ("radius 500 m", dict(p1=500.0, p2=2.0)),
        ("radius 0.2 m", dict(p1=0.2, p2=1.0)),
        ("speed 20 m/s", dict(p1=5.0, p2=20.0)),
        ("speed +inf", dict(p1=5.0, p2=math.inf)),
        ("yaw behaviour 9", dict(p1=5.0, p2=1.0, p3=9.0)),
        ("latitude 95 deg", dict(p1=5.0, p2=1.0, x=950_000_000, y=85_455_940)),
    ]
    for what, kw in bad:
        args = dict(p1=nan, p2=nan, p3=nan, p4=nan, x=unset, y=unset, z=nan)
        args.update(kw)
        ack = gcs.command_int(mav.MAV_CMD_DO_ORBIT, mav.MAV_FRAME_GLOBAL, **args)
        assert ack.result == mav.MAV_RESULT_DENIED, f"{what}: {ack_str(ack)}"
    # COMMAND_LONG with only a latitude (NaN longitude): an incomplete centre.
    ack = gcs.command_long(mav.MAV_CMD_DO_ORBIT, 5.0, 1.0, nan, nan, 47.4, nan, nan)
    assert ack.result == mav.MAV_RESULT_DENIED, ack_str(ack)
    after = status()
    assert gcs.custom_mode() == ORBIT_CUSTOM_MODE
    assert (after.radius, after.x, after.y, after.z) == (before.radius, before.x, before.y, before.z), (before, after)

    # Faster than sqrt(a r) on a small circle: slowed to the centripetal limit (PX4), accepted.
    ack = gcs.command_long(mav.MAV_CMD_DO_ORBIT, 2.0, 5.0, 0, nan, nan, nan, nan)
    assert ack.result == mav.MAV_RESULT_IN_PROGRESS, ack_str(ack)
    gcs.pump(8.0 / SPEED)
    speeds = [math.hypot(m.vx, m.vy) / 100.0 for m in [gcs.recv("GLOBAL_POSITION_INT", 2.0) for _ in range(20)]]
    print(f"orbit r=2 v=5 requested: speed {min(speeds):.2f}..{max(speeds):.2f} m/s (limit sqrt(2*2) = 2)")
    assert max(speeds) < 2.3, speeds
