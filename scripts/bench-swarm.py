#!/usr/bin/env python3
"""Figures for docs/performance.md ("Many vehicles"): run `octolink sitl --vehicles N --swarm
udp:127.0.0.1:0 --stats` for DURATION simulated seconds with one UDP peer that receives every
vehicle's telemetry (it sends a MAVLink HEARTBEAT each second and counts what arrives), then print
the SITL's last --stats lines (loop period, ticks late by more than one period, CPU per vehicle)
and what the peer received. Not part of the test suite (it runs for DURATION wall seconds).

    python3 scripts/bench-swarm.py [--vehicles 200] [--duration 30] [--rate-hz 1000] [--no-peer]
"""

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
BIN = os.environ.get("OCTOLINK_BIN", str(REPO / "target" / "release" / "octolink"))
# MAVLink 2 HEARTBEAT from sysid 255 comp 190 (GCS), CRC included: built once with pymavlink.
HEARTBEAT = bytes.fromhex("fd09000000ffbe0000000000000006080000035c2b")


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--vehicles", type=int, default=200)
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--rate-hz", type=float, default=1000.0)
    ap.add_argument("--no-peer", action="store_true")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        ready = Path(tmp) / "ready.json"
        out = open(Path(tmp) / "out.txt", "w+")
        p = subprocess.Popen([BIN, "sitl", "--vehicles", str(a.vehicles), "--swarm", "udp:127.0.0.1:0",
                              "--rate-hz", str(a.rate_hz), "--duration", str(a.duration), "--stats",
                              "--no-tlog", "--data-dir", str(Path(tmp) / "data"), "--ready-file", str(ready)],
                             stdout=out, stderr=subprocess.STDOUT)
        deadline = time.monotonic() + 60
        while not ready.exists():
            if p.poll() is not None or time.monotonic() > deadline:
                out.seek(0)
                print(out.read(), file=sys.stderr)
                return 1
            time.sleep(0.02)
        port = json.loads(ready.read_text())["swarm"]["port"]
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
        s.settimeout(0.1)
        datagrams = nbytes = 0
        last_hb = 0.0
        t0 = time.monotonic()
        while p.poll() is None:
            now = time.monotonic()
            if not a.no_peer and now - last_hb > 1.0:
                s.sendto(HEARTBEAT, ("127.0.0.1", port))
                last_hb = now
            try:
                d = s.recv(65536)
                datagrams += 1
                nbytes += len(d)
            except socket.timeout:
                pass
        wall = time.monotonic() - t0
        out.seek(0)
        lines = out.read().strip().splitlines()
        print("\n".join(lines[-4:]))
        print(f"peer: {datagrams / wall:.0f} datagrams/s, {nbytes / wall / 1e6:.2f} MB/s over {wall:.1f} s wall")
        return p.returncode


if __name__ == "__main__":
    sys.exit(main())
