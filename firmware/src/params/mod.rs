//! Parameters: one typed list that drives the MAVLink parameter protocol (in `sitl::mavlink::bridge`),
//! validation and the parameter docs.
//!
//! Every parameter has a name of at most 16 characters (the MAVLink `param_id` width), a wire type
//! ([`ParamType::F32`] or [`ParamType::I32`]), a unit, an inclusive range and a default. PX4's name,
//! default and range are used wherever PX4 has the parameter; Octolink's own parameters start with
//! `OCT_`. The table is checked at compile time (name length, uniqueness, default within range,
//! integral `I32` values), so a bad edit does not build.
//!
//! Values are stored at the precision of their wire type, as in PX4: an `F32` value is rounded to
//! `f32`, an `I32` value must be integral. What a ground station reads back is then exactly what the
//! firmware uses, and writing back a value just read never changes anything.
//!
//! # Set rules (PX4 `PARAM_SET` semantics)
//! - the type of the request must equal the parameter's type ([`ParamError::WrongType`]); the link
//!   decodes INT32 values bytewise from the float field (PX4 style) before calling [`Params::set`];
//! - the value must be finite ([`ParamError::NotFinite`]), inside `[min, max]` (compared at the wire
//!   precision, [`ParamError::OutOfRange`]) and, for `I32`, integral ([`ParamError::NotInteger`]);
//! - a refused set changes nothing; the link answers with the unchanged value.
//!
//! # Controller gains (`OCT_K*`)
//! Defaults suit the default SITL quad-X (m = 1.5 kg, J = diag(0.029125, 0.029125, 0.055225) kg m^2)
//! with the geometric controller of Lee, Leok, McClamroch (2010) (seed eqs. 50-58), whose error
//! dynamics are `m e_x'' = -k_x e_x - k_v e_v` per axis and, to first order,
//! `J e_R'' = -k_R e_R - k_W e_W`. With natural frequency w and damping ratio z:
//! `k_x = m w^2`, `k_v = 2 z w m`, `k_R = J w^2`, `k_W = 2 z w J`.
//! - position, horizontal: w = 2 rad/s, z = 0.9 -> kp_xy = 6.0 N/m, kv_xy = 5.4 N s/m;
//! - position, vertical: w = sqrt(6) = 2.45 rad/s, z = 0.9 -> kp_z = 9.0 N/m, kv_z = 6.6 N s/m;
//! - attitude, roll/pitch: w = 10 rad/s (5x the position loop), z = 0.9 -> kr_xy = 2.9 N m,
//!   kw_xy = 0.52 N m s;
//! - attitude, yaw (weak authority, c_Q/c_T = 0.06 m): w = 4 rad/s, z = 0.9 -> kr_z = 0.88 N m,
//!   kw_z = 0.40 N m s.
//!
//! The seed scenarios set their own gains in the scenario file; these are for `octolink sitl`.

use core::fmt;

mod access;
mod cal;
mod def;
#[cfg(feature = "ekf")]
mod ekf;
mod fence;
mod follow;
mod table;

use crate::Real;
pub use def::{ParamDef, ParamError, ParamType};
pub use table::{ParamId, PARAM_COUNT, PARAM_DEFS};

/// A parameter value as it goes on the wire and as it is stored: MAVLink `param_value` is a 32-bit
/// float or a 32-bit integer (PX4's `param_value_u`). [`Params::value`] / [`Params::set_value`] carry
/// it exactly in both scalars (an `I32` up to 2^31 - 1 does not fit an `f32` [`Real`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamValue {
    /// Value of an `F32` parameter (finite).
    F32(f32),
    /// Value of an `I32` parameter.
    I32(i32),
}

impl ParamValue {
    /// The wire type of this value.
    pub fn ty(self) -> ParamType {
        match self {
            ParamValue::F32(_) => ParamType::F32,
            ParamValue::I32(_) => ParamType::I32,
        }
    }

    /// The value of type `ty` whose 32-bit wire value is `bits` (see [`ParamValue::bits`]).
    pub const fn from_bits(ty: ParamType, bits: u32) -> Self {
        match ty {
            ParamType::F32 => ParamValue::F32(f32::from_bits(bits)),
            ParamType::I32 => ParamValue::I32(bits as i32),
        }
    }

    /// The value as `f64`, exact (what the link and the table's ranges use).
    pub const fn as_f64(self) -> f64 {
        match self {
            ParamValue::F32(v) => v as f64,
            ParamValue::I32(v) => v as f64,
        }
    }

    /// The 32-bit wire value (PX4's `param_value_u`): the bits of the `f32` or of the `i32`.
    pub fn bits(self) -> u32 {
        match self {
            ParamValue::F32(v) => v.to_bits(),
            ParamValue::I32(v) => v as u32,
        }
    }

    /// The value at the core's precision ([`Real`]); exact except an `I32` beyond 2^24 in the f32
    /// core (rounded to the nearest `f32`).
    pub fn real(self) -> Real {
        match self {
            ParamValue::F32(v) => v as Real,
            ParamValue::I32(v) => v as Real,
        }
    }
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::F32(v) => v.fmt(f),
            ParamValue::I32(v) => v.fmt(f),
        }
    }
}

/// Current values of all parameters. Small (4 bytes a parameter) and `Copy`: hand out snapshots
/// freely.
///
/// Stored as the 32-bit wire value of each parameter (the bits of an `f32` for `F32`, of an `i32`
/// for `I32`, as PX4's `param_value_u`): that is exactly what the set rules keep (an `F32` value is
/// rounded to `f32`), holds every `I32` exactly in both cores, and puts no `f64` in the f32 core's
/// tick (docs/scalar.md). Reads return [`Real`]; [`Params::value`] gives the exact wire value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    bits: [u32; PARAM_COUNT],
}

impl Default for Params {
    fn default() -> Self {
        Self::new()
    }
}

impl Params {
    /// All parameters at their defaults.
    /// A `const fn` (a `static` vehicle starts with them, `Vehicle::empty`).
    pub const fn new() -> Self {
        let mut bits = [0; PARAM_COUNT];
        let mut i = 0;
        while i < PARAM_COUNT {
            bits[i] = PARAM_DEFS[i].default_bits();
            i += 1;
        }
        Self { bits }
    }

    /// Number of parameters (MAVLink `param_count`).
    pub fn count() -> usize {
        PARAM_COUNT
    }

    /// Definition of the parameter at `index`.
    pub fn def(index: usize) -> Option<&'static ParamDef> {
        PARAM_DEFS.get(index)
    }

    /// Index of the parameter called `name` (exact match, as PX4's `param_find`).
    pub fn index_of(name: &str) -> Option<usize> {
        PARAM_DEFS
            .iter()
            .position(|d| d.name_bytes() == name.as_bytes())
    }

    /// Exact wire value of the parameter at `index`.
    pub fn value(&self, index: usize) -> Option<ParamValue> {
        let (b, d) = (*self.bits.get(index)?, PARAM_DEFS.get(index)?);
        Some(ParamValue::from_bits(d.ty, b))
    }

    /// Value of the parameter at `index`, at the core's precision (see [`ParamValue::real`]).
    pub fn get(&self, index: usize) -> Option<Real> {
        self.value(index).map(ParamValue::real)
    }

    /// Value of the parameter `id`.
    pub fn get_id(&self, id: ParamId) -> Real {
        self.real_of(id)
    }

    /// Value of the parameter called `name`.
    pub fn get_by_name(&self, name: &str) -> Option<Real> {
        Self::index_of(name).and_then(|i| self.get(i))
    }

    /// Set the parameter called `name` from a value of wire type `ty`; returns the stored value.
    /// On error nothing changes.
    pub fn set(&mut self, name: &str, value: Real, ty: ParamType) -> Result<Real, ParamError> {
        let i = Self::index_of(name).ok_or(ParamError::UnknownName)?;
        self.set_index(i, value, ty)
    }

    /// Set the parameter at `index`; see [`Params::set`]. An index out of range is `UnknownName`.
    pub fn set_index(
        &mut self,
        index: usize,
        value: Real,
        ty: ParamType,
    ) -> Result<Real, ParamError> {
        let def = PARAM_DEFS.get(index).ok_or(ParamError::UnknownName)?;
        let stored = def.check_as(value, ty)?;
        self.bits[index] = stored.bits();
        Ok(stored.real())
    }

    /// Set the parameter at `index` from its exact wire value (the link's path: an `I32` beyond
    /// 2^24 stays exact in the f32 core); the same rules as [`Params::set`].
    pub fn set_value(&mut self, index: usize, value: ParamValue) -> Result<ParamValue, ParamError> {
        let def = PARAM_DEFS.get(index).ok_or(ParamError::UnknownName)?;
        let stored = def.check_value(value)?;
        self.bits[index] = stored.bits();
        Ok(stored)
    }

    /// Set the parameter `id` with its own type (scenario files, tests); see [`Params::set`].
    pub fn set_id(&mut self, id: ParamId, value: Real) -> Result<Real, ParamError> {
        self.set_index(id as usize, value, id.def().ty)
    }

    /// Put the parameter `id` back to its default.
    pub fn reset(&mut self, id: ParamId) {
        self.bits[id as usize] = id.def().default_bits();
    }

    /// Put every parameter back to its default.
    pub fn reset_all(&mut self) {
        *self = Self::new();
    }

    /// An `F32` parameter at the core's precision (an `I32` one read this way is 0: the table
    /// decides the type; the accessors in `access` use the right one).
    fn real_of(&self, id: ParamId) -> Real {
        ParamValue::from_bits(id.def().ty, self.bits[id as usize]).real()
    }

    /// An `I32` parameter.
    fn int_of(&self, id: ParamId) -> i32 {
        self.bits[id as usize] as i32
    }
}

/// Write the table as Markdown (name, type, unit, range, default, description), for `docs/`.
pub fn write_markdown<W: fmt::Write>(w: &mut W) -> fmt::Result {
    writeln!(
        w,
        "| Name | Type | Unit | Min | Max | Default | Description |"
    )?;
    writeln!(w, "|---|---|---|---|---|---|---|")?;
    for d in PARAM_DEFS.iter() {
        writeln!(
            w,
            "| `{}` | {} | {} | {} | {} | {} | {} |",
            d.name(),
            d.ty.name(),
            d.unit(),
            d.min_value(),
            d.max_value(),
            d.default_value(),
            d.description()
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_short_unique_and_indexed() {
        for (i, d) in PARAM_DEFS.iter().enumerate() {
            assert!(!d.name().is_empty() && d.name().len() <= 16, "{}", d.name());
            assert_eq!(Params::index_of(d.name()), Some(i));
            assert_eq!(
                ParamId::from_index(i).map(|id| id.def().name()),
                Some(d.name())
            );
            assert_eq!(ParamId::ALL[i] as usize, i);
            for e in &PARAM_DEFS[i + 1..] {
                assert_ne!(d.name(), e.name());
            }
        }
        assert_eq!(Params::count(), PARAM_DEFS.len());
        assert_eq!(Params::index_of("NO_SUCH_PARAM"), None);
        assert_eq!(
            Params::index_of("mis_takeoff_alt"),
            None,
            "names are case-sensitive"
        );
    }

    /// The `param-descriptions` feature (default on) keeps every description; without it
    /// (a minimal board, docs/embedded.md) every description is empty and nothing else changes.
    #[test]
    fn descriptions_follow_the_feature() {
        for d in PARAM_DEFS.iter() {
            if cfg!(feature = "param-descriptions") {
                assert!(d.description().len() > 5, "{}", d.name());
            } else {
                assert!(d.description().is_empty(), "{}", d.name());
            }
            assert!(!d.name().is_empty());
        }
    }

    #[test]
    fn defaults_are_in_range_and_round_trip() {
        let p = Params::new();
        for (i, d) in PARAM_DEFS.iter().enumerate() {
            let v = p.value(i).unwrap().as_f64();
            assert!(v.is_finite());
            // The stored default passes its own check (what a GCS reads, it can write back).
            assert_eq!(d.check(v, d.ty), Ok(v), "{}", d.name());
            assert!(d.min() < d.max(), "{}", d.name());
        }
        assert_eq!(p.get(PARAM_COUNT), None);
    }

    #[test]
    fn px4_defaults() {
        let p = Params::new();
        assert_eq!(p.get_by_name("MIS_TAKEOFF_ALT"), Some(2.5));
        assert_eq!(p.get_by_name("MPC_XY_CRUISE"), Some(5.0));
        assert_eq!(p.get_by_name("RTL_RETURN_ALT"), Some(60.0));
        assert_eq!(p.get_by_name("COM_OF_LOSS_T"), Some(1.0));
        assert_eq!(p.get_by_name("MAV_SYS_ID"), Some(1.0));
        assert_eq!(p.get_by_name("MAV_TYPE"), Some(2.0));
        assert_eq!(p.get_by_name("NAV_ACC_RAD"), Some(2.0));
        assert_eq!(p.mis_takeoff_alt_m(), 2.5);
        assert_eq!(p.com_disarm_land_s(), 2.0);
        assert!((p.mpc_tiltmax_air_rad() - 45.0_f64.to_radians() as Real).abs() < 1e-6);
        assert!((p.mpc_land_speed_m_s() - 0.7).abs() < 1e-6);
        assert_eq!(p.mav_sys_id(), 1);
    }

    #[test]
    fn gains_are_positive() {
        for d in PARAM_DEFS.iter().filter(|d| d.name().starts_with("OCT_K")) {
            assert!(d.min() > 0.0 && d.stored_default() > 0.0, "{}", d.name());
        }
        let p = Params::new();
        assert!(p.oct_kp().iter().chain(p.oct_kv().iter()).all(|&k| k > 0.0));
        assert!(p.oct_kr().iter().chain(p.oct_kw().iter()).all(|&k| k > 0.0));
    }

    #[test]
    fn set_accepts_in_range_and_stores_wire_precision() {
        let mut p = Params::new();
        assert_eq!(p.set("MIS_TAKEOFF_ALT", 10.0, ParamType::F32), Ok(10.0));
        assert_eq!(p.mis_takeoff_alt_m(), 10.0);
        // Stored at f32 precision, and the stored value is accepted back unchanged.
        let stored = p.set("MPC_LAND_SPEED", 0.9, ParamType::F32).unwrap();
        assert_eq!(stored, 0.9_f32 as Real);
        assert_eq!(p.set("MPC_LAND_SPEED", stored, ParamType::F32), Ok(stored));
        // Range ends are inclusive.
        assert_eq!(p.set("MIS_TAKEOFF_ALT", 80.0, ParamType::F32), Ok(80.0));
        assert_eq!(p.set("MIS_TAKEOFF_ALT", 0.0, ParamType::F32), Ok(0.0));
        assert_eq!(p.set("MAV_SYS_ID", 255.0, ParamType::I32), Ok(255.0));
        assert_eq!(p.mav_sys_id(), 255);
        assert_eq!(p.set_id(ParamId::ComDisarmLand, -1.0), Ok(-1.0));
        assert_eq!(
            p.set_index(ParamId::OctKpXy.index(), 7.5, ParamType::F32),
            Ok(7.5)
        );
        assert_eq!(p.oct_kp().x, 7.5);
        p.reset(ParamId::OctKpXy);
        assert_eq!(p.oct_kp().x, 6.0);
        p.reset_all();
        assert_eq!(p, Params::new());
    }

    #[test]
    fn refused_sets_change_nothing() {
        let mut p = Params::new();
        let before = p;
        let cases: [(&str, Real, ParamType, ParamError); 12] = [
            (
                "MIS_TAKEOFF_ALT",
                80.5,
                ParamType::F32,
                ParamError::OutOfRange,
            ),
            (
                "MIS_TAKEOFF_ALT",
                -0.1,
                ParamType::F32,
                ParamError::OutOfRange,
            ),
            (
                "MIS_TAKEOFF_ALT",
                Real::NAN,
                ParamType::F32,
                ParamError::NotFinite,
            ),
            (
                "MIS_TAKEOFF_ALT",
                Real::INFINITY,
                ParamType::F32,
                ParamError::NotFinite,
            ),
            (
                "MIS_TAKEOFF_ALT",
                5.0,
                ParamType::I32,
                ParamError::WrongType,
            ),
            ("MAV_SYS_ID", 2.0, ParamType::F32, ParamError::WrongType),
            ("MAV_SYS_ID", 0.0, ParamType::I32, ParamError::OutOfRange),
            ("MAV_SYS_ID", 256.0, ParamType::I32, ParamError::OutOfRange),
            ("MAV_SYS_ID", 2.5, ParamType::I32, ParamError::NotInteger),
            ("OCT_KP_XY", 0.0, ParamType::F32, ParamError::OutOfRange),
            (
                "MPC_Z_VEL_MAX_UP",
                1e30,
                ParamType::F32,
                ParamError::OutOfRange,
            ),
            (
                "NO_SUCH_PARAM",
                1.0,
                ParamType::F32,
                ParamError::UnknownName,
            ),
        ];
        for (name, value, ty, err) in cases {
            assert_eq!(p.set(name, value, ty), Err(err), "{name} {value}");
            assert_eq!(p, before, "{name}");
        }
        assert_eq!(
            p.set_index(PARAM_COUNT, 1.0, ParamType::F32),
            Err(ParamError::UnknownName)
        );
        assert_eq!(p, before);
    }

    #[test]
    fn markdown_lists_every_parameter() {
        struct Count(usize, usize);
        impl fmt::Write for Count {
            fn write_str(&mut self, s: &str) -> fmt::Result {
                self.0 += s.matches('\n').count();
                self.1 += s.matches("MIS_TAKEOFF_ALT").count();
                Ok(())
            }
        }
        let mut c = Count(0, 0);
        write_markdown(&mut c).unwrap();
        assert_eq!(c.0, PARAM_COUNT + 2);
        assert!(c.1 >= 1);
    }
}
