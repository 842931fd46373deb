//! The control stack of the flight software: the three position/attitude controllers (seed Ex. 2
//! and 5), the RPY kinematics they and the estimator share, the r-th order momentum-based wrench
//! estimator (seed Ex. 4), and [`ControlStack`], which composes a controller choice, the optional
//! estimator and its compensation (`Q^-T`) into one per-period step.
//!
//! NED world, FRD body, SI units (see `docs/architecture.md`).

pub mod estimator;
pub mod eta_trig;
pub mod geometric;
pub mod hierarchical;
pub mod passivity;
pub mod position_loop;
pub mod rpy;
pub mod stack;

pub use estimator::WrenchEstimate;
pub use stack::{
    ControlError, ControlOutput, ControlStack, Controller, ControllerKind, ControllerParams,
    EstimatorConfig,
};
