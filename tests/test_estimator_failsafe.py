"""GPS lost in the middle of a MAVSDK mission, flying on the EKF (EKF2_EN 1, PX4-like sensor
noise): the MAVSDK Failure plugin turns the GPS OFF (MAV_CMD_INJECT_FAILURE SENSOR_GPS) once the
first waypoint is done. As PX4 (failsafe.cpp: an auto mode without a local position falls back to
Land; the EKF declares the position invalid after EKF2_NOAID_TOUT = 5 s without aiding): the
vehicle switches to Land within 5 s + 2 s, descends level on its baro height (PX4 Descend), lands and disarms; the
landing point (ground truth, HIL_STATE_QUATERNION) and the times are printed
(docs/estimation.md). Arming waits for the estimator: MAVSDK's health_all_ok and then arm retries.

Where PX4 lands (docs/estimation.md, "Where PX4 lands"): until the failsafe the mission goes on
on the dead-reckoned position, at most at MPC_XY_CRUISE; then FlightTaskDescend holds the vehicle
level (horizontal acceleration setpoint 0) and descends at MPC_LAND_SPEED, so it coasts on its
speed at the failsafe, slowed only by drag. Both legs are asserted: the failsafe point within
cruise speed x time of the loss point, and the touchdown point within the tilt-error bound of the
drag coast predicted from the truth at the failsafe. On the ground the estimate must rest with the
truth (the ground wander of issue 18).
"""

import math
import time

import pytest

from missionlib import MavsdkDrone as Drone
from missionlib import geodetic_to_ned, horizontal_distance_m, ned_to_geodetic, wait_for

mavsdk = pytest.importorskip("mavsdk")
from mavsdk.plugins.action import ActionError  # noqa: E402
from mavsdk.plugins.failure import Failure, FailureType, FailureUnit  # noqa: E402
from mavsdk.plugins.mission import MissionItem, MissionPlan  # noqa: E402
from mavsdk.plugins.telemetry import FlightMode  # noqa: E402

SPEED = 4.0
ALT_M = 5.0
WAYPOINTS = [(10.0, 0.0), (10.0, 10.0), (0.0, 10.0)]
# EKF2_NOAID_TOUT (5 s) plus 2 s for the commander and the telemetry, simulated.
LAND_WITHIN_S = 7.0
# MPC_XY_CRUISE default, m/s: the mission's speed limit until the failsafe.
CRUISE_M_S = 5.0
# Quadratic drag of the quad-x plant (physics::plant::disturbance, presets): F = rho CdA |v| v / 2,
# rho 1.225 kg/m^3, CdA 0.05 m^2, mass 1.5 kg: dv/dt = -K |v| v with K in 1/m.
DRAG_K_PER_M = 0.5 * 1.225 * 0.05 / 1.5
# Tilt error of the level descent, rad: 1 deg, four times the estimate's roll/pitch RMS
# (0.25 deg, docs/estimation.md hover figure). A constant tilt e gives g e t^2 / 2 of drift.
TILT_ERR_RAD = math.radians(1.0)
# The vehicle's speed at the failsafe can be up to ~0.2 s old in the telemetry sample, and the
# attitude settles from the mission's tilt to level within ~0.5 s: allowance on the coast, m.
TRANSIENT_M = 1.5
# On the ground the estimate must come to rest with the truth (before the fix it wandered at up
# to 4.7 m/s, not decaying). PX4's fake position (reset to zero velocity when it starts in the
# air, 10 m noise until the land detector says landed, then 0.5 m, gated, reset after 0.4 s of
# rejection) leaves a touchdown transient (measured 0.68-0.76 m/s at the disarm) that decays with
# the position loop the 0.5 m fake position closes with the accelerometer noise (EKF2_ACC_NOISE
# 0.35 m/s^2 per 10 ms): omega_n = (q / r)^(1/4) = (0.35^2 x 0.01 / (0.5^2 x 0.1))^(1/4)
# = 0.47 rad/s, damping ~0.7, so e^(-0.33 t). Bounds: the transient at most 1 m/s, and after
# REST_SETTLE_S = 8 s at most 1 m/s x e^(-0.33 x 8) = 0.07 m/s, with a factor 3 for the noise.
REST_TRANSIENT_M_S = 1.0
REST_SETTLE_S = 8.0
REST_SPEED_M_S = 0.2


def coast_m(speed_m_s: float, t_s: float) -> float:
    """Distance a level vehicle coasts in t_s under quadratic drag: ln(1 + K v t) / K."""
    return math.log1p(DRAG_K_PER_M * speed_m_s * t_s) / DRAG_K_PER_M


def test_gps_off_mid_mission_lands_as_px4(sitl_factory, client_factory):
    s = sitl_factory(speed_factor=SPEED)
    obs = client_factory(s.gcs_pymavlink, name="gcs-observer", source_component=190)
    obs.wait_heartbeat()
    truth = []  # (simulated s, lat, lon, vn m/s, ve m/s, alt m AMSL)
    obs.hooks.append(lambda m: m.get_type() == "HIL_STATE_QUATERNION"
                     and truth.append((m.time_usec / 1e6, m.lat * 1e-7, m.lon * 1e-7,
                                       m.vx / 100.0, m.vy / 100.0, m.alt / 1000.0)))
    drone = Drone(s.api_mavsdk)
    try:
        tel, mission = drone.telemetry, drone.mission
        drone.param.set_param_int("EKF2_EN", 1)
        drone.param.set_param_int("SYS_FAILURE_EN", 1)
        failure = Failure(drone.system)
        wait_for(tel.health_all_ok, 30.0, "health_all_ok")
        home = tel.home()
        origin = (home.latitude_deg, home.longitude_deg, home.absolute_altitude_m)
        items = []
        for n, e in WAYPOINTS:
            lat, lon = ned_to_geodetic(n, e, origin)
            items.append(MissionItem(latitude_deg=lat, longitude_deg=lon, relative_altitude_m=ALT_M,
                                     is_fly_through=False, acceptance_radius_m=1.0))
        mission.upload_mission(MissionPlan(items))
        deadline = time.monotonic() + 30.0 / SPEED + 10.0
        while True:  # pre-arm waits for the estimator to converge, as on PX4
            try:
                drone.action.arm()
                break
            except ActionError:
                assert time.monotonic() < deadline, "arming refused for 30 s (simulated)"
                obs.pump(0.2)
        mission.start_mission()
        deadline = time.monotonic() + 40.0 / SPEED + 10.0
        while not any(c >= 1 for c, _ in drone.progress):
            obs.pump(0.05)
            assert time.monotonic() < deadline, f"waypoint 1 never done: {drone.progress}"
        obs.pump(0.2)
        t_lost, lat0, lon0 = truth[-1][:3]
        failure.inject(FailureUnit.SENSOR_GPS, FailureType.OFF, 0)
        # The observer pumps its socket while it waits (its hooks record the truth).
        obs.wait_until(lambda: obs.mode_name() == "LAND", (LAND_WITHIN_S + 3.0) / SPEED + 2.0,
                       "LAND after the GPS loss")
        t_fs, lat_l, lon_l, vn_l, ve_l, _ = truth[-1]
        t_land = t_fs - t_lost
        assert t_land <= LAND_WITHIN_S, f"Land after {t_land} s"
        assert any("position estimate lost" in t for t in obs.statustexts), obs.statustexts
        wait_for(lambda: tel.flight_mode() == FlightMode.LAND, 3.0, "MAVSDK sees LAND")
        obs.wait_until(lambda: not obs.armed(), 40.0 / SPEED + 5.0, "landed and disarmed")
        obs.pump(0.3)
        assert not tel.armed()
        t_down, lat1, lon1 = truth[-1][:3]
        # At rest on the ground with the GPS still off, the estimate rests with the truth.
        rest = []  # (simulated s, estimated horizontal speed m/s)
        obs.hooks.append(lambda m: m.get_type() == "LOCAL_POSITION_NED"
                         and rest.append((m.time_boot_ms / 1e3, math.hypot(m.vx, m.vy))))
        obs.pump((REST_SETTLE_S + 3.0) / SPEED)
        assert rest and rest[-1][0] - rest[0][0] > REST_SETTLE_S + 1.0, rest
        rest_max = max(v for _, v in rest)
        settled = [v for t, v in rest if t - rest[0][0] >= REST_SETTLE_S]
        assert rest_max <= REST_TRANSIENT_M_S, f"estimate wanders on the ground: {rest}"
        assert max(settled) <= REST_SPEED_M_S, f"estimate does not come to rest: {rest}"
        d = horizontal_distance_m(lat0, lon0, lat1, lon1)
        d_fs = horizontal_distance_m(lat0, lon0, lat_l, lon_l)
        # Leg 1: the mission went on, dead-reckoning, at most at cruise speed.
        assert d_fs <= CRUISE_M_S * t_land, f"failsafe point {d_fs:.1f} m from the loss point"
        # Leg 2: a level coast from the failsafe point with its velocity until the touchdown (the
        # first truth sample within 5 cm of the resting altitude).
        ground_alt = truth[-1][5]
        t_touch = next(x[0] for x in truth if x[0] > t_fs and x[5] < ground_alt + 0.05)
        t_desc = t_touch - t_fs
        v_l = math.hypot(vn_l, ve_l)
        c = coast_m(v_l, t_desc)
        n_l, e_l = geodetic_to_ned(lat_l, lon_l, origin[:2])
        n_1, e_1 = geodetic_to_ned(lat1, lon1, origin[:2])
        pred = (n_l + c * vn_l / max(v_l, 1e-6), e_l + c * ve_l / max(v_l, 1e-6))
        miss = math.hypot(n_1 - pred[0], e_1 - pred[1])
        bound = 0.5 * 9.81 * TILT_ERR_RAD * t_desc ** 2 + TRANSIENT_M
        print(f"GPS OFF after waypoint 1: Land {t_land:.2f} s (simulated) after the loss, disarmed "
              f"{t_down - t_lost:.1f} s after it, landed {d:.2f} m from where the GPS was lost; "
              f"failsafe point {d_fs:.2f} m from it at {v_l:.2f} m/s; level coast predicted "
              f"{c:.2f} m in {t_desc:.1f} s to the touchdown, landed {miss:.2f} m from the prediction "
              f"(bound {bound:.2f} m); resting estimate speed max {rest_max:.2f} m/s, "
              f"{max(settled):.3f} m/s after {REST_SETTLE_S:.0f} s; "
              f"texts {obs.statustexts[-4:]}")
        assert miss <= bound, f"touchdown {miss:.2f} m from the level-coast prediction (bound {bound:.2f} m)"
        assert not mission.is_mission_finished()
    finally:
        drone.close()
