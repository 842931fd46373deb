"""The octolink-testing pytest plugin itself (gcs-scripts/octolink_testing/plugin.py), run the way a
user runs it: a separate `pytest` process on a tiny test file, the plugin loaded by name (as the
pytest11 entry point of an installed package loads it), the real binary and pymavlink.

- A module-scoped factory shares one process. A failing test's report names the SITL's pid, its ULog and tlog paths (report section and
  junit-xml properties) and shows its output; the files exist; the process is gone afterwards.
- The README's example flies; ``params=`` are confirmed by PARAM_VALUE before the test body runs; a refused one is an error.
- Two suites at once, one of them under pytest-xdist ``-n 2``: all pass, no port used twice.
- No binary: the test fails with the three ways to name one.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from conftest import GCS_SCRIPTS, OCTOLINK_BIN

INNER_TIMEOUT_S = 90

# The tiny suites. Each records what it saw in a JSON file named by OUT (one per process/test).
SUITE = r'''
import json, os
from pathlib import Path
from octolink_testing.pymav import MavClient

OUT = Path(os.environ["OUT"])

def record(name, sitl, **kw):
    OUT.mkdir(exist_ok=True)
    (OUT / f"{name}-{os.getpid()}.json").write_text(json.dumps(dict(
        name=name, pid=sitl.pid, gcs_port=sitl.vehicle.gcs_port, api_port=sitl.vehicle.api_port,
        data_dir=str(sitl.data_dir), **kw)))

def fly(sitl):
    c = MavClient(sitl.pymavlink_url)
    try:
        hb = c.wait_heartbeat(timeout=10.0)
        assert hb.get_srcSystem() == sitl.sysid
        return c.param_value("MIS_TAKEOFF_ALT")
    finally:
        c.close()
'''

FAILING = SUITE + r'''
def test_fails_on_purpose(octolink_sitl):
    sitl = octolink_sitl(speed_factor=2)
    c = MavClient(sitl.pymavlink_url)
    c.wait_heartbeat(timeout=10.0)
    c.wait_position_valid()
    assert c.arm().result == 0  # the ULog starts at arming (SDLOG_MODE 0, as PX4)
    c.wait_armed(True)
    c.pump(0.3)
    record("failing", sitl, tlog=str(sitl.tlog_path))
    assert False, "failing on purpose"

def test_params_are_set_before_the_body(octolink_sitl):
    sitl = octolink_sitl(params={"MIS_TAKEOFF_ALT": 4.25, "COM_DL_LOSS_T": 17})
    c = MavClient(sitl.gcs_pymavlink_url)
    try:
        c.wait_heartbeat(timeout=10.0)
        assert c.param_value("MIS_TAKEOFF_ALT") == 4.25
        assert c.param_value("COM_DL_LOSS_T") == 17
    finally:
        c.close()

def test_readme_example(octolink_sitl):  # gcs-scripts/README.md, as written there
    sitl = octolink_sitl(speed_factor=5, params={"MIS_TAKEOFF_ALT": 4.0})
    c = MavClient(sitl.pymavlink_url)                # udpout:127.0.0.1:<ephemeral port>
    assert c.wait_heartbeat().get_srcSystem() == sitl.sysid
    c.arm_and_takeoff(expect_alt=4.0)
    assert c.relative_alt_m() > 3.5
    c.land()
    c.wait_armed(False, timeout=30.0)                # MAVSDK: add_any_connection(sitl.mavsdk_url)

import pytest as _pytest

@_pytest.fixture(scope="module")
def shared(octolink_sitl_module):
    return octolink_sitl_module(name="shared")

def test_module_scoped_first(shared):
    record("shared-a", shared)

def test_module_scoped_second(shared):
    record("shared-b", shared)

def test_refused_param_is_an_error(octolink_sitl):
    import pytest
    from octolink_testing.sitl import ParamSetError
    with pytest.raises(ParamSetError, match="MIS_TAKEOFF_ALT"):
        octolink_sitl(params={"MIS_TAKEOFF_ALT": -50.0})
'''

PARALLEL = SUITE + r'''
import pytest

@pytest.mark.parametrize("k", range(4))
def test_one_sitl_each(octolink_sitl, k):
    sitl = octolink_sitl(speed_factor=2)
    record(f"par{k}", sitl, alt=fly(sitl))
'''


def run_inner(tmp: Path, name: str, source: str, *args: str, env_extra=None) -> subprocess.Popen:
    d = tmp / name
    d.mkdir()
    (d / f"test_{name}.py").write_text(source)
    env = dict(os.environ, PYTHONPATH=str(GCS_SCRIPTS), OUT=str(d / "out"), OCTOLINK_BIN=OCTOLINK_BIN)
    env.update(env_extra or {})
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "octolink_testing.plugin", "-p", "no:cacheprovider",
           "--basetemp", str(d / "tmp"), "--junitxml", str(d / "junit.xml"), *args, f"test_{name}.py"]
    return subprocess.Popen(cmd, cwd=d, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def finish(p: subprocess.Popen) -> str:
    try:
        out, _ = p.communicate(timeout=INNER_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        p.kill()
        out, _ = p.communicate(timeout=10)
        pytest.fail(f"inner pytest still running after {INNER_TIMEOUT_S} s:\n{out}")
    return out


def records(d: Path) -> list[dict]:
    return [json.loads(f.read_text()) for f in sorted((d / "out").glob("*.json"))]


def pid_gone(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    # A zombie is gone for our purpose only if reaped; the plugin waits for its children.
    return Path(f"/proc/{pid}/status").read_text().find("State:\tZ") >= 0


@pytest.mark.timeout(150)
def test_failing_report_has_the_logs_and_suites_at_once_do_not_clash(tmp_path):
    pytest.importorskip("xdist")
    t0 = time.monotonic()
    # Three inner runs at once: the failing/params suite, and the 4-SITL suite twice (one -n 2).
    p_fail = run_inner(tmp_path, "fail", FAILING)
    p_par1 = run_inner(tmp_path, "par1", PARALLEL, "-n", "2")
    p_par2 = run_inner(tmp_path, "par2", PARALLEL)
    out_fail, out_par1, out_par2 = finish(p_fail), finish(p_par1), finish(p_par2)
    print(f"three inner suites in {time.monotonic() - t0:.1f} s")

    # --- the failing test's report ---
    assert p_fail.returncode == 1, out_fail
    assert "1 failed, 5 passed" in out_fail, out_fail
    recs = {r["name"]: r for r in records(tmp_path / "fail")}
    assert recs["shared-a"]["pid"] == recs["shared-b"]["pid"], "module-scoped SITL not shared"
    rec = recs["failing"]
    ulog_dir = Path(rec["data_dir"]) / "log"
    ulogs = sorted(ulog_dir.glob("*.ulg"))
    assert ulogs and all(u.stat().st_size > 0 for u in ulogs), f"no ULog in {ulog_dir}"
    tlog = Path(rec["tlog"])
    assert tlog.is_file() and tlog.stat().st_size > 0, tlog
    section = out_fail[out_fail.index("octolink sitl [sitl0]"):]
    assert f"pid {rec['pid']}" in section, out_fail
    assert str(ulogs[0]) in section and str(tlog) in section, out_fail
    assert "Octolink SITL: 1 vehicle(s)" in section, "the SITL's output tail is missing:\n" + out_fail
    junit = ET.parse(tmp_path / "fail" / "junit.xml").getroot()
    case = next(c for c in junit.iter("testcase") if c.get("name") == "test_fails_on_purpose")
    props = {(p.get("name"), p.get("value")) for p in case.iter("property")}
    assert ("octolink_tlog", str(tlog)) in props, props
    assert ("octolink_ulog", str(ulogs[0])) in props, props
    assert any(n == "octolink_log" for n, _ in props), props
    # Stopped by PID at teardown (SIGTERM): no process left.
    assert pid_gone(rec["pid"]), f"SITL pid {rec['pid']} still running"

    # --- two suites at once (one under xdist -n 2): no clash ---
    for p, out in ((p_par1, out_par1), (p_par2, out_par2)):
        assert p.returncode == 0, out
        assert "4 passed" in out, out
    recs = records(tmp_path / "par1") + records(tmp_path / "par2")
    assert len(recs) == 8
    assert len({r["pid"] for r in recs}) == 8
    assert all(r["alt"] == pytest.approx(2.5) for r in recs), recs  # fresh data dirs: defaults
    assert len({r["data_dir"] for r in recs}) == 8
    # Ports of the SITLs alive at the same time cannot coincide (the kernel hands them out); a port
    # may be reused by a later SITL, so compare per link that no two records share both ports.
    assert len({(r["gcs_port"], r["api_port"]) for r in recs}) == 8, recs
    assert all(pid_gone(r["pid"]) for r in recs)


def test_no_binary_names_the_ways_to_give_one(tmp_path):
    p = run_inner(tmp_path, "nobin", "def test_x(octolink_sitl):\n    octolink_sitl()\n",
                  env_extra={"OCTOLINK_BIN": "", "PATH": "/usr/bin:/bin"})
    out = finish(p)
    assert p.returncode == 1, out
    assert "--octolink-bin" in out and "OCTOLINK_BIN" in out and "PATH" in out, out
