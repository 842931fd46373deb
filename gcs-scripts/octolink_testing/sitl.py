"""Start an ``octolink sitl`` process on ephemeral ports and stop it again, without pytest.

The pytest fixtures (:mod:`octolink_testing.plugin`) are a thin layer over this module; a script
can use it directly::

    from octolink_testing.sitl import OctolinkSitl
    with OctolinkSitl.start(workdir="/tmp/run1", speed_factor=20) as sitl:
        print(sitl.mavsdk_url, sitl.pymavlink_url, sitl.sysids)

How it is race-free: the SITL binds port 0 on both links (``--gcs-port 0 --api-port 0``), so the
kernel picks the ports and nothing probes for a "free" one; the SITL writes the ports it got into
``--ready-file`` (atomically) once the vehicles accept commands; a client sends first to the bound
port (``udpout``), and the vehicle answers whoever sends to it. Two suites at once share nothing:
not a port, not a data directory (each launch gets ``workdir/data``).

Every wait here has a timeout, in wall-clock seconds (``*_timeout_s``).
"""

from __future__ import annotations

import atexit
import json
import math
import os
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

#: Wall-clock seconds to wait for the ready file after the process started.
DEFAULT_READY_TIMEOUT_S = 30.0
#: Wall-clock seconds between SIGTERM and SIGKILL at stop.
DEFAULT_STOP_TIMEOUT_S = 10.0
#: Wall-clock seconds to wait for the PARAM_VALUE confirming one PARAM_SET (one retry each).
DEFAULT_PARAM_TIMEOUT_S = 3.0

#: Environment variable that, when set, overrides the speed factor of every launch.
SPEED_FACTOR_ENV = "OCTOLINK_SPEED_FACTOR"

# Called with every OctolinkSitl right after it started (the pytest plugin uses it to know which
# processes ran during which test). Not part of the public API.
_on_start: list[Callable[["OctolinkSitl"], None]] = []
# Processes started by this Python process and not stopped yet (stopped at interpreter exit).
_live: list["OctolinkSitl"] = []


class OctolinkError(RuntimeError):
    """Base of the errors below."""


class BinaryNotFound(OctolinkError):
    """No ``octolink`` binary: not given, not in ``OCTOLINK_BIN``, not on ``PATH``."""


class StartError(OctolinkError):
    """The process exited, or wrote no ready file within the timeout (the log tail is in the text)."""


class ParamSetError(OctolinkError):
    """A parameter was not confirmed by a PARAM_VALUE with the requested value."""


def find_binary(explicit: str | os.PathLike | None = None) -> str:
    """The octolink binary: `explicit`, else ``$OCTOLINK_BIN``, else ``octolink`` on ``PATH``."""
    for cand, origin in ((explicit, "given"), (os.environ.get("OCTOLINK_BIN"), "OCTOLINK_BIN")):
        if cand:
            p = Path(cand)
            if p.is_file() and os.access(p, os.X_OK):
                return str(p)
            raise BinaryNotFound(f"octolink binary {origin} as {cand} is not an executable file")
    found = shutil.which("octolink")
    if found:
        return found
    raise BinaryNotFound(
        "no octolink binary: pass --octolink-bin, set OCTOLINK_BIN, or put octolink on PATH "
        "(cargo build --release -p sitl --bin octolink)"
    )


@dataclass(frozen=True)
class Vehicle:
    """One vehicle of a running SITL, from the ready file. Ports are UDP ports on 127.0.0.1 the
    vehicle has bound; a client sends to them first (udpout) and the vehicle answers it."""

    instance: int
    sysid: int
    gcs_port: int
    api_port: int
    data_dir: Path
    ulog_dir: Path | None
    tlog_path: Path | None
    raw: Mapping = field(default_factory=dict, compare=False, repr=False)

    @property
    def mavsdk_url(self) -> str:
        """MAVSDK ``add_any_connection`` string for the API (offboard) link."""
        return f"udpout://127.0.0.1:{self.api_port}"

    @property
    def pymavlink_url(self) -> str:
        """pymavlink ``mavlink_connection`` string for the API link."""
        return f"udpout:127.0.0.1:{self.api_port}"

    @property
    def gcs_mavsdk_url(self) -> str:
        return f"udpout://127.0.0.1:{self.gcs_port}"

    @property
    def gcs_pymavlink_url(self) -> str:
        """pymavlink string for the GCS link (where QGroundControl would be)."""
        return f"udpout:127.0.0.1:{self.gcs_port}"

    def ulogs(self) -> list[Path]:
        """The ULog files written so far, oldest first."""
        if self.ulog_dir is None or not self.ulog_dir.is_dir():
            return []
        return sorted(self.ulog_dir.glob("*.ulg"))

    def tlogs(self) -> list[Path]:
        """The tlog files written so far (the ready file names the current one)."""
        d = self.tlog_path.parent if self.tlog_path else self.data_dir / "tlog"
        return sorted(d.glob("*.tlog")) if d.is_dir() else []


def _vehicle_from_json(v: Mapping) -> Vehicle:
    def opt_path(key):
        x = v.get(key)
        return Path(x) if x else None

    return Vehicle(
        instance=int(v["instance"]),
        sysid=int(v["sysid"]),
        gcs_port=int(v["gcs_port"]),
        api_port=int(v["api_port"]),
        data_dir=Path(v["data_dir"]),
        ulog_dir=opt_path("ulog_dir"),
        tlog_path=opt_path("tlog_path"),
        raw=dict(v),
    )


def _without_flag(args: list[str], flag: str) -> list[str]:
    out, skip = [], False
    for a in args:
        if skip:
            skip = False
        elif a == flag:
            skip = True
        elif not a.startswith(flag + "="):
            out.append(a)
    return out


def _has_flag(args: Sequence[str], flag: str) -> bool:
    return any(a == flag or a.startswith(flag + "=") for a in args)


class OctolinkSitl:
    """A running ``octolink sitl`` process. Make one with :meth:`start`; stop it with :meth:`stop`
    (or use it as a context manager). Vehicle 0's connection strings are shortcuts here."""

    def __init__(self, args: list[str], workdir: Path, name: str):
        self.args = args
        self.workdir = workdir
        self.name = name
        self.ready_file = workdir / "ready.json"
        self.log_path = workdir / "octolink.log"  # stdout and stderr of the process
        self.proc: subprocess.Popen | None = None
        self.ready: dict = {}
        self.vehicles: list[Vehicle] = []
        self.exit_before_stop: int | None = None  # exit code if it ended before stop() was called
        self.returncode: int | None = None
        self.stopped = False
        self.killed = False  # SIGTERM did not end it within the timeout

    # --- starting ----------------------------------------------------------------------------

    @classmethod
    def start(
        cls,
        workdir: str | os.PathLike,
        *,
        airframe: str | None = None,
        vehicles: int | None = None,
        speed_factor: float | None = None,
        params: Mapping[str, float] | None = None,
        extra_args: Iterable = (),
        binary: str | os.PathLike | None = None,
        name: str = "sitl",
        ready_timeout_s: float = DEFAULT_READY_TIMEOUT_S,
        param_timeout_s: float = DEFAULT_PARAM_TIMEOUT_S,
        env: Mapping[str, str] | None = None,
    ) -> "OctolinkSitl":
        """Start the binary in `workdir` (created; must not be shared with another launch) and
        return once its ready file is there and `params` (name -> value, every vehicle) are
        confirmed. ``--gcs-port 0 --api-port 0 --data-dir workdir/data --ready-file
        workdir/ready.json`` are added unless `extra_args` gives those flags itself (the port
        flags never beside ``--swarm``, whose one endpoint serves every vehicle).
        Raises :class:`StartError` (process gone or no ready file within `ready_timeout_s`,
        wall-clock) or :class:`ParamSetError`; the process is stopped before either is raised."""
        workdir = Path(workdir)
        workdir.mkdir(parents=True, exist_ok=True)
        extra = [str(a) for a in extra_args]
        override = os.environ.get(SPEED_FACTOR_ENV)
        if override:  # every launch at this speed factor (flake hunting, as PX4_SIM_SPEED_FACTOR)
            speed_factor = float(override)
            extra = _without_flag(extra, "--speed-factor")
        args = [find_binary(binary), "sitl"]
        ours = [
            ("--airframe", airframe),
            ("--vehicles", vehicles),
            ("--speed-factor", speed_factor),
            ("--gcs-port", 0),
            ("--api-port", 0),
            ("--data-dir", workdir / "data"),
            ("--ready-file", workdir / "ready.json"),
        ]
        swarm = _has_flag(extra, "--swarm")  # one endpoint for every vehicle: no per-link ports
        for flag, value in ours:
            if swarm and flag in ("--gcs-port", "--api-port"):
                continue
            if value is not None and not _has_flag(extra, flag):
                args += [flag, str(value)]
        args += extra
        s = cls(args, workdir, name)
        if _has_flag(extra, "--ready-file"):
            i = next(k for k, a in enumerate(extra) if a.startswith("--ready-file"))
            s.ready_file = Path(extra[i + 1] if extra[i] == "--ready-file" else extra[i].split("=", 1)[1])
        s._spawn(env)
        try:
            s._wait_ready(ready_timeout_s)
            if params:
                set_params(s, params, timeout_s=param_timeout_s)
        except BaseException:
            s.stop()
            raise
        return s

    def _spawn(self, env: Mapping[str, str] | None) -> None:
        try:
            self.ready_file.unlink()
        except FileNotFoundError:
            pass
        with open(self.log_path, "wb") as log:
            log.write(("$ " + " ".join(self.args) + "\n").encode())
            log.flush()
            self.proc = subprocess.Popen(
                self.args,
                stdout=log,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                env=dict(os.environ if env is None else env, RUST_BACKTRACE="1"),
                start_new_session=True,  # its own process group: SIGKILL reaches any child too
            )
        _live.append(self)
        for cb in list(_on_start):
            cb(self)

    def _wait_ready(self, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while True:
            code = self.proc.poll()
            if code is not None:
                self.exit_before_stop = code
                raise StartError(
                    f"octolink sitl exited with code {code} before writing {self.ready_file}:\n"
                    f"{self.log_tail(4000)}"
                )
            try:
                self.ready = json.loads(self.ready_file.read_text())
                break
            except (FileNotFoundError, json.JSONDecodeError):
                pass  # written atomically, so a parse error means "not ours yet": retry
            if time.monotonic() > deadline:
                raise StartError(
                    f"no ready file {self.ready_file} within {timeout_s:.0f} s (wall clock) of the "
                    f"start; process still running, log tail:\n{self.log_tail(4000)}"
                )
            time.sleep(0.02)
        self.vehicles = [_vehicle_from_json(v) for v in self.ready.get("vehicles", [])]
        if not self.vehicles:
            raise StartError(f"ready file {self.ready_file} lists no vehicles: {self.ready}")

    # --- what a client needs -------------------------------------------------------------------

    @property
    def pid(self) -> int:
        return self.proc.pid

    @property
    def vehicle(self) -> Vehicle:
        """Vehicle 0."""
        return self.vehicles[0]

    @property
    def sysids(self) -> list[int]:
        return [v.sysid for v in self.vehicles]

    @property
    def sysid(self) -> int:
        return self.vehicle.sysid

    @property
    def mavsdk_url(self) -> str:
        """Vehicle 0's API link for MAVSDK, e.g. ``udpout://127.0.0.1:41234``."""
        return self.vehicle.mavsdk_url

    @property
    def pymavlink_url(self) -> str:
        """Vehicle 0's API link for pymavlink, e.g. ``udpout:127.0.0.1:41234``."""
        return self.vehicle.pymavlink_url

    @property
    def gcs_pymavlink_url(self) -> str:
        return self.vehicle.gcs_pymavlink_url

    @property
    def data_dir(self) -> Path:
        """Vehicle 0's data directory (parameters, ``log/`` ULogs, ``tlog/``)."""
        return self.vehicle.data_dir

    @property
    def tlog_path(self) -> Path | None:
        return self.vehicle.tlog_path

    @property
    def ulog_dir(self) -> Path | None:
        return self.vehicle.ulog_dir

    @property
    def swarm(self):
        return self.ready.get("swarm")

    # --- state -------------------------------------------------------------------------------

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def log_text(self) -> str:
        try:
            return self.log_path.read_text(errors="replace")
        except OSError:
            return ""

    def log_tail(self, n_chars: int = 20000) -> str:
        t = self.log_text()
        return t if len(t) <= n_chars else "...\n" + t[-n_chars:]

    def problems(self) -> list[str]:
        """Why this run looks broken: it exited by itself with an error, was SIGKILLed, panicked."""
        out = []
        if self.exit_before_stop not in (None, 0):
            out.append(f"[{self.name}] exited by itself with code {self.exit_before_stop}")
        if self.killed:
            out.append(f"[{self.name}] ignored SIGTERM and was killed")
        if "panicked" in self.log_text():
            out.append(f"[{self.name}] panicked")
        return out

    def describe(self) -> str:
        """What a failing test's report shows: pid, command, data dir, ULogs, tlogs."""
        lines = [f"pid {self.pid}, {'running' if self.alive() else f'exit code {self.proc.returncode}'}",
                 "$ " + " ".join(self.args), f"log (stdout+stderr): {self.log_path}"]
        for v in self.vehicles:
            lines.append(f"vehicle sysid {v.sysid} (instance {v.instance}): data dir {v.data_dir}")
            lines.append(f"  ULog: {', '.join(map(str, v.ulogs())) or f'none yet in {v.ulog_dir}'}")
            lines.append(f"  tlog: {v.tlog_path or 'off (--no-tlog)'}")
        return "\n".join(lines)

    # --- stopping ----------------------------------------------------------------------------

    def stop(self, timeout_s: float = DEFAULT_STOP_TIMEOUT_S) -> int | None:
        """SIGTERM (the SITL closes its ULogs, saves parameters, flushes tlogs), then SIGKILL of
        its process group if it is still running after `timeout_s` (wall clock). Returns the exit
        code. Idempotent."""
        if self.proc is None or self.stopped:
            return self.returncode
        self.stopped = True
        code = self.proc.poll()
        if code is not None:
            self.exit_before_stop = code
        else:
            try:
                self.proc.send_signal(signal.SIGTERM)
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.killed = True
                try:
                    os.killpg(self.proc.pid, signal.SIGKILL)
                except OSError:
                    pass
                self.proc.wait(timeout=timeout_s)
        self.returncode = self.proc.returncode
        if self in _live:
            _live.remove(self)
        return self.returncode

    def __enter__(self) -> "OctolinkSitl":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def _kill_leftovers() -> None:
    for s in list(_live):
        if s.proc is not None and s.proc.poll() is None:
            try:
                os.killpg(s.proc.pid, signal.SIGKILL)
            except OSError:
                pass


atexit.register(_kill_leftovers)


# ------------------------------------------------------------------------------------------------
# Parameters over MAVLink (pymavlink), confirmed by PARAM_VALUE
# ------------------------------------------------------------------------------------------------

_INT_TYPES = {1, 2, 3, 4, 5, 6}  # MAV_PARAM_TYPE_UINT8..INT32: the value travels bytewise


def set_params(sitl: OctolinkSitl, params: Mapping[str, float], sysids: Iterable[int] | None = None,
               timeout_s: float = DEFAULT_PARAM_TIMEOUT_S) -> None:
    """Set `params` on every vehicle (or those in `sysids`) over the vehicle's GCS link with
    pymavlink: PARAM_REQUEST_READ for the type, PARAM_SET, and a PARAM_VALUE echo that must carry
    the requested value (PX4 echoes the unchanged value on a refusal). Sends no HEARTBEAT, so the
    vehicle never counts this client as a ground station whose loss would trigger a failsafe.
    Raises :class:`ParamSetError`."""
    from .pymav import mavutil  # pymavlink, imported only when parameters are set

    want = None if sysids is None else set(sysids)
    for v in sitl.vehicles:
        if want is not None and v.sysid not in want:
            continue
        conn = mavutil.mavlink_connection(v.gcs_pymavlink_url, source_system=255, source_component=190,
                                          autoreconnect=False)
        try:
            for name, value in params.items():
                _set_one(conn, v.sysid, name, value, timeout_s)
        finally:
            conn.close()


def _recv_param(conn, sysid: int, name: str, timeout_s: float):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=min(0.1, deadline - time.monotonic()))
        if m is not None and m.get_srcSystem() == sysid and m.param_id == name:
            return m
    return None


def _set_one(conn, sysid: int, name: str, value: float, timeout_s: float) -> None:
    from .pymav import f32, int32_to_param_float, param_float_to_int32

    m = None
    for _ in range(2):  # UDP: one retry of a lost request or echo
        conn.mav.param_request_read_send(sysid, 1, name.encode(), -1)
        m = _recv_param(conn, sysid, name, timeout_s)
        if m is not None:
            break
    if m is None:
        raise ParamSetError(f"sysid {sysid}: no PARAM_VALUE for {name} within {timeout_s} s (unknown parameter?)")
    ptype = m.param_type
    is_int = ptype in _INT_TYPES
    if is_int and float(value) != int(value):
        raise ParamSetError(f"sysid {sysid}: {name} is an integer parameter, {value!r} is not an integer")
    wire = int32_to_param_float(int(value)) if is_int else float(value)
    expect = int(value) if is_int else f32(value)
    got = None
    for _ in range(2):
        conn.mav.param_set_send(sysid, 1, name.encode(), wire, ptype)
        echo = _recv_param(conn, sysid, name, timeout_s)
        # A late answer to the read may come first: give the echo of the set 0.5 s more.
        t_end = time.monotonic() + 0.5
        while echo is not None:
            got = param_float_to_int32(echo.param_value) if is_int else echo.param_value
            if got == expect or (not is_int and math.isnan(got) and math.isnan(expect)):
                return
            echo = _recv_param(conn, sysid, name, max(0.0, t_end - time.monotonic()))
        if got is not None:
            break
    if got is None:
        raise ParamSetError(f"sysid {sysid}: no PARAM_VALUE echo of PARAM_SET {name}={value} within {timeout_s} s")
    raise ParamSetError(f"sysid {sysid}: PARAM_SET {name}={value} refused (the vehicle kept {got})")
