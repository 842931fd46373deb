//! Failure detector -> actions (decisions in `docs/failure-detection.md`):
//! - a motor failure ([`Event::MotorFailure`]) takes the rotor out of the allocation when
//!   CA_FAILURE_MODE = 1 (the default here; PX4's default is 0): the allocator re-computes the
//!   pseudo-inverse of the healthy rotors and gives up yaw first. Latched until reboot.
//! - an attitude failure ([`Event::AttitudeFailure`]) is PX4's critical failure: within
//!   COM_SPOOLUP_TIME of arming it disarms; otherwise it terminates the flight when the circuit
//!   breaker CBRK_FLIGHTTERM allows (any value but 121212), else it only warns (PX4's default
//!   CBRK_FLIGHTTERM = 121212).

use super::{Sensors, Vehicle};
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
            if self.params.ca_failure_mode_remove() {
                self.allocator.set_mask(self.healthy_rotor_mask());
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
