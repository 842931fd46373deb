"""Helpers for testing with the Octolink SITL.

- :mod:`octolink_testing.dask_batch`: run an ``octolink batch`` campaign on a
  ``dask.distributed`` cluster, one shard per task, and merge the shards (docs/batch.md).
"""

__all__ = ["dask_batch"]
__version__ = "0.1.0"
