//! The controller side of a headless run: the scenario's `[vehicle]`, `[controller]` and
//! `[estimator]` tables as the firmware's [`ControlStack`] (`firmware::control::stack`, which owns
//! the control law, the estimator and its compensation).

use firmware::control::estimator::EstimatorError;
use firmware::control::{ControlStack, ControllerKind, ControllerParams, EstimatorConfig};
use firmware::{Mat3, Vec3};

use crate::headless::scenario::{self, Scenario};

/// The firmware's controller kind for the scenario's `controller.kind`.
pub fn controller_kind(kind: scenario::ControllerKind) -> ControllerKind {
    match kind {
        scenario::ControllerKind::Geometric => ControllerKind::Geometric,
        scenario::ControllerKind::Hierarchical => ControllerKind::Hierarchical,
        scenario::ControllerKind::Passivity => ControllerKind::Passivity,
    }
}

/// The nominal model (`[vehicle]`) and gains (`[controller]`) of a scenario; no tilt limit.
pub fn controller_params(sc: &Scenario) -> ControllerParams {
    let c = &sc.controller;
    ControllerParams {
        mass_kg: sc.vehicle.mass_kg,
        inertia_frd_kgm2: Mat3::from_diagonal(&Vec3::from(sc.vehicle.inertia_kgm2)),
        kp: Vec3::from(c.kp),
        kv: Vec3::from(c.kv),
        kr: Vec3::from(c.kr),
        kw: Vec3::from(c.kw),
        max_tilt_rad: None,
    }
}

/// The control stack of a validated scenario; the estimator runs when `estimator.enabled` or
/// `compensate`. The stack is boxed: its estimator holds up to `MAX_ORDER` states inline.
pub fn stack_from_scenario(sc: &Scenario) -> Result<Box<ControlStack>, EstimatorError> {
    let e = &sc.estimator;
    let estimator = e.active().then_some(EstimatorConfig {
        order: e.order as usize,
        pole_rad_s: e.pole,
        compensate: e.compensate,
    });
    ControlStack::new(
        controller_kind(sc.controller.kind),
        controller_params(sc),
        estimator,
        sc.controller_dt_s(),
    )
    .map(Box::new)
}

/// Settling band of `estimator_settling_time_s` in `summary.json`: 2 % of each component's final
/// value, at least 10 mN for forces and 1 mN m for torques.
pub const SETTLING_BAND: (f64, f64, f64) = (0.02, 0.01, 0.001);
