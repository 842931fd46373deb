"""Helpers for testing with the Octolink SITL.

- :mod:`octolink_testing.sitl`: start ``octolink sitl`` on ephemeral ports (``--ready-file``),
  set parameters, stop it by PID; no pytest needed.
- :mod:`octolink_testing.plugin`: the pytest plugin (``octolink_sitl`` fixture), registered
  through the ``pytest11`` entry point (docs/testing.md).
- :mod:`octolink_testing.dask_batch`: run an ``octolink batch`` campaign on a
  ``dask.distributed`` cluster, one shard per task, and merge the shards (docs/batch.md).
"""

__all__ = ["dask_batch", "plugin", "sitl"]
__version__ = "0.2.0"
