//! Airframes as data: per-rotor geometry and coefficients, presets, and the effectiveness matrix G.
//!
//! Rotor i at position r_i = (x_i, y_i, z_i) in FRD gives thrust T_i = c_T w_i^2 along body -z and a
//! drag (reaction) torque Q_i = c_Q w_i^2 about body z. With `spin` = +1 for a rotor turning
//! counterclockwise seen from above, the reaction torque on the body is clockwise seen from above,
//! i.e. +z in FRD. Column i of G (seed eq. 2, 11-12) maps w_i^2 to [u_T, tau_x, tau_y, tau_z]:
//! `[c_T, -y_i c_T, x_i c_T, spin_i c_Q]` (from r_i x (0, 0, -T_i) for a rotor in the body x-y plane).

use crate::fastmath::FastNorm;
use crate::Real;
use nalgebra::SMatrix;

/// Most rotors an airframe may have (octo-x has 8; user airframes up to 12).
pub const MAX_ROTORS: usize = 12;

/// Effectiveness matrix: 4 rows [u_T, tau_x, tau_y, tau_z], one column per rotor slot, mapping
/// w_i^2 ((rad/s)^2) to N and N m. Columns at and beyond `Airframe::rotor_count` are zero.
pub type Effectiveness = SMatrix<Real, 4, MAX_ROTORS>;

/// One rotor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rotor {
    /// Hub position relative to the centre of mass, body FRD, m.
    pub position_frd_m: [Real; 3],
    /// +1 counterclockwise seen from above, -1 clockwise.
    pub spin: i8,
    /// Thrust coefficient c_T, N/(rad/s)^2, > 0.
    pub c_t: Real,
    /// Drag-torque coefficient c_Q, N m/(rad/s)^2, >= 0.
    pub c_q: Real,
    /// Rotor (propeller) radius rho, m, > 0 (ground and ceiling effect).
    pub radius_m: Real,
}

/// Why an airframe description was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AirframeError {
    /// Fewer than 4 or more than [`MAX_ROTORS`] rotors.
    RotorCount,
    /// A rotor has c_T <= 0, c_Q < 0, radius <= 0, spin not +-1, or a non-finite value (index).
    BadRotor(usize),
    /// w_min < 0, w_max <= w_min, or non-finite limits.
    SpeedLimits,
    /// G has rank < 4: thrust, roll, pitch and yaw cannot all be commanded.
    RankDeficient,
}

/// A multirotor with co-planar, vertical rotors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Airframe {
    rotors: [Rotor; MAX_ROTORS],
    rotor_count: usize,
    /// Lowest rotor speed the ESCs hold while armed, rad/s, >= 0.
    pub omega_min_rad_s: Real,
    /// Highest rotor speed, rad/s, > omega_min_rad_s.
    pub omega_max_rad_s: Real,
}

/// The names accepted by [`Airframe::preset`].
pub const PRESET_NAMES: [&str; 4] = ["quad-x", "quad-plus", "hexa-x", "octo-x"];

/// Default rotor of the SITL vehicle (Iris-like, PX4 Gazebo): c_T, c_Q = 0.06 m * c_T, radius.
const IRIS_C_T: Real = 5.84e-6;
const IRIS_C_Q: Real = 0.06 * IRIS_C_T;
const IRIS_RADIUS_M: Real = 0.12;
const IRIS_OMEGA_MAX: Real = 1100.0;

impl Airframe {
    /// No rotors (speed limits 0 rad/s): the placeholder of an unconfigured vehicle
    /// (`Vehicle::empty`). Its allocator refuses every wrench, so it commands 0 rad/s.
    pub const UNCONFIGURED: Self = Self {
        rotors: [Rotor {
            position_frd_m: [0.0; 3],
            spin: 1,
            c_t: 0.0,
            c_q: 0.0,
            radius_m: 0.0,
        }; MAX_ROTORS],
        rotor_count: 0,
        omega_min_rad_s: 0.0,
        omega_max_rad_s: 0.0,
    };

    /// Build from a rotor list and speed limits; checks every value and the rank of G.
    pub fn new(
        rotors: &[Rotor],
        omega_min_rad_s: Real,
        omega_max_rad_s: Real,
    ) -> Result<Self, AirframeError> {
        if rotors.len() < 4 || rotors.len() > MAX_ROTORS {
            return Err(AirframeError::RotorCount);
        }
        for (i, r) in rotors.iter().enumerate() {
            let finite = r.position_frd_m.iter().all(|v| v.is_finite())
                && r.c_t.is_finite()
                && r.c_q.is_finite()
                && r.radius_m.is_finite();
            if !finite
                || r.c_t <= 0.0
                || r.c_q < 0.0
                || r.radius_m <= 0.0
                || (r.spin != 1 && r.spin != -1)
            {
                return Err(AirframeError::BadRotor(i));
            }
        }
        if !(omega_min_rad_s.is_finite() && omega_max_rad_s.is_finite())
            || omega_min_rad_s < 0.0
            || omega_max_rad_s <= omega_min_rad_s
        {
            return Err(AirframeError::SpeedLimits);
        }
        let mut slots = [rotors[0]; MAX_ROTORS];
        slots[..rotors.len()].copy_from_slice(rotors);
        let a = Self {
            rotors: slots,
            rotor_count: rotors.len(),
            omega_min_rad_s,
            omega_max_rad_s,
        };
        if a.rank() < 4 {
            return Err(AirframeError::RankDeficient);
        }
        Ok(a)
    }

    /// A preset by name (see [`PRESET_NAMES`]); rotors of the Iris-like default SITL vehicle.
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "quad-x" => Some(Self::quad_x()),
            "quad-plus" => Some(Self::quad_plus()),
            "hexa-x" => Some(Self::hexa_x()),
            "octo-x" => Self::octo_x(0.25, IRIS_C_T, IRIS_C_Q).ok(),
            _ => None,
        }
    }

    fn rotor(x: Real, y: Real, spin: i8, c_t: Real, c_q: Real) -> Rotor {
        Rotor {
            position_frd_m: [x, y, 0.0],
            spin,
            c_t,
            c_q,
            radius_m: IRIS_RADIUS_M,
        }
    }

    /// Quad-X in PX4's motor order: 1 front-right CCW, 2 rear-left CCW, 3 front-left CW,
    /// 4 rear-right CW; hubs at (+-0.13, +-0.22) m as in PX4's Gazebo Iris.
    pub fn quad_x() -> Self {
        let (x, y) = (0.13, 0.22);
        let r = [
            Self::rotor(x, y, 1, IRIS_C_T, IRIS_C_Q),
            Self::rotor(-x, -y, 1, IRIS_C_T, IRIS_C_Q),
            Self::rotor(x, -y, -1, IRIS_C_T, IRIS_C_Q),
            Self::rotor(-x, y, -1, IRIS_C_T, IRIS_C_Q),
        ];
        Self::from_preset(&r)
    }

    /// Quad-+ in PX4's motor order: 1 right CCW, 2 left CCW, 3 front CW, 4 rear CW; arm 0.25 m.
    pub fn quad_plus() -> Self {
        let l = 0.25;
        let r = [
            Self::rotor(0.0, l, 1, IRIS_C_T, IRIS_C_Q),
            Self::rotor(0.0, -l, 1, IRIS_C_T, IRIS_C_Q),
            Self::rotor(l, 0.0, -1, IRIS_C_T, IRIS_C_Q),
            Self::rotor(-l, 0.0, -1, IRIS_C_T, IRIS_C_Q),
        ];
        Self::from_preset(&r)
    }

    /// Hexa-X in PX4's motor order (angles from the nose, positive to the right): 1 at 90 deg CW,
    /// 2 at -90 CCW, 3 at -30 CW, 4 at 150 CCW, 5 at 30 CCW, 6 at -150 CW; arm 0.25 m.
    pub fn hexa_x() -> Self {
        let l: Real = 0.25;
        let spec: [(Real, i8); 6] = [
            (90.0, -1),
            (-90.0, 1),
            (-30.0, -1),
            (150.0, 1),
            (30.0, 1),
            (-150.0, -1),
        ];
        let mut r = [Self::rotor(0.0, 0.0, 1, IRIS_C_T, IRIS_C_Q); 6];
        for (slot, (deg, spin)) in r.iter_mut().zip(spec) {
            let a = deg.to_radians();
            *slot = Self::rotor(
                l * crate::fastmath::cos(a),
                l * crate::fastmath::sin(a),
                spin,
                IRIS_C_T,
                IRIS_C_Q,
            );
        }
        Self::from_preset(&r)
    }

    /// Octo-X numbered as in the seed (Ex. 1): rotor 1 on the +x (north) arm, rotors numbered
    /// counterclockwise seen from above (rotor 2 at y < 0), rotor 1 clockwise, spins alternating;
    /// arm length `l_m` (m, > 0), rotor coefficients `c_t` (> 0) and `c_q` (> 0). Its G is the
    /// seed's eq. (12), of rank 4 for any such values (symmetric arms give roll and pitch, the
    /// alternating spins with c_q > 0 give yaw), so only the values are checked:
    /// [`AirframeError::BadRotor`] otherwise.
    pub fn octo_x(l_m: Real, c_t: Real, c_q: Real) -> Result<Self, AirframeError> {
        let ok = |v: Real| v.is_finite() && v > 0.0;
        if !(ok(l_m) && ok(c_t) && ok(c_q)) {
            return Err(AirframeError::BadRotor(0));
        }
        let mut r = [Self::rotor(0.0, 0.0, 1, c_t, c_q); 8];
        for (i, slot) in r.iter_mut().enumerate() {
            // Counterclockwise seen from above = towards body -y (west) from the nose in FRD.
            let a = -(i as Real) * core::f64::consts::FRAC_PI_4 as Real;
            let spin = if i % 2 == 0 { -1 } else { 1 };
            *slot = Self::rotor(
                l_m * crate::fastmath::cos(a),
                l_m * crate::fastmath::sin(a),
                spin,
                c_t,
                c_q,
            );
        }
        Ok(Self::from_preset(&r))
    }

    /// A preset from its rotors (4..=MAX_ROTORS of them), speeds 0..IRIS_OMEGA_MAX rad/s. Not
    /// checked at run time: the presets are constants of this file, and the test
    /// `presets_pass_the_checks_of_new` runs every one through [`Self::new`]'s checks (values and
    /// rank). So a preset costs no eigen-decomposition and has no panic path (docs/embedded.md).
    fn from_preset(r: &[Rotor]) -> Self {
        let n = r.len().min(MAX_ROTORS);
        // Unused slots hold the first rotor, as in `new`.
        let first = r
            .first()
            .copied()
            .unwrap_or(Self::rotor(0.0, 0.0, 1, IRIS_C_T, IRIS_C_Q));
        let mut slots = [first; MAX_ROTORS];
        for (slot, rotor) in slots.iter_mut().zip(r) {
            *slot = *rotor;
        }
        Self {
            rotors: slots,
            rotor_count: n,
            omega_min_rad_s: 0.0,
            omega_max_rad_s: IRIS_OMEGA_MAX,
        }
    }

    /// The same airframe with every rotor's c_T, c_Q, radius, and the speed limits replaced.
    pub fn with_rotor_coefficients(mut self, c_t: Real, c_q: Real, radius_m: Real) -> Self {
        for r in self.rotors.iter_mut() {
            r.c_t = c_t;
            r.c_q = c_q;
            r.radius_m = radius_m;
        }
        self
    }

    /// Number of rotors n (4..=MAX_ROTORS).
    pub fn rotor_count(&self) -> usize {
        self.rotor_count
    }

    /// The rotors, in motor order.
    pub fn rotors(&self) -> &[Rotor] {
        // rotor_count <= MAX_ROTORS by construction; `get` keeps the slice check panic-free.
        self.rotors.get(..self.rotor_count).unwrap_or(&self.rotors)
    }

    /// Effectiveness matrix G (seed eq. 2): w^2 ((rad/s)^2) -> [u_T N, tau_x, tau_y, tau_z N m].
    pub fn effectiveness(&self) -> Effectiveness {
        let mut g = Effectiveness::zeros();
        for (mut col, r) in g.column_iter_mut().zip(self.rotors()) {
            let [x, y, _] = r.position_frd_m;
            col.copy_from_slice(&[r.c_t, -y * r.c_t, x * r.c_t, Real::from(r.spin) * r.c_q]);
        }
        g
    }

    /// Numerical rank of G: eigenvalues of `D G (D G)^T` above `allocation`'s `RANK_TOL` (4096 eps)
    /// times the largest, with D scaling every row of G to unit norm (rank does not change, and the
    /// thrust, torque and yaw rows, whose units differ by up to c_Q / c_T ~ 1e-2, become comparable:
    /// without it a yaw row at 2e-2 of the thrust row is an eigenvalue at 4e-4, lost in f32).
    pub fn rank(&self) -> usize {
        let mut g = self.effectiveness();
        for mut row in g.row_iter_mut() {
            let n = row.fast_norm();
            if n > 0.0 {
                row /= n;
            }
        }
        let gg = g * g.transpose();
        let svd = nalgebra::linalg::SymmetricEigen::new(gg);
        let max = svd
            .eigenvalues
            .iter()
            .fold(0.0 as Real, |m, v| if *v > m { *v } else { m });
        svd.eigenvalues
            .iter()
            .filter(|v| **v > max * crate::allocation::RANK_TOL)
            .count()
    }

    /// Largest total thrust, N: all rotors at w_max.
    pub fn max_thrust_n(&self) -> Real {
        self.rotors()
            .iter()
            .map(|r| r.c_t * self.omega_max_rad_s * self.omega_max_rad_s)
            .sum()
    }
}

#[cfg(test)]
mod preset_tests {
    use super::*;

    /// The presets skip [`Airframe::new`]'s run-time checks (`from_preset`): here they pass them.
    #[test]
    fn presets_pass_the_checks_of_new() {
        let mut all: [Option<Airframe>; 6] = [None; 6];
        for (slot, name) in all.iter_mut().zip(PRESET_NAMES) {
            *slot = Airframe::preset(name);
        }
        all[4] = Airframe::octo_x(0.4, 1e-5, 2e-7).ok();
        all[5] = Airframe::octo_x(0.1, 3e-6, 1e-8).ok();
        for a in all.iter().flatten() {
            let checked = Airframe::new(a.rotors(), a.omega_min_rad_s, a.omega_max_rad_s);
            assert_eq!(checked, Ok(*a));
        }
        assert_eq!(all.iter().flatten().count(), PRESET_NAMES.len() + 2);
        assert!(Airframe::octo_x(0.25, 5.84e-6, 0.0).is_err());
        assert!(Airframe::octo_x(Real::NAN, 5.84e-6, 1e-7).is_err());
        assert!(Airframe::octo_x(0.25, -1.0, 1e-7).is_err());
    }
}
