"""Run an ``octolink batch`` campaign on a ``dask.distributed`` cluster (docs/batch.md).

The driver does no scheduling of its own: it asks ``octolink batch plan --shards N`` for the
shards, submits one Dask task per shard (the task runs ``octolink batch run SPEC --shard i/N``
in a temporary directory on the worker and returns the shard's two small files,
``results.csv`` and ``batch.json``), writes them under ``OUT/shards/shard-i`` on the client and
runs ``octolink batch merge``. The merged ``OUT`` is byte for byte what ``octolink batch SPEC
--out OUT`` writes on one machine.

Workers need the ``octolink`` binary and the campaign files (the spec and the scenario it
names) at the same path as the client, relative to ``cwd`` (a shared file system or the same
checkout); outputs travel back through Dask, so no shared output directory is needed. The
task's code is shipped by value (cloudpickle), so workers need dask, not this package.

Command line::

    python -m octolink_testing.dask_batch SPEC.toml --out DIR [--scheduler tcp://HOST:8786 |
        --local-workers 2] [--shards N] [--jobs J] [--octolink PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Dict, List, Optional, Sequence

SHARD_FILES = ("results.csv", "batch.json")


class BatchError(RuntimeError):
    """``octolink`` refused the campaign (exit code 2: bad input) or a shard failed (1)."""

    def __init__(self, message: str, returncode: int):
        super().__init__(message)
        self.returncode = returncode


def _run(cmd: Sequence[str], cwd: Optional[str]) -> subprocess.CompletedProcess:
    proc = subprocess.run(list(cmd), cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise BatchError(
            f"{' '.join(cmd)} exited {proc.returncode}: {proc.stderr.strip()}", proc.returncode
        )
    return proc


def plan_shards(
    spec: str, shards: int, octolink: str = "octolink", cwd: Optional[str] = None
) -> List[dict]:
    """The shards of ``spec`` as ``octolink batch plan --shards`` prints them (one dict each:
    ``shard``, ``first``, ``end``, ``command``). Raises :class:`BatchError` on a bad campaign."""
    out = _run([octolink, "batch", "plan", spec, "--shards", str(shards)], cwd).stdout
    return [json.loads(line) for line in out.splitlines() if line.strip()]


def run_shard(
    spec: str, shard: str, octolink: str = "octolink", cwd: Optional[str] = None,
    jobs: Optional[int] = None,
) -> Dict[str, bytes]:
    """Run shard ``i/n`` of ``spec`` here (on a Dask worker) and return its files' bytes."""
    with tempfile.TemporaryDirectory(prefix="octolink-shard-") as tmp:
        cmd = [octolink, "batch", "run", spec, "--shard", shard, "--out", tmp]
        if jobs:
            cmd += ["--jobs", str(jobs)]
        _run(cmd, cwd)
        return {name: (Path(tmp) / name).read_bytes() for name in SHARD_FILES}


def run_campaign(
    spec: str,
    out: os.PathLike,
    client,
    shards: Optional[int] = None,
    octolink: str = "octolink",
    cwd: Optional[str] = None,
    jobs: Optional[int] = None,
) -> Path:
    """Run the campaign ``spec`` on the Dask ``client`` and merge it into ``out``.

    ``shards`` defaults to the number of workers; ``jobs`` is the threads each shard uses
    (default: all cores of its worker). ``cwd`` is where ``spec`` (a path as the replay commands
    will print it) resolves, on the client and on every worker (default: the client's current
    directory). Returns ``out``. Raises :class:`BatchError` when ``octolink`` refuses the
    campaign (nothing is written then) or a shard fails.
    """
    cwd = os.fspath(cwd) if cwd is not None else os.getcwd()
    # Ship this module's functions by value: workers need Python and dask, not this package.
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    octolink = os.path.abspath(octolink) if os.sep in octolink else octolink
    n = shards or max(1, len(client.scheduler_info()["workers"]))
    plan = plan_shards(spec, n, octolink, cwd)
    futures = [
        client.submit(run_shard, spec, p["shard"], octolink, cwd, jobs, pure=False)
        for p in plan
    ]
    parts = client.gather(futures)
    out = Path(out)
    shard_root = Path(tempfile.mkdtemp(prefix="octolink-shards-"))
    try:
        dirs = []
        for i, files in enumerate(parts):
            d = shard_root / f"shard-{i}"
            d.mkdir(parents=True)
            for name, data in files.items():
                (d / name).write_bytes(data)
            dirs.append(str(d))
        _run([octolink, "batch", "merge", *dirs, "--out", str(out.resolve())], cwd)
    finally:
        shutil.rmtree(shard_root, ignore_errors=True)
    return out


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("spec", help="campaign file (octolink batch SPEC.toml)")
    ap.add_argument("--out", required=True, help="merged output directory")
    where = ap.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="address of a running scheduler (tcp://host:8786)")
    where.add_argument("--local-workers", type=int, default=2,
                       help="start a LocalCluster with this many worker processes (default 2)")
    ap.add_argument("--shards", type=int, help="number of shards (default: one per worker)")
    ap.add_argument("--jobs", type=int, help="threads per shard (default: all cores of the worker)")
    ap.add_argument("--octolink", default=os.environ.get("OCTOLINK_BIN", "octolink"),
                    help="the octolink binary (default $OCTOLINK_BIN or octolink on PATH)")
    args = ap.parse_args(argv)
    from dask.distributed import Client, LocalCluster

    try:
        if args.scheduler:
            with Client(args.scheduler) as client:
                run_campaign(args.spec, args.out, client, args.shards, args.octolink, jobs=args.jobs)
        else:
            with LocalCluster(n_workers=args.local_workers, threads_per_worker=1,
                              processes=True) as cluster, Client(cluster) as client:
                run_campaign(args.spec, args.out, client, args.shards, args.octolink, jobs=args.jobs)
    except BatchError as e:
        print(f"octolink-dask-batch: {e}", file=sys.stderr)
        return e.returncode if e.returncode in (1, 2) else 1
    print(f"merged campaign in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
