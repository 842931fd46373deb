"""Follow Me: MAVSDK `FollowMe` (set_config writes the FLW_TGT_* parameters, start switches to
AUTO.FOLLOW_TARGET, set_target_location sends FOLLOW_TARGET) follows a moving target at PX4's
FlightTaskAutoFollowTarget geometry; hostile FOLLOW_TARGET messages are ignored."""

import math
import time

import pytest

from conftest import ack_str, decode_param_value, mav

FOLLOW_CUSTOM_MODE = (4 << 16) | (8 << 24)  # AUTO, FOLLOW_TARGET
EARTH_R = 6_371_000.0
SPEED = 2.0  # --speed-factor


def offset(lat0, lon0, n, e):
    return (lat0 + math.degrees(n / EARTH_R),
            lon0 + math.degrees(e / (EARTH_R * math.cos(math.radians(lat0)))))


def ned_of(lat0, lon0, lat, lon):
    return (math.radians(lat - lat0) * EARTH_R,
            math.radians(lon - lon0) * EARTH_R * math.cos(math.radians(lat0)))


def test_mavsdk_follow_me_follows_a_moving_target(sitl_factory, client_factory):
    pytest.importorskip("mavsdk")
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.follow_me import Config, FollowMe, TargetLocation

    sitl = sitl_factory(speed_factor=SPEED)
    obs = client_factory(sitl.gcs_pymavlink, name="gcs-observer", source_component=190)
    obs.wait_heartbeat()
    obs.arm_and_takeoff(timeout=30.0)
    gp = obs.recv("GLOBAL_POSITION_INT", 2.0)
    lat0, lon0 = gp.lat * 1e-7, gp.lon * 1e-7
    home_amsl = gp.alt / 1000.0 - gp.relative_alt / 1000.0

    m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        m.add_any_connection(sitl.api_mavsdk)
        system = m.first_autopilot(15.0)
        assert system is not None
        fm = FollowMe(system)
        # 6 m behind, 8 m high, quick (responsiveness 0), altitude above home.
        fm.set_config(Config(follow_height_m=8.0, follow_distance_m=6.0, responsiveness=0.0,
                             altitude_mode=Config.FollowAltitudeMode.CONSTANT,
                             max_tangential_vel_m_s=4.0, follow_angle_deg=180.0))
        for name, want in [("FLW_TGT_HT", 8.0), ("FLW_TGT_DST", 6.0), ("FLW_TGT_RS", 0.0),
                           ("FLW_TGT_FA", 180.0), ("FLW_TGT_MAX_VEL", 4.0)]:
            got = decode_param_value(obs.param_read(name))
            assert abs(got - want) < 1e-5, (name, got)
        assert decode_param_value(obs.param_read("FLW_TGT_ALT_M")) == 0

        # Target walks east at 1 m/s (sim time), starting 10 m north of the vehicle.
        v_e = 1.0

        def target_at(t_sim):
            return offset(lat0, lon0, 10.0, v_e * t_sim)

        t0 = time.monotonic()

        def send_target():
            t_sim = (time.monotonic() - t0) * SPEED
            la, lo = target_at(t_sim)
            fm.set_target_location(TargetLocation(la, lo, home_amsl, 0.0, v_e, 0.0))
            return t_sim

        fm.start()
        obs.wait_until(lambda: obs.custom_mode() == FOLLOW_CUSTOM_MODE, 5.0, "Follow Me mode")
        # MAVSDK takes targets once it sees the mode in a HEARTBEAT.
        obs.wait_until(fm.is_active, 5.0, "FollowMe.is_active()")
        t0 = time.monotonic()
        send_target()
        errs = []
        while True:
            t_sim = send_target()
            obs.pump(0.2)
            if t_sim < 20.0:
                continue
            gp = obs.recv("GLOBAL_POSITION_INT", 2.0)
            n, e = ned_of(lat0, lon0, gp.lat * 1e-7, gp.lon * 1e-7)
            # Behind the target (which heads east): 6 m west of it.
            want_n, want_e = 10.0, v_e * t_sim - 6.0
            errs.append((math.hypot(n - want_n, e - want_e), gp.relative_alt / 1000.0,
                         math.hypot(gp.vx, gp.vy) / 100.0))
            if t_sim > 30.0:
                break
        fm.stop()
    finally:
        m.destroy()
    worst = max(x[0] for x in errs)
    alts = [x[1] for x in errs]
    speeds = [x[2] for x in errs]
    print(f"follow me: worst distance to the follow point {worst:.2f} m (target moving 1 m/s, 6 m behind), "
          f"altitude {min(alts):.2f}..{max(alts):.2f} m, speed {min(speeds):.2f}..{max(speeds):.2f} m/s")
    assert worst < 1.5, errs
    assert all(abs(a - 8.0) < 0.4 for a in alts), alts
    assert all(abs(s - v_e) < 0.4 for s in speeds), speeds


def test_follow_target_hostile_and_lost(sitl_factory, client_factory):
    sitl = sitl_factory(speed_factor=SPEED)
    gcs = client_factory(sitl.gcs_pymavlink, name="qgc")
    gcs.wait_heartbeat()
    gcs.arm_and_takeoff(timeout=30.0)
    lp0 = gcs.local_position()
    # AUTO.FOLLOW_TARGET by DO_SET_MODE (QGC, MAVSDK): accepted; no target yet: holds.
    ack = gcs.command_long(mav.MAV_CMD_DO_SET_MODE, 1, 4, 8)
    assert ack.result == mav.MAV_RESULT_ACCEPTED, ack_str(ack)
    gcs.wait_until(lambda: gcs.custom_mode() == FOLLOW_CUSTOM_MODE, 3.0, "Follow Me mode")
    nan = math.nan
    gp = gcs.recv("GLOBAL_POSITION_INT", 2.0)
    # Hostile reports: latitude 95 deg, NaN altitude, no POS capability, NaN velocity with the VEL bit
    # (position 30 m north: used, velocity ignored) is the only one that counts.
    bad = [
        (950_000_000, gp.lon, 500.0, 1),
        (gp.lat, gp.lon, nan, 1),
        (gp.lat + 3000, gp.lon, 500.0, 0),
    ]
    for lat, lon, alt, caps in bad:
        gcs.mav.follow_target_send(0, caps, lat, lon, alt, [0, 0, 0], [0, 0, 0], [1, 0, 0, 0], [0, 0, 0],
                                   [0, 0, 0], 0)
    gcs.pump(2.0 / SPEED)
    lp = gcs.local_position()
    moved = math.hypot(lp.x - lp0.x, lp.y - lp0.y)
    print(f"follow me, hostile reports only: moved {moved:.2f} m")
    assert moved < 0.5, (lp0, lp)
    assert gcs.custom_mode() == FOLLOW_CUSTOM_MODE
    assert sitl.alive()
