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

use firmware::Vec3;

/// The ground-effect height floor in rotor radii (see the module docs): `k_ge <= 4/3`.
pub const GROUND_MIN_HEIGHT_OVER_RADIUS: f64 = 0.5;

/// Upper bound of any per-rotor proximity gain.
pub const MAX_THRUST_GAIN: f64 = 2.0;

/// Default `k1` of eq. (27), dimensionless.
pub const DEFAULT_CEILING_K1: f64 = 12.0;

/// Default `k2` of eq. (27) in rotor radii (`k2 = 0.5 rho`).
pub const DEFAULT_CEILING_K2_OVER_RADIUS: f64 = 0.5;

/// Default Coulomb friction coefficient between landing gear and a surface.
pub const DEFAULT_FRICTION_COEFFICIENT: f64 = 0.6;

/// An axis-aligned box, world NED, m: `min_ned_m` <= point <= `max_ned_m` componentwise. Its top
/// face is `z = min_ned_m.z` (NED z is down), its bottom face `z = max_ned_m.z`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxSurface {
    /// Smallest corner (north, east, down), m.
    pub min_ned_m: Vec3,
    /// Largest corner, m; each component > the one of `min_ned_m`.
    pub max_ned_m: Vec3,
}

impl BoxSurface {
    /// z (NED) of the top face.
    pub fn top_ned_m(&self) -> f64 {
        self.min_ned_m.z
    }

    /// z (NED) of the bottom face.
    pub fn bottom_ned_m(&self) -> f64 {
        self.max_ned_m.z
    }

    /// The horizontal footprint contains the point (x, y) (edges included).
    pub fn footprint_contains(&self, x: f64, y: f64) -> bool {
        x >= self.min_ned_m.x
            && x <= self.max_ned_m.x
            && y >= self.min_ned_m.y
            && y <= self.max_ned_m.y
    }

    /// The point is inside the box (faces included).
    pub fn contains(&self, p: &Vec3) -> bool {
        self.footprint_contains(p.x, p.y) && p.z >= self.min_ned_m.z && p.z <= self.max_ned_m.z
    }

    /// Fraction (0..=1) of a horizontal disc of centre (x, y) and radius `r` inside the footprint.
    pub fn footprint_coverage(&self, x: f64, y: f64, r: f64) -> f64 {
        disc_interval_fraction(x, r, self.min_ned_m.x, self.max_ned_m.x)
            * disc_interval_fraction(y, r, self.min_ned_m.y, self.max_ned_m.y)
    }
}

/// The ground and ceiling effect model (seed eq. 26-27) and its parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RotorEffects {
    /// Apply the ground and ceiling effect to the rotors at all. Default true.
    pub enabled: bool,
    /// `k1` of eq. (27), > 0. Default [`DEFAULT_CEILING_K1`].
    pub ceiling_k1: f64,
    /// `k2` of eq. (27), m, >= 0; `None` = [`DEFAULT_CEILING_K2_OVER_RADIUS`] times each rotor's
    /// radius.
    pub ceiling_k2_m: Option<f64>,
    /// Rotor radius rho used by both formulas, m, > 0; `None` = each rotor's `radius_m`.
    pub rotor_radius_m: Option<f64>,
}

impl Default for RotorEffects {
    fn default() -> Self {
        Self {
            enabled: true,
            ceiling_k1: DEFAULT_CEILING_K1,
            ceiling_k2_m: None,
            rotor_radius_m: None,
        }
    }
}

impl RotorEffects {
    /// Ground-effect gain (eq. 26) at height `h_m` above a surface for radius `rho_m`, with the
    /// height floored at `GROUND_MIN_HEIGHT_OVER_RADIUS * rho` (so at most 4/3).
    pub fn ground_gain(&self, h_m: f64, rho_m: f64) -> f64 {
        ground_effect_gain(h_m, rho_m)
    }

    /// Ceiling-effect gain (eq. 27) at distance `d_m` below a surface for radius `rho_m`.
    pub fn ceiling_gain(&self, d_m: f64, rho_m: f64) -> f64 {
        let k2 = self
            .ceiling_k2_m
            .unwrap_or(DEFAULT_CEILING_K2_OVER_RADIUS * rho_m);
        ceiling_effect_gain(d_m, rho_m, self.ceiling_k1, k2)
    }
}

/// Eq. (26) with the documented floor on the height: `1 / (1 - (rho / (4 max(h, rho/2)))^2)`.
/// Non-finite or non-positive radius: 1.
pub fn ground_effect_gain(h_m: f64, rho_m: f64) -> f64 {
    if !(rho_m > 0.0 && rho_m.is_finite()) || h_m.is_nan() {
        return 1.0;
    }
    let h = h_m.max(GROUND_MIN_HEIGHT_OVER_RADIUS * rho_m);
    let x = rho_m / (4.0 * h);
    capped_inverse(1.0 - x * x)
}

/// Eq. (27) with the distance floored at 0 and the result capped at [`MAX_THRUST_GAIN`]:
/// `1 / (1 - (1/k1) (rho / (max(d, 0) + k2))^2)`. Invalid parameters: 1.
pub fn ceiling_effect_gain(d_m: f64, rho_m: f64, k1: f64, k2_m: f64) -> f64 {
    if !(rho_m > 0.0 && rho_m.is_finite() && k1 > 0.0 && k1.is_finite() && k2_m >= 0.0)
        || d_m.is_nan()
    {
        return 1.0;
    }
    let den = d_m.max(0.0) + k2_m;
    if den <= 0.0 {
        return MAX_THRUST_GAIN;
    }
    let x = rho_m / den;
    capped_inverse(1.0 - x * x / k1)
}

fn capped_inverse(den: f64) -> f64 {
    if den <= 1.0 / MAX_THRUST_GAIN {
        MAX_THRUST_GAIN
    } else {
        1.0 / den
    }
}

/// Fraction of the unit disc with x <= d (circular segment), d clamped to [-1, 1].
fn disc_below_fraction(d: f64) -> f64 {
    let d = d.clamp(-1.0, 1.0);
    0.5 + (d.asin() + d * (1.0 - d * d).max(0.0).sqrt()) / core::f64::consts::PI
}

/// Fraction of a disc of centre `c`, radius `r` whose coordinate lies in [lo, hi].
fn disc_interval_fraction(c: f64, r: f64, lo: f64, hi: f64) -> f64 {
    if r.is_nan() || r <= 0.0 {
        return if c >= lo && c <= hi { 1.0 } else { 0.0 };
    }
    (disc_below_fraction((hi - c) / r) - disc_below_fraction((lo - c) / r)).clamp(0.0, 1.0)
}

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

#[cfg(test)]
mod tests {
    use super::*;

    const RHO: f64 = 0.12;

    #[test]
    fn ground_formula_and_clamp() {
        for h_over_r in [0.5, 0.75, 1.0, 2.0, 4.0] {
            let h = h_over_r * RHO;
            let expected = 1.0 / (1.0 - (1.0 / (4.0 * h_over_r)).powi(2));
            assert!((ground_effect_gain(h, RHO) - expected).abs() < 1e-12);
        }
        // Floor at rho/2: 4/3, flat below, continuous at the floor.
        assert!((ground_effect_gain(0.5 * RHO, RHO) - 4.0 / 3.0).abs() < 1e-12);
        assert_eq!(
            ground_effect_gain(0.0, RHO),
            ground_effect_gain(0.5 * RHO, RHO)
        );
        assert_eq!(
            ground_effect_gain(-1.0, RHO),
            ground_effect_gain(0.1 * RHO, RHO)
        );
        // Vanishes beyond two diameters.
        assert!(ground_effect_gain(4.0 * RHO, RHO) - 1.0 < 0.005);
        assert!(ground_effect_gain(100.0, RHO) - 1.0 < 1e-6);
    }

    #[test]
    fn ceiling_formula_defaults_and_cap() {
        let fx = RotorEffects::default();
        assert!((fx.ceiling_gain(0.0, RHO) - 1.5).abs() < 1e-12);
        let d = RHO;
        let expected = 1.0 / (1.0 - (1.0 / 12.0) * (RHO / (d + 0.5 * RHO)).powi(2));
        assert!((fx.ceiling_gain(d, RHO) - expected).abs() < 1e-12);
        assert!(fx.ceiling_gain(4.0 * RHO, RHO) - 1.0 < 0.005);
        // A pole in range is capped.
        assert_eq!(ceiling_effect_gain(0.0, RHO, 1.0, 0.0), MAX_THRUST_GAIN);
        assert_eq!(ceiling_effect_gain(0.01, RHO, 1.0, 0.0), MAX_THRUST_GAIN);
    }

    #[test]
    fn disc_coverage() {
        let b = BoxSurface {
            min_ned_m: Vec3::new(0.0, -10.0, -1.0),
            max_ned_m: Vec3::new(10.0, 10.0, 0.0),
        };
        assert!((b.footprint_coverage(0.0, 0.0, RHO) - 0.5).abs() < 1e-12);
        assert_eq!(b.footprint_coverage(1.0, 0.0, RHO), 1.0);
        assert_eq!(b.footprint_coverage(-1.0, 0.0, RHO), 0.0);
        // Symmetry: a disc shifted by s inside plus one shifted by s outside sum to 1.
        let s = 0.3 * RHO;
        let sum = b.footprint_coverage(s, 0.0, RHO) + b.footprint_coverage(-s, 0.0, RHO);
        assert!((sum - 1.0).abs() < 1e-12);
    }

    #[test]
    fn partial_box_blends_with_ground() {
        let table = BoxSurface {
            min_ned_m: Vec3::new(0.0, -1.0, -0.8),
            max_ned_m: Vec3::new(1.0, 1.0, 0.0),
        };
        let env = Environment {
            ground: true,
            boxes: vec![table],
            ..Environment::default()
        };
        let h = RHO; // above the table top
        let p_over = Vec3::new(0.5, 0.0, -0.8 - h);
        let k_table = ground_effect_gain(h, RHO);
        assert!((env.rotor_gain(&p_over, RHO) - k_table).abs() < 1e-12);
        let p_edge = Vec3::new(0.0, 0.0, -0.8 - h);
        let k_ground = ground_effect_gain(0.8 + h, RHO);
        let expected = 0.5 * k_table + 0.5 * k_ground;
        assert!((env.rotor_gain(&p_edge, RHO) - expected).abs() < 1e-12);
        // Beside the table, below the level of its top: only the ground.
        let p_off = Vec3::new(-1.0, 0.0, -0.3);
        assert!((env.rotor_gain(&p_off, RHO) - ground_effect_gain(0.3, RHO)).abs() < 1e-12);
    }

    #[test]
    fn box_bottom_is_a_ceiling_only_below_it() {
        let beam = BoxSurface {
            min_ned_m: Vec3::new(-5.0, -0.1, -3.0),
            max_ned_m: Vec3::new(5.0, 0.1, -2.5),
        };
        let env = Environment {
            boxes: vec![beam],
            ..Environment::default()
        };
        let fx = RotorEffects::default();
        // 2 cm below the beam, centred: covered fraction of a 0.12 m disc by a 0.2 m beam.
        let p = Vec3::new(0.0, 0.0, -2.48);
        let f = beam.footprint_coverage(0.0, 0.0, RHO);
        assert!(f > 0.5 && f < 1.0, "{f}");
        let expected = f * fx.ceiling_gain(0.02, RHO) + (1.0 - f);
        assert!((env.rotor_gain(&p, RHO) - expected).abs() < 1e-12);
        // Above the beam its top acts as ground instead.
        let q = Vec3::new(0.0, 0.0, -3.1);
        let expected = f * ground_effect_gain(0.1, RHO) + (1.0 - f);
        assert!((env.rotor_gain(&q, RHO) - expected).abs() < 1e-12);
        // Disabled effects: 1.
        let mut off = env.clone();
        off.rotor_effects.enabled = false;
        assert_eq!(off.rotor_gain(&p, RHO), 1.0);
    }

    #[test]
    fn support_surfaces() {
        let table = BoxSurface {
            min_ned_m: Vec3::new(0.0, 0.0, -0.8),
            max_ned_m: Vec3::new(1.0, 1.0, 0.0),
        };
        let env = Environment {
            ground: true,
            boxes: vec![table],
            ..Environment::default()
        };
        assert_eq!(env.support_below(0.5, 0.5, -1.0, 1e-3), Some(-0.8));
        // Beside or under the table top: the ground.
        assert_eq!(env.support_below(-0.5, 0.5, -1.0, 1e-3), Some(0.0));
        assert_eq!(env.support_below(0.5, 0.5, -0.5, 1e-3), Some(0.0));
        assert_eq!(
            Environment::default().support_below(0.0, 0.0, 0.0, 1e-3),
            None
        );
    }

    #[test]
    fn validation() {
        assert!(Environment::default().validate().is_ok());
        assert!(Environment::ground().validate().is_ok());
        let mut e = Environment::ground();
        e.ceiling_ned_m = Some(1.0);
        assert_eq!(e.validate(), Err(EnvironmentError::Ceiling));
        let mut e = Environment::default();
        e.boxes.push(BoxSurface {
            min_ned_m: Vec3::new(0.0, 0.0, 0.0),
            max_ned_m: Vec3::new(1.0, 1.0, 0.0),
        });
        assert_eq!(e.validate(), Err(EnvironmentError::Box(0)));
        let e = Environment {
            friction_coefficient: -0.1,
            ..Environment::default()
        };
        assert_eq!(e.validate(), Err(EnvironmentError::Friction));
        let mut e = Environment::default();
        e.rotor_effects.ceiling_k1 = 0.0;
        assert_eq!(e.validate(), Err(EnvironmentError::CeilingParameters));
        let mut e = Environment::default();
        e.rotor_effects.rotor_radius_m = Some(0.0);
        assert_eq!(e.validate(), Err(EnvironmentError::RotorRadius));
    }
}
