//! [`Tick`]: what one step of the headless loop produced, borrowed from the loop, and what the
//! recorder takes from it: the cheap [`StepSample`] of every step and the full [`Row`] of the kept
//! ones. The place to hook any other per-step observer.
//!
//! May use [`crate::headless::output`] and `firmware` only.

use firmware::airframe::MAX_ROTORS;
use firmware::control::stack::ControlOutput;
use firmware::so3::euler_zyx;
use firmware::state::VehicleState;
use firmware::Vec3;

use super::arr;
use crate::headless::output::{EnvSample, Row, StepSample};

/// What one controller step of the loop produced, borrowed from the loop: the input of the
/// recorder (and of any other per-step observer). Frames and units as in [`Row`].
#[derive(Clone, Copy, Debug)]
pub struct Tick<'a> {
    /// Simulated time, s.
    pub time_s: f64,
    /// The plant's true state the controller ran on.
    pub state: &'a VehicleState,
    /// Desired position, world NED, m.
    pub pos_des_ned_m: &'a Vec3,
    /// The controller's output (wrench, errors, estimate).
    pub out: &'a ControlOutput,
    /// Commanded rotor speeds in motor order, rad/s (the plant's speeds with ideal actuators).
    pub rotor_omega_rad_s: &'a [f64; MAX_ROTORS],
    /// Valid entries of `rotor_omega_rad_s`.
    pub rotor_count: usize,
    /// Ground/ceiling effect and contact (runs with environment surfaces).
    pub env: Option<&'a EnvSample>,
}

impl Tick<'_> {
    /// The recorded row (computes the Euler angles: only for the rows the recorder keeps).
    pub fn row(&self) -> Row {
        let (s, o) = (&self.state, &self.out);
        let est = o.estimate.unwrap_or_default();
        Row {
            time_s: self.time_s,
            pos_ned_m: arr(&s.pos_ned_m),
            pos_des_ned_m: arr(self.pos_des_ned_m),
            pos_err_m: arr(&o.pos_err_ned_m),
            vel_err_m_s: arr(&o.vel_err_ned_m_s),
            euler_rpy_rad: arr(&euler_zyx(&s.rot_frd_to_ned)),
            att_err: arr(&o.att_err),
            rate_frd_rad_s: arr(&s.rate_frd_rad_s),
            rate_err_rad_s: arr(&o.rate_err_frd_rad_s),
            thrust_n: o.wrench.thrust_n,
            torque_frd_nm: arr(&o.wrench.torque_frd_nm),
            rotor_omega_rad_s: *self.rotor_omega_rad_s,
            rotor_count: self.rotor_count,
            est_force_n: arr(&est.force_ned_n),
            est_torque_nm: arr(&est.torque_rpy_nm),
            env: self.env.copied(),
        }
    }

    /// The statistics of this step, with `finite` exactly as [`Row::all_finite`] of
    /// [`Tick::row`] says, without computing the Euler angles.
    #[inline]
    pub fn sample(&self) -> StepSample<'_> {
        let o = &self.out;
        StepSample {
            time_s: self.time_s,
            pos_err_m: arr(&o.pos_err_ned_m),
            vel_err_m_s: arr(&o.vel_err_ned_m_s),
            att_err: arr(&o.att_err),
            rate_err_rad_s: arr(&o.rate_err_frd_rad_s),
            thrust_n: o.wrench.thrust_n,
            finite: self.all_finite(),
            env: self.env,
        }
    }

    #[inline]
    fn all_finite(&self) -> bool {
        let (s, o) = (&self.state, &self.out);
        // x * 0 is 0 for finite x and NaN otherwise; a sum of those is NaN iff one is (no
        // overflow, no branch per value).
        let zero = |v: &Vec3| v * 0.0;
        let mut vectors = zero(&s.pos_ned_m)
            + zero(self.pos_des_ned_m)
            + zero(&o.pos_err_ned_m)
            + zero(&o.vel_err_ned_m_s)
            + zero(&o.att_err)
            + zero(&s.rate_frd_rad_s)
            + zero(&o.rate_err_frd_rad_s)
            + zero(&o.wrench.torque_frd_nm);
        if let Some(est) = &o.estimate {
            vectors += zero(&est.force_ned_n) + zero(&est.torque_rpy_nm);
        }
        let rotors = self.rotor_omega_rad_s[..self.rotor_count.min(MAX_ROTORS)]
            .iter()
            .fold(0.0, |acc, w| acc + w * 0.0);
        // The Euler angles (so3::euler_zyx) are NaN exactly when one of the entries they read is
        // NaN (asin of the clamped (2,0), atan2 of (2,1)/(2,2) and (1,0)/(0,0)); an infinite
        // entry gives finite angles, so only NaN counts here.
        let r = &s.rot_frd_to_ned;
        let euler_nan = r[(2, 0)].is_nan()
            | r[(2, 1)].is_nan()
            | r[(2, 2)].is_nan()
            | r[(1, 0)].is_nan()
            | r[(0, 0)].is_nan();
        let scalars = self.time_s * 0.0 + o.wrench.thrust_n * 0.0 + rotors;
        let env_finite = self.env.is_none_or(|e| {
            e.rotor_gain[..self.rotor_count.min(MAX_ROTORS)]
                .iter()
                .copied()
                .chain([e.effect_thrust_n])
                .chain(e.effect_torque_frd_nm)
                .chain(e.gear_height_m)
                .all(f64::is_finite)
        });
        (vectors.sum() + scalars) == 0.0 && !euler_nan && env_finite
    }
}
