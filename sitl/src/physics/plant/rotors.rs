//! Rotors: thrust `T_i = k_i c_T w_i^2`, drag torque `spin_i c_Q w_i^2`, the speed limits and the
//! first-order motor lag, and the per-rotor thrust gains of the ground and ceiling effect.
//!
//! Owns the actuation mode ([`Actuation`]: rotors or an ideal wrench), the actuator input of one
//! RK4 step ([`StageInput`]), the rotor wrench `G w^2` of the seed's effectiveness matrix with
//! per-rotor gains, the clamp of speed commands and the exact motor response over a sub-step.
//!
//! May use `firmware` (airframe, wrench, math) and [`crate::physics::environment`] (the gain at a
//! hub position); nothing else. Frames: rotor positions body FRD, hub positions world NED.

use crate::physics::environment::Environment;
use firmware::airframe::{Airframe, MAX_ROTORS};
use firmware::state::Wrench;
use firmware::{Mat3, Vec3};

use super::Plant;

/// What drives the vehicle: its rotors, or (for seed reproductions) an ideal wrench.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Actuation {
    /// The rotors at the plant's current speeds.
    Rotors,
    /// An ideal wrench (thrust N along body -z, torque body FRD N m).
    Direct(Wrench),
}

/// Actuator input over one RK4 step: rotor speeds (rad/s) at its start, middle and end, or a
/// wrench. (Built on the stack once per sub-step; the size difference of the variants is harmless.)
#[allow(clippy::large_enum_variant)]
pub(super) enum StageInput {
    /// Rotor speeds at the step's start, middle and end, rad/s.
    Speeds([[f64; MAX_ROTORS]; 3]),
    /// An ideal wrench held over the step.
    Wrench(Wrench),
}

/// Speed commands clamped to `[omega_min, omega_max]` of `airframe`, rad/s; a non-finite command
/// counts as omega_min.
pub(super) fn clamp_commands(airframe: &Airframe, cmd: &[f64; MAX_ROTORS]) -> [f64; MAX_ROTORS] {
    let lo = airframe.omega_min_rad_s;
    let hi = airframe.omega_max_rad_s;
    cmd.map(|w| if w.is_finite() { w.clamp(lo, hi) } else { lo })
}

/// Rotor wrench at the rotor speeds `omega` (rad/s) with the thrust gains `gains` (-, >= 0):
/// total thrust along body -z, N, and body torque FRD, N m, `r_i x (0, 0, -T_i) + spin_i c_Q w_i^2
/// e3`. With all gains 1 this is `G w^2`, `G` = [`Airframe::effectiveness`]. The gain scales the
/// thrust only, not the drag torque.
pub(super) fn wrench_with_gains(
    airframe: &Airframe,
    omega: &[f64; MAX_ROTORS],
    gains: &[f64; MAX_ROTORS],
) -> Wrench {
    let mut thrust = 0.0;
    let mut torque = Vec3::zeros();
    for (i, r) in airframe.rotors().iter().enumerate() {
        let w2 = omega[i] * omega[i];
        let t = gains[i] * r.c_t * w2;
        let [x, y, _] = r.position_frd_m;
        thrust += t;
        // r_i x (0, 0, -T_i) = (-y T, x T, 0) (the hub height z_i does not enter).
        torque += Vec3::new(-y * t, x * t, f64::from(r.spin) * r.c_q * w2);
    }
    Wrench {
        thrust_n: thrust,
        torque_frd_nm: torque,
    }
}

/// Rotor thrusts `T_i = k_i c_T w_i^2`, N, in motor order (0 beyond the rotor count).
pub(super) fn thrusts_n(
    airframe: &Airframe,
    omega: &[f64; MAX_ROTORS],
    gains: &[f64; MAX_ROTORS],
) -> [f64; MAX_ROTORS] {
    let mut t = [0.0; MAX_ROTORS];
    for (i, r) in airframe.rotors().iter().enumerate() {
        let w = omega[i];
        t[i] = gains[i] * r.c_t * w * w;
    }
    t
}

/// `base_i` times the ground/ceiling-effect gain of `env` at rotor i's hub `p + R r_i` (world NED,
/// m; `rot` = R, body FRD -> world NED), for each rotor of `airframe`; slots beyond the rotor count
/// keep `base`. (Call only when [`Environment::rotor_effects_active`].)
pub(super) fn effect_gains(
    env: &Environment,
    airframe: &Airframe,
    pos_ned_m: &Vec3,
    rot: &Mat3,
    mut base: [f64; MAX_ROTORS],
) -> [f64; MAX_ROTORS] {
    for (i, r) in airframe.rotors().iter().enumerate() {
        let p = pos_ned_m + rot * Vec3::from(r.position_frd_m);
        base[i] *= env.rotor_gain(&p, r.radius_m);
    }
    base
}

/// The exact first-order motor response `w(t) = target + (w0 - target) exp(-t / tau)` sampled at
/// the start, middle and end of a sub-step of length `h` (s); `tau` (s) = 0 is an ideal motor (the
/// speed equals the command from the start).
#[derive(Clone, Copy, Debug)]
pub(super) struct MotorLag {
    tau_s: f64,
    a_half: f64,
    a_end: f64,
}

impl MotorLag {
    /// The response factors for time constant `tau_s` (>= 0) and sub-step `h_s`.
    pub fn new(tau_s: f64, h_s: f64) -> Self {
        let (a_half, a_end) = if tau_s > 0.0 {
            ((-0.5 * h_s / tau_s).exp(), (-h_s / tau_s).exp())
        } else {
            (0.0, 0.0)
        };
        Self {
            tau_s,
            a_half,
            a_end,
        }
    }

    /// Rotor speeds (rad/s) at the start, middle and end of the sub-step from `w0` towards
    /// `target`.
    pub fn stages(
        &self,
        w0: &[f64; MAX_ROTORS],
        target: &[f64; MAX_ROTORS],
    ) -> [[f64; MAX_ROTORS]; 3] {
        let at = |a: f64| {
            let mut w = *target;
            for (wi, (t, s)) in w.iter_mut().zip(target.iter().zip(w0.iter())) {
                *wi = t + (s - t) * a;
            }
            w
        };
        let w_start = if self.tau_s > 0.0 { *w0 } else { *target };
        [w_start, at(self.a_half), at(self.a_end)]
    }
}

/// The per-rotor thrust gains and the ground/ceiling-effect part of the rotor wrench.
impl Plant {
    /// Current rotor thrusts `T_i = k_i c_T w_i^2`, N (0 beyond the rotor count), with `k_i` the
    /// user gain times the ground/ceiling-effect gain at the current state.
    pub fn rotor_thrusts_n(&self) -> [f64; MAX_ROTORS] {
        let k = self.gains_at(&self.rigid());
        thrusts_n(&self.params.airframe, &self.omega_rad_s, &k)
    }

    /// The part of [`Plant::rotor_wrench`] the ground and ceiling effect add: the rotor wrench
    /// minus the one the same speeds give with the user gains alone. Its torque is the moment
    /// M_ge of seed Ex. 3. Zero without surfaces and with ideal actuators.
    pub fn proximity_wrench(&self) -> Wrench {
        match self.actuation {
            Actuation::Direct(_) => Wrench::default(),
            Actuation::Rotors => {
                let with = self.wrench_with_gains(&self.omega_rad_s, &self.gains_at(&self.rigid()));
                let without = self.wrench_with_gains(&self.omega_rad_s, &self.thrust_gains);
                Wrench {
                    thrust_n: with.thrust_n - without.thrust_n,
                    torque_frd_nm: with.torque_frd_nm - without.torque_frd_nm,
                }
            }
        }
    }

    /// Per-rotor ground/ceiling-effect gains at the current state (1 without surfaces and at and
    /// beyond the rotor count), see [`crate::physics::environment`].
    pub fn proximity_gains(&self) -> [f64; MAX_ROTORS] {
        let env = &self.params.environment;
        if !env.rotor_effects_active() {
            return [1.0; MAX_ROTORS];
        }
        let r = self.att_frd_to_ned.to_rotation_matrix().into_inner();
        effect_gains(
            env,
            &self.params.airframe,
            &self.pos_ned_m,
            &r,
            [1.0; MAX_ROTORS],
        )
    }

    /// Per-rotor user thrust gains `k_user,i` (default 1) multiplying `T_i` on top of the ground
    /// and ceiling effect (e.g. a damaged propeller). Negative gains count as 0, non-finite ones
    /// as 1.
    pub fn set_rotor_thrust_gains(&mut self, gains: [f64; MAX_ROTORS]) {
        self.thrust_gains = gains.map(|k| if k.is_finite() { k.max(0.0) } else { 1.0 });
        self.update_accelerations();
    }

    /// The per-rotor user thrust gains (without the ground and ceiling effect, see
    /// [`Plant::proximity_gains`]).
    pub fn rotor_thrust_gains(&self) -> [f64; MAX_ROTORS] {
        self.thrust_gains
    }
}
