//! `octolink bench`: the headless loop's figures on this machine (docs/performance.md).
//!
//! - The whole run of a scenario (default: seed Ex. 5) with the recorder at the scenario's
//!   `record_rate_hz` (what `octolink run` reports as `real_time_factor`) and without it
//!   ([`Recording::Off`]): best and median wall-time real-time factor over `runs` runs, and the
//!   mean on-CPU real-time factor (Linux `/proc/thread-self/schedstat`; unlike wall time it does not
//!   count the time other processes had the core, which matters on a shared machine).
//! - One controller step ([`firmware::control::ControlStack::step`], what the runner flies) and
//!   one controller step plus control allocation to rotor speeds, ns, at a state slightly off the
//!   reference mid-flight (errors of the size Ex. 5 flies with; unsaturated allocation). Best of
//!   several batches.
//!
//! May use [`crate::headless`]'s runner, control and scenario modules and `firmware`.

use std::fmt;
use std::hint::black_box;
use std::time::Instant;

use firmware::allocation::Allocator;
use firmware::so3::rot_from_euler_zyx;
use firmware::state::VehicleState;
use firmware::Vec3;

use crate::headless::control::stack_from_scenario;
use crate::headless::error::RunError;
use crate::headless::runner::{run_scenario_recording, Recording, Reference};
use crate::headless::scenario::Scenario;

/// Controller steps per timed batch of the step benchmarks.
const STEP_BATCH: usize = 10_000;
/// Timed batches of each step benchmark, the two interleaved so that both see the same machine
/// load (the best batch is reported).
const STEP_BATCHES: usize = 60;
/// Time of the reference at which the step benchmarks run, as a fraction of the duration.
const STEP_AT_FRACTION: f64 = 0.365;

/// Real-time factors of `runs` whole runs of one scenario.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunFigures {
    /// Simulated time over the best (shortest) wall time.
    pub best_rtf: f64,
    /// Simulated time over the median wall time.
    pub median_rtf: f64,
    /// Simulated time over the mean on-CPU time of the runs (`None` where not readable).
    pub cpu_rtf: Option<f64>,
}

/// What `octolink bench` measured.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchReport {
    /// Scenario name.
    pub scenario: String,
    /// Number of runs of each kind.
    pub runs: usize,
    /// With the recorder at the scenario's `record_rate_hz` (the `octolink run` loop).
    pub recording_on: RunFigures,
    /// Without the recorder: controller, allocation and plant only.
    pub recording_off: RunFigures,
    /// One `ControlStack::step`, ns (best batch).
    pub controller_step_ns: f64,
    /// One `ControlStack::step` plus `Allocator::allocate`, ns (best batch).
    pub controller_allocation_step_ns: f64,
}

/// On-CPU time of this thread, ns (Linux `/proc/thread-self/schedstat`), if readable.
fn thread_cpu_time_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn run_figures(sc: &Scenario, runs: usize, recording: Recording) -> Result<RunFigures, RunError> {
    let sim_s = sc.duration_s;
    let mut walls = Vec::with_capacity(runs);
    let cpu0 = thread_cpu_time_ns();
    for _ in 0..runs {
        let r = run_scenario_recording(sc, Reference::from_scenario(sc), recording)?;
        walls.push(r.summary.wall_time_s);
        black_box(&r.summary);
    }
    let cpu_rtf = match (cpu0, thread_cpu_time_ns()) {
        (Some(a), Some(b)) if b > a => Some(sim_s / ((b - a) as f64 * 1e-9 / runs as f64)),
        _ => None,
    };
    walls.sort_by(f64::total_cmp);
    Ok(RunFigures {
        best_rtf: sim_s / walls[0],
        median_rtf: sim_s / walls[walls.len() / 2],
        cpu_rtf,
    })
}

/// ns per call of `f` over one batch of [`STEP_BATCH`] calls.
fn batch_ns(f: &mut impl FnMut()) -> f64 {
    let t0 = Instant::now();
    for _ in 0..STEP_BATCH {
        f();
    }
    t0.elapsed().as_secs_f64() * 1e9 / STEP_BATCH as f64
}

/// Measure `sc` (`runs` >= 1 runs with and without recording) and its controller step.
pub fn run_bench(sc: &Scenario, runs: usize) -> Result<BenchReport, RunError> {
    let runs = runs.max(1);
    // One untimed run warms the caches and checks that the scenario runs.
    run_scenario_recording(sc, Reference::from_scenario(sc), Recording::On)?;
    let recording_on = run_figures(sc, runs, Recording::On)?;
    let recording_off = run_figures(sc, runs, Recording::Off)?;

    let reference = Reference::from_scenario(sc).sample(STEP_AT_FRACTION * sc.duration_s);
    let state = VehicleState {
        pos_ned_m: reference.pos_ned_m + Vec3::new(1e-5, -2e-5, 5e-6),
        vel_ned_m_s: reference.vel_ned_m_s + Vec3::new(-1e-5, 0.0, 2e-5),
        rot_frd_to_ned: rot_from_euler_zyx(1e-5, -2e-5, reference.yaw_rad + 5e-6),
        rate_frd_rad_s: Vec3::new(1e-4, -2e-4, 5e-4),
    };
    let allocator = Allocator::new(&sc.vehicle_airframe()?);
    let mut stack_a = stack_from_scenario(sc).map_err(RunError::Control)?;
    let mut stack_b = stack_a.clone();
    let mut step = || {
        black_box(stack_a.step(black_box(&state), black_box(&reference)).ok());
    };
    let mut step_allocate = || {
        if let Ok(out) = stack_b.step(black_box(&state), black_box(&reference)) {
            black_box(allocator.allocate(&out.wrench).omega_rad_s);
        }
    };
    let (mut controller_step_ns, mut controller_allocation_step_ns) =
        (f64::INFINITY, f64::INFINITY);
    for _ in 0..STEP_BATCHES {
        controller_step_ns = controller_step_ns.min(batch_ns(&mut step));
        controller_allocation_step_ns =
            controller_allocation_step_ns.min(batch_ns(&mut step_allocate));
    }
    Ok(BenchReport {
        scenario: sc.display_name().to_string(),
        runs,
        recording_on,
        recording_off,
        controller_step_ns,
        controller_allocation_step_ns,
    })
}

impl fmt::Display for BenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let cpu = |c: Option<f64>| c.map_or_else(|| "n/a".to_string(), |v| format!("{v:.0}x"));
        writeln!(
            f,
            "octolink bench: {} ({} runs each)",
            self.scenario, self.runs
        )?;
        for (name, r) in [
            ("run, recording on ", &self.recording_on),
            ("run, recording off", &self.recording_off),
        ] {
            writeln!(
                f,
                "{name}: real-time factor best {:.0}x, median {:.0}x, on-CPU {}",
                r.best_rtf,
                r.median_rtf,
                cpu(r.cpu_rtf)
            )?;
        }
        writeln!(
            f,
            "controller step:              {:.0} ns",
            self.controller_step_ns
        )?;
        write!(
            f,
            "controller + allocation step: {:.0} ns",
            self.controller_allocation_step_ns
        )
    }
}
