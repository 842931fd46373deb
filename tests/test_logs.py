"""Flight logs (issue 15, docs/logging.md): the ULog the SITL writes for one arming, read by the real
pyulog and compared with the MAVLink telemetry of the same flight (position within 1e-3 m, arming
and disarming times, mode changes, STATUSTEXTs, parameters); the tlog read back by pymavlink's
mavutil frame for frame and by mavlogdump.py; the flight.ulg of `octolink run` against its CSV."""

from __future__ import annotations

import bisect
import csv
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
from pyulog import ULog

from conftest import OCTOLINK_BIN, PX4_MODE, REPO, mav, mavutil
from missionlib import ned_to_geodetic

ACCEPTED = mav.MAV_RESULT_ACCEPTED

# PX4 vehicle_status.nav_state of each PX4 custom_mode (NAVIGATION_STATE_*).
NAV_STATE = {
    PX4_MODE["MANUAL"]: 0,
    PX4_MODE["ALTCTL"]: 1,
    PX4_MODE["POSCTL"]: 2,
    PX4_MODE["MISSION"]: 3,
    PX4_MODE["LOITER"]: 4,
    PX4_MODE["RTL"]: 5,
    PX4_MODE["OFFBOARD"]: 14,
    PX4_MODE["STABILIZED"]: 15,
    PX4_MODE["TAKEOFF"]: 17,
    PX4_MODE["LAND"]: 18,
}

PX4_TOPICS = {
    "vehicle_status", "vehicle_local_position", "vehicle_global_position", "vehicle_attitude",
    "vehicle_attitude_setpoint", "vehicle_angular_velocity", "vehicle_rates_setpoint",
    "trajectory_setpoint", "actuator_motors", "actuator_outputs", "battery_status",
    "vehicle_land_detected", "failsafe_flags",
    # Issue 18: the sensor models' samples and the estimator's health.
    "sensor_combined", "vehicle_gps_position", "estimator_status", "estimator_innovations",
}
OWN_TOPICS = {"external_wrench_estimate", "ground_effect", "allocation"}


def dedupe(seq):
    out = []
    for x in seq:
        if not out or out[-1][1:] != x[1:]:
            out.append(x)
    return out


def is_subsequence(small, big) -> int:
    """Index in `small` of the first element not found in order in `big` (len(small): all found)."""
    it = iter(big)
    for i, x in enumerate(small):
        if not any(x == y for y in it):
            return i
    return len(small)


@pytest.mark.timeout(120)
def test_sitl_ulog_matches_telemetry_and_tlog_reads_back(sitl_factory, client_factory):
    sitl = sitl_factory(speed_factor=4.0)
    api = client_factory(sitl.api_pymavlink, name="api")
    api.wait_heartbeat()
    seen = []  # every vehicle message, in arrival order
    api.hooks.append(seen.append)
    # LOCAL_POSITION_NED at 100 Hz; the ULog at every tick (OCT_LOG_RATE 1000 Hz), so each
    # telemetry sample has the ULog sample of its tick.
    ack = api.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 10000)
    assert ack.result == ACCEPTED
    assert api.param_set("OCT_LOG_RATE", 1000.0).param_value == pytest.approx(1000.0)
    api.pump(0.6)  # heartbeats before arming
    api.arm_and_takeoff()
    # A reposition 4 m north: the vehicle tilts, so attitude and rate setpoints have something to
    # show.
    lat, lon = ned_to_geodetic(4.0, 0.0)
    ack = api.command_int(mav.MAV_CMD_DO_REPOSITION, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, -1, 1, 0,
                          math.nan, round(lat * 1e7), round(lon * 1e7), 2.5)
    assert ack.result == ACCEPTED
    api.wait_reach(4.0, 0.0, -2.5, tol=0.3, timeout=20.0)
    ack = api.land()
    assert ack.result == ACCEPTED
    api.wait_armed(False, timeout=30.0)
    api.pump(0.5)
    sitl.stop()

    logs = sorted((sitl.data_dir / "0" / "log").glob("*.ulg"))
    assert len(logs) == 1, f"one ULog per arming, found {logs}"
    ulog = ULog(str(logs[0]))
    names = {d.name for d in ulog.data_list}
    assert PX4_TOPICS | OWN_TOPICS <= names, f"missing {(PX4_TOPICS | OWN_TOPICS) - names}"
    assert ulog.msg_info_dict["sys_name"] == "Octolink"
    assert ulog.msg_info_dict["ver_sw"]
    params = ulog.initial_parameters
    assert params["MIS_TAKEOFF_ALT"] == pytest.approx(2.5) and params["SDLOG_MODE"] == 0
    assert params["OCT_LOG_RATE"] == pytest.approx(1000.0)

    # Sensors: the IMU reads about -g on z at rest before takeoff (PX4-like noise); the GPS has
    # a 3D fix with SIM_GPS_USED's 10 satellites near home.
    sc = ulog.get_dataset("sensor_combined").data
    assert -10.5 < sc["accelerometer_m_s2[2]"][5] < -9.0, sc["accelerometer_m_s2[2]"][:10]
    assert sc["gyro_integral_dt"][5] == 1000
    gps = ulog.get_dataset("vehicle_gps_position").data
    assert gps["fix_type"][-1] == 3 and gps["satellites_used"][-1] == 10
    assert abs(gps["latitude_deg"][-1] - 47.397742) < 1e-3
    es = ulog.get_dataset("estimator_status").data
    assert all(math.isfinite(v) for v in es["pos_horiz_accuracy"])
    assert "baro_vpos" in ulog.get_dataset("estimator_innovations").data

    # Position: every LOCAL_POSITION_NED of a tick the ULog sampled (same ms) matches.
    lp = ulog.get_dataset("vehicle_local_position").data
    ts = list(lp["timestamp"])
    gaps = [b - a for a, b in zip(ts, ts[1:])]
    assert max(gaps) <= 1_050 and min(gaps) >= 950, f"1 kHz: gaps {min(gaps)}..{max(gaps)} us"
    matched, worst = 0, 0.0
    for m in seen:
        if m.get_type() != "LOCAL_POSITION_NED":
            continue
        t_us = m.time_boot_ms * 1000
        i = bisect.bisect_left(ts, t_us)
        if i < len(ts) and ts[i] == t_us:
            d = max(abs(lp["x"][i] - m.x), abs(lp["y"][i] - m.y), abs(lp["z"][i] - m.z))
            worst = max(worst, d)
            matched += 1
    assert matched >= 200,  f"only {matched} LOCAL_POSITION_NED samples share a tick with the ULog"
    assert worst < 1e-3, f"ULog and telemetry differ by {worst:.6f} m"
    print(f"ULog vs LOCAL_POSITION_NED: {matched} samples, max difference {worst:.3g} m")
    # The flight is in the log: it climbed to the takeoff altitude.
    assert min(lp["z"]) < -2.2, min(lp["z"])
    # The attitude setpoint is the controller's, in PX4's convention (w-x-y-z, FRD -> NED): where
    # the vehicle tilts more than 5 deg, the attitude follows it (median error a few degrees, the
    # lag where the reference's acceleration reverses); a conjugated or NED-FRD swapped setpoint
    # would be about twice the tilt away (about 40 deg in this flight).
    att = ulog.get_dataset("vehicle_attitude").data
    asp = ulog.get_dataset("vehicle_attitude_setpoint").data
    assert list(att["timestamp"]) == list(asp["timestamp"])
    errs, tilts = [], []
    for i in range(len(ts)):
        q = [float(att[f"q[{k}]"][i]) for k in range(4)]
        qd = [float(asp[f"q_d[{k}]"][i]) for k in range(4)]
        tilt = math.degrees(2 * math.asin(min(1.0, math.hypot(q[1], q[2]))))
        if math.isnan(qd[0]) or tilt < 5.0:
            continue
        dot = abs(sum(a * b for a, b in zip(q, qd)))
        errs.append(math.degrees(2 * math.acos(min(1.0, dot))))
        tilts.append(tilt)
    assert len(errs) > 500, f"the reposition tilts the vehicle: {len(errs)} samples above 5 deg"
    errs.sort()
    tilts.sort()
    median, tilt_median = errs[len(errs) // 2], tilts[len(tilts) // 2]
    assert median < 5.0 and median < tilt_median / 2, (
        f"attitude vs setpoint where tilted: median {median:.2f} deg, median tilt {tilt_median:.1f}")
    print(f"attitude vs vehicle_attitude_setpoint where tilted > 5 deg ({len(errs)} samples): "
          f"median {median:.2f}, max {errs[-1]:.1f} deg; median tilt {tilt_median:.1f} deg")

    # Arming, disarming and mode changes: each ULog change lies between the heartbeats around it.
    hb = []  # (time_boot_ms of the latest timestamped message before it, armed, nav_state)
    last_ms = 0
    for m in seen:
        if hasattr(m, "time_boot_ms"):
            last_ms = m.time_boot_ms
        elif m.get_type() == "HEARTBEAT" and m.get_srcComponent() == 1:
            armed = bool(m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
            hb.append((last_ms, armed, NAV_STATE.get(m.custom_mode, -1)))
    st = ulog.get_dataset("vehicle_status").data
    changes = dedupe(
        (int(t) // 1000, bool(a == 2), int(n))
        for t, a, n in zip(st["timestamp"], st["arming_state"], st["nav_state"])
    )
    assert changes[0][1] and changes[-1][1] is False, f"from arming to disarming: {changes}"
    assert int(st["armed_time"][0]) // 1000 == changes[0][0], "armed_time is the first sample"
    assert ulog.start_timestamp // 1000 == changes[0][0], "the file starts at arming"
    # Every heartbeat (15 ms or more away from a change) shows the state the ULog has then;
    # before arming and after disarming, disarmed.
    t0, t1 = changes[0][0], changes[-1][0]
    checked = 0
    for h_ms, armed, nav in hb:
        if any(abs(h_ms - c[0]) < 15 for c in changes):
            continue
        if h_ms < t0 or h_ms > t1:
            assert not armed, f"heartbeat at {h_ms} ms armed outside the log {t0}..{t1} ms"
            continue
        state = [c for c in changes if c[0] <= h_ms][-1]
        assert (armed, nav) == state[1:], f"heartbeat at {h_ms} ms {(armed, nav)}, ULog {state}"
        checked += 1
    assert checked >= 5, f"only {checked} heartbeats during the flight"
    assert any(h[0] < t0 for h in hb) and any(h[0] > t1 for h in hb), "heartbeats around the log"
    # Mode changes: the heartbeats' sequence is the ULog's (a state shorter than the 1 s between
    # heartbeats may be missed by them, never invented).
    mav_modes = [x[2] for x in dedupe([(0, True, h[2]) for h in hb if t0 <= h[0] < t1])]
    ulog_modes = [x[2] for x in dedupe([(0, True, c[2]) for c in changes[:-1]])]
    assert is_subsequence(mav_modes, ulog_modes) == len(mav_modes), (
        f"modes: ULog {ulog_modes}, MAVLink {mav_modes}")
    assert 17 in ulog_modes and 18 in ulog_modes and 4 in ulog_modes, ulog_modes

    # STATUSTEXTs sent while the log was open are its logged messages.
    texts = [m.text for m in seen if m.get_type() == "STATUSTEXT"]
    logged = [m.message for m in ulog.logged_messages]
    assert logged, "no logged messages"
    assert is_subsequence(logged, texts) == len(logged), f"logged {logged} not among {texts}"

    # tlog: mavutil reads it back; every frame the client got is in it, byte for byte, in order.
    tlogs = sorted((sitl.data_dir / "0" / "tlog").glob("*.tlog"))
    assert len(tlogs) == 1, tlogs
    conn = mavutil.mavlink_connection(str(tlogs[0]))
    frames, stamps = [], []
    while True:
        m = conn.recv_match()
        if m is None:
            break
        if m.get_type() == "BAD_DATA":
            pytest.fail(f"tlog holds bad data: {m}")
        frames.append((m.get_srcSystem(), m.get_type(), bytes(m.get_msgbuf())))
        stamps.append(m._timestamp)
    assert stamps == sorted(stamps), "tlog timestamps go forward"
    vehicle = [f[2] for f in frames if f[0] == 1]
    got = [bytes(m.get_msgbuf()) for m in seen]
    n = is_subsequence(got, vehicle)
    assert n == len(got), f"frame {n} of {len(got)} the client received is not in the tlog"
    ours = [f for f in frames if f[0] == 255]
    acks = sum(1 for m in seen if m.get_type() == "COMMAND_ACK")
    n_cmds = sum(1 for f in ours if f[1] in ("COMMAND_LONG", "COMMAND_INT"))
    assert n_cmds == acks, f"every command sent is in the tlog: {n_cmds} commands, {acks} ACKs"
    assert any(f[1] == "HEARTBEAT" for f in ours), "the client's heartbeats are in the tlog"

    dump = subprocess.run(
        [sys.executable, "-m", "pymavlink.tools.mavlogdump", "--types", "HEARTBEAT", str(tlogs[0])],
        capture_output=True, text=True, timeout=60,
    )
    if dump.returncode != 0 or "HEARTBEAT" not in dump.stdout:
        tool = Path(sys.executable).parent / "mavlogdump.py"
        dump = subprocess.run([sys.executable, str(tool), "--types", "HEARTBEAT", str(tlogs[0])],
                              capture_output=True, text=True, timeout=60)
    assert dump.returncode == 0 and dump.stdout.count("HEARTBEAT") >= 5, dump.stderr[-2000:]


def test_no_tlog_and_default_rate_and_one_ulog_per_arming(sitl_factory, client_factory):
    sitl = sitl_factory("--no-tlog", speed_factor=4.0)
    api = client_factory(sitl.api_pymavlink, name="api")
    api.wait_heartbeat()
    api.wait_position_valid()
    for k in range(2):
        assert api.arm().result == ACCEPTED
        api.wait_armed(True)
        api.pump(0.5)
        if k == 0:
            assert api.disarm().result == ACCEPTED
            api.wait_armed(False)
    sitl.stop()  # SIGINT while armed: the second file is closed cleanly
    assert list((sitl.data_dir / "0" / "tlog").glob("*.tlog")) == []
    logs = sorted((sitl.data_dir / "0" / "log").glob("*.ulg"))
    assert len(logs) == 2, f"two armings, two files: {logs}"
    for path in logs:
        u = ULog(str(path))
        ts = list(u.get_dataset("vehicle_attitude").data["timestamp"])
        gaps = [b - a for a, b in zip(ts, ts[1:])]
        assert len(ts) > 100 and max(gaps) <= 10_500 and min(gaps) >= 9_500, (
            f"default 100 Hz: {len(ts)} samples, gaps {min(gaps)}..{max(gaps)} us")
        st = u.get_dataset("vehicle_status").data
        assert st["arming_state"][0] == 2
    assert ULog(str(logs[0])).get_dataset("vehicle_status").data["arming_state"][-1] == 1


def test_sdlog_mode_2_logs_from_boot(sitl_factory, client_factory, tmp_path):
    from test_params_persist import param_file

    data = tmp_path / "data"
    (data / "0").mkdir(parents=True)
    (data / "0" / "params").write_bytes(param_file({"SDLOG_MODE": ("i32", 2)}))
    sitl = sitl_factory("--data-dir", data, speed_factor=4.0)
    api = client_factory(sitl.api_pymavlink, name="api")
    api.wait_heartbeat()
    api.pump(0.5)
    sitl.stop()
    logs = sorted((data / "0" / "log").glob("*.ulg"))
    assert len(logs) == 1, logs
    u = ULog(str(logs[0]))
    assert u.initial_parameters["SDLOG_MODE"] == 2
    st = u.get_dataset("vehicle_status").data
    assert set(st["arming_state"]) == {1}, "never armed, logged from boot"
    assert u.start_timestamp < 20_000, f"starts at boot: {u.start_timestamp} us"


@pytest.mark.timeout(60)
def test_octolink_run_writes_flight_ulg_matching_the_csv(tmp_path):
    out = tmp_path / "out"
    r = subprocess.run(
        [OCTOLINK_BIN, "run", str(REPO / "scenarios/seed/ex4-estimator.toml"), "--out", str(out)],
        capture_output=True, text=True, timeout=60,
    )
    assert r.returncode == 0, r.stderr
    ulog = ULog(str(out / "flight.ulg"))
    assert ulog.msg_info_dict["sys_name"] == "Octolink"
    assert ulog.msg_info_dict["scenario"] == "ex4-estimator"
    lp = ulog.get_dataset("vehicle_local_position").data
    est = ulog.get_dataset("external_wrench_estimate").data
    with open(out / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(lp["timestamp"]), "one ULog sample per CSV row"
    worst = 0.0
    for i, row in enumerate(rows):
        assert abs(lp["timestamp"][i] - float(row["time_s"]) * 1e6) <= 1
        for ax, col in (("x", "pos_n_m"), ("y", "pos_e_m"), ("z", "pos_d_m")):
            worst = max(worst, abs(lp[ax][i] - float(row[col])))
    assert worst < 1e-3, f"ULog position differs from the CSV by {worst} m"
    print(f"flight.ulg vs timeseries.csv: {len(rows)} rows, max difference {worst:.3g} m")
    # The estimator of Ex. 4 runs: its final force estimate is in the log.
    assert est["valid"][-1] == 1
    assert math.isclose(est["force_ned_n[0]"][-1], float(rows[-1]["est_force_n_n"]), abs_tol=1e-4)
