"""A link that strangers cannot crash or steer: a vehicle hovers at 2.5 m while strangers, from
other processes and other source ports, send in order
  1. the PARAM_SET that once killed the SITL (16-byte param_id of invalid UTF-8), MAVLink 1 and 2,
     target 0 and 1, on both ports;
  2. CRC-valid messages of every id of the common dialect with random payloads, for 20 s;
  3. 10 000 junk datagrams/s for 4 s;
  4. 2 000 source ports churned (socket opened, one valid frame sent, closed).
Each phase runs in a process of its own at nice 10. Meanwhile the legitimate client (the API
link's default remote) sends REQUEST_MESSAGE every 100 ms
and times its COMMAND_ACK, and watches its HEARTBEATs (1 Hz), ATTITUDE (50 Hz) and LOCAL_POSITION_NED.

What the random messages leave out (a stranger without signing can do all of this today; the
signing and per-peer rules are another engineer's part of issue 12, see docs/security-fuzzing.md):
every message with a target field (`target_system`, or MANUAL_CONTROL's `target`) is addressed to
system 200, so the transport drops it as foreign (without that, COMMAND_LONG DISARM, SET_MODE,
PARAM_SET, MISSION_CLEAR_ALL, MANUAL_CONTROL, setpoints would legitimately act); HEARTBEAT is left
out entirely (it has no target, and a GCS-typed one from anyone refreshes the data-link-loss timer).
Every other message without a target reaches the bridge, which ignores it.
"""
from __future__ import annotations

import math
import multiprocessing as mp
import os
import random
import socket
import struct
import time

import pytest
from conftest import TRUE_STATE, mav, mavutil

from pymavlink.dialects.v20 import common as common_v20

HOVER_ALT_M = 2.5
STRANGER = 200  # the system id strangers address their messages to (the vehicle is 1)


def raw_frame(msg_id: int, payload: bytes, v1: bool = False, seq: int = 0, sys: int = 42,
              comp: int = 1) -> bytes:
    """A CRC-valid frame of `payload` (pymavlink would re-encode an invalid UTF-8 char field)."""
    if v1:
        head = struct.pack("<BBBBBB", 0xFE, len(payload), seq & 0xFF, sys, comp, msg_id)
    else:
        head = struct.pack("<BBBBBBBHB", 0xFD, len(payload), 0, 0, seq & 0xFF, sys, comp,
                           msg_id & 0xFFFF, msg_id >> 16)
    crc = mavutil.x25crc(head[1:] + payload)
    crc.accumulate(bytes([common_v20.mavlink_map[msg_id].crc_extra]))
    return head + payload + struct.pack("<H", crc.crc)


def crash_param_set(target: int) -> bytes:
    """PARAM_SET payload: value 1.0, target (system, component 1), id 16 x 0xff, REAL32."""
    return struct.pack("<fBB16sB", 1.0, target, 1, b"\xff" * 16, 9)


def target_offsets() -> dict[int, tuple[int, int, list[int]]]:
    """msg id -> (v2 payload length, v1 payload length, byte offsets of target fields)."""
    out = {}
    for msg_id, cls in common_v20.mavlink_map.items():
        fmt = cls.unpacker.format
        fmt = fmt.decode() if isinstance(fmt, bytes) else fmt
        tokens, num = [], ""
        for ch in fmt.lstrip("<"):
            if ch.isdigit():
                num += ch
            else:
                tokens.append(struct.calcsize("<" + (num or "1") + ch) if ch != "s" else int(num or 1))
                num = ""
        names = cls.ordered_fieldnames
        assert len(tokens) == len(names), (cls.msgname, fmt, names)
        offs, off = [], 0
        for name, size in zip(names, tokens):
            if name in ("target_system", "target"):
                offs.append(off)
            off += size
        n_ext = len(getattr(cls, "extensions_fieldnames", None) or [])
        v1_len = sum(tokens[: len(tokens) - n_ext]) if n_ext else off
        out[msg_id] = (off, v1_len, offs)
    return out


# ------------------------------------------------------------------------------------------------
# The strangers (each phase in a process of its own: no GIL shared with the measuring client)
# ------------------------------------------------------------------------------------------------


def attacker(fn, *args):
    """Run one attack phase at a lower CPU priority: a real stranger's CPU is not the vehicle's,
    and on one shared loopback host the sender must not starve the SITL it attacks."""
    os.nice(10)
    fn(*args)


def phase_crash_param_set(ports, count):
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    for rep in range(5):
        for v1 in (True, False):
            for target in (0, 1):
                for p in ports:
                    s.sendto(raw_frame(23, crash_param_set(target), v1=v1, seq=rep), ("127.0.0.1", p))
                    count.value += 1
                    time.sleep(0.002)
    s.close()


def phase_random_messages(ports, count, duration_s, rate_hz):
    rng = random.Random(2026)
    layout = target_offsets()
    ids = sorted(i for i in layout if i != 0)  # HEARTBEAT left out, see the module doc
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(4)]
    t0 = time.monotonic()
    k = 0
    while time.monotonic() - t0 < duration_s:
        msg_id = ids[k % len(ids)]
        v2_len, v1_len, offs = layout[msg_id]
        v1 = msg_id <= 255 and rng.random() < 0.3
        payload = bytearray(os.urandom(v1_len if v1 else v2_len))
        for o in offs:
            payload[o] = STRANGER
        frame = raw_frame(msg_id, bytes(payload), v1=v1, seq=k, sys=rng.randrange(1, 256),
                          comp=rng.randrange(256))
        socks[k % 4].sendto(frame, ("127.0.0.1", ports[k % len(ports)]))
        count.value += 1
        k += 1
        delay = t0 + k / rate_hz - time.monotonic()
        if delay > 0:
            time.sleep(delay)
    for s in socks:
        s.close()


def phase_junk_flood(ports, count, duration_s, rate_hz):
    rng = random.Random(7)
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(4)]
    blob = os.urandom(1 << 16)
    t0 = time.monotonic()
    k = 0
    while time.monotonic() - t0 < duration_s:
        kind = k % 4
        if kind == 0:  # random bytes
            a = rng.randrange(len(blob) - 300)
            d = blob[a: a + rng.randrange(1, 300)]
        elif kind == 1:  # MAVLink 2 header, random rest (bad CRC)
            a = rng.randrange(len(blob) - 300)
            d = bytes([0xFD, rng.randrange(256)]) + blob[a: a + rng.randrange(8, 280)]
        elif kind == 2:  # MAVLink 1 header, random rest
            a = rng.randrange(len(blob) - 300)
            d = bytes([0xFE, rng.randrange(256)]) + blob[a: a + rng.randrange(6, 270)]
        else:  # many magic bytes
            d = b"\xfd\xfe" * rng.randrange(1, 700)
        socks[k % 4].sendto(d, ("127.0.0.1", ports[k % len(ports)]))
        count.value += 1
        k += 1
        delay = t0 + k / rate_hz - time.monotonic()
        if delay > 0.0005:
            time.sleep(delay)
    for s in socks:
        s.close()


def phase_port_churn(ports, count, n):
    # A valid frame (so the transport adopts the port as a peer) addressed to another system.
    frame = raw_frame(20, struct.pack("<hBB16s", -1, STRANGER, 1, b"MIS_TAKEOFF_ALT"))
    for k in range(n):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            s.sendto(frame, ("127.0.0.1", ports[k % len(ports)]))
            count.value += 1
        finally:
            s.close()


# ------------------------------------------------------------------------------------------------
# The legitimate client
# ------------------------------------------------------------------------------------------------


def rss_kb(pid: int) -> int:
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise AssertionError("no VmRSS")


class Watch:
    """Times COMMAND_ACKs of REQUEST_MESSAGE sent every 100 ms, heartbeats and positions."""

    def __init__(self, api, ref):
        self.api = api
        self.ref = ref
        self.rtts: list[float] = []
        self.lost = 0
        self.max_drift = 0.0
        self.n_pos = 0
        self.att_times: list[float] = []
        api.hooks.append(self._on_msg)

    def _on_msg(self, m):
        if m.get_type() == "ATTITUDE":
            self.att_times.append(time.monotonic())
        if m.get_type() == "LOCAL_POSITION_NED":
            self.n_pos += 1
            self.max_drift = max(self.max_drift, math.dist((m.x, m.y, m.z), self.ref))

    def request_once(self) -> None:
        api = self.api
        t_sent = time.monotonic()
        api.mav.command_long_send(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, 1, 0, 0, 0, 0, 0, 0)
        deadline = t_sent + 1.0
        while time.monotonic() < deadline:
            m = api._recv_one(deadline - time.monotonic())
            if m is not None and m.get_type() == "COMMAND_ACK" and m.command == mav.MAV_CMD_REQUEST_MESSAGE \
                    and m._t >= t_sent:
                self.rtts.append(m._t - t_sent)
                break
        else:
            self.lost += 1
        api.pump(max(0.0, t_sent + 0.1 - time.monotonic()))

    def during(self, proc, limit_s: float) -> float:
        t0 = time.monotonic()
        proc.start()
        while proc.is_alive() and time.monotonic() - t0 < limit_s:
            self.request_once()
        proc.join(5.0)
        assert proc.exitcode == 0, f"attacker process {proc.name} failed ({proc.exitcode})"
        return time.monotonic() - t0


def percentile(xs: list[float], q: float) -> float:
    s = sorted(xs)
    return s[min(len(s) - 1, int(math.ceil(q * len(s))) - 1)]


@pytest.mark.timeout(120)
def test_hostile_link_while_hovering(sitl_factory, client_factory):
    t_start = time.monotonic()
    sitl = sitl_factory("--stats", params=TRUE_STATE)  # on the true state: see attack_while_hovering
    api = client_factory(sitl.api_pymavlink, name="api")
    api.wait_heartbeat()
    api.target_system = 1
    attack_while_hovering(sitl, api, [sitl.api_port, sitl.gcs_port], t_start)


SWARM_N = 4


@pytest.mark.timeout(150)
def test_hostile_swarm_while_hovering(sitl_factory, client_factory):
    """The same four phases against one `--swarm` endpoint of four vehicles (sysids 1..4), whose
    router decodes, caps and routes every datagram for all of them: vehicle 1 hovers through it
    as above, and vehicles 2..4, which nobody legitimate addressed, stay alive and disarmed
    (the strangers' targeted frames go to sysid 200, which no vehicle has)."""
    t_start = time.monotonic()
    sitl = sitl_factory("--vehicles", SWARM_N, "--swarm", "udp:127.0.0.1:0", "--stats", params=TRUE_STATE)
    port = sitl.api_port
    assert [v.sysid for v in sitl.vehicles] == list(range(1, SWARM_N + 1))
    assert all(v.api_port == port for v in sitl.vehicles)
    api = client_factory(f"udpout:127.0.0.1:{port}", name="api")
    api.target_system = 1
    api.wait_heartbeat()
    # The swarm endpoint is a GCS-type link (PX4's "Normal" set: LOCAL_POSITION_NED at 1 Hz):
    # ask vehicle 1 for the API link's rates the checks below count on.
    for msg_id, hz in ((32, 30.0), (30, 50.0)):  # LOCAL_POSITION_NED, ATTITUDE
        ack = api.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz)
        assert ack.result == mav.MAV_RESULT_ACCEPTED, ack
    attack_while_hovering(sitl, api, [port], t_start)
    others = client_factory(f"udpout:127.0.0.1:{port}", name="others")
    beats: dict[int, object] = {}
    deadline = time.monotonic() + 10.0
    while len(beats) < SWARM_N - 1 and time.monotonic() < deadline:
        others.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        m = others.conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.2)
        if m is not None and m.get_srcComponent() == 1 and 2 <= m.get_srcSystem() <= SWARM_N:
            beats[m.get_srcSystem()] = m
    assert sorted(beats) == list(range(2, SWARM_N + 1)), f"heartbeats after the attack from {sorted(beats)}"
    armed = [k for k, m in beats.items() if m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED]
    assert not armed, f"vehicles {armed} armed, nobody legitimate asked them"


def attack_while_hovering(sitl, api, ports: list[int], t_start: float) -> None:
    """Arm and hover `api`'s vehicle at HOVER_ALT_M, run the four phases against `ports`, and
    assert the vehicle flew through them undisturbed (module doc). The callers fly on the true
    state (TRUE_STATE): "undisturbed" is a drift bound below the EKF's noise."""
    api.arm_and_takeoff(expect_alt=HOVER_ALT_M)
    # HEARTBEAT's 1 Hz cannot be changed (FAILED, as PX4): a stall shows as a HEARTBEAT more than
    # 0.5 s late (gap > 1.5 s), and as a gap over 0.5 s in the 50 Hz ATTITUDE stream.
    ack = api.command_long(mav.MAV_CMD_SET_MESSAGE_INTERVAL, 0, 100_000)
    assert ack.result == mav.MAV_RESULT_FAILED, ack
    api.pump(2.0)
    ref_msgs = [api.local_position() for _ in range(10)]
    ref = tuple(sum(getattr(m, k) for m in ref_msgs) / len(ref_msgs) for k in "xyz")
    assert abs(-ref[2] - HOVER_ALT_M) < 0.2, ref
    rss_before = rss_kb(sitl.proc.pid)

    ctx = mp.get_context("fork")
    watch = Watch(api, ref)
    hb_from = len(api.heartbeats)
    counts = {}
    durations = {}
    phases = [
        ("crash_param_set", phase_crash_param_set, (), 10.0),
        ("random_messages", phase_random_messages, (20.0, 2000.0), 30.0),
        ("junk_flood", phase_junk_flood, (4.0, 10_000.0), 15.0),
        ("port_churn", phase_port_churn, (2000,), 20.0),
    ]
    for name, fn, args, limit in phases:
        n = ctx.Value("q", 0, lock=False)
        proc = ctx.Process(target=attacker, args=(fn, ports, n, *args), name=name, daemon=True)
        durations[name] = watch.during(proc, limit)
        counts[name] = n.value
        assert sitl.alive(), f"SITL died during {name}: exit {sitl.proc.poll()}\n{sitl.log_tail(4000)}"
    api.pump(1.0)
    rss_after = rss_kb(sitl.proc.pid)

    hb_times = [t for t, _ in api.heartbeats[hb_from:]]
    gaps = [b - a for a, b in zip(hb_times, hb_times[1:])]
    max_gap = max(gaps) if gaps else math.inf
    att = watch.att_times
    max_att_gap = max((b - a for a, b in zip(att, att[1:])), default=math.inf)
    rtts_lost = watch.rtts + [math.inf] * watch.lost
    p50, p99 = percentile(rtts_lost, 0.50), percentile(rtts_lost, 0.99)
    elapsed = time.monotonic() - t_start
    print(
        f"\nhostile: sent {counts}; phase durations "
        f"{ {k: round(v, 1) for k, v in durations.items()} } s\n"
        f"drift max {watch.max_drift * 100:.2f} cm over {watch.n_pos} positions; "
        f"{len(hb_times)} heartbeats, longest gap {max_gap * 1000:.0f} ms; "
        f"{len(att)} ATTITUDE, longest gap {max_att_gap * 1000:.0f} ms\n"
        f"REQUEST_MESSAGE ACK: {len(watch.rtts)} answered, {watch.lost} lost; "
        f"p50 {p50 * 1000:.1f} ms, p99 {p99 * 1000:.1f} ms, max {max(rtts_lost) * 1000:.1f} ms\n"
        f"RSS {rss_before} kB -> {rss_after} kB ({(rss_after - rss_before) / 1024:+.1f} MB); "
        f"test {elapsed:.1f} s"
    )
    assert sitl.proc.poll() is None, "SITL exited"
    assert counts["crash_param_set"] == 20 * len(ports)
    assert counts["random_messages"] >= 20_000, counts
    assert counts["junk_flood"] >= 20_000, counts
    assert counts["port_churn"] == 2000, counts
    assert watch.max_drift < 0.1, f"drifted {watch.max_drift:.3f} m from the hover point"
    assert watch.n_pos >= 10 * sum(durations.values()), "too few LOCAL_POSITION_NED"
    assert max_gap < 1.5, f"HEARTBEAT {max_gap - 1.0:.3f} s late on the legitimate link"
    assert max_att_gap < 0.5, f"ATTITUDE gap of {max_att_gap:.3f} s on the legitimate link"
    assert len(watch.rtts) >= 200, f"only {len(watch.rtts)} ACKs"
    assert p99 < 0.050, f"COMMAND_ACK round trip p99 {p99 * 1000:.1f} ms (lost counted as infinite)"
    assert rss_after - rss_before < 10 * 1024, f"RSS grew {rss_after - rss_before} kB"
    assert api.armed() and api.custom_mode() is not None and api.mode_name() == "LOITER", api.mode_name()
    assert "panicked" not in sitl.log_text()
    assert elapsed < 90, f"the test took {elapsed:.1f} s"
