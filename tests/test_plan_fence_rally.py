"""A QGroundControl .plan end to end with MAVSDK 4 (`tests/plans/fence_rally.plan`, written in QGC's
JSON format: takeoff, waypoints, DO_CHANGE_SPEED, NAV_LOITER_TIME, RTL; an inclusion polygon, an
exclusion circle; two rally points): `MissionRaw.import_qgroundcontrol_mission`, then
`upload_mission`, `upload_geofence`, `upload_rally_points` (upstream MAVSDK-Python's
mission_import.py pattern), the downloads give the same items back, and the flight: no breach, the
track stays inside the polygon and out of the circle, and the final RTL lands at the nearest rally
point. Before it, the Geofence plugin (upstream geofence.py's pattern: an inclusion square around
home) uploads, downloads and clears a fence. A pymavlink observer on the GCS link watches."""

import math
from pathlib import Path

import pytest

from conftest import MavClient, Sitl, mav
from missionlib import MavsdkDrone, geodetic_to_ned, wait_for

mavsdk = pytest.importorskip("mavsdk")
from mavsdk.plugins.geofence import Circle, FenceType, Geofence, GeofenceData, Point, Polygon  # noqa: E402
from mavsdk.plugins.mission_raw import MissionRaw  # noqa: E402

PLAN = Path(__file__).resolve().parent / "plans" / "fence_rally.plan"
SPEED = 4.0
FENCE = mav.MAV_MISSION_TYPE_FENCE
RALLY = mav.MAV_MISSION_TYPE_RALLY


def inside(poly_ne, n, e) -> bool:
    """Crossing-number point in polygon (north, east m), for checking the track."""
    inside_ = False
    for (an, ae), (bn, be) in zip(poly_ne, poly_ne[1:] + poly_ne[:1]):
        if (an > n) != (bn > n) and e < ae + (n - an) * (be - ae) / (bn - an):
            inside_ = not inside_
    return inside_


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    """One SITL for the module, a MAVSDK drone on its API link, a pymavlink observer on the GCS link."""
    s = Sitl(tmp_path_factory.mktemp("plan"), "sitl", (), SPEED).start()
    obs = MavClient(s.gcs_pymavlink, name="gcs-observer", source_component=190)
    drone = None
    try:
        obs.wait_heartbeat()
        # The track at 20 Hz (the GCS link's Normal set has LOCAL_POSITION_NED at 1 Hz).
        ack = obs.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 50_000)
        assert ack.result == mav.MAV_RESULT_ACCEPTED
        drone = MavsdkDrone(s.api_mavsdk)
        yield s, drone, obs
    finally:
        if drone is not None:
            drone.close()
        obs.close()
        s.stop()
        assert s.exit_before_stop is None and "panicked" not in s.log_text(), s.log_tail()


def fence_on_vehicle(obs, mission_type):
    from missionlib import download

    return download(obs, mission_type)[1]


def test_mavsdk_geofence_plugin_upload_download_clear(rig):
    s, drone, obs = rig
    wait_for(drone.telemetry.health_all_ok, 20.0, "health_all_ok")
    home = drone.telemetry.home()
    lat, lon = home.latitude_deg, home.longitude_deg
    # Upstream geofence.py: four points 0.0001 deg around home, an inclusion polygon.
    pts = [Point(lat - 0.0001, lon - 0.0001), Point(lat + 0.0001, lon - 0.0001),
           Point(lat + 0.0001, lon + 0.0001), Point(lat - 0.0001, lon + 0.0001)]
    excl = Circle(Point(lat + 0.00005, lon), 3.0, FenceType.EXCLUSION)
    gf = Geofence(drone.system)
    gf.upload_geofence(GeofenceData([Polygon(pts, FenceType.INCLUSION)], [excl]))
    items = fence_on_vehicle(obs, FENCE)
    assert [it.command for it in items] == [5001] * 4 + [5004], [it.command for it in items]
    assert all(it.param1 == 4 for it in items[:4]) and abs(items[4].param1 - 3.0) < 1e-6
    assert abs(items[0].x * 1e-7 - (lat - 0.0001)) < 2e-7
    back = gf.download_geofence()
    assert len(back.polygons) == 1 and len(back.polygons[0].points) == 4 and len(back.circles) == 1
    assert back.polygons[0].fence_type == FenceType.INCLUSION and back.circles[0].fence_type == FenceType.EXCLUSION
    st = obs.fresh("SYS_STATUS")
    assert st.onboard_control_sensors_enabled & mav.MAV_SYS_STATUS_GEOFENCE
    gf.clear_geofence()
    assert fence_on_vehicle(obs, FENCE) == []
    gf.destroy()


def test_qgc_plan_import_upload_and_fly(rig):
    s, drone, obs = rig
    raw = MissionRaw(drone.system)
    data = raw.import_qgroundcontrol_mission(str(PLAN))
    cmds = [it.command for it in data.mission_items]
    assert cmds == [22, 16, 178, 16, 19, 16, 20], cmds
    assert [it.command for it in data.geofence_items] == [5001] * 4 + [5004]
    assert [it.command for it in data.rally_items] == [5100, 5100]
    raw.upload_mission(data.mission_items)
    raw.upload_geofence(data.geofence_items)
    raw.upload_rally_points(data.rally_items)
    # Downloads: the same items (MAVSDK's and a pymavlink one).
    fence = raw.download_geofence()
    assert [(i.command, i.x, i.y) for i in fence] == [(i.command, i.x, i.y) for i in data.geofence_items]
    rally_back = raw.download_rallypoints()
    assert [(i.x, i.y, i.z) for i in rally_back] == [(i.x, i.y, i.z) for i in data.rally_items]
    assert len(fence_on_vehicle(obs, RALLY)) == 2

    home = drone.telemetry.home()
    origin = (home.latitude_deg, home.longitude_deg, home.absolute_altitude_m)
    poly = [geodetic_to_ned(i.x * 1e-7, i.y * 1e-7, origin) for i in data.geofence_items[:4]]
    circ = data.geofence_items[4]
    circ_ne, circ_r = geodetic_to_ned(circ.x * 1e-7, circ.y * 1e-7, origin), circ.param1
    rallies = [geodetic_to_ned(i.x * 1e-7, i.y * 1e-7, origin) for i in data.rally_items]

    drone.param.set_param_float("RTL_RETURN_ALT", 6.0)
    track = []
    obs.hooks.append(lambda m: track.append((m.x, m.y)) if m.get_type() == "LOCAL_POSITION_NED" else None)
    n0 = len(obs.statustexts)
    wait_for(drone.telemetry.health_all_ok, 20.0, "health_all_ok")
    modes = []

    def on_hb(m):
        if m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1 and m.type != mav.MAV_TYPE_GCS:
            armed = bool(m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
            if not modes or modes[-1][1:] != (m.custom_mode, armed):
                lp = obs.last.get("LOCAL_POSITION_NED")
                modes.append((lp.time_boot_ms / 1000 if lp else 0.0, m.custom_mode, armed))

    obs.hooks.append(on_hb)
    drone.action.arm()
    raw.start_mission()
    wait_for(drone.telemetry.armed, 5.0, "armed")
    obs.wait_until(lambda: any(a for _, _, a in modes) and not modes[-1][2], 90.0,
                   "the plan flown and landed (disarmed)")
    print("modes (sim s, custom_mode, armed):", modes)
    obs.pump(0.3)
    texts = obs.statustexts[n0:]
    assert not any("Geofence" in t for t in texts), texts
    assert all(inside(poly, n, e) for n, e in track), "left the inclusion polygon"
    closest = min(math.hypot(n - circ_ne[0], e - circ_ne[1]) for n, e in track)
    assert closest > circ_r, f"entered the exclusion circle ({closest:.2f} m from its centre)"
    x, y = track[-1]
    d = [math.hypot(x - n, y - e) for n, e in rallies]
    print(f"QGC plan: {len(track)} positions, closest to the exclusion circle {closest:.1f} m (r {circ_r} m); "
          f"landed {d[0]:.2f} m from the nearest rally point, {math.hypot(x, y):.1f} m from home")
    assert d[0] < 1.0 and d[0] < d[1], f"landed at ({x:.1f}, {y:.1f}): {d} m from the rally points"
    assert (4 << 16) | (5 << 24) in {m.custom_mode for _, m in obs.heartbeats}, "AUTO.RTL seen"
