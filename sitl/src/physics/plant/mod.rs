//! The plant: rigid-body multirotor dynamics with rotors, motor lag and constant disturbances.
//!
//! This is the "true vehicle" the firmware flies in SITL and in headless scenarios. Its parameters
//! ([`PlantParams`]) are the true ones and may differ from the nominal model the controller knows;
//! the differences are the model errors of a scenario.
//!
//! # Model
//! World frame NED (z down), body frame FRD, SI units (see `docs/architecture.md`). With
//! `R` mapping body to world, `e3 = (0, 0, 1)`, the seed's eq. (19) plus disturbances:
//!
//! ```text
//! m p_ddot = m g e3 - u_T R e3 + f_ext              (f_ext: world frame, N)
//! R_dot    = R S(w)
//! I w_dot  = -w x I w + tau + tau_ext               (tau_ext: body frame, N m)
//! ```
//!
//! Rotor `i` at `r_i` (FRD) turning at `w_i` produces the thrust `T_i = k_i c_T w_i^2` along body -z
//! (`k_i` is the per-rotor thrust gain, 1 by default, the hook for ground and ceiling effect) and the
//! torque `r_i x (0, 0, -T_i) + spin_i c_Q w_i^2 e3`. With all gains 1 the rotor wrench is
//! `G w^2`, `G` = [`firmware::airframe::Airframe::effectiveness`]. The gain scales the thrust only, not the drag torque.
//!
//! Rotor speed commands are clamped to `[omega_min, omega_max]` of the airframe (a non-finite command
//! counts as `omega_min`) and held constant over a step (zero-order hold). The motors follow them
//! with the first-order lag `w_dot = (w_cmd - w) / tau`, solved exactly,
//! `w(t) = w_cmd + (w0 - w_cmd) exp(-t / tau)`, and the RK4 stages see the exact rotor speeds at
//! their times, so the lag does not lower the order of the integrator. `tau = 0` is an ideal motor:
//! the speed equals the command from the start of the step.
//!
//! # Integration
//! Classical RK4 on (p, v, q, w) with the attitude as a quaternion `q` (`q_dot = 1/2 q (0, w)`),
//! renormalised after each step. A `dt` longer than [`MAX_SUBSTEP_S`] is split into equal
//! sub-steps.
//!
//! # Environment: ground and ceiling effect
//! With [`PlantParams::environment`] holding surfaces (see [`crate::physics::environment`]), each rotor's
//! thrust gain is `k_i = k_user,i * k_env(p_i)`: the user gain of
//! [`Plant::set_rotor_thrust_gains`] times the ground/ceiling-effect gain at the rotor hub's world
//! position `p_i = p + R r_i`, evaluated at every RK4 stage (so it is part of the dynamics, not a
//! per-step zero-order hold). The effect scales thrust only (and so its moment `r_i x T_i`), not the
//! drag torque. [`Plant::proximity_wrench`] is the part of the rotor wrench the effect adds. With
//! ideal actuators ([`Plant::step_wrench`]) there are no rotors and no effect.
//!
//! # Ground contact
//! The landing gear is modelled as the vehicle's lowest point at [`PlantParams::landing_gear_height_m`]
//! below the centre of mass (world vertical; the vehicle sits level on its gear). Support surfaces
//! are the ground plane and box tops under the centre of mass
//! ([`crate::physics::environment::Environment::support_below`]; a box top supports only a vehicle
//! that was above it). Contact is a projection (complementarity)
//! step after each RK4 sub-step rather than a stiff spring, so it is exact and stable at any rate:
//! - gear below the surface: the centre of mass is put back at `surface - gear height`;
//!   a downward velocity is removed (perfectly inelastic: no bounce);
//! - the load is the normal acceleration `a_n = max(a_free,z, 0)` of the free dynamics at the
//!   projected state (0 when the vehicle is already moving up, i.e. separating);
//! - Coulomb friction on the horizontal velocity: it loses at most `mu dv_n` per sub-step, with
//!   `dv_n` the downward velocity the projection removed (the normal impulse per unit mass: the
//!   impact, or `a_n h` while resting), and sticks (velocity 0, position held) when that is enough;
//! - while loaded (`a_n > 0`, net upward force below the weight) the vehicle rests: body rates
//!   are zeroed, the attitude is held, and any tilt decays to level with time constant
//!   [`LEVELLING_TIME_CONSTANT_S`] (it sits level on its gear). Yaw is held by friction.
//!
//! Thrust above the weight makes `a_n = 0`: the vehicle lifts off with the free dynamics.
//! [`Plant::accel_ned_m_s2`] and [`Plant::ang_accel_frd_rad_s2`] include the contact reaction
//! (a vehicle at rest reads zero acceleration, so an IMU reads `-g`).
//!
//! Ceilings (the ceiling plane, and box bottoms over the centre of mass that the vehicle was
//! under) stop the vehicle's top, [`PlantParams::top_height_m`] above the centre of mass, the
//! same way: projection, upward velocity removed, friction; no attitude hold (a vehicle sucked
//! to a ceiling by the ceiling effect stays there, [`Plant::touching_ceiling`]). Not modelled:
//! box sides (walls), bouncing, tipping over.
//!
//! # Disturbances and failures
//! [`Plant::set_disturbance`]: wind through a body drag model, a seeded gust, a payload (true mass
//! = mass + payload) and a constant external wrench, on top of the parameters' constant wrench
//! (`disturbance`). [`Plant::set_rotor_fault`]: a rotor off, stuck or slow (`faults`); the rotor
//! speeds are the true ones. [`presets::preset`]: consistent mass and inertia per airframe.
//!
//! # Submodules
//! `params` (true parameters and their errors), `rigid_body` (derivative and RK4), `rotors`
//! (thrust, drag torque, speed limits, motor lag, effect gains), `contact` (projection, friction,
//! levelling), `disturbance`, `faults`, `presets`. This module owns [`Plant`] and its public API; it may use `firmware` and
//! [`crate::physics::environment`] only.

mod contact;
mod disturbance;
mod faults;
mod params;
pub mod presets;
mod rigid_body;
mod rotors;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_disturbance;

pub use contact::{Contact, CONTACT_TOLERANCE_M, LEVELLING_TIME_CONSTANT_S};
pub use disturbance::*;
pub use faults::RotorFault;
pub use params::{PlantError, PlantParams};
pub use presets::{preset, PresetVehicle};
pub use rigid_body::MAX_SUBSTEP_S;

use contact::SUPPORT_TOLERANCE_M;
use disturbance::Gust;
use firmware::airframe::MAX_ROTORS;
use firmware::state::{VehicleState, Wrench};
use firmware::{Mat3, Real, Vec3};
use nalgebra::UnitQuaternion;
use rigid_body::{checked_state, derivative, rk4_step, substeps, Body, Rigid};
use rotors::{Actuation, MotorLag, StageInput};

// The plant integrates in f64 (the seed's 1e-6 m tracking figures need it); the firmware types it
// uses must therefore be f64 too, i.e. `firmware` without its `f32` feature.
const _: () = assert!(
    core::mem::size_of::<Real>() == 8,
    "sitl::physics::plant needs firmware::Real = f64 (build firmware without the `f32` feature)"
);

/// The simulated multirotor.
#[derive(Clone, Debug)]
pub struct Plant {
    params: PlantParams,
    /// `params_mut` was called: re-validate before the next integration.
    params_dirty: bool,
    inertia_inv: Mat3,
    pos_ned_m: Vec3,
    vel_ned_m_s: Vec3,
    att_frd_to_ned: UnitQuaternion<f64>,
    rate_frd_rad_s: Vec3,
    omega_rad_s: [f64; MAX_ROTORS],
    thrust_gains: [f64; MAX_ROTORS],
    actuation: Actuation,
    accel_ned_m_s2: Vec3,
    ang_accel_frd_rad_s2: Vec3,
    contact: Option<Contact>,
    ceiling_contact: bool,
    disturbance: Disturbance,
    gust: Gust,
    rotor_faults: [RotorFault; MAX_ROTORS],
    stuck_speed_rad_s: [f64; MAX_ROTORS],
}

impl Plant {
    /// A plant in `initial` state with its rotors at `omega_min`.
    pub fn new(params: PlantParams, initial: VehicleState) -> Result<Self, PlantError> {
        let inertia_inv = params.inertia_inverse()?;
        let (pos, vel, att, rate) = checked_state(&initial)?;
        let omega_min = params.airframe.omega_min_rad_s;
        let mut p = Self {
            params,
            params_dirty: false,
            inertia_inv,
            pos_ned_m: pos,
            vel_ned_m_s: vel,
            att_frd_to_ned: att,
            rate_frd_rad_s: rate,
            omega_rad_s: [omega_min; MAX_ROTORS],
            thrust_gains: [1.0; MAX_ROTORS],
            actuation: Actuation::Rotors,
            accel_ned_m_s2: Vec3::zeros(),
            ang_accel_frd_rad_s2: Vec3::zeros(),
            contact: None,
            ceiling_contact: false,
            disturbance: Disturbance::default(),
            gust: Gust::new(0),
            rotor_faults: [RotorFault::Healthy; MAX_ROTORS],
            stuck_speed_rad_s: [0.0; MAX_ROTORS],
        };
        p.detect_contact();
        p.update_accelerations();
        Ok(p)
    }

    /// The vehicle state; `rot_frd_to_ned` is the rotation matrix of the unit attitude quaternion.
    pub fn state(&self) -> VehicleState {
        VehicleState {
            pos_ned_m: self.pos_ned_m,
            vel_ned_m_s: self.vel_ned_m_s,
            rot_frd_to_ned: self.att_frd_to_ned.to_rotation_matrix().into_inner(),
            rate_frd_rad_s: self.rate_frd_rad_s,
        }
    }

    /// The attitude as a unit quaternion (body FRD to world NED).
    pub fn attitude(&self) -> UnitQuaternion<f64> {
        self.att_frd_to_ned
    }

    /// Replaces the rigid-body state (rotor speeds and actuation are kept). An attitude within 1e-6
    /// of a rotation matrix is accepted and snapped to the rotation.
    ///
    /// # Panics
    /// If the state is not finite or its attitude is not a rotation; see [`Plant::try_set_state`].
    pub fn set_state(&mut self, s: VehicleState) {
        if let Err(e) = self.try_set_state(s) {
            panic!("Plant::set_state: {e}");
        }
    }

    /// [`Plant::set_state`] that reports a bad state instead of panicking (the plant is unchanged).
    pub fn try_set_state(&mut self, s: VehicleState) -> Result<(), PlantError> {
        let (pos, vel, att, rate) = checked_state(&s)?;
        self.pos_ned_m = pos;
        self.vel_ned_m_s = vel;
        self.att_frd_to_ned = att;
        self.rate_frd_rad_s = rate;
        self.refresh_params();
        self.detect_contact();
        self.update_accelerations();
        Ok(())
    }

    /// The true parameters.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// Mutable access to the true parameters (e.g. to change a disturbance mid-run). The change is
    /// validated before the next integration.
    ///
    /// # Panics
    /// The next [`Plant::step`], [`Plant::step_wrench`] or [`Plant::set_state`] panics if the
    /// parameters were made invalid; use [`Plant::set_params`] to get an error instead.
    pub fn params_mut(&mut self) -> &mut PlantParams {
        self.params_dirty = true;
        &mut self.params
    }

    /// Replaces the parameters after validating them (the plant is unchanged on error). Rotor speeds
    /// are clamped into the new speed limits.
    pub fn set_params(&mut self, params: PlantParams) -> Result<(), PlantError> {
        self.inertia_inv = params.inertia_inverse()?;
        self.params = params;
        self.params_dirty = false;
        self.clamp_rotor_speeds();
        self.detect_contact();
        self.update_accelerations();
        Ok(())
    }

    /// Current TRUE rotor speeds, rad/s, in motor order (a failed rotor shows its fault, see
    /// [`RotorFault`]); slots at and beyond the rotor count are meaningless (they produce
    /// nothing).
    pub fn rotor_speeds_rad_s(&self) -> [f64; MAX_ROTORS] {
        self.omega_rad_s
    }

    /// Sets the rotor speeds directly (e.g. to start a run in hover despite motor lag), clamped to
    /// the speed limits; non-finite values count as omega_min.
    pub fn set_rotor_speeds_rad_s(&mut self, omega_rad_s: &[f64; MAX_ROTORS]) {
        self.refresh_params();
        self.omega_rad_s = self.faulty_targets(self.clamp_commands(omega_rad_s));
        self.update_accelerations();
    }

    /// The wrench the actuators really produce now (for the estimator): the sum of the rotor
    /// thrusts (ground and ceiling effect included) and the rotor torques at the current rotor
    /// speeds, or, after [`Plant::step_wrench`], the wrench applied there. Disturbances, contact
    /// and gravity are not included.
    pub fn rotor_wrench(&self) -> Wrench {
        self.actuator_wrench(&self.rigid())
    }

    /// The landing gear rests on a surface carrying load (normal force > 0): the ground truth for
    /// a land detector. False while airborne and from the instant thrust exceeds the weight.
    pub fn on_ground(&self) -> bool {
        self.contact.is_some_and(|c| c.normal_force_n > 0.0)
    }

    /// The current contact, if the gear touches a support surface (with or without load).
    pub fn contact(&self) -> Option<Contact> {
        self.contact
    }

    /// The vehicle's top touches a ceiling (the ceiling plane or a box bottom).
    pub fn touching_ceiling(&self) -> bool {
        self.ceiling_contact
    }

    /// Height of the landing gear's lowest point above the support surface under the centre of
    /// mass (the ground plane or a box top below the gear), m; 0 when resting, `None` when there
    /// is no surface below (no ground, no box under the vehicle).
    pub fn gear_height_m(&self) -> Option<f64> {
        let gear = self.pos_ned_m.z + self.params.landing_gear_height_m;
        self.params
            .environment
            .support_below(
                self.pos_ned_m.x,
                self.pos_ned_m.y,
                gear,
                SUPPORT_TOLERANCE_M,
            )
            .map(|s| s - gear)
    }

    /// Linear acceleration of the centre of mass, world NED, m/s^2, at the current state and
    /// actuation (after the last step; gravity included, so an IMU measures `R^T (a - g e3)`).
    pub fn accel_ned_m_s2(&self) -> Vec3 {
        self.accel_ned_m_s2
    }

    /// Angular acceleration, body FRD, rad/s^2, at the current state and actuation.
    pub fn ang_accel_frd_rad_s2(&self) -> Vec3 {
        self.ang_accel_frd_rad_s2
    }

    /// Advances by `dt_s` with the rotor speed commands `omega_cmd_rad_s` held constant (zero-order
    /// hold) through the motor lag. Commands are clamped to the airframe's speed limits, non-finite
    /// ones count as omega_min, slots beyond the rotor count are ignored. A `dt_s` that is not
    /// finite and > 0 does nothing.
    ///
    /// # Panics
    /// If the parameters were made invalid through [`Plant::params_mut`].
    pub fn step(&mut self, omega_cmd_rad_s: &[f64; MAX_ROTORS], dt_s: f64) {
        self.refresh_params();
        self.actuation = Actuation::Rotors;
        let target = self.faulty_targets(self.clamp_commands(omega_cmd_rad_s));
        let Some((n, h)) = substeps(dt_s) else {
            return;
        };
        // Exact motor response over one sub-step: w(t) = target + (w0 - target) a(t).
        let lag = MotorLag::new(self.params.motor_time_constant_s, h);
        for _ in 0..n {
            let speeds = lag.stages(&self.omega_rad_s, &target);
            let before = self.rigid();
            self.rk4(h, &StageInput::Speeds(speeds));
            self.omega_rad_s = speeds[2];
            self.resolve_contact(&before, h);
            self.step_gust(h);
        }
        self.update_accelerations();
    }

    /// Advances by `dt_s` applying `wrench` (collective thrust along body -z and body torque)
    /// directly, bypassing the rotors: ideal actuators, no clamping, no lag (seed reproductions).
    /// Non-finite components count as 0. Rotor speeds are left as they are. A `dt_s` that is not
    /// finite and > 0 does nothing.
    ///
    /// # Panics
    /// If the parameters were made invalid through [`Plant::params_mut`].
    pub fn step_wrench(&mut self, wrench: &Wrench, dt_s: f64) {
        self.refresh_params();
        let finite_or_zero = |v: f64| if v.is_finite() { v } else { 0.0 };
        let w = Wrench {
            thrust_n: finite_or_zero(wrench.thrust_n),
            torque_frd_nm: wrench.torque_frd_nm.map(finite_or_zero),
        };
        self.actuation = Actuation::Direct(w);
        let Some((n, h)) = substeps(dt_s) else {
            return;
        };
        for _ in 0..n {
            let before = self.rigid();
            self.rk4(h, &StageInput::Wrench(w));
            self.resolve_contact(&before, h);
            self.step_gust(h);
        }
        self.update_accelerations();
    }

    // ----- internals -----

    /// Re-validates parameters changed through `params_mut`.
    fn refresh_params(&mut self) {
        if self.params_dirty {
            match self.params.inertia_inverse() {
                Ok(inv) => self.inertia_inv = inv,
                Err(e) => panic!("invalid plant parameters set through Plant::params_mut: {e}"),
            }
            self.params_dirty = false;
            self.clamp_rotor_speeds();
        }
    }

    fn clamp_rotor_speeds(&mut self) {
        self.omega_rad_s = self.clamp_true_speeds(self.omega_rad_s);
    }

    fn clamp_commands(&self, cmd: &[f64; MAX_ROTORS]) -> [f64; MAX_ROTORS] {
        rotors::clamp_commands(&self.params.airframe, cmd)
    }

    /// Total thrust gains (user gain times ground/ceiling effect) at the rigid state `x`.
    fn gains_at(&self, x: &Rigid) -> [f64; MAX_ROTORS] {
        self.gains_for(x, None)
    }

    /// [`Plant::gains_at`] for rotor speeds `omega`: when every rotor is stopped the proximity
    /// factors multiply zero thrust, so they are not computed (the user gains, also positive,
    /// give the same products, signed zeros included). A vehicle resting disarmed on the ground
    /// pays nothing for its ground effect.
    fn gains_for(&self, x: &Rigid, omega: Option<&[f64; MAX_ROTORS]>) -> [f64; MAX_ROTORS] {
        let env = &self.params.environment;
        let stopped = omega.is_some_and(|w| w.iter().all(|w| *w == 0.0));
        if stopped || !env.rotor_effects_active() {
            return self.thrust_gains;
        }
        let r = UnitQuaternion::new_normalize(x.att)
            .to_rotation_matrix()
            .into_inner();
        rotors::effect_gains(env, &self.params.airframe, &x.pos, &r, self.thrust_gains)
    }

    /// Rotor wrench at the rotor speeds `omega` with the thrust gains `gains`.
    fn wrench_with_gains(&self, omega: &[f64; MAX_ROTORS], gains: &[f64; MAX_ROTORS]) -> Wrench {
        rotors::wrench_with_gains(&self.params.airframe, omega, gains)
    }

    /// Actuator wrench at the rigid state `x` with the current actuation and rotor speeds.
    fn actuator_wrench(&self, x: &Rigid) -> Wrench {
        match self.actuation {
            Actuation::Rotors => {
                let w = &self.omega_rad_s;
                self.wrench_with_gains(w, &self.gains_for(x, Some(w)))
            }
            Actuation::Direct(w) => w,
        }
    }

    /// Actuator wrench of RK4 stage `k` (0 start, 1 middle, 2 end) at the stage state `x`.
    fn stage_wrench(&self, x: &Rigid, input: &StageInput, k: usize) -> Wrench {
        match input {
            StageInput::Speeds(w) => self.wrench_with_gains(&w[k], &self.gains_for(x, Some(&w[k]))),
            StageInput::Wrench(w) => *w,
        }
    }

    /// Derivative of the free dynamics (no contact) at `x` with the current actuation.
    fn free_derivative(&self, x: &Rigid) -> Rigid {
        derivative(&self.body(), &self.loads(), x, &self.actuator_wrench(x))
    }

    fn body(&self) -> Body<'_> {
        Body {
            inertia: &self.params.inertia_frd_kgm2,
            inertia_inv: &self.inertia_inv,
            gravity_m_s2: self.params.gravity_m_s2,
        }
    }

    fn rigid(&self) -> Rigid {
        Rigid {
            pos: self.pos_ned_m,
            vel: self.vel_ned_m_s,
            att: *self.att_frd_to_ned.quaternion(),
            rate: self.rate_frd_rad_s,
        }
    }

    /// One classical RK4 step of length `h`; `u` = actuator input at the start, middle and end.
    /// The attitude is renormalised after the step.
    fn rk4(&mut self, h: f64, u: &StageInput) {
        let (body, loads) = (self.body(), self.loads());
        let x1 = rk4_step(&self.rigid(), h, |x, k| {
            derivative(&body, &loads, x, &self.stage_wrench(x, u, k))
        });
        self.pos_ned_m = x1.pos;
        self.vel_ned_m_s = x1.vel;
        self.att_frd_to_ned = UnitQuaternion::new_normalize(x1.att);
        self.rate_frd_rad_s = x1.rate;
    }

    /// Recomputes the accelerations at the current state and actuation, with the contact
    /// reaction (normal force and friction) when the gear touches a surface; refreshes the
    /// contact's normal force.
    fn update_accelerations(&mut self) {
        let d = self.free_derivative(&self.rigid());
        let (mut a, mut alpha) = (d.vel, d.rate);
        self.apply_contact_reaction(&mut a, &mut alpha);
        self.accel_ned_m_s2 = a;
        self.ang_accel_frd_rad_s2 = alpha;
    }
}
