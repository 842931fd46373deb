#!/usr/bin/env python3
"""Arm, take off, hover and land a PX4-compatible vehicle with pymavlink.

Works against Octolink (`octolink`, or `cargo run --release`) and PX4 SITL alike:

    python takeoff_hover_land_pymavlink.py                       # API link, udpin:0.0.0.0:14540
    python takeoff_hover_land_pymavlink.py --alt 5 --hover 10    # 5 m above home (NAV_TAKEOFF p7 AMSL)
    python takeoff_hover_land_pymavlink.py --connect udpout:127.0.0.1:18570   # talk to the GCS port

Without --alt the vehicle climbs to its MIS_TAKEOFF_ALT parameter (NAV_TAKEOFF with NaN altitude,
as MAVSDK sends it). Every step has a timeout; the script exits with 1 on any failure, 0 on a
landed, disarmed vehicle.
"""

import argparse
import math
import sys
import time

from pymavlink import mavutil

PX4_MODES = {  # custom_mode -> name (PX4: main << 16 | sub << 24)
    1 << 16: "MANUAL", 2 << 16: "ALTCTL", 3 << 16: "POSCTL", 7 << 16: "STABILIZED", 6 << 16: "OFFBOARD",
    (4 << 16) | (2 << 24): "AUTO.TAKEOFF", (4 << 16) | (3 << 24): "AUTO.LOITER (Hold)",
    (4 << 16) | (4 << 24): "AUTO.MISSION", (4 << 16) | (5 << 24): "AUTO.RTL", (4 << 16) | (6 << 24): "AUTO.LAND",
}
RESULTS = {0: "ACCEPTED", 1: "TEMPORARILY_REJECTED", 2: "DENIED", 3: "UNSUPPORTED", 4: "FAILED", 5: "IN_PROGRESS"}
LOITER = (4 << 16) | (3 << 24)


# MAV_SYS_STATUS_PREARM_CHECK: set in SYS_STATUS health while the pre-arm checks pass.
PREARM_CHECK = 0x1000_0000


class Failure(Exception):
    pass


def log(text):
    print(f"[{time.strftime('%H:%M:%S')}] {text}", flush=True)


class Vehicle:
    """A pymavlink connection that tracks the vehicle's heartbeat and sends ours at 1 Hz."""

    def __init__(self, url):
        self.conn = mavutil.mavlink_connection(url, source_system=255, source_component=0)
        self.hb = None
        self.next_gcs_hb = 0.0
        self.mode = None

    def _poll(self, max_wait):
        now = time.monotonic()
        if now >= self.next_gcs_hb:
            m = mavutil.mavlink
            self.conn.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, m.MAV_STATE_ACTIVE)
            self.next_gcs_hb = now + 1.0
        msg = self.conn.recv_match(blocking=True, timeout=max(0.001, min(max_wait, 0.05)))
        if msg is None or msg.get_type() == "BAD_DATA":
            return None
        if msg.get_type() == "HEARTBEAT" and msg.get_srcComponent() == 1 and msg.type != mavutil.mavlink.MAV_TYPE_GCS:
            self.hb = msg
            if msg.custom_mode != self.mode:
                self.mode = msg.custom_mode
                log(f"mode: {PX4_MODES.get(msg.custom_mode, msg.custom_mode)}, armed: {self.armed()}")
        elif msg.get_type() == "STATUSTEXT":
            log(f"vehicle says: {msg.text}")
        return msg

    def recv(self, mtype, timeout, cond=None, what=None):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            msg = self._poll(deadline - time.monotonic())
            if msg is not None and msg.get_type() == mtype and (cond is None or cond(msg)):
                return msg
        raise Failure(f"timed out after {timeout:.0f} s waiting for {what or mtype}")

    def spin(self, duration):
        deadline = time.monotonic() + duration
        while time.monotonic() < deadline:
            self._poll(deadline - time.monotonic())

    def armed(self):
        return bool(self.hb and self.hb.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)

    def command(self, command, *params, timeout=1.5, retries=3):
        """COMMAND_LONG with retransmission (confirmation 0, 1, ...); returns the ACK result."""
        p = (list(params) + [0.0] * 7)[:7]
        for attempt in range(retries + 1):
            self.conn.mav.command_long_send(self.conn.target_system, self.conn.target_component, command, attempt, *p)
            try:
                ack = self.recv("COMMAND_ACK", timeout, cond=lambda m: m.command == command)
                return ack.result
            except Failure:
                log(f"no ACK for command {command}, retrying")
        raise Failure(f"no COMMAND_ACK for command {command}")

    def wait_heartbeat(self, timeout):
        self.recv(
            "HEARTBEAT",
            timeout,
            cond=lambda m: m.get_srcComponent() == 1 and m.type != mavutil.mavlink.MAV_TYPE_GCS,
            what="a vehicle heartbeat",
        )
        self.conn.target_system = self.hb.get_srcSystem()
        return self.hb


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--connect", default="udpin:0.0.0.0:14540", help="pymavlink connection string")
    ap.add_argument("--alt", type=float, default=None, help="takeoff altitude above home, m (default: MIS_TAKEOFF_ALT)")
    ap.add_argument("--hover", type=float, default=5.0, help="hover time, s")
    ap.add_argument("--timeout", type=float, default=60.0, help="timeout of the climb and of the landing, s")
    ap.add_argument("--ready-timeout", type=float, default=60.0, help="timeout for the pre-arm checks to pass, s")
    args = ap.parse_args()
    m = mavutil.mavlink

    log(f"connecting to {args.connect}")
    v = Vehicle(args.connect)
    hb = v.wait_heartbeat(30)
    log(f"vehicle: system {hb.get_srcSystem()}, autopilot {hb.autopilot}, type {hb.type}")
    if hb.autopilot != m.MAV_AUTOPILOT_PX4:
        raise Failure(f"not a PX4 autopilot (autopilot={hb.autopilot})")

    # PX4 (and Octolink, which flies on its EKF by default) sets home and passes its pre-arm checks
    # only once the estimator has converged and the GPS has been good for 10 s after boot.
    log("waiting for the pre-arm checks (estimator and GPS), then home")
    v.recv("SYS_STATUS", args.ready_timeout, cond=lambda s: s.onboard_control_sensors_health & PREARM_CHECK,
           what="pre-arm checks passing (SYS_STATUS)")
    v.recv("GLOBAL_POSITION_INT", 15)
    v.command(m.MAV_CMD_REQUEST_MESSAGE, m.MAVLINK_MSG_ID_HOME_POSITION)
    home = v.recv("HOME_POSITION", 10)
    home_amsl = home.altitude / 1000.0
    log(f"home: {home.latitude * 1e-7:.7f}, {home.longitude * 1e-7:.7f}, {home_amsl:.2f} m AMSL")

    if args.alt is None:
        v.conn.mav.param_request_read_send(v.conn.target_system, v.conn.target_component, b"MIS_TAKEOFF_ALT", -1)
        target = v.recv("PARAM_VALUE", 5, cond=lambda p: p.param_id == "MIS_TAKEOFF_ALT").param_value
        takeoff_p7 = math.nan
        log(f"takeoff altitude: MIS_TAKEOFF_ALT = {target:.2f} m")
    else:
        target = args.alt
        takeoff_p7 = home_amsl + args.alt
        log(f"takeoff altitude: {target:.2f} m above home = {takeoff_p7:.2f} m AMSL")

    log("arming")
    r = v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    if r != m.MAV_RESULT_ACCEPTED:
        raise Failure(f"arming refused: {RESULTS.get(r, r)}")
    v.recv("HEARTBEAT", 5, cond=lambda h: h.base_mode & m.MAV_MODE_FLAG_SAFETY_ARMED, what="armed heartbeat")

    log("taking off")
    nan = math.nan
    r = v.command(m.MAV_CMD_NAV_TAKEOFF, nan, nan, nan, nan, nan, nan, takeoff_p7)
    if r != m.MAV_RESULT_ACCEPTED:
        raise Failure(f"takeoff refused: {RESULTS.get(r, r)}")
    last_print = [0.0]

    def climbed(msg):
        alt = msg.relative_alt / 1000.0
        if time.monotonic() - last_print[0] > 1.0:
            log(f"  altitude {alt:.2f} m")
            last_print[0] = time.monotonic()
        return abs(alt - target) < 0.2

    v.recv("GLOBAL_POSITION_INT", args.timeout, cond=climbed, what=f"altitude {target:.2f} m")
    v.recv("HEARTBEAT", 10, cond=lambda h: h.custom_mode == LOITER, what="Hold after takeoff")
    alt = v.recv("GLOBAL_POSITION_INT", 2).relative_alt / 1000.0
    log(f"reached {alt:.2f} m; hovering for {args.hover:.0f} s")
    v.spin(args.hover)
    lp = v.recv("LOCAL_POSITION_NED", 2)
    log(f"hover position NED: {lp.x:.2f}, {lp.y:.2f}, {lp.z:.2f}")

    log("landing")
    r = v.command(m.MAV_CMD_NAV_LAND, 0, 0, 0, nan, 0, 0, 0)
    if r != m.MAV_RESULT_ACCEPTED:
        raise Failure(f"land refused: {RESULTS.get(r, r)}")
    v.recv(
        "EXTENDED_SYS_STATE", args.timeout, cond=lambda e: e.landed_state == m.MAV_LANDED_STATE_ON_GROUND,
        what="landed",
    )
    log("landed; waiting for the auto-disarm")
    v.recv("HEARTBEAT", 15, cond=lambda h: not h.base_mode & m.MAV_MODE_FLAG_SAFETY_ARMED, what="disarm")
    log("disarmed: done")


if __name__ == "__main__":
    try:
        main()
    except Failure as e:
        log(f"FAILED: {e}")
        sys.exit(1)
    except KeyboardInterrupt:
        sys.exit(130)
