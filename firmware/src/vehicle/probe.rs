//! Stage markers inside [`Vehicle::step`](super::Vehicle::step), for profiling on a board.
//!
//! The core reads no clock; a board that wants to know where a tick goes passes a
//! [`StageProbe`] to [`Vehicle::step_probed`](super::Vehicle::step_probed), which calls
//! [`StageProbe::enter`] as each stage starts and once more with `None` at the end. The embedded
//! example (`firmware/examples/embedded_flight/`, docs/embedded.md) counts SysTick between the
//! marks. [`Vehicle::step`](super::Vehicle::step) passes [`NoProbe`], which compiles to nothing.

/// A stage of one control step, in the order [`Vehicle::step`](super::Vehicle::step) runs them
/// (but [`Stage::Ekf`], which runs first).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// Mission executor, commander state machine (home, land detector, failsafes) and the
    /// failure detector (entered twice per step: before the reference and after the estimator).
    Commander,
    /// The commander's guidance: the reference (flat output or attitude setpoint) of this tick.
    Reference,
    /// Momentum estimator sample (and the compensation ramp).
    Estimator,
    /// Controller: the wrench (geometric or RPY, with the estimate fed back).
    Controller,
    /// Control allocation: rotor speeds for the wrench.
    Allocation,
    /// The onboard state estimator (`crate::estimation`, EKF2_EN; the filter runs whenever the
    /// board gives IMU samples). It runs first in the step; listed last so that the indices of
    /// the other stages stay as they were.
    Ekf,
}

impl Stage {
    /// Every stage, in step order (but [`Stage::Ekf`]).
    pub const ALL: [Stage; 6] = [
        Stage::Commander,
        Stage::Reference,
        Stage::Estimator,
        Stage::Controller,
        Stage::Allocation,
        Stage::Ekf,
    ];

    /// Number of stages.
    pub const COUNT: usize = Self::ALL.len();

    /// Index of the stage in [`Stage::ALL`], 0..=5.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Short lower-case name, for printing.
    pub const fn name(self) -> &'static str {
        match self {
            Stage::Commander => "commander",
            Stage::Reference => "reference",
            Stage::Estimator => "estimator",
            Stage::Controller => "controller",
            Stage::Allocation => "allocation",
            Stage::Ekf => "ekf",
        }
    }
}

/// Called at each stage boundary of a step: `Some(stage)` as `stage` starts, `None` when the step
/// is done (a step that ends early, disarmed or terminated, skips the later stages).
pub trait StageProbe {
    /// The step enters `stage` (`None`: the step is over).
    fn enter(&mut self, stage: Option<Stage>);
}

/// The probe of [`Vehicle::step`](super::Vehicle::step): does nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoProbe;

impl StageProbe for NoProbe {
    #[inline(always)]
    fn enter(&mut self, _stage: Option<Stage>) {}
}
