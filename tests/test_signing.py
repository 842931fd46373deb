"""MAVLink 2 signing (docs/security-signing.md): with a key (``--signing-key FILE`` or one installed
by SETUP_SIGNING) the vehicle signs what it sends and drops every inbound frame that is unsigned
(except PX4's RADIO_STATUS / ADSB_VEHICLE / COLLISION), wrongly signed or replayed; a client
holding the key (pymavlink ``setup_signing``) flies as usual.

The drop counts are read from the SITL's ``--stats`` line
``signing: dropped U unsigned, B bad signature, R replayed | ...``.
"""

from __future__ import annotations

import re
import socket
import time

import pytest
from conftest import MavTimeout, ack_str, mav, mavutil

ACCEPTED = mav.MAV_RESULT_ACCEPTED

KEY = bytes(range(1, 33))
WRONG_KEY = bytes(range(101, 133))
STATS_RE = re.compile(r"signing: dropped (\d+) unsigned, (\d+) bad signature, (\d+) replayed")


def key_file(tmp_path, key: bytes = KEY, hex_text: bool = True):
    p = tmp_path / "signing.key"
    if hex_text:
        p.write_text(key.hex() + "\n")
    else:
        p.write_bytes(key)
    return p


def signed_sitl(sitl_factory, tmp_path, *extra, **kw):
    return sitl_factory(
        "--signing-key", key_file(tmp_path), "--data-dir", tmp_path / "data", *extra, **kw
    )


def keyed_client(client_factory, url: str, key: bytes = KEY, name: str = "keyed"):
    c = client_factory(url, name=name)
    c.conn.setup_signing(key, sign_outgoing=True)
    return c


def encoder(key: bytes | None, link_id: int = 9):
    """A pymavlink packer (no socket) for crafted frames; signs with `key` if given."""
    m = mavutil.mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    if key is not None:
        m.signing.secret_key = key
        m.signing.sign_outgoing = True
        m.signing.link_id = link_id
        m.signing.timestamp = int((time.time() - 1420070400) * 100_000)
    return m


def arm_frame(m) -> bytes:
    return m.command_long_encode(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 21196, 0, 0, 0, 0, 0).pack(m)


def signing_counts(sitl, timeout: float, pred) -> tuple[int, int, int]:
    """The latest --stats signing counters once pred(counts) holds (waits for report lines)."""
    deadline = time.monotonic() + timeout
    last = None
    while time.monotonic() < deadline:
        found = STATS_RE.findall(sitl.log_text())
        if found:
            last = tuple(int(x) for x in found[-1])
            if pred(last):
                return last
        time.sleep(0.25)
    raise MavTimeout(f"signing counters never satisfied the check; last {last}")


def send_batched(port: int, frames: list[bytes], per_datagram: int = 20) -> None:
    """Send `frames` to 127.0.0.1:port, `per_datagram` frames per datagram, paced so that the
    socket buffers never overflow (every frame must reach the SITL for the counts to match)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        for i in range(0, len(frames), per_datagram):
            s.sendto(b"".join(frames[i : i + per_datagram]), ("127.0.0.1", port))
            time.sleep(0.0005)
    finally:
        s.close()


@pytest.mark.timeout(120)
def test_keyed_pymavlink_arms_takes_off_and_lands(sitl_factory, client_factory, tmp_path):
    sitl = signed_sitl(sitl_factory, tmp_path)
    api = keyed_client(client_factory, sitl.api_pymavlink)
    hb = api.wait_heartbeat()
    # What the vehicle sent was signed (pymavlink verified it with the key).
    assert hb.get_signed(), "vehicle HEARTBEAT not signed"
    api.wait_position_valid()
    ack = api.arm()
    assert ack.result == ACCEPTED, f"{ack_str(ack)} {api.statustexts[-3:]}"
    api.wait_armed(True, timeout=3.0)
    ack = api.takeoff()
    assert ack.result == ACCEPTED, ack_str(ack)
    api.wait_until(lambda: abs(api.relative_alt_m() - 2.5) <= 0.2, timeout=25.0, what="takeoff altitude")
    api.wait_mode("LOITER", timeout=5.0)
    ack = api.land()
    assert ack.result == ACCEPTED, ack_str(ack)
    api.wait_until(
        lambda: api.landed_state() == mav.MAV_LANDED_STATE_ON_GROUND, timeout=30.0, what="landed"
    )
    assert "MAVLink 2 signing: on" in sitl.log_text()


@pytest.mark.timeout(90)
def test_unsigned_and_wrong_key_clients_are_ignored(sitl_factory, client_factory, tmp_path):
    # An unsigned client still hears the (signed) telemetry: pymavlink without a key ignores
    # signatures. Its ARM gets no ACK and the vehicle stays disarmed. It listens (bound first on an
    # ephemeral port, given as the API link's remote): the vehicle never adopts an unsigned peer.
    stranger = client_factory("udpin:127.0.0.1:0", name="unsigned")
    sitl = signed_sitl(sitl_factory, tmp_path, "--stats", "--api-remote", stranger.local_address(),
                       speed_factor=4.0)
    stranger.wait_heartbeat()
    with pytest.raises(MavTimeout):
        stranger.command_long(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, 21196, timeout=2.0)
    assert not stranger.armed()
    # A client with the wrong key: its signed ARMs reach the vehicle (same port) and are dropped.
    wrong = encoder(WRONG_KEY)
    send_batched(sitl.api_port, [arm_frame(wrong) for _ in range(50)], per_datagram=1)
    stranger.pump(1.0)
    assert not stranger.armed()
    assert not [a for a in stranger.acks if a.command == mav.MAV_CMD_COMPONENT_ARM_DISARM]
    u, b, _ = signing_counts(sitl, 20.0, lambda c: c[0] >= 1 and c[1] >= 50)
    assert b >= 50 and u >= 1
    # The keyed client is heard on the same link.
    api = keyed_client(client_factory, sitl.gcs_pymavlink, name="keyed")
    api.wait_heartbeat()
    ack = api.command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == ACCEPTED, ack_str(ack)
    av = api.recv("AUTOPILOT_VERSION", 3.0)
    assert av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2


@pytest.mark.timeout(120)
def test_flood_of_unsigned_wrong_key_and_replayed_frames_is_dropped(sitl_factory, client_factory, tmp_path):
    n = 10_000
    sitl = signed_sitl(sitl_factory, tmp_path, "--stats", speed_factor=4.0)
    watch = keyed_client(client_factory, sitl.gcs_pymavlink, name="watch")
    watch.wait_heartbeat()
    t0 = time.monotonic()
    unsigned = encoder(None)
    wrong = encoder(WRONG_KEY)
    good = encoder(KEY, link_id=11)
    # One genuine frame, accepted, then replayed n times (same timestamp: not newer).
    hb = good.heartbeat_encode(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(good)
    send_batched(sitl.api_port, [hb], per_datagram=1)
    frames = [arm_frame(unsigned) for _ in range(n)]
    frames += [arm_frame(wrong) for _ in range(n)]
    frames += [hb] * n
    send_batched(sitl.api_port, frames)
    u, b, r = signing_counts(sitl, 40.0, lambda c: c[0] >= n and c[1] >= n and c[2] >= n)
    elapsed = time.monotonic() - t0
    assert (u, b, r) >= (n, n, n)
    assert b == n and r == n, f"bad {b}, replayed {r}: only the crafted frames are signed"
    assert elapsed < 60.0
    watch.pump(1.0)
    assert not watch.armed(), "a dropped ARM armed the vehicle"
    # The vehicle still answers its key holder.
    ack = watch.command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == ACCEPTED, ack_str(ack)


@pytest.mark.timeout(90)
def test_setup_signing_installs_a_key_that_survives_a_restart(sitl_factory, client_factory, tmp_path):
    data = tmp_path / "data"
    # The strangers listen on the API link's remote (bound first): an unsigned peer is never adopted.
    stranger = client_factory("udpin:127.0.0.1:0", name="stranger")
    sitl = sitl_factory("--data-dir", data, "--api-remote", stranger.local_address(), name="first")
    gcs = client_factory(sitl.gcs_pymavlink, name="gcs")
    gcs.wait_heartbeat()
    # Without a key, the first SETUP_SIGNING (unsigned, as MAVProxy's `signing setup` sends it)
    # installs the key; then the sender signs too.
    ts = int((time.time() - 1420070400) * 100_000)
    gcs.mav.setup_signing_send(gcs.target_system, 1, KEY, ts)
    gcs.conn.setup_signing(KEY, sign_outgoing=True)
    gcs.wait_heartbeat()
    ack = gcs.command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == ACCEPTED, ack_str(ack)
    record = data / "0" / "mavlink-signing.bin"
    assert record.exists() and (record.stat().st_mode & 0o777) == 0o600
    # An unsigned stranger can no longer change the key nor command the vehicle.
    stranger.wait_heartbeat()
    stranger.mav.setup_signing_send(stranger.target_system, 1, WRONG_KEY, ts + 10**6)
    with pytest.raises(MavTimeout):
        stranger.command_long(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, 21196, timeout=2.0)
    ack = gcs.command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == ACCEPTED, "the stranger's SETUP_SIGNING replaced the key"
    sitl.stop()
    sitl.proc = None  # stopped on purpose: the fixture's teardown must not call it a crash
    for c in (gcs, stranger):
        c.close()
    # Restart without --signing-key: the stored key is in force.
    stranger2 = client_factory("udpin:127.0.0.1:0", name="stranger2")
    again = sitl_factory("--data-dir", data, "--api-remote", stranger2.local_address(), name="second")
    stranger2.wait_heartbeat()
    with pytest.raises(MavTimeout):
        stranger2.command_long(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, 21196, timeout=2.0)
    keyed = keyed_client(client_factory, again.gcs_pymavlink)
    keyed.wait_heartbeat()
    ack = keyed.command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == ACCEPTED, ack_str(ack)


@pytest.mark.timeout(60)
def test_corrupt_stored_record_is_renamed_aside_and_not_used(sitl_factory, client_factory, tmp_path):
    rec = tmp_path / "data" / "0" / "mavlink-signing.bin"
    rec.parent.mkdir(parents=True)
    rec.write_bytes(b"OCTSIGN1" + KEY + b"\x00" * 10)  # right length, wrong CRC
    sitl = sitl_factory("--data-dir", tmp_path / "data")
    api = client_factory(sitl.api_pymavlink, name="api")
    api.wait_heartbeat()
    # Not used: the vehicle is keyless, so an unsigned command is answered.
    ack = api.command_long(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == ACCEPTED, ack_str(ack)
    assert "is corrupt" in sitl.log_text()
    assert not rec.exists()
    assert len(list(rec.parent.glob("mavlink-signing.bin.corrupt-*"))) == 1


def test_bad_key_file_exits_2(tmp_path):
    import subprocess

    from conftest import OCTOLINK_BIN

    for content in (b"short", b"zz" * 32, b"\x00" * 32, b"ab" * 31):
        p = tmp_path / "k"
        p.write_bytes(content)
        r = subprocess.run(
            [OCTOLINK_BIN, "sitl", "--signing-key", str(p), "--gcs-port", "0", "--api-port", "0"],
            capture_output=True,
            timeout=10,
        )
        assert r.returncode == 2, (content, r.returncode, r.stderr)
        assert b"signing key" in r.stderr
