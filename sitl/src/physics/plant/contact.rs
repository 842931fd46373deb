//! Contact: the landing gear on the ground plane or a box top, the vehicle's top under a ceiling,
//! by projection (complementarity) after each RK4 sub-step, with Coulomb friction and levelling
//! of a resting vehicle (see the plant's module docs, "Ground contact").
//!
//! Owns [`Contact`], the contact tolerances, the projection steps of [`Plant`] (ground and
//! ceiling), the contact reaction in the reported accelerations, and the levelling rotation.
//!
//! May use `firmware` math types, [`crate::physics::environment`] (support and ceiling surfaces)
//! and the plant's own state; nothing else. World frame NED (z down), SI units.

use firmware::Vec3;
use nalgebra::{Unit, UnitQuaternion};

use super::rigid_body::Rigid;
use super::Plant;

/// Time constant with which a resting vehicle's tilt decays to level, s.
pub const LEVELLING_TIME_CONSTANT_S: f64 = 0.02;

/// The gear counts as touching a surface when within this distance above it, m.
pub const CONTACT_TOLERANCE_M: f64 = 1e-9;

/// A box top supports a vehicle whose gear was at most this far below it before the step, m.
pub(super) const SUPPORT_TOLERANCE_M: f64 = 1e-6;

/// The vehicle's landing gear touching a support surface (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// z (NED) of the supporting surface (0 for the ground plane, a box top's z), m.
    pub surface_ned_m: f64,
    /// Normal force of the surface on the vehicle, N, >= 0; 0 = touching without load (lifting
    /// off, or an impact while thrusting up).
    pub normal_force_n: f64,
}

impl Plant {
    /// Contact from the current state alone (after construction or `set_state`): the gear
    /// touching or below a support surface under the centre of mass.
    pub(super) fn detect_contact(&mut self) {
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

    /// The contact reaction on the free accelerations `a` (world NED, m/s^2) and `alpha` (body
    /// FRD, rad/s^2) at the current state: normal force and friction when the gear carries load,
    /// no upward acceleration through a touched ceiling. Refreshes the contact's normal force.
    pub(super) fn apply_contact_reaction(&mut self, a: &mut Vec3, alpha: &mut Vec3) {
        let mass_kg = self.true_mass_kg();
        if let Some(c) = self.contact.as_mut() {
            let a_n = if self.vel_ned_m_s.z < 0.0 {
                0.0
            } else {
                a.z.max(0.0)
            };
            c.normal_force_n = mass_kg * a_n;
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
                *alpha = Vec3::zeros();
            }
        }
        if self.ceiling_contact && self.vel_ned_m_s.z <= 0.0 {
            a.z = a.z.max(0.0);
        }
    }

    /// The contact projection after one RK4 sub-step of length `h` (s) from the state `before`
    /// (see the plant's module docs).
    pub(super) fn resolve_contact(&mut self, before: &Rigid, h: f64) {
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
        let a_free = self.free_derivative(&self.rigid()).vel;
        let a_n = if self.vel_ned_m_s.z < 0.0 {
            0.0
        } else {
            a_free.z.max(0.0)
        };
        // Coulomb friction on the horizontal velocity, sticking when it suffices. The normal
        // impulse per unit mass over the sub-step is the downward velocity removed above: the
        // impact plus, while resting, the `a_n h` the free dynamics gained during the sub-step.
        let budget = self.params.environment.friction_coefficient * impact_dv;
        if friction_impulse(&mut self.vel_ned_m_s, budget)
            && a_n > 0.0
            && before.vel.x == 0.0
            && before.vel.y == 0.0
        {
            self.pos_ned_m.x = before.pos.x;
            self.pos_ned_m.y = before.pos.y;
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
            normal_force_n: self.true_mass_kg() * a_n,
        });
    }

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
        friction_impulse(&mut self.vel_ned_m_s, budget);
        self.ceiling_contact = true;
    }
}

/// Coulomb friction on the horizontal part of `vel` (world NED, m/s): it loses at most `budget`
/// (m/s, the friction coefficient times the normal impulse per unit mass). Returns true when the
/// budget suffices and the vehicle sticks (horizontal velocity 0).
fn friction_impulse(vel: &mut Vec3, budget: f64) -> bool {
    let speed = vel.xy().norm();
    if speed <= budget {
        vel.x = 0.0;
        vel.y = 0.0;
        true
    } else {
        if budget > 0.0 {
            let scale = (speed - budget) / speed;
            vel.x *= scale;
            vel.y *= scale;
        }
        false
    }
}

/// `q` rotated about a horizontal world axis by the fraction `alpha` (0..=1) of its tilt, towards
/// level (body z along world z); the heading is kept. Exactly `q` when already level.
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
