//! The one boundary between the f64 SITL and the controller core it flies: the f64 core
//! (`firmware`) or the f32 core (`firmware_f32`, the same source built with `Real = f32`, what a
//! Cortex-M4F flashes). Everything the SITL hands a core or reads back passes the conversions of
//! this module (docs/scalar.md):
//!
//! - [`Scalar`]: which core (`controller.scalar`, `octolink sitl --core`);
//! - [`ToF32`] / [`ToF64`]: value conversions between the two cores' types (field by field; a type
//!   with no `Real` inside is matched variant by variant). f64 -> f32 rounds to nearest; f32 -> f64
//!   is exact;
//! - `stack`: [`CoreStack`] and [`CoreAllocator`], the control stack and allocator of the headless
//!   runner;
//! - `vehicle`: [`CoreVehicle`], the flight software of the real-time SITL (`convert_vehicle`:
//!   the conversions of its inputs and outputs; `views`: its commander and mission executor).
//!
//! The f64 arm of every enum calls the f64 core directly (no conversion, the same code as before).
//! May use `firmware` and `firmware_f32` only.

mod convert;
mod convert_vehicle;
mod stack;
mod vehicle;
mod views;

pub use convert::{ToF32, ToF64};
pub use stack::{CoreAllocator, CoreStack};
pub use vehicle::{CoreVehicle, F32Vehicle};
pub use views::{CommanderRef, MissionMut, MissionRef};

/// Which controller core flies: the scalar type of its arithmetic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Scalar {
    /// The f64 core (`firmware`), the SITL's default (the seed's 1e-6 m figures need it).
    #[default]
    F64,
    /// The f32 core (`firmware_f32`): the arithmetic of a single-precision FPU.
    F32,
}

impl Scalar {
    /// The accepted spellings: "f64", "f32".
    pub const NAMES: [&'static str; 2] = ["f64", "f32"];

    /// From "f64" or "f32" (exact); `None` otherwise.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "f64" => Some(Scalar::F64),
            "f32" => Some(Scalar::F32),
            _ => None,
        }
    }

    /// "f64" or "f32".
    pub fn name(self) -> &'static str {
        match self {
            Scalar::F64 => "f64",
            Scalar::F32 => "f32",
        }
    }
}

impl core::fmt::Display for Scalar {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}
