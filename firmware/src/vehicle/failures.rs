//! Failure detector -> actions (decisions in `docs/failure-detection.md`):
//! - a motor failure ([`Event::MotorFailure`]) takes the rotor out of the allocation (the
//!   allocator re-computes the pseudo-inverse of the healthy rotors) according to
//!   CA_FAILURE_MODE: 0 never (PX4's default), 1 (Octolink's default) when the healthy rotors keep
//!   thrust, roll, pitch and yaw (hexa-X, octo-X minus one), 2 always (a quad minus one gives up
//!   yaw). With 1 a quad keeps allocating to all four rotors, as PX4 does, so it loses attitude
//!   and the attitude failure action follows. Latched until reboot.
//! - an attitude failure ([`Event::AttitudeFailure`]) is PX4's critical failure: within
//!   COM_SPOOLUP_TIME of arming it disarms; otherwise it terminates the flight when the circuit
//!   breaker CBRK_FLIGHTTERM allows (any value but 121212), else it only warns (PX4's default
//!   CBRK_FLIGHTTERM = 121212).
//! - with a rotor taken out, the heading of the position reference is held within
//!   [`DEGRADED_YAW_ERROR_MAX_RAD`] of the vehicle's heading ([`heading_limited`]): yaw is the
//!   axis given up first, and the tilt must not depend on it. The geometric controller's attitude
//!   error e_R = 1/2 vee(R_d^T R - R^T R_d) (seed eq. 53, Lee et al. 2010) scales a tilt error by
//!   about (1 + cos e_yaw) / 2 and loses it at a yaw error of pi, so a vehicle that cannot follow
//!   its heading (a hexa-X minus one rotor saturates yaw and turns slowly) would lose its
//!   horizontal position. PX4 reaches the same end with its reduced attitude (tilt first, then
//!   yaw, `AttitudeControl::update`).
//! - with a rotor taken out, the tilt limit becomes the smaller of MPC_TILTMAX_AIR and
//!   [`degraded_tilt_max_rad`]: the tilt at which the thrust the healthy rotors have left still
//!   holds the weight, so that the position loop cannot trade altitude for horizontal
//!   acceleration (PX4's position controller gives the vertical thrust priority the same way,
//!   `PositionControl::_velocityControl`). Without it a hexa-X minus one rotor, asked for the
//!   full 45 deg at the start of a return, lost 5 m of height and hit the ground.

use super::{Sensors, Vehicle};
use crate::allocation::{Allocator, Authority};
use crate::commander::{Event, FailureDetectorInput};
use crate::state::VehicleState;
use crate::trajectory::FlatOutput;
use crate::Real;

/// Largest heading error, rad, that the position reference may ask of a vehicle flying with a
/// rotor taken out (0.5 rad = 28.6 deg: the tilt error keeps (1 + cos 0.5) / 2 = 94 % of its
/// weight in e_R).
pub const DEGRADED_YAW_ERROR_MAX_RAD: Real = 0.5;

/// Share of the healthy rotors' thrust the tilt limit may count on (the rest is left for the
/// attitude torques), 0..1.
pub const DEGRADED_THRUST_SHARE: Real = 0.8;

/// Tilt limit, rad (0..pi/2), with the rotors of `healthy_rotor_mask` only: the angle whose
/// vertical thrust is the nominal weight, `acos(m g / (share T_avail))`, where `T_avail` counts
/// the healthy rotors less one at full thrust (the rotor opposite a dead one must slow down to
/// balance the torque) and share = [`DEGRADED_THRUST_SHARE`]. 0 when that thrust cannot hold the
/// weight (the vehicle then descends level).
pub fn degraded_tilt_max_rad(model: &super::VehicleModel, healthy_rotor_mask: u16) -> Real {
    let airframe = &model.airframe;
    let n = airframe.rotor_count();
    let healthy = (0..n.min(16))
        .filter(|i| healthy_rotor_mask & (1 << i) != 0)
        .count();
    if n == 0 || healthy < 2 {
        return 0.0;
    }
    let per_rotor_n = airframe.max_thrust_n() / n as Real;
    let available_n = DEGRADED_THRUST_SHARE * per_rotor_n * (healthy - 1) as Real;
    let weight_n = model.mass_kg * crate::GRAVITY_M_S2;
    if available_n <= weight_n {
        return 0.0;
    }
    crate::fastmath::acos(weight_n / available_n)
}

/// `reference` with its heading moved to within [`DEGRADED_YAW_ERROR_MAX_RAD`] of the heading of
/// `state` (yaw of the ZYX Euler angles, rad); the heading rate and acceleration feed-forward are
/// dropped when the limit applies. Position, velocity and their derivatives are unchanged.
pub fn heading_limited(reference: &FlatOutput, state: &VehicleState) -> FlatOutput {
    let yaw_rad = crate::so3::euler_zyx(&state.rot_frd_to_ned).z;
    let error_rad = crate::so3::wrap_pi(reference.yaw_rad - yaw_rad);
    if error_rad.abs() <= DEGRADED_YAW_ERROR_MAX_RAD {
        return *reference;
    }
    let limited_rad = error_rad.clamp(-DEGRADED_YAW_ERROR_MAX_RAD, DEGRADED_YAW_ERROR_MAX_RAD);
    FlatOutput {
        yaw_rad: crate::so3::wrap_pi(yaw_rad + limited_rad),
        yaw_rate_rad_s: 0.0,
        yaw_acc_rad_s2: 0.0,
        ..*reference
    }
}

impl Vehicle {
    /// Rotor and attitude failure detection for this step; an attitude failure's action is
    /// returned for the caller to apply with the step's context.
    pub(super) fn detect_failures(
        &mut self,
        now_s: Real,
        state: &VehicleState,
        sensors: &Sensors,
        attitude_controlled: bool,
    ) -> Option<FailureAction> {
        let armed = self.commander.armed();
        let input = FailureDetectorInput {
            now_s,
            rot_frd_to_ned: &state.rot_frd_to_ned,
            attitude_controlled: armed && attitude_controlled,
            omega_cmd_rad_s: &self.last_omega_cmd_rad_s,
            measured_rad_s: sensors.rotor_speed_rad_s.as_ref(),
            rotor_count: self.model.airframe.rotor_count(),
            omega_max_rad_s: self.model.airframe.omega_max_rad_s,
            armed,
        };
        let report = self.detector.update(&input, &self.params);

        if report.new_motor_failures != 0 {
            for rotor in 0..self.model.airframe.rotor_count().min(16) {
                if report.new_motor_failures & (1 << rotor) != 0 {
                    self.commander.push_event(Event::MotorFailure { rotor });
                }
            }
            let healthy = self.healthy_rotor_mask();
            let remove = match self.params.ca_failure_mode() {
                0 => false,
                1 => {
                    Allocator::with_mask(&self.model.airframe, healthy).authority()
                        == Authority::Full
                }
                _ => true,
            };
            if remove {
                self.allocator.set_mask(healthy);
                self.control.set_params(Self::controller_params(
                    &self.model,
                    &self.params,
                    healthy,
                ));
            }
        }

        if report.attitude_failure {
            self.commander.push_event(Event::AttitudeFailure);
            let spooling_up = self
                .commander
                .armed_since_s()
                .is_some_and(|t| now_s - t < self.params.com_spoolup_time_s());
            if spooling_up {
                return Some(FailureAction::Disarm);
            } else if self.params.flight_termination_allowed() {
                return Some(FailureAction::Terminate);
            }
        }
        None
    }
}

/// What an attitude failure asks of the commander; the caller applies it with the step's
/// context (`Commander::{disarm_by_failure, terminate_by_failure}`), so that the context need
/// not borrow the vehicle during the detection.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum FailureAction {
    /// Attitude failure during the spool-up: disarm.
    Disarm,
    /// Attitude failure in flight with flight termination allowed: terminate.
    Terminate,
}
