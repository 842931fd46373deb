//! The plant: rigid-body multirotor dynamics with rotors, motor lag and constant disturbances.
//!
//! This is the "true vehicle" the firmware flies in SITL and in headless scenarios. Its parameters
//! ([`PlantParams`]) are the true ones and may differ from the nominal model the controller knows;
//! the differences are the model errors of a scenario.
//!
//! # Model
//! World frame NED (z down), body frame FRD, SI units (see `docs/conventions.md`). With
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
//! `G w^2`, `G` = [`Airframe::effectiveness`]. The gain scales the thrust only, not the drag torque.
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
//! are the ground plane and box tops under the centre of mass ([`Environment::support_below`]; a box
//! top supports only a vehicle that was above it). Contact is a projection (complementarity)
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

use crate::physics::environment::{Environment, EnvironmentError};
use firmware::airframe::{Airframe, MAX_ROTORS};
use firmware::state::{VehicleState, Wrench};
use firmware::{Mat3, Real, Vec3, GRAVITY_M_S2};
use nalgebra::{Quaternion, Rotation3, Unit, UnitQuaternion};

// The plant integrates in f64 (the seed's 1e-6 m tracking figures need it); the firmware types it
// uses must therefore be f64 too, i.e. `firmware` without its `f32` feature.
const _: () = assert!(
    core::mem::size_of::<Real>() == 8,
    "sitl::physics::plant needs firmware::Real = f64 (build firmware without the `f32` feature)"
);

/// Longest RK4 step, s; a longer `dt` is split into equal sub-steps no longer than this.
pub const MAX_SUBSTEP_S: f64 = 0.005;

/// Most sub-steps one call makes (bounds the work of an absurd `dt`).
const MAX_SUBSTEPS: usize = 1_000_000;

/// Tolerance on `R^T R - I` (largest entry) for an attitude given to the plant.
const ROTATION_TOLERANCE: f64 = 1e-6;

/// Time constant with which a resting vehicle's tilt decays to level, s.
pub const LEVELLING_TIME_CONSTANT_S: f64 = 0.02;

/// The gear counts as touching a surface when within this distance above it, m.
pub const CONTACT_TOLERANCE_M: f64 = 1e-9;

/// A box top supports a vehicle whose gear was at most this far below it before the step, m.
const SUPPORT_TOLERANCE_M: f64 = 1e-6;

/// The true vehicle and world. (Not `Copy`: the environment holds a list of boxes.)
#[derive(Clone, Debug, PartialEq)]
pub struct PlantParams {
    /// True rotor geometry, coefficients and speed limits.
    pub airframe: Airframe,
    /// True mass, kg, > 0.
    pub mass_kg: f64,
    /// True inertia about the centre of mass in body axes FRD, kg m^2, symmetric positive definite.
    pub inertia_frd_kgm2: Mat3,
    /// Motor time constant tau of `w_dot = (w_cmd - w) / tau`, s, >= 0; 0 = ideal motors.
    pub motor_time_constant_s: f64,
    /// Constant external force in the world frame NED, N.
    pub force_ned_n: Vec3,
    /// Constant external torque in the body frame FRD, N m.
    pub torque_frd_nm: Vec3,
    /// Gravity, m/s^2 (9.81), along world +z (down).
    pub gravity_m_s2: f64,
    /// Height of the centre of mass above the lowest point of the landing gear with the vehicle
    /// level, m, >= 0 (0 = contact at the centre of mass). Default 0.
    pub landing_gear_height_m: f64,
    /// Height of the vehicle's highest point (propeller tips) above the centre of mass, m, >= 0:
    /// what touches a ceiling. Default 0.
    pub top_height_m: f64,
    /// Ground, ceiling and boxes (contact, ground and ceiling effect). Default: empty space.
    pub environment: Environment,
}

impl PlantParams {
    /// An undisturbed plant with ideal motors and standard gravity.
    pub fn new(airframe: Airframe, mass_kg: f64, inertia_frd_kgm2: Mat3) -> Self {
        Self {
            airframe,
            mass_kg,
            inertia_frd_kgm2,
            motor_time_constant_s: 0.0,
            force_ned_n: Vec3::zeros(),
            torque_frd_nm: Vec3::zeros(),
            gravity_m_s2: GRAVITY_M_S2,
            landing_gear_height_m: 0.0,
            top_height_m: 0.0,
            environment: Environment::default(),
        }
    }

    /// Checks every value; `Ok` means the plant can integrate these parameters.
    pub fn validate(&self) -> Result<(), PlantError> {
        self.inertia_inverse().map(|_| ())
    }

    /// Validates and returns the inverse inertia (symmetric).
    fn inertia_inverse(&self) -> Result<Mat3, PlantError> {
        if !(self.mass_kg.is_finite() && self.mass_kg > 0.0) {
            return Err(PlantError::Mass);
        }
        let tau = self.motor_time_constant_s;
        if !(tau.is_finite() && tau >= 0.0) {
            return Err(PlantError::MotorTimeConstant);
        }
        if !all_finite(&self.force_ned_n) {
            return Err(PlantError::ExternalForce);
        }
        if !all_finite(&self.torque_frd_nm) {
            return Err(PlantError::ExternalTorque);
        }
        if !self.gravity_m_s2.is_finite() {
            return Err(PlantError::Gravity);
        }
        let gear = self.landing_gear_height_m;
        if !(gear.is_finite() && gear >= 0.0) {
            return Err(PlantError::LandingGear);
        }
        let top = self.top_height_m;
        if !(top.is_finite() && top >= 0.0) {
            return Err(PlantError::LandingGear);
        }
        self.environment
            .validate()
            .map_err(PlantError::Environment)?;
        let (lo, hi) = (self.airframe.omega_min_rad_s, self.airframe.omega_max_rad_s);
        if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
            return Err(PlantError::SpeedLimits);
        }
        let i = self.inertia_frd_kgm2;
        if !i.iter().all(|v| v.is_finite()) {
            return Err(PlantError::Inertia);
        }
        let scale = i.amax();
        if (i - i.transpose()).amax() > 1e-9 * scale {
            return Err(PlantError::Inertia);
        }
        let chol = nalgebra::Cholesky::new(i).ok_or(PlantError::Inertia)?;
        let inv = chol.inverse();
        if !inv.iter().all(|v| v.is_finite()) {
            return Err(PlantError::Inertia);
        }
        Ok((inv + inv.transpose()) * 0.5)
    }
}

/// Why the plant refused parameters or a state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantError {
    /// Mass not finite or <= 0.
    Mass,
    /// Inertia not finite, not symmetric, or not positive definite.
    Inertia,
    /// Motor time constant not finite or < 0.
    MotorTimeConstant,
    /// External force not finite.
    ExternalForce,
    /// External torque not finite.
    ExternalTorque,
    /// Gravity not finite.
    Gravity,
    /// Airframe speed limits not finite, omega_min < 0 or omega_max <= omega_min.
    SpeedLimits,
    /// Vehicle state not finite, or its attitude not a rotation matrix (to 1e-6).
    State,
    /// Landing gear height or top height not finite or < 0.
    LandingGear,
    /// An invalid environment (surface or effect parameter).
    Environment(EnvironmentError),
}

impl core::fmt::Display for PlantError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let s = match self {
            Self::Mass => "plant mass must be finite and > 0",
            Self::Inertia => "plant inertia must be finite, symmetric and positive definite",
            Self::MotorTimeConstant => "motor time constant must be finite and >= 0",
            Self::ExternalForce => "external force must be finite",
            Self::ExternalTorque => "external torque must be finite",
            Self::Gravity => "gravity must be finite",
            Self::SpeedLimits => "rotor speed limits must be finite with 0 <= omega_min < omega_max",
            Self::State => {
                "vehicle state must be finite with a rotation matrix as attitude (R^T R = I, det +1)"
            }
            Self::LandingGear => "landing gear and top heights must be finite and >= 0",
            Self::Environment(e) => return write!(f, "environment: {e}"),
        };
        f.write_str(s)
    }
}

impl std::error::Error for PlantError {}

/// What drives the vehicle: its rotors, or (for seed reproductions) an ideal wrench.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Actuation {
    Rotors,
    Direct(Wrench),
}

/// Actuator input over one RK4 step: rotor speeds at its start, middle and end, or a wrench.
/// (Built on the stack once per sub-step; the size difference of the variants is harmless.)
#[allow(clippy::large_enum_variant)]
enum StageInput {
    Speeds([[f64; MAX_ROTORS]; 3]),
    Wrench(Wrench),
}

/// The vehicle's landing gear touching a support surface (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// z (NED) of the supporting surface (0 for the ground plane, a box top's z), m.
    pub surface_ned_m: f64,
    /// Normal force of the surface on the vehicle, N, >= 0; 0 = touching without load (lifting
    /// off, or an impact while thrusting up).
    pub normal_force_n: f64,
}

/// Rigid-body state, or its time derivative, as RK4 sees it (the quaternion need not be unit).
#[derive(Clone, Copy, Debug)]
struct Rigid {
    pos: Vec3,
    vel: Vec3,
    att: Quaternion<f64>,
    rate: Vec3,
}

impl Rigid {
    /// `self + h * d`.
    fn add_scaled(&self, h: f64, d: &Rigid) -> Rigid {
        Rigid {
            pos: self.pos + d.pos * h,
            vel: self.vel + d.vel * h,
            att: self.att + d.att * h,
            rate: self.rate + d.rate * h,
        }
    }
}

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

    /// Current rotor speeds, rad/s, in motor order; slots at and beyond the rotor count are
    /// meaningless (they hold omega_min and produce nothing).
    pub fn rotor_speeds_rad_s(&self) -> [f64; MAX_ROTORS] {
        self.omega_rad_s
    }

    /// Sets the rotor speeds directly (e.g. to start a run in hover despite motor lag), clamped to
    /// the speed limits; non-finite values count as omega_min.
    pub fn set_rotor_speeds_rad_s(&mut self, omega_rad_s: &[f64; MAX_ROTORS]) {
        self.refresh_params();
        self.omega_rad_s = self.clamp_commands(omega_rad_s);
        self.update_accelerations();
    }

    /// Current rotor thrusts `T_i = k_i c_T w_i^2`, N (0 beyond the rotor count), with `k_i` the
    /// user gain times the ground/ceiling-effect gain at the current state.
    pub fn rotor_thrusts_n(&self) -> [f64; MAX_ROTORS] {
        let k = self.gains_at(&self.rigid());
        let mut t = [0.0; MAX_ROTORS];
        for (i, r) in self.params.airframe.rotors().iter().enumerate() {
            let w = self.omega_rad_s[i];
            t[i] = k[i] * r.c_t * w * w;
        }
        t
    }

    /// The wrench the actuators really produce now (for the estimator): the sum of the rotor
    /// thrusts (ground and ceiling effect included) and the rotor torques at the current rotor
    /// speeds, or, after [`Plant::step_wrench`], the wrench applied there. Disturbances, contact
    /// and gravity are not included.
    pub fn rotor_wrench(&self) -> Wrench {
        self.actuator_wrench(&self.rigid())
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
        let mut k = [1.0; MAX_ROTORS];
        let env = &self.params.environment;
        if env.rotor_effects_active() {
            let r = self.att_frd_to_ned.to_rotation_matrix().into_inner();
            for (i, rot) in self.params.airframe.rotors().iter().enumerate() {
                let p = self.pos_ned_m + r * Vec3::from(rot.position_frd_m);
                k[i] = env.rotor_gain(&p, rot.radius_m);
            }
        }
        k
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
        let target = self.clamp_commands(omega_cmd_rad_s);
        let Some((n, h)) = substeps(dt_s) else {
            return;
        };
        let tau = self.params.motor_time_constant_s;
        // Exact motor response over one sub-step: w(t) = target + (w0 - target) a(t).
        let (a_half, a_end) = if tau > 0.0 {
            ((-0.5 * h / tau).exp(), (-h / tau).exp())
        } else {
            (0.0, 0.0)
        };
        for _ in 0..n {
            let w0 = self.omega_rad_s;
            let at = |a: f64| {
                let mut w = target;
                for (wi, (t, s)) in w.iter_mut().zip(target.iter().zip(w0.iter())) {
                    *wi = t + (s - t) * a;
                }
                w
            };
            let w_start = if tau > 0.0 { w0 } else { target };
            let w_half = at(a_half);
            let w_end = at(a_end);
            let before = self.rigid();
            self.rk4(h, &StageInput::Speeds([w_start, w_half, w_end]));
            self.omega_rad_s = w_end;
            self.resolve_contact(&before, h);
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
        let w = self.omega_rad_s;
        self.omega_rad_s = self.clamp_commands(&w);
    }

    fn clamp_commands(&self, cmd: &[f64; MAX_ROTORS]) -> [f64; MAX_ROTORS] {
        let lo = self.params.airframe.omega_min_rad_s;
        let hi = self.params.airframe.omega_max_rad_s;
        cmd.map(|w| if w.is_finite() { w.clamp(lo, hi) } else { lo })
    }

    /// Total thrust gains (user gain times ground/ceiling effect) at the rigid state `x`.
    fn gains_at(&self, x: &Rigid) -> [f64; MAX_ROTORS] {
        let mut k = self.thrust_gains;
        let env = &self.params.environment;
        if env.rotor_effects_active() {
            let r = UnitQuaternion::new_normalize(x.att)
                .to_rotation_matrix()
                .into_inner();
            for (i, rot) in self.params.airframe.rotors().iter().enumerate() {
                let p = x.pos + r * Vec3::from(rot.position_frd_m);
                k[i] *= env.rotor_gain(&p, rot.radius_m);
            }
        }
        k
    }

    /// Actuator wrench at the rigid state `x` with the current actuation and rotor speeds.
    fn actuator_wrench(&self, x: &Rigid) -> Wrench {
        match self.actuation {
            Actuation::Rotors => self.wrench_with_gains(&self.omega_rad_s, &self.gains_at(x)),
            Actuation::Direct(w) => w,
        }
    }

    /// Actuator wrench of RK4 stage `k` (0 start, 1 middle, 2 end) at the stage state `x`.
    fn stage_wrench(&self, x: &Rigid, input: &StageInput, k: usize) -> Wrench {
        match input {
            StageInput::Speeds(w) => self.wrench_with_gains(&w[k], &self.gains_at(x)),
            StageInput::Wrench(w) => *w,
        }
    }

    /// Rotor wrench at the rotor speeds `omega` with the thrust gains `gains`.
    fn wrench_with_gains(&self, omega: &[f64; MAX_ROTORS], gains: &[f64; MAX_ROTORS]) -> Wrench {
        let mut thrust = 0.0;
        let mut torque = Vec3::zeros();
        for (i, r) in self.params.airframe.rotors().iter().enumerate() {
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

    /// External force (world NED, N) and torque (body FRD, N m) from the world at the state `x`:
    /// the constant disturbances of the parameters. Ground contact is a projection after each
    /// step ([`Plant::resolve_contact`]); ground and ceiling effect act through the thrust gains.
    fn environment_wrench(&self, _x: &Rigid) -> (Vec3, Vec3) {
        (self.params.force_ned_n, self.params.torque_frd_nm)
    }

    /// Time derivative of the rigid-body state under the actuator wrench `u`.
    fn derivative(&self, x: &Rigid, u: &Wrench) -> Rigid {
        let p = &self.params;
        let (f_ext_ned, tau_ext_frd) = self.environment_wrench(x);
        // Third column of R (body z in world) of the possibly non-unit quaternion, normalised.
        let q = &x.att;
        let (qw, qx, qy, qz) = (q.w, q.i, q.j, q.k);
        let n2 = q.norm_squared();
        let z_body_ned = Vec3::new(
            2.0 * (qx * qz + qw * qy),
            2.0 * (qy * qz - qw * qx),
            qw * qw - qx * qx - qy * qy + qz * qz,
        ) / n2;
        let accel = Vec3::new(0.0, 0.0, p.gravity_m_s2) - z_body_ned * (u.thrust_n / p.mass_kg)
            + f_ext_ned / p.mass_kg;
        let i_w = p.inertia_frd_kgm2 * x.rate;
        let ang_accel = self.inertia_inv * (u.torque_frd_nm + tau_ext_frd - x.rate.cross(&i_w));
        let q_dot = q * Quaternion::from_imag(x.rate) * 0.5;
        Rigid {
            pos: x.vel,
            vel: accel,
            att: q_dot,
            rate: ang_accel,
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
    fn rk4(&mut self, h: f64, u: &StageInput) {
        let x0 = self.rigid();
        let k1 = self.derivative(&x0, &self.stage_wrench(&x0, u, 0));
        let x1 = x0.add_scaled(0.5 * h, &k1);
        let k2 = self.derivative(&x1, &self.stage_wrench(&x1, u, 1));
        let x2 = x0.add_scaled(0.5 * h, &k2);
        let k3 = self.derivative(&x2, &self.stage_wrench(&x2, u, 1));
        let x3 = x0.add_scaled(h, &k3);
        let k4 = self.derivative(&x3, &self.stage_wrench(&x3, u, 2));
        let s = h / 6.0;
        let x1 = x0
            .add_scaled(s, &k1)
            .add_scaled(2.0 * s, &k2)
            .add_scaled(2.0 * s, &k3)
            .add_scaled(s, &k4);
        self.pos_ned_m = x1.pos;
        self.vel_ned_m_s = x1.vel;
        self.att_frd_to_ned = UnitQuaternion::new_normalize(x1.att);
        self.rate_frd_rad_s = x1.rate;
    }

    /// Recomputes the accelerations at the current state and actuation, with the contact
    /// reaction (normal force and friction) when the gear touches a surface; refreshes the
    /// contact's normal force.
    fn update_accelerations(&mut self) {
        let x = self.rigid();
        let u = self.actuator_wrench(&x);
        let d = self.derivative(&x, &u);
        let mut a = d.vel;
        let mut alpha = d.rate;
        if let Some(c) = self.contact.as_mut() {
            let a_n = if self.vel_ned_m_s.z < 0.0 {
                0.0
            } else {
                a.z.max(0.0)
            };
            c.normal_force_n = self.params.mass_kg * a_n;
            if a_n > 0.0 {
                a.z = 0.0;
                let mu_a = self.params.environment.friction_coefficient * a_n;
                let v = nalgebra::Vector2::new(self.vel_ned_m_s.x, self.vel_ned_m_s.y);
                let a_h = nalgebra::Vector2::new(a.x, a.y);
                let a_h = if v.norm() > 0.0 {
                    a_h - v.normalize() * mu_a
                } else if a_h.norm() <= mu_a {
                    nalgebra::Vector2::zeros()
                } else {
                    a_h * (1.0 - mu_a / a_h.norm())
                };
                a.x = a_h.x;
                a.y = a_h.y;
                alpha = Vec3::zeros();
            }
        }
        if self.ceiling_contact && self.vel_ned_m_s.z <= 0.0 {
            a.z = a.z.max(0.0);
        }
        self.accel_ned_m_s2 = a;
        self.ang_accel_frd_rad_s2 = alpha;
    }

    /// Contact from the current state alone (after construction or `set_state`): the gear
    /// touching or below a support surface under the centre of mass.
    fn detect_contact(&mut self) {
        let env = &self.params.environment;
        let top = self.pos_ned_m.z - self.params.top_height_m;
        self.ceiling_contact = env
            .ceiling_above(self.pos_ned_m.x, self.pos_ned_m.y, top, SUPPORT_TOLERANCE_M)
            .is_some_and(|c| top <= c + CONTACT_TOLERANCE_M);
        self.contact = None;
        if !env.has_support() {
            return;
        }
        let gear = self.pos_ned_m.z + self.params.landing_gear_height_m;
        if let Some(s) = env.support_below(
            self.pos_ned_m.x,
            self.pos_ned_m.y,
            gear,
            SUPPORT_TOLERANCE_M,
        ) {
            if gear >= s - CONTACT_TOLERANCE_M {
                // The load is filled in by update_accelerations.
                self.contact = Some(Contact {
                    surface_ned_m: s,
                    normal_force_n: 0.0,
                });
            }
        }
    }

    /// The contact projection after one RK4 sub-step of length `h` from the state `before` (see
    /// the module docs).
    fn resolve_contact(&mut self, before: &Rigid, h: f64) {
        self.resolve_ceiling(before);
        let env = &self.params.environment;
        if !env.has_support() {
            self.contact = None;
            return;
        }
        let gear_h = self.params.landing_gear_height_m;
        let gear_before = before.pos.z + gear_h;
        let Some(s) = env.support_below(
            self.pos_ned_m.x,
            self.pos_ned_m.y,
            gear_before,
            SUPPORT_TOLERANCE_M,
        ) else {
            self.contact = None;
            return;
        };
        let gear = self.pos_ned_m.z + gear_h;
        if gear < s - CONTACT_TOLERANCE_M {
            self.contact = None;
            return;
        }
        // Non-penetration and a perfectly inelastic impact.
        if gear > s {
            self.pos_ned_m.z = s - gear_h;
        }
        let mut impact_dv = 0.0;
        if self.vel_ned_m_s.z > 0.0 {
            impact_dv = self.vel_ned_m_s.z;
            self.vel_ned_m_s.z = 0.0;
        }
        // Load: what the free dynamics would push into the surface (none while separating).
        let x = self.rigid();
        let a_free = self.derivative(&x, &self.actuator_wrench(&x)).vel;
        let a_n = if self.vel_ned_m_s.z < 0.0 {
            0.0
        } else {
            a_free.z.max(0.0)
        };
        // Coulomb friction on the horizontal velocity, sticking when it suffices. The normal
        // impulse per unit mass over the sub-step is the downward velocity removed above: the
        // impact plus, while resting, the `a_n h` the free dynamics gained during the sub-step.
        let budget = self.params.environment.friction_coefficient * impact_dv;
        let speed = self.vel_ned_m_s.xy().norm();
        if speed <= budget {
            self.vel_ned_m_s.x = 0.0;
            self.vel_ned_m_s.y = 0.0;
            if a_n > 0.0 && before.vel.x == 0.0 && before.vel.y == 0.0 {
                self.pos_ned_m.x = before.pos.x;
                self.pos_ned_m.y = before.pos.y;
            }
        } else if budget > 0.0 {
            let scale = (speed - budget) / speed;
            self.vel_ned_m_s.x *= scale;
            self.vel_ned_m_s.y *= scale;
        }
        // Resting: held attitude (levelling out), no rotation.
        if a_n > 0.0 {
            let before_att = UnitQuaternion::new_normalize(before.att);
            let alpha = 1.0 - (-h / LEVELLING_TIME_CONSTANT_S).exp();
            self.att_frd_to_ned = level_toward(&before_att, alpha);
            self.rate_frd_rad_s = Vec3::zeros();
        }
        self.contact = Some(Contact {
            surface_ned_m: s,
            normal_force_n: self.params.mass_kg * a_n,
        });
    }
}

impl Plant {
    /// Ceiling contact after a sub-step: the vehicle's top cannot pass a ceiling it was under.
    fn resolve_ceiling(&mut self, before: &Rigid) {
        let env = &self.params.environment;
        let top_h = self.params.top_height_m;
        let Some(c) = env.ceiling_above(
            self.pos_ned_m.x,
            self.pos_ned_m.y,
            before.pos.z - top_h,
            SUPPORT_TOLERANCE_M,
        ) else {
            self.ceiling_contact = false;
            return;
        };
        let top = self.pos_ned_m.z - top_h;
        if top > c + CONTACT_TOLERANCE_M {
            self.ceiling_contact = false;
            return;
        }
        if top < c {
            self.pos_ned_m.z = c + top_h;
        }
        let mut dv = 0.0;
        if self.vel_ned_m_s.z < 0.0 {
            dv = -self.vel_ned_m_s.z;
            self.vel_ned_m_s.z = 0.0;
        }
        let budget = self.params.environment.friction_coefficient * dv;
        let speed = self.vel_ned_m_s.xy().norm();
        if speed <= budget {
            self.vel_ned_m_s.x = 0.0;
            self.vel_ned_m_s.y = 0.0;
        } else if budget > 0.0 {
            let scale = (speed - budget) / speed;
            self.vel_ned_m_s.x *= scale;
            self.vel_ned_m_s.y *= scale;
        }
        self.ceiling_contact = true;
    }
}

/// `q` rotated about a horizontal world axis by the fraction `alpha` of its tilt, towards level
/// (body z along world z); the heading is kept. Exactly `q` when already level.
fn level_toward(q: &UnitQuaternion<f64>, alpha: f64) -> UnitQuaternion<f64> {
    let b3 = q * Vec3::z();
    let axis = b3.cross(&Vec3::z());
    let s = axis.norm();
    if s == 0.0 && b3.z > 0.0 {
        return *q;
    }
    let angle = s.atan2(b3.z);
    let axis = if s > 1e-12 {
        Unit::new_normalize(axis)
    } else {
        Vec3::x_axis()
    };
    UnitQuaternion::from_axis_angle(&axis, alpha * angle) * q
}

fn all_finite(v: &Vec3) -> bool {
    v.iter().all(|c| c.is_finite())
}

/// Number and length of the sub-steps for `dt`, `None` when `dt` is not finite and > 0.
fn substeps(dt_s: f64) -> Option<(usize, f64)> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return None;
    }
    let n = ((dt_s / MAX_SUBSTEP_S).ceil() as usize).clamp(1, MAX_SUBSTEPS);
    Some((n, dt_s / n as f64))
}

/// Checks a vehicle state and converts its attitude to a unit quaternion.
fn checked_state(s: &VehicleState) -> Result<(Vec3, Vec3, UnitQuaternion<f64>, Vec3), PlantError> {
    let r = s.rot_frd_to_ned;
    let finite = all_finite(&s.pos_ned_m)
        && all_finite(&s.vel_ned_m_s)
        && all_finite(&s.rate_frd_rad_s)
        && r.iter().all(|v| v.is_finite());
    if !finite
        || (r.transpose() * r - Mat3::identity()).amax() > ROTATION_TOLERANCE
        || r.determinant() <= 0.0
    {
        return Err(PlantError::State);
    }
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    let q = UnitQuaternion::new_normalize(q.into_inner());
    Ok((s.pos_ned_m, s.vel_ned_m_s, q, s.rate_frd_rad_s))
}

#[cfg(test)]
mod tests {
    use super::*;
    use firmware::so3::{rot_from_axis_angle, rot_from_euler_zyx};

    const G: f64 = 9.81;

    fn iris_inertia() -> Mat3 {
        Mat3::from_diagonal(&Vec3::new(0.029125, 0.029125, 0.055225))
    }

    fn quad_params() -> PlantParams {
        PlantParams::new(Airframe::quad_x(), 1.5, iris_inertia())
    }

    fn quad_plant() -> Plant {
        Plant::new(quad_params(), VehicleState::at_rest(Vec3::zeros())).unwrap()
    }

    fn hover_speed(p: &PlantParams) -> f64 {
        let n = p.airframe.rotor_count() as f64;
        let c_t = p.airframe.rotors()[0].c_t;
        (p.mass_kg * p.gravity_m_s2 / (n * c_t)).sqrt()
    }

    /// A non-diagonal, physically valid inertia.
    fn skew_inertia() -> Mat3 {
        Mat3::new(1.2, 0.1, -0.05, 0.1, 1.5, 0.2, -0.05, 0.2, 2.4)
    }

    fn state_distance(a: &VehicleState, b: &VehicleState) -> f64 {
        (a.pos_ned_m - b.pos_ned_m).norm()
            + (a.vel_ned_m_s - b.vel_ned_m_s).norm()
            + (a.rot_frd_to_ned - b.rot_frd_to_ned).norm()
            + (a.rate_frd_rad_s - b.rate_frd_rad_s).norm()
    }

    #[test]
    fn free_fall_follows_g_t2_over_2() {
        let mut p = quad_plant();
        let dt = 1e-3;
        for k in 1..=1000 {
            p.step(&[0.0; MAX_ROTORS], dt);
            let t = k as f64 * dt;
            let s = p.state();
            assert!((s.pos_ned_m.z - 0.5 * G * t * t).abs() < 1e-9, "t = {t}");
            assert!((s.vel_ned_m_s.z - G * t).abs() < 1e-9);
        }
        let s = p.state();
        assert!(s.pos_ned_m.xy().norm() < 1e-12 && s.rate_frd_rad_s.norm() < 1e-12);
        assert!((p.accel_ned_m_s2() - Vec3::new(0.0, 0.0, G)).norm() < 1e-12);
        assert_eq!(p.rotor_wrench().thrust_n, 0.0);
    }

    #[test]
    fn hover_speed_keeps_quad_x_still() {
        let params = quad_params();
        let w = hover_speed(&params);
        let cmd = [w; MAX_ROTORS];
        let start = VehicleState::at_rest(Vec3::new(1.0, -2.0, -10.0));
        // Ideal motors, and lagging motors already spun up to hover speed.
        for tau in [0.0, 0.03] {
            let mut params = params.clone();
            params.motor_time_constant_s = tau;
            let mut p = Plant::new(params, start).unwrap();
            p.set_rotor_speeds_rad_s(&cmd);
            for _ in 0..1000 {
                p.step(&cmd, 1e-3);
            }
            let d = state_distance(&p.state(), &start);
            assert!(d < 1e-9, "tau = {tau}: drift {d}");
            assert!(p.accel_ned_m_s2().norm() < 1e-9);
            assert!((p.rotor_wrench().thrust_n - 1.5 * G).abs() < 1e-9);
        }
    }

    #[test]
    fn pure_yaw_torque_spins_up_linearly() {
        let mut p = quad_plant();
        let tau_z = 0.2;
        let i_zz = 0.055225;
        let wrench = Wrench {
            thrust_n: 1.5 * G,
            torque_frd_nm: Vec3::new(0.0, 0.0, tau_z),
        };
        let dt = 1e-3;
        for k in 1..=1000 {
            p.step_wrench(&wrench, dt);
            let t = k as f64 * dt;
            let w = p.state().rate_frd_rad_s;
            assert!((w.z - tau_z * t / i_zz).abs() < 1e-10 * (1.0 + w.z.abs()));
            assert!(w.x.abs() < 1e-15 && w.y.abs() < 1e-15);
        }
        // Yaw angle = 1/2 alpha t^2 (t = 1 s).
        let yaw = firmware::so3::euler_zyx(&p.state().rot_frd_to_ned).z;
        let expected = 0.5 * tau_z / i_zz;
        let wrapped = (expected + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        assert!((yaw - wrapped).abs() < 1e-9, "yaw {yaw} vs {wrapped}");
        // The same through the external torque with the rotors at rest.
        let mut params = quad_params();
        params.torque_frd_nm = Vec3::new(0.0, 0.0, tau_z);
        let mut q = Plant::new(params, VehicleState::at_rest(Vec3::zeros())).unwrap();
        for _ in 0..1000 {
            q.step(&[0.0; MAX_ROTORS], dt);
        }
        assert!((q.state().rate_frd_rad_s.z - tau_z / i_zz).abs() < 1e-10);
    }

    fn kinetic_energy_and_momentum(p: &Plant) -> (f64, Vec3) {
        let s = p.state();
        let i = p.params().inertia_frd_kgm2;
        let w = s.rate_frd_rad_s;
        (0.5 * w.dot(&(i * w)), s.rot_frd_to_ned * (i * w))
    }

    #[test]
    fn torque_free_spin_conserves_energy_and_world_momentum() {
        let mut params = PlantParams::new(Airframe::quad_x(), 1.5, skew_inertia());
        params.gravity_m_s2 = 0.0;
        let mut start = VehicleState::at_rest(Vec3::zeros());
        start.rate_frd_rad_s = Vec3::new(1.0, 0.5, 2.0); // not along a principal axis
        let mut p = Plant::new(params, start).unwrap();
        let (e0, l0) = kinetic_energy_and_momentum(&p);
        let zero = Wrench::default();
        let mut max_rate_change: f64 = 0.0;
        for _ in 0..10_000 {
            p.step_wrench(&zero, 1e-3);
            let (e, l) = kinetic_energy_and_momentum(&p);
            assert!((e - e0).abs() < 1e-6 * e0, "energy {e} vs {e0}");
            assert!((l - l0).norm() < 1e-6 * l0.norm(), "momentum {l} vs {l0}");
            max_rate_change =
                max_rate_change.max((p.state().rate_frd_rad_s - start.rate_frd_rad_s).norm());
        }
        // The body rate really moves (the case is not trivially steady).
        assert!(max_rate_change > 0.1, "{max_rate_change}");
        let r = p.state().rot_frd_to_ned;
        assert!((r.transpose() * r - Mat3::identity()).amax() < 1e-12);
        assert!((p.attitude().norm() - 1.0).abs() < 1e-14);
    }

    #[test]
    fn attitude_quaternion_stays_unit_on_a_fast_tumble() {
        let mut p = Plant::new(
            PlantParams::new(Airframe::quad_x(), 1.5, skew_inertia()),
            VehicleState::at_rest(Vec3::zeros()),
        )
        .unwrap();
        let mut s = p.state();
        s.rate_frd_rad_s = Vec3::new(20.0, -15.0, 25.0);
        p.set_state(s);
        for _ in 0..2000 {
            p.step_wrench(&Wrench::default(), MAX_SUBSTEP_S);
            let n = p.att_frd_to_ned.quaternion().norm();
            assert!((n - 1.0).abs() < 1e-12, "quaternion norm {n}");
        }
        let r = p.state().rot_frd_to_ned;
        assert!((r.transpose() * r - Mat3::identity()).amax() < 1e-12);
        assert!((r.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn external_force_gives_f_over_m() {
        let f = Vec3::new(0.5, -0.3, 0.2);
        let mut params = quad_params();
        params.force_ned_n = f;
        params.gravity_m_s2 = 0.0;
        let mut p = Plant::new(params, VehicleState::at_rest(Vec3::zeros())).unwrap();
        let a = f / 1.5;
        assert!((p.accel_ned_m_s2() - a).norm() < 1e-15);
        for _ in 0..500 {
            p.step(&[0.0; MAX_ROTORS], 1e-3);
        }
        let s = p.state();
        assert!((p.accel_ned_m_s2() - a).norm() < 1e-15);
        assert!((s.vel_ned_m_s - a * 0.5).norm() < 1e-12);
        assert!((s.pos_ned_m - a * 0.125).norm() < 1e-12);
        // With gravity and hover thrust the force is all that is left.
        let mut params = quad_params();
        params.force_ned_n = f;
        let w_hover = hover_speed(&params);
        let mut p = Plant::new(params, VehicleState::at_rest(Vec3::zeros())).unwrap();
        p.step(&[w_hover; MAX_ROTORS], 1e-3);
        assert!((p.accel_ned_m_s2() - a).norm() < 1e-9);
    }

    #[test]
    fn motor_lag_reaches_63_percent_at_tau() {
        let tau = 0.05;
        let mut params = quad_params();
        params.motor_time_constant_s = tau;
        let mut p = Plant::new(params.clone(), VehicleState::at_rest(Vec3::zeros())).unwrap();
        let cmd = [1000.0; MAX_ROTORS];
        let dt = 1e-3;
        for _ in 0..50 {
            p.step(&cmd, dt);
        }
        let expected = 1000.0 * (1.0 - (-1.0f64).exp());
        for w in &p.rotor_speeds_rad_s()[..4] {
            assert!((w - expected).abs() < 1e-9, "{w} vs {expected}");
            assert!((w / 1000.0 - 0.632).abs() < 1e-3);
        }
        // One long call (sub-stepped) lands on the same exact solution.
        let mut q = Plant::new(params, VehicleState::at_rest(Vec3::zeros())).unwrap();
        q.step(&cmd, tau);
        assert!((q.rotor_speeds_rad_s()[0] - expected).abs() < 1e-9);
        // tau = 0: the speed is the command at once.
        let mut r = quad_plant();
        r.step(&cmd, dt);
        assert_eq!(r.rotor_speeds_rad_s()[0], 1000.0);
    }

    #[test]
    fn lagging_thrust_is_integrated_inside_the_step() {
        // Level, no gravity: v_z(t) = -(n c_T / m) * integral of w(t)^2, w = c (1 - exp(-t/tau)).
        let tau = 0.04;
        let c = 900.0;
        let mut params = quad_params();
        params.motor_time_constant_s = tau;
        params.gravity_m_s2 = 0.0;
        let mut p = Plant::new(params, VehicleState::at_rest(Vec3::zeros())).unwrap();
        let t_end = 0.2;
        for _ in 0..200 {
            p.step(&[c; MAX_ROTORS], 1e-3);
        }
        let e1 = (-t_end / tau).exp();
        let integral = c * c * (t_end - 2.0 * tau * (1.0 - e1) + 0.5 * tau * (1.0 - e1 * e1));
        let k = 4.0 * Airframe::quad_x().rotors()[0].c_t / 1.5;
        // RK4 on v_dot(t) is Simpson's rule: error ~ h^4/2880 |f'''(T) - f'''(0)| ~ 4e-10 here.
        // Holding the start-of-step speed instead would be off by ~1e-3.
        let vz = p.state().vel_ned_m_s.z;
        assert!(
            (vz + k * integral).abs() < 1e-8,
            "{vz} vs {}",
            -k * integral
        );
    }

    /// Final state after `t_end` of a tumbling, thrusting vehicle stepped at `dt`.
    fn rotating_run(dt: f64, t_end: f64, rotors: bool) -> VehicleState {
        let mut params = PlantParams::new(Airframe::quad_x(), 1.5, skew_inertia() * 0.05);
        params.force_ned_n = Vec3::new(0.3, -0.2, 0.1);
        params.torque_frd_nm = Vec3::new(0.01, 0.0, -0.02);
        params.motor_time_constant_s = 0.03;
        let mut start = VehicleState::at_rest(Vec3::zeros());
        start.rot_frd_to_ned = rot_from_euler_zyx(0.3, -0.2, 0.5);
        start.rate_frd_rad_s = Vec3::new(4.0, -3.0, 6.0);
        let mut p = Plant::new(params, start).unwrap();
        let wrench = Wrench {
            thrust_n: 12.0,
            torque_frd_nm: Vec3::new(0.05, -0.03, 0.02),
        };
        let mut cmd = [0.0; MAX_ROTORS];
        cmd[..4].copy_from_slice(&[700.0, 650.0, 900.0, 800.0]);
        let n = (t_end / dt).round() as usize;
        for _ in 0..n {
            if rotors {
                p.step(&cmd, dt);
            } else {
                p.step_wrench(&wrench, dt);
            }
        }
        p.state()
    }

    #[test]
    fn rk4_is_fourth_order() {
        let t_end = 1.0;
        for rotors in [false, true] {
            let reference = rotating_run(1.0 / 8000.0, t_end, rotors);
            let err = |dt: f64| state_distance(&rotating_run(dt, t_end, rotors), &reference);
            let (e4, e2, e1) = (err(0.004), err(0.002), err(0.001));
            let (r1, r2) = (e4 / e2, e2 / e1);
            assert!(e4 > 1e-8, "error too small to measure: {e4}");
            for r in [r1, r2] {
                assert!(
                    (13.0..19.0).contains(&r),
                    "rotors {rotors}: ratios {r1} {r2} ({e4} {e2} {e1})"
                );
            }
        }
    }

    #[test]
    fn rotor_wrench_is_effectiveness_times_speed_squared() {
        for name in firmware::airframe::PRESET_NAMES {
            let af = Airframe::preset(name).unwrap();
            let params = PlantParams::new(af, 2.0, iris_inertia());
            let mut p = Plant::new(params, VehicleState::at_rest(Vec3::zeros())).unwrap();
            let mut cmd = [0.0; MAX_ROTORS];
            for (i, c) in cmd.iter_mut().enumerate().take(af.rotor_count()) {
                *c = 300.0 + 61.0 * i as f64 + 17.0 * ((i * i) % 5) as f64;
            }
            p.step(&cmd, 1e-3);
            let w = p.rotor_speeds_rad_s();
            assert_eq!(w, cmd);
            let w2 = nalgebra::SVector::<f64, MAX_ROTORS>::from_fn(|i, _| w[i] * w[i]);
            let expected = af.effectiveness() * w2;
            let got = p.rotor_wrench().as_vector();
            assert!(
                (got - expected).amax() < 1e-12 * expected.amax(),
                "{name}: {got} vs {expected}"
            );
            let thrusts: f64 = p.rotor_thrusts_n().iter().sum();
            assert!((thrusts - expected[0]).abs() < 1e-12 * expected[0]);
        }
    }

    #[test]
    fn thrust_gains_scale_thrust_and_its_moment_only() {
        let mut p = quad_plant();
        let w = 700.0;
        p.set_rotor_speeds_rad_s(&[w; MAX_ROTORS]);
        let base = p.rotor_wrench();
        assert!(base.torque_frd_nm.norm() < 1e-12);
        let mut gains = [1.0; MAX_ROTORS];
        gains[0] = 1.2; // rotor 1: front right (x = 0.13, y = 0.22), CCW
        p.set_rotor_thrust_gains(gains);
        let t1 = Airframe::quad_x().rotors()[0].c_t * w * w;
        let got = p.rotor_wrench();
        assert!((got.thrust_n - base.thrust_n - 0.2 * t1).abs() < 1e-12);
        let expected_torque = Vec3::new(-0.22 * 0.2 * t1, 0.13 * 0.2 * t1, 0.0);
        assert!((got.torque_frd_nm - expected_torque).norm() < 1e-12);
        assert!((p.rotor_thrusts_n()[0] - 1.2 * t1).abs() < 1e-12);
        p.set_rotor_thrust_gains([f64::NAN; MAX_ROTORS]);
        assert_eq!(p.rotor_thrust_gains(), [1.0; MAX_ROTORS]);
        p.set_rotor_thrust_gains([-3.0; MAX_ROTORS]);
        assert_eq!(p.rotor_wrench().thrust_n, 0.0);
    }

    #[test]
    fn commands_are_clamped_and_non_finite_ones_are_omega_min() {
        let rotors = Airframe::quad_x();
        let af = Airframe::new(rotors.rotors(), 100.0, 1000.0).unwrap();
        let params = PlantParams::new(af, 1.5, iris_inertia());
        let mut p = Plant::new(params, VehicleState::at_rest(Vec3::zeros())).unwrap();
        assert_eq!(p.rotor_speeds_rad_s(), [100.0; MAX_ROTORS]);
        let mut cmd = [500.0; MAX_ROTORS];
        cmd[0] = f64::NAN;
        cmd[1] = f64::INFINITY;
        cmd[2] = 5000.0;
        cmd[3] = -20.0;
        p.step(&cmd, 1e-3);
        assert_eq!(&p.rotor_speeds_rad_s()[..4], &[100.0, 100.0, 1000.0, 100.0]);
        assert!(all_finite(&p.state().pos_ned_m) && all_finite(&p.accel_ned_m_s2()));
        // Non-finite wrench components count as zero.
        p.step_wrench(
            &Wrench {
                thrust_n: f64::NAN,
                torque_frd_nm: Vec3::new(f64::INFINITY, 0.0, 0.0),
            },
            1e-3,
        );
        assert_eq!(p.rotor_wrench(), Wrench::default());
        assert!(state_is_finite(&p.state()));
    }

    fn state_is_finite(s: &VehicleState) -> bool {
        all_finite(&s.pos_ned_m)
            && all_finite(&s.vel_ned_m_s)
            && all_finite(&s.rate_frd_rad_s)
            && s.rot_frd_to_ned.iter().all(|v| v.is_finite())
    }

    #[test]
    fn bad_dt_does_nothing_and_long_dt_is_substepped() {
        let mut p = quad_plant();
        let before = p.state();
        for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            p.step(&[0.0; MAX_ROTORS], dt);
            p.step_wrench(&Wrench::default(), dt);
        }
        assert_eq!(p.state(), before);
        // A tumbling vehicle stepped by 2 s in one call stays finite and matches 1 ms steps.
        let mut start = VehicleState::at_rest(Vec3::zeros());
        start.rate_frd_rad_s = Vec3::new(3.0, 1.0, -2.0);
        let mut a = quad_plant();
        a.set_state(start);
        let mut b = a.clone();
        a.step(&[800.0; MAX_ROTORS], 2.0);
        for _ in 0..2000 {
            b.step(&[800.0; MAX_ROTORS], 1e-3);
        }
        assert!(state_is_finite(&a.state()));
        assert!(state_distance(&a.state(), &b.state()) < 1e-6);
    }

    #[test]
    fn invalid_parameters_and_states_are_refused() {
        let ok = quad_params();
        let rest = VehicleState::at_rest(Vec3::zeros());
        type Breaker = fn(&mut PlantParams);
        let cases: [(Breaker, PlantError); 9] = [
            (|p| p.mass_kg = 0.0, PlantError::Mass),
            (|p| p.mass_kg = f64::NAN, PlantError::Mass),
            (|p| p.inertia_frd_kgm2[(2, 2)] = -1.0, PlantError::Inertia),
            (|p| p.inertia_frd_kgm2[(0, 1)] = 0.01, PlantError::Inertia),
            (
                |p| p.motor_time_constant_s = -0.1,
                PlantError::MotorTimeConstant,
            ),
            (
                |p| p.force_ned_n.x = f64::INFINITY,
                PlantError::ExternalForce,
            ),
            (|p| p.torque_frd_nm.y = f64::NAN, PlantError::ExternalTorque),
            (|p| p.gravity_m_s2 = f64::NAN, PlantError::Gravity),
            (
                |p| p.airframe.omega_max_rad_s = -1.0,
                PlantError::SpeedLimits,
            ),
        ];
        for (break_it, err) in cases {
            let mut p = ok.clone();
            break_it(&mut p);
            assert_eq!(Plant::new(p.clone(), rest).err(), Some(err));
            assert_eq!(p.validate(), Err(err));
        }
        let mut bad = rest;
        bad.rot_frd_to_ned[(0, 0)] = 2.0;
        assert_eq!(Plant::new(ok.clone(), bad).err(), Some(PlantError::State));
        bad.rot_frd_to_ned = -Mat3::identity(); // orthogonal, det -1
        assert_eq!(Plant::new(ok.clone(), bad).err(), Some(PlantError::State));
        bad = rest;
        bad.vel_ned_m_s.y = f64::NAN;
        let mut p = Plant::new(ok.clone(), rest).unwrap();
        assert_eq!(p.try_set_state(bad), Err(PlantError::State));
        assert_eq!(p.state(), rest);
        let mut broken = ok.clone();
        broken.mass_kg = -1.0;
        assert_eq!(p.set_params(broken), Err(PlantError::Mass));
        assert_eq!(p.params(), &ok);
    }

    #[test]
    #[should_panic(expected = "params_mut")]
    fn invalid_params_through_params_mut_panic_at_next_step() {
        let mut p = quad_plant();
        p.params_mut().mass_kg = 0.0;
        p.step(&[0.0; MAX_ROTORS], 1e-3);
    }

    #[test]
    fn params_mut_and_set_state_take_effect() {
        let mut p = quad_plant();
        let r = rot_from_axis_angle(&Vec3::new(0.0, 0.6, 0.8), 0.7);
        let mut s = VehicleState::at_rest(Vec3::new(1.0, 2.0, -3.0));
        s.rot_frd_to_ned = r;
        s.vel_ned_m_s = Vec3::new(0.1, 0.0, 0.0);
        p.set_state(s);
        assert!(state_distance(&p.state(), &s) < 1e-14);
        p.params_mut().gravity_m_s2 = 0.0;
        p.params_mut().force_ned_n = Vec3::new(0.0, 3.0, 0.0);
        p.step(&[0.0; MAX_ROTORS], 1e-3);
        assert!((p.accel_ned_m_s2() - Vec3::new(0.0, 2.0, 0.0)).norm() < 1e-12);
        // Tilted hover thrust: the acceleration points along -R e3 (plus g).
        let mut q = quad_plant();
        q.set_state(s);
        let w = hover_speed(q.params());
        q.step(&[w; MAX_ROTORS], 1e-3);
        let z_body = q.state().rot_frd_to_ned.column(2).into_owned();
        let a = q.accel_ned_m_s2();
        assert!((a - (Vec3::new(0.0, 0.0, G) - z_body * G)).norm() < 1e-9);
    }
}
