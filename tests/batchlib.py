"""Helpers of the `octolink batch` tests: a short Ex. 5 campaign, running the binary, comparing
output directories byte for byte."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OCTOLINK_BIN = os.environ.get("OCTOLINK_BIN", str(REPO / "target" / "release" / "octolink"))
EX5 = REPO / "scenarios" / "seed" / "ex5-geometric.toml"

# Ex. 5 cut to 2 s (the first 10 % of its line), 12 samples x 2 grid cells.
SPEC = f"""
name = "ex5-short"
scenario = "{EX5}"
samples = 12
seed = {{seed}}

[set]
duration_s = 2.0
"plant.inertia_kgm2" = [1.2416, 1.2416, 2.4832]

[grid]
"controller.kind" = ["geometric", "passivity"]

[dispersion]
"plant.mass_kg" = {{{{ uniform = {{{{ min = 1.2, max = 1.8 }}}} }}}}
"plant.force_ned_n[0]" = {{{{ normal = {{{{ mean = 0.0, sigma = 0.5 }}}} }}}}
"plant.initial_position_error_ned_m[1]" = {{{{ list = [-0.05, 0.0, 0.05] }}}}

[[threshold]]
metric = "max_position_error_m"
max = 0.06
"""


def write_spec(dir_: Path, seed: int = 11, name: str = "spec.toml", extra: str = "") -> Path:
    p = dir_ / name
    p.write_text(SPEC.format(seed=seed) + extra)
    return p


def octolink(*args, cwd=None, timeout=120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [OCTOLINK_BIN, *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=timeout
    )


def tree_bytes(d: Path) -> dict:
    """Every file under `d` (relative path -> bytes)."""
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}
