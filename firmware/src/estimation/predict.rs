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
use crate::{Mat3, Real, Vec3, GRAVITY_M_S2};
use nalgebra::ComplexField;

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

/// The error-state transition F = I + A T over one covariance interval, by its only non-zero
/// off-diagonal blocks (module doc): F[dtheta, db_g] = -R T, F[dv, dtheta] = -[f]x T,
/// F[dv, db_a] = -R T, F[dp, dv] = T I.
pub(super) struct Transition {
    /// -R T (rad per rad/s of gyro bias error).
    pub th_bg: Mat3,
    /// -[f_ned]x T, f the mean specific force over the interval, NED (m/s per rad).
    pub v_th: Mat3,
    /// -R T (m/s per m/s^2 of accelerometer bias error).
    pub v_ba: Mat3,
    /// T, s.
    pub t_s: Real,
}

impl Transition {
    /// The dense F (tests compare [`Self::propagate`] with F P F^T).
    #[cfg(test)]
    pub fn dense(&self) -> Cov {
        let mut f = Cov::identity();
        f.fixed_view_mut::<3, 3>(I_TH, I_BG).copy_from(&self.th_bg);
        f.fixed_view_mut::<3, 3>(I_V, I_TH).copy_from(&self.v_th);
        f.fixed_view_mut::<3, 3>(I_V, I_BA).copy_from(&self.v_ba);
        f.fixed_view_mut::<3, 3>(I_P, I_V)
            .copy_from(&(Mat3::identity() * self.t_s));
        f
    }

    /// F P F^T by blocks: M = F P adds the blocks' rows of P to three row blocks, then M F^T
    /// adds M's columns to three column blocks (~1k multiply-adds instead of the dense
    /// product's 8k; each block reads the untouched P or M, so this is F P F^T exactly up to
    /// rounding, tested against the dense product). On the column-major arrays themselves
    /// (`data.0[col][row]`, constant bounds: no bounds checks, no panic path).
    pub fn propagate(&self, p: &Cov) -> Cov {
        // Column-major 3x3 blocks: a[k][i] is entry (i, k).
        let (a1, a2, a3) = (self.th_bg.data.0, self.v_th.data.0, self.v_ba.data.0);
        let t = self.t_s;
        let pa = &p.data.0;
        let mut m = *p;
        for (mc, pc) in m.data.0.iter_mut().zip(pa.iter()) {
            for i in 0..3 {
                let (mut th, mut v) = (0.0, 0.0);
                for k in 0..3 {
                    th += a1[k][i] * pc[I_BG + k];
                    v += a2[k][i] * pc[I_TH + k] + a3[k][i] * pc[I_BA + k];
                }
                mc[I_TH + i] += th;
                mc[I_V + i] += v;
                mc[I_P + i] += t * pc[I_V + i];
            }
        }
        let ma = &m.data.0;
        let mut n = m;
        let na = &mut n.data.0;
        for i in 0..3 {
            for r in 0..N_STATES {
                let (mut th, mut v) = (0.0, 0.0);
                for k in 0..3 {
                    th += ma[I_BG + k][r] * a1[k][i];
                    v += ma[I_TH + k][r] * a2[k][i] + ma[I_BA + k][r] * a3[k][i];
                }
                na[I_TH + i][r] += th;
                na[I_V + i][r] += v;
                na[I_P + i][r] += t * ma[I_V + i][r];
            }
        }
        n
    }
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
        self.x.q *= crate::so3::quat_from_rotation_vector(&(w * dt));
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
        let blocks = Transition {
            th_bg: -r * t,
            v_th: -hat(&f_ned) * t,
            v_ba: -r * t,
            t_s: t,
        };
        let mut next = blocks.propagate(&self.p);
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
    /// On the column-major array (`pa[j][i]` is P_ij; constant bounds, no bounds checks), in
    /// the order of the element-wise loop it replaced (row by row: the upper pairs of row i,
    /// then its diagonal), so the values are the same.
    // Index loops: each step touches the pair (i, j) and (j, i), which iterators cannot borrow
    // together.
    #[allow(clippy::needless_range_loop)]
    pub(super) fn condition_covariance(&mut self) {
        let pa = &mut self.p.data.0;
        for i in 0..N_STATES {
            for j in (i + 1)..N_STATES {
                let m = 0.5 * (pa[j][i] + pa[i][j]);
                pa[j][i] = m;
                pa[i][j] = m;
            }
            let d = pa[i][i];
            if !(d.is_finite() && d >= 1e-12) {
                // Lost positive definiteness: restart this state's uncertainty.
                for k in 0..N_STATES {
                    pa[k][i] = 0.0;
                    pa[i][k] = 0.0;
                }
                pa[i][i] = if d.is_finite() { 1e-12 } else { 1.0 };
            } else if d > 1e6 {
                pa[i][i] = 1e6;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::so3::rot_from_euler_zyx;

    /// A symmetric positive definite P with every entry non-zero (so every block is exercised).
    fn full_covariance(seed: u32) -> Cov {
        let mut x = seed;
        let mut next = || {
            // xorshift32: deterministic, no dependency.
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            Real::from(x as u16) / 65_535.0 - 0.5
        };
        let l = Cov::from_fn(|_, _| next());
        l * l.transpose() + Cov::identity() * 0.1
    }

    #[test]
    fn block_propagation_is_f_p_f_transpose() {
        for seed in 1..20u32 {
            let s = Real::from(seed as u8);
            let r = rot_from_euler_zyx(0.1 * s, -0.05 * s, 0.3 * s);
            let t = 0.01 * (1.0 + 0.1 * s);
            let f_ned = Vec3::new(0.3 * s, -0.2, -9.8);
            let tr = Transition {
                th_bg: -r * t,
                v_th: -hat(&f_ned) * t,
                v_ba: -r * t,
                t_s: t,
            };
            let p = full_covariance(seed);
            let f = tr.dense();
            let dense = f * p * f.transpose();
            let blocks = tr.propagate(&p);
            // Both sum the same products (at most 16 per entry) in another order: the
            // difference is rounding, a few ulp of the largest entry.
            let scale = crate::fastmath::max(dense.amax(), 1.0);
            let err = (dense - blocks).amax();
            assert!(
                err <= 64.0 * Real::EPSILON * scale,
                "seed {seed}: {err} of {scale}"
            );
        }
    }
}
