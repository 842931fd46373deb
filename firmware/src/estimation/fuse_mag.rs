//! Magnetometer 3-axis fusion (PX4 EKF2 `EKF2_MAG_TYPE` automatic in the air): the body field is
//! predicted from the Earth field the board gives (`SensorFrame.mag_ref_ned_gauss`, latched),
//! h(x) = R^T B_ned, and its three components are fused as scalars with noise EKF2_MAG_NOISE
//! and gate EKF2_MAG_GATE (rejected together when one fails, as PX4).
//!
//! Jacobian under the global angular error (Solà 2017 section 5.4, R_true = Exp(dtheta) R):
//! R_true^T B = R^T (I - [dtheta]x) B = R^T B + R^T [B]x dtheta, so H_theta = R^T [B]x; no other
//! state enters (no magnetometer bias or Earth-field states: the hard iron is taken as
//! calibrated, the field as the board's). Unlike the heading fusion, a tilt error does not leak
//! into the yaw through the inclination (a heading computed with a tilt error delta is off by
//! about delta tan(inclination), 2.3 delta at Zurich), and the vertical field helps the tilt.

use super::ekf::{Ekf, StateVec, I_TH};
use super::fuse::{gate, Scalar};
use crate::params::Params;
use crate::sensors::MagSample;
use crate::so3::hat;
use crate::{Real, Vec3};

/// Magnetometer fusion as EKF2_MAG_TYPE selects.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum MagFusion {
    /// Tilt-compensated heading scalar (`fuse_aux`): only without the board's Earth field.
    Heading,
    /// Three axes against the board's Earth field; `tilt` false: the tilt gains are zeroed and
    /// the field corrects the heading only (PX4 `mag_hdg`), true: everything (PX4 `mag_3D`).
    ThreeAxis {
        /// The field corrects the tilt too.
        tilt: bool,
    },
}

impl Ekf {
    /// EKF2_MAG_TYPE 0 (automatic): heading on the ground, 3-axis in the air; 1: heading;
    /// 2: 3-axis always. PX4 fuses the heading as the three axes with the tilt gains zeroed; that
    /// needs the Earth field, so without the board's field the tilt-compensated heading is used.
    pub(super) fn mag_fusion(&self, p: &Params, landed: bool) -> MagFusion {
        if self.mag_ref_ned.is_none() {
            return MagFusion::Heading;
        }
        let tilt = match p.ekf2_mag_type() {
            1 => false,
            2 => true,
            _ => !landed,
        };
        MagFusion::ThreeAxis { tilt }
    }

    /// One magnetometer sample fused on its three axes; `heading_err` its tilt-compensated
    /// heading error (for the innovation report and the reset after a long rejection).
    pub(super) fn fuse_mag3(&mut self, m: &MagSample, heading_err: Real, tilt: bool, p: &Params) {
        let Some(b_ned) = self.mag_ref_ned else {
            return;
        };
        let r = self.rot();
        let pred: Vec3 = r.transpose() * b_ned;
        let h_th = r.transpose() * hat(&b_ned);
        let var = p.ekf2_mag_noise_gauss() * p.ekf2_mag_noise_gauss();
        let gate_sd = p.ekf2_mag_gate();
        let mut ms = [Scalar {
            h: StateVec::zeros(),
            innov: 0.0,
            var,
        }; 3];
        let mut worst: Real = 0.0;
        for (k, s) in ms.iter_mut().enumerate() {
            for j in 0..3 {
                s.h[I_TH + j] = h_th[(k, j)];
            }
            s.innov = m.field_frd_gauss[k] - pred[k];
            let (_, ratio) = gate(self, s, gate_sd);
            // A NaN ratio (non-finite sample) must reject: max() would drop it.
            worst = if ratio.is_finite() {
                crate::fastmath::max(worst, ratio)
            } else {
                Real::INFINITY
            };
        }
        self.innov.heading_rad = -heading_err;
        self.innov.heading_var = var / crate::fastmath::max(b_ned.xy().norm_squared(), 1e-6);
        self.status.test_ratio_mag = worst;
        if worst <= 1.0 {
            self.fuse_all_tilt(&ms, tilt);
            self.aid.mag_s = Some(self.t_s);
        } else if self.mag_stale() {
            let noise_rad = p.ekf2_head_noise_rad();
            self.reset_yaw(-heading_err, noise_rad * noise_rad);
            self.aid.mag_s = Some(self.t_s);
        }
    }
}
