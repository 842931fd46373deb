//! The multicopter land detector: ground contact from velocity, ground distance and thrust, and
//! the landed verdict after it persisted.

use crate::{Real, Vec3};
use nalgebra::ComplexField;

/// Inputs of the [`LandDetector`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandDetectorInput {
    /// Velocity, NED, m/s.
    pub vel_ned_m_s: Vec3,
    /// Distance to the ground, m, if known.
    pub alt_above_ground_m: Option<Real>,
    /// Commanded collective thrust / (m g); NaN = unknown.
    pub thrust_to_weight: Real,
}

/// Multicopter land detector.
///
/// *Ground contact* this step when the vehicle is still (|v_z| <= 0.25 m/s, |v_xy| <= 1.5 m/s) and
/// - the ground distance is known: it is <= 0.3 m and the thrust is below 0.9 of the weight
///   (or unknown), or
/// - the ground distance is unknown: the thrust is known and below 0.3 of the weight (the ground,
///   not the rotors, carries the vehicle).
///
/// *Landed* after ground contact for 0.5 s without a break; *in air* as soon as there is no
/// ground contact. It starts landed. [`LandDetector::ground_contact_now`] is the contact of the
/// last update before that hysteresis (PX4's `ground_contact` stage, which gates the momentum
/// estimator's compensation: `vehicle::config`). The thrust is the commanded collective (the
/// controller's setpoint, PX4's `actuator_controls` throttle), not what the allocator produced. It runs whether armed or not (a disarmed vehicle that falls
/// is in the air), so "arming in flight" can be refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandDetector {
    landed: bool,
    contact: bool,
    contact_since_s: Option<Real>,
}

impl Default for LandDetector {
    fn default() -> Self {
        Self::new()
    }
}

impl LandDetector {
    /// Max vertical speed for ground contact, m/s.
    pub const VZ_MAX_M_S: Real = 0.25;
    /// Max horizontal speed for ground contact, m/s.
    pub const VXY_MAX_M_S: Real = 1.5;
    /// Max ground distance for ground contact (when known), m.
    pub const ALT_MAX_M: Real = 0.3;
    /// Thrust/weight below which the vehicle rests on the ground (ground distance known).
    pub const THRUST_GROUND: Real = 0.9;
    /// Thrust/weight below which the vehicle rests on the ground (ground distance unknown).
    pub const THRUST_LOW: Real = 0.3;
    /// Ground contact needed this long to declare landed, s.
    pub const TRIGGER_S: Real = 0.5;

    /// Landed.
    pub const fn new() -> Self {
        Self {
            landed: true,
            contact: true,
            contact_since_s: None,
        }
    }

    /// Ground contact by the rules above (no time hysteresis).
    pub fn ground_contact(input: &LandDetectorInput) -> bool {
        let v = &input.vel_ned_m_s;
        let still = ComplexField::abs(v.z) <= Self::VZ_MAX_M_S
            && crate::fastmath::sqrt(v.x * v.x + v.y * v.y) <= Self::VXY_MAX_M_S;
        let t = input.thrust_to_weight;
        let resting = match input.alt_above_ground_m {
            Some(h) if h.is_finite() => {
                h <= Self::ALT_MAX_M && (t.is_nan() || t < Self::THRUST_GROUND)
            }
            _ => t < Self::THRUST_LOW,
        };
        still && resting
    }

    /// Update with this step's input; returns `landed`.
    pub fn update(&mut self, now_s: Real, input: &LandDetectorInput) -> bool {
        self.contact = Self::ground_contact(input);
        if self.contact {
            let since = *self.contact_since_s.get_or_insert(now_s);
            if now_s - since >= Self::TRIGGER_S - 1e-6 {
                self.landed = true;
            }
        } else {
            self.contact_since_s = None;
            self.landed = false;
        }
        self.landed
    }

    /// Landed.
    pub fn landed(&self) -> bool {
        self.landed
    }

    /// Ground contact at the last update (no time hysteresis; true at start).
    pub fn ground_contact_now(&self) -> bool {
        self.contact
    }
}
