//! Steps 1-3 of [`Allocator::allocate`] (module documentation of `allocation`): the desaturation
//! of a request whose minimum-norm solution leaves the box, in PX4's priority order (thrust and
//! roll/pitch before yaw). Out of line and with the per-rotor sums in [`masked::axpy`] over the
//! rotor count: it runs only on saturated ticks, and written with nalgebra's fixed 12-slot vector
//! operations it was unrolled at every use (docs/embedded.md, "Flash (H14l)"). Each sum is the
//! one nalgebra computed, term by term (`x_i + a y_i`), so the result is the same.

use super::masked::axpy;
use super::{rotor_column, Allocator, RotorVec};
use crate::fastmath::{max as fmax, min as fmin};
use crate::Real;
use nalgebra::Vector4;

impl Allocator {
    /// `x + a y` over the rotors (the slots beyond the rotor count stay 0), (rad/s)^2.
    fn plus_scaled(&self, x: &RotorVec, a: Real, y: &RotorVec) -> RotorVec {
        let mut out = *x;
        axpy(&mut out.data.0[0], 1.0, a, &y.data.0[0], self.rotor_count);
        out
    }

    /// `a y` over the rotors, (rad/s)^2.
    fn scaled(&self, a: Real, y: &RotorVec) -> RotorVec {
        let mut out = RotorVec::zeros();
        axpy(&mut out.data.0[0], 1.0, a, &y.data.0[0], self.rotor_count);
        out
    }

    /// The yaw step's direction for the request's yaw torque `yaw_nm` (N m) at `trial`: the yaw
    /// column of the desaturation directions times the yaw still missing (with failed rotors the
    /// thrust/roll/pitch directions may produce yaw), else times the request.
    #[inline(never)]
    fn yaw_of(&self, trial: &RotorVec, yaw_nm: Real) -> RotorVec {
        let yaw_dir = rotor_column(&self.desat, 3);
        let missing = if self.yaw_last {
            yaw_nm - self.g.row(3).transpose().dot(trial)
        } else {
            yaw_nm
        };
        self.scaled(missing, &yaw_dir)
    }

    /// u = w^2 ((rad/s)^2) for the finite request `w` [u_T N, tau N m] when its minimum-norm
    /// solution is not in the box: thrust clamped, roll/pitch scaled, yaw given way (steps 1-3).
    #[inline(never)]
    pub(super) fn desaturate(&self, w: &Vector4<Real>) -> RotorVec {
        // 1. Thrust alone, clamped into what the collective direction can give.
        let thrust_n = if self.thrust_lo_n <= self.thrust_hi_n {
            fmin(fmax(w[0], self.thrust_lo_n), self.thrust_hi_n)
        } else {
            w[0]
        };
        let base = self.scaled(thrust_n, &self.m_thrust);

        // 2. Roll/pitch, scaled by alpha, with the collective shift closest to zero.
        let rp = self.scaled(w[1], &rotor_column(&self.desat, 1));
        let rp = self.plus_scaled(&rp, w[2], &rotor_column(&self.desat, 2));
        let shift_range = |alpha: Real| {
            let trial = self.plus_scaled(&base, alpha, &rp);
            self.line_interval(&trial, &self.m_thrust)
        };
        let feasible = |alpha: Real| {
            let (lo, hi) = shift_range(alpha);
            lo <= hi
        };
        let alpha = if feasible(1.0) {
            1.0
        } else {
            // Invariant: `ok` feasible (0 is, up to rounding, after step 1), `bad` not.
            let (mut ok, mut bad): (Real, Real) = (0.0, 1.0);
            for _ in 0..Real::MANTISSA_DIGITS {
                let mid = 0.5 * (ok + bad);
                if feasible(mid) {
                    ok = mid;
                } else {
                    bad = mid;
                }
            }
            ok
        };
        let with_rp = if alpha > 0.0 {
            self.plus_scaled(&base, alpha, &rp)
        } else {
            base
        };
        let (s_lo, s_hi) = shift_range(alpha);
        let rp_shift = if s_lo <= s_hi {
            fmin(fmax(0.0, s_lo), s_hi)
        } else {
            0.0
        };

        // 3. Yaw, scaled by beta. Thrust first: the shift closest to zero, between 0 and the
        //    roll/pitch shift, for which some beta in [0, 1] fits (yaw can make room that
        //    roll/pitch alone lacked); then the largest beta at that shift.
        let largest_beta = |shift: Real| {
            let trial = self.plus_scaled(&with_rp, shift, &self.m_thrust);
            let (lo, hi) = self.line_interval(&trial, &self.yaw_of(&trial, w[3]));
            let (lo, hi) = (fmax(lo, 0.0), fmin(hi, 1.0));
            if lo <= hi {
                Some(hi)
            } else {
                None
            }
        };
        let (shift, beta) = if let Some(beta) = largest_beta(0.0) {
            (0.0, beta)
        } else if let Some(beta_at_rp) = largest_beta(rp_shift) {
            // Invariant: `ok` fits, `bad` does not; the fitting shifts form an interval.
            let (mut ok, mut bad, mut beta) = (rp_shift, 0.0, beta_at_rp);
            for _ in 0..Real::MANTISSA_DIGITS {
                let mid = 0.5 * (ok + bad);
                match largest_beta(mid) {
                    Some(b) => (ok, beta) = (mid, b),
                    None => bad = mid,
                }
            }
            (ok, beta)
        } else {
            (rp_shift, 0.0)
        };
        let mut u = with_rp;
        if shift != 0.0 {
            u = self.plus_scaled(&u, shift, &self.m_thrust);
        }
        if beta > 0.0 {
            u = self.plus_scaled(&u, beta, &self.yaw_of(&u, w[3]));
        }
        u
    }
}
