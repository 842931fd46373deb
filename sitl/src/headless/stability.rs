//! Whether a headless run stayed stable, and why not; the share of ticks the allocation
//! saturated; and the load-time warning when the attitude gains demand more torque than the rotors
//! have. Definitions (the contract of `"stable"` in `summary.json`, `docs/scenarios.md`):
//!
//! - **Position bound**: `||e_p(t)|| <= 1 m + 10 ||e_p(0)||` at every controller step.
//! - **Attitude bound**: for a run that starts with a tilt (angle between body z and world down,
//!   `acos(R_33)`) within 90 deg, the tilt never exceeds 90 deg: the vehicle never goes past its
//!   side. A run that starts further tilted (a recovery from upside down) has no attitude bound,
//!   only the position bound: the geometric recovery from 150 deg swings through level and
//!   back to 91 deg before it settles (`scenarios/recovery-150deg.toml`), a good recovery.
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
/// The attitude error at which the load-time torque check is made, deg.
pub const TORQUE_CHECK_ERROR_DEG: f64 = 10.0;
/// An allocation counts as saturated when an unallocated component exceeds this (N or N m).
const UNALLOCATED_TOLERANCE: f64 = 1e-6;

/// Watches a run step by step.
#[derive(Clone, Debug, Default)]
pub struct StabilityMonitor {
    position_bound_m: Option<f64>,
    /// The run started within the tilt limit: the attitude bound applies.
    upright_start: Option<bool>,
    ticks: u64,
    saturated_ticks: u64,
}

/// Tilt, rad: angle between body z (`R e3`) and world down.
fn tilt_rad(rot_frd_to_ned: &Mat3) -> f64 {
    rot_frd_to_ned[(2, 2)].clamp(-1.0, 1.0).acos()
}

impl StabilityMonitor {
    /// Checks the step at `t_s` (position error world NED, m; attitude FRD -> NED). The first
    /// call fixes the position bound. Returns why the run is unstable, if it is.
    pub fn observe(
        &mut self,
        t_s: f64,
        pos_err_ned_m: &Vec3,
        rot_frd_to_ned: &Mat3,
    ) -> Option<String> {
        let e = pos_err_ned_m.norm();
        // cos(tilt) = R33: the bound is checked on the cosine (acos is decreasing), so the angle
        // itself (an acos, ~80 instructions) is computed only for the message.
        let cos_tilt = rot_frd_to_ned[(2, 2)];
        if !e.is_finite() || !cos_tilt.is_finite() {
            return Some(format!(
                "t = {t_s:.3} s: non-finite position error or attitude"
            ));
        }
        let e_max = *self
            .position_bound_m
            .get_or_insert(POSITION_SLACK_M + POSITION_FACTOR * e);
        let cos_tilt_max = TILT_LIMIT_DEG.to_radians().cos();
        if e > e_max {
            return Some(format!(
                "t = {t_s:.3} s: position error {e:.3} m above the bound {e_max:.3} m \
                 (1 m + 10 x the initial error)"
            ));
        }
        let bounded = *self.upright_start.get_or_insert(cos_tilt >= cos_tilt_max);
        if bounded && cos_tilt < cos_tilt_max {
            return Some(format!(
                "t = {t_s:.3} s: tilt {:.1} deg past {TILT_LIMIT_DEG} deg",
                tilt_rad(rot_frd_to_ned).to_degrees()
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

/// The axes (0 roll, 1 pitch, 2 yaw, body FRD) where the attitude gain `kr_nm` (N m per unit
/// of `||e_R||`) at a [`TORQUE_CHECK_ERROR_DEG`] error, `kr sin(10 deg)`, asks more torque than
/// [`max_torque_frd_nm`] of `airframe` gives: `(axis, demanded N m, available N m)`. Also for the
/// SITL vehicle (its `OCT_KR_*` gains); empty when the rotors suffice.
pub fn torque_shortfall(airframe: &Airframe, kr_nm: &Vec3) -> Vec<(usize, f64, f64)> {
    let have = max_torque_frd_nm(airframe);
    let want = kr_nm * TORQUE_CHECK_ERROR_DEG.to_radians().sin();
    (0..3)
        .filter(|&k| want[k] > have[k])
        .map(|k| (k, want[k], have[k]))
        .collect()
}

/// The load-time warning of a scenario with rotors: [`torque_shortfall`] of `controller.kr` on
/// the nominal airframe (the hierarchical and passivity laws scale `kr / I` back by `I`: the same
/// torque near hover). `None` with ideal actuators or enough torque.
pub fn torque_warning(sc: &Scenario) -> Option<String> {
    if sc.plant.ideal_actuators {
        return None;
    }
    let airframe = sc.vehicle_airframe().ok()?;
    let axes = ["roll", "pitch", "yaw"];
    let short: Vec<String> = torque_shortfall(&airframe, &Vec3::from(sc.controller.kr))
        .into_iter()
        .map(|(k, want, have)| format!("{} {want:.2} N m > {have:.2} N m", axes[k]))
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

#[cfg(test)]
mod tests {
    use super::*;
    use firmware::airframe::Airframe;

    #[test]
    fn quad_x_torque_limits_follow_its_geometry() {
        let a = Airframe::quad_x();
        let t = max_torque_frd_nm(&a);
        let c_t = a.rotors()[0].c_t;
        let span = a.omega_max_rad_s.powi(2) - a.omega_min_rad_s.powi(2);
        // Roll arm |y| = 0.22 m, pitch arm |x| = 0.13 m, yaw c_Q = 0.06 m c_T; four rotors.
        assert!((t.x - 4.0 * 0.22 * c_t * span / 2.0).abs() < 1e-9, "{t}");
        assert!((t.y - 4.0 * 0.13 * c_t * span / 2.0).abs() < 1e-9, "{t}");
        assert!((t.z - 4.0 * 0.06 * c_t * span / 2.0).abs() < 1e-9, "{t}");
    }

    #[test]
    fn seed_gains_fall_short_on_quad_rotors_and_sitl_gains_do_not() {
        let a = Airframe::quad_x();
        let short = torque_shortfall(&a, &Vec3::new(100.0, 100.0, 100.0));
        assert_eq!(short.iter().map(|s| s.0).collect::<Vec<_>>(), vec![0, 1, 2]);
        assert!((short[0].1 - 100.0 * 10f64.to_radians().sin()).abs() < 1e-12);
        assert!(torque_shortfall(&a, &Vec3::new(2.9, 2.9, 0.88)).is_empty());
        // An octo has more roll and yaw torque than a quad with the same rotors.
        let o = max_torque_frd_nm(&Airframe::preset("octo-x").unwrap());
        let q = max_torque_frd_nm(&a);
        assert!(o.x > q.x && o.z > q.z);
    }

    #[test]
    fn bounds_follow_the_initial_error_and_tilt() {
        let level = Mat3::identity();
        let mut m = StabilityMonitor::default();
        assert_eq!(m.observe(0.0, &Vec3::new(0.1, 0.0, 0.0), &level), None);
        // Bound 1 m + 10 x 0.1 m = 2 m.
        assert_eq!(m.observe(1.0, &Vec3::new(1.99, 0.0, 0.0), &level), None);
        let why = m.observe(2.0, &Vec3::new(2.01, 0.0, 0.0), &level).unwrap();
        assert!(
            why.contains("t = 2.000 s") && why.contains("2.000 m"),
            "{why}"
        );
        // Tilt: 95 deg is past 90 for a level start ...
        let tilted = |deg: f64| firmware::so3::rot_from_axis_angle(&Vec3::x(), deg.to_radians());
        let mut m = StabilityMonitor::default();
        assert_eq!(m.observe(0.0, &Vec3::zeros(), &level), None);
        assert!(m
            .observe(0.1, &Vec3::zeros(), &tilted(95.0))
            .unwrap()
            .contains("tilt"));
        // ... but a recovery from 150 deg has only the position bound.
        let mut m = StabilityMonitor::default();
        assert_eq!(m.observe(0.0, &Vec3::zeros(), &tilted(150.0)), None);
        assert_eq!(m.observe(0.1, &Vec3::zeros(), &tilted(170.0)), None);
        assert_eq!(m.observe(0.2, &Vec3::zeros(), &tilted(10.0)), None);
        assert_eq!(m.observe(0.3, &Vec3::zeros(), &tilted(91.0)), None);
        assert!(m.observe(0.4, &Vec3::new(0.0, 0.0, 1.5), &level).is_some());
        let mut m = StabilityMonitor::default();
        let nan = Vec3::new(f64::NAN, 0.0, 0.0);
        assert!(m.observe(0.0, &nan, &level).unwrap().contains("non-finite"));
    }

    #[test]
    fn saturated_fraction_counts_short_allocations() {
        let a = Airframe::quad_x();
        let alloc = firmware::allocation::Allocator::new(&a);
        let mut m = StabilityMonitor::default();
        assert_eq!(m.saturated_fraction(), 0.0);
        let hover = firmware::state::Wrench {
            thrust_n: 14.7,
            torque_frd_nm: Vec3::zeros(),
        };
        let too_much = firmware::state::Wrench {
            thrust_n: 14.7,
            torque_frd_nm: Vec3::new(10.0, 0.0, 0.0),
        };
        m.observe_allocation(Some(&alloc.allocate(&hover)));
        m.observe_allocation(Some(&alloc.allocate(&too_much)));
        m.observe_allocation(None);
        m.observe_allocation(Some(&alloc.allocate(&hover)));
        assert_eq!(m.saturated_fraction(), 0.25);
    }
}
