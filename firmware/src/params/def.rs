//! A parameter's definition and validation: wire type ([`ParamType`]), table row ([`ParamDef`]),
//! and the set rules ([`ParamDef::check`], [`ParamError`]).

use core::fmt;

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

/// One row of the parameter table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamDef {
    /// Name, ASCII, 1..=16 characters (the MAVLink `param_id` width).
    pub name: &'static str,
    /// Wire type.
    pub ty: ParamType,
    /// Unit ("m", "m/s", "deg", "s", "norm" for 0..1 fractions, "" for enums and counts).
    pub unit: &'static str,
    /// Smallest accepted value (inclusive).
    pub min: f64,
    /// Largest accepted value (inclusive).
    pub max: f64,
    /// Value after boot / reset.
    pub default: f64,
    /// One-line description; enum values are listed in it. "" without the default feature
    /// `param-descriptions` (a board that leaves the text out of its flash).
    pub description: &'static str,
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

impl ParamDef {
    /// Validate `value` sent with type `ty`; `Ok` holds the value as it would be stored (rounded
    /// to `f32` for `F32` parameters).
    pub fn check(&self, value: f64, ty: ParamType) -> Result<f64, ParamError> {
        if ty != self.ty {
            return Err(ParamError::WrongType);
        }
        if !value.is_finite() {
            return Err(ParamError::NotFinite);
        }
        match self.ty {
            ParamType::F32 => {
                // Compare at wire precision: 0.7f32 < 0.7f64, and a client that sends back the
                // f32 it read must not be refused.
                let v = value as f32;
                if !(v >= self.min as f32 && v <= self.max as f32) {
                    return Err(ParamError::OutOfRange);
                }
                Ok(v as f64)
            }
            ParamType::I32 => {
                if !(value >= self.min && value <= self.max) {
                    return Err(ParamError::OutOfRange);
                }
                // In range, so |value| < 2^31 and the cast is exact for integers.
                if (value as i32) as f64 != value {
                    return Err(ParamError::NotInteger);
                }
                Ok(value)
            }
        }
    }

    /// The default as stored (rounded to `f32` for `F32` parameters).
    pub const fn stored_default(&self) -> f64 {
        match self.ty {
            ParamType::F32 => self.default as f32 as f64,
            ParamType::I32 => self.default,
        }
    }
}
