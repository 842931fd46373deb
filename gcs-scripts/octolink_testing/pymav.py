"""A pymavlink client for tests and scripts: waits that always have a timeout, COMMAND_ACK
matching, parameter get/set (PX4's bytewise INT32 encoding), and streams (setpoints, manual
control, GCS heartbeat) that keep flowing at their rates during every wait, from one thread.

    from octolink_testing.pymav import MavClient
    c = MavClient(sitl.pymavlink_url)          # e.g. udpout:127.0.0.1:41234
    c.wait_heartbeat()
    c.arm_and_takeoff()

Also PX4's ``custom_mode`` values (:data:`PX4_MODE`) and ``MAV_RESULT`` names. Timeouts are
wall-clock seconds. Needs pymavlink.
"""

from __future__ import annotations

import math
import os
import socket
import struct
import time

os.environ.setdefault("MAVLINK20", "1")  # pymavlink: speak MAVLink 2 from the first frame on
from pymavlink import mavutil  # noqa: E402

mav = mavutil.mavlink

# PX4 custom_mode values ((main << 16) | (sub << 24)), see docs/px4-mavlink-compat.md.
PX4_MODE = {
    "MANUAL": 1 << 16,
    "ALTCTL": 2 << 16,
    "POSCTL": 3 << 16,
    "TAKEOFF": (4 << 16) | (2 << 24),
    "LOITER": (4 << 16) | (3 << 24),
    "MISSION": (4 << 16) | (4 << 24),
    "RTL": (4 << 16) | (5 << 24),
    "LAND": (4 << 16) | (6 << 24),
    "OFFBOARD": 6 << 16,
    "STABILIZED": 7 << 16,
}
PX4_MODE_NAME = {v: k for k, v in PX4_MODE.items()}

MAV_RESULT_NAME = {
    0: "ACCEPTED",
    1: "TEMPORARILY_REJECTED",
    2: "DENIED",
    3: "UNSUPPORTED",
    4: "FAILED",
    5: "IN_PROGRESS",
    6: "CANCELLED",
}

# SET_POSITION_TARGET_LOCAL_NED type masks (PX4 / MAVSDK values).
MASK_POSITION = 2552  # x y z + yaw
MASK_VELOCITY = 2503  # vx vy vz + yaw
MASK_POS_VEL = 2496
ARMED_FLAG = mav.MAV_MODE_FLAG_SAFETY_ARMED  # 128

# `octolink sitl`'s default --home (lat deg, lon deg, alt m AMSL).
HOME = (47.397742, 8.545594, 488.0)


# ------------------------------------------------------------------------------------------------
# Parameter value encoding (PX4: INT32 bytewise in the float field)
# ------------------------------------------------------------------------------------------------


def int32_to_param_float(v: int) -> float:
    return struct.unpack("<f", struct.pack("<i", int(v)))[0]


def param_float_to_int32(f: float) -> int:
    return struct.unpack("<i", struct.pack("<f", f))[0]


def decode_param_value(msg) -> float | int:
    """The value of a PARAM_VALUE, INT32 types decoded bytewise."""
    if msg.param_type in (
        mav.MAV_PARAM_TYPE_INT32,
        mav.MAV_PARAM_TYPE_UINT32,
        mav.MAV_PARAM_TYPE_INT16,
        mav.MAV_PARAM_TYPE_UINT16,
        mav.MAV_PARAM_TYPE_INT8,
        mav.MAV_PARAM_TYPE_UINT8,
    ):
        return param_float_to_int32(msg.param_value)
    return msg.param_value


def f32(x: float) -> float:
    """x rounded to float32, as it travels in a MAVLink float field."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


# ------------------------------------------------------------------------------------------------
# pymavlink client with a message pump
# ------------------------------------------------------------------------------------------------


class MavTimeout(AssertionError):
    pass


class MavClient:
    """A pymavlink connection plus what every test needs: waits with timeouts, command/ACK
    matching, parameter get/set, and streams (setpoints, manual control, GCS heartbeat) that keep
    flowing at their rates during every wait, from a single thread."""

    def __init__(
        self,
        url: str,
        name: str = "client",
        source_system: int = 255,
        source_component: int = 0,
        heartbeat: bool = True,
        heartbeat_hz: float = 1.0,
        rcvbuf_bytes: int = 4 << 20,
    ):
        """`heartbeat_hz`: the GCS HEARTBEAT rate in wall-clock Hz. The vehicle times the data
        link out after COM_DL_LOSS_T simulated seconds (10): at speed factor X, 1 Hz wall is one
        heartbeat per X simulated seconds, so give X Hz or more from X = 5 on."""
        self.name = name
        self.url = url
        self.conn = mavutil.mavlink_connection(
            url, source_system=source_system, source_component=source_component, autoreconnect=False
        )
        sock = getattr(self.conn, "port", None)
        if rcvbuf_bytes and hasattr(sock, "setsockopt"):
            try:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, int(rcvbuf_bytes))
            except OSError:
                pass  # keep the default buffer
        self.t0 = time.monotonic()
        self.send_heartbeat = heartbeat
        self._hb_period_s = 1.0 / heartbeat_hz
        self._next_hb = 0.0
        self._streams: dict[str, list] = {}  # name -> [make_msg, period, next_due]
        self.last: dict[str, object] = {}  # latest message per type from the vehicle
        self.last_time: dict[str, float] = {}
        self.counts: dict[str, int] = {}
        self.statustexts: list[str] = []
        self.acks: list = []  # every COMMAND_ACK seen, with ._t = monotonic arrival time
        self.heartbeats: list = []  # (monotonic time, HEARTBEAT)
        self.hooks: list = []  # callables(msg) run on every vehicle message
        self.target_system = None
        self.target_component = 1

    def local_address(self) -> str:
        """HOST:PORT this client's socket is bound to: with ``udpin:127.0.0.1:0`` the kernel picks
        the port, and ``octolink sitl --api-remote`` (or --gcs-remote) given this address makes
        the vehicle send to the client before it speaks (race-free: bound before the SITL starts)."""
        host, port = self.conn.port.getsockname()[:2]
        return f"{host}:{port}"

    def close(self) -> None:
        try:
            self.conn.close()
        except Exception:
            pass

    @property
    def mav(self):
        return self.conn.mav

    def ms(self) -> int:
        return int((time.monotonic() - self.t0) * 1000) & 0xFFFFFFFF

    # --- streams -----------------------------------------------------------------------------

    def start_stream(self, key: str, make_msg, rate_hz: float) -> None:
        """Send make_msg() now and then at rate_hz during every wait until stop_stream(key)."""
        self._streams[key] = [make_msg, 1.0 / rate_hz, 0.0]
        self._tick()

    def stop_stream(self, key: str) -> None:
        self._streams.pop(key, None)

    def _tick(self) -> None:
        now = time.monotonic()
        if self.send_heartbeat and now >= self._next_hb and self.conn_has_peer():
            self.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, mav.MAV_STATE_ACTIVE)
            self._next_hb = now + self._hb_period_s
        for s in self._streams.values():
            if now >= s[2]:
                msg = s[0]()
                if msg is not None:
                    self.mav.send(msg)
                nxt = s[2] + s[1]
                s[2] = nxt if nxt > now else now + s[1]

    def conn_has_peer(self) -> bool:
        # udpin only knows where to send after the vehicle spoke; udpout always does.
        clients = getattr(self.conn, "clients", None)
        return clients is None or len(clients) > 0 or not getattr(self.conn, "udp_server", False)

    # --- receiving ---------------------------------------------------------------------------

    def _recv_one(self, max_wait: float):
        self._tick()
        m = self.conn.recv_match(blocking=True, timeout=max(0.001, min(max_wait, 0.02)))
        return self._process(m)

    def _process(self, m):
        if m is None or m.get_type() == "BAD_DATA":
            return None
        if self.target_system is not None and m.get_srcSystem() != self.target_system:
            return m  # someone else; not the vehicle's state
        t = m.get_type()
        now = time.monotonic()
        m._t = now
        self.last[t] = m
        self.last_time[t] = now
        self.counts[t] = self.counts.get(t, 0) + 1
        if t == "HEARTBEAT" and m.get_srcComponent() == 1 and m.type != mav.MAV_TYPE_GCS:
            self.heartbeats.append((now, m))
        elif t == "COMMAND_ACK":
            self.acks.append(m)
        elif t == "STATUSTEXT":
            self.statustexts.append(m.text)
        for h in self.hooks:
            h(m)
        return m

    def drain(self) -> int:
        """Process everything already queued on the socket (so that what comes next is fresh)."""
        n = 0
        while True:
            m = self.conn.recv_match(blocking=False)
            if m is None:
                return n
            self._process(m)
            n += 1

    def fresh(self, mtype: str, timeout: float = 2.0):
        """The next `mtype` received after dropping what queued up meanwhile."""
        self.drain()
        return self.recv(mtype, timeout)

    def recv(self, types, timeout: float, cond=None, what: str | None = None):
        """Next vehicle message of one of `types` (str or list) satisfying cond(msg)."""
        if isinstance(types, str):
            types = [types]
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                raise MavTimeout(
                    f"[{self.name}] no {what or types} within {timeout:.1f} s; "
                    f"last: {self.describe_last(types)}"
                )
            m = self._recv_one(left)
            if m is None or m.get_type() not in types:
                continue
            if self.target_system is not None and m.get_srcSystem() != self.target_system:
                continue
            if cond is None or cond(m):
                return m

    def pump(self, duration: float) -> None:
        """Keep receiving (and streaming) for `duration` seconds."""
        deadline = time.monotonic() + duration
        while time.monotonic() < deadline:
            self._recv_one(deadline - time.monotonic())

    def wait_until(self, pred, timeout: float, what: str):
        """Pump until pred() is true (checked after every message); returns pred()'s value."""
        deadline = time.monotonic() + timeout
        while True:
            v = pred()
            if v:
                return v
            left = deadline - time.monotonic()
            if left <= 0:
                raise MavTimeout(f"[{self.name}] timed out after {timeout:.1f} s waiting for {what}")
            self._recv_one(left)

    def describe_last(self, types) -> str:
        out = []
        for t in types:
            m = self.last.get(t)
            out.append(f"{t}: {m.to_dict() if m is not None else None}")
        return "; ".join(out)

    def wait_heartbeat(self, timeout: float = 15.0):
        hb = self.recv(
            "HEARTBEAT",
            timeout,
            cond=lambda m: m.get_srcComponent() == 1 and m.type != mav.MAV_TYPE_GCS,
            what="vehicle HEARTBEAT",
        )
        if self.target_system is None:
            self.target_system = hb.get_srcSystem()
            self.target_component = hb.get_srcComponent()
            self.conn.target_system = self.target_system
            self.conn.target_component = 0  # pymavlink's default; PX4 accepts 0
        return hb

    # --- vehicle state from telemetry ---------------------------------------------------------

    def heartbeat(self):
        return self.last.get("HEARTBEAT")

    def armed(self) -> bool:
        hb = self.heartbeat()
        return bool(hb and hb.base_mode & ARMED_FLAG)

    def custom_mode(self) -> int | None:
        hb = self.heartbeat()
        return hb.custom_mode if hb else None

    def mode_name(self) -> str:
        cm = self.custom_mode()
        return PX4_MODE_NAME.get(cm, f"custom_mode={cm}")

    def wait_mode(self, name: str, timeout: float = 5.0):
        want = PX4_MODE[name]
        return self.recv(
            "HEARTBEAT",
            timeout,
            cond=lambda m: m.get_srcComponent() == 1 and m.custom_mode == want,
            what=f"HEARTBEAT with custom_mode {name} ({want}), current {self.mode_name()}",
        )

    def wait_armed(self, armed: bool, timeout: float = 5.0):
        return self.recv(
            "HEARTBEAT",
            timeout,
            cond=lambda m: m.get_srcComponent() == 1 and bool(m.base_mode & ARMED_FLAG) == armed,
            what=f"HEARTBEAT with armed={armed}",
        )

    def local_position(self, fresh: bool = True, timeout: float = 2.0):
        if fresh or "LOCAL_POSITION_NED" not in self.last:
            return self.recv("LOCAL_POSITION_NED", timeout)
        return self.last["LOCAL_POSITION_NED"]

    def relative_alt_m(self, timeout: float = 2.0) -> float:
        return self.recv("GLOBAL_POSITION_INT", timeout).relative_alt / 1000.0

    def yaw_rad(self, timeout: float = 2.0) -> float:
        return self.recv("ATTITUDE", timeout).yaw

    def landed_state(self, timeout: float = 3.0) -> int:
        return self.recv("EXTENDED_SYS_STATE", timeout).landed_state

    def wait_position_valid(self, timeout: float = 15.0) -> None:
        """GLOBAL_POSITION_INT, LOCAL_POSITION_NED and HOME_POSITION seen (the arming needs)."""
        self.recv("GLOBAL_POSITION_INT", timeout)
        self.recv("LOCAL_POSITION_NED", timeout)
        if "HOME_POSITION" not in self.last:
            self.command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_HOME_POSITION)
            self.recv("HOME_POSITION", timeout)

    # --- commands ----------------------------------------------------------------------------

    def send_command_long(self, command: int, *params, confirmation: int = 0) -> float:
        self.drain()
        p = list(params) + [0.0] * (7 - len(params))
        self.mav.command_long_send(
            self.target_system, self.target_component, command, confirmation, *p[:7]
        )
        return time.monotonic()

    def command_long(self, command: int, *params, timeout: float = 3.0, confirmation: int = 0):
        """Send COMMAND_LONG (params default 0) and return its COMMAND_ACK (with ._latency)."""
        t_sent = self.send_command_long(command, *params, confirmation=confirmation)
        ack = self.recv(
            "COMMAND_ACK",
            timeout,
            cond=lambda m: m.command == command and m._t >= t_sent,
            what=f"COMMAND_ACK for command {command}",
        )
        ack._latency = ack._t - t_sent
        return ack

    def command_int(self, command: int, frame: int, p1=0.0, p2=0.0, p3=0.0, p4=0.0, x=0, y=0, z=0.0,
                    timeout: float = 3.0):
        self.drain()
        t_sent = time.monotonic()
        self.mav.command_int_send(
            self.target_system, self.target_component, frame, command, 0, 0, p1, p2, p3, p4, x, y, z
        )
        ack = self.recv(
            "COMMAND_ACK",
            timeout,
            cond=lambda m: m.command == command and m._t >= t_sent,
            what=f"COMMAND_ACK for COMMAND_INT {command}",
        )
        ack._latency = ack._t - t_sent
        return ack

    def arm(self, force: bool = False):
        return self.command_long(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, 21196 if force else 0)

    def disarm(self, force: bool = False):
        return self.command_long(mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196 if force else 0)

    def takeoff(self, amsl_alt: float = math.nan):
        nan = math.nan
        return self.command_long(mav.MAV_CMD_NAV_TAKEOFF, nan, nan, nan, nan, nan, nan, amsl_alt)

    def land(self):
        """NAV_LAND as pymavlink scripts send it: yaw NaN (keep heading), the rest 0."""
        return self.command_long(mav.MAV_CMD_NAV_LAND, 0, 0, 0, math.nan, 0, 0, 0)

    def set_mode(self, name: str, timeout: float = 3.0):
        """pymavlink's own conn.set_mode(name) (DO_SET_MODE base, main, sub for PX4); returns the ACK."""
        self.drain()
        t_sent = time.monotonic()
        self.conn.set_mode(name)
        ack = self.recv(
            "COMMAND_ACK",
            timeout,
            cond=lambda m: m.command == mav.MAV_CMD_DO_SET_MODE and m._t >= t_sent,
            what=f"COMMAND_ACK for DO_SET_MODE {name}",
        )
        ack._latency = ack._t - t_sent
        return ack

    # --- parameters ----------------------------------------------------------------------------

    def param_read(self, name: str, timeout: float = 3.0):
        self.drain()
        t_sent = time.monotonic()
        self.mav.param_request_read_send(self.target_system, self.target_component, name.encode(), -1)
        return self.recv(
            "PARAM_VALUE",
            timeout,
            cond=lambda m: m.param_id == name and m._t >= t_sent,
            what=f"PARAM_VALUE {name}",
        )

    def param_read_index(self, index: int, timeout: float = 3.0):
        self.drain()
        t_sent = time.monotonic()
        self.mav.param_request_read_send(self.target_system, self.target_component, b"", index)
        return self.recv(
            "PARAM_VALUE",
            timeout,
            cond=lambda m: m.param_index == index and m._t >= t_sent,
            what=f"PARAM_VALUE index {index}",
        )

    def param_value(self, name: str):
        return decode_param_value(self.param_read(name))

    def param_set(self, name: str, value, param_type: int = 9,  # MAV_PARAM_TYPE_REAL32
                  timeout: float = 3.0):
        """PARAM_SET (INT32 values encoded bytewise); returns the echoed PARAM_VALUE."""
        if param_type == mav.MAV_PARAM_TYPE_INT32:
            wire = int32_to_param_float(int(value))
        else:
            wire = float(value)
        self.drain()
        t_sent = time.monotonic()
        self.mav.param_set_send(self.target_system, self.target_component, name.encode(), wire, param_type)
        return self.recv(
            "PARAM_VALUE",
            timeout,
            cond=lambda m: m.param_id == name and m._t >= t_sent,
            what=f"PARAM_VALUE echo of PARAM_SET {name}",
        )

    # --- offboard helpers --------------------------------------------------------------------

    def position_target_msg(self, x, y, z, yaw, type_mask=MASK_POSITION, frame=1,  # MAV_FRAME_LOCAL_NED
                            vx=0.0, vy=0.0, vz=0.0):
        return self.mav.set_position_target_local_ned_encode(
            self.ms(), self.target_system, self.target_component, frame, type_mask,
            x, y, z, vx, vy, vz, 0.0, 0.0, 0.0, yaw, 0.0,
        )

    def stream_position(self, x, y, z, yaw, rate_hz: float = 20.0) -> None:
        """Stream SET_POSITION_TARGET_LOCAL_NED (type_mask 2552) to (x, y, z, yaw)."""
        target = (float(x), float(y), float(z), float(yaw))
        self.offboard_target = target
        self.start_stream("setpoint", lambda: self.position_target_msg(*target), rate_hz)

    def stream_velocity(self, vx, vy, vz, yaw, rate_hz: float = 20.0) -> None:
        v = (float(vx), float(vy), float(vz), float(yaw))
        self.start_stream(
            "setpoint",
            lambda: self.position_target_msg(0.0, 0.0, 0.0, v[3], MASK_VELOCITY, vx=v[0], vy=v[1], vz=v[2]),
            rate_hz,
        )

    def stream_manual_centred(self, rate_hz: float = 20.0) -> None:
        """MANUAL_CONTROL with centred sticks (x=y=r=0, z=500), as QGC's virtual joystick sends."""
        self.start_stream(
            "manual",
            lambda: self.mav.manual_control_encode(self.target_system, 0, 0, 500, 0, 0),
            rate_hz,
        )

    def wait_reach(self, x, y, z, tol: float, timeout: float, what: str = "target"):
        """Pump until LOCAL_POSITION_NED is within tol (3D) of (x, y, z); returns the message."""
        best = [math.inf]

        def close(m):
            d = math.dist((m.x, m.y, m.z), (x, y, z))
            best[0] = min(best[0], d)
            return d <= tol

        try:
            return self.recv("LOCAL_POSITION_NED", timeout, cond=close)
        except MavTimeout:
            lp = self.last.get("LOCAL_POSITION_NED")
            raise MavTimeout(
                f"[{self.name}] {what} ({x:.2f}, {y:.2f}, {z:.2f}) not reached within {tol} m in "
                f"{timeout} s: closest {best[0]:.3f} m, last LOCAL_POSITION_NED "
                f"{(round(lp.x, 3), round(lp.y, 3), round(lp.z, 3)) if lp else None}, mode {self.mode_name()}"
            ) from None

    # --- a whole phase -----------------------------------------------------------------------

    def arm_and_takeoff(self, expect_alt: float = 2.5, tol: float = 0.2, timeout: float = 30.0,
                        amsl_alt: float = math.nan):
        """Arm, NAV_TAKEOFF (all NaN: MIS_TAKEOFF_ALT; or p7 = AMSL), wait for Hold at the altitude.
        Returns the set of mode names seen in heartbeats from the takeoff command on."""
        self.wait_position_valid()
        ack = self.arm()
        assert ack.result == mav.MAV_RESULT_ACCEPTED, f"arm: {ack_str(ack)}; {self.statustexts[-3:]}"
        self.wait_armed(True, timeout=3.0)
        t_cmd = time.monotonic()
        ack = self.takeoff(amsl_alt)
        assert ack.result == mav.MAV_RESULT_ACCEPTED, f"takeoff: {ack_str(ack)}; {self.statustexts[-3:]}"
        self.wait_until(
            lambda: abs(self.relative_alt_m() - expect_alt) <= tol,
            timeout=timeout,
            what=f"GLOBAL_POSITION_INT.relative_alt within {tol} m of {expect_alt} m",
        )
        t_alt = time.monotonic()
        self.recv(
            "HEARTBEAT",
            5.0,
            cond=lambda m: m.get_srcComponent() == 1 and m._t > t_alt and m.custom_mode == PX4_MODE["LOITER"],
            what="HEARTBEAT in Hold (AUTO.LOITER) after the takeoff altitude was reached",
        )
        self.pump(1.0)  # settle
        return {PX4_MODE_NAME.get(m.custom_mode, str(m.custom_mode)) for t, m in self.heartbeats if t >= t_cmd}


def ack_str(ack) -> str:
    return f"COMMAND_ACK(command={ack.command}, result={ack.result} {MAV_RESULT_NAME.get(ack.result, '?')})"


def wrap_pi(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi
