#!/usr/bin/env python3
"""Writes the seed corpus of the fuzz targets (fuzz/corpus/<target>/seed-*), a few KB per target.

Run from anywhere with pymavlink installed: `python3 fuzz/make_seeds.py`. MAVLink payloads come
from pymavlink; the bridge and mission seeds use the harness's record format (fuzz/src/lib.rs):
[id_lo, id_hi, len, flags, payload].
"""
import os
import struct

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as m

HERE = os.path.dirname(os.path.abspath(__file__))
mav = m.MAVLink(None, srcSystem=255, srcComponent=190)


def raw_frame(msg_id, payload, v1=False, seq=0):
    """A CRC-valid frame of `payload` bytes (pymavlink would re-encode invalid UTF-8 ids)."""
    if v1:
        head = struct.pack("<BBBBBB", 0xFE, len(payload), seq, 255, 190, msg_id)
    else:
        head = struct.pack("<BBBBBBBHB", 0xFD, len(payload), 0, 0, seq, 255, 190,
                           msg_id & 0xFFFF, msg_id >> 16)
    crc = mavutil.x25crc(head[1:] + payload)
    crc.accumulate(bytes([m.mavlink_map[msg_id].crc_extra]))
    return head + payload + struct.pack("<H", crc.crc)


def payload_of(msg):
    return bytes(msg.pack(mav))[10:-2]


def frame(msg, v1=False):
    if v1:
        p = payload_of(msg)
        p = p + bytes(m.mavlink_map[msg.get_msgId()].unpacker.size - len(p))
        return raw_frame(msg.get_msgId(), p[:m.mavlink_map[msg.get_msgId()].unpacker.size], v1=True)
    return bytes(msg.pack(mav))


# The PARAM_SET that crashed the SITL: param_id = 16 bytes 0xff (value 1.0, REAL32).
BAD_PARAM_SET = struct.pack("<fBB16sB", 1.0, 1, 1, b"\xff" * 16, 9)


def record(msg, flags=0):
    payload = msg if isinstance(msg, bytes) else payload_of(msg)
    msg_id = 23 if isinstance(msg, bytes) else msg.get_msgId()
    return struct.pack("<HBB", msg_id, len(payload), flags) + payload


def write(target, name, data):
    d = os.path.join(HERE, "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "seed-" + name), "wb") as f:
        f.write(data)


hb = m.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)
arm = m.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
takeoff = m.MAVLink_command_long_message(1, 1, 22, 0, 0, 0, 0, 0, 0, 0, float("nan"))
bad_param = BAD_PARAM_SET
param = m.MAVLink_param_set_message(1, 1, b"MIS_TAKEOFF_ALT", 5.0, 9)
req_list = m.MAVLink_param_request_list_message(1, 1)
setpoint = m.MAVLink_set_position_target_local_ned_message(0, 1, 1, 1, 0b110111111000, 1, 2, -3, 0, 0, 0, 0, 0, 0, 0, 0)
unknown_cmd = m.MAVLink_command_long_message(1, 1, 31999, 0, 0, 0, 0, 0, 0, 0, 0)
req_msg = m.MAVLink_command_long_message(1, 1, 512, 0, 33, 0, 0, 0, 0, 0, 0)
timesync = m.MAVLink_timesync_message(0, 123456)
manual = m.MAVLink_manual_control_message(1, 0, 0, 500, 0, 0)

write("decode_datagram", "heartbeat-v2", frame(hb))
write("decode_datagram", "heartbeat-v1", frame(hb, v1=True))
write("decode_datagram", "param-set-crash-v1", raw_frame(23, BAD_PARAM_SET, v1=True))
write("decode_datagram", "param-set-crash-v2", raw_frame(23, BAD_PARAM_SET))
write("decode_datagram", "two-frames", frame(arm) + frame(unknown_cmd, v1=True))
write("decode_datagram", "garbage-around", b"\x01\x02garbage\xfd\x09" + frame(takeoff) + b"\xfe\x00")

for target in ("bridge", "bridge_f32"):  # the same records for the f32 core's bridge
    write(target, "arm-takeoff", record(hb) + record(arm, 0x1A) + record(takeoff, 0x1F) + record(setpoint, 0x3F))
    write(target, "params", record(req_list) + record(param) + record(bad_param) + record(bad_param, 0x80))
    write(target, "misc", record(timesync) + record(req_msg) + record(unknown_cmd) + record(manual, 0x11))

items = [m.MAVLink_mission_item_int_message(1, 1, i, 6, 16, 0, 1, 0, 0, 0, 0, 473977420 + i * 100, 85455940, 10, 0) for i in range(3)]
write("mission", "upload",
      record(m.MAVLink_mission_count_message(1, 1, 3, 0)) + b"".join(record(i, 0x01) for i in items)
      + record(m.MAVLink_mission_ack_message(1, 1, 0, 0)))
write("mission", "download",
      record(m.MAVLink_mission_request_list_message(1, 1, 0))
      + b"".join(record(m.MAVLink_mission_request_int_message(1, 1, i, 0), 0x11) for i in range(3))
      + record(m.MAVLink_mission_ack_message(1, 1, 0, 0)))
write("mission", "timeouts",
      record(m.MAVLink_mission_count_message(1, 1, 2, 0)) + record(items[0], 0x1F) + record(items[1], 0x1F)
      + record(m.MAVLink_mission_clear_all_message(1, 1, 0)) + record(m.MAVLink_mission_set_current_message(1, 1, 1)))

scen_dir = os.path.join(HERE, "..", "scenarios")
picked = 0
for root, _, files in sorted(os.walk(scen_dir)):
    for name in sorted(files):
        text = open(os.path.join(root, name), "rb").read()
        if name.endswith(".toml") and b"/" not in text and len(text) < 2000 and picked < 4:
            write("scenario", name[:-5], text)
            picked += 1
write("airframe_file", "quad", b"""name = "q"
omega_max_rad_s = 1100.0
[[rotor]]
position_frd_m = [0.13, 0.22, 0.0]
spin = 1
c_t = 5.84e-6
c_q = 3.504e-7
[[rotor]]
position_frd_m = [-0.13, -0.22, 0.0]
spin = 1
c_t = 5.84e-6
c_q = 3.504e-7
[[rotor]]
position_frd_m = [0.13, -0.22, 0.0]
spin = -1
c_t = 5.84e-6
c_q = 3.504e-7
[[rotor]]
position_frd_m = [-0.13, 0.22, 0.0]
spin = -1
c_t = 5.84e-6
c_q = 3.504e-7
radius_m = 0.1
""")


# MAVLink FTP and log download (fuzz_targets/ftp.rs): records of FILE_TRANSFER_PROTOCOL payloads
# (seq, session, opcode, size, req_opcode, burst_complete, pad, offset, data[239]) and LOG_*.
def ftp(seq, opcode, data=b"", offset=0, session=0, size=None, step=True):
    n = len(data) if size is None else size
    body = struct.pack("<HBBBBBBI", seq, session, opcode, n, 0, 0, 0, offset) + data.ljust(239, b"\0")
    return record(m.MAVLink_file_transfer_protocol_message(0, 1, 1, list(body)), flags=0x11 if step else 0)


write("ftp", "upload", b"".join([
    ftp(1, 9, b"/d\0"), ftp(3, 6, b"/d/f.bin\0"), ftp(5, 7, b"hello" * 40), ftp(7, 7, b"x" * 239, offset=200),
    ftp(9, 1), ftp(11, 14, b"/d/f.bin\0"), ftp(13, 3, b"/d\0"), ftp(15, 13, b"/d/f.bin\0/d/g.bin\0"),
    ftp(17, 12, b"/d/g.bin\0", offset=10), ftp(19, 8, b"/d/g.bin\0"), ftp(21, 10, b"/d\0"),
]))
write("ftp", "download", b"".join([
    ftp(1, 3, b"/\0"), ftp(3, 3, b"/log\0"), ftp(5, 4, b"/log/a.ulg\0"), ftp(7, 15, b"", size=239),
    ftp(9, 5, b"", offset=900, size=100), ftp(11, 5, offset=5000), ftp(13, 1), ftp(15, 2),
]))
write("ftp", "hostile", b"".join([
    ftp(1, 4, b"../../etc/passwd\0"), ftp(3, 6, b"/../x\0"), ftp(5, 7, b"zz", session=3),
    ftp(7, 6, b"/q\0"), ftp(9, 7, b"y", offset=0xFFFFFF00), ftp(11, 12, b"/q\0", offset=1 << 30),
    ftp(13, 99), ftp(15, 6, b"/n\0", size=250), ftp(16, 6, b"/n\0"), ftp(16, 6, b"/n\0"),
]))
write("ftp", "logs", b"".join([
    record(m.MAVLink_log_request_list_message(1, 1, 0, 0xFFFF), flags=0x11),
    record(m.MAVLink_log_request_data_message(1, 1, 0, 0, 0xFFFFFFFF), flags=0x11),
    record(m.MAVLink_log_request_data_message(1, 1, 0, 2000, 90), flags=0x11),
    record(m.MAVLink_log_request_end_message(1, 1), flags=0x11),
    record(m.MAVLink_log_erase_message(1, 1), flags=0x11),
]))
