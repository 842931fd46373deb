"""The Dask driver of `octolink batch` (gcs-scripts/octolink_testing/dask_batch.py) against a real
`dask.distributed.LocalCluster`: a scheduler and two worker processes, each running the binary
on its shard. The merged directory must be byte for byte a single-machine run's."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from batchlib import OCTOLINK_BIN, REPO, octolink, tree_bytes, write_spec

sys.path.insert(0, str(REPO / "gcs-scripts"))
distributed = pytest.importorskip("dask.distributed")
from octolink_testing import dask_batch  # noqa: E402


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    c = distributed.Client(cluster)
    try:
        c.wait_for_workers(2, timeout=60)
        yield c
    finally:
        c.close()
        cluster.close()


@pytest.mark.timeout(120)
def test_dask_shards_merge_to_the_single_run(client, tmp_path):
    write_spec(tmp_path)
    single = octolink("batch", "spec.toml", "--out", "single", cwd=tmp_path)
    assert single.returncode == 0, single.stderr
    workers = client.scheduler_info()["workers"]
    assert len(workers) == 2
    out = dask_batch.run_campaign(
        "spec.toml", tmp_path / "dask", client, shards=4, octolink=OCTOLINK_BIN,
        cwd=str(tmp_path), jobs=1,
    )
    assert tree_bytes(out) == tree_bytes(tmp_path / "single")
    # The shards really ran on the worker processes, not in this one.
    pids = client.run(lambda: __import__("os").getpid())
    assert len(set(pids.values())) == 2 and __import__("os").getpid() not in pids.values()


@pytest.mark.timeout(60)
def test_dask_driver_refuses_a_bad_campaign_and_writes_nothing(client, tmp_path):
    spec = write_spec(tmp_path, extra='[dispersion.plant]\nmass_kgg = { list = [1.0] }\n')
    with pytest.raises(dask_batch.BatchError) as e:
        dask_batch.run_campaign(str(spec), tmp_path / "out", client, octolink=OCTOLINK_BIN)
    assert e.value.returncode == 2 and "mass_kgg" in str(e.value)
    assert not (tmp_path / "out").exists()


@pytest.mark.timeout(90)
def test_dask_command_line_with_its_own_local_cluster(tmp_path):
    """`python -m octolink_testing.dask_batch` starts a LocalCluster of its own and merges."""
    write_spec(tmp_path)
    env = dict(os.environ, PYTHONPATH=str(REPO / "gcs-scripts"))
    p = subprocess.run(
        [sys.executable, "-m", "octolink_testing.dask_batch", "spec.toml", "--out", "cli",
         "--local-workers", "2", "--jobs", "1", "--octolink", OCTOLINK_BIN],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=80,
    )
    assert p.returncode == 0, p.stderr
    single = octolink("batch", "spec.toml", "--out", "single", cwd=tmp_path)
    assert single.returncode == 0, single.stderr
    assert tree_bytes(tmp_path / "cli") == tree_bytes(tmp_path / "single")
