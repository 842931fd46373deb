//! The world around the vehicle: the ground plane, an optional ceiling plane and axis-aligned
//! boxes (tables, shelves, beams), and what they do to the rotors (ground and ceiling effect,
//! seed Exercise 3, eq. 26-27). Ground *contact* (the vehicle resting on a surface) is solved by
//! the plant ([`crate::physics::plant`]) against the support surfaces this module describes.
//!
//! # Surfaces (world NED, z down, m)
//! - Ground plane `z = 0` ([`Environment::ground`]).
//! - Ceiling plane `z = ceiling_ned_m` ([`Environment::ceiling_ned_m`]; above the ground means
//!   `ceiling_ned_m < 0`).
//! - Boxes [`BoxSurface`] `min_ned_m <= p <= max_ned_m`. Their top face (`z = min_ned_m.z`) acts as
//!   a ground for what is above it, their bottom face (`z = max_ned_m.z`) as a ceiling for what is
//!   below it, each only inside the box's horizontal footprint, for the rotor effects and for
//!   contact. Box sides are not obstacles: a vehicle flying sideways into a box is not stopped
//!   (no wall contact, no wall effect).
//!
//! # Per-rotor thrust gain
//! Rotor `i` at world position `p_i` with radius `rho` sees, below it, the nearest surfaces
//! under its disc and, above it, the nearest surfaces over its disc. Its thrust is multiplied by
//!
//! ```text
//! k_i = k_below(p_i) * k_above(p_i)
//! ground (eq. 26, Cheeseman & Bennett 1955):  k_ge(h) = 1 / (1 - (rho / (4 h))^2)
//! ceiling (eq. 27, Sanchez-Cuevas et al.):    k_ce(d) = 1 / (1 - (1/k1) (rho / (d + k2))^2)
//! ```
//!
//! with `h` the rotor's height above the surface below and `d` its distance to the surface above.
//! A rotor disc only partly over a box face (the seed's grasping case, a vehicle over a table
//! edge) gets the coverage-weighted mean: with `f` the fraction of the disc area inside the box
//! footprint, `k = f k(h_box) + (1 - f) k(h_next)`, where `h_next` is the next surface under the
//! rest of the disc (another box, the ground, or nothing: gain 1). Coverage is the exact circular
//! segment fraction across each footprint edge, multiplied over x and y (exact where the disc
//! crosses one edge, an approximation at a corner). Several boxes under one rotor are taken
//! nearest first, each covering its fraction of what the nearer ones left uncovered.
//!
//! # Clamps (where the formulas diverge)
//! - Ground: eq. (26) has its pole at `h = rho/4`, where it predicts unbounded thrust. The height
//!   is floored at [`GROUND_MIN_HEIGHT_OVER_RADIUS`] `* rho` (a judgement call), so
//!   `k_ge <= 4/3`, continuous, flat below the floor.
//! - Ceiling: the distance is floored at 0 (a rotor at the ceiling), which with the default
//!   `k2 > 0` keeps eq. (27) finite (`k_ce(0) = 1.5` with the defaults).
//! - Any gain is capped at [`MAX_THRUST_GAIN`] (a user's `k1`, `k2` can put eq. (27)'s pole in
//!   range); the cap is reached only through such parameters.
//!
//! # Ceiling-effect parameters
//! Eq. (27) is the empirical model of Sanchez-Cuevas, Heredia and Ollero, "Multirotor UAS for
//! bridge inspection by contact using the ceiling effect", ICUAS 2017 (extended in Sensors 19(2)
//! 305, 2019), whose `k1`, `k2` are fitted per propeller. Octolink's defaults
//! ([`DEFAULT_CEILING_K1`] = 12, `k2` = [`DEFAULT_CEILING_K2_OVER_RADIUS`] `* rho` = `rho/2`) are
//! an Octolink choice giving plausible magnitudes, not fitted values of that rig: about +50 %
//! thrust with the rotor against the ceiling, about +17 % at `d = rho/4`, +4 % at `d = rho`, and
//! < 0.5 % beyond two rotor diameters (`d >= 4 rho`); stronger than the ground effect very close
//! to the surface and weaker at mid distance. Both are parameters
//! (scenario keys `environment.ceiling_k1`, `environment.ceiling_k2_m`); see
//! `docs/ground-ceiling-effect.md`.

//!
//! # Submodules
//! [`surfaces`] (boxes and disc coverage), [`gains`] (eq. 26-27, clamps, parameters). This module
//! owns [`Environment`] (what is where, validation, the support and ceiling queries and the
//! layered per-rotor gain). May use `firmware` math types only.

pub mod gains;
pub mod surfaces;
#[cfg(test)]
mod tests;

pub use gains::{
    ceiling_effect_gain, ground_effect_gain, RotorEffects, DEFAULT_CEILING_K1,
    DEFAULT_CEILING_K2_OVER_RADIUS, DEFAULT_FRICTION_COEFFICIENT, GROUND_MIN_HEIGHT_OVER_RADIUS,
    MAX_THRUST_GAIN,
};
pub use surfaces::BoxSurface;

use firmware::Vec3;

/// Why an environment was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnvironmentError {
    /// `ceiling_ned_m` not finite, or not above the ground plane (>= 0) with the ground on.
    Ceiling,
    /// Box `i` has a non-finite corner or `min_ned_m >= max_ned_m` on some axis.
    Box(usize),
    /// Friction coefficient not finite or < 0.
    Friction,
    /// `ceiling_k1` not finite and > 0, or `ceiling_k2_m` not finite and >= 0.
    CeilingParameters,
    /// `rotor_radius_m` not finite and > 0.
    RotorRadius,
}

impl core::fmt::Display for EnvironmentError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Ceiling => f.write_str(
                "ceiling z must be finite and, with the ground on, < 0 (above the ground)",
            ),
            Self::Box(i) => write!(
                f,
                "box {i} must have finite corners with min_ned_m < max_ned_m on every axis"
            ),
            Self::Friction => f.write_str("friction coefficient must be finite and >= 0"),
            Self::CeilingParameters => {
                f.write_str("ceiling_k1 must be finite and > 0, ceiling_k2_m finite and >= 0")
            }
            Self::RotorRadius => f.write_str("rotor radius override must be finite and > 0"),
        }
    }
}

impl std::error::Error for EnvironmentError {}

/// The world's surfaces and their effects. `Environment::default()` is empty space (no ground,
/// no ceiling, no boxes): the seed scenarios. The SITL uses
/// `Environment { ground: true, ..Environment::default() }`.
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    /// Ground plane at z = 0 (NED): support for landing and resting, and ground effect.
    pub ground: bool,
    /// z (NED, m) of a ceiling plane (ceiling effect, and contact with the vehicle's top);
    /// `None` = none.
    pub ceiling_ned_m: Option<f64>,
    /// Boxes: top faces support the vehicle and act as ground, bottom faces act as ceiling.
    pub boxes: Vec<BoxSurface>,
    /// Coulomb friction coefficient mu of the landing gear on any surface, >= 0.
    pub friction_coefficient: f64,
    /// Ground and ceiling effect on the rotors.
    pub rotor_effects: RotorEffects,
}

impl Default for Environment {
    fn default() -> Self {
        Self {
            ground: false,
            ceiling_ned_m: None,
            boxes: Vec::new(),
            friction_coefficient: DEFAULT_FRICTION_COEFFICIENT,
            rotor_effects: RotorEffects::default(),
        }
    }
}

impl Environment {
    /// The ground plane and nothing else (the SITL's world).
    pub fn ground() -> Self {
        Self {
            ground: true,
            ..Self::default()
        }
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<(), EnvironmentError> {
        if let Some(zc) = self.ceiling_ned_m {
            if !zc.is_finite() || (self.ground && zc >= 0.0) {
                return Err(EnvironmentError::Ceiling);
            }
        }
        for (i, b) in self.boxes.iter().enumerate() {
            let finite = b
                .min_ned_m
                .iter()
                .chain(b.max_ned_m.iter())
                .all(|v| v.is_finite());
            if !finite || (0..3).any(|k| b.min_ned_m[k] >= b.max_ned_m[k]) {
                return Err(EnvironmentError::Box(i));
            }
        }
        let mu = self.friction_coefficient;
        if !(mu.is_finite() && mu >= 0.0) {
            return Err(EnvironmentError::Friction);
        }
        let e = &self.rotor_effects;
        if !(e.ceiling_k1.is_finite() && e.ceiling_k1 > 0.0) {
            return Err(EnvironmentError::CeilingParameters);
        }
        if let Some(k2) = e.ceiling_k2_m {
            if !(k2.is_finite() && k2 >= 0.0) {
                return Err(EnvironmentError::CeilingParameters);
            }
        }
        if let Some(r) = e.rotor_radius_m {
            if !(r.is_finite() && r > 0.0) {
                return Err(EnvironmentError::RotorRadius);
            }
        }
        Ok(())
    }

    /// There is at least one surface (ground, ceiling or box).
    pub fn has_surfaces(&self) -> bool {
        self.ground || self.ceiling_ned_m.is_some() || !self.boxes.is_empty()
    }

    /// There is something the vehicle can stand on (ground or a box).
    pub fn has_support(&self) -> bool {
        self.ground || !self.boxes.is_empty()
    }

    /// The rotor effects are enabled and there is a surface for them to come from.
    pub fn rotor_effects_active(&self) -> bool {
        self.rotor_effects.enabled && self.has_surfaces()
    }

    /// z (NED) of the highest support surface under the horizontal point (x, y) whose face is at
    /// or below `z_ned_m` (within `tolerance_m`): the ground plane (when on) or a box top whose
    /// footprint contains the point. `None` when there is none.
    pub fn support_below(&self, x: f64, y: f64, z_ned_m: f64, tolerance_m: f64) -> Option<f64> {
        let mut best = if self.ground { Some(0.0) } else { None };
        for b in &self.boxes {
            let top = b.top_ned_m();
            if top >= z_ned_m - tolerance_m && b.footprint_contains(x, y) {
                best = Some(match best {
                    Some(s) if s <= top => s,
                    _ => top,
                });
            }
        }
        best
    }

    /// z (NED) of the lowest ceiling-type face over the horizontal point (x, y) at or above
    /// `z_ned_m` (within `tolerance_m`): the ceiling plane, or a box bottom whose footprint
    /// contains the point. `None` when there is none.
    pub fn ceiling_above(&self, x: f64, y: f64, z_ned_m: f64, tolerance_m: f64) -> Option<f64> {
        let mut best = self.ceiling_ned_m.filter(|zc| *zc <= z_ned_m + tolerance_m);
        for b in &self.boxes {
            let bottom = b.bottom_ned_m();
            if bottom <= z_ned_m + tolerance_m && b.footprint_contains(x, y) {
                best = Some(match best {
                    Some(c) if c >= bottom => c,
                    _ => bottom,
                });
            }
        }
        best
    }

    /// The proximity gain `k_below * k_above` of a horizontal rotor disc centred at `p_ned_m`
    /// with radius `rho_m` (see the module docs). 1 when the effects are disabled.
    pub fn rotor_gain(&self, p_ned_m: &Vec3, rho_m: f64) -> f64 {
        if !self.rotor_effects.enabled {
            return 1.0;
        }
        let rho = self.rotor_effects.rotor_radius_m.unwrap_or(rho_m);
        self.gain_below(p_ned_m, rho) * self.gain_above(p_ned_m, rho)
    }

    /// Ground-type gain from the surfaces under the disc (box tops, then the ground plane).
    fn gain_below(&self, p: &Vec3, rho: f64) -> f64 {
        let fx = &self.rotor_effects;
        let rest = if self.ground && p.z <= 0.0 {
            fx.ground_gain(-p.z, rho)
        } else {
            1.0
        };
        self.layered_gain(
            p,
            rho,
            |b| b.top_ned_m() - p.z,
            |h| fx.ground_gain(h, rho),
            rest,
        )
    }

    /// Ceiling-type gain from the surfaces over the disc (box bottoms, then the ceiling plane).
    fn gain_above(&self, p: &Vec3, rho: f64) -> f64 {
        let fx = &self.rotor_effects;
        let rest = match self.ceiling_ned_m {
            Some(zc) if p.z >= zc => fx.ceiling_gain(p.z - zc, rho),
            _ => 1.0,
        };
        self.layered_gain(
            p,
            rho,
            |b| p.z - b.bottom_ned_m(),
            |d| fx.ceiling_gain(d, rho),
            rest,
        )
    }

    /// Coverage-weighted gain of the boxes on one side of the disc, nearest first: each box at
    /// `distance(box)` >= 0 takes the share of the still uncovered disc area that its footprint
    /// covers, with gain `gain_at(distance)`; what stays uncovered gets `rest` (the plane
    /// behind, or 1). Selection without allocation; ties broken by index.
    fn layered_gain(
        &self,
        p: &Vec3,
        rho: f64,
        distance: impl Fn(&BoxSurface) -> f64,
        gain_at: impl Fn(f64) -> f64,
        rest: f64,
    ) -> f64 {
        let mut uncovered = 1.0;
        let mut gain = 0.0;
        let mut last: Option<(f64, usize)> = None;
        loop {
            let mut next: Option<(f64, usize, f64)> = None;
            for (i, b) in self.boxes.iter().enumerate() {
                let h = distance(b);
                if h < 0.0 || !after(last, (h, i)) {
                    continue;
                }
                if next.is_some_and(|(hn, j, _)| !before((h, i), (hn, j))) {
                    continue;
                }
                next = Some((h, i, b.footprint_coverage(p.x, p.y, rho)));
            }
            let Some((h, i, f)) = next else { break };
            last = Some((h, i));
            if f > 0.0 {
                let take = uncovered * f;
                gain += take * gain_at(h);
                uncovered -= take;
                if uncovered <= 0.0 {
                    return gain;
                }
            }
        }
        gain + uncovered * rest
    }
}

/// (distance, index) ordering: `a` strictly before `b`.
fn before(a: (f64, usize), b: (f64, usize)) -> bool {
    a.0 < b.0 || (a.0 == b.0 && a.1 < b.1)
}

/// `a` comes strictly after `last` (or there is no `last`).
fn after(last: Option<(f64, usize)>, a: (f64, usize)) -> bool {
    match last {
        None => true,
        Some(l) => before(l, a),
    }
}
