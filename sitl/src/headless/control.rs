//! The controller side of a headless run: the scenario's `[vehicle]`, `[controller]` and
//! `[estimator]` tables as the firmware's [`ControlStack`] (`firmware::control::stack`, which owns
//! the control law, the estimator and its compensation).

use firmware::control::estimator::EstimatorError;
use firmware::control::{ControlStack, ControllerKind, ControllerParams, EstimatorConfig};
use firmware::{Mat3, Vec3};

use crate::headless::scenario::{self, ScalarKind, Scenario};
use crate::physics::core::{CoreStack, Scalar};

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

/// The core of the scenario's `controller.scalar`.
pub fn scalar(sc: &Scenario) -> Scalar {
    match sc.controller.scalar {
        ScalarKind::F64 => Scalar::F64,
        ScalarKind::F32 => Scalar::F32,
    }
}

/// [`stack_from_scenario`] in the core of `controller.scalar` (what `octolink run` flies).
pub fn core_stack_from_scenario(sc: &Scenario) -> Result<CoreStack, EstimatorError> {
    let e = &sc.estimator;
    let estimator = e.active().then_some(EstimatorConfig {
        order: e.order as usize,
        pole_rad_s: e.pole,
        compensate: e.compensate,
    });
    CoreStack::new(
        scalar(sc),
        controller_kind(sc.controller.kind),
        controller_params(sc),
        estimator,
        sc.controller_dt_s(),
    )
}

/// Settling band of `estimator_settling_time_s` in `summary.json`: 2 % of each component's final
/// value, at least 10 mN for forces and 1 mN m for torques.
pub const SETTLING_BAND: (f64, f64, f64) = (0.02, 0.01, 0.001);

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(extra: &str) -> Scenario {
        Scenario::from_toml_str(extra).expect("valid scenario")
    }

    #[test]
    fn kinds_map_one_to_one() {
        for (s, f) in [
            (
                scenario::ControllerKind::Geometric,
                ControllerKind::Geometric,
            ),
            (
                scenario::ControllerKind::Hierarchical,
                ControllerKind::Hierarchical,
            ),
            (
                scenario::ControllerKind::Passivity,
                ControllerKind::Passivity,
            ),
        ] {
            assert_eq!(controller_kind(s), f);
        }
    }

    #[test]
    fn nominal_model_and_gains_come_from_the_scenario() {
        let sc = scenario(
            "[vehicle]\nmass_kg = 2.0\ninertia_kgm2 = [0.1, 0.2, 0.3]\n\
             [controller]\nkp = [1, 2, 3]\nkw = [4, 5, 6]\n",
        );
        let p = controller_params(&sc);
        assert_eq!(p.mass_kg, 2.0);
        assert_eq!(p.inertia_frd_kgm2.diagonal(), Vec3::new(0.1, 0.2, 0.3));
        assert_eq!(p.kp, Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(p.kw, Vec3::new(4.0, 5.0, 6.0));
        assert_eq!(p.max_tilt_rad, None);
    }

    #[test]
    fn estimator_runs_only_when_asked() {
        let off = stack_from_scenario(&scenario("")).unwrap();
        assert!(!off.has_estimator());
        assert_eq!(off.estimated_mass_kg(), None);
        let on = stack_from_scenario(&scenario("[estimator]\nenabled = true\n")).unwrap();
        assert!(on.has_estimator());
        let comp = stack_from_scenario(&scenario("[estimator]\ncompensate = true\n")).unwrap();
        assert!(comp.has_estimator(), "compensate implies enabled");
        let passivity =
            stack_from_scenario(&scenario("[controller]\nkind = \"passivity\"\n")).unwrap();
        assert_eq!(passivity.controller.kind(), ControllerKind::Passivity);
    }
}
