//! Prediction from the IMU (Solà 2017 eqs. 260 and 269-270, global angular error):
//! nominal, every sample: R' = R Exp((w_m - b_g) dt), v' = v + (R (a_m - b_a) + g) dt,
//! p' = p + v dt + (R (a_m - b_a) + g) dt^2 / 2; error covariance, every
//! [`PREDICT_PERIOD_S`](super::ekf::PREDICT_PERIOD_S) over the accumulated interval T:
//! P' = F P F^T + Q with F = I + A T,
//! d(dtheta)/dt = -R db_g, d(dv)/dt = -[R (a_m - b_a)]x dtheta - R db_a, d(dp)/dt = dv,
//! biases and baro offset random walks; Q = diag(s_g^2, s_a^2, 0, s_bg^2, s_ba^2, s_bb^2) T^2
//! (PX4's convention: EKF2_GYR_NOISE and EKF2_ACC_NOISE are the noise of the rate and specific
//! force averaged over the update interval, the bias noises their rates of change).

use super::ekf::{Cov, Ekf, BARO_OFFSET_NOISE, I_BA, I_BB, I_BG, I_P, I_TH, I_V, N_STATES};
use crate::params::Params;
use crate::sensors::ImuSample;
use crate::so3::hat;
use crate::{Real, Vec3, GRAVITY_M_S2};
use nalgebra::ComplexField;
use nalgebra::UnitQuaternion;

/// Largest IMU interval accepted, s (a longer gap is not integrated).
pub const MAX_IMU_DT_S: Real = 0.05;
/// Largest |rate| and |specific force| accepted (beyond any sensor's range: garbage), rad/s, m/s^2.
const MAX_RATE_RAD_S: Real = 100.0;
const MAX_ACCEL_M_S2: Real = 1000.0;

/// Finite, interval in (0, MAX_IMU_DT_S], values within physical bounds.
pub(super) fn imu_valid(s: &ImuSample) -> bool {
    s.dt_s > 0.0
        && s.dt_s <= MAX_IMU_DT_S
        && s.gyro_frd_rad_s
            .iter()
            .all(|v| v.is_finite() && v.abs() < MAX_RATE_RAD_S)
        && s.accel_frd_m_s2
            .iter()
            .all(|v| v.is_finite() && v.abs() < MAX_ACCEL_M_S2)
}

impl Ekf {
    /// Propagate the nominal state by one IMU sample.
    pub(super) fn predict_nominal(&mut self, imu: &ImuSample) {
        let dt = imu.dt_s;
        let w = imu.gyro_frd_rad_s - self.x.gyro_bias_rad_s;
        let a = imu.accel_frd_m_s2 - self.x.accel_bias_m_s2;
        let f_ned = self.x.q * a;
        let acc = f_ned + Vec3::new(0.0, 0.0, GRAVITY_M_S2);
        self.x.pos_ned_m += self.x.vel_ned_m_s * dt + acc * (0.5 * dt * dt);
        self.x.vel_ned_m_s += acc * dt;
        self.x.q *= UnitQuaternion::from_scaled_axis(w * dt);
        self.x.q.renormalize_fast();
        self.rate_frd_rad_s = w;
        self.acc_dt_s += dt;
        self.acc_dv_ned += f_ned * dt;
        self.t_s += dt;
        self.last_dt_s = dt;
        self.last_imu_s = Some(self.t_s);
    }

    /// Propagate the error covariance over the accumulated interval.
    pub(super) fn predict_covariance(&mut self, p: &Params) {
        let t = self.acc_dt_s;
        if t <= 0.0 {
            return;
        }
        let r = self.rot();
        let f_ned = self.acc_dv_ned / t;
        let mut f = Cov::identity();
        f.fixed_view_mut::<3, 3>(I_TH, I_BG).copy_from(&(-r * t));
        f.fixed_view_mut::<3, 3>(I_V, I_TH)
            .copy_from(&(-hat(&f_ned) * t));
        f.fixed_view_mut::<3, 3>(I_V, I_BA).copy_from(&(-r * t));
        for k in 0..3 {
            f[(I_P + k, I_V + k)] = t;
        }
        let mut next = f * self.p * f.transpose();
        let q = [
            (I_TH, 3, p.ekf2_gyr_noise_rad_s().powi(2)),
            (I_V, 3, p.ekf2_acc_noise_m_s2().powi(2)),
            (I_BG, 3, p.ekf2_gyr_b_noise().powi(2)),
            (I_BA, 3, p.ekf2_acc_b_noise().powi(2)),
            (I_BB, 1, BARO_OFFSET_NOISE * BARO_OFFSET_NOISE),
        ];
        for (i, n, var) in q {
            for k in i..i + n {
                // `get_mut`: no bounds-check panic path at opt-level "s" (the ranges are in
                // 0..N_STATES; docs/embedded.md).
                if let Some(d) = next.get_mut((k, k)) {
                    *d += var * t * t;
                }
            }
        }
        self.p = next;
        self.condition_covariance();
        self.acc_dt_s = 0.0;
        self.acc_dv_ned = Vec3::zeros();
    }

    /// Keep P symmetric with a non-negative, bounded diagonal (f32 round-off, bad samples).
    pub(super) fn condition_covariance(&mut self) {
        for i in 0..N_STATES {
            for j in (i + 1)..N_STATES {
                let m = 0.5 * (self.p[(i, j)] + self.p[(j, i)]);
                self.p[(i, j)] = m;
                self.p[(j, i)] = m;
            }
            let d = self.p[(i, i)];
            if !(d.is_finite() && d >= 1e-12) {
                // Lost positive definiteness: restart this state's uncertainty.
                for k in 0..N_STATES {
                    self.p[(i, k)] = 0.0;
                    self.p[(k, i)] = 0.0;
                }
                self.p[(i, i)] = if d.is_finite() { 1e-12 } else { 1.0 };
            } else if d > 1e6 {
                self.p[(i, i)] = 1e6;
            }
        }
    }
}
