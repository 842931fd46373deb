"""MAVSDK 4 flies a mission unchanged: upload 4 waypoints with return-to-launch at the end, start,
progress reported, every waypoint reached within its acceptance radius (seen by a pymavlink
observer on the GCS link: MISSION_ITEM_REACHED and the position at that moment), Return lands
within 1 m of home and disarms, is_mission_finished; the download returns the same items.
Then MAVSDK goto_location (DO_REPOSITION) flies to a point and holds there."""

import math
import threading
import time

import pytest

from missionlib import MavsdkDrone as Drone
from missionlib import geodetic_to_ned, horizontal_distance_m, ned_to_geodetic, wait_for

mavsdk = pytest.importorskip("mavsdk")
from mavsdk.plugins.mission import MissionItem, MissionPlan  # noqa: E402
from mavsdk.plugins.telemetry import FlightMode  # noqa: E402

SPEED = 3.0
WAYPOINTS = [(15.0, 0.0, 10.0), (15.0, 15.0, 12.0), (0.0, 15.0, 10.0), (-5.0, 5.0, 10.0)]
RADIUS_M = 1.5  # acceptance radius sent in each item (param2); NAV_ACC_RAD is 2 m


def mission_items(origin, waypoints, speed_on: int | None = None):
    items = []
    for k, (n, e, alt) in enumerate(waypoints):
        lat, lon = ned_to_geodetic(n, e, origin)
        items.append(
            MissionItem(
                latitude_deg=lat,
                longitude_deg=lon,
                relative_altitude_m=alt,
                speed_m_s=4.0 if k == speed_on else None,
                is_fly_through=False,
                acceptance_radius_m=RADIUS_M,
            )
        )
    return items


def fly_mission(drone: Drone, obs, waypoints, origin, speed_on=None, timeout=90.0):
    """Upload, check the download, fly, and return (reached list, landing position)."""
    tel, action, mission = drone.telemetry, drone.action, drone.mission
    wait_for(tel.health_all_ok, 20.0, "health_all_ok")
    drone.param.set_param_float("RTL_RETURN_ALT", 15.0)
    items = mission_items(origin, waypoints, speed_on)
    mission.set_return_to_launch_after_mission(True)
    mission.upload_mission(MissionPlan(items))

    plan = mission.download_mission()
    assert len(plan.mission_items) == len(items)
    for k, (got, want) in enumerate(zip(plan.mission_items, items)):
        assert abs(got.latitude_deg - want.latitude_deg) < 1e-7 and abs(got.longitude_deg - want.longitude_deg) < 1e-7, k
        assert abs(got.relative_altitude_m - want.relative_altitude_m) < 1e-4, k
        assert abs(got.acceptance_radius_m - RADIUS_M) < 1e-6, k
        assert got.is_fly_through == want.is_fly_through, k
        if k == speed_on:
            assert abs(got.speed_m_s - 4.0) < 1e-6, f"DO_CHANGE_SPEED back on item {k}: {got.speed_m_s}"
    assert mission.get_return_to_launch_after_mission(), "RTL item downloaded"

    reached = []

    def hook(m):
        if m.get_type() == "MISSION_ITEM_REACHED":
            gp = obs.last.get("GLOBAL_POSITION_INT")
            reached.append((m.seq, (gp.lat * 1e-7, gp.lon * 1e-7, gp.relative_alt / 1000) if gp else None))

    obs.hooks.append(hook)
    # The observer reads its socket all along, on a thread: at a high speed factor the GCS link's
    # telemetry fills the socket buffer in well under a second, and the kernel drops what comes
    # next (MISSION_ITEM_REACHED 0 was lost at speed factor 20 while MAVSDK armed and started).
    stop = threading.Event()

    def read_all_along():
        while not stop.is_set():
            obs.pump(0.05)

    reader = threading.Thread(target=read_all_along, daemon=True)
    reader.start()
    try:
        action.arm()
        mission.start_mission()
        wait_for(lambda: tel.flight_mode() == FlightMode.MISSION, 5.0, "MISSION mode")
        wait_for(tel.armed, 5.0, "armed")
        # Done when Return has disarmed.
        wait_for(lambda: not tel.armed(), timeout, "mission done (disarmed after Return)",
                 period=0.1)
        time.sleep(0.5)
    finally:
        stop.set()
        reader.join(timeout=5.0)
    assert not reader.is_alive(), "observer thread did not stop"
    return items, reached


def test_mavsdk_mission_with_rtl(sitl_factory, client_factory):
    s = sitl_factory(speed_factor=SPEED)
    obs = client_factory(s.gcs_pymavlink, name="gcs-observer", source_component=190)
    obs.wait_heartbeat()
    drone = Drone(s.api_mavsdk)
    try:
        wait_for(drone.telemetry.health_all_ok, 20.0, "health_all_ok")
        home = drone.telemetry.home()
        origin = (home.latitude_deg, home.longitude_deg, home.absolute_altitude_m)
        items, reached = fly_mission(drone, obs, WAYPOINTS, origin, speed_on=1)

        # The waypoint items are 0, 1 (+ DO_CHANGE_SPEED 2), 3, 4; RTL 5 (never "reached": Return).
        wp_seq = [0, 1, 3, 4]
        assert [k for k, _ in reached] == [0, 1, 2, 3, 4], f"reached {[k for k, _ in reached]}"
        by_seq = dict(reached)
        dists = []
        for k, seq in enumerate(wp_seq):
            lat, lon, rel = by_seq[seq]
            d = horizontal_distance_m(lat, lon, items[k].latitude_deg, items[k].longitude_deg)
            dists.append(d)
            assert d <= RADIUS_M, f"waypoint {k} reached {d:.2f} m away (radius {RADIUS_M})"
            assert abs(rel - items[k].relative_altitude_m) <= 1.0, f"waypoint {k} at {rel:.2f} m"

        # Progress: 0..3 of 4, then finished (current == total).
        cur = [c for c, _ in drone.progress]
        assert cur[0] == 0 and cur[-1] == 4 and all(t == 4 for _, t in drone.progress), drone.progress
        assert sorted(set(cur)) == [0, 1, 2, 3, 4], drone.progress
        assert drone.mission.is_mission_finished()

        # Return landed at home and disarmed.
        assert not drone.telemetry.armed()
        pos = drone.telemetry.position()
        d_home = horizontal_distance_m(pos.latitude_deg, pos.longitude_deg, origin[0], origin[1])
        assert d_home < 1.0, f"landed {d_home:.2f} m from home"
        print(f"MAVSDK mission: reached at {[round(d, 2) for d in dists]} m (radius {RADIUS_M}), "
              f"landed {d_home:.3f} m from home; progress {drone.progress}")
        assert abs(pos.relative_altitude_m) < 0.3
        modes = {m.custom_mode for _, m in obs.heartbeats}
        assert (4 << 16) | (5 << 24) in modes, "AUTO.RTL seen"
    finally:
        drone.close()


def test_mavsdk_goto_location(sitl_factory, client_factory):
    s = sitl_factory(speed_factor=SPEED)
    drone = Drone(s.api_mavsdk)
    try:
        tel, action = drone.telemetry, drone.action
        wait_for(tel.health_all_ok, 20.0, "health_all_ok")
        home = tel.home()
        origin = (home.latitude_deg, home.longitude_deg, home.absolute_altitude_m)
        action.arm()
        action.takeoff()
        wait_for(lambda: tel.flight_mode() == FlightMode.HOLD and tel.position().relative_altitude_m > 2.2, 20.0,
                 "takeoff done")
        lat, lon = ned_to_geodetic(20.0, -10.0, origin)
        amsl = home.absolute_altitude_m + 6.0
        action.goto_location(lat, lon, amsl, 90.0)

        def there():
            p = tel.position()
            return horizontal_distance_m(p.latitude_deg, p.longitude_deg, lat, lon) < 0.3 and abs(
                p.absolute_altitude_m - amsl) < 0.3

        wait_for(there, 30.0, "goto target within 0.3 m")
        assert tel.flight_mode() == FlightMode.HOLD
        yaw = tel.attitude_euler().yaw_deg
        assert abs((yaw - 90.0 + 180) % 360 - 180) < 5.0, f"yaw {yaw}"
        n, e = geodetic_to_ned(tel.position().latitude_deg, tel.position().longitude_deg, origin)
        assert math.hypot(n - 20.0, e + 10.0) < 0.3
        time.sleep(1.0)
        assert there(), "holds there"
    finally:
        drone.close()
