"""pytest plugin: the ``octolink_sitl`` fixture (registered through the ``pytest11`` entry point
``octolink_testing.plugin``, so ``pip install ./gcs-scripts`` is all a suite needs).

    def test_takeoff(octolink_sitl):
        sitl = octolink_sitl(speed_factor=10, params={"MIS_TAKEOFF_ALT": 5.0})
        drone = connect(sitl.mavsdk_url)   # udpout://127.0.0.1:<ephemeral port>
        ...

- ``octolink_sitl(airframe=None, vehicles=None, speed_factor=None, params=None, extra_args=(),
  name=None, ready_timeout_s=None)`` starts ``octolink sitl`` on ephemeral ports with its own data
  directory under the test's ``tmp_path`` and returns an :class:`~octolink_testing.sitl.OctolinkSitl`
  once the ready file is written and `params` are confirmed. ``None`` keeps the binary's default.
  Defaults for every call can come from ``@pytest.mark.octolink(**kwargs)`` or from indirect
  parametrisation (``@pytest.mark.parametrize("octolink_sitl", [{...}], indirect=True)``).
- Teardown stops every SITL of the test by PID (SIGTERM, SIGKILL after ``--octolink-stop-timeout``)
  and errors the test if one exited by itself with an error, was killed, or panicked.
- A failing test's report gets, for every SITL that ran during it (function-scoped or started
  earlier in a wider scope and still running): pid, command line, the ULog files and tlog path of
  each vehicle, and the tail of the SITL's stdout/stderr (a report section and ``user_properties``
  ``octolink_log`` / ``octolink_ulog`` / ``octolink_tlog``, which reach a ``--junitxml`` file).
- The binary: ``--octolink-bin PATH``, else ``$OCTOLINK_BIN``, else ``octolink`` on ``PATH``.
- pytest-xdist: every worker has its own ``tmp_path`` tree and the kernel hands out the ports, so
  ``-n N`` shares nothing between workers.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from . import sitl as _sitl
from .sitl import OctolinkSitl

_SITLS = pytest.StashKey[list]()
_current_item: list = []  # the item whose protocol runs now (one at a time per process)


def pytest_addoption(parser):
    g = parser.getgroup("octolink", "Octolink SITL fixtures (octolink-testing)")
    g.addoption("--octolink-bin", default=None, metavar="PATH",
                help="octolink binary (default: $OCTOLINK_BIN, else octolink on PATH)")
    g.addoption("--octolink-ready-timeout", type=float, default=_sitl.DEFAULT_READY_TIMEOUT_S,
                metavar="S", help="wall-clock seconds to wait for the SITL's ready file (default %(default)s)")
    g.addoption("--octolink-stop-timeout", type=float, default=_sitl.DEFAULT_STOP_TIMEOUT_S,
                metavar="S", help="wall-clock seconds between SIGTERM and SIGKILL (default %(default)s)")
    g.addoption("--octolink-speed-factor", type=float, default=None, metavar="X",
                help="run every SITL at this speed factor, whatever the test asks "
                     f"(sets ${_sitl.SPEED_FACTOR_ENV}; for flake hunting)")
    g.addoption("--octolink-log-tail", type=int, default=8000, metavar="CHARS",
                help="characters of the SITL's output attached to a failing test's report")


def pytest_configure(config):
    sf = config.getoption("octolink_speed_factor")
    if sf is not None:
        os.environ[_sitl.SPEED_FACTOR_ENV] = repr(sf)
    config.addinivalue_line(
        "markers", "octolink(**kwargs): default arguments of the octolink_sitl fixture for this test"
    )


def _on_start(s: OctolinkSitl) -> None:
    if _current_item:
        _current_item[-1].stash.setdefault(_SITLS, []).append(s)


_sitl._on_start.append(_on_start)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    # Processes started before this test (wider-scoped fixtures) and still running belong to it.
    item.stash[_SITLS] = [s for s in _sitl._live if s.alive()]
    _current_item.append(item)
    try:
        yield
    finally:
        _current_item.remove(item)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    if not rep.failed:
        return
    tail = item.config.getoption("octolink_log_tail")
    for s in item.stash.get(_SITLS, []):
        if s.proc is None:
            continue
        rep.sections.append((f"octolink sitl [{s.name}]", s.describe()))
        rep.sections.append((f"octolink sitl [{s.name}] output tail ({s.log_path})", s.log_tail(tail)))
        props = [("octolink_log", str(s.log_path))]
        for v in s.vehicles:
            props += [("octolink_ulog", str(u)) for u in v.ulogs()]
            if v.tlog_path:
                props.append(("octolink_tlog", str(v.tlog_path)))
        for p in props:
            if p not in rep.user_properties:
                rep.user_properties.append(p)
            # junitxml writes the properties of the teardown report, which copies the item's.
            if p not in item.user_properties:
                item.user_properties.append(p)


class SitlFactory:
    """What the ``octolink_sitl`` fixture yields: call it to start a SITL (see the module doc)."""

    def __init__(self, config, base_dir: Path, defaults: dict):
        self._config = config
        self._base_dir = base_dir
        self._defaults = defaults
        self.sitls: list[OctolinkSitl] = []

    def __call__(self, **kwargs) -> OctolinkSitl:
        kw = {**self._defaults, **kwargs}
        name = kw.pop("name", None) or f"sitl{len(self.sitls)}"
        if kw.get("ready_timeout_s") is None:
            kw["ready_timeout_s"] = self._config.getoption("octolink_ready_timeout")
        if kw.get("binary") is None:
            kw["binary"] = self._config.getoption("octolink_bin")
        try:
            s = OctolinkSitl.start(self._base_dir / name, name=name, **kw)
        except _sitl.BinaryNotFound as e:
            pytest.fail(str(e), pytrace=False)
        except _sitl.StartError as e:
            pytest.fail(f"octolink sitl [{name}] did not start: {e}", pytrace=False)
        self.sitls.append(s)
        return s

    def stop_all(self) -> list[str]:
        """Stop every SITL this factory started; return the problems found (see OctolinkSitl.problems)."""
        timeout = self._config.getoption("octolink_stop_timeout")
        problems = []
        for s in self.sitls:
            s.stop(timeout_s=timeout)
            problems += s.problems()
        return problems


def _defaults(request) -> dict:
    d = {}
    m = request.node.get_closest_marker("octolink")
    if m is not None:
        d.update(m.kwargs)
    if hasattr(request, "param"):
        d.update(request.param)
    return d


@pytest.fixture
def octolink_sitl(request, tmp_path):
    """Factory: ``octolink_sitl(airframe=, vehicles=, speed_factor=, params=, extra_args=)`` starts
    a SITL on ephemeral ports and returns it once ready (vehicle 0's ``mavsdk_url``,
    ``pymavlink_url``, ``sysid``; ``vehicles``, ``pid``, ``data_dir``, ``tlog_path``,
    ``ulog_dir``, ``log_path``). Stopped by PID at teardown."""
    factory = SitlFactory(request.config, tmp_path / "octolink", _defaults(request))
    yield factory
    problems = factory.stop_all()
    if problems:
        pytest.fail("SITL crashed: " + "; ".join(problems), pytrace=False)


@pytest.fixture(scope="module")
def octolink_sitl_module(request, tmp_path_factory):
    """The same factory, module-scoped: SITLs started through it live until the module's last
    test (use it to share one process between tests and save the start-up time)."""
    base = tmp_path_factory.mktemp(f"octolink-{os.path.basename(str(request.node.name))}")
    factory = SitlFactory(request.config, base, _defaults(request))
    yield factory
    problems = factory.stop_all()
    if problems:
        pytest.fail("SITL crashed: " + "; ".join(problems), pytrace=False)
