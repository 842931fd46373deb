//! The status of the filter each step: ESTIMATOR_STATUS flags and accuracies, sensor health,
//! convergence, the pre-flight checks (PX4 `estimatorCheck.cpp` texts) and the local position
//! validity with PX4's hysteresis (`checkPosVelValidity`: valid after 1 s of passing, invalid
//! at once; eph limit COM_POS_FS_EPH = 5 m, 2.5 times that while valid).

use super::ekf::{Ekf, I_P};
use super::fail::EstimatorFail;
use super::fuse_aux::HGT_FRESH_S;
use super::fuse_gps::gps_fail;
use super::status::flags;
use crate::fastmath::{max, min, FastNorm};
use crate::Real;
use nalgebra::ComplexField;

/// PX4 COM_POS_FS_EPH: largest eph for a valid local position, m (x 2.5 while valid).
pub const POS_FS_EPH_M: Real = 5.0;
/// PX4's probation before a position becomes valid again, s.
pub const POS_VALID_PROBATION_S: Real = 1.0;
/// Time constant of the pre-flight innovation low-pass, s.
const PREFLIGHT_TAU_S: Real = 1.0;
/// Pre-flight innovation limits: heading rad, horizontal velocity m/s, vertical velocity m/s,
/// horizontal position m, height m (PX4 `PreFlightChecker` values).
const PREFLIGHT_LIMITS: [Real; 5] = [0.52, 0.8, 0.8, 1.5, 1.5];

/// Local position validity with PX4's hysteresis.
#[derive(Clone, Copy, Debug)]
pub struct PositionValidity {
    valid: bool,
    last_fail_s: Real,
}

impl Default for PositionValidity {
    fn default() -> Self {
        Self::NEW
    }
}

impl PositionValidity {
    /// Not valid, no failure yet (a `const`: `Estimation::new`).
    pub const NEW: Self = Self {
        valid: false,
        last_fail_s: 0.0,
    };

    /// Update with this step's raw validity and eph at filter time `t_s`; returns the validity.
    pub fn update(&mut self, t_s: Real, xy_valid: bool, eph_m: Real) -> bool {
        let limit = if self.valid {
            2.5 * POS_FS_EPH_M
        } else {
            POS_FS_EPH_M
        };
        if xy_valid && eph_m < limit {
            if !self.valid && t_s > self.last_fail_s + POS_VALID_PROBATION_S {
                self.valid = true;
            }
        } else {
            self.valid = false;
            self.last_fail_s = t_s;
        }
        self.valid
    }

    /// Valid now.
    pub fn valid(&self) -> bool {
        self.valid
    }
}

impl Ekf {
    /// Refresh [`Ekf::status`] after a step.
    pub(super) fn update_status(&mut self) {
        let now = self.t_s;
        let fresh = |t: Option<Real>| t.is_some_and(|t| now - t <= HGT_FRESH_S);
        let imu_fresh = fresh(self.last_imu_s);
        let aided = self.aid.gps_started && !self.noaid_timed_out();
        let s = &mut self.status;
        s.gps_ok = self.aid.gps_started && fresh(self.aid.gps_pos_s);
        s.baro_ok = fresh(self.aid.baro_s);
        s.mag_ok = fresh(self.aid.mag_s);
        let var_h = self.p[(I_P, I_P)] + self.p[(I_P + 1, I_P + 1)];
        s.pos_horiz_accuracy_m = crate::fastmath::sqrt_cold(max(var_h, 0.0));
        s.pos_vert_accuracy_m = crate::fastmath::sqrt_cold(max(self.p[(I_P + 2, I_P + 2)], 0.0));
        let hgt = fresh(self.aid.baro_s) || fresh(self.aid.gps_hgt_s) || fresh(self.aid.rng_s);
        let mut f = 0;
        if self.tilt_aligned && imu_fresh {
            f |= flags::ATTITUDE;
        }
        if aided {
            f |= flags::VELOCITY_HORIZ | flags::POS_HORIZ_REL | flags::POS_HORIZ_ABS;
        }
        if self.tilt_aligned && hgt {
            f |= flags::VELOCITY_VERT | flags::POS_VERT_ABS;
        }
        if fresh(self.aid.rng_s) {
            f |= flags::POS_VERT_AGL;
        }
        if !aided {
            f |= flags::CONST_POS_MODE;
        }
        if self.aid.gps_fail == 0 && self.aid.gps_pass_since_s.is_some() {
            f |= flags::PRED_POS_HORIZ_REL | flags::PRED_POS_HORIZ_ABS;
        }
        if self.aid.gps_started && s.test_ratio_pos > 1.0 {
            f |= flags::GPS_GLITCH;
        }
        s.flags = f;
        s.innovations = self.innov;
        // Pre-flight innovation low-pass (PX4 PreFlightChecker), on absolute innovations.
        let a = min(self.last_dt_s / PREFLIGHT_TAU_S, 1.0);
        let i = &self.innov;
        let raw = [
            ComplexField::abs(i.heading_rad),
            i.gps_vel_ned_m_s.xy().fast_norm(),
            ComplexField::abs(i.gps_vel_ned_m_s.z),
            i.gps_pos_ned_m.xy().fast_norm(),
            ComplexField::abs(i.baro_hgt_m),
        ];
        for (l, r) in self.preflight_lpf.iter_mut().zip(raw) {
            if r.is_finite() {
                *l += (r - *l) * a;
            }
        }
    }

    /// The first pre-flight failure, PX4's order; `None` = ready.
    pub fn preflight_fail(&self) -> Option<EstimatorFail> {
        let now = self.t_s;
        if !self.tilt_aligned || self.last_imu_s.is_none_or(|t| now - t > HGT_FRESH_S) {
            return Some(EstimatorFail::MissingData);
        }
        if !self.yaw_aligned {
            return Some(EstimatorFail::NoHeadingReference);
        }
        let l = &self.preflight_lpf;
        // `get`: no bounds-check panic path survives at opt-level "s" (docs/embedded.md).
        let over = |k: usize| matches!((l.get(k), PREFLIGHT_LIMITS.get(k)), (Some(v), Some(lim)) if v > lim);
        let order = [
            (0, EstimatorFail::HeadingInvalid),
            (1, EstimatorFail::HorizontalVelocityUnstable),
            (2, EstimatorFail::VerticalVelocityUnstable),
            (3, EstimatorFail::HorizontalPositionUnstable),
            (4, EstimatorFail::HeightUnstable),
        ];
        if let Some((_, e)) = order.iter().find(|(k, _)| over(*k)) {
            return Some(*e);
        }
        let g = self.aid.gps_fail;
        if g & (gps_fail::FIX | gps_fail::INVALID) != 0 {
            return Some(EstimatorFail::GpsFixTooLow);
        }
        if g & gps_fail::NSATS != 0 {
            return Some(EstimatorFail::GpsSatellites);
        }
        if g & gps_fail::EPH != 0 {
            return Some(EstimatorFail::GpsHorizontalError);
        }
        if g & gps_fail::EPV != 0 {
            return Some(EstimatorFail::GpsVerticalError);
        }
        None
    }
}
