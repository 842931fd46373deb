//! Whether a headless run stayed stable, and why not; the share of ticks the allocation
//! saturated; and the load-time warning when the attitude gains demand more torque than the rotors
//! have. Definitions (the contract of `"stable"` in `summary.json`, `docs/scenarios.md`):
//!
//! - **Position bound**: `||e_p(t)|| <= 1 m + 10 ||e_p(0)||` at every controller step.
//! - **Attitude bound**: the tilt (angle between body z and world down, `acos(R_33)`) never
//!   exceeds `max(90 deg, tilt(0) + 10 deg)`: the vehicle never goes past its side, and a run that
//!   starts tilted further (a recovery) must not tilt further still.
//! - Every recorded value finite.
//!
//! The first step that breaks a bound stops the run: `stable = false` with `unstable_reason`.
//! `saturated_fraction` = ticks whose allocation could not produce the requested wrench
//! (`|unallocated|` above 1e-6 N or N m) over all ticks (0 with ideal actuators).
//!
//! May use `firmware` (allocation, airframe, math) and [`crate::headless::scenario`] only.

use firmware::airframe::Airframe;
use firmware::allocation::Allocation;
use firmware::{Mat3, Vec3};

use crate::headless::scenario::Scenario;

/// Position bound: `POSITION_SLACK_M + POSITION_FACTOR x ||e_p(0)||`, m.
pub const POSITION_SLACK_M: f64 = 1.0;
/// See [`POSITION_SLACK_M`].
pub const POSITION_FACTOR: f64 = 10.0;
/// Tilt bound, deg (see the module doc).
pub const TILT_LIMIT_DEG: f64 = 90.0;
/// Margin over the initial tilt for runs that start tilted past [`TILT_LIMIT_DEG`], deg.
pub const TILT_MARGIN_DEG: f64 = 10.0;
/// The attitude error at which the load-time torque check is made, deg.
pub const TORQUE_CHECK_ERROR_DEG: f64 = 10.0;
/// An allocation counts as saturated when an unallocated component exceeds this (N or N m).
const UNALLOCATED_TOLERANCE: f64 = 1e-6;

/// Watches a run step by step.
#[derive(Clone, Debug, Default)]
pub struct StabilityMonitor {
    bounds: Option<(f64, f64)>,
    ticks: u64,
    saturated_ticks: u64,
}

/// Tilt, rad: angle between body z (`R e3`) and world down.
fn tilt_rad(rot_frd_to_ned: &Mat3) -> f64 {
    rot_frd_to_ned[(2, 2)].clamp(-1.0, 1.0).acos()
}

impl StabilityMonitor {
    /// Checks the step at `t_s` (position error world NED, m; attitude FRD -> NED). The first
    /// call fixes the bounds. Returns why the run is unstable, if it is.
    pub fn observe(
        &mut self,
        t_s: f64,
        pos_err_ned_m: &Vec3,
        rot_frd_to_ned: &Mat3,
    ) -> Option<String> {
        let e = pos_err_ned_m.norm();
        let tilt = tilt_rad(rot_frd_to_ned);
        if !e.is_finite() || !tilt.is_finite() {
            return Some(format!(
                "t = {t_s:.3} s: non-finite position error or attitude"
            ));
        }
        let (e_max, tilt_max) = *self.bounds.get_or_insert_with(|| {
            let tilt_lim = TILT_LIMIT_DEG
                .to_radians()
                .max(tilt + TILT_MARGIN_DEG.to_radians());
            (POSITION_SLACK_M + POSITION_FACTOR * e, tilt_lim)
        });
        if e > e_max {
            return Some(format!(
                "t = {t_s:.3} s: position error {e:.3} m above the bound {e_max:.3} m \
                 (1 m + 10 x the initial error)"
            ));
        }
        if tilt > tilt_max {
            return Some(format!(
                "t = {t_s:.3} s: tilt {:.1} deg past the bound {:.1} deg",
                tilt.to_degrees(),
                tilt_max.to_degrees()
            ));
        }
        None
    }

    /// Counts one controller tick and whether its allocation (`None`: ideal actuators) fell short.
    pub fn observe_allocation(&mut self, a: Option<&Allocation>) {
        self.ticks += 1;
        if let Some(a) = a {
            let u = &a.unallocated;
            let short = u.thrust_n.abs() > UNALLOCATED_TOLERANCE
                || u.torque_frd_nm.amax() > UNALLOCATED_TOLERANCE;
            if short {
                self.saturated_ticks += 1;
            }
        }
    }

    /// Saturated ticks over all ticks, in [0, 1] (0 before any tick).
    pub fn saturated_fraction(&self) -> f64 {
        if self.ticks == 0 {
            0.0
        } else {
            self.saturated_ticks as f64 / self.ticks as f64
        }
    }
}

/// The most torque the rotors of `a` give about each body axis FRD around mid thrust, N m:
/// half the range between all speeds that push one way at `omega_max` (the others at
/// `omega_min`) and the reverse: `sum_i |arm_i| (w_max^2 - w_min^2) / 2`, with arm `-y_i c_T`,
/// `x_i c_T`, `spin_i c_Q` (a column of G).
pub fn max_torque_frd_nm(a: &Airframe) -> Vec3 {
    let g = a.effectiveness();
    let span = a.omega_max_rad_s.powi(2) - a.omega_min_rad_s.powi(2);
    Vec3::from_fn(|axis, _| {
        (0..a.rotor_count())
            .map(|i| g[(axis + 1, i)].abs())
            .sum::<f64>()
            * span
            / 2.0
    })
}

/// The load-time warning of a scenario with rotors: the attitude gain `kr` (N m per unit of
/// `||e_R||`; the hierarchical and passivity laws give the same torque, `I (kr / I) e`) at a
/// [`TORQUE_CHECK_ERROR_DEG`] error demands `kr sin(10 deg)` about an axis, more than
/// [`max_torque_frd_nm`] of the nominal airframe. `None` with ideal actuators or enough torque.
pub fn torque_warning(sc: &Scenario) -> Option<String> {
    if sc.plant.ideal_actuators {
        return None;
    }
    let airframe = sc.vehicle_airframe().ok()?;
    let have = max_torque_frd_nm(&airframe);
    let e = TORQUE_CHECK_ERROR_DEG.to_radians().sin();
    let want = Vec3::from(sc.controller.kr) * e;
    let axes = ["roll", "pitch", "yaw"];
    let short: Vec<String> = (0..3)
        .filter(|&k| want[k] > have[k])
        .map(|k| format!("{} {:.2} N m > {:.2} N m", axes[k], want[k], have[k]))
        .collect();
    (!short.is_empty()).then(|| {
        format!(
            "controller.kr (with vehicle.inertia_kgm2 = {:?} kg m^2) demands more torque at a \
             {TORQUE_CHECK_ERROR_DEG} deg attitude error than the rotors of {} can give ({}); \
             expect saturation and possibly a flip",
            sc.vehicle.inertia_kgm2,
            sc.vehicle.airframe,
            short.join(", ")
        )
    })
}
