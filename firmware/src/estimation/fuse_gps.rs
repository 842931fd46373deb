//! GPS: the quality checks (PX4 EKF2 `gps_checks`: fix, satellites, eph, epv, passing for
//! [`GPS_CHECK_PASS_S`]), the start (position and velocity reset to the GPS), the delayed fusion
//! of velocity (3 axes) and position (north/east, and down as a height source), and the resets
//! after a rejection or a loss longer than [`RESET_TIMEOUT_S`].

use super::ekf::{Ekf, GPS_CHECK_PASS_S, I_P, I_V, RESET_TIMEOUT_S};
use super::fuse::{gate, Scalar};
use crate::fastmath::max;
use crate::params::Params;
use crate::sensors::GpsSample;
use crate::Real;
// `powi` on the board: core has no inherent f32::powi there (std does, so the host does not use it).
#[allow(unused_imports)]
use nalgebra::ComplexField;

/// GPS check failure bits ([`super::Ekf`] `gps_check_fail`), PX4 `GPS_CHECK_FAIL_*` order.
pub mod gps_fail {
    /// Fix type below 3D.
    pub const FIX: u8 = 1;
    /// Fewer than EKF2_REQ_NSATS satellites.
    pub const NSATS: u8 = 2;
    /// eph above EKF2_REQ_EPH.
    pub const EPH: u8 = 4;
    /// epv above EKF2_REQ_EPV.
    pub const EPV: u8 = 8;
    /// Not finite (garbage).
    pub const INVALID: u8 = 16;
}

/// The failing checks of `g` (0 = all pass).
pub(super) fn gps_check(g: &GpsSample, p: &Params) -> u8 {
    let mut f = 0;
    if !(crate::vec3_finite(&g.pos_ned_m)
        && crate::vec3_finite(&g.vel_ned_m_s)
        && g.eph_m.is_finite()
        && g.epv_m.is_finite()
        && g.age_s.is_finite()
        && g.age_s >= 0.0)
    {
        return gps_fail::INVALID;
    }
    if g.fix_type < 3 {
        f |= gps_fail::FIX;
    }
    if g.satellites < p.ekf2_req_nsats() {
        f |= gps_fail::NSATS;
    }
    if g.eph_m > p.ekf2_req_eph_m() {
        f |= gps_fail::EPH;
    }
    if g.epv_m > p.ekf2_req_epv_m() {
        f |= gps_fail::EPV;
    }
    f
}

impl Ekf {
    /// One GPS sample.
    pub(super) fn fuse_gps(&mut self, g: &GpsSample, p: &Params) {
        let fail = gps_check(g, p);
        self.aid.gps_fail = fail;
        if fail != 0 {
            self.aid.gps_pass_since_s = None;
            return;
        }
        let since = *self.aid.gps_pass_since_s.get_or_insert(self.t_s);
        if !self.aid.gps_started {
            if self.t_s - since >= GPS_CHECK_PASS_S && self.yaw_aligned {
                self.start_gps(g, p);
            }
            return;
        }
        let Some((pos_then, vel_then)) = self.buffer.at(self.t_s - g.age_s) else {
            return;
        };
        let vel_var = p.ekf2_gps_v_noise_m_s().powi(2);
        let pos_var_h = max(g.eph_m, p.ekf2_gps_p_noise_m()).powi(2);
        let pos_var_v = max(g.epv_m, p.ekf2_gps_p_noise_m()).powi(2);

        // Velocity, three axes gated together (PX4: one test ratio, the largest).
        let dv = g.vel_ned_m_s - vel_then;
        let vel: [Scalar; 3] =
            core::array::from_fn(|k| Scalar::direct(I_V + k, 1.0, dv[k], vel_var));
        let mut ratio_v: Real = 0.0;
        for (k, m) in vel.iter().enumerate() {
            let (s, r) = gate(self, m, p.ekf2_gps_v_gate());
            self.innov.gps_vel_ned_m_s[k] = m.innov;
            self.innov.gps_vel_var_ned[k] = s;
            ratio_v = max(ratio_v, r);
        }
        self.status.test_ratio_vel = ratio_v;

        // Horizontal position.
        let dp = g.pos_ned_m - pos_then;
        let pos: [Scalar; 2] =
            core::array::from_fn(|k| Scalar::direct(I_P + k, 1.0, dp[k], pos_var_h));
        let mut ratio_p: Real = 0.0;
        for (k, m) in pos.iter().enumerate() {
            let (s, r) = gate(self, m, p.ekf2_gps_p_gate());
            self.innov.gps_pos_ned_m[k] = m.innov;
            self.innov.gps_pos_var_ned[k] = s;
            ratio_p = max(ratio_p, r);
        }
        self.status.test_ratio_pos = ratio_p;
        let vel_ok = ratio_v <= 1.0;
        let pos_ok = ratio_p <= 1.0;
        if vel_ok && pos_ok {
            let ms = [vel[0], vel[1], vel[2], pos[0], pos[1]];
            self.fuse_all(&ms);
            self.aid.gps_vel_s = Some(self.t_s);
            self.aid.gps_pos_s = Some(self.t_s);
        } else if vel_ok {
            self.fuse_all(&vel);
            self.aid.gps_vel_s = Some(self.t_s);
        }
        // Rejected too long (a jump of the GPS, or a filter gone wrong): reset to the GPS.
        let stale = |t: Option<Real>, now: Real| t.is_none_or(|t| now - t > RESET_TIMEOUT_S);
        if stale(self.aid.gps_pos_s, self.t_s) || stale(self.aid.gps_vel_s, self.t_s) {
            let pos_now = g.pos_ned_m + g.vel_ned_m_s * g.age_s;
            self.reset_horizontal(pos_now, g.vel_ned_m_s, pos_var_h, vel_var);
            self.aid.gps_pos_s = Some(self.t_s);
            self.aid.gps_vel_s = Some(self.t_s);
        }

        // Down position as a height source.
        let dz = g.pos_ned_m.z - pos_then.z;
        self.fuse_height(Scalar::direct(I_P + 2, 1.0, dz, pos_var_v), false, p);
        self.aid.const_pos = false;
    }

    /// GPS checks passed long enough: reset the horizontal position and velocity to the GPS and
    /// start fusing it (PX4 "GPS checks passed", then "starting GPS fusion").
    fn start_gps(&mut self, g: &GpsSample, p: &Params) {
        let pos_now = g.pos_ned_m + g.vel_ned_m_s * g.age_s;
        let pos_var = max(g.eph_m, p.ekf2_gps_p_noise_m()).powi(2);
        self.reset_horizontal(
            pos_now,
            g.vel_ned_m_s,
            pos_var,
            p.ekf2_gps_v_noise_m_s().powi(2),
        );
        self.aid.gps_started = true;
        self.aid.gps_pos_s = Some(self.t_s);
        self.aid.gps_vel_s = Some(self.t_s);
        self.aid.const_pos = false;
    }
}
