"""Log download over MAVLink (LOG_REQUEST_LIST / LOG_ENTRY, LOG_REQUEST_DATA / LOG_DATA,
LOG_REQUEST_END, LOG_ERASE) as PX4's log handler: MAVSDK 4's `LogFiles.get_entries` and
`download_log_file` round trip byte for byte over real UDP, and pymavlink checks the edges
(data past the end: one LOG_DATA with count 0, nothing changes on disk; erase removes ULogs only).
The logs are files placed in `<data-dir>/0/log/` (the ULog writer fills it in a flight)."""

import os
import threading
import time

import pytest

from conftest import mav

mavsdk = pytest.importorskip("mavsdk")
from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk  # noqa: E402
from mavsdk.plugins.log_files import LogFiles, LogFilesResult  # noqa: E402


@pytest.fixture
def logs_sitl(sitl_factory, tmp_path):
    data = tmp_path / "data"
    log = data / "0" / "log"
    (log / "2026-12-15").mkdir(parents=True)
    blobs = {
        log / "2026-12-15" / "10_00_00.ulg": os.urandom(70_000),
        log / "2026-12-15" / "10_05_00.ulg": os.urandom(12_345),
    }
    t = time.time() - 3600
    for k, (p, b) in enumerate(blobs.items()):
        p.write_bytes(b)
        os.utime(p, (t + 60 * k, t + 60 * k))  # ids follow modification time
    (log / "notes.txt").write_bytes(b"not a ulog")
    s = sitl_factory("--data-dir", str(data))
    return s, log, list(blobs.values())


def test_mavsdk_get_entries_and_download_round_trip(logs_sitl, tmp_path):
    s, _log, blobs = logs_sitl
    m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        assert m.add_any_connection(s.api_mavsdk) == ConnectionResult.SUCCESS
        system = m.first_autopilot(15.0)
        assert system is not None
        lf = LogFiles(system)
        entries = lf.get_entries()
        assert [e.size_bytes for e in entries] == [len(b) for b in blobs], [str(e) for e in entries]
        assert [e.id for e in entries] == [0, 1]
        for e, blob in zip(entries, blobs):
            path = tmp_path / f"got-{e.id}.ulg"
            done = threading.Event()
            box = {}

            def cb(result, progress, _ud=None):
                if result != LogFilesResult.NEXT:
                    box["r"] = result
                    done.set()

            t0 = time.monotonic()
            lf.download_log_file_async(e, str(path), cb)
            assert done.wait(60), f"download of log {e.id} did not finish in 60 s"
            dt = time.monotonic() - t0
            assert box["r"] == LogFilesResult.SUCCESS, box["r"]
            assert path.read_bytes() == blob, f"log {e.id}: bytes differ"
            print(f"log {e.id}: {len(blob)} B in {dt:.2f} s = {len(blob) / dt / 1e3:.1f} kB/s")
    finally:
        m.destroy()


def listing(top):
    return sorted(
        (os.path.relpath(os.path.join(d, f), top), os.path.getsize(os.path.join(d, f)))
        for d, _, fs in os.walk(top)
        for f in fs
    )


def test_request_data_past_the_end_and_erase(logs_sitl, client_factory):
    s, log, blobs = logs_sitl
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    c.mav.log_request_list_send(1, 1, 0, 0xFFFF)
    seen = {}
    while len(seen) < 2:
        e = c.recv("LOG_ENTRY", 3.0)
        assert (e.num_logs, e.last_log_num) == (2, 1)
        seen[e.id] = e.size
    assert seen == {0: len(blobs[0]), 1: len(blobs[1])}
    before = listing(log)
    # Past the end: one LOG_DATA with count 0 at the requested offset (PX4's end of log).
    for ofs in (len(blobs[1]), len(blobs[1]) + 1, 0xFFFF_FF00):
        c.mav.log_request_data_send(1, 1, 1, ofs, 90)
        d = c.recv("LOG_DATA", 3.0, cond=lambda m: m.ofs == ofs)
        assert (d.id, d.count) == (1, 0)
    # The last bytes: a short LOG_DATA, then nothing more.
    ofs = len(blobs[1]) - 10
    c.mav.log_request_data_send(1, 1, 1, ofs, 1000)
    d = c.recv("LOG_DATA", 3.0, cond=lambda m: m.ofs == ofs)
    assert d.count == 10 and bytes(d.data[:10]) == blobs[1][-10:]
    # An id that does not exist: count 0 too (PX4 stays silent; see docs/log-download.md).
    c.mav.log_request_data_send(1, 1, 9, 0, 90)
    d = c.recv("LOG_DATA", 3.0, cond=lambda m: m.id == 9)
    assert d.count == 0
    c.mav.log_request_end_send(1, 1)
    assert listing(log) == before
    c.mav.log_erase_send(1, 1)
    c.pump(0.5)
    assert listing(log) == [("notes.txt", 10)]
    c.mav.log_request_list_send(1, 1, 0, 0xFFFF)
    e = c.recv("LOG_ENTRY", 3.0)
    assert (e.num_logs, e.size) == (0, 0)


@pytest.mark.timeout(120)
def test_fly_then_download_the_flights_ulog(sitl_factory, client_factory, tmp_path):
    """A real flight writes a ULog (the ULog writer, docs/logging.md); MAVSDK lists it and
    downloads it with LogFiles and with Ftp (burst), both byte-identical to the file on disk."""
    from mavsdk.plugins.ftp import Ftp, FtpResult

    s = sitl_factory(speed_factor=4.0)
    gcs = client_factory(s.gcs_pymavlink, name="gcs")
    gcs.wait_heartbeat()
    gcs.pump(0.6)
    gcs.arm_and_takeoff()
    assert gcs.land().result == mav.MAV_RESULT_ACCEPTED
    gcs.wait_armed(False, timeout=30.0)
    gcs.pump(0.5)
    logs = sorted((s.data_dir / "0" / "log").rglob("*.ulg"))
    assert len(logs) == 1, logs
    on_disk = logs[0].read_bytes()
    assert on_disk[:7] == b"ULog\x01\x12\x35", "a ULog file"
    m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    try:
        assert m.add_any_connection(s.api_mavsdk) == ConnectionResult.SUCCESS
        system = m.first_autopilot(15.0)
        assert system is not None
        lf = LogFiles(system)
        entries = lf.get_entries()
        assert [e.size_bytes for e in entries] == [len(on_disk)]
        done, box = threading.Event(), {}

        def cb(result, _progress, _ud=None):
            if result != LogFilesResult.NEXT:
                box["r"] = result
                done.set()

        t0 = time.monotonic()
        lf.download_log_file_async(entries[0], str(tmp_path / "flight.ulg"), cb)
        assert done.wait(60) and box["r"] == LogFilesResult.SUCCESS, box
        dt = time.monotonic() - t0
        assert (tmp_path / "flight.ulg").read_bytes() == on_disk
        print(f"flight ULog {len(on_disk)} B via LogFiles in {dt:.2f} s = {len(on_disk) / dt / 1e3:.0f} kB/s")

        ftp = Ftp(system)
        rel = "/" + str(logs[0].relative_to(s.data_dir / "0"))
        dl = tmp_path / "ftp"
        dl.mkdir()
        done.clear()
        t0 = time.monotonic()
        ftp.download_async(rel, str(dl), True, lambda r, _p, _u=None: (r != FtpResult.NEXT) and (box.update(f=r) or done.set()))
        assert done.wait(60) and box["f"] == FtpResult.SUCCESS, box
        dt = time.monotonic() - t0
        assert (dl / logs[0].name).read_bytes() == on_disk
        assert ftp.are_files_identical(str(dl / logs[0].name), rel) is True
        print(f"flight ULog {len(on_disk)} B via FTP burst in {dt:.2f} s = {len(on_disk) / dt / 1e3:.0f} kB/s")
    finally:
        m.destroy()
