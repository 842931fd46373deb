//! The headless runner's side of the boundary: [`CoreStack`] (controller + estimator of either
//! core, `firmware::control::ControlStack`) and [`CoreAllocator`] (`firmware::allocation::Allocator`),
//! taking and returning f64 values.

use super::convert::airframe_to_f32;
use super::{Scalar, ToF32, ToF64};
use firmware::airframe::{Airframe, AirframeError, MAX_ROTORS};
use firmware::allocation::Allocation;
use firmware::control::estimator::EstimatorError;
use firmware::control::stack::{ControlError, ControlOutput};
use firmware::control::{ControllerKind, ControllerParams, EstimatorConfig, WrenchEstimate};
use firmware::state::{VehicleState, Wrench};
use firmware::trajectory::FlatOutput;

/// A control stack of the f64 or the f32 core (boxed: the estimator holds up to `MAX_ORDER`
/// states inline).
#[derive(Clone, Debug)]
pub enum CoreStack {
    /// `firmware::control::ControlStack` (f64).
    F64(Box<firmware::control::ControlStack>),
    /// `firmware_f32::control::ControlStack` (f32).
    F32(Box<firmware_f32::control::ControlStack>),
}

impl CoreStack {
    /// `ControlStack::new` of the chosen core; the parameters are rounded to f32 for the f32 core.
    pub fn new(
        scalar: Scalar,
        kind: ControllerKind,
        params: ControllerParams,
        estimator: Option<EstimatorConfig>,
        dt_s: f64,
    ) -> Result<Self, EstimatorError> {
        Ok(match scalar {
            Scalar::F64 => CoreStack::F64(Box::new(firmware::control::ControlStack::new(
                kind, params, estimator, dt_s,
            )?)),
            Scalar::F32 => CoreStack::F32(Box::new(
                firmware_f32::control::ControlStack::new(
                    kind.to_f32(),
                    params.to_f32(),
                    estimator.to_f32(),
                    dt_s as f32,
                )
                .map_err(|e| e.to_f64())?,
            )),
        })
    }

    /// Which core.
    pub fn scalar(&self) -> Scalar {
        match self {
            CoreStack::F64(_) => Scalar::F64,
            CoreStack::F32(_) => Scalar::F32,
        }
    }

    /// The controller kind.
    pub fn kind(&self) -> ControllerKind {
        match self {
            CoreStack::F64(s) => s.controller.kind(),
            CoreStack::F32(s) => s.controller.kind().to_f64(),
        }
    }

    /// `ControlStack::step`: estimator update on `state`, then the controller toward `reference`.
    #[inline]
    pub fn step(
        &mut self,
        state: &VehicleState,
        reference: &FlatOutput,
    ) -> Result<ControlOutput, ControlError> {
        match self {
            CoreStack::F64(s) => s.step(state, reference),
            CoreStack::F32(s) => s
                .step(&state.to_f32(), &reference.to_f32())
                .map(|o| o.to_f64())
                .map_err(|e| e.to_f64()),
        }
    }

    /// `ControlStack::set_produced`: the wrench the rotors produced over the last period.
    #[inline]
    pub fn set_produced(&mut self, produced: Wrench) {
        match self {
            CoreStack::F64(s) => s.set_produced(produced),
            CoreStack::F32(s) => s.set_produced(produced.to_f32()),
        }
    }

    /// The estimator runs.
    pub fn has_estimator(&self) -> bool {
        match self {
            CoreStack::F64(s) => s.has_estimator(),
            CoreStack::F32(s) => s.has_estimator(),
        }
    }

    /// The current estimate (zero without estimator).
    pub fn estimate(&self) -> WrenchEstimate {
        match self {
            CoreStack::F64(s) => s.estimate(),
            CoreStack::F32(s) => s.estimate().to_f64(),
        }
    }

    /// Mass implied by the estimate, kg; `None` without estimator.
    pub fn estimated_mass_kg(&self) -> Option<f64> {
        match self {
            CoreStack::F64(s) => s.estimated_mass_kg(),
            CoreStack::F32(s) => s.estimated_mass_kg().map(f64::from),
        }
    }
}

/// An allocator of the f64 or the f32 core.
// One per run, held by the runner: the f64 arm stays inline (no indirection on the hot path), the
// f32 arm's spare 1 kB is not worth a box.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum CoreAllocator {
    /// `firmware::allocation::Allocator` (f64).
    F64(firmware::allocation::Allocator),
    /// `firmware_f32::allocation::Allocator` (f32).
    F32(firmware_f32::allocation::Allocator),
}

impl CoreAllocator {
    /// `Allocator::new` of the chosen core for `airframe` (rounded to f32 and checked again for
    /// the f32 core).
    pub fn new(scalar: Scalar, airframe: &Airframe) -> Result<Self, AirframeError> {
        Ok(match scalar {
            Scalar::F64 => CoreAllocator::F64(firmware::allocation::Allocator::new(airframe)),
            Scalar::F32 => CoreAllocator::F32(firmware_f32::allocation::Allocator::new(
                &airframe_to_f32(airframe)?,
            )),
        })
    }

    /// `Allocator::set_mask`: the rotors in use (bit i = rotor i).
    #[inline]
    pub fn set_mask(&mut self, healthy_mask: u16) {
        match self {
            CoreAllocator::F64(a) => a.set_mask(healthy_mask),
            CoreAllocator::F32(a) => a.set_mask(healthy_mask),
        }
    }

    /// `Allocator::allocate`: rotor speeds for `desired`.
    #[inline]
    pub fn allocate(&self, desired: &Wrench) -> Allocation {
        match self {
            CoreAllocator::F64(a) => a.allocate(desired),
            CoreAllocator::F32(a) => a.allocate(&desired.to_f32()).to_f64(),
        }
    }

    /// `Allocator::wrench_of`: the wrench rotor speeds `omega_rad_s` give.
    #[inline]
    pub fn wrench_of(&self, omega_rad_s: &[f64; MAX_ROTORS]) -> Wrench {
        match self {
            CoreAllocator::F64(a) => a.wrench_of(omega_rad_s),
            CoreAllocator::F32(a) => a.wrench_of(&omega_rad_s.to_f32()).to_f64(),
        }
    }
}
