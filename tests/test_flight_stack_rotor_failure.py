"""A dead rotor in the middle of a MAVSDK mission: octo-x and hexa-x fly a 4-waypoint mission
(return to launch at the end); when MAVSDK reports the second waypoint done, the MAVSDK Failure
plugin sets rotor 3 OFF (MAV_CMD_INJECT_FAILURE, SYS_FAILURE_EN = 1). The plant's rotor stops;
the firmware learns it from the ESC telemetry (measured speed against command), masks the rotor
and reallocates. Checked: the failure detector's STATUSTEXT, the altitude deviation in the 5 s
(simulated) after the failure (aim < 1 m), the mission completes, the vehicle lands within 1 m of
home and disarms. Figures printed (docs/flight-stack.md).
"""

import time

import pytest

from missionlib import MavsdkDrone as Drone
from missionlib import horizontal_distance_m, ned_to_geodetic, wait_for

mavsdk = pytest.importorskip("mavsdk")
from mavsdk.plugins.failure import Failure, FailureType, FailureUnit  # noqa: E402
from mavsdk.plugins.mission import MissionItem, MissionPlan  # noqa: E402

SPEED = 4.0
ALT_M = 5.0
WAYPOINTS = [(12.0, 0.0), (12.0, 12.0), (0.0, 12.0), (0.0, 4.0)]
FAILED_ROTOR = 3
WATCH_AFTER_FAILURE_S = 5.0  # simulated


@pytest.mark.parametrize("airframe", ["octo-x", "hexa-x"])
def test_mission_goes_on_after_rotor_3_off(airframe, sitl_factory, client_factory):
    s = sitl_factory("--airframe", airframe, speed_factor=SPEED)
    obs = client_factory(s.gcs_pymavlink, name="gcs-observer", source_component=190)
    obs.wait_heartbeat()
    assert obs.heartbeat().type == {"octo-x": 14, "hexa-x": 13}[airframe]
    drone = Drone(s.api_mavsdk)
    try:
        tel, mission = drone.telemetry, drone.mission
        wait_for(tel.health_all_ok, 20.0, "health_all_ok")
        home = tel.home()
        origin = (home.latitude_deg, home.longitude_deg, home.absolute_altitude_m)
        # MAVSDK's Failure plugin reads SYS_FAILURE_EN when it starts (DISABLED while 0).
        drone.param.set_param_int("SYS_FAILURE_EN", 1)
        failure = Failure(drone.system)
        drone.param.set_param_float("RTL_RETURN_ALT", ALT_M)
        items = []
        for n, e in WAYPOINTS:
            lat, lon = ned_to_geodetic(n, e, origin)
            items.append(MissionItem(latitude_deg=lat, longitude_deg=lon, relative_altitude_m=ALT_M,
                                     is_fly_through=False, acceptance_radius_m=1.0))
        mission.set_return_to_launch_after_mission(True)
        mission.upload_mission(MissionPlan(items))
        drone.action.arm()
        mission.start_mission()
        wait_for(tel.armed, 5.0, "armed")

        alts = []  # (time_boot_ms, relative altitude m) from the observer
        obs.hooks.append(lambda m: m.get_type() == "GLOBAL_POSITION_INT"
                         and alts.append((m.time_boot_ms, m.relative_alt / 1000.0)))
        deadline = time.monotonic() + 60.0 / SPEED + 20.0
        while not any(c >= 2 for c, _ in drone.progress):
            obs.pump(0.05)
            assert time.monotonic() < deadline, f"waypoint 2 never done: {drone.progress}"
        t_fail = alts[-1][0]
        failure.inject(FailureUnit.SYSTEM_MOTOR, FailureType.OFF, FAILED_ROTOR)
        obs.pump(WATCH_AFTER_FAILURE_S / SPEED)
        after = [a for t, a in alts if t_fail <= t <= t_fail + WATCH_AFTER_FAILURE_S * 1000]
        deviation = max(abs(a - ALT_M) for a in after)
        while tel.armed():
            obs.pump(0.1)
            assert time.monotonic() < deadline + 30.0, f"mission not done; progress {drone.progress}"
        obs.pump(0.5)
        pos = tel.position()
        d_home = horizontal_distance_m(pos.latitude_deg, pos.longitude_deg, origin[0], origin[1])
        detected = [t for t in obs.statustexts if f"motor {FAILED_ROTOR}" in t]
        print(f"{airframe}: rotor {FAILED_ROTOR} OFF after waypoint 2: altitude deviation "
              f"{deviation:.3f} m over {WATCH_AFTER_FAILURE_S} s; progress {drone.progress}; landed "
              f"{d_home:.3f} m from home; detector {detected}")
        assert detected, f"no motor-failure STATUSTEXT: {obs.statustexts}"
        assert deviation < 1.0, f"altitude deviation {deviation} m"
        assert mission.is_mission_finished(), drone.progress
        assert d_home < 1.0, f"landed {d_home} m from home"
        assert abs(pos.relative_altitude_m) < 0.3
    finally:
        drone.close()
