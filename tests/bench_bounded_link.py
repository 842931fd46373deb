"""Measure the bounded link under attack (docs/security-bounds.md, "Measured"); not a test.

    python tests/bench_bounded_link.py [OCTOLINK_BIN]

Starts `octolink sitl --stats --duration 14`; for 5 s sends 64 KB datagrams of PARAM_REQUEST_LISTs
every 2 ms, then a churn of 2,000 source ports (HEARTBEAT + PARAM_REQUEST_LIST each), while a
pymavlink client measures its COMMAND_ACK round trip and HEARTBEAT gaps; prints those, VmRSS
before and after, and the SITL's --stats lines. Loopback only.
"""

import os
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
os.environ.setdefault("MAVLINK20", "1")
import tempfile  # noqa: E402

from conftest import OCTOLINK_BIN, MavClient, OctolinkSitl, mav  # noqa: E402

BIN = sys.argv[1] if len(sys.argv) > 1 else OCTOLINK_BIN
# Ephemeral ports (the ready file says which): nothing to probe, nothing to race.
sitl = OctolinkSitl.start(tempfile.mkdtemp(prefix="bench_bounded_link."), binary=BIN,
                          extra_args=["--stats", "--duration", "14"])
p, api_port, LOG = sitl.proc, sitl.vehicle.api_port, sitl.log_path
def rss():
    for l in open(f"/proc/{p.pid}/status"):
        if l.startswith("VmRSS"): return int(l.split()[1])
c = MavClient(sitl.pymavlink_url)
c.recv("HEARTBEAT", 5)
c.target_system = 1
c.pump(1.0)
r0 = rss()
stop = threading.Event()
def attack():
    pk = mav.MAVLink(None, srcSystem=200, srcComponent=1)
    one = mav.MAVLink_param_request_list_message(1, 1).pack(pk)
    flood = one * (65507 // len(one))
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    t_end = time.monotonic() + 5
    n = 0
    while time.monotonic() < t_end:
        s.sendto(flood, ("127.0.0.1", api_port)); n += 1
        time.sleep(0.002)
    print("flood datagrams", n)
    hb = mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3).pack(pk)
    for k in range(2000):
        t = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); t.sendto(hb + one, ("127.0.0.1", api_port)); t.close()
th = threading.Thread(target=attack); th.start()
lat = []
t_end = time.monotonic() + 6
while time.monotonic() < t_end:
    t0 = time.monotonic()
    c.mav.command_long_send(1, 1, 512, 0, 148, 0, 0, 0, 0, 0, 0)  # REQUEST_MESSAGE AUTOPILOT_VERSION
    try:
        c.recv("COMMAND_ACK", 2.0)
        lat.append(time.monotonic() - t0)
    except AssertionError:
        lat.append(2.0)
    c.pump(0.05)
th.join()
lat.sort()
hb = [t for t, _ in c.heartbeats]
print("acks", len(lat), "p50 %.1f ms p99 %.1f ms max %.1f ms" % (lat[len(lat)//2]*1e3, lat[int(len(lat)*0.99)]*1e3, lat[-1]*1e3))
print("heartbeat max gap %.2f s" % max(b-a for a, b in zip(hb, hb[1:])))
print("rss before", r0, "after", rss(), "kB")
try:
    p.wait(timeout=30)
except subprocess.TimeoutExpired:
    sitl.stop()
print(LOG.read_text()[-1500:])
