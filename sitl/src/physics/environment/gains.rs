//! Gains: the ground effect (seed eq. 26, Cheeseman & Bennett) and ceiling effect (seed eq. 27,
//! Sanchez-Cuevas et al.) thrust gains with their clamps, and their parameters
//! ([`RotorEffects`]). Pure functions of a distance and a rotor radius.
//!
//! May use `std` only. Distances in m, gains dimensionless.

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
