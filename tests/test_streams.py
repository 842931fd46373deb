"""Streams as PX4: per-link sets (GCS link "Normal", API link "Onboard"), SET_MESSAGE_INTERVAL on
one link only, REQUEST_DATA_STREAM ignored; and the messages MAVSDK Telemetry reads (odometry,
imu, raw_imu, scaled_imu, rc_status, actuator_output_status, unix_epoch_time) through MAVSDK 4's
own set_rate_* calls, plus Info's flight information."""

import math
import time

import pytest

from conftest import mav
from missionlib import wait_for

mavsdk = pytest.importorskip("mavsdk")
from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk  # noqa: E402
from mavsdk.plugins.info import Info  # noqa: E402
from mavsdk.plugins.telemetry import Telemetry  # noqa: E402


def rates(clients, seconds, types):
    """Messages per second of each type on each client, counted over the same window."""
    for c in clients:
        c.drain()
    start = [{t: c.counts.get(t, 0) for t in types} for c in clients]
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        for c in clients:
            c.pump(0.02)
    return [{t: (c.counts.get(t, 0) - s[t]) / seconds for t in types} for c, s in zip(clients, start)]


def test_per_link_rates_and_request_data_stream_ignored(sitl, client_factory):
    gcs = client_factory(sitl.gcs_pymavlink, name="gcs")
    api = client_factory(sitl.api_pymavlink, name="api")
    gcs.wait_heartbeat()
    api.wait_heartbeat()
    types = ["ATTITUDE", "HIGHRES_IMU", "GLOBAL_POSITION_INT", "ODOMETRY", "SYSTEM_TIME", "SERVO_OUTPUT_RAW"]
    g, a = rates([gcs, api], 3.0, types)
    print("GCS", g, "API", a)
    # PX4 Normal on the GCS link, Onboard on the API link.
    assert 12 <= g["ATTITUDE"] <= 18 and 85 <= a["ATTITUDE"] <= 110, (g, a)
    assert 4 <= g["GLOBAL_POSITION_INT"] <= 6 and 42 <= a["GLOBAL_POSITION_INT"] <= 55
    assert g["HIGHRES_IMU"] == 0 and 42 <= a["HIGHRES_IMU"] <= 55
    assert g["ODOMETRY"] == 0 and 25 <= a["ODOMETRY"] <= 33
    assert g["SYSTEM_TIME"] == 0 and 0.6 <= a["SYSTEM_TIME"] <= 1.4
    assert 0.6 <= g["SERVO_OUTPUT_RAW"] <= 1.4 and 8 <= a["SERVO_OUTPUT_RAW"] <= 11
    # SET_MESSAGE_INTERVAL on the GCS link: HIGHRES_IMU at 10 Hz there, the API link unchanged.
    ack = gcs.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_HIGHRES_IMU, 100_000)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    # MAVProxy's REQUEST_DATA_STREAM (all streams, 1 Hz; then stop) changes nothing, as PX4.
    for start in (1, 0):
        gcs.mav.request_data_stream_send(gcs.target_system, gcs.target_component, mav.MAV_DATA_STREAM_ALL, 1, start)
        api.mav.request_data_stream_send(api.target_system, api.target_component, mav.MAV_DATA_STREAM_ALL, 1, start)
    g, a = rates([gcs, api], 3.0, types)
    print("after: GCS", g, "API", a)
    assert 8 <= g["HIGHRES_IMU"] <= 11 and 42 <= a["HIGHRES_IMU"] <= 55, (g, a)
    assert 12 <= g["ATTITUDE"] <= 18 and 85 <= a["ATTITUDE"] <= 110, (g, a)


@pytest.fixture
def drone(sitl):
    m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    assert m.add_any_connection(sitl.api_mavsdk) == ConnectionResult.SUCCESS
    system = m.first_autopilot(15.0)
    assert system is not None, "MAVSDK discovered no autopilot within 15 s"
    yield system
    m.destroy()


def test_mavsdk_telemetry_imu_odometry_outputs_time(sitl, drone, client_factory):
    tel = Telemetry(drone)
    for f in ("set_rate_imu", "set_rate_scaled_imu", "set_rate_raw_imu", "set_rate_odometry",
              "set_rate_actuator_output_status", "set_rate_unix_epoch_time", "set_rate_rc_status"):
        getattr(tel, f)(20.0)  # raises TelemetryError unless the vehicle ACKs it

    imu = wait_for(lambda: (lambda i: i if i.timestamp_us > 0 else None)(tel.imu()), 5.0, "imu")
    # At rest on the ground: specific force -g on body down, no rotation.
    assert abs(imu.acceleration_frd.down_m_s2 + 9.81) < 0.3, vars(imu.acceleration_frd)
    assert abs(imu.acceleration_frd.forward_m_s2) < 0.3
    assert abs(imu.angular_velocity_frd.down_rad_s) < 0.05
    assert math.isfinite(imu.magnetic_field_frd.forward_gauss)
    scaled = wait_for(lambda: (lambda i: i if i.timestamp_us > 0 else None)(tel.scaled_imu()), 5.0, "scaled_imu")
    assert abs(scaled.acceleration_frd.down_m_s2 + 9.81) < 0.3, vars(scaled.acceleration_frd)
    raw = wait_for(lambda: (lambda i: i if i.timestamp_us > 0 else None)(tel.raw_imu()), 5.0, "raw_imu")
    assert math.isfinite(raw.acceleration_frd.down_m_s2)

    odo = wait_for(lambda: (lambda o: o if o.time_usec > 0 else None)(tel.odometry()), 5.0, "odometry")
    obs = client_factory(sitl.gcs_pymavlink, name="gcs")
    obs.wait_heartbeat()
    lp = obs.local_position()
    assert abs(odo.position_body.z_m - lp.z) < 0.2, (odo.position_body.z_m, lp.z)
    assert abs(odo.q.w) > 0.99

    aos = wait_for(lambda: (lambda s: s if s.active > 0 else None)(tel.actuator_output_status()), 5.0,
                   "actuator_output_status")
    assert aos.active == 4 and aos.actuator[:4] == [900.0] * 4, vars(aos)  # disarmed PWM

    epoch = wait_for(lambda: tel.unix_epoch_time(), 5.0, "unix_epoch_time")
    assert abs(epoch / 1e6 - time.time()) < 5.0, epoch

    # No RC input: RC_CHANNELS is not sent, rc_status says unavailable (as PX4 without RC).
    assert not tel.rc_status().is_available


def test_mavsdk_info_flight_information(sitl, drone):
    info = Info(drone)
    got = []
    info.subscribe_flight_information(lambda fi, _u=None: got.append(fi))
    fi = wait_for(lambda: got and got[-1], 10.0, "flight information")
    assert fi.time_boot_ms > 0
    assert fi.duration_since_arming_ms == 0
