"""Several vehicles: `octolink sitl --vehicles 3` runs three in one process (PX4 port layout with
an offset per vehicle, sysid 1..3, spawn points 2 m apart along east); three MAVSDK clients fly
missions at the same time, each seeing only its own vehicle. `--instance N` runs one vehicle per
process with instance N's sysid and spawn point."""

import time

import pytest

from conftest import HOME, TRUE_STATE, MavClient, Sitl
from missionlib import MavsdkDrone as Drone
from missionlib import horizontal_distance_m, ned_to_geodetic, wait_for

mavsdk = pytest.importorskip("mavsdk")
from mavsdk.plugins.mission import MissionItem, MissionPlan  # noqa: E402
from mavsdk.plugins.telemetry import FlightMode  # noqa: E402

N = 3
SPEED = 2.0
SPAWN_SPACING_M = 2.0


@pytest.fixture
def multi_sitl(sitl_factory):
    """One SITL process with N vehicles, each on its own ephemeral ports (from the ready file)."""
    return sitl_factory("--vehicles", N, speed_factor=SPEED, name="multi")


def square(origin, side, alt):
    pts = [(side, 0.0), (side, side), (0.0, side), (0.0, 0.0)]
    items = []
    for n, e in pts:
        lat, lon = ned_to_geodetic(n, e, origin)
        items.append(MissionItem(latitude_deg=lat, longitude_deg=lon, relative_altitude_m=alt,
                                 is_fly_through=True, acceptance_radius_m=2.0))
    return items


def test_three_vehicles_fly_missions_at_once(multi_sitl):
    s = multi_sitl
    banner = s.log_text()
    for k in range(N):
        assert f"instance {k}: sysid {k + 1}" in banner, banner
    assert [v.sysid for v in s.vehicles] == list(range(1, N + 1))
    drones = [Drone(v.mavsdk_url, timeout_s=20.0) for v in s.vehicles]
    try:
        homes = []
        for k, d in enumerate(drones):
            assert d.system.get_system_id() == k + 1
            wait_for(d.telemetry.health_all_ok, 20.0, f"vehicle {k + 1} health_all_ok")
            h = d.telemetry.home()
            homes.append((h.latitude_deg, h.longitude_deg, h.absolute_altitude_m))
        # Spawn points spread along east, 2 m apart, instance 0 at --home.
        assert horizontal_distance_m(homes[0][0], homes[0][1], HOME[0], HOME[1]) < 0.05
        for k in range(1, N):
            d01 = horizontal_distance_m(homes[0][0], homes[0][1], homes[k][0], homes[k][1])
            assert abs(d01 - SPAWN_SPACING_M * k) < 0.05, f"vehicle {k + 1} spawned {d01:.2f} m from vehicle 1"

        # Different missions, started together.
        for k, d in enumerate(drones):
            d.param.set_param_float("RTL_RETURN_ALT", 8.0 + 2 * k)
            d.mission.set_return_to_launch_after_mission(True)
            d.mission.upload_mission(MissionPlan(square(homes[k], 8.0 + 3 * k, 5.0 + k)))
        for d in drones:
            d.action.arm()
        t0 = time.monotonic()
        for d in drones:
            d.mission.start_mission()
        for k, d in enumerate(drones):
            wait_for(lambda d=d: d.telemetry.flight_mode() == FlightMode.MISSION, 5.0, f"vehicle {k + 1} MISSION")

        # All three in the air at once at some point, each at its own altitude.
        alts = {}

        def all_airborne():
            for k, d in enumerate(drones):
                alts[k] = d.telemetry.position().relative_altitude_m
            return all(a > 2.0 for a in alts.values())

        wait_for(all_airborne, 20.0, f"all three airborne, altitudes {alts}")
        wait_for(lambda: all(not d.telemetry.armed() for d in drones), 120.0, "all three landed and disarmed")
        elapsed = time.monotonic() - t0

        # Each client saw only its own vehicle; each mission finished; each landed at its home.
        for k, d in enumerate(drones):
            assert d.mavsdk.system_count() == 1, f"client {k + 1} sees {d.mavsdk.system_count()} systems"
            assert [sys.get_system_id() for sys in d.mavsdk.get_systems()] == [k + 1]
            assert d.mission.is_mission_finished(), f"vehicle {k + 1}: {d.progress}"
            assert [c for c, _ in d.progress][-1] == 4
            p = d.telemetry.position()
            dh = horizontal_distance_m(p.latitude_deg, p.longitude_deg, homes[k][0], homes[k][1])
            assert dh < 1.0, f"vehicle {k + 1} landed {dh:.2f} m from its home"
        print(f"3 missions flown together in {elapsed:.1f} s wall ({elapsed * SPEED:.0f} s simulated)")
    finally:
        for d in drones:
            d.close()


def test_one_process_per_instance(tmp_path, request):
    sitls = []
    request.node._octolink_sitls = sitls
    try:
        for inst in (1, 2):
            # On the true state: the spawn point is checked to 2 cm, below the EKF's noise.
            s = Sitl(tmp_path, f"instance{inst}", ["--instance", inst], 1.0, TRUE_STATE)
            sitls.append(s)
            s.start()
        for inst, s in zip((1, 2), sitls):
            c = MavClient(s.api_pymavlink, name=f"instance{inst}")
            try:
                hb = c.wait_heartbeat()
                assert hb.get_srcSystem() == inst + 1
                gp = c.recv("GLOBAL_POSITION_INT", 5.0)
                d = horizontal_distance_m(HOME[0], HOME[1], gp.lat * 1e-7, gp.lon * 1e-7)
                assert abs(d - SPAWN_SPACING_M * inst) < 0.05, f"instance {inst} spawned {d:.2f} m east of home"
                # East of home, not north.
                assert abs(gp.lat * 1e-7 - HOME[0]) < 2e-7
                assert c.param_value("MAV_SYS_ID") == inst + 1
            finally:
                c.close()
        assert all(s.alive() for s in sitls)
    finally:
        for s in sitls:
            s.stop()
