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

use super::{Sensors, Vehicle};
use crate::allocation::{Allocator, Authority};
use crate::commander::{Context, Event, FailureDetectorInput};
use crate::state::VehicleState;
use crate::Real;

impl Vehicle {
    pub(super) fn detect_failures(
        &mut self,
        now_s: Real,
        state: &VehicleState,
        sensors: &Sensors,
        attitude_controlled: bool,
        ctx: &Context,
    ) {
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
            }
        }

        if report.attitude_failure {
            self.commander.push_event(Event::AttitudeFailure);
            let spooling_up = self
                .commander
                .armed_since_s()
                .is_some_and(|t| now_s - t < self.params.com_spoolup_time_s());
            if spooling_up {
                self.commander.disarm_by_failure(ctx);
            } else if self.params.flight_termination_allowed() {
                self.commander.terminate_by_failure(ctx);
            }
        }
    }
}
