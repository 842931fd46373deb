"""Race-free ports: `--gcs-port 0 --api-port 0` bind ephemeral ports and `--ready-file` tells where
(docs/sitl.md, "Ephemeral ports and the ready file"). A port-0 vehicle has no a-priori remote: it
answers whoever speaks first, so pymavlink `udpout:` and MAVSDK `udpout://` connect to it. Two
SITLs started at the same moment never share a port. Bad input exits 2 with a clear message
before anything is bound."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from conftest import OCTOLINK_BIN, MavClient
from missionlib import MavsdkDrone, wait_for

READY_TIMEOUT_S = 20.0


class ReadySitl:
    """`octolink sitl ARGS --ready-file F`, stopped by PID; `.info` is the parsed ready file."""

    def __init__(self, tmp: Path, name: str, args=()):
        self.tmp = tmp
        self.name = name
        self.ready_path = tmp / f"{name}.ready.json"
        self.log_path = tmp / f"{name}.log"
        self.args = [OCTOLINK_BIN, "sitl", *map(str, args), "--data-dir", str(tmp / f"{name}-data"),
                     "--ready-file", str(self.ready_path)]
        self.proc = None
        self.info = None

    def start(self) -> "ReadySitl":
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen(self.args, stdout=self._log, stderr=subprocess.STDOUT,
                                     start_new_session=True)
        return self

    def wait_ready(self, timeout: float = READY_TIMEOUT_S) -> dict:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise AssertionError(f"{self.name} exited {self.proc.returncode}:\n{self.log()}")
            if self.ready_path.exists():
                # Written atomically: a file that exists is whole.
                self.info = json.loads(self.ready_path.read_text())
                assert self.info["pid"] == self.proc.pid
                return self.info
            time.sleep(0.02)
        raise AssertionError(f"{self.name}: no ready file within {timeout} s:\n{self.log()}")

    def log(self) -> str:
        try:
            return self.log_path.read_text()[-5000:]
        except OSError:
            return ""

    def stop(self) -> int | None:
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(timeout=5)
        self._log.close()
        return self.proc.returncode


@pytest.fixture
def ready_sitls(tmp_path):
    started = []

    def make(name, *args):
        s = ReadySitl(tmp_path, name, args).start()
        started.append(s)
        return s

    yield make
    for s in started:
        s.stop()
        assert "panicked" not in s.log(), s.log()


def param_roundtrip(url: str, sysid: int, name: str = "MPC_XY_VEL_MAX") -> float:
    c = MavClient(url, name=f"sys{sysid}")
    try:
        c.target_system = sysid
        c.wait_heartbeat(10.0)
        return c.param_read(name, timeout=5.0).param_value
    finally:
        c.close()


def test_port_zero_with_a_ready_file_serves_pymavlink_and_mavsdk(ready_sitls):
    s = ready_sitls("eph", "--vehicles", 2, "--gcs-port", 0, "--api-port", 0, "--speed-factor", 2)
    info = s.wait_ready()
    assert info["swarm"] is None and info["speed_factor"] == 2.0 and info["rate_hz"] == 1000
    vs = info["vehicles"]
    assert [v["sysid"] for v in vs] == [1, 2] and [v["instance"] for v in vs] == [0, 1]
    ports = [p for v in vs for p in (v["gcs_port"], v["api_port"])]
    assert len(set(ports)) == 4 and 0 not in ports, ports
    for v in vs:
        assert v["api_url"] == f"udp://127.0.0.1:{v['api_port']}"
        assert v["pymavlink_url"] == f"udpout:127.0.0.1:{v['api_port']}"
        assert v["mavsdk_url"] == f"udpout://127.0.0.1:{v['api_port']}"
        assert Path(v["data_dir"]).is_absolute() and Path(v["data_dir"]).is_dir()
        assert v["ulog_dir"] == str(Path(v["data_dir"]) / "log")
        assert Path(v["tlog_path"]).parent.is_dir()
    # Nobody spoke yet: a port-0 vehicle sends nothing anywhere.
    # pymavlink udpout: the first heartbeat makes the client a peer; each vehicle answers its own.
    for v in vs:
        assert param_roundtrip(v["pymavlink_url"], v["sysid"]) > 0
        assert param_roundtrip(v["gcs_pymavlink_url"], v["sysid"]) > 0
    # MAVSDK udpout:// (it heart-beats first) discovers the autopilot and reads telemetry.
    pytest.importorskip("mavsdk")
    d = MavsdkDrone(vs[1]["mavsdk_url"], timeout_s=15.0)
    try:
        assert d.system.get_system_id() == 2
        wait_for(d.telemetry.health_all_ok, 20.0, "health_all_ok over MAVSDK udpout://")
    finally:
        d.close()
    assert s.stop() == 0
    assert not s.ready_path.exists(), "the ready file is removed at a clean exit"


def test_two_sitls_started_at_once_get_distinct_ports(ready_sitls):
    a = ready_sitls("a", "--gcs-port", 0, "--api-port", 0)
    b = ready_sitls("b", "--gcs-port", 0, "--api-port", 0)
    ia, ib = a.wait_ready(), b.wait_ready()
    pa = {ia["vehicles"][0]["gcs_port"], ia["vehicles"][0]["api_port"]}
    pb = {ib["vehicles"][0]["gcs_port"], ib["vehicles"][0]["api_port"]}
    assert not pa & pb, (pa, pb)
    # Each answers on its own ports (both are sysid 1; a PARAM_SET on one is not seen by the other).
    ca = MavClient(ia["vehicles"][0]["pymavlink_url"], name="a")
    cb = MavClient(ib["vehicles"][0]["pymavlink_url"], name="b")
    try:
        for c in (ca, cb):
            c.wait_heartbeat(10.0)
        before = cb.param_read("MPC_XY_VEL_MAX").param_value
        assert ca.param_set("MPC_XY_VEL_MAX", 7.5).param_value == pytest.approx(7.5)
        assert cb.param_read("MPC_XY_VEL_MAX").param_value == before
    finally:
        ca.close()
        cb.close()


BAD = [
    (["--vehicles", "0"], "--vehicles"),
    (["--vehicles", "300", "--swarm", "udp:127.0.0.1:0"], "254"),
    (["--vehicles", "255", "--swarm", "udp:127.0.0.1:0"], "254"),
    (["--api-port", "70000"], "0..=65535"),
    (["--gcs-port", "x"], "0..=65535"),
    (["--vehicles", "41"], "--swarm"),
    (["--ready-file", "{tmp}/missing/dir/ready.json"], "does not exist"),
]


@pytest.mark.parametrize("args,needle", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_input_exits_2_with_a_clear_message(tmp_path, args, needle):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    data = tmp_path / "data"
    r = subprocess.run([OCTOLINK_BIN, "sitl", *args, "--duration", "0.2", "--data-dir", str(data)],
                       capture_output=True, text=True, timeout=20)
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert needle in r.stderr, r.stderr
    assert not data.exists(), "nothing is written before the options are checked"
    assert not (tmp_path / "missing").exists()
