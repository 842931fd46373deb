//! Disturbances of the plant: wind through a body drag model, a seeded gust process, a payload
//! (mass added or dropped in flight) and a constant external wrench.
//!
//! Owns [`Disturbance`] (what the user sets, validated by [`Plant::set_disturbance`]), the gust
//! process ([`Gust`]: a first-order Gauss-Markov process per world axis, seeded, deterministic),
//! the drag force and the loads one RK4 step sees ([`Loads`]). May use `firmware` math types and
//! the plant's parameters only. Frames: wind, gust and the external force world NED; the external
//! torque body FRD. Units SI. The model and its coefficients are documented in
//! `docs/disturbances.md`.
//!
//! # Drag
//! `F_drag = -1/2 rho CdA |v_rel| v_rel`, `v_rel = v - (wind + gust)` (world NED, m/s), with
//! `rho` = [`AIR_DENSITY_KG_M3`] and `CdA` = [`PlantParams::drag_area_m2`] (isotropic, acting at
//! the centre of mass: no drag torque). A plant built by [`PlantParams::new`] has `CdA = 0` (no
//! air: the seed reproductions are unchanged); the presets use [`DEFAULT_DRAG_AREA_M2`].
//!
//! # Gust
//! Per axis, `g_{k+1} = a g_k + sqrt(1 - a^2) n_k`, `a = exp(-h / T)`, `n_k ~ N(0, 1)` from a
//! xorshift generator seeded with [`Disturbance::gust_seed`] (Box-Muller), `T` =
//! [`GUST_TIME_CONSTANT_S`]; the gust velocity is `gust_amplitude_m_s * g` (so the amplitude is the
//! stationary standard deviation per axis). The process starts at 0 and steps once per plant
//! sub-step (held constant over it). The same seed and the same step sequence give the same gusts.
//!
//! # Payload
//! A point mass at the centre of mass: the true mass is `mass_kg + payload_kg`; the inertia is
//! unchanged. Setting it mid-flight is a step change (a payload dropped on or released).

use firmware::Vec3;
use rand_core::{Rng, SeedableRng};
use rand_xorshift::XorShiftRng;

use super::params::{PlantError, PlantParams};
use super::rigid_body::all_finite;
use super::Plant;

/// Air density, kg/m^3: ISA sea level (15 C, 101325 Pa).
pub const AIR_DENSITY_KG_M3: f64 = 1.225;
/// Drag area `Cd A` of the preset vehicles, m^2: `Cd` = 1.0 (a bluff body, Hoerner, Fluid-Dynamic
/// Drag, ch. 3) times a frontal area of 0.05 m^2 (an Iris-sized quad: 0.55 m span, about 0.09 m
/// of body and propeller disc seen edge-on). 4 m/s of wind gives 0.49 N.
pub const DEFAULT_DRAG_AREA_M2: f64 = 0.05;
/// Correlation time of the gust process, s (a Dryden-like low-altitude gust seen by a hovering
/// vehicle: a few seconds; fixed).
pub const GUST_TIME_CONSTANT_S: f64 = 2.0;
/// Largest accepted wind speed |wind|, m/s.
pub const MAX_WIND_M_S: f64 = 50.0;
/// Largest accepted gust amplitude, m/s.
pub const MAX_GUST_M_S: f64 = 20.0;
/// Payload bound: `payload_kg` must be below this many times the plant's own mass.
pub const MAX_PAYLOAD_MASS_RATIO: f64 = 10.0;
/// Largest accepted |external force|, N.
pub const MAX_EXT_FORCE_N: f64 = 1000.0;
/// Largest accepted |external torque|, N m.
pub const MAX_EXT_TORQUE_NM: f64 = 100.0;

/// What disturbs the plant, on top of [`PlantParams::force_ned_n`] / [`PlantParams::torque_frd_nm`].
/// `Default` is no disturbance.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Disturbance {
    /// Mean wind (air velocity), world NED, m/s; |wind| <= [`MAX_WIND_M_S`].
    pub wind_ned_m_s: Vec3,
    /// Gust standard deviation per world axis, m/s, in [0, [`MAX_GUST_M_S`]]; 0 = no gust.
    pub gust_amplitude_m_s: f64,
    /// Seed of the gust process (any value; the same seed gives the same gusts).
    pub gust_seed: u64,
    /// Payload at the centre of mass, kg, in [0, [`MAX_PAYLOAD_MASS_RATIO`] x plant mass).
    pub payload_kg: f64,
    /// Constant external force, world NED, N; |F| <= [`MAX_EXT_FORCE_N`].
    pub ext_force_ned_n: Vec3,
    /// Constant external torque, body FRD, N m; |tau| <= [`MAX_EXT_TORQUE_NM`].
    pub ext_torque_frd_nm: Vec3,
}

impl Disturbance {
    /// Checks every value against the bounds above for a plant of own mass `mass_kg`.
    pub fn validate(&self, mass_kg: f64) -> Result<(), PlantError> {
        let w = &self.wind_ned_m_s;
        if !all_finite(w) || w.norm() > MAX_WIND_M_S {
            return Err(PlantError::Wind);
        }
        let g = self.gust_amplitude_m_s;
        if !(g.is_finite() && (0.0..=MAX_GUST_M_S).contains(&g)) {
            return Err(PlantError::Gust);
        }
        let m = self.payload_kg;
        if !(m.is_finite() && m >= 0.0 && m < MAX_PAYLOAD_MASS_RATIO * mass_kg) {
            return Err(PlantError::Payload);
        }
        let f = &self.ext_force_ned_n;
        if !all_finite(f) || f.norm() > MAX_EXT_FORCE_N {
            return Err(PlantError::ExternalForce);
        }
        let t = &self.ext_torque_frd_nm;
        if !all_finite(t) || t.norm() > MAX_EXT_TORQUE_NM {
            return Err(PlantError::ExternalTorque);
        }
        Ok(())
    }
}

/// The seeded gust process (unit standard deviation per axis; scaled by the amplitude).
#[derive(Clone, Debug)]
pub(super) struct Gust {
    rng: XorShiftRng,
    seed: u64,
    /// Current unit-variance state per world axis.
    unit: Vec3,
}

impl Gust {
    /// The process of `seed`, at 0.
    pub fn new(seed: u64) -> Self {
        Self {
            rng: XorShiftRng::seed_from_u64(seed),
            seed,
            unit: Vec3::zeros(),
        }
    }

    /// The seed it was started with.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The unit-variance state, world NED.
    pub fn unit(&self) -> Vec3 {
        self.unit
    }

    /// One exact step of length `h_s` (s, > 0) of the Gauss-Markov process.
    pub fn step(&mut self, h_s: f64) {
        let a = (-h_s / GUST_TIME_CONSTANT_S).exp();
        let b = (1.0 - a * a).max(0.0).sqrt();
        let n = Vec3::new(self.normal(), self.normal(), self.normal());
        self.unit = self.unit * a + n * b;
    }

    /// A standard normal sample (Box-Muller on two uniforms in (0, 1]).
    fn normal(&mut self) -> f64 {
        let u = |r: &mut XorShiftRng| ((r.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
        let (u1, u2) = (u(&mut self.rng), u(&mut self.rng));
        (-2.0 * u1.ln()).sqrt() * (core::f64::consts::TAU * u2).cos()
    }
}

/// What the rigid-body derivative needs besides the actuator wrench: the true mass, the air
/// velocity for the drag, the drag factor and the constant external wrench (parameters plus
/// disturbance).
#[derive(Clone, Copy, Debug)]
pub(super) struct Loads {
    /// True mass (plant plus payload), kg.
    pub mass_kg: f64,
    /// Air velocity (wind plus gust), world NED, m/s.
    pub air_ned_m_s: Vec3,
    /// `1/2 rho CdA`, kg/m.
    pub drag_factor_kg_m: f64,
    /// Constant external force, world NED, N.
    pub force_ned_n: Vec3,
    /// Constant external torque, body FRD, N m.
    pub torque_frd_nm: Vec3,
}

impl Loads {
    /// Drag force at the vehicle velocity `vel_ned_m_s`, world NED, N.
    pub fn drag_ned_n(&self, vel_ned_m_s: &Vec3) -> Vec3 {
        // No drag area (the seed's vehicles): zero, without the norm's square root.
        if self.drag_factor_kg_m == 0.0 {
            return Vec3::zeros();
        }
        let v_rel = vel_ned_m_s - self.air_ned_m_s;
        -v_rel * (self.drag_factor_kg_m * v_rel.norm())
    }
}

impl Plant {
    /// Sets the disturbance after validating it ([`Disturbance::validate`]); the plant is unchanged
    /// on error. A new `gust_seed` restarts the gust process at 0 with that seed; a new amplitude
    /// scales the current gust.
    pub fn set_disturbance(&mut self, d: Disturbance) -> Result<(), PlantError> {
        d.validate(self.params.mass_kg)?;
        if d.gust_seed != self.gust.seed() {
            self.gust = Gust::new(d.gust_seed);
        }
        self.disturbance = d;
        self.update_accelerations();
        Ok(())
    }

    /// The current disturbance.
    pub fn disturbance(&self) -> Disturbance {
        self.disturbance
    }

    /// True mass: the plant's mass plus the payload, kg.
    pub fn true_mass_kg(&self) -> f64 {
        self.params.mass_kg + self.disturbance.payload_kg
    }

    /// Current gust velocity, world NED, m/s (0 without gust).
    pub fn gust_ned_m_s(&self) -> Vec3 {
        self.gust.unit() * self.disturbance.gust_amplitude_m_s
    }

    /// Current air velocity (wind plus gust), world NED, m/s.
    pub fn air_velocity_ned_m_s(&self) -> Vec3 {
        self.disturbance.wind_ned_m_s + self.gust_ned_m_s()
    }

    /// Current aerodynamic drag force on the body, world NED, N.
    pub fn drag_force_ned_n(&self) -> Vec3 {
        self.loads().drag_ned_n(&self.vel_ned_m_s)
    }

    /// The loads of the next step (current gust).
    pub(super) fn loads(&self) -> Loads {
        loads_of(&self.params, &self.disturbance, self.air_velocity_ned_m_s())
    }

    /// Advances the gust by one sub-step of `h_s` (no draw without gust, so a gust-free run does
    /// not depend on the step sequence).
    pub(super) fn step_gust(&mut self, h_s: f64) {
        if self.disturbance.gust_amplitude_m_s > 0.0 {
            self.gust.step(h_s);
        }
    }
}

/// The loads of parameters `p` under disturbance `d` with the air velocity `air_ned_m_s`.
fn loads_of(p: &PlantParams, d: &Disturbance, air_ned_m_s: Vec3) -> Loads {
    Loads {
        mass_kg: p.mass_kg + d.payload_kg,
        air_ned_m_s,
        drag_factor_kg_m: 0.5 * AIR_DENSITY_KG_M3 * p.drag_area_m2,
        force_ned_n: p.force_ned_n + d.ext_force_ned_n,
        torque_frd_nm: p.torque_frd_nm + d.ext_torque_frd_nm,
    }
}
