"""Parameters that persist (issue 15, docs/storage.md): a PARAM_SET survives a restart,
`octolink params --data-dir` shows what is stored, MAV_CMD_PREFLIGHT_STORAGE loads, saves and
resets as PX4's Commander answers it, a corrupt or foreign file is set aside at start, and a SITL
killed with SIGKILL while parameters are being set leaves a file that holds the old or the new
value, never a broken one."""

from __future__ import annotations

import math
import os
import random
import signal
import subprocess
import time

import pytest
from pymavlink.generator.mavcrc import x25crc

from conftest import OCTOLINK_BIN, mav

ACCEPTED = mav.MAV_RESULT_ACCEPTED
STORAGE = mav.MAV_CMD_PREFLIGHT_STORAGE
INT32 = mav.MAV_PARAM_TYPE_INT32


# The accelerometer calibration the SITL boots with (docs/estimation.md, H18c): it differs from
# the table defaults, so it is saved with the first change, as PX4 saves its CAL_* parameters.
BOOT_CALIBRATION = {f"CAL_ACC0_{a}{k}" for a in "XYZ" for k in ("OFF", "SCALE")}


def stored(data_dir, with_calibration: bool = False) -> dict[str, float]:
    """`octolink params --data-dir` parsed: NAME -> value (without the boot calibration unless
    `with_calibration`)."""
    r = subprocess.run([OCTOLINK_BIN, "params", "--data-dir", str(data_dir)],
                       capture_output=True, text=True, timeout=10)
    assert r.returncode == 0, r.stderr
    out = {}
    for line in r.stdout.splitlines():
        if line.startswith("#") or not line.strip():
            continue
        name, value, *_ = line.split()
        if with_calibration or name not in BOOT_CALIBRATION:
            out[name] = float(value)
    return out


def param_file(entries: dict[str, tuple[str, float]]) -> bytes:
    """A parameter file as docs/storage.md specifies it (written by hand, not by Octolink)."""
    body = "octolink-params 1\n" + "".join(f"{n} {t} {v}\n" for n, (t, v) in entries.items())
    crc = x25crc(body.encode() + b"\x00").crc
    return (body + f"crc16 {crc:04x}\n").encode()


def test_set_parameters_survive_a_restart(sitl_factory, client_factory, tmp_path):
    data = tmp_path / "data"
    sitl = sitl_factory("--data-dir", data, speed_factor=4.0, name="first")
    api = client_factory(sitl.api_pymavlink, name="first")
    api.wait_heartbeat()
    assert api.param_set("MIS_TAKEOFF_ALT", 7.5).param_value == 7.5
    assert api.param_set("COM_DL_LOSS_T", 20, param_type=INT32) is not None
    api.pump(0.3)
    sitl.stop()
    assert stored(data) == {"MIS_TAKEOFF_ALT": 7.5, "COM_DL_LOSS_T": 20.0}
    cal = {k: v for k, v in stored(data, with_calibration=True).items() if k in BOOT_CALIBRATION}
    assert cal.keys() == BOOT_CALIBRATION, cal

    again = sitl_factory("--data-dir", data, speed_factor=4.0, name="second")
    api2 = client_factory(again.api_pymavlink, name="second")
    api2.wait_heartbeat()
    assert api2.param_value("MIS_TAKEOFF_ALT") == 7.5
    assert api2.param_value("COM_DL_LOSS_T") == 20
    assert api2.param_value("MPC_XY_CRUISE") == 5.0, "unchanged ones keep their defaults"
    for name, value in cal.items():
        assert api2.param_value(name) == pytest.approx(value, abs=1e-6), name
    assert "loaded" in again.log_text()


def test_preflight_storage_load_save_reset_as_px4(sitl_factory, client_factory):
    sitl = sitl_factory(speed_factor=4.0)
    api = client_factory(sitl.api_pymavlink, name="api")
    api.wait_heartbeat()
    params_path = sitl.data_dir / "0" / "params"

    api.param_set("MIS_TAKEOFF_ALT", 7.5)
    # The background autosave is done once the file shows the value (nothing else is pending, so
    # it cannot overwrite the hand-written file below).
    deadline = time.monotonic() + 5.0
    while stored(sitl.data_dir) != {"MIS_TAKEOFF_ALT": 7.5}:
        assert time.monotonic() < deadline, "autosave within 5 s"
        api.pump(0.05)
    # Save: written by the saver thread; proven by removing the file first.
    params_path.unlink()
    assert api.command_long(STORAGE, 1).result == ACCEPTED
    deadline = time.monotonic() + 5.0
    while stored(sitl.data_dir) != {"MIS_TAKEOFF_ALT": 7.5}:
        assert time.monotonic() < deadline, "PREFLIGHT_STORAGE save writes the file within 5 s"
        api.pump(0.05)

    # Load: what the file says (written by hand here), on top of the defaults.
    params_path.write_bytes(param_file({"MIS_TAKEOFF_ALT": ("f32", 9.0), "MPC_XY_CRUISE": ("f32", 6.0)}))
    assert api.command_long(STORAGE, 0).result == ACCEPTED  # load
    assert api.param_value("MIS_TAKEOFF_ALT") == 9.0
    assert api.param_value("MPC_XY_CRUISE") == 6.0

    # Hostile or unknown actions: DENIED, nothing changes.
    for p1 in (math.nan, math.inf, 3.0, -1.0, 1e9):
        ack = api.command_long(STORAGE, p1)
        assert ack.result == mav.MAV_RESULT_DENIED, (p1, ack)
    assert api.param_value("MIS_TAKEOFF_ALT") == 9.0

    # Reset: every parameter back to its default, and the file says so.
    assert api.command_long(STORAGE, 2).result == ACCEPTED
    assert api.param_value("MIS_TAKEOFF_ALT") == 2.5
    assert api.param_value("MPC_XY_CRUISE") == 5.0
    assert api.param_value("MAV_SYS_ID") == 1, "the instance's system id stays"
    deadline = time.monotonic() + 5.0
    while stored(sitl.data_dir) != {}:
        assert time.monotonic() < deadline, "the reset is saved within 5 s"
        api.pump(0.05)
    assert any("reset" in t for t in api.statustexts), api.statustexts

    # A corrupt file: load FAILS, the file is set aside, values unchanged.
    api.param_set("MPC_XY_CRUISE", 7.0)
    api.pump(0.3)
    params_path.write_bytes(b"\x00garbage\xff")
    assert api.command_long(STORAGE, 0).result == mav.MAV_RESULT_FAILED
    assert api.param_value("MPC_XY_CRUISE") == 7.0
    assert list(params_path.parent.glob("params.corrupt-*")), "set aside"

    # Armed: TEMPORARILY_REJECTED for every action, as PX4.
    api.wait_position_valid()
    assert api.arm().result == ACCEPTED
    api.wait_armed(True)
    for p1 in (0, 1, 2):
        assert api.command_long(STORAGE, p1).result == mav.MAV_RESULT_TEMPORARILY_REJECTED
    assert api.disarm().result == ACCEPTED


@pytest.mark.parametrize("content", [b"\x16\x00\x00\x00 PX4 bson", b"octolink-params 1\nMIS_TAKEOFF_ALT f32 9\ncrc16 0000\n", b""])
def test_corrupt_or_foreign_file_at_start_is_set_aside(sitl_factory, client_factory, tmp_path, content):
    data = tmp_path / "data"
    (data / "0").mkdir(parents=True)
    (data / "0" / "params").write_bytes(content)
    sitl = sitl_factory("--data-dir", data, speed_factor=4.0)
    api = client_factory(sitl.api_pymavlink, name="api")
    api.wait_heartbeat()
    assert api.param_value("MIS_TAKEOFF_ALT") == 2.5, "never used"
    assert "corrupt or foreign" in sitl.log_text()
    aside = list((data / "0").glob("params.corrupt-*"))
    assert len(aside) == 1 and aside[0].read_bytes() == content
    assert not (data / "0" / "params").exists() or stored(data) == {}


@pytest.mark.timeout(90)
def test_kill_9_while_setting_parameters_leaves_old_or_new(sitl_factory, client_factory, tmp_path):
    """10 rounds (bounded): PARAM_SETs alternate MIS_TAKEOFF_ALT between two values every few ms;
    SIGKILL at a random moment; `octolink params` then shows one of the two (or, before any save,
    nothing), and no file was ever set aside."""
    data = tmp_path / "data"
    rng = random.Random(15)
    values = (5.0, 6.0)
    seen = set()
    t_start = time.monotonic()
    for k in range(10):
        sitl = sitl_factory("--data-dir", data, name=f"round{k}")
        api = client_factory(sitl.api_pymavlink, name=f"round{k}")
        api.wait_heartbeat()
        deadline = time.monotonic() + rng.uniform(0.2, 0.5)
        i = 0
        while time.monotonic() < deadline:
            api.mav.param_set_send(1, 1, b"MIS_TAKEOFF_ALT", values[i % 2], mav.MAV_PARAM_TYPE_REAL32)
            i += 1
            api.pump(0.003)
        os.killpg(sitl.proc.pid, signal.SIGKILL)
        sitl.proc.wait(timeout=5)
        sitl._stopped = True
        got = stored(data)
        assert got in ({}, {"MIS_TAKEOFF_ALT": 5.0}, {"MIS_TAKEOFF_ALT": 6.0}), f"round {k}: {got}"
        seen.add(got.get("MIS_TAKEOFF_ALT"))
        assert not list((data / "0").glob("params.corrupt-*")), f"round {k}: a corrupt file"
        assert time.monotonic() - t_start < 80, "bound"
    assert seen & set(values), f"no save finished in 10 rounds: {seen}"
