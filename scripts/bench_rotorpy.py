#!/usr/bin/env python3
"""RotorPy and Octolink, same flight, same rates, one command: their real-time factors and ratio.

The flight is seed Ex. 5: a quintic straight line of 20 s (1, 1, 3) m long with the yaw going from
0 to 20 deg, flown by an SE(3) geometric controller (Lee et al. 2010) in both simulators, at each
rate given (controller rate = simulation rate, as RotorPy's `sim_rate` does).

- RotorPy 3.0.0: `Environment(Multirotor(quad_params), SE3Control(quad_params), line,
  sim_rate=R).run(t_final=20)`, its defaults otherwise (Hummingbird parameters, motor speeds
  command, rotor dynamics and aerodynamic drag, IMU and mocap sampled every step, the whole state
  kept in memory). Timed around `run()`: wall time, best of `--repeats`.
- Octolink: `octolink run` of `scenarios/seed/ex5-geometric.toml` with `controller.rate_hz` and
  `plant.physics_rate_hz` set to R and rows kept at min(100, R) Hz (the default record rate),
  once as shipped (ideal actuators: the seed's model) and once with real rotors (quad-x
  allocation, 20 ms motor lag). The figure is the `real_time_factor` the run reports (its loop,
  recording included; not the process start nor the PNG plots written after the loop), best of
  `--octolink-repeats`.

Each figure is given on wall time and on CPU time (RotorPy: `time.process_time()` around `run()`;
Octolink: the on-CPU figure of `octolink bench --scenario` with recording on). On a shared machine
the CPU-time ratio is the fair one: a RotorPy run lasts tens of seconds and takes whatever load
the machine has, while the best of many Octolink runs of milliseconds finds a quiet moment.

Install (not in tests/requirements.txt: RotorPy pulls numpy, scipy, matplotlib, pandas, cvxopt
and gymnasium, about 200 MB):

    /work/main/.venv/bin/pip install rotorpy==3.0.0

Run from the repository root, after `cargo build --release -p sitl --bin octolink`:

    OCTOLINK_BIN=$CARGO_TARGET_DIR/release/octolink /work/main/.venv/bin/python \
        scripts/bench_rotorpy.py --rates 100,1000 --repeats 3

Prints one Markdown table (the one in docs/performance.md).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
EX5 = REPO / "scenarios" / "seed" / "ex5-geometric.toml"
DURATION_S = 20.0
LINE_START = np.array([0.0, 0.0, 1.0])
LINE_END = np.array([1.0, 1.0, 4.0])
YAW_END_RAD = np.deg2rad(20.0)


class QuinticLine:
    """Seed Ex. 5's line for RotorPy (its trajectory interface: `update(t)` -> flat outputs).

    s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, tau = t / T, the same law as Octolink's
    `firmware::trajectory::TimeLaw::Quintic`; RotorPy's world is z-up, so the NED line is flown
    mirrored in z (same lengths, speeds and accelerations).
    """

    def __init__(self, start, end, yaw_end, duration_s):
        self.start = np.asarray(start, dtype=float)
        self.delta = np.asarray(end, dtype=float) - self.start
        self.yaw_end = yaw_end
        self.T = duration_s

    def update(self, t):
        tau = min(max(t / self.T, 0.0), 1.0)
        T = self.T
        if 0.0 < tau < 1.0:
            s = tau**3 * (10 - 15 * tau + 6 * tau**2)
            s1 = tau**2 * (30 - 60 * tau + 30 * tau**2) / T
            s2 = tau * (60 - 180 * tau + 120 * tau**2) / T**2
            s3 = (60 - 360 * tau + 360 * tau**2) / T**3
            s4 = (-360 + 720 * tau) / T**4
        else:
            s, s1, s2, s3, s4 = (1.0 if tau >= 1.0 else 0.0), 0.0, 0.0, 0.0, 0.0
        d = self.delta
        return {
            "x": self.start + d * s,
            "x_dot": d * s1,
            "x_ddot": d * s2,
            "x_dddot": d * s3,
            "x_ddddot": d * s4,
            "yaw": self.yaw_end * s,
            "yaw_dot": self.yaw_end * s1,
            "yaw_ddot": self.yaw_end * s2,
        }


def rotorpy_rtf(rate_hz: int, repeats: int) -> tuple[float, float, float]:
    """Best RotorPy real-time factor at `rate_hz` on wall time and on CPU time (of this process),
    and the final position error of the last run, m."""
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.environments import Environment
    from rotorpy.vehicles.hummingbird_params import quad_params as hb_params
    from rotorpy.vehicles.multirotor import Multirotor
    from rotorpy.world import World

    # NED (n, e, d) -> RotorPy (x, y, z) = (n, e, -d).
    flip = np.array([1.0, 1.0, -1.0])
    best = float("inf")
    best_cpu = float("inf")
    err = float("nan")
    for _ in range(repeats):
        line = QuinticLine(LINE_START * flip, LINE_END * flip, YAW_END_RAD, DURATION_S)
        x0 = {
            "x": LINE_START * flip,
            "v": np.zeros(3),
            "q": np.array([0.0, 0.0, 0.0, 1.0]),
            "w": np.zeros(3),
            "wind": np.zeros(3),
            "rotor_speeds": np.full(4, 1788.53),
        }
        env = Environment(
            vehicle=Multirotor(hb_params, initial_state=x0),
            controller=SE3Control(hb_params),
            trajectory=line,
            sim_rate=rate_hz,
            world=World.empty((-10, 10, -10, 10, -10, 10)),
        )
        t0, c0 = time.perf_counter(), time.process_time()
        result = env.run(t_final=DURATION_S, plot=False, animate_bool=False, verbose=False)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        best = min(best, wall)
        best_cpu = min(best_cpu, cpu)
        err = float(np.linalg.norm(result["state"]["x"][-1] - LINE_END * flip))
    return DURATION_S / best, DURATION_S / best_cpu, err


def octolink_scenario(rate_hz: int, rotors: bool) -> str:
    text = EX5.read_text()
    text = re.sub(r"(?m)^rate_hz = \d+", f"rate_hz = {rate_hz}", text)
    text = re.sub(r"(?m)^physics_rate_hz = \d+", f"physics_rate_hz = {rate_hz}", text)
    if rotors:
        text = re.sub(
            r"(?m)^ideal_actuators = true",
            "ideal_actuators = false\nmotor_time_constant_s = 0.02",
            text,
        )
    return text + f"\n[output]\nrecord_rate_hz = {min(100, rate_hz)}\n"


def octolink_rtf(
    binary: str, rate_hz: int, rotors: bool, repeats: int
) -> tuple[float, float, float]:
    """Best `real_time_factor` of `octolink run`, the on-CPU real-time factor of the same run
    with recording (from `octolink bench --scenario`), and the `final_position_error_m`."""
    best, err = 0.0, float("nan")
    with tempfile.TemporaryDirectory() as tmp:
        sc = Path(tmp) / f"ex5-{rate_hz}hz.toml"
        sc.write_text(octolink_scenario(rate_hz, rotors))
        for _ in range(repeats):
            out = subprocess.run(
                [binary, "run", str(sc), "--out", str(Path(tmp) / "out")],
                check=True,
                capture_output=True,
                text=True,
                timeout=600,
            )
            summary = json.loads(out.stdout)
            best = max(best, summary["real_time_factor"])
            err = summary["final_position_error_m"]
        bench = subprocess.run(
            [binary, "bench", "--scenario", str(sc), "--runs", str(repeats)],
            check=True,
            capture_output=True,
            text=True,
            timeout=600,
        ).stdout
        cpu = re.search(r"recording on : .*on-CPU (\d+)x", bench)
        cpu_rtf = float(cpu.group(1)) if cpu else float("nan")
    return best, cpu_rtf, err


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument(
        "--octolink",
        default=os.environ.get("OCTOLINK_BIN", str(REPO / "target" / "release" / "octolink")),
        help="octolink binary [$OCTOLINK_BIN or target/release/octolink]",
    )
    ap.add_argument("--rates", default="100,1000", help="rates, Hz, comma separated")
    ap.add_argument("--repeats", type=int, default=3, help="RotorPy runs per figure (best kept)")
    ap.add_argument(
        "--octolink-repeats",
        type=int,
        default=15,
        help="Octolink runs per figure (best kept; a run takes milliseconds, so one preemption "
        "on a shared machine spoils it)",
    )
    args = ap.parse_args()
    if not Path(args.octolink).is_file():
        print(f"bench_rotorpy: no octolink binary at {args.octolink}", file=sys.stderr)
        return 2
    rates = [int(r) for r in args.rates.split(",") if r]
    print(
        f"Seed Ex. 5 line, {DURATION_S:.0f} s simulated; best of {args.repeats} RotorPy and "
        f"{args.octolink_repeats} Octolink runs.\n"
    )
    print(
        "| rate | RotorPy RTF wall / CPU | Octolink (ideal actuators) wall / CPU | ratio wall / CPU "
        "| Octolink (rotors, motor lag) wall / CPU | ratio wall / CPU "
        "| final error RotorPy / Octolink, m |"
    )
    print("|---|---|---|---|---|---|---|")
    for rate in rates:
        rp, rp_cpu, rp_err = rotorpy_rtf(rate, args.repeats)
        oi, oi_cpu, oi_err = octolink_rtf(args.octolink, rate, False, args.octolink_repeats)
        orot, orot_cpu, _ = octolink_rtf(args.octolink, rate, True, args.octolink_repeats)
        print(
            f"| {rate} Hz | {rp:.2f}x / {rp_cpu:.2f}x | {oi:.0f}x / {oi_cpu:.0f}x "
            f"| {oi / rp:.0f} / {oi_cpu / rp_cpu:.0f} | {orot:.0f}x / {orot_cpu:.0f}x "
            f"| {orot / rp:.0f} / {orot_cpu / rp_cpu:.0f} | {rp_err:.1e} / {oi_err:.1e} |",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
