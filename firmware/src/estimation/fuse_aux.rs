//! Height (baro, GPS down), magnetic heading, rangefinder and the constant-position mode.
//!
//! - Baro: alt = -p_d + b_baro (H: p_d -1, b_baro +1). With EKF2_HGT_REF = 0 the baro and the
//!   GPS height are both fused, so the baro offset is observable; with 1 the baro is not fused
//!   while the GPS height is, its offset is kept aligned to the estimate, and it takes over when
//!   the GPS stops (and the GPS height takes over when the baro stops, in both cases).
//! - Heading: the field rotated to NED with the estimated tilt, psi_m = psi - (atan2(m_e, m_n) -
//!   declination); H = d psi / d dtheta for ZYX yaw = atan2(R10, R00) under a global rotation.
//! - Rangefinder: h = dist R22 (height above the flat ground at home), fused when R22 > 0.7.
//! - Constant position: without horizontal aiding for EKF2_NOAID_TOUT, a fake position (the
//!   held one) at 10 Hz, 0.5 m on the ground, 10 m in the air (PX4 EKF2_NOAID_NOISE), gated at
//!   3 sd; at its start, and when rejected for 0.4 s, the held position becomes the estimate and
//!   the horizontal velocity is reset to zero (PX4 `fake_pos_control.cpp`, resetFakePosFusion).
//!   Without the gate a vehicle that coasted 25 m in the air (10 m noise) and then touched down
//!   (0.5 m) was dragged back towards the held point: the ground wander of issue 18.

use super::ekf::{Ekf, I_BB, I_P, I_TH, NOAID_TIMEOUT_S, RESET_TIMEOUT_S};

/// Innovation gate of the fake position, sd (PX4 fuseFakePosition).
const CONST_POS_GATE_SD: Real = 3.0;
/// Rejected this long, the constant-position mode restarts where the estimate is, s (PX4).
const CONST_POS_RESET_S: Real = 0.4;
/// Horizontal velocity variance after a constant-position reset to zero velocity, (m/s)^2
/// (PX4 resetHorizontalVelocityToZero).
const CONST_POS_VEL_VAR: Real = 25.0;
use super::fuse::{gate, Scalar};
use crate::fastmath::FastNorm;
use crate::params::Params;
use crate::sensors::{BaroSample, MagSample, RangeSample};
use crate::so3::wrap_pi;
use crate::{Real, Vec3};
use nalgebra::ComplexField;

/// Uncertainty (1 sigma) of the baro offset at the first sample, m.
pub const BARO_OFFSET_INIT_M: Real = 1.0;
/// A height source counts as fused while its last fusion is this recent, s.
pub const HGT_FRESH_S: Real = 1.0;

fn stale(t: Option<Real>, now: Real, age: Real) -> bool {
    t.is_none_or(|t| now - t > age)
}

impl Ekf {
    /// Gate and fuse one height measurement (`baro`: the barometer, else the GPS down position);
    /// resets after a rejection longer than RESET_TIMEOUT_S.
    pub(super) fn fuse_height(&mut self, mut m: Scalar, baro: bool, p: &Params) {
        let other_fresh = if baro {
            !stale(self.aid.gps_hgt_s, self.t_s, HGT_FRESH_S)
        } else {
            !stale(self.aid.baro_s, self.t_s, HGT_FRESH_S)
        };
        // The baro as the only height source after the GPS stopped: its offset is not observable (alt = -p_d + b has
        // one equation for two unknowns), so it is frozen and the baro corrects the height only
        // (PX4 EKF2 runs its baro bias estimator only while another source is the reference).
        // Left free it absorbed the height error after a GPS loss: on the ground the estimate
        // stayed ~2 m off and the land detector never fired (issue 18).
        let gps_gone = self.aid.gps_started
            && stale(self.aid.gps_vel_s, self.t_s, HGT_FRESH_S)
            && stale(self.aid.gps_hgt_s, self.t_s, HGT_FRESH_S);
        let baro_alone = baro && gps_gone;
        if baro_alone {
            m.h[I_BB] = 0.0;
        }
        let gate_sd = if baro {
            p.ekf2_baro_gate()
        } else {
            p.ekf2_gps_p_gate()
        };
        let (s, ratio) = gate(self, &m, gate_sd);
        if !(ratio.is_finite() && s.is_finite()) {
            return;
        }
        let last = if baro {
            self.aid.baro_s
        } else {
            self.aid.gps_hgt_s
        };
        let reference = (p.ekf2_hgt_ref() == 0) == baro;
        if baro {
            self.innov.baro_hgt_m = m.innov;
            self.innov.baro_hgt_var = s;
        } else {
            self.innov.gps_pos_ned_m.z = m.innov;
            self.innov.gps_pos_var_ned.z = s;
        }
        if reference || !other_fresh {
            self.status.test_ratio_hgt = ratio;
        }
        if baro && p.ekf2_hgt_ref() == 1 && other_fresh {
            // GPS is the height reference: keep the baro offset aligned, do not fuse.
            self.x.baro_offset_m += m.innov;
            self.reset_cov(I_BB, 1, m.var);
            self.aid.baro_s = Some(self.t_s);
            return;
        }
        if ratio <= 1.0 {
            self.fuse_all(&[m]);
            if baro {
                self.aid.baro_s = Some(self.t_s);
            } else {
                self.aid.gps_hgt_s = Some(self.t_s);
            }
        } else if stale(last, self.t_s, RESET_TIMEOUT_S) {
            // Rejected (or not used) too long: align the source with the estimate (baro: its
            // offset) or, for the reference GPS height, the estimate with the source.
            if baro_alone {
                // The only height source: the height follows it (PX4 resetHeightToBaro).
                let dz = -m.innov;
                self.x.pos_ned_m.z += dz;
                self.buffer.shift(&Vec3::new(0.0, 0.0, dz), &Vec3::zeros());
                self.reset_cov(I_P + 2, 1, m.var);
                self.aid.baro_s = Some(self.t_s);
            } else if baro {
                self.x.baro_offset_m += m.innov;
                self.reset_cov(I_BB, 1, m.var);
                self.aid.baro_s = Some(self.t_s);
            } else if reference || !other_fresh {
                self.x.pos_ned_m.z += m.innov;
                self.buffer
                    .shift(&Vec3::new(0.0, 0.0, m.innov), &Vec3::zeros());
                self.reset_cov(I_P + 2, 1, m.var);
                self.aid.gps_hgt_s = Some(self.t_s);
            }
        }
    }

    /// One barometer sample.
    pub(super) fn fuse_baro(&mut self, b: &BaroSample, p: &Params) {
        if !b.alt_m.is_finite() {
            return;
        }
        let pred = -self.x.pos_ned_m.z + self.x.baro_offset_m;
        let mut m = Scalar::direct(I_P + 2, -1.0, b.alt_m - pred, p.ekf2_baro_noise_m().powi(2));
        m.h[I_BB] = 1.0;
        if self.aid.baro_s.is_none() && !self.aid.gps_started {
            // First sample before any GPS: the height starts at the baro's (PX4 initialises the
            // height to the reference), the offset at 0 with BARO_OFFSET_INIT_M uncertainty.
            let dz = -m.innov;
            self.x.pos_ned_m.z += dz;
            self.buffer.shift(&Vec3::new(0.0, 0.0, dz), &Vec3::zeros());
            // p_d = b - alt + n: the height error carries the offset's uncertainty.
            let vb = BARO_OFFSET_INIT_M * BARO_OFFSET_INIT_M;
            self.reset_cov(I_P + 2, 1, m.var + vb);
            self.reset_cov(I_BB, 1, vb);
            self.p[(I_P + 2, I_BB)] = vb;
            self.p[(I_BB, I_P + 2)] = vb;
            self.aid.baro_s = Some(self.t_s);
            return;
        }
        self.fuse_height(m, true, p);
    }

    /// Heading of the body field after tilt compensation with the estimated attitude, minus the
    /// declination: the heading error, rad (`None` if the field is not usable).
    fn mag_heading_error(&self, m: &MagSample, p: &Params) -> Option<Real> {
        if !m.field_frd_gauss.iter().all(|c| c.is_finite()) {
            return None;
        }
        let m_ned = self.rot() * m.field_frd_gauss;
        let h = m_ned.xy().fast_norm();
        if !(0.05..=2.0).contains(&h) {
            return None; // no horizontal field, or garbage
        }
        Some(wrap_pi(
            crate::fastmath::atan2(m_ned.y, m_ned.x) - self.declination_rad(p),
        ))
    }

    /// Heading alignment from the magnetometer (the first usable sample).
    pub(super) fn align_yaw(&mut self, m: &MagSample, p: &Params) {
        if let Some(err) = self.mag_heading_error(m, p) {
            self.reset_yaw(-err, p.ekf2_head_noise_rad().powi(2));
            self.yaw_aligned = true;
            self.aid.mag_s = Some(self.t_s);
        }
    }

    /// One magnetometer sample, fused as a heading or on three axes (`fuse_mag`, EKF2_MAG_TYPE).
    pub(super) fn fuse_mag(&mut self, m: &MagSample, p: &Params, landed: bool) {
        if !self.yaw_aligned {
            return;
        }
        let Some(err) = self.mag_heading_error(m, p) else {
            return;
        };
        if let super::fuse_mag::MagFusion::ThreeAxis { tilt } = self.mag_fusion(p, landed) {
            self.fuse_mag3(m, err, tilt, p);
            return;
        }
        let r = self.rot();
        let d = r[(0, 0)] * r[(0, 0)] + r[(1, 0)] * r[(1, 0)];
        if d < 0.1 {
            return; // near +-90 deg pitch: heading undefined
        }
        let mut h = super::ekf::StateVec::zeros();
        h[I_TH] = -r[(0, 0)] * r[(2, 0)] / d;
        h[I_TH + 1] = -r[(1, 0)] * r[(2, 0)] / d;
        h[I_TH + 2] = 1.0;
        let ms = Scalar {
            h,
            innov: -err,
            var: p.ekf2_head_noise_rad().powi(2),
        };
        let (s, ratio) = gate(self, &ms, p.ekf2_hdg_gate());
        self.innov.heading_rad = ms.innov;
        self.innov.heading_var = s;
        self.status.test_ratio_mag = ratio;
        if ratio <= 1.0 {
            self.fuse_all(&[ms]);
            self.aid.mag_s = Some(self.t_s);
        } else if self.mag_stale() {
            self.reset_yaw(ms.innov, ms.var);
            self.aid.mag_s = Some(self.t_s);
        }
    }

    /// The magnetometer has not been fused for RESET_TIMEOUT_S (a rejection long enough to reset).
    pub(super) fn mag_stale(&self) -> bool {
        stale(self.aid.mag_s, self.t_s, RESET_TIMEOUT_S)
    }

    /// One rangefinder sample.
    pub(super) fn fuse_range(&mut self, rs: &RangeSample, p: &Params) {
        let r22 = self.rot()[(2, 2)];
        if !(rs.dist_m.is_finite() && (0.0..=100.0).contains(&rs.dist_m) && r22 > 0.7) {
            return;
        }
        let hgt = rs.dist_m * r22;
        let m = Scalar::direct(
            I_P + 2,
            -1.0,
            hgt + self.x.pos_ned_m.z,
            p.ekf2_rng_noise_m().powi(2),
        );
        let (s, ratio) = gate(self, &m, p.ekf2_rng_gate());
        self.innov.rng_hgt_m = m.innov;
        self.innov.rng_hgt_var = s;
        self.status.test_ratio_rng = ratio;
        if ratio <= 1.0 {
            self.fuse_all(&[m]);
            self.aid.rng_s = Some(self.t_s);
        }
    }

    /// Constant-position mode without horizontal aiding.
    pub(super) fn fuse_const_pos(&mut self, landed: bool) {
        if self.horizontal_aided() {
            self.aid.const_pos = false;
            return;
        }
        let sd: Real = if landed || !self.aid.gps_started {
            0.5
        } else {
            10.0
        };
        if !self.aid.const_pos {
            self.aid.const_pos = true;
            self.reset_const_pos(sd);
        }
        if self.t_s - self.aid.const_pos_s < 0.1 {
            return;
        }
        self.aid.const_pos_s = self.t_s;
        let d = self.aid.const_pos_ned_m - self.x.pos_ned_m;
        let ms = [
            Scalar::direct(I_P, 1.0, d.x, sd * sd),
            Scalar::direct(I_P + 1, 1.0, d.y, sd * sd),
        ];
        let ratio = ms
            .iter()
            .map(|m| gate(self, m, CONST_POS_GATE_SD).1)
            .fold(0.0, crate::fastmath::max);
        if ratio <= 1.0 {
            self.fuse_all(&ms);
            self.aid.const_pos_pass_s = self.t_s;
        } else if self.t_s - self.aid.const_pos_pass_s > CONST_POS_RESET_S {
            self.reset_const_pos(sd);
        }
    }

    /// Hold the current horizontal position with the variance `sd`^2 (m^2) and reset the
    /// horizontal velocity to zero (PX4 resetFakePosFusion).
    fn reset_const_pos(&mut self, sd: Real) {
        self.aid.const_pos_ned_m = self.x.pos_ned_m;
        let (pos, vel) = (self.x.pos_ned_m, Vec3::new(0.0, 0.0, self.x.vel_ned_m_s.z));
        self.reset_horizontal(pos, vel, sd * sd, CONST_POS_VEL_VAR);
        self.aid.const_pos_pass_s = self.t_s;
    }

    /// Seconds since the last horizontal aiding (GPS position) fusion; infinite if never.
    pub(super) fn since_horizontal_aiding_s(&self) -> Real {
        self.aid.gps_pos_s.map_or(Real::INFINITY, |t| self.t_s - t)
    }

    /// Horizontal no-aiding timeout elapsed.
    pub(super) fn noaid_timed_out(&self) -> bool {
        self.since_horizontal_aiding_s() > NOAID_TIMEOUT_S
    }
}
