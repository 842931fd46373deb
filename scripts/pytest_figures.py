#!/usr/bin/env python3
"""Repeated pytest runs for the flake figures of docs/performance.md (issue 16). Run by hand, not
part of the suite; every run is a fresh `pytest` process with a junit-xml report.

    # the MAVSDK mission test, 50 runs in a row at speed factor 20, then 3 at speed factor 1
    python scripts/pytest_figures.py mission --runs 50 --speed-factor 20 --out out/fig-mission-20
    python scripts/pytest_figures.py mission --runs 3 --speed-factor 1 --out out/fig-mission-1
    # the whole suite under pytest-xdist -n 2 (ephemeral ports), N times; and serially once
    python scripts/pytest_figures.py suite --runs 3 --workers 2 --out out/fig-suite-n2
    python scripts/pytest_figures.py suite --runs 1 --workers 0 --out out/fig-suite-serial

Environment: OCTOLINK_BIN (default target/release/octolink). Prints one line per run (outcome,
wall time, load average) and a summary; writes runs.jsonl and each run's junit xml and output in
--out. A failure whose text mentions a bind or address error is counted as a port clash.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
MISSION_TEST = "tests/test_mission_mavsdk.py::test_mavsdk_mission_with_rtl"
PORT_CLASH = re.compile(r"address already in use|addrinuse|could not bind|bind.*failed|os error 98", re.I)


def loadavg() -> float:
    return os.getloadavg()[0]


def run_once(out: Path, k: int, pytest_args: list[str], timeout_s: float) -> dict:
    junit = out / f"run{k:03d}.xml"
    log = out / f"run{k:03d}.log"
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--junitxml", str(junit),
           "--basetemp", str(out / f"tmp{k:03d}"), *pytest_args]
    load0, t0 = loadavg(), time.monotonic()
    with open(log, "w") as f:
        try:
            p = subprocess.run(cmd, cwd=REPO, stdout=f, stderr=subprocess.STDOUT, timeout=timeout_s)
            code = p.returncode
        except subprocess.TimeoutExpired:
            code = "timeout"
    wall = time.monotonic() - t0
    rec = {"run": k, "exit": code, "wall_s": round(wall, 1), "load_start": load0, "load_end": loadavg(),
           "tests": 0, "failed": [], "skipped": 0, "port_clash": []}
    if junit.exists():
        root = ET.parse(junit).getroot()
        cases = list(root.iter("testcase"))
        rec["tests"] = len(cases)
        rec["test_time_s"] = {f"{c.get('classname')}::{c.get('name')}": float(c.get("time", 0)) for c in cases}
        for c in cases:
            bad = [e for e in c if e.tag in ("failure", "error")]
            if any(e.tag == "skipped" for e in c):
                rec["skipped"] += 1
            if bad:
                name = f"{c.get('classname')}::{c.get('name')}"
                text = " ".join((e.get("message") or "") + (e.text or "") for e in bad)
                rec["failed"].append({"test": name, "message": (bad[0].get("message") or "")[:300]})
                if PORT_CLASH.search(text):
                    rec["port_clash"].append(name)
    if code == 0:  # keep the junit and the log; the SITL data (tlogs, ULogs) only of a failed run
        subprocess.run(["rm", "-rf", str(out / f"tmp{k:03d}")], check=False)
    return rec


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["mission", "suite"])
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--speed-factor", type=float, default=20.0, help="mission: every SITL at this speed factor")
    ap.add_argument("--workers", type=int, default=2, help="suite: pytest-xdist -n (0: serial)")
    ap.add_argument("--timeout", type=float, default=2400.0, help="wall-clock seconds per pytest run")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("pytest_args", nargs="*", help="more pytest arguments (after --)")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    if a.what == "mission":
        args = ["--octolink-speed-factor", str(a.speed_factor), MISSION_TEST]
    else:
        args = (["-n", str(a.workers)] if a.workers else []) + ["tests/"]
    args += a.pytest_args
    recs = []
    with open(a.out / "runs.jsonl", "a") as jl:
        for k in range(a.runs):
            r = run_once(a.out, k, args, a.timeout)
            recs.append(r)
            jl.write(json.dumps(r) + "\n")
            jl.flush()
            fails = ", ".join(f["test"] for f in r["failed"]) or "-"
            print(f"run {k}: exit {r['exit']}, {r['tests']} tests, {len(r['failed'])} failed ({fails}), "
                  f"wall {r['wall_s']} s, load {r['load_start']:.1f}->{r['load_end']:.1f}", flush=True)
    walls = [r["wall_s"] for r in recs]
    failed_runs = sum(1 for r in recs if r["exit"] != 0)
    clashes = sum(len(r["port_clash"]) for r in recs)
    print(f"{a.what}: {len(recs)} runs, {failed_runs} with a failure, {clashes} port-clash failures; "
          f"wall median {statistics.median(walls):.1f} s (min {min(walls):.1f}, max {max(walls):.1f})")
    if a.what == "mission":
        t = [v for r in recs for v in r.get("test_time_s", {}).values()]
        if t:
            print(f"test time (pytest's, without process start): median {statistics.median(t):.1f} s, "
                  f"min {min(t):.1f}, max {max(t):.1f}")
    return 0 if failed_runs == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
