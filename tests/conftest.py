"""Shared fixtures for the SITL tests: a thin layer over the `octolink-testing` pytest plugin
(gcs-scripts/octolink_testing/plugin.py, docs/testing.md), which starts the real `octolink sitl`
binary on ephemeral ports and talks to it with the real clients (pymavlink here; MAVSDK in
test_mavsdk_*.py).

Every SITL binds port 0 on both links and writes the ports it got to its --ready-file; the
fixtures wait for that file, so parallel suites (pytest-xdist -n 2, two checkouts at once) never
collide and nothing probes for a "free" port. A client sends first to the bound port (pymavlink
``udpout:127.0.0.1:P``, MAVSDK ``udpout://127.0.0.1:P``) and the vehicle answers it.

Fixtures kept for the existing tests: ``sitl_factory(*extra_args, speed_factor=1.0, name=None)``,
``sitl``, ``client_factory(url, **MavClient kwargs)``, ``api``. New tests may use the plugin's
``octolink_sitl(airframe=, vehicles=, speed_factor=, params=, extra_args=)`` directly.

Environment:
    OCTOLINK_BIN   the binary (default here: <repo>/target/release/octolink)

The SITL's stdout/stderr go to a file in the test's tmp_path; the plugin attaches its tail, the
ULog files and the tlog path to the report of a failing test. A SITL that exits on its own (panic,
crash) fails the test at teardown, and so does a "panicked" line in its log.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
OCTOLINK_BIN = os.environ.get("OCTOLINK_BIN", str(REPO / "target" / "release" / "octolink"))
os.environ.setdefault("OCTOLINK_BIN", OCTOLINK_BIN)  # the plugin's default binary too
GCS_SCRIPTS = REPO / "gcs-scripts"

# This checkout's plugin, also when an older octolink-testing is installed; when the installed one
# is loaded already (pytest11 entry point of the same name) this is the same plugin, not a second.
sys.path.insert(0, str(GCS_SCRIPTS))
pytest_plugins = ["octolink_testing.plugin"]
from octolink_testing.pymav import (  # noqa: E402,F401  (re-exported: tests import them from here)
    ARMED_FLAG, HOME, MASK_POS_VEL, MASK_POSITION, MASK_VELOCITY, MAV_RESULT_NAME, PX4_MODE,
    PX4_MODE_NAME, MavClient, MavTimeout, ack_str, decode_param_value, f32, int32_to_param_float,
    mav, mavutil, param_float_to_int32, wrap_pi,
)
from octolink_testing.sitl import OctolinkSitl, StartError  # noqa: E402

# The SITL flies on its onboard EKF by default (EKF2_EN 1, as PX4: docs/estimation.md). A test
# whose subject is not the estimate but a figure finer than the estimate's noise (a hold within
# 5 cm, a hover disturbed by hostile traffic, the momentum estimator's compensation, the cores
# compared) flies on the true state with these parameters, and says so.
TRUE_STATE = {"EKF2_EN": 0}

# Default per-test timeout (pytest-timeout); tests may override with @pytest.mark.timeout(N).
DEFAULT_TEST_TIMEOUT_S = 150


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.get_closest_marker("timeout") is None:
            item.add_marker(pytest.mark.timeout(DEFAULT_TEST_TIMEOUT_S))


# ------------------------------------------------------------------------------------------------
# The SITL process (the plugin's OctolinkSitl under the interface the tests were written against)
# ------------------------------------------------------------------------------------------------


class Sitl:
    """One `octolink sitl` process on ephemeral ports: ``Sitl(log_dir, name, args, speed_factor)``,
    then ``start()``. After start, ``api_port``/``gcs_port`` are the ports it bound (from its ready
    file) and ``data_dir`` is its --data-dir root (instance i in ``data_dir / str(i)``).

    ``args[4:12]`` are the port, data-dir and ready-file flags; a test may replace them with fixed
    ``--api-port P --api-remote H:R --gcs-port P --gcs-remote H:R`` (and set ``api_remote`` /
    ``gcs_remote``): the plugin then adds --data-dir and --ready-file itself and the ``*_pymavlink``
    strings listen (udpin) on the remote ports as before."""

    def __init__(self, log_dir: Path, name: str = "sitl", args=(), speed_factor: float = 1.0,
                 params: dict[str, float] | None = None):
        self.name = name
        self.params = params  # set on every vehicle once ready (the plugin's set_params)
        self.workdir = Path(log_dir) / f"octolink-{name}"
        self.api_port = self.gcs_port = 0
        self.api_remote: int | None = None  # a port a udpin client listens on, if a test chose one
        self.gcs_remote: int | None = None
        self.args = [
            OCTOLINK_BIN, "sitl", "--speed-factor", str(speed_factor),
            # A --swarm endpoint replaces both links (the CLI refuses port flags beside it).
            *([] if "--swarm" in [str(a) for a in args] else ["--api-port", "0", "--gcs-port", "0"]),
            # Each SITL keeps its parameters, ULogs and tlogs in the test's tmp dir, never in the
            # shared ./octolink-data (a parameter one test sets must not leak into the next).
            "--data-dir", str(Path(log_dir) / f"data-{name}"),
            "--ready-file", str(self.workdir / "ready.json"),
            *[str(a) for a in args],
        ]
        self._sitl: OctolinkSitl | None = None
        self.proc = None
        self.exit_before_stop: int | None = None
        self._log = None  # kept for tests that closed it; the child owns its output file
        self._done = False

    @property
    def log_path(self) -> Path:
        return self._sitl.log_path if self._sitl else self.workdir / "octolink.log"

    @property
    def data_dir(self) -> Path:
        a = self._sitl.args if self._sitl else self.args
        return Path(a[a.index("--data-dir") + 1]) if "--data-dir" in a else self.workdir / "data"

    @property
    def vehicles(self):
        """Every vehicle's ports, sysid and URLs (octolink_testing.sitl.Vehicle), from the ready file."""
        return self._sitl.vehicles if self._sitl else []

    # Connection strings a client uses.
    @property
    def api_pymavlink(self) -> str:
        if self.api_remote:
            return f"udpin:127.0.0.1:{self.api_remote}"
        return f"udpout:127.0.0.1:{self.api_port}"

    @property
    def gcs_pymavlink(self) -> str:
        if self.gcs_remote:
            return f"udpin:127.0.0.1:{self.gcs_remote}"
        return f"udpout:127.0.0.1:{self.gcs_port}"

    @property
    def api_mavsdk(self) -> str:
        if self.api_remote:
            return f"udpin://127.0.0.1:{self.api_remote}"
        return f"udpout://127.0.0.1:{self.api_port}"

    def start(self) -> "Sitl":
        try:
            self._sitl = OctolinkSitl.start(self.workdir, binary=self.args[0],
                                            extra_args=_last_wins(self.args[2:]), name=self.name,
                                            params=self.params)
        except StartError as e:
            pytest.fail(f"octolink sitl [{self.name}] did not start: {e}", pytrace=False)
        self.proc = self._sitl.proc
        self.api_port = self._sitl.vehicle.api_port
        self.gcs_port = self._sitl.vehicle.gcs_port
        return self

    def alive(self) -> bool:
        return self._sitl is not None and self._sitl.alive()

    def stop(self) -> None:
        """SIGTERM, SIGKILL after 10 s. A test that ended the process on purpose sets
        ``_stopped = True`` first so the exit is not reported as a crash."""
        if self._sitl is None or self._done:
            return
        self._done = True
        on_purpose = getattr(self, "_stopped", False)
        self._sitl.stop()
        if not on_purpose:
            self.exit_before_stop = self._sitl.exit_before_stop

    def log_text(self) -> str:
        return self._sitl.log_text() if self._sitl else ""

    def log_tail(self, n_chars: int = 20000) -> str:
        return self._sitl.log_tail(n_chars) if self._sitl else ""


_SINGLE_VALUED = {"--speed-factor", "--api-port", "--gcs-port", "--api-remote", "--gcs-remote", "--data-dir",
                  "--ready-file"}


def _last_wins(args: list[str]) -> list[str]:
    """A test's own --data-dir (etc.) replaces the default one (clap refuses a flag given twice)."""
    last = {a: k for k, a in enumerate(args) if a in _SINGLE_VALUED}
    out, k = [], 0
    while k < len(args):
        a = args[k]
        if a in _SINGLE_VALUED and last[a] != k:
            k += 2
            continue
        out.append(a)
        k += 1
    return out


@pytest.fixture
def sitl_factory(tmp_path):
    """Start SITLs: ``sitl_factory(*extra_args, speed_factor=1.0, name="sitl", params=None)``;
    `params` (name -> value) are set on every vehicle before it returns. The SITL flies on its
    EKF by default (EKF2_EN 1, as PX4); ``params=TRUE_STATE`` flies on the true state."""
    sitls: list[Sitl] = []

    def make(*args, speed_factor: float = 1.0, name: str | None = None,
             params: dict[str, float] | None = None) -> Sitl:
        s = Sitl(tmp_path, name or f"sitl{len(sitls)}", args, speed_factor, params)
        sitls.append(s)
        return s.start()

    yield make

    problems = []
    for s in sitls:
        s.stop()
        if s.exit_before_stop is not None:
            problems.append(f"[{s.name}] exited by itself with code {s.exit_before_stop}")
        if "panicked" in s.log_text():
            problems.append(f"[{s.name}] panicked")
    if problems:
        pytest.fail("SITL crashed: " + "; ".join(problems) + " (logs in the report sections)", pytrace=False)


@pytest.fixture
def sitl(sitl_factory) -> Sitl:
    """One real-time SITL with default options (quad-x, home, Hold, disarmed)."""
    return sitl_factory()


@pytest.fixture
def client_factory():
    clients: list[MavClient] = []

    def make(url: str, **kw) -> "MavClient":
        c = MavClient(url, **kw)
        clients.append(c)
        return c

    yield make
    for c in clients:
        c.close()


@pytest.fixture
def api(sitl, client_factory) -> "MavClient":
    """pymavlink client on the SITL's API link, heartbeat already received."""
    c = client_factory(sitl.api_pymavlink, name="api")
    c.wait_heartbeat()
    return c


