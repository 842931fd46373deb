//! Reference generation: flat outputs (position and yaw, with derivatives up to snap) for the
//! geometric controller. A straight line with a polynomial time law (seed Ex. 5: quintic), a
//! septic option (zero jerk at both ends), and hover.

use crate::{Real, Vec3};

/// Flat outputs of a multirotor at one instant: position and yaw and their derivatives.
/// World frame NED; yaw about NED z (0 = north, positive = nose right / clockwise seen from above).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatOutput {
    /// Position, NED, m.
    pub pos_ned_m: Vec3,
    /// Velocity, NED, m/s.
    pub vel_ned_m_s: Vec3,
    /// Acceleration, NED, m/s^2.
    pub acc_ned_m_s2: Vec3,
    /// Jerk, NED, m/s^3.
    pub jerk_ned_m_s3: Vec3,
    /// Snap, NED, m/s^4.
    pub snap_ned_m_s4: Vec3,
    /// Yaw, rad.
    pub yaw_rad: Real,
    /// Yaw rate, rad/s.
    pub yaw_rate_rad_s: Real,
    /// Yaw acceleration, rad/s^2.
    pub yaw_acc_rad_s2: Real,
}

impl FlatOutput {
    /// Hold `pos_ned_m` with heading `yaw_rad`; all derivatives zero.
    pub fn hover(pos_ned_m: Vec3, yaw_rad: Real) -> Self {
        Self {
            pos_ned_m,
            vel_ned_m_s: Vec3::zeros(),
            acc_ned_m_s2: Vec3::zeros(),
            jerk_ned_m_s3: Vec3::zeros(),
            snap_ned_m_s4: Vec3::zeros(),
            yaw_rad,
            yaw_rate_rad_s: 0.0,
            yaw_acc_rad_s2: 0.0,
        }
    }
}

/// Time law s(tau), tau = t/T in [0, 1], s from 0 to 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeLaw {
    /// 10 tau^3 - 15 tau^4 + 6 tau^5: zero velocity and acceleration at both ends (seed Ex. 5);
    /// the jerk jumps from 0 to 60/T^3 at the start.
    Quintic,
    /// 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7: zero velocity, acceleration and jerk at both ends.
    Septic,
}

impl TimeLaw {
    /// [s, s', s'', s''', s''''] with respect to tau, for tau clamped into [0, 1].
    pub fn eval(self, tau: Real) -> [Real; 5] {
        if tau <= 0.0 {
            return [0.0; 5];
        }
        if tau >= 1.0 {
            return [1.0, 0.0, 0.0, 0.0, 0.0];
        }
        let t = tau;
        let (t2, t3) = (t * t, t * t * t);
        match self {
            TimeLaw::Quintic => [
                t3 * (10.0 - 15.0 * t + 6.0 * t2),
                t2 * (30.0 - 60.0 * t + 30.0 * t2),
                t * (60.0 - 180.0 * t + 120.0 * t2),
                60.0 - 360.0 * t + 360.0 * t2,
                -360.0 + 720.0 * t,
            ],
            TimeLaw::Septic => {
                let t4 = t2 * t2;
                [
                    t4 * (35.0 - 84.0 * t + 70.0 * t2 - 20.0 * t3),
                    t3 * (140.0 - 420.0 * t + 420.0 * t2 - 140.0 * t3),
                    t2 * (420.0 - 1680.0 * t + 2100.0 * t2 - 840.0 * t3),
                    t * (840.0 - 5040.0 * t + 8400.0 * t2 - 4200.0 * t3),
                    840.0 - 10080.0 * t + 25200.0 * t2 - 16800.0 * t3,
                ]
            }
        }
    }
}

/// Straight line from `start` to `end` in `duration_s`, yaw from `start_yaw` to `end_yaw`, both
/// following the same time law (seed Ex. 5: [0,0,1] yaw 0 to [1,1,4] yaw 20 deg in 20 s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineTrajectory {
    /// Start position, NED, m.
    pub start_ned_m: Vec3,
    /// End position, NED, m.
    pub end_ned_m: Vec3,
    /// Start yaw, rad.
    pub start_yaw_rad: Real,
    /// End yaw, rad.
    pub end_yaw_rad: Real,
    /// Duration T, s, > 0. Before 0 the start is held, after T the end.
    pub duration_s: Real,
    /// Time law s(t/T).
    pub law: TimeLaw,
}

impl LineTrajectory {
    /// Flat outputs at time `t_s` (s since the start of the line).
    pub fn sample(&self, t_s: Real) -> FlatOutput {
        let big_t = self.duration_s;
        let [s, s1, s2, s3, s4] = self.law.eval(t_s / big_t);
        let d = self.end_ned_m - self.start_ned_m;
        let dy = self.end_yaw_rad - self.start_yaw_rad;
        let (k1, k2, k3, k4) = (
            1.0 / big_t,
            1.0 / (big_t * big_t),
            1.0 / (big_t * big_t * big_t),
            1.0 / (big_t * big_t * big_t * big_t),
        );
        FlatOutput {
            pos_ned_m: self.start_ned_m + d * s,
            vel_ned_m_s: d * (s1 * k1),
            acc_ned_m_s2: d * (s2 * k2),
            jerk_ned_m_s3: d * (s3 * k3),
            snap_ned_m_s4: d * (s4 * k4),
            yaw_rad: self.start_yaw_rad + dy * s,
            yaw_rate_rad_s: dy * s1 * k1,
            yaw_acc_rad_s2: dy * s2 * k2,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each derivative of the time law matches a central difference of the one before.
    // f64 only: a central difference with these steps (1e-6, 1e-5) is rounding noise in f32
    // (eps |f| / h = 1.2e-7 * 60 / 1e-6 = 7 for the jerk), and no step gives a useful bound there
    // (the optimum h = (3 eps)^(1/3) = 7e-3 leaves a truncation error ~h^2 f^(3) / 6, 1e-1 relative
    // for the septic's snap). The f32 trajectory and flat rates are checked in closed loop instead
    // (firmware/tests/scalar_f32.rs, seed Ex. 5 in f32).
    #[cfg(not(octolink_f32))]
    #[test]
    fn time_law_derivatives_are_consistent() {
        for law in [TimeLaw::Quintic, TimeLaw::Septic] {
            let h = 1e-6;
            for i in 1..20 {
                let t = i as Real / 20.0;
                let a = law.eval(t - h);
                let b = law.eval(t + h);
                let m = law.eval(t);
                for k in 0..4 {
                    let fd = (b[k] - a[k]) / (2.0 * h);
                    assert!(
                        (fd - m[k + 1]).abs() < 1e-5 * (1.0 + m[k + 1].abs()),
                        "{law:?} k={k} t={t}"
                    );
                }
            }
            assert_eq!(law.eval(1.0)[0], 1.0);
            let end = law.eval(1.0 - 1e-12);
            assert!(end[1].abs() < 1e-9 && end[2].abs() < 1e-6);
        }
        // Septic: zero jerk at both ends; quintic: jerk 60 at the start.
        assert!(TimeLaw::Septic.eval(1e-9)[3].abs() < 1e-5);
        assert!((TimeLaw::Quintic.eval(1e-12)[3] - 60.0).abs() < 1e-6);
    }

    #[test]
    fn line_hits_endpoints() {
        let l = LineTrajectory {
            start_ned_m: Vec3::new(0.0, 0.0, 1.0),
            end_ned_m: Vec3::new(1.0, 1.0, 4.0),
            start_yaw_rad: 0.0,
            end_yaw_rad: 0.349,
            duration_s: 20.0,
            law: TimeLaw::Quintic,
        };
        assert_eq!(l.sample(0.0).pos_ned_m, l.start_ned_m);
        assert_eq!(l.sample(25.0).pos_ned_m, l.end_ned_m);
        let mid = l.sample(10.0);
        assert!((mid.pos_ned_m - Vec3::new(0.5, 0.5, 2.5)).norm() < 1e-12);
        assert!(mid.vel_ned_m_s.norm() > 0.0);
    }
}
