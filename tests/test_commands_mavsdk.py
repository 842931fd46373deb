"""MAVSDK 4 `Action` against the command table of issue 10 (docs/commands.md), unchanged:
set_takeoff_altitude + takeoff, hold (stops a takeoff climb), goto_location (DO_REPOSITION
COMMAND_INT, degE7), set_current_speed (DO_CHANGE_SPEED: the vehicle flies at the new speed),
reboot while armed (PX4's DENIED: MAVSDK raises, nothing changes), reboot on the ground (the
vehicle's state restarts, the takeoff altitude parameter is kept). A pymavlink observer on the GCS
link measures what the vehicle does."""

import math
import time

import pytest

from conftest import HOME, PX4_MODE, mav
from missionlib import ned_to_geodetic, wait_for

mavsdk = pytest.importorskip("mavsdk")
from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk  # noqa: E402
from mavsdk.plugins.action import Action, ActionError  # noqa: E402
from mavsdk.plugins.telemetry import FlightMode, Telemetry  # noqa: E402


@pytest.mark.timeout(120)
def test_mavsdk_action_takeoff_hold_goto_speed_reboot(sitl_factory, client_factory):
    s = sitl_factory(speed_factor=2.0)
    obs = client_factory(s.gcs_pymavlink, name="gcs-observer", source_component=190)
    obs.wait_heartbeat()
    m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        assert m.add_any_connection(s.api_mavsdk) == ConnectionResult.SUCCESS
        system = m.first_autopilot(15.0)
        assert system is not None, "no autopilot discovered"
        action, tel = Action(system), Telemetry(system)
        wait_for(lambda: tel.health().is_armable, 20.0, "is_armable")

        # set_takeoff_altitude writes MIS_TAKEOFF_ALT; takeoff climbs toward it; hold stops the climb.
        action.set_takeoff_altitude(8.0)
        assert abs(action.get_takeoff_altitude() - 8.0) < 1e-6
        action.arm()
        action.takeoff()
        wait_for(lambda: tel.position().relative_altitude_m > 3.0, 20.0, "climbing past 3 m")
        action.hold()
        wait_for(lambda: tel.flight_mode() == FlightMode.HOLD, 5.0, "HOLD after hold()")
        time.sleep(2.0)
        rel = tel.position().relative_altitude_m
        assert 3.0 < rel < 5.5, f"hold() did not stop the climb to 8 m: {rel:.2f} m"
        assert abs(obs.fresh("LOCAL_POSITION_NED").vz) < 0.2

        # goto_location 80 m north at the current altitude; then set_current_speed(2).
        lat, lon = ned_to_geodetic(80.0, 0.0)
        amsl = tel.position().absolute_altitude_m
        action.goto_location(lat, lon, amsl, 0.0)
        wait_for(lambda: math.hypot(*(lambda p: (p.vx, p.vy))(obs.fresh("LOCAL_POSITION_NED"))) > 3.0,
                 10.0, "flying north at cruise speed")
        action.set_current_speed(2.0)
        time.sleep(2.0)
        speeds = []
        t_end = time.monotonic() + 1.0
        while time.monotonic() < t_end:
            p = obs.fresh("LOCAL_POSITION_NED")
            speeds.append(math.hypot(p.vx, p.vy))
        v = sum(speeds) / len(speeds)
        print(f"set_current_speed(2.0): measured ground speed {v:.3f} m/s over {len(speeds)} samples")
        assert abs(v - 2.0) < 0.3, f"ground speed {v:.2f} m/s after set_current_speed(2.0)"

        # Reboot while armed: PX4's DENIED, MAVSDK raises; still flying.
        with pytest.raises(ActionError):
            action.reboot()
        assert tel.armed()
        assert obs.heartbeat().custom_mode == PX4_MODE["LOITER"]

        action.land()
        wait_for(lambda: not tel.armed(), 40.0, "disarmed after landing")
        p = obs.fresh("LOCAL_POSITION_NED")
        assert p.x > 5.0, f"landed where it flew: x {p.x:.1f} m"

        # Reboot on the ground: the state restarts at the spawn point; the parameter is kept.
        action.reboot()
        obs.wait_until(lambda: abs(obs.fresh("LOCAL_POSITION_NED").x) < 0.2, 5.0, "back at the spawn point")
        wait_for(lambda: abs(action.get_takeoff_altitude() - 8.0) < 1e-6, 5.0, "MIS_TAKEOFF_ALT kept")
        assert not tel.armed()
        home = tel.home()
        assert abs(home.latitude_deg - HOME[0]) < 1e-5 and abs(home.longitude_deg - HOME[1]) < 1e-5, home
    finally:
        m.destroy()


@pytest.mark.timeout(90)
def test_mavsdk_action_terminate(sitl_factory, client_factory):
    """Action.terminate (DO_FLIGHTTERMINATION): refused on the ground disarmed (PX4 DENIED, MAVSDK
    raises); armed in the air it stops the motors at once, the vehicle falls, and arming stays
    refused until a reboot."""
    s = sitl_factory(speed_factor=2.0)
    obs = client_factory(s.gcs_pymavlink, name="gcs-observer", source_component=190)
    obs.wait_heartbeat()
    m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        assert m.add_any_connection(s.api_mavsdk) == ConnectionResult.SUCCESS
        system = m.first_autopilot(15.0)
        assert system is not None, "no autopilot discovered"
        action, tel = Action(system), Telemetry(system)
        wait_for(lambda: tel.health().is_armable, 20.0, "is_armable")
        with pytest.raises(ActionError):
            action.terminate()
        assert not tel.armed()

        action.set_takeoff_altitude(6.0)
        action.arm()
        action.takeoff()
        wait_for(lambda: tel.position().relative_altitude_m > 5.0, 25.0, "climbing past 5 m")
        # The fall from 5-6 m lasts about 1.1 s simulated and exceeds 4 m/s for only ~0.7 s of it:
        # the GCS link's 1 Hz LOCAL_POSITION_NED missed it in about one run in three. 50 Hz here.
        ack = obs.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 20_000)
        assert ack.result == mav.MAV_RESULT_ACCEPTED, ack
        action.terminate()
        # Motors off: the vehicle falls freely (no thrust), faster than any controlled descent.
        vz = obs.wait_until(lambda: (lambda v: v if v > 4.0 else None)(obs.fresh("LOCAL_POSITION_NED").vz),
                            5.0, "falling after terminate()")
        print(f"terminate(): falling at {vz:.1f} m/s")
        wait_for(lambda: tel.position().relative_altitude_m < 0.5, 10.0, "on the ground")
        with pytest.raises(ActionError):
            action.arm()
    finally:
        m.destroy()
