"""Figures of docs/estimation.md (SITL sensors section), measured by hand, not in the suite:

    cargo build --release -p sitl --bin octolink
    OCTOLINK_BIN=target/release/octolink .venv/bin/python scripts/sensor_figures.py hover
    OCTOLINK_BIN=target/release/octolink .venv/bin/python scripts/sensor_figures.py gps-off

hover:   time from boot to the first accepted arm, then a 10 m takeoff and 30 s of Hold with the
         default sensor noise (SIM_SENS_MODEL 1, EKF2_EN 1): RMS of the estimate
         (LOCAL_POSITION_NED, ATTITUDE) against the truth (HIL_STATE_QUATERNION), horizontal,
         vertical, attitude.
         `hover uncalibrated` first sets CAL_ACC0_*OFF 0 and *SCALE 1 (the SITL boots with the
         six-point accelerometer calibration of its simulated IMU, docs/estimation.md).
gps-off: Hold at 10 m, SENSOR_GPS OFF: time to the Land mode, time to landed, landing point
         (truth) distance from where the GPS was lost.
"""

from __future__ import annotations

import math
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from conftest import HOME, MavClient, Sitl, mav  # noqa: E402

EARTH_R = 6_378_137.0


def truth_ned(h) -> tuple[float, float, float]:
    lat, lon = h.lat * 1e-7, h.lon * 1e-7
    n = math.radians(lat - HOME[0]) * EARTH_R
    e = math.radians(lon - HOME[1]) * EARTH_R * math.cos(math.radians(HOME[0]))
    return n, e, -(h.alt / 1000.0 - HOME[2])


def rpy_of_quat(q) -> tuple[float, float, float]:
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def start(tmp: Path, speed: float = 2.0):
    s = Sitl(tmp, speed_factor=speed).start()
    c = MavClient(s.api_pymavlink, name="fig")
    c.wait_heartbeat()
    return s, c


def arm_when_ready(c: MavClient, timeout_s: float = 60.0) -> float:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        ack = c.arm()
        if ack.result == mav.MAV_RESULT_ACCEPTED:
            return time.monotonic() - t0
        c.pump(0.5)
    raise AssertionError(f"not armed in {timeout_s} s: {c.statustexts[-3:]}")


def takeoff(c: MavClient, alt_m: float = 10.0) -> None:
    c.param_set("MIS_TAKEOFF_ALT", alt_m)
    c.takeoff()
    c.wait_until(lambda: -c.local_position().z > alt_m - 0.5, 30.0, "takeoff")
    c.pump(3.0)


def hover(tmp: Path) -> None:
    s, c = start(tmp)
    c.param_set("EKF2_EN", 1, mav.MAV_PARAM_TYPE_INT32)
    if "uncalibrated" in sys.argv[2:]:
        for axis in "XYZ":
            c.param_set(f"CAL_ACC0_{axis}OFF", 0.0)
            c.param_set(f"CAL_ACC0_{axis}SCALE", 1.0)
    boot = time.monotonic()
    t_arm = arm_when_ready(c)
    print(f"first accepted arm {t_arm * 2:.1f} s (simulated, speed 2) after the first try")
    print("refusals:", sorted(set(t for t in c.statustexts if "ekf" in t.lower() or "Preflight" in t)))
    takeoff(c)
    eh, ev, ea, ax, am = [], [], [], [], []

    def hook(m):
        if m.get_type() == "HIL_STATE_QUATERNION":
            lp, at = c.last.get("LOCAL_POSITION_NED"), c.last.get("ATTITUDE")
            if lp is None or at is None:
                return
            n, e, d = truth_ned(m)
            eh.append((lp.x - n) ** 2 + (lp.y - e) ** 2)
            ev.append((lp.z - d) ** 2)
            r, p, y = rpy_of_quat(m.attitude_quaternion)
            da = [at.roll - r, at.pitch - p, math.remainder(at.yaw - y, 2 * math.pi)]
            ea.append(sum(x * x for x in da))
            ax.append([x * x for x in da])
            am.append(da)

    c.hooks.append(hook)
    c.pump(30.0)
    rms = lambda v: math.sqrt(sum(v) / len(v))  # noqa: E731
    print(f"hover 60 s (simulated), {len(eh)} samples: horizontal RMS {rms(eh):.3f} m, vertical RMS {rms(ev):.3f} m, "
          f"attitude RMS {math.degrees(rms(ea)):.3f} deg (roll, pitch, yaw "
          f"{', '.join(f'{math.degrees(rms([a[i] for a in ax])):.3f}' for i in range(3))} deg; "
          f"mean {', '.join(f'{math.degrees(sum(a[i] for a in am) / len(am)):+.3f}' for i in range(3))} deg)")
    c.close()
    s.stop()


def gps_off(tmp: Path) -> None:
    s, c = start(tmp)
    c.param_set("SYS_FAILURE_EN", 1, mav.MAV_PARAM_TYPE_INT32)
    c.param_set("EKF2_EN", 1, mav.MAV_PARAM_TYPE_INT32)
    arm_when_ready(c)
    takeoff(c)
    h = c.recv("HIL_STATE_QUATERNION", 2.0)
    lost_at = truth_ned(h)
    ack = c.command_long(mav.MAV_CMD_INJECT_FAILURE, 4, 1, 0)
    sim = lambda: c.recv("HIL_STATE_QUATERNION", 2.0).time_usec / 1e6  # noqa: E731
    t0 = sim()
    print("INJECT_FAILURE GPS OFF:", ack.result)
    c.wait_mode("LAND", timeout=30.0)
    t_land = sim() - t0
    try:
        c.wait_until(lambda: not c.armed(), 60.0, "landed and disarmed")
    except AssertionError:
        h = c.recv("HIL_STATE_QUATERNION", 2.0)
        lp = c.local_position()
        print("not disarmed: truth", truth_ned(h), "estimate", (lp.x, lp.y, lp.z, lp.vz),
              "landed_state", c.landed_state(), "texts", c.statustexts[-5:])
        raise
    t_down = sim() - t0
    n, e, _ = truth_ned(c.recv("HIL_STATE_QUATERNION", 2.0))
    dist = math.hypot(n - lost_at[0], e - lost_at[1])
    print(f"GPS OFF (simulated time): Land after {t_land:.2f} s, disarmed after {t_down:.1f} s, landed {dist:.2f} m from the loss point")
    print("texts:", c.statustexts[-6:])
    c.close()
    s.stop()


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "hover"
    with tempfile.TemporaryDirectory() as d:
        {"hover": hover, "gps-off": gps_off}[what](Path(d))
