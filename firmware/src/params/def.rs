//! A parameter's definition and validation: wire type ([`ParamType`]), table row ([`ParamDef`]),
//! and the set rules ([`ParamDef::check`], [`ParamDef::check_value`], [`ParamError`]).
//!
//! A row is stored at wire precision (H14n): the range and the default are the 32-bit wire
//! values (`f32` bits for `F32`, `i32` for `I32`, exact up to 2^31 - 1), the unit is an index
//! into [`UNITS`], and the description exists only with the feature `param-descriptions`; a
//! row is 24 bytes in the f32 board build without descriptions (56 before). The set rules work
//! on the wire value, so the f32 core checks a set without `f64` arithmetic.

use core::fmt;

use super::ParamValue;

/// Wire type of a parameter (MAVLink `MAV_PARAM_TYPE_REAL32` / `MAV_PARAM_TYPE_INT32`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParamType {
    /// 32-bit float.
    F32,
    /// 32-bit signed integer (enums and booleans too, as in PX4).
    I32,
}

impl ParamType {
    /// "FLOAT" or "INT32", as in PX4's parameter docs.
    pub fn name(self) -> &'static str {
        match self {
            ParamType::F32 => "FLOAT",
            ParamType::I32 => "INT32",
        }
    }
}

/// Every unit a parameter may have ("norm" for 0..1 fractions, "" for enums and counts); a row
/// stores its index.
pub const UNITS: [&str; 24] = [
    "", "m", "m/s", "m/s^2", "m/s^3", "s", "ms", "Hz", "deg", "deg/s", "rad", "rad/s", "rad/s^2",
    "norm", "SD", "gauss", "N", "N/m", "N s/m", "N m", "N m s", "kg", "Pa", "%",
];

/// Index of `unit` in [`UNITS`]; an unknown unit does not build (the tables are constants).
const fn unit_index(unit: &str) -> u8 {
    let mut i = 0;
    while i < UNITS.len() {
        if str_eq(UNITS[i], unit) {
            return i as u8;
        }
        i += 1;
    }
    panic!("parameter unit missing from params::def::UNITS")
}

/// `a == b`, usable in constants.
const fn str_eq(a: &str, b: &str) -> bool {
    bytes_eq(a.as_bytes(), b.as_bytes())
}

/// `a == b`, usable in constants.
pub(super) const fn bytes_eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

/// The one-line description, kept only with the feature `param-descriptions`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Description(#[cfg(feature = "param-descriptions")] &'static str);

/// One row of the parameter table. Build it with [`ParamDef::new`]; read it with the accessors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamDef {
    /// Name, ASCII, 1..=16 characters (the MAVLink `param_id` width), NUL-padded as on the wire:
    /// 16 bytes in the row instead of a pointer, a length and the bytes elsewhere.
    name: [u8; NAME_LEN],
    /// Smallest accepted value (inclusive), wire bits (`f32` bits for `F32`, `i32` for `I32`).
    min: u32,
    /// Largest accepted value (inclusive), wire bits.
    max: u32,
    /// Value after boot / reset, wire bits.
    default: u32,
    /// Wire type.
    pub ty: ParamType,
    /// Index in [`UNITS`].
    unit: u8,
    /// Bytes of `name` used, 1..=16.
    name_len: u8,
    description: Description,
}

/// Longest parameter name, bytes (MAVLink `param_id`).
pub const NAME_LEN: usize = 16;

/// `name` as a row stores it: 1..=16 ASCII bytes, NUL-padded (longer, empty or non-ASCII
/// names do not build).
const fn name_bytes(name: &str) -> [u8; NAME_LEN] {
    let b = name.as_bytes();
    assert!(
        !b.is_empty() && b.len() <= NAME_LEN,
        "parameter name empty or longer than 16"
    );
    let mut out = [0; NAME_LEN];
    let mut i = 0;
    while i < b.len() {
        assert!(
            b[i].is_ascii_graphic(),
            "parameter name not printable ASCII"
        );
        out[i] = b[i];
        i += 1;
    }
    out
}

/// The wire bits of `v` for type `ty` (an `F32` rounded to `f32`, an `I32` truncated: the table
/// checks integrality at compile time).
const fn bits_of(ty: ParamType, v: f64) -> u32 {
    match ty {
        ParamType::F32 => (v as f32).to_bits(),
        ParamType::I32 => (v as i32) as u32,
    }
}

/// Whether `v` is exactly an `i32`.
const fn is_i32(v: f64) -> bool {
    v >= i32::MIN as f64 && v <= i32::MAX as f64 && (v as i32) as f64 == v
}

impl ParamDef {
    /// A row: `name`, wire type `ty`, `unit` (one of [`UNITS`]), inclusive range
    /// `[min, max]` and `default` in the parameter's unit (rounded to `f32` for `F32`; exact
    /// integers for `I32`, else the constant does not build), `description` (dropped without
    /// the feature `param-descriptions`).
    pub const fn new(
        name: &'static str,
        ty: ParamType,
        unit: &'static str,
        min: f64,
        max: f64,
        default: f64,
        description: &'static str,
    ) -> Self {
        if let ParamType::I32 = ty {
            assert!(is_i32(min) && is_i32(max), "I32 range not integral");
        }
        #[cfg(not(feature = "param-descriptions"))]
        let _ = description;
        let d = Self {
            name: name_bytes(name),
            name_len: name.len() as u8,
            min: bits_of(ty, min),
            max: bits_of(ty, max),
            default: 0,
            ty,
            unit: unit_index(unit),
            description: Description(
                #[cfg(feature = "param-descriptions")]
                description,
            ),
        };
        d.with_default(default)
    }

    /// This row with another `default` (same rules as [`ParamDef::new`]).
    pub const fn with_default(self, default: f64) -> Self {
        if let ParamType::I32 = self.ty {
            assert!(is_i32(default), "I32 default not integral");
        }
        Self {
            default: bits_of(self.ty, default),
            ..self
        }
    }

    /// Name, ASCII, 1..=16 characters (the MAVLink `param_id` width).
    pub fn name(&self) -> &str {
        // ASCII by construction (`name_bytes`), so never "".
        core::str::from_utf8(self.name_bytes()).unwrap_or("")
    }

    /// The name's bytes (1..=16, no padding): compare these to look a name up, no UTF-8 check.
    pub const fn name_bytes(&self) -> &[u8] {
        match self.name.split_at_checked(self.name_len as usize) {
            Some((used, _)) => used,
            None => &self.name,
        }
    }

    /// The name as MAVLink's `param_id` carries it: NUL-padded to 16 bytes.
    pub const fn param_id(&self) -> [u8; NAME_LEN] {
        self.name
    }

    /// Unit ("m", "m/s", "deg", "s", "norm" for 0..1 fractions, "" for enums and counts).
    pub fn unit(&self) -> &'static str {
        UNITS.get(self.unit as usize).copied().unwrap_or("")
    }

    /// Smallest accepted value (inclusive), exact, in the parameter's unit.
    pub const fn min(&self) -> f64 {
        ParamValue::from_bits(self.ty, self.min).as_f64()
    }

    /// Largest accepted value (inclusive), exact, in the parameter's unit.
    pub const fn max(&self) -> f64 {
        ParamValue::from_bits(self.ty, self.max).as_f64()
    }

    /// The default as stored (rounded to `f32` for `F32` parameters), in the parameter's unit.
    pub const fn stored_default(&self) -> f64 {
        ParamValue::from_bits(self.ty, self.default).as_f64()
    }

    /// [`ParamDef::min`] as its wire value.
    pub fn min_value(&self) -> ParamValue {
        ParamValue::from_bits(self.ty, self.min)
    }

    /// [`ParamDef::max`] as its wire value.
    pub fn max_value(&self) -> ParamValue {
        ParamValue::from_bits(self.ty, self.max)
    }

    /// [`ParamDef::stored_default`] as its wire value.
    pub fn default_value(&self) -> ParamValue {
        ParamValue::from_bits(self.ty, self.default)
    }

    /// The default's wire bits (what [`super::Params::new`] stores).
    pub(super) const fn default_bits(&self) -> u32 {
        self.default
    }

    /// One-line description; enum values are listed in it. "" without the default feature
    /// `param-descriptions` (a board that leaves the text out of its flash).
    pub fn description(&self) -> &'static str {
        #[cfg(feature = "param-descriptions")]
        return self.description.0;
        #[cfg(not(feature = "param-descriptions"))]
        ""
    }
}

/// Why a parameter set was refused. A refused set changes nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParamError {
    /// No parameter has this name (or index).
    UnknownName,
    /// The request's type differs from the parameter's type.
    WrongType,
    /// The value is outside `[min, max]`.
    OutOfRange,
    /// The value is NaN or infinite.
    NotFinite,
    /// An `I32` parameter was given a value with a fractional part.
    NotInteger,
    /// The parameter may only change on the ground (landed or disarmed), e.g. OCT_CTRL: the
    /// controller is not switched in the air.
    RefusedInFlight,
}

impl ParamError {
    /// Short text for a STATUSTEXT or a log line.
    pub fn text(self) -> &'static str {
        match self {
            ParamError::UnknownName => "Parameter set denied: unknown parameter",
            ParamError::WrongType => "Parameter set denied: wrong type",
            ParamError::OutOfRange => "Parameter set denied: value out of range",
            ParamError::NotFinite => "Parameter set denied: value not finite",
            ParamError::NotInteger => "Parameter set denied: value not an integer",
            ParamError::RefusedInFlight => {
                "Parameter set denied: only on the ground (land or disarm first)"
            }
        }
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.text())
    }
}

/// A float a set may carry: the link's `f64`, the core's [`crate::Real`], the wire's `f32`.
pub(super) trait SetFloat: Copy {
    /// Not NaN, not infinite.
    fn finite(self) -> bool;
    /// Rounded to `f32` (the `F32` wire precision).
    fn to_f32(self) -> f32;
    /// The integer part (toward zero) and the sign of the fractional part (-1, 0 or 1), `None`
    /// outside `[-2^31, 2^31)`. Exact in both floats (an `f32` from 2^24 up is integral).
    fn int_part(self) -> Option<(i32, i8)>;
}

macro_rules! set_float {
    ($t:ty) => {
        impl SetFloat for $t {
            fn finite(self) -> bool {
                self.is_finite()
            }
            fn to_f32(self) -> f32 {
                self as f32
            }
            fn int_part(self) -> Option<(i32, i8)> {
                if !(-2_147_483_648.0..2_147_483_648.0).contains(&self) {
                    return None;
                }
                let t = self as i32;
                let frac = self - t as $t;
                Some((t, (frac > 0.0) as i8 - (frac < 0.0) as i8))
            }
        }
    };
}
set_float!(f32);
set_float!(f64);

impl ParamDef {
    /// Validate `value` sent with type `ty`; `Ok` holds the value as it would be stored (rounded
    /// to `f32` for `F32` parameters).
    pub fn check(&self, value: f64, ty: ParamType) -> Result<f64, ParamError> {
        self.check_as(value, ty).map(ParamValue::as_f64)
    }

    /// Validate an exact wire value; `Ok` holds it as it would be stored.
    pub fn check_value(&self, value: ParamValue) -> Result<ParamValue, ParamError> {
        match value {
            ParamValue::F32(v) => self.check_as(v, ParamType::F32),
            ParamValue::I32(_) if self.ty != ParamType::I32 => Err(ParamError::WrongType),
            ParamValue::I32(v) => self.check_int(v, 0).map(ParamValue::I32),
        }
    }

    /// [`ParamDef::check`] for any float, the result as its wire value.
    pub(super) fn check_as<R: SetFloat>(
        &self,
        value: R,
        ty: ParamType,
    ) -> Result<ParamValue, ParamError> {
        if ty != self.ty {
            return Err(ParamError::WrongType);
        }
        if !value.finite() {
            return Err(ParamError::NotFinite);
        }
        match self.ty {
            ParamType::F32 => {
                // Compare at wire precision: 0.7f32 < 0.7f64, and a client that sends back the
                // f32 it read must not be refused.
                let v = value.to_f32();
                if !(v >= f32::from_bits(self.min) && v <= f32::from_bits(self.max)) {
                    return Err(ParamError::OutOfRange);
                }
                Ok(ParamValue::F32(v))
            }
            ParamType::I32 => {
                let (int, frac) = value.int_part().ok_or(ParamError::OutOfRange)?;
                self.check_int(int, frac).map(ParamValue::I32)
            }
        }
    }

    /// The `I32` rules for the value `int + frac` (`int` its part toward zero, `frac` the sign
    /// of the rest): inside `[min, max]` exactly, then integral.
    fn check_int(&self, int: i32, frac: i8) -> Result<i32, ParamError> {
        let (lo, hi) = (self.min as i32, self.max as i32);
        if int < lo || int > hi || (int == lo && frac < 0) || (int == hi && frac > 0) {
            return Err(ParamError::OutOfRange);
        }
        if frac != 0 {
            return Err(ParamError::NotInteger);
        }
        Ok(int)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const INT: ParamDef =
        ParamDef::new("T_INT", ParamType::I32, "", -5.0, 2_147_483_647.0, 0.0, "");
    const REAL: ParamDef = ParamDef::new("T_REAL", ParamType::F32, "m", -1.0, 0.7, 0.5, "");

    /// The `I32` rules are exact up to 2^31 - 1 and at fractional values next to the ends, for
    /// `f64`, for `f32` and for the exact wire value.
    #[test]
    fn int_rules_are_exact() {
        use ParamError::{NotInteger, OutOfRange, WrongType};
        let t = ParamType::I32;
        assert_eq!(INT.max(), 2_147_483_647.0);
        assert_eq!(INT.check(2_147_483_647.0, t), Ok(2_147_483_647.0));
        assert_eq!(INT.check(2_147_483_648.0, t), Err(OutOfRange));
        assert_eq!(INT.check(2_147_483_646.5, t), Err(NotInteger));
        assert_eq!(INT.check(2_147_483_647.5, t), Err(OutOfRange));
        assert_eq!(INT.check(-5.0, t), Ok(-5.0));
        assert_eq!(INT.check(-5.5, t), Err(OutOfRange));
        assert_eq!(INT.check(-4.5, t), Err(NotInteger));
        assert_eq!(INT.check(-0.5, t), Err(NotInteger));
        assert_eq!(INT.check(-6.0, t), Err(OutOfRange));
        assert_eq!(INT.check(-1e300, t), Err(OutOfRange));
        // f32: 2^31 is the f32 nearest to 2^31 - 1, and beyond the range.
        assert_eq!(INT.check_as(2_147_483_648.0_f32, t), Err(OutOfRange));
        assert_eq!(
            INT.check_as(16_777_217.0_f64 as f32, t),
            Ok(ParamValue::I32(16_777_216))
        );
        assert_eq!(INT.check_as(-5.25_f32, t), Err(OutOfRange));
        let max = ParamValue::I32(i32::MAX);
        assert_eq!(INT.check_value(max), Ok(max));
        assert_eq!(INT.check_value(ParamValue::I32(-6)), Err(OutOfRange));
        assert_eq!(INT.check_value(ParamValue::F32(1.0)), Err(WrongType));
        assert_eq!(REAL.check_value(ParamValue::I32(0)), Err(WrongType));
    }

    /// `F32` ranges compare at wire precision; a finite `f64` beyond the `f32` range is out of
    /// range, not "not finite".
    #[test]
    fn real_rules_compare_at_wire_precision() {
        let t = ParamType::F32;
        assert_eq!(REAL.max(), 0.7_f32 as f64);
        assert_eq!(REAL.check(0.7, t), Ok(0.7_f32 as f64));
        assert_eq!(REAL.check(0.7_f32 as f64, t), Ok(0.7_f32 as f64));
        assert_eq!(REAL.check(0.700_001, t), Err(ParamError::OutOfRange));
        assert_eq!(REAL.check(1e300, t), Err(ParamError::OutOfRange));
        assert_eq!(REAL.check(f64::NAN, t), Err(ParamError::NotFinite));
        assert_eq!(REAL.check(0.0, ParamType::I32), Err(ParamError::WrongType));
        assert_eq!(REAL.unit(), "m");
        assert_eq!((REAL.name(), REAL.name_bytes()), ("T_REAL", &b"T_REAL"[..]));
        assert_eq!(&REAL.param_id()[..7], b"T_REAL\0");
        let long = ParamDef::new("SIXTEEN_CHARS_XY", ParamType::F32, "", 0.0, 1.0, 0.0, "");
        assert_eq!(long.name(), "SIXTEEN_CHARS_XY");
        assert_eq!(REAL.stored_default(), 0.5);
        assert_eq!(REAL.with_default(-1.0).stored_default(), -1.0);
    }
}
