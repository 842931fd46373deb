"""SITL sensor models over real pymavlink (issue 18): the sensor messages carry the models'
samples (PX4-like noise by default, SIM_SENS_MODEL 1), SIM_GPS_USED sets the satellites, and
MAV_CMD_INJECT_FAILURE on the sensor units (SYS_FAILURE_EN 1) turns a GPS OFF (no fix), a baro
WRONG (+20 m: pressure about 2.3 hPa lower), a magnetometer GARBAGE (NaN samples) and back OK;
units that are not simulated are UNSUPPORTED. With EKF2_EN 1 the vehicle flies on its estimate:
arming is refused right after boot (PX4's "ekf2 not ready" checks), accepted once the filter has
converged; a GARBAGE GPS is gated (the estimate stays finite, the vehicle holds its altitude) and
a baro OFF falls back to the GPS height.
"""

import math
import statistics
import time

from conftest import mav

ACCEPTED = mav.MAV_RESULT_ACCEPTED
INJECT = mav.MAV_CMD_INJECT_FAILURE
INT32 = mav.MAV_PARAM_TYPE_INT32
GPS, BARO, MAG, FLOW = 4, 3, 2, 5
OK, OFF, GARBAGE, WRONG = 0, 1, 3, 4
SPEED = 3.0


def collect(c, mtype: str, duration_s: float) -> list:
    got = []
    c.hooks.append(lambda m: m.get_type() == mtype and got.append(m))
    c.pump(duration_s)
    c.hooks.pop()
    return got


def test_sensor_messages_and_injected_sensor_failures(sitl, api):
    imu = collect(api, "HIGHRES_IMU", 1.0)
    assert len(imu) >= 30, len(imu)
    z = [m.zacc for m in imu]
    # At rest: -g plus a turn-on bias (0.1 m/s^2 sigma) and white noise (0.06 m/s^2 per sample).
    assert abs(statistics.mean(z) + 9.81) < 0.5, statistics.mean(z)
    assert 0.01 < statistics.pstdev(z) < 0.3, statistics.pstdev(z)
    g = api.recv("GPS_RAW_INT", 3.0)
    assert (g.fix_type, g.satellites_visible) == (3, 10), g
    api.param_set("SIM_GPS_USED", 4, INT32)
    api.recv("GPS_RAW_INT", 3.0, cond=lambda m: m.satellites_visible == 4, what="4 satellites")

    api.param_set("SYS_FAILURE_EN", 1, INT32)
    assert api.command_long(INJECT, FLOW, OFF, 0).result == mav.MAV_RESULT_UNSUPPORTED
    assert api.command_long(INJECT, GPS, OFF, 2).result == mav.MAV_RESULT_DENIED  # one GPS
    assert api.command_long(INJECT, GPS, OFF, 0).result == ACCEPTED
    api.recv("GPS_RAW_INT", 4.0, cond=lambda m: m.fix_type < 2 and m.satellites_visible == 0,
             what="GPS_RAW_INT without a fix")
    assert api.command_long(INJECT, GPS, OK, 0).result == ACCEPTED
    api.recv("GPS_RAW_INT", 3.0, cond=lambda m: m.fix_type == 3, what="3D fix again")

    api.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_SCALED_PRESSURE, 100_000)
    before = statistics.mean(m.press_abs for m in collect(api, "SCALED_PRESSURE", 1.0))
    assert api.command_long(INJECT, BARO, WRONG, 0).result == ACCEPTED
    api.pump(0.3)
    after = statistics.mean(m.press_abs for m in collect(api, "SCALED_PRESSURE", 1.0))
    # 20 m higher at 488 m AMSL: about 2.26 hPa less.
    assert 1.9 < before - after < 2.6, (before, after)
    assert api.command_long(INJECT, BARO, OK, 0).result == ACCEPTED

    assert api.command_long(INJECT, MAG, GARBAGE, 0).result == ACCEPTED
    mags = [m.xmag for m in collect(api, "HIGHRES_IMU", 1.0)]
    assert any(math.isnan(x) for x in mags), mags[:10]
    assert api.command_long(INJECT, MAG, OK, 0).result == ACCEPTED
    api.pump(0.3)
    assert all(math.isfinite(m.xmag) for m in collect(api, "HIGHRES_IMU", 0.5))


def arm_when_ready(c, timeout_s: float) -> float:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        if c.arm().result == ACCEPTED:
            return time.monotonic() - t0
        c.pump(0.3)
    raise AssertionError(f"not armed within {timeout_s} s: {c.statustexts[-3:]}")


def truth_alt_m(c) -> float:
    return c.recv("HIL_STATE_QUATERNION", 2.0).alt / 1000.0 - 488.0


def test_ekf_in_the_loop_gates_garbage_gps_and_falls_back_to_gps_height(sitl_factory, client_factory):
    s = sitl_factory(speed_factor=SPEED)
    api = client_factory(s.api_pymavlink, name="api")
    api.wait_heartbeat()
    api.param_set("EKF2_EN", 1, INT32)
    api.param_set("SYS_FAILURE_EN", 1, INT32)
    api.param_set("MIS_TAKEOFF_ALT", 5.0)
    # Right after boot the filter has not converged: refused with PX4's reason, as PX4 does.
    first = api.arm()
    assert first.result != ACCEPTED, "armed before the estimator converged"
    assert any("denied" in t.lower() or "preflight fail" in t.lower() for t in api.statustexts), \
        api.statustexts
    waited = arm_when_ready(api, 30.0 / SPEED + 5.0)
    print(f"arming accepted {waited * SPEED:.1f} s (simulated) after the first refusal")
    assert api.takeoff().result == ACCEPTED
    api.wait_until(lambda: truth_alt_m(api) > 4.5, 20.0 / SPEED + 5, "takeoff to 5 m")
    api.pump(2.0 / SPEED)

    assert api.command_long(INJECT, GPS, GARBAGE, 0).result == ACCEPTED
    lps = collect(api, "LOCAL_POSITION_NED", 4.0 / SPEED)
    alt = truth_alt_m(api)
    assert lps and all(math.isfinite(v) for m in lps for v in (m.x, m.y, m.z, m.vx, m.vy, m.vz))
    assert abs(alt - 5.0) < 1.0, f"altitude {alt} m with a GARBAGE GPS"
    assert api.mode_name() in ("LOITER", "LAND", "TAKEOFF"), api.mode_name()
    assert api.command_long(INJECT, GPS, OK, 0).result == ACCEPTED
    api.pump(3.0 / SPEED)

    assert api.command_long(INJECT, BARO, OFF, 0).result == ACCEPTED
    alts = []
    api.hooks.append(lambda m: m.get_type() == "HIL_STATE_QUATERNION"
                     and alts.append(m.alt / 1000.0 - 488.0))
    api.pump(6.0 / SPEED)
    assert alts and max(abs(a - 5.0) for a in alts) < 1.0, f"baro OFF: truth altitude {min(alts)}..{max(alts)}"
    assert api.mode_name() == "LOITER", api.mode_name()
    print(f"baro OFF 6 s: truth altitude {min(alts):.2f}..{max(alts):.2f} m (hold 5 m)")
