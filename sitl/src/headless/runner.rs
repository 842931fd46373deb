//! Headless scenario runner: the closed loop of `octolink run`, stepping as fast as the CPU allows.
//!
//! Per controller period: sample the reference, run the controller on the plant's true state,
//! allocate to rotor speeds (or, with `plant.ideal_actuators`, apply the commanded wrench directly as
//! the seed's Simulink model does), and hold that command for `physics_substeps` plant steps. The row
//! recorded at time t holds the state and controller output at t.
//!
//! Hooks (issue 13): each period first applies the `[disturbance]` schedule due at t
//! ([`DisturbanceSchedule`]) and gives the allocator the rotors it knows healthy (a detected
//! `[[disturbance.rotor_failure]]`); [`StabilityMonitor`] counts saturated allocations and stops the run
//! at the first broken stability bound (`docs/scenarios.md`).
//!
//! With `[sensors] ekf = true` ([`Onboard`], submodule `onboard`) the controller flies on the
//! onboard EKF's estimate of the plant's sensor samples instead of the true state; the recorded
//! state and tracking errors stay the truth's (what the vehicle did), and `summary.json` gains an
//! `estimation` block (estimate against truth).
//!
//! Each step's [`Tick`] (submodule `tick`) goes to the recorder ([`Recording::On`]): statistics
//! of every step, the full row only at `output.record_rate_hz` and for the last step; files are
//! written by the caller after the loop. Other per-step observers hook in where the tick is made.

use crate::headless::control::{core_stack_from_scenario, scalar, SETTLING_BAND};
use crate::headless::error::RunError;
use crate::headless::output::{EnvSample, Recorder, Row, RunInfo, Summary};
use crate::headless::scenario::{
    DisturbanceSchedule, Scenario, ScenarioError, TimeLaw, TrajectoryKind,
};
use crate::headless::stability::{torque_warning, StabilityMonitor};
use crate::physics::core::CoreAllocator;
use crate::physics::plant::Plant;
use firmware::control::stack::ControlOutput;
use firmware::control::ControllerKind;
use firmware::so3::{rot_from_axis_angle, rot_from_euler_zyx};
use firmware::state::{VehicleState, Wrench};
use firmware::trajectory::{FlatOutput, LineTrajectory, TimeLaw as FwTimeLaw};
use firmware::Vec3;
use std::time::Instant;

mod onboard;
#[cfg(test)]
mod tests;
mod tick;

pub use onboard::{Onboard, MAX_PREFLIGHT_S};
pub use tick::Tick;

/// A run is declared diverged (and stopped) when the position error exceeds this, m.
const DIVERGED_POSITION_ERROR_M: f64 = 1e3;

/// What a headless run produces.
pub struct RunResult {
    /// Every recorded sample.
    pub recorder: Recorder,
    /// The statistics written to `summary.json`.
    pub summary: Summary,
    /// The onboard estimate at every controller step (`[sensors] ekf = true`; empty otherwise).
    pub estimates: Vec<VehicleState>,
    /// Why the run stopped early: a controller could not go on (the RPY singularity) or a
    /// stability bound was broken (`summary.unstable_reason`); `summary.stable` is then false.
    pub failure: Option<String>,
}

/// The reference of a scenario as a function of time.
pub enum Reference {
    /// Hold a pose.
    Hover(FlatOutput),
    /// A straight line with a polynomial time law.
    Line(LineTrajectory),
    /// Any flat-output function of time (used by `octolink compare` for its circle).
    Custom(Box<dyn Fn(f64) -> FlatOutput + Send + Sync>),
}

impl Reference {
    /// From the `[trajectory]` table.
    pub fn from_scenario(sc: &Scenario) -> Self {
        let t = &sc.trajectory;
        let start = Vec3::from(t.start_ned_m);
        match t.kind {
            TrajectoryKind::Hover => {
                Reference::Hover(FlatOutput::hover(start, t.start_yaw_deg.to_radians()))
            }
            TrajectoryKind::LineQuintic => Reference::Line(LineTrajectory {
                start_ned_m: start,
                end_ned_m: Vec3::from(t.end_ned_m),
                start_yaw_rad: t.start_yaw_deg.to_radians(),
                end_yaw_rad: t.end_yaw_deg.to_radians(),
                duration_s: t.duration_s,
                law: match t.time_law {
                    TimeLaw::Quintic => FwTimeLaw::Quintic,
                    TimeLaw::Septic => FwTimeLaw::Septic,
                },
            }),
        }
    }

    /// Flat outputs at `t_s`.
    pub fn sample(&self, t_s: f64) -> FlatOutput {
        match self {
            Reference::Hover(f) => *f,
            Reference::Line(l) => l.sample(t_s),
            Reference::Custom(f) => f(t_s),
        }
    }
}

/// The plant's initial state: the reference's start, displaced by the scenario's initial errors.
pub fn initial_state(sc: &Scenario, reference: &FlatOutput) -> VehicleState {
    let p = &sc.plant;
    let axis = Vec3::from(p.initial_attitude_error_axis);
    let axis = if axis.norm() > 0.0 {
        axis.normalize()
    } else {
        Vec3::x()
    };
    let rot = rot_from_euler_zyx(0.0, 0.0, reference.yaw_rad)
        * rot_from_axis_angle(&axis, p.initial_attitude_error_deg.to_radians());
    VehicleState {
        pos_ned_m: reference.pos_ned_m + Vec3::from(p.initial_position_error_ned_m),
        vel_ned_m_s: Vec3::zeros(),
        rot_frd_to_ned: rot,
        rate_frd_rad_s: Vec3::zeros(),
    }
}

fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Ground/ceiling effect and contact of the plant now (the effect as the rotors produce it at
/// the speeds of the last step).
pub fn env_sample(plant: &Plant) -> EnvSample {
    let effect = plant.proximity_wrench();
    EnvSample {
        rotor_gain: plant.proximity_gains(),
        effect_thrust_n: effect.thrust_n,
        effect_torque_frd_nm: arr(&effect.torque_frd_nm),
        gear_height_m: plant.gear_height_m(),
        on_ground: plant.on_ground(),
    }
}

/// Run `scenario` to completion (or until it diverges).
pub fn run_scenario(sc: &Scenario) -> Result<RunResult, RunError> {
    run_scenario_with(sc, Reference::from_scenario(sc))
}

/// Whether the loop feeds the recorder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Recording {
    /// Statistics of every step and rows at `record_rate_hz` (`octolink run`).
    On,
    /// Nothing recorded (the summary is empty but for the wall time): the loop's floor, for
    /// `octolink bench`.
    Off,
}

/// Run `scenario` with `reference` instead of its `[trajectory]` (the initial state is still the
/// reference's start displaced by the scenario's initial errors).
pub fn run_scenario_with(sc: &Scenario, reference: Reference) -> Result<RunResult, RunError> {
    run_scenario_recording(sc, reference, Recording::On)
}

/// [`run_scenario_with`], with the recorder on or off.
pub fn run_scenario_recording(
    sc: &Scenario,
    reference: Reference,
    recording: Recording,
) -> Result<RunResult, RunError> {
    let record = recording == Recording::On;
    let nominal = sc.vehicle_airframe()?;
    // Controller (controller.kind) and momentum-based estimator: firmware::control::ControlStack
    // of the core controller.scalar picks (physics::core converts at the boundary).
    let mut stack = core_stack_from_scenario(sc).map_err(RunError::Control)?;
    let mut failure: Option<String> = None;
    let mut allocator = CoreAllocator::new(scalar(sc), &nominal).map_err(|e| {
        ScenarioError::invalid(
            "controller.scalar",
            format!("the f32 core refuses vehicle.airframe rounded to f32: {e:?}"),
        )
    })?;
    let params = sc.plant_params()?;
    let record_env = params.environment.has_surfaces();

    let x0 = initial_state(sc, &reference.sample(0.0));
    let mut plant = Plant::new(params, x0)?;
    let dt_c = sc.controller_dt_s();
    let dt_p = sc.physics_dt_s();
    let substeps = sc.physics_substeps();
    let steps = (sc.duration_s / dt_c).round() as usize;
    let capacity = if record { steps + 1 } else { 0 };
    let mut recorder = Recorder::with_capacity(sc.record_decimation(), capacity, dt_c);
    // The onboard EKF (`[sensors] ekf = true`), after its pre-flight at the initial pose.
    let mut onboard = Onboard::new(sc, &plant, dt_c, steps);
    let n = nominal.rotor_count();
    let mut diverged = false;
    // Disturbances and rotor failures due at t; the stability bounds (docs/scenarios.md).
    let mut schedule = DisturbanceSchedule::new(sc);
    let mut monitor = StabilityMonitor::default();
    let mut unstable_reason: Option<String> = None;
    // Only the RPY controllers can fail (their singularity); the run then ends on the step
    // before, whose row must be at hand.
    let may_fail = record && stack.kind() != ControllerKind::Geometric;
    let mut previous_row: Option<Row> = None;

    let started = Instant::now();
    for k in 0..=steps {
        let t = k as f64 * dt_c;
        schedule.apply(&mut plant, t)?;
        allocator.set_mask(schedule.known_healthy_mask(t, nominal.rotor_count()));
        let reference_t = reference.sample(t);
        let state = plant.state();
        // What the controller flies on: the truth, or the onboard estimate.
        let flown = onboard.as_mut().map(|o| o.step(t, &plant));
        // Borrowed from the result: no copy of the output per step.
        let result = stack.step(flown.as_ref().unwrap_or(&state), &reference_t);
        let out = match &result {
            Ok(out) => out,
            Err(e) => {
                failure = Some(format!("t = {t:.3} s: {e}"));
                unstable_reason.clone_from(&failure);
                diverged = true;
                if let Some(row) = previous_row {
                    recorder.finish(row);
                }
                break;
            }
        };
        // On the estimate, the recorded tracking errors are the truth's: e_p = p - p_d, e_v alike.
        let out_true;
        let out = match &flown {
            Some(e) => {
                out_true = ControlOutput {
                    pos_err_ned_m: out.pos_err_ned_m + state.pos_ned_m - e.pos_ned_m,
                    vel_err_ned_m_s: out.vel_err_ned_m_s + state.vel_ned_m_s - e.vel_ned_m_s,
                    ..*out
                };
                &out_true
            }
            None => out,
        };
        let allocation = (!sc.plant.ideal_actuators).then(|| allocator.allocate(&out.wrench));
        let omega_cmd = allocation.as_ref().map(|a| a.omega_rad_s);
        monitor.observe_allocation(allocation.as_ref());
        // What the rotors produce over this period, for the estimator: the allocated wrench, or
        // with motor lag the mean of what the rotor speeds give at both ends of the period.
        let lagged = allocation.is_some() && sc.plant.motor_time_constant_s > 0.0;
        let produced_start = lagged.then(|| allocator.wrench_of(&plant.rotor_speeds_rad_s()));
        stack.set_produced(allocation.as_ref().map_or(out.wrench, |a| a.produced));
        // The per-step observation: the recorder's statistics now, the full row only when kept.
        let rotor_omega_rad_s = omega_cmd.unwrap_or_else(|| plant.rotor_speeds_rad_s());
        let env = record_env.then(|| env_sample(&plant));
        let tick = Tick {
            time_s: t,
            state: &state,
            pos_des_ned_m: &reference_t.pos_ned_m,
            out,
            rotor_omega_rad_s: &rotor_omega_rad_s,
            rotor_count: n,
            env: env.as_ref(),
        };
        if record {
            recorder.push_step(&tick.sample(), || tick.row());
        }
        let e_p = out.pos_err_ned_m.norm();
        let reason = monitor
            .observe(t, &out.pos_err_ned_m, &state.rot_frd_to_ned)
            .or_else(|| {
                (e_p.is_nan() || e_p >= DIVERGED_POSITION_ERROR_M)
                    .then(|| format!("t = {t:.3} s: position error {e_p} m"))
            });
        if reason.is_some() {
            unstable_reason = reason;
            diverged = true;
        }
        if diverged || k == steps {
            if record {
                recorder.finish(tick.row());
            }
            break;
        }
        if may_fail {
            previous_row = Some(tick.row());
        }
        for _ in 0..substeps {
            match &omega_cmd {
                Some(w) => plant.step(w, dt_p),
                None => plant.step_wrench(&out.wrench, dt_p),
            }
        }
        if let Some(start) = produced_start {
            let end = allocator.wrench_of(&plant.rotor_speeds_rad_s());
            stack.set_produced(Wrench {
                thrust_n: 0.5 * (start.thrust_n + end.thrust_n),
                torque_frd_nm: (start.torque_frd_nm + end.torque_frd_nm) * 0.5,
            });
        }
    }
    let wall = started.elapsed().as_secs_f64();
    let est = stack.has_estimator().then(|| stack.estimate());
    let info = RunInfo {
        scenario: sc.display_name().to_string(),
        wall_time_s: wall,
        diverged,
        estimated_force_n: est.map(|e| arr(&e.force_ned_n)),
        estimated_torque_nm: est.map(|e| arr(&e.torque_rpy_nm)),
        estimated_mass_kg: stack.estimated_mass_kg(),
        estimator_settling_time_s: est.and_then(|_| {
            let (rel, f, t) = SETTLING_BAND;
            recorder.estimator_settling_time_s(rel, f, t)
        }),
        unstable_reason: unstable_reason.clone(),
        saturated_fraction: monitor.saturated_fraction(),
        true_mass_kg: plant.true_mass_kg(),
        warnings: torque_warning(sc).into_iter().collect(),
        estimation: onboard.as_ref().map(|o| o.summary(sc)),
    };
    let summary = recorder.summary(&info);
    Ok(RunResult {
        recorder,
        summary,
        estimates: onboard.map(Onboard::into_trace).unwrap_or_default(),
        failure: failure.or(unstable_reason),
    })
}
