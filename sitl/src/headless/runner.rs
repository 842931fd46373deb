//! Headless scenario runner: the closed loop of `octolink run`, stepping as fast as the CPU allows.
//!
//! Per controller period: sample the reference, run the controller on the plant's true state,
//! allocate to rotor speeds (or, with `plant.ideal_actuators`, apply the commanded wrench directly as
//! the seed's Simulink model does), and hold that command for `physics_substeps` plant steps. The row
//! recorded at time t holds the state and controller output at t.

use crate::headless::control::{stack_from_scenario, SETTLING_BAND};
use crate::headless::error::RunError;
use crate::headless::output::{EnvSample, Recorder, Row, RunInfo, StepSample, Summary};
use crate::headless::scenario::{Scenario, TimeLaw, TrajectoryKind};
use crate::physics::plant::Plant;
use firmware::airframe::MAX_ROTORS;
use firmware::allocation::Allocator;
use firmware::control::stack::{ControlOutput, Controller};
use firmware::so3::{euler_zyx, rot_from_axis_angle, rot_from_euler_zyx};
use firmware::state::{VehicleState, Wrench};
use firmware::trajectory::{FlatOutput, LineTrajectory, TimeLaw as FwTimeLaw};
use firmware::Vec3;
use std::time::Instant;

/// A run is declared diverged (and stopped) when the position error exceeds this, m.
const DIVERGED_POSITION_ERROR_M: f64 = 1e3;

/// What a headless run produces.
pub struct RunResult {
    /// Every recorded sample.
    pub recorder: Recorder,
    /// The statistics written to `summary.json`.
    pub summary: Summary,
    /// Why the run stopped early when a controller could not go on (the RPY singularity);
    /// `summary.stable` is then false.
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

/// What one controller step of the loop produced, borrowed from the loop: the input of the
/// recorder (and of any other per-step observer). Frames and units as in [`Row`].
#[derive(Clone, Copy, Debug)]
pub struct Tick<'a> {
    /// Simulated time, s.
    pub time_s: f64,
    /// The plant's true state the controller ran on.
    pub state: &'a VehicleState,
    /// Desired position, world NED, m.
    pub pos_des_ned_m: &'a Vec3,
    /// The controller's output (wrench, errors, estimate).
    pub out: &'a ControlOutput,
    /// Commanded rotor speeds in motor order, rad/s (the plant's speeds with ideal actuators).
    pub rotor_omega_rad_s: &'a [f64; MAX_ROTORS],
    /// Valid entries of `rotor_omega_rad_s`.
    pub rotor_count: usize,
    /// Ground/ceiling effect and contact (runs with environment surfaces).
    pub env: Option<&'a EnvSample>,
}

impl Tick<'_> {
    /// The recorded row (computes the Euler angles: only for the rows the recorder keeps).
    pub fn row(&self) -> Row {
        let (s, o) = (&self.state, &self.out);
        let est = o.estimate.unwrap_or_default();
        Row {
            time_s: self.time_s,
            pos_ned_m: arr(&s.pos_ned_m),
            pos_des_ned_m: arr(self.pos_des_ned_m),
            pos_err_m: arr(&o.pos_err_ned_m),
            vel_err_m_s: arr(&o.vel_err_ned_m_s),
            euler_rpy_rad: arr(&euler_zyx(&s.rot_frd_to_ned)),
            att_err: arr(&o.att_err),
            rate_frd_rad_s: arr(&s.rate_frd_rad_s),
            rate_err_rad_s: arr(&o.rate_err_frd_rad_s),
            thrust_n: o.wrench.thrust_n,
            torque_frd_nm: arr(&o.wrench.torque_frd_nm),
            rotor_omega_rad_s: *self.rotor_omega_rad_s,
            rotor_count: self.rotor_count,
            est_force_n: arr(&est.force_ned_n),
            est_torque_nm: arr(&est.torque_rpy_nm),
            env: self.env.copied(),
        }
    }

    /// The statistics of this step, with `finite` exactly as [`Row::all_finite`] of
    /// [`Tick::row`] says, without computing the Euler angles.
    #[inline]
    pub fn sample(&self) -> StepSample<'_> {
        let o = &self.out;
        StepSample {
            time_s: self.time_s,
            pos_err_m: arr(&o.pos_err_ned_m),
            vel_err_m_s: arr(&o.vel_err_ned_m_s),
            att_err: arr(&o.att_err),
            rate_err_rad_s: arr(&o.rate_err_frd_rad_s),
            thrust_n: o.wrench.thrust_n,
            finite: self.all_finite(),
            env: self.env,
        }
    }

    #[inline]
    fn all_finite(&self) -> bool {
        let (s, o) = (&self.state, &self.out);
        // x * 0 is 0 for finite x and NaN otherwise; a sum of those is NaN iff one is (no
        // overflow, no branch per value).
        let zero = |v: &Vec3| v * 0.0;
        let mut vectors = zero(&s.pos_ned_m)
            + zero(self.pos_des_ned_m)
            + zero(&o.pos_err_ned_m)
            + zero(&o.vel_err_ned_m_s)
            + zero(&o.att_err)
            + zero(&s.rate_frd_rad_s)
            + zero(&o.rate_err_frd_rad_s)
            + zero(&o.wrench.torque_frd_nm);
        if let Some(est) = &o.estimate {
            vectors += zero(&est.force_ned_n) + zero(&est.torque_rpy_nm);
        }
        let rotors = self.rotor_omega_rad_s[..self.rotor_count.min(MAX_ROTORS)]
            .iter()
            .fold(0.0, |acc, w| acc + w * 0.0);
        // The Euler angles (so3::euler_zyx) are NaN exactly when one of the entries they read is
        // NaN (asin of the clamped (2,0), atan2 of (2,1)/(2,2) and (1,0)/(0,0)); an infinite
        // entry gives finite angles, so only NaN counts here.
        let r = &s.rot_frd_to_ned;
        let euler_nan = r[(2, 0)].is_nan()
            | r[(2, 1)].is_nan()
            | r[(2, 2)].is_nan()
            | r[(1, 0)].is_nan()
            | r[(0, 0)].is_nan();
        let scalars = self.time_s * 0.0 + o.wrench.thrust_n * 0.0 + rotors;
        let env_finite = self.env.is_none_or(|e| {
            e.rotor_gain[..self.rotor_count.min(MAX_ROTORS)]
                .iter()
                .copied()
                .chain([e.effect_thrust_n])
                .chain(e.effect_torque_frd_nm)
                .chain(e.gear_height_m)
                .all(f64::is_finite)
        });
        (vectors.sum() + scalars) == 0.0 && !euler_nan && env_finite
    }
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
    // Controller (controller.kind) and momentum-based estimator: firmware::control::ControlStack.
    let mut stack = stack_from_scenario(sc).map_err(RunError::Control)?;
    let mut failure: Option<String> = None;
    let allocator = Allocator::new(&nominal);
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
    let n = nominal.rotor_count();
    let mut diverged = false;
    // Only the RPY controllers can fail (their singularity); the run then ends on the step
    // before, whose row must be at hand.
    let may_fail = record && !matches!(stack.controller, Controller::Geometric(_));
    let mut previous_row: Option<Row> = None;

    let started = Instant::now();
    for k in 0..=steps {
        let t = k as f64 * dt_c;
        let reference_t = reference.sample(t);
        let state = plant.state();
        // Borrowed from the result: no copy of the output per step.
        let result = stack.step(&state, &reference_t);
        let out = match &result {
            Ok(out) => out,
            Err(e) => {
                failure = Some(format!("t = {t:.3} s: {e}"));
                diverged = true;
                if let Some(row) = previous_row {
                    recorder.finish(row);
                }
                break;
            }
        };
        let allocation = (!sc.plant.ideal_actuators).then(|| allocator.allocate(&out.wrench));
        let omega_cmd = allocation.as_ref().map(|a| a.omega_rad_s);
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
        diverged = e_p.is_nan() || e_p >= DIVERGED_POSITION_ERROR_M;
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
    };
    let summary = recorder.summary(&info);
    Ok(RunResult {
        recorder,
        summary,
        failure,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use firmware::control::estimator::WrenchEstimate;

    /// `Tick::sample` says "finite" exactly when the row it would build is all finite, for a NaN
    /// or an infinity in each input, without computing the Euler angles.
    #[test]
    fn tick_finiteness_matches_its_row() {
        let state = VehicleState::at_rest(Vec3::new(0.1, -0.2, -1.0));
        let out = ControlOutput {
            wrench: Wrench {
                thrust_n: 14.7,
                torque_frd_nm: Vec3::new(0.01, 0.0, -0.02),
            },
            pos_err_ned_m: Vec3::new(1e-3, 0.0, 0.0),
            vel_err_ned_m_s: Vec3::zeros(),
            att_err: Vec3::zeros(),
            rate_err_frd_rad_s: Vec3::zeros(),
            estimate: Some(WrenchEstimate::default()),
        };
        let omega = [500.0; MAX_ROTORS];
        let env = EnvSample {
            gear_height_m: Some(0.3),
            ..EnvSample::default()
        };
        let pos_des = Vec3::new(0.0, 0.0, -1.0);
        let check = |s: &VehicleState, o: &ControlOutput, w: &[f64; MAX_ROTORS], e: &EnvSample| {
            let tick = Tick {
                time_s: 0.5,
                state: s,
                pos_des_ned_m: &pos_des,
                out: o,
                rotor_omega_rad_s: w,
                rotor_count: 4,
                env: Some(e),
            };
            (tick.sample().finite, tick.row().all_finite())
        };
        assert_eq!(check(&state, &out, &omega, &env), (true, true));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for i in 0..9 {
                let mut s = state;
                s.rot_frd_to_ned[i] = bad;
                let (fast, row) = check(&s, &out, &omega, &env);
                assert_eq!(fast, row, "rot[{i}] = {bad}");
            }
            let mut s = state;
            s.rate_frd_rad_s.y = bad;
            assert_eq!(check(&s, &out, &omega, &env), (false, false));
            let mut o = out;
            o.wrench.thrust_n = bad;
            assert_eq!(check(&state, &o, &omega, &env), (false, false));
            let mut o = out;
            o.estimate = Some(WrenchEstimate {
                torque_rpy_nm: Vec3::new(0.0, bad, 0.0),
                ..WrenchEstimate::default()
            });
            assert_eq!(check(&state, &o, &omega, &env), (false, false));
            let mut w = omega;
            w[3] = bad;
            assert_eq!(check(&state, &out, &w, &env), (false, false));
            // Beyond rotor_count: ignored, as in the row.
            let mut w = omega;
            w[4] = bad;
            assert_eq!(check(&state, &out, &w, &env), (true, true));
            let mut e = env;
            e.gear_height_m = Some(bad);
            assert_eq!(check(&state, &out, &omega, &e), (false, false));
        }
    }

    /// With recording off the loop runs the same flight and records nothing.
    #[test]
    fn recording_off_records_nothing() {
        let text = include_str!("../../../scenarios/seed/ex5-geometric.toml")
            .replace("duration_s = 20.0", "duration_s = 1.0");
        let sc = Scenario::from_toml_str(&text).expect("scenario");
        let off = run_scenario_recording(&sc, Reference::from_scenario(&sc), Recording::Off)
            .expect("runs");
        assert_eq!(off.recorder.len(), 0);
        assert_eq!(off.recorder.rows().len(), 0);
        assert!(off.summary.wall_time_s > 0.0);
        let on = run_scenario(&sc).expect("runs");
        assert_eq!(on.summary.samples, 1001);
        assert_eq!(on.recorder.rows().len(), 101);
    }
}
