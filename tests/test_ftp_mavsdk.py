"""MAVSDK 4's `Ftp` plugin against the SITL's MAVLink FTP server over real UDP: list, upload,
download (burst and plain reads), are_files_identical (CRC32), create / remove directory, rename,
remove file. The root is the instance's data directory (`--data-dir D` -> `D/0`); every result is
checked on disk too. The FTP capability bit of AUTOPILOT_VERSION is asserted with pymavlink."""

import os
import threading
import time

import pytest

from conftest import mav

mavsdk = pytest.importorskip("mavsdk")
from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk  # noqa: E402
from mavsdk.plugins.ftp import Ftp, FtpError, FtpResult  # noqa: E402

CAPABILITY_FTP = 32


def wait_async(start, timeout: float, what: str):
    """Run an *_async call; wait for its final (non-NEXT) result, with a timeout."""
    done = threading.Event()
    box = {}

    def cb(result, data, _ud=None):
        if result != FtpResult.NEXT:
            box["result"] = result
            done.set()

    start(cb)
    assert done.wait(timeout), f"{what}: no result within {timeout} s"
    return box["result"]


@pytest.fixture
def ftp_sitl(sitl_factory, tmp_path):
    data = tmp_path / "data"
    s = sitl_factory("--data-dir", str(data))
    return s, data / "0"


@pytest.fixture
def ftp(ftp_sitl):
    s, _root = ftp_sitl
    m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    assert m.add_any_connection(s.api_mavsdk) == ConnectionResult.SUCCESS
    system = m.first_autopilot(15.0)
    assert system is not None, "MAVSDK discovered no autopilot within 15 s"
    f = Ftp(system)
    yield f
    m.destroy()


def test_capability_bit_says_ftp(ftp_sitl, client_factory):
    s, _ = ftp_sitl
    c = client_factory(s.gcs_pymavlink, name="gcs")
    c.wait_heartbeat()
    c.send_command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    v = c.recv("AUTOPILOT_VERSION", 3.0)
    assert v.capabilities & CAPABILITY_FTP, f"capabilities {v.capabilities:#x}"


def test_capability_bit_off_without_a_usable_data_dir(sitl_factory, client_factory, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_bytes(b"x")  # a data dir below a regular file cannot be created
    s = sitl_factory("--data-dir", str(blocker / "data"))
    c = client_factory(s.gcs_pymavlink, name="gcs")
    c.wait_heartbeat()
    c.send_command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    v = c.recv("AUTOPILOT_VERSION", 3.0)
    assert not v.capabilities & CAPABILITY_FTP, f"capabilities {v.capabilities:#x}"


def test_mavsdk_ftp_round_trips(ftp, ftp_sitl, tmp_path):
    _, root = ftp_sitl
    local = tmp_path / "local"
    local.mkdir()
    payload = os.urandom(150_000)
    src = local / "blob.bin"
    src.write_bytes(payload)

    ftp.create_directory("/up")
    assert (root / "up").is_dir()
    with pytest.raises(FtpError) as e:
        ftp.create_directory("/up")
    assert e.value.result == FtpResult.FILE_EXISTS

    t0 = time.monotonic()
    r = wait_async(lambda cb: ftp.upload_async(str(src), "/up", cb), 120, "upload")
    up_s = time.monotonic() - t0
    assert r == FtpResult.SUCCESS, r
    assert (root / "up" / "blob.bin").read_bytes() == payload
    print(f"upload {len(payload)} B in {up_s:.2f} s = {len(payload) / up_s / 1e3:.1f} kB/s")

    assert ftp.are_files_identical(str(src), "/up/blob.bin") is True
    other = local / "other.bin"
    other.write_bytes(payload[:-1] + bytes([payload[-1] ^ 1]))
    assert ftp.are_files_identical(str(other), "/up/blob.bin") is False

    listing = ftp.list_directory("/up")
    names = {(e.name, int(e.entry_type)) for e in listing.entries}
    assert ("blob.bin", 1) in names, [str(e) for e in listing.entries]
    sizes = {e.name: e.size_bytes for e in listing.entries}
    assert sizes["blob.bin"] == len(payload)
    root_names = {e.name for e in ftp.list_directory("/").entries}
    assert "up" in root_names

    for burst in (True, False):
        dl = tmp_path / f"dl-{burst}"
        dl.mkdir()
        t0 = time.monotonic()
        r = wait_async(
            lambda cb: ftp.download_async("/up/blob.bin", str(dl), burst, cb), 120, f"download burst={burst}"
        )
        dt = time.monotonic() - t0
        assert r == FtpResult.SUCCESS, r
        assert (dl / "blob.bin").read_bytes() == payload, f"burst={burst}: bytes differ"
        print(f"download burst={burst} {len(payload)} B in {dt:.2f} s = {len(payload) / dt / 1e3:.1f} kB/s")

    ftp.rename("/up/blob.bin", "/up/renamed.bin")
    assert not (root / "up" / "blob.bin").exists()
    assert (root / "up" / "renamed.bin").read_bytes() == payload
    with pytest.raises(FtpError) as e:
        ftp.remove_directory("/up")  # not empty
    assert (root / "up").is_dir()
    ftp.remove_file("/up/renamed.bin")
    ftp.remove_directory("/up")
    assert not (root / "up").exists()
    with pytest.raises(FtpError) as e:
        ftp.remove_file("/up/renamed.bin")
    assert e.value.result == FtpResult.FILE_DOES_NOT_EXIST
