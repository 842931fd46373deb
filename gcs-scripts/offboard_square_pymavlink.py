#!/usr/bin/env python3
"""Fly a square in OFFBOARD mode with SET_POSITION_TARGET_LOCAL_NED (pymavlink).

Arms, takes off (NAV_TAKEOFF to MIS_TAKEOFF_ALT), streams position setpoints at 20 Hz
(type_mask 2552: position + yaw, frame LOCAL_NED), switches to OFFBOARD, visits the four corners
of a square, lands and waits for the auto-disarm. Works against Octolink and PX4 SITL:

    python offboard_square_pymavlink.py                         # udpin:0.0.0.0:14540
    python offboard_square_pymavlink.py --side 6 --alt 4 --tol 0.2

PX4 needs the setpoint stream to run before the switch to OFFBOARD and leaves OFFBOARD when it
stops for COM_OF_LOSS_T, so the stream runs in the same loop that waits for every answer.
Exit code 0 on success, 1 on a refusal or a timeout.
"""

import argparse
import math
import sys
import time

from pymavlink import mavutil

OFFBOARD = 6 << 16
LOITER = (4 << 16) | (3 << 24)
LAND = (4 << 16) | (6 << 24)
MASK_POSITION = 2552
# MAV_SYS_STATUS_PREARM_CHECK: set in SYS_STATUS health while the pre-arm checks pass.
PREARM_CHECK = 0x1000_0000
RESULTS = {0: "ACCEPTED", 1: "TEMPORARILY_REJECTED", 2: "DENIED", 3: "UNSUPPORTED", 4: "FAILED", 5: "IN_PROGRESS"}


class Failure(Exception):
    pass


def log(text):
    print(f"[{time.strftime('%H:%M:%S')}] {text}", flush=True)


class Vehicle:
    def __init__(self, url, rate_hz):
        self.conn = mavutil.mavlink_connection(url, source_system=255, source_component=0)
        self.hb = None
        self.setpoint = None  # (x, y, z, yaw) streamed while set
        self.period = 1.0 / rate_hz
        self.next_sp = 0.0
        self.next_gcs_hb = 0.0
        self.t0 = time.monotonic()
        self.lp = None

    def _poll(self, max_wait):
        m = mavutil.mavlink
        now = time.monotonic()
        if now >= self.next_gcs_hb:
            self.conn.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, m.MAV_STATE_ACTIVE)
            self.next_gcs_hb = now + 1.0
        if self.setpoint is not None and now >= self.next_sp:
            x, y, z, yaw = self.setpoint
            self.conn.mav.set_position_target_local_ned_send(
                int((now - self.t0) * 1000) & 0xFFFFFFFF, self.conn.target_system, self.conn.target_component,
                m.MAV_FRAME_LOCAL_NED, MASK_POSITION, x, y, z, 0, 0, 0, 0, 0, 0, yaw, 0,
            )
            self.next_sp = max(self.next_sp + self.period, now)
        msg = self.conn.recv_match(blocking=True, timeout=max(0.001, min(max_wait, 0.01)))
        if msg is None or msg.get_type() == "BAD_DATA":
            return None
        t = msg.get_type()
        if t == "HEARTBEAT" and msg.get_srcComponent() == 1 and msg.type != m.MAV_TYPE_GCS:
            if self.hb is None or self.hb.custom_mode != msg.custom_mode:
                log(f"mode: custom_mode {msg.custom_mode} ({mavutil.mode_string_v10(msg)})")
            self.hb = msg
        elif t == "LOCAL_POSITION_NED":
            self.lp = msg
        elif t == "STATUSTEXT":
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

    def command(self, command, *params, timeout=1.5, retries=3):
        p = (list(params) + [0.0] * 7)[:7]
        for attempt in range(retries + 1):
            self.conn.mav.command_long_send(self.conn.target_system, self.conn.target_component, command, attempt, *p)
            try:
                return self.recv("COMMAND_ACK", timeout, cond=lambda a: a.command == command).result
            except Failure:
                log(f"no ACK for command {command}, retrying")
        raise Failure(f"no COMMAND_ACK for command {command}")

    def require(self, result, what):
        if result != mavutil.mavlink.MAV_RESULT_ACCEPTED:
            raise Failure(f"{what} refused: {RESULTS.get(result, result)}")

    def mode_is(self, custom_mode):
        return lambda h: h.get_srcComponent() == 1 and h.custom_mode == custom_mode


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--connect", default="udpin:0.0.0.0:14540", help="pymavlink connection string")
    ap.add_argument("--side", type=float, default=4.0, help="side of the square, m")
    ap.add_argument("--alt", type=float, default=None, help="altitude of the square above home, m (default: takeoff altitude)")
    ap.add_argument("--tol", type=float, default=0.3, help="a corner is reached within this distance, m")
    ap.add_argument("--rate", type=float, default=20.0, help="setpoint rate, Hz")
    ap.add_argument("--leg-timeout", type=float, default=20.0, help="timeout per corner, s")
    ap.add_argument("--ready-timeout", type=float, default=60.0, help="timeout for the pre-arm checks to pass, s")
    args = ap.parse_args()
    m = mavutil.mavlink

    log(f"connecting to {args.connect}")
    v = Vehicle(args.connect, args.rate)
    v.recv("HEARTBEAT", 30, cond=lambda h: h.get_srcComponent() == 1 and h.type != m.MAV_TYPE_GCS, what="heartbeat")
    v.conn.target_system = v.hb.get_srcSystem()
    log(f"vehicle: system {v.conn.target_system}, autopilot {v.hb.autopilot}")
    v.recv("LOCAL_POSITION_NED", 15, what="a local position")
    # PX4 (and Octolink, which flies on its EKF by default) passes its pre-arm checks only once the
    # estimator has converged and the GPS has been good for 10 s after boot.
    log("waiting for the pre-arm checks (estimator and GPS)")
    v.recv("SYS_STATUS", args.ready_timeout, cond=lambda s: s.onboard_control_sensors_health & PREARM_CHECK,
           what="pre-arm checks passing (SYS_STATUS)")

    v.conn.mav.param_request_read_send(v.conn.target_system, v.conn.target_component, b"MIS_TAKEOFF_ALT", -1)
    takeoff_alt = v.recv("PARAM_VALUE", 5, cond=lambda p: p.param_id == "MIS_TAKEOFF_ALT").param_value

    log("arming")
    v.require(v.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1), "arming")
    log(f"taking off to MIS_TAKEOFF_ALT = {takeoff_alt:.2f} m")
    nan = math.nan
    v.require(v.command(m.MAV_CMD_NAV_TAKEOFF, nan, nan, nan, nan, nan, nan, nan), "takeoff")
    v.recv("GLOBAL_POSITION_INT", 30, cond=lambda g: abs(g.relative_alt / 1000.0 - takeoff_alt) < 0.2,
           what=f"altitude {takeoff_alt:.2f} m")
    v.recv("HEARTBEAT", 10, cond=v.mode_is(LOITER), what="Hold after takeoff")
    v.spin(1.0)
    lp = v.recv("LOCAL_POSITION_NED", 2)
    yaw = v.recv("ATTITUDE", 2).yaw
    x0, y0 = lp.x, lp.y
    z = lp.z if args.alt is None else -args.alt
    log(f"hovering at NED {lp.x:.2f}, {lp.y:.2f}, {lp.z:.2f}; square at z = {z:.2f}")

    log(f"streaming setpoints at {args.rate:.0f} Hz, switching to OFFBOARD")
    v.setpoint = (x0, y0, z, yaw)
    v.spin(1.0)
    base, main_mode, sub_mode = mavutil.px4_map["OFFBOARD"]
    v.require(v.command(m.MAV_CMD_DO_SET_MODE, base, main_mode, sub_mode), "OFFBOARD")
    v.recv("HEARTBEAT", 5, cond=v.mode_is(OFFBOARD), what="OFFBOARD in the heartbeat")

    corners = [(x0 + args.side, y0), (x0 + args.side, y0 + args.side), (x0, y0 + args.side), (x0, y0)]
    for i, (cx, cy) in enumerate(corners, 1):
        log(f"corner {i}: NED {cx:.2f}, {cy:.2f}, {z:.2f}")
        v.setpoint = (cx, cy, z, yaw)
        t = time.monotonic()
        lp = v.recv(
            "LOCAL_POSITION_NED", args.leg_timeout,
            cond=lambda p: math.dist((p.x, p.y, p.z), (cx, cy, z)) <= args.tol,
            what=f"corner {i} within {args.tol} m",
        )
        err = math.dist((lp.x, lp.y, lp.z), (cx, cy, z))
        log(f"  reached in {time.monotonic() - t:.1f} s (error {err:.3f} m)")
        if v.hb.custom_mode != OFFBOARD:
            raise Failure(f"vehicle left OFFBOARD (custom_mode {v.hb.custom_mode})")

    log("landing")
    v.require(v.command(m.MAV_CMD_NAV_LAND, 0, 0, 0, nan, 0, 0, 0), "land")
    v.recv("HEARTBEAT", 5, cond=v.mode_is(LAND), what="AUTO.LAND in the heartbeat")
    v.setpoint = None
    v.recv("EXTENDED_SYS_STATE", 60, cond=lambda e: e.landed_state == m.MAV_LANDED_STATE_ON_GROUND, what="landed")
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
