//! One sample of a run: [`Row`] (tracking errors, commands, rotor speeds, estimate) and its
//! [`EnvSample`] (ground/ceiling effect and contact), the [`StepSample`] every controller step
//! gives the summary statistics, with the small helpers on them ([`norm`], [`Row::est6`]) that
//! the recorder, the studies and the tests share.
//!
//! May use `firmware` (the rotor count) only.

use firmware::airframe::MAX_ROTORS;

/// Ground/ceiling effect and contact at one sample (rows of runs with an `[environment]`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnvSample {
    /// Per-rotor ground/ceiling-effect thrust gain k_i (motor order; `rotor_count` valid).
    pub rotor_gain: [f64; MAX_ROTORS],
    /// Thrust the effect adds to the rotor thrust, N.
    pub effect_thrust_n: f64,
    /// Moment the effect produces (M_ge of seed Ex. 3), body FRD, N m.
    pub effect_torque_frd_nm: [f64; 3],
    /// Height of the landing gear above the support surface below, m; `None` = no surface below.
    pub gear_height_m: Option<f64>,
    /// The gear rests on a surface carrying load.
    pub on_ground: bool,
}

/// One sample of a run (one controller step). Frames and units are in the names; errors follow
/// the seed's geometric controller: e_p = p - p_d, e_v = v - v_d (world NED),
/// e_R = 1/2 vee(R_d^T R - R^T R_d), e_w = w - R^T R_d w_d (body FRD).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Row {
    /// Simulated time, s.
    pub time_s: f64,
    /// Position, world NED, m.
    pub pos_ned_m: [f64; 3],
    /// Desired position, world NED, m.
    pub pos_des_ned_m: [f64; 3],
    /// Position error e_p, world NED, m.
    pub pos_err_m: [f64; 3],
    /// Velocity error e_v, world NED, m/s.
    pub vel_err_m_s: [f64; 3],
    /// ZYX Euler angles [roll, pitch, yaw], rad.
    pub euler_rpy_rad: [f64; 3],
    /// Attitude error e_R (dimensionless, ||e_R|| = sin of the error angle about one axis).
    pub att_err: [f64; 3],
    /// Angular velocity, body FRD, rad/s.
    pub rate_frd_rad_s: [f64; 3],
    /// Angular-velocity error e_w, body FRD, rad/s.
    pub rate_err_rad_s: [f64; 3],
    /// Commanded total thrust u_T, N.
    pub thrust_n: f64,
    /// Commanded torque tau_b, body FRD, N m.
    pub torque_frd_nm: [f64; 3],
    /// Rotor speeds in motor order, rad/s; entries at and beyond `rotor_count` are ignored.
    pub rotor_omega_rad_s: [f64; MAX_ROTORS],
    /// Number of valid entries in `rotor_omega_rad_s` (0 with ideal actuators).
    pub rotor_count: usize,
    /// Estimated external force, world NED, N.
    pub est_force_n: [f64; 3],
    /// Estimated external torque: the estimator's generalized torque conjugate to the ZYX angles
    /// [roll, pitch, yaw] (seed eq. 17; a body torque tau_b appears as Q^T tau_b), N m.
    pub est_torque_nm: [f64; 3],
    /// Ground/ceiling effect and contact (runs with an environment); `None` = no such columns.
    pub env: Option<EnvSample>,
}

/// The part of one controller step that the summary statistics need from every step (max, RMS,
/// hover thrust, environment means), also on the steps whose [`Row`] is not kept. Frames and
/// units as in [`Row`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepSample<'a> {
    /// Simulated time, s.
    pub time_s: f64,
    /// Position error e_p, world NED, m.
    pub pos_err_m: [f64; 3],
    /// Velocity error e_v, world NED, m/s.
    pub vel_err_m_s: [f64; 3],
    /// Attitude error e_R (dimensionless).
    pub att_err: [f64; 3],
    /// Angular-velocity error e_w, body FRD, rad/s.
    pub rate_err_rad_s: [f64; 3],
    /// Commanded total thrust u_T, N.
    pub thrust_n: f64,
    /// Every value of the step's [`Row`] is finite (as [`Row::all_finite`] would say).
    pub finite: bool,
    /// Ground/ceiling effect and contact (runs with an environment).
    pub env: Option<&'a EnvSample>,
}

impl Row {
    /// The [`StepSample`] of this row.
    pub fn step_sample(&self) -> StepSample<'_> {
        StepSample {
            time_s: self.time_s,
            pos_err_m: self.pos_err_m,
            vel_err_m_s: self.vel_err_m_s,
            att_err: self.att_err,
            rate_err_rad_s: self.rate_err_rad_s,
            thrust_n: self.thrust_n,
            finite: self.all_finite(),
            env: self.env.as_ref(),
        }
    }

    /// The six estimate components: force (world NED, N) then generalized torque (roll, pitch,
    /// yaw; N m).
    pub fn est6(&self) -> [f64; 6] {
        let (f, t) = (self.est_force_n, self.est_torque_nm);
        [f[0], f[1], f[2], t[0], t[1], t[2]]
    }

    /// Every valid value (rotor entries up to `rotor_count`) is finite.
    pub fn all_finite(&self) -> bool {
        let n = self.rotor_count.min(MAX_ROTORS);
        core::iter::once(self.time_s)
            .chain(self.pos_ned_m)
            .chain(self.pos_des_ned_m)
            .chain(self.pos_err_m)
            .chain(self.vel_err_m_s)
            .chain(self.euler_rpy_rad)
            .chain(self.att_err)
            .chain(self.rate_frd_rad_s)
            .chain(self.rate_err_rad_s)
            .chain(core::iter::once(self.thrust_n))
            .chain(self.torque_frd_nm)
            .chain(self.rotor_omega_rad_s[..n].iter().copied())
            .chain(self.est_force_n)
            .chain(self.est_torque_nm)
            .all(f64::is_finite)
            && self.env.is_none_or(|e| {
                e.rotor_gain[..n]
                    .iter()
                    .copied()
                    .chain(core::iter::once(e.effect_thrust_n))
                    .chain(e.effect_torque_frd_nm)
                    .chain(e.gear_height_m)
                    .all(f64::is_finite)
            })
    }
}

/// Euclidean norm of a 3-vector (any frame; same unit as its components).
pub fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}
