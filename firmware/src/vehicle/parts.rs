//! The parts of the vehicle a board may leave out (Cargo features `ekf`, `mission`, `geofence`,
//! default on; docs/embedded.md, "Flash (H14m)"), as PX4 builds `ekf2` and `navigator` (mission,
//! geofence) as modules a board configuration may drop. Each part's accessors are one `cfg`'d
//! block here, and the step and the requests ask the questions below, which answer as the part
//! disabled by parameter would when it is left out:
//! - no `ekf`: the vehicle flies on the state it is given (as EKF2_EN = 0), position valid, no
//!   pre-flight failure;
//! - no `mission`: no valid mission (Mission mode and arming in it refused, `Refusal::NoMission`
//!   / `Refusal::ArmNoMission`);
//! - no `geofence`: never breached, never outside (the rally points and Return stay).

use super::Vehicle;
use crate::geofence::FenceStatus;
use crate::params::Params;
use crate::state::VehicleState;

/// The mission's first item outside the fence, for the (mission, fence) opaque ids it was
/// computed for (features `mission` and `geofence`).
#[cfg(all(feature = "mission", feature = "geofence"))]
#[derive(Clone, Copy, Debug)]
pub(super) struct FenceFeasibility {
    key: (u32, u32),
    first_violation: Option<usize>,
}

#[cfg(all(feature = "mission", feature = "geofence"))]
impl FenceFeasibility {
    /// Not computed yet (the empty mission and fence have ids (0, 0) and no violation).
    pub(super) const NEW: Self = Self {
        key: (0, 0),
        first_violation: None,
    };
}

#[cfg(feature = "ekf")]
impl Vehicle {
    /// The state estimate the flight software flies on (NED relative to home, FRD body): the EKF's
    /// with EKF2_EN = 1, else the true state of the last step.
    pub fn estimate(&self) -> &VehicleState {
        self.estimation.estimate()
    }

    /// Health of the estimate (ESTIMATOR_STATUS, pre-arm checks);
    /// [`crate::estimation::EstimatorStatus::ideal`] while EKF2_EN = 0.
    pub fn estimator_status(&self) -> &crate::estimation::EstimatorStatus {
        self.estimation.status()
    }

    /// The estimator (the filter itself: biases, covariance, alignment), for logs and tests.
    pub fn estimation(&self) -> &crate::estimation::Estimation {
        &self.estimation
    }
}

#[cfg(feature = "mission")]
impl Vehicle {
    /// The mission executor (plan, current item, progress).
    pub fn mission(&self) -> &crate::mission::Mission {
        &self.mission
    }

    /// The mission executor, to replace or clear the mission, set the current item and drain
    /// its progress events (the link's mission protocol).
    pub fn mission_mut(&mut self) -> &mut crate::mission::Mission {
        &mut self.mission
    }
}

#[cfg(feature = "geofence")]
impl Vehicle {
    /// The geofence in force (zones north-east, m, local frame).
    pub fn geofence(&self) -> &crate::geofence::Geofence {
        &self.geofence
    }

    /// Replace the geofence (a validated one: `crate::geofence::GeofenceBuilder::finish`); takes
    /// effect at the next step, in flight too.
    pub fn set_geofence(&mut self, fence: crate::geofence::Geofence) {
        self.geofence = fence;
    }
}

#[cfg(all(feature = "mission", feature = "geofence"))]
impl Vehicle {
    /// The first mission item the fence does not allow (PX4's feasibility check); such a
    /// mission is not valid. Recomputed when the mission or the fence changed.
    pub fn mission_fence_violation(&mut self) -> Option<usize> {
        let key = (self.mission.opaque_id(), self.geofence.opaque_id());
        if key != self.feasibility.key {
            self.recompute_fence_violation(key);
        }
        self.feasibility.first_violation
    }

    /// The feasibility check itself, out of line: it runs only when the mission or the fence
    /// changed, and inlined it was copied into the step and into `request`.
    #[inline(never)]
    fn recompute_fence_violation(&mut self, key: (u32, u32)) {
        self.feasibility.key = key;
        self.feasibility.first_violation = self.geofence.first_violation(self.mission.plan());
    }
}

impl Vehicle {
    /// The geofence verdict for `state` now (zones, GF_PREDICT, GF_MAX_* about home); without
    /// the feature `geofence`, no breach.
    pub fn geofence_status(&self, state: &VehicleState) -> FenceStatus {
        #[cfg(feature = "geofence")]
        return self.geofence.status(
            &self.params,
            self.commander.home_ned_m(),
            &state.pos_ned_m,
            &state.vel_ned_m_s,
        );
        #[cfg(not(feature = "geofence"))]
        {
            let _ = state;
            FenceStatus::default()
        }
    }

    /// A mission is loaded, valid and (with the fence) inside the fence; without the feature
    /// `mission`, never.
    pub(super) fn mission_valid(&mut self) -> bool {
        #[cfg(all(feature = "mission", feature = "geofence"))]
        return self.mission.is_valid() && self.mission_fence_violation().is_none();
        #[cfg(all(feature = "mission", not(feature = "geofence")))]
        return self.mission.is_valid();
        #[cfg(not(feature = "mission"))]
        false
    }

    /// The state the requests are judged on: the estimate with EKF2_EN = 1, else `truth`
    /// (always `truth` without the feature `ekf`). A copy (a cold path): the caller goes on
    /// borrowing the vehicle's fields.
    pub(super) fn flown_state(&self, truth: &VehicleState) -> VehicleState {
        #[cfg(feature = "ekf")]
        if self.estimation.enabled() {
            return *self.estimation.estimate();
        }
        *truth
    }

    /// `p` switches EKF2_EN (a parameter refused in the air); never without the feature `ekf`.
    pub(super) fn ekf_en_changes(&self, p: &Params) -> bool {
        #[cfg(feature = "ekf")]
        return p.ekf2_en() != self.params.ekf2_en();
        #[cfg(not(feature = "ekf"))]
        {
            let _ = p;
            false
        }
    }
}
