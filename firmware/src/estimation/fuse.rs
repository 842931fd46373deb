//! Sequential scalar fusion with PX4's innovation gate, the error injection and the resets.
//!
//! For a measurement z = h(x) + n, Var n = r, with Jacobian row H on the error state, innovation
//! y = z - h(x) - H dx (dx: the error already estimated by earlier scalars of the same sample),
//! S = H P H^T + r, test ratio y^2 / (gate^2 S) (PX4 `estimator_status` test ratios): a ratio
//! above 1 rejects. Accepted: K = P H^T / S, dx += K y, P -= K H P (Solà 2017 eq. 274-276).
//! After a sample, dx is injected into the nominal state (eq. 282-283) and reset to zero (the
//! reset Jacobian G is taken as identity, eq. 287, as PX4 does).

use super::ekf::{Cov, Ekf, StateVec, I_BB, I_P, I_TH, I_V, N_STATES};
use crate::{Real, Vec3};

/// One scalar measurement to fuse.
#[derive(Clone, Copy, Debug)]
pub(super) struct Scalar {
    /// Jacobian row on the error state.
    pub h: StateVec,
    /// Innovation z - h(x) of the nominal state (before this sample's corrections).
    pub innov: Real,
    /// Measurement variance.
    pub var: Real,
}

impl Scalar {
    /// A measurement of error state `i` directly (H = e_i scaled by `sign`).
    pub fn direct(i: usize, sign: Real, innov: Real, var: Real) -> Self {
        let mut h = StateVec::zeros();
        h[i] = sign;
        Self { h, innov, var }
    }
}

/// P H^T for a Jacobian row `h`: the columns of P where h is non-zero, summed in column order
/// (the dense product's order: the same value, without the 0 x P_ij terms; most rows have one to
/// six non-zero entries of sixteen). On the column-major array: no bounds checks.
pub(super) fn p_times_h(p: &Cov, h: &StateVec) -> StateVec {
    let mut ph = StateVec::zeros();
    for (col, &h_j) in p.data.0.iter().zip(h.iter()) {
        if h_j != 0.0 {
            for (out, &p_ij) in ph.iter_mut().zip(col.iter()) {
                *out += p_ij * h_j;
            }
        }
    }
    ph
}

/// Innovation variance and test ratio of `m` against the covariance as it is now.
pub(super) fn gate(ekf: &Ekf, m: &Scalar, gate_sd: Real) -> (Real, Real) {
    let s = p_times_h(&ekf.p, &m.h).dot(&m.h) + m.var;
    let ratio = m.innov * m.innov / (gate_sd * gate_sd * s);
    (s, ratio)
}

impl Ekf {
    /// Fuse the scalars of one sample (already gated by the caller) and inject the correction.
    /// Non-finite innovations or variances are skipped: nothing non-finite enters the state.
    pub(super) fn fuse_all(&mut self, ms: &[Scalar]) {
        self.fuse_all_tilt(ms, true);
    }

    /// [`Self::fuse_all`]; with `update_tilt` false the gains of the world north/east angle
    /// errors are zeroed (PX4 `fuseMag(.., update_tilt = false)`: a magnetometer used for the
    /// heading only), and P is updated with that gain in Joseph form: the short form P -= K H P
    /// holds for the optimal gain only, and with the zeroed gains it made the filter diverge
    /// within seconds of flight here.
    pub(super) fn fuse_all_tilt(&mut self, ms: &[Scalar], update_tilt: bool) {
        let mut dx = StateVec::zeros();
        for m in ms {
            let ph = p_times_h(&self.p, &m.h);
            let s = ph.dot(&m.h) + m.var;
            let y = m.innov - m.h.dot(&dx);
            if !(s.is_finite() && s > 0.0 && y.is_finite()) {
                continue;
            }
            let mut k = ph / s;
            // On the column-major array (`data.0[j][i]` is P_ij): no bounds checks.
            let (ka, pha) = (&k.data.0[0], &ph.data.0[0]);
            if update_tilt {
                // P -= K (P H)^T, symmetric form.
                for (col, &ph_j) in self.p.data.0.iter_mut().zip(pha.iter()) {
                    for (p_ij, &k_i) in col.iter_mut().zip(ka.iter()) {
                        *p_ij -= k_i * ph_j;
                    }
                }
            } else {
                k[I_TH] = 0.0;
                k[I_TH + 1] = 0.0;
                let ka = &k.data.0[0];
                // Joseph form for a gain that is not the optimal one:
                // (I - K H) P (I - K H)^T + K r K^T = P - K (PH)^T - (PH) K^T + K S K^T.
                for (col, (&ph_j, &k_j)) in self.p.data.0.iter_mut().zip(pha.iter().zip(ka.iter()))
                {
                    for (p_ij, (&k_i, &ph_i)) in col.iter_mut().zip(ka.iter().zip(pha.iter())) {
                        *p_ij += -k_i * ph_j - ph_i * k_j + s * k_i * k_j;
                    }
                }
            }
            dx += k * y;
        }
        self.condition_covariance();
        self.inject(&dx);
    }

    /// x <- x (+) dx.
    pub(super) fn inject(&mut self, dx: &StateVec) {
        if !dx.iter().all(|v| v.is_finite()) {
            return;
        }
        let th = Vec3::new(dx[I_TH], dx[I_TH + 1], dx[I_TH + 2]);
        self.x.q = crate::so3::quat_from_rotation_vector(&th) * self.x.q;
        self.x.q.renormalize_fast();
        self.x.vel_ned_m_s += Vec3::new(dx[I_V], dx[I_V + 1], dx[I_V + 2]);
        self.x.pos_ned_m += Vec3::new(dx[I_P], dx[I_P + 1], dx[I_P + 2]);
        self.x.gyro_bias_rad_s += Vec3::new(dx[9], dx[10], dx[11]);
        self.x.accel_bias_m_s2 += Vec3::new(dx[12], dx[13], dx[14]);
        self.x.baro_offset_m += dx[I_BB];
        // Corrections also apply to the delayed states (their error is the same to first order).
        self.buffer.shift(
            &Vec3::new(dx[I_P], dx[I_P + 1], dx[I_P + 2]),
            &Vec3::new(dx[I_V], dx[I_V + 1], dx[I_V + 2]),
        );
    }

    /// Reset error states `i..i+n` to a new uncertainty `var` with no correlation (PX4 resets).
    pub(super) fn reset_cov(&mut self, i: usize, n: usize, var: Real) {
        // Only indices inside P (`k < N_STATES`): no bounds-check panic path (docs/embedded.md).
        for k in i..(i + n).min(N_STATES) {
            self.p.row_mut(k).fill(0.0);
            self.p.column_mut(k).fill(0.0);
            if let Some(d) = self.p.get_mut((k, k)) {
                *d = var;
            }
        }
    }

    /// Reset the horizontal position and velocity to a GPS sample (its values at its time of
    /// validity carried to now with its velocity).
    pub(super) fn reset_horizontal(
        &mut self,
        pos_now: Vec3,
        vel: Vec3,
        pos_var: Real,
        vel_var: Real,
    ) {
        let dp = Vec3::new(
            pos_now.x - self.x.pos_ned_m.x,
            pos_now.y - self.x.pos_ned_m.y,
            0.0,
        );
        let dv = Vec3::new(
            vel.x - self.x.vel_ned_m_s.x,
            vel.y - self.x.vel_ned_m_s.y,
            0.0,
        );
        self.x.pos_ned_m += dp;
        self.x.vel_ned_m_s += dv;
        self.buffer.shift(&dp, &dv);
        self.reset_cov(I_P, 2, pos_var);
        self.reset_cov(I_V, 2, vel_var);
    }

    /// Rotate the heading by `dpsi_rad` about world down (a heading reset) and reset its variance.
    pub(super) fn reset_yaw(&mut self, dpsi_rad: Real, var: Real) {
        let rz = crate::so3::quat_about_z(dpsi_rad);
        self.x.q = rz * self.x.q;
        self.reset_cov(I_TH + 2, 1, var);
    }
}
