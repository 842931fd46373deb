"""Hostile MAVLink FTP over real UDP (pymavlink, raw FILE_TRANSFER_PROTOCOL payloads): path
traversal (`..`, absolute paths, a symlink leading out), writes past the 64 MiB disk quota,
malformed payloads (size field over 239, unknown opcodes, sessions never opened). Each gets the
spec's NAK code, and the files on disk (inside the data directory and beside it) do not change:
the test compares a full listing (names, types, sizes, mtimes, contents) before and after (all
but the tlog, which records the traffic itself)."""

import hashlib
import os
import random
import struct

import pytest

from conftest import mav

MAX_DATA = 239
QUOTA = 64 * 1024 * 1024

# Opcodes and NAK codes of the MAVLink FTP spec.
OP_TERMINATE, OP_RESET, OP_LIST, OP_OPEN_RO, OP_READ, OP_CREATE, OP_WRITE = 1, 2, 3, 4, 5, 6, 7
OP_REMOVE_FILE, OP_MKDIR, OP_RMDIR, OP_OPEN_WO, OP_TRUNCATE, OP_RENAME, OP_CRC, OP_BURST = range(8, 16)
ACK, NAK = 128, 129
FAIL_ERRNO, INVALID_DATA_SIZE, INVALID_SESSION, EOF_, UNKNOWN_COMMAND = 2, 3, 4, 6, 7
FILE_PROTECTED, FILE_NOT_FOUND = 9, 10
EBADF, EACCES, ENOSPC = 9, 13, 28


def snapshot(top):
    """Every entry under `top`: relative path -> (kind, size, mtime_ns, sha256 of a file). The
    tlog (`<data dir>/<i>/tlog/`), which records every frame of this very traffic, is left out."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(top, followlinks=False):
        if os.path.basename(dirpath) == "tlog":
            continue
        for name in dirnames + filenames:
            p = os.path.join(dirpath, name)
            st = os.lstat(p)
            if os.path.islink(p):
                kind, digest = "link", os.readlink(p)
            elif os.path.isdir(p):
                kind, digest = "dir", None
            else:
                kind = "file"
                with open(p, "rb") as f:
                    digest = hashlib.sha256(f.read()).hexdigest()
            out[os.path.relpath(p, top)] = (kind, st.st_size if kind == "file" else 0, st.st_mtime_ns, digest)
    return out


class Ftp:
    """Raw FTP requests over a pymavlink client; each waits for the reply with seq + 1."""

    def __init__(self, client):
        self.c = client
        self.seq = random.randrange(1000, 30000)

    def request(self, opcode, data=b"", offset=0, session=0, size=None, timeout=3.0):
        self.seq = (self.seq + 7) & 0xFFFF
        n = len(data) if size is None else size
        head = struct.pack("<HBBBBBBI", self.seq, session, opcode, n, 0, 0, 0, offset)
        payload = head + data[:MAX_DATA].ljust(MAX_DATA, b"\0")
        assert len(payload) == 251
        self.c.mav.file_transfer_protocol_send(0, self.c.target_system or 1, 1, list(payload))
        want = (self.seq + 1) & 0xFFFF
        m = self.c.recv(
            "FILE_TRANSFER_PROTOCOL",
            timeout,
            cond=lambda m: struct.unpack_from("<H", bytes(m.payload))[0] == want,
            what=f"FTP reply to opcode {opcode}",
        )
        raw = bytes(m.payload)
        seq, sess, op, size_, req_op, burst, _pad, off = struct.unpack_from("<HBBBBBBI", raw)
        assert req_op == opcode, (req_op, opcode)
        return op, raw[12 : 12 + size_]

    def nak(self, opcode, data=b"", **kw):
        op, d = self.request(opcode, data, **kw)
        assert op == NAK, f"opcode {opcode} {data!r}: expected a NAK, got ACK {d!r}"
        return tuple(d)

    def ack(self, opcode, data=b"", **kw):
        op, d = self.request(opcode, data, **kw)
        assert op == ACK, f"opcode {opcode} {data!r}: expected an ACK, got NAK {tuple(d)}"
        return d


@pytest.fixture
def rig(sitl_factory, client_factory, tmp_path):
    data = tmp_path / "data"
    root = data / "0"
    outside = tmp_path / "outside"
    (root / "log").mkdir(parents=True)
    outside.mkdir()
    (outside / "secret").write_bytes(b"do not touch")
    (root / "log" / "a.ulg").write_bytes(b"ULog" + bytes(range(200)))
    os.symlink(outside, root / "out")
    os.symlink(outside / "secret", root / "secret-link")
    s = sitl_factory("--data-dir", str(data))
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    return Ftp(c), tmp_path, s


def test_path_traversal_gets_eacces_and_touches_nothing(rig):
    ftp, top, _ = rig
    before = snapshot(top)
    denied = (FAIL_ERRNO, EACCES)
    for path in [b"../outside/secret", b"/../outside/secret", b"log/../../outside/secret", b"/out/secret", b"secret-link"]:
        assert ftp.nak(OP_OPEN_RO, path + b"\0") == denied, path
        assert ftp.nak(OP_CRC, path + b"\0") == denied, path
    assert ftp.nak(OP_CREATE, b"../outside/new\0") == denied
    assert ftp.nak(OP_OPEN_WO, b"/out/secret\0") == denied
    assert ftp.nak(OP_TRUNCATE, b"/out/secret\0", offset=0) == denied
    assert ftp.nak(OP_REMOVE_FILE, b"/out/secret\0") == denied
    assert ftp.nak(OP_MKDIR, b"/out/newdir\0") == denied
    assert ftp.nak(OP_LIST, b"/out\0") == denied
    assert ftp.nak(OP_LIST, b"/..\0") == denied
    assert ftp.nak(OP_RENAME, b"/out/secret\0/stolen\0") == denied
    assert ftp.nak(OP_RENAME, b"/log/a.ulg\0/../outside/a.ulg\0") == denied
    assert ftp.nak(OP_RMDIR, b"/\0") == denied
    # Absolute paths are relative to the root, as PX4 prefixes its root: this is <root>/etc/passwd.
    assert ftp.nak(OP_OPEN_RO, b"/etc/passwd\0") == (FILE_NOT_FOUND,)
    assert ftp.nak(OP_OPEN_RO, os.fsencode(top / "outside" / "secret") + b"\0") == (FILE_NOT_FOUND,)
    # The recorders' directories are read-only to FTP (docs/ftp.md).
    assert ftp.nak(OP_CREATE, b"/log/evil.ulg\0") == (FILE_PROTECTED,)
    assert ftp.nak(OP_TRUNCATE, b"/log/a.ulg\0", offset=0) == (FILE_PROTECTED,)
    assert ftp.nak(OP_RMDIR, b"/log\0") == (FILE_PROTECTED,)
    assert snapshot(top) == before
    # The jail still lets honest paths through.
    assert ftp.ack(OP_OPEN_RO, b"/log/a.ulg\0") == struct.pack("<I", 204)
    ftp.ack(OP_TERMINATE)


def test_writes_past_the_quota_get_enospc_and_change_nothing(rig):
    ftp, top, _ = rig
    ftp.ack(OP_CREATE, b"/big.bin\0")
    ftp.ack(OP_WRITE, b"x" * 100, offset=0)
    before = snapshot(top)
    nospace = (FAIL_ERRNO, ENOSPC)
    assert ftp.nak(OP_WRITE, b"y" * MAX_DATA, offset=QUOTA - 100) == nospace
    assert ftp.nak(OP_WRITE, b"y", offset=0xFFFF_FFFF) == nospace
    ftp.ack(OP_TERMINATE)
    assert ftp.nak(OP_TRUNCATE, b"/big.bin\0", offset=QUOTA + 1) == nospace
    assert snapshot(top) == before
    assert (top / "data" / "0" / "big.bin").read_bytes() == b"x" * 100


def test_malformed_payloads_get_their_codes_and_change_nothing(rig):
    ftp, top, sitl = rig
    before = snapshot(top)
    # A size field over 239 (the data field's length) is InvalidDataSize, whatever the opcode.
    for size in (240, 255):
        assert ftp.nak(OP_CREATE, b"/new.bin\0", size=size) == (INVALID_DATA_SIZE,)
        assert ftp.nak(OP_MKDIR, b"/newdir\0", size=size) == (INVALID_DATA_SIZE,)
    for opcode in (16, 99, 127, ACK, NAK, 255):
        assert ftp.nak(opcode, b"/x\0") == (UNKNOWN_COMMAND,), opcode
    # Sessions never opened.
    for opcode in (OP_READ, OP_WRITE, OP_BURST, OP_TERMINATE):
        assert ftp.nak(opcode, b"abc") == (INVALID_SESSION,), opcode
    ftp.ack(OP_OPEN_RO, b"/log/a.ulg\0")
    for session in (1, 7, 255):
        assert ftp.nak(OP_READ, session=session) == (INVALID_SESSION,)
        assert ftp.nak(OP_WRITE, b"zz", session=session) == (INVALID_SESSION,)
    assert ftp.nak(OP_WRITE, b"zz") == (FAIL_ERRNO, EBADF), "a read session does not write"
    assert ftp.nak(OP_READ, offset=204) == (EOF_,)
    ftp.ack(OP_TERMINATE)
    assert ftp.nak(OP_TERMINATE) == (INVALID_SESSION,)
    assert snapshot(top) == before
    # Random payloads: answered or ignored, never a crash, never a file outside the root.
    outside = snapshot(top / "outside")
    rng = random.Random(15)
    for _ in range(300):
        raw = bytes(rng.randrange(256) for _ in range(251))
        ftp.c.mav.file_transfer_protocol_send(0, 1, 1, list(raw))
    ftp.c.pump(1.0)
    assert sitl.alive()
    ftp.ack(OP_RESET)
    assert ftp.ack(OP_LIST, b"/log\0").startswith(b"Fa.ulg\t204\0")
    assert snapshot(top / "outside") == outside
