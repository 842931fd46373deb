//! `octolink compare`: the geometric, hierarchical and passivity-based controllers (seed Ex. 2)
//! side by side, on the seed vehicle with ideal actuators (the seed's Simulink model), at 1 kHz.
//!
//! Cases ([`Case`]):
//! - `ex5-seed-kv`: the seed's Ex. 5 line ([0,0,1] yaw 0 to [1,1,4] yaw 20 deg in 20 s, quintic)
//!   with the seed's gains, K_v = diag(1, 1, 20);
//! - `ex5`: the same line with K_v = [`COMPARE_KV`] (as every case below);
//! - `circle`: a fast horizontal circle, radius [`CIRCLE_RADIUS_M`], angular rate
//!   [`CIRCLE_RATE_RAD_S`] (centripetal 8.2 m/s^2: a 40 deg tilt), reached through a 3 s
//!   septic ramp of the rate, yaw 0, 20 s;
//! - `attitude-45`, `attitude-150`: hover at [0,0,1] starting 45 or 150 deg off about the
//!   horizontal axis [1, 1, 0] (roll, pitch and yaw all off), 10 s.
//!
//! Each case runs without disturbance ([`Disturbance::None`]) and with the Ex. 4 disturbances
//! (true mass 1.25 kg instead of 1.5, [0.5, 0.5, 0] N world force, 0.2 N m body yaw torque),
//! with the estimator (r = 1, p = 50) not fed back ([`Disturbance::Uncompensated`]) and fed back
//! ([`Disturbance::Compensated`]). Gains: the seed's K_p = diag(100,100,200), K_R, K_w, with the
//! horizontal velocity gain [`COMPARE_KV`] (see `docs/controller-comparison.md` for why not the
//! seed's K_v = 1).
//!
//! [`run_components`] repeats the compensated circle with one disturbance at a time.
//! [`write_outputs`] writes `comparison.md` (the table of `docs/controller-comparison.md`),
//! `comparison_components.md`, `comparison.csv` and one figure per case (`compare_<case>.png`).

//!
//! Submodule [`report`] (tables, CSV, figures). This module owns the cases, the reference of the
//! circle and the runs. May use [`crate::headless::runner`], [`crate::headless::progress`], [`crate::headless::scenario`],
//! [`crate::headless::output`], [`crate::headless::plot`] (through `report`) and `firmware` only.

pub mod report;

pub use report::{table_markdown, write_outputs};

use firmware::trajectory::{FlatOutput, TimeLaw};
use firmware::{Vec3, GRAVITY_M_S2};

use crate::headless::error::RunError;
use crate::headless::output::{norm, Row};
use crate::headless::progress::Progress;
use crate::headless::runner::{run_scenario_with, Reference};
use crate::headless::scenario::{ControllerKind, Scenario, TrajectoryKind};

/// Radius of the `circle` case, m.
pub const CIRCLE_RADIUS_M: f64 = 2.0;
/// Angular rate of the `circle` case after its ramp, rad/s (omega^2 R = g tan 40 deg).
pub const CIRCLE_RATE_RAD_S: f64 = 2.03;
/// Duration of the septic ramp of the circle's angular rate, s.
pub const CIRCLE_RAMP_S: f64 = 3.0;
/// Velocity gain of the comparison, N s/m per NED axis.
pub const COMPARE_KV: [f64; 3] = [20.0, 20.0, 20.0];

/// The three controllers.
pub const CONTROLLERS: [ControllerKind; 3] = [
    ControllerKind::Geometric,
    ControllerKind::Hierarchical,
    ControllerKind::Passivity,
];

/// A reference and initial condition of the comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    /// The seed's Ex. 5 line with the seed's K_v = diag(1, 1, 20).
    Ex5SeedKv,
    /// The seed's Ex. 5 line.
    Ex5,
    /// A fast circle with a 40 deg tilt.
    Circle,
    /// Hover from an initial attitude error of this many degrees about [1, 1, 0].
    AttitudeError(u32),
}

impl Case {
    /// All cases, in table order.
    pub const ALL: [Case; 5] = [
        Case::Ex5SeedKv,
        Case::Ex5,
        Case::Circle,
        Case::AttitudeError(45),
        Case::AttitudeError(150),
    ];

    /// Short name (file names, table).
    pub fn name(self) -> String {
        match self {
            Case::Ex5SeedKv => "ex5-seed-kv".into(),
            Case::Ex5 => "ex5".into(),
            Case::Circle => "circle".into(),
            Case::AttitudeError(deg) => format!("attitude-{deg}"),
        }
    }
}

/// Disturbance and compensation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Disturbance {
    /// Exact model, no external wrench; no estimator.
    None,
    /// Ex. 4 disturbances, estimator running but not fed back.
    Uncompensated,
    /// Ex. 4 disturbances, estimate fed back (`estimator.compensate = true`).
    Compensated,
    /// Only the Ex. 4 mass error (1.25 kg), compensated (see [`run_components`]).
    MassOnlyCompensated,
    /// Only the Ex. 4 force, compensated.
    ForceOnlyCompensated,
    /// Only the Ex. 4 torque, compensated.
    TorqueOnlyCompensated,
}

impl Disturbance {
    /// All variants, in table order.
    pub const ALL: [Disturbance; 3] = [
        Disturbance::None,
        Disturbance::Uncompensated,
        Disturbance::Compensated,
    ];

    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            Disturbance::None => "none",
            Disturbance::Uncompensated => "Ex.4, not compensated",
            Disturbance::Compensated => "Ex.4, compensated",
            Disturbance::MassOnlyCompensated => "Ex.4 mass error only, compensated",
            Disturbance::ForceOnlyCompensated => "Ex.4 force only, compensated",
            Disturbance::TorqueOnlyCompensated => "Ex.4 torque only, compensated",
        }
    }
}

/// Name of a controller kind as in scenario files.
pub fn controller_name(kind: ControllerKind) -> &'static str {
    match kind {
        ControllerKind::Geometric => "geometric",
        ControllerKind::Hierarchical => "hierarchical",
        ControllerKind::Passivity => "passivity",
    }
}

/// The circle's flat outputs at `t_s`: centre `start - [R, 0, 0]`, so it starts at `start`;
/// the phase th(t) has th' = w s(t/T) on the ramp (s the septic time law) and w after it.
pub fn circle_reference(
    start_ned_m: Vec3,
    radius_m: f64,
    rate_rad_s: f64,
    ramp_s: f64,
    t_s: f64,
) -> FlatOutput {
    let w = rate_rad_s;
    let (th, th1, th2, th3, th4) = if t_s <= 0.0 {
        (0.0, 0.0, 0.0, 0.0, 0.0)
    } else if t_s < ramp_s {
        let tau = t_s / ramp_s;
        let [s, s1, s2, s3, _] = TimeLaw::Septic.eval(tau);
        let t2 = tau * tau;
        let t5 = t2 * t2 * tau;
        // integral of the septic law from 0 to tau
        let big_s = t5 * (7.0 - 14.0 * tau + 10.0 * t2 - 2.5 * t2 * tau);
        (
            w * ramp_s * big_s,
            w * s,
            w * s1 / ramp_s,
            w * s2 / (ramp_s * ramp_s),
            w * s3 / (ramp_s * ramp_s * ramp_s),
        )
    } else {
        (w * ramp_s * 0.5 + w * (t_s - ramp_s), w, 0.0, 0.0, 0.0)
    };
    // z = R e^{i th}; derivatives by the chain rule, as complex numbers (re, im).
    let (c, s) = (th.cos(), th.sin());
    let rot = |re: f64, im: f64| {
        Vec3::new(
            radius_m * (re * c - im * s),
            radius_m * (re * s + im * c),
            0.0,
        )
    };
    let p = rot(1.0, 0.0);
    let v = rot(0.0, th1);
    let a = rot(-th1 * th1, th2);
    let j = rot(-3.0 * th1 * th2, th3 - th1 * th1 * th1);
    let sn = rot(
        th1.powi(4) - 4.0 * th1 * th3 - 3.0 * th2 * th2,
        th4 - 6.0 * th1 * th1 * th2,
    );
    let centre = start_ned_m - Vec3::new(radius_m, 0.0, 0.0);
    FlatOutput {
        pos_ned_m: centre + p,
        vel_ned_m_s: v,
        acc_ned_m_s2: a,
        jerk_ned_m_s3: j,
        snap_ned_m_s4: sn,
        yaw_rad: 0.0,
        yaw_rate_rad_s: 0.0,
        yaw_acc_rad_s2: 0.0,
    }
}

/// The scenario of one run (seed vehicle and gains but K_v = [`COMPARE_KV`], ideal actuators,
/// 1 kHz, every step recorded) and its reference.
pub fn scenario_for(kind: ControllerKind, case: Case, dist: Disturbance) -> (Scenario, Reference) {
    let mut sc = Scenario {
        name: Some(format!(
            "compare-{}-{}-{}",
            controller_name(kind),
            case.name(),
            match dist {
                Disturbance::None => "nominal",
                Disturbance::Uncompensated => "disturbed",
                Disturbance::Compensated => "compensated",
                Disturbance::MassOnlyCompensated => "mass-compensated",
                Disturbance::ForceOnlyCompensated => "force-compensated",
                Disturbance::TorqueOnlyCompensated => "torque-compensated",
            }
        )),
        ..Scenario::default()
    };
    sc.controller.kind = kind;
    if case != Case::Ex5SeedKv {
        sc.controller.kv = COMPARE_KV;
    }
    sc.plant.ideal_actuators = true;
    sc.output.record_rate_hz = sc.controller.rate_hz;
    match dist {
        Disturbance::None => {}
        _ => {
            let all = matches!(dist, Disturbance::Uncompensated | Disturbance::Compensated);
            if all || dist == Disturbance::MassOnlyCompensated {
                sc.plant.mass_kg = Some(1.25);
            }
            if all || dist == Disturbance::ForceOnlyCompensated {
                sc.plant.force_ned_n = [0.5, 0.5, 0.0];
            }
            if all || dist == Disturbance::TorqueOnlyCompensated {
                sc.plant.torque_frd_nm = [0.0, 0.0, 0.2];
            }
            sc.estimator.enabled = true;
            sc.estimator.order = 1;
            sc.estimator.pole = 50.0;
            sc.estimator.compensate = dist != Disturbance::Uncompensated;
        }
    }
    match case {
        Case::Ex5 | Case::Ex5SeedKv => {
            sc.duration_s = 20.0;
            let r = Reference::from_scenario(&sc);
            (sc, r)
        }
        Case::Circle => {
            sc.duration_s = 20.0;
            let start = Vec3::from(sc.trajectory.start_ned_m);
            let r = Reference::Custom(Box::new(move |t| {
                circle_reference(start, CIRCLE_RADIUS_M, CIRCLE_RATE_RAD_S, CIRCLE_RAMP_S, t)
            }));
            (sc, r)
        }
        Case::AttitudeError(deg) => {
            sc.duration_s = 10.0;
            sc.trajectory.kind = TrajectoryKind::Hover;
            sc.trajectory.start_yaw_deg = 0.0;
            sc.plant.initial_attitude_error_axis = [1.0, 1.0, 0.0];
            sc.plant.initial_attitude_error_deg = f64::from(deg);
            let r = Reference::from_scenario(&sc);
            (sc, r)
        }
    }
}

/// Figures of one run.
#[derive(Clone, Debug, PartialEq)]
pub struct CompareResult {
    /// Controller.
    pub controller: ControllerKind,
    /// Case.
    pub case: Case,
    /// Disturbance and compensation.
    pub disturbance: Disturbance,
    /// Finished without diverging or an RPY singularity.
    pub stable: bool,
    /// Why it stopped early, if it did.
    pub failure: Option<String>,
    /// max ||e_p||, m.
    pub max_position_error_m: f64,
    /// RMS ||e_p||, m.
    pub rms_position_error_m: f64,
    /// ||e_p|| at the end, m.
    pub final_position_error_m: f64,
    /// max ||e_R|| (seed eq. 57).
    pub max_attitude_error: f64,
    /// RMS ||e_R||.
    pub rms_attitude_error: f64,
    /// RMS of u_T - m g (m nominal), N.
    pub rms_thrust_deviation_n: f64,
    /// RMS ||tau_b||, N m.
    pub rms_torque_nm: f64,
    /// max ||tau_b||, N m.
    pub max_torque_nm: f64,
}

/// A run with its rows (for the figures).
#[derive(Clone, Debug)]
pub struct CompareRun {
    /// Figures.
    pub result: CompareResult,
    /// Every recorded row.
    pub rows: Vec<Row>,
}

/// Run one controller on one case.
pub fn run_one(
    kind: ControllerKind,
    case: Case,
    dist: Disturbance,
) -> Result<CompareRun, RunError> {
    let (sc, reference) = scenario_for(kind, case, dist);
    sc.validate()?;
    let run = run_scenario_with(&sc, reference)?;
    let rows: Vec<Row> = run.recorder.output_rows().copied().collect();
    let n = rows.len().max(1) as f64;
    let weight = sc.vehicle.mass_kg * GRAVITY_M_S2;
    let rms = |f: &dyn Fn(&Row) -> f64| (rows.iter().map(|r| f(r).powi(2)).sum::<f64>() / n).sqrt();
    let s = &run.summary;
    Ok(CompareRun {
        result: CompareResult {
            controller: kind,
            case,
            disturbance: dist,
            stable: s.stable,
            failure: run.failure.clone(),
            max_position_error_m: s.max_position_error_m,
            rms_position_error_m: s.rms_position_error_m,
            final_position_error_m: s.final_position_error_m,
            max_attitude_error: s.max_attitude_error,
            rms_attitude_error: rms(&|r| norm(&r.att_err)),
            rms_thrust_deviation_n: rms(&|r| r.thrust_n - weight),
            rms_torque_nm: rms(&|r| norm(&r.torque_frd_nm)),
            max_torque_nm: rows
                .iter()
                .map(|r| norm(&r.torque_frd_nm))
                .fold(0.0, f64::max),
        },
        rows,
    })
}

/// Runs of [`run_compare`] plus [`run_components`] (the total of their progress).
pub const RUNS: usize = Case::ALL.len() * Disturbance::ALL.len() * CONTROLLERS.len() + 3 * 3;

/// Every controller on every case and disturbance, one `progress` step per run.
pub fn run_compare(progress: &Progress) -> Result<Vec<CompareRun>, RunError> {
    let mut out = Vec::new();
    for case in Case::ALL {
        for dist in Disturbance::ALL {
            for kind in CONTROLLERS {
                out.push(run_one(kind, case, dist)?);
                progress.inc();
            }
        }
    }
    Ok(out)
}

/// The compensated circle with one Ex. 4 disturbance at a time, for every controller: which part
/// of the disturbance compensation leaves behind (the mass error; docs/controller-comparison.md).
pub fn run_components(progress: &Progress) -> Result<Vec<CompareRun>, RunError> {
    let mut out = Vec::new();
    for dist in [
        Disturbance::MassOnlyCompensated,
        Disturbance::ForceOnlyCompensated,
        Disturbance::TorqueOnlyCompensated,
    ] {
        for kind in CONTROLLERS {
            out.push(run_one(kind, Case::Circle, dist)?);
            progress.inc();
        }
    }
    progress.finish();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The circle's derivatives are consistent (central differences), it starts at rest at the
    /// start point, and its tilt after the ramp is 40 deg.
    #[test]
    fn circle_is_smooth_and_tilted() {
        let start = Vec3::new(0.0, 0.0, 1.0);
        let f = |t: f64| circle_reference(start, 2.0, 2.03, 3.0, t);
        let f0 = f(0.0);
        assert!((f0.pos_ned_m - start).norm() < 1e-12);
        assert!(f0.vel_ned_m_s.norm() < 1e-12 && f0.acc_ned_m_s2.norm() < 1e-12);
        let h = 1e-5;
        for t in [0.5, 1.5, 2.9, 3.1, 7.0] {
            let (a, b, m) = (f(t - h), f(t + h), f(t));
            assert!(((b.pos_ned_m - a.pos_ned_m) / (2.0 * h) - m.vel_ned_m_s).norm() < 1e-6);
            assert!(((b.vel_ned_m_s - a.vel_ned_m_s) / (2.0 * h) - m.acc_ned_m_s2).norm() < 1e-5);
            assert!(
                ((b.acc_ned_m_s2 - a.acc_ned_m_s2) / (2.0 * h) - m.jerk_ned_m_s3).norm() < 1e-4
            );
            assert!(
                ((b.jerk_ned_m_s3 - a.jerk_ned_m_s3) / (2.0 * h) - m.snap_ned_m_s4).norm() < 1e-3
            );
        }
        let a = f(10.0).acc_ned_m_s2.norm();
        let tilt = (a / GRAVITY_M_S2).atan().to_degrees();
        assert!((tilt - 40.0).abs() < 0.2, "tilt {tilt}");
        // Continuous across the end of the ramp.
        assert!((f(3.0 - 1e-9).pos_ned_m - f(3.0 + 1e-9).pos_ned_m).norm() < 1e-6);
    }
}
